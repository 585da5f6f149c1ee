// The demo tour: a simulated ADXL345 that tours the 12 targets by itself, fast-forwarded
// (several samples per frame), for screenshots, the benchmark and a first look at the app.
#pragma once

#include <memory>
#include <vector>

#include "core/capture/sample.hpp"
#include "core/capture/sensor.hpp"
#include "core/capture/simulator.hpp"

namespace icocal::ui {

class DemoTour {
 public:
  /// Samples fed per frame: 0.5 s of the 100 Hz stream when headless…
  static constexpr int kSamplesPerFrameHeadless = 50;
  /// …and 8 (about 5× real time at 60 frames/s) when a person watches.
  static constexpr int kSamplesPerFrameInteractive = 8;

  /// The simulated part has this per-hold model error (g rms per axis) and noise correlation
  /// time (s): a MEMS part's by default, 0 for the ideal sensor.
  explicit DemoTour(int samples_per_frame, double pose_error_g = SimulatedSensor::kMemsPoseErrorG,
                    double noise_correlation_s = SimulatedSensor::kMemsNoiseCorrelationS);

  /// The identity the session is given.
  SensorIdentity identity() const;
  /// This frame's samples into `buffer` (resized); false once the tour has ended.
  bool next(std::vector<Sample>& buffer);
  bool finished() const { return done_; }

 private:
  std::unique_ptr<SimulatedTour> tour_;
  int samples_per_frame_;
  bool done_ = false;
};

}  // namespace icocal::ui
