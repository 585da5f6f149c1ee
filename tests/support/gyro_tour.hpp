// A simulated 6-axis desk tour (accelerometer + gyroscope with known errors) and the whole
// gyro pipeline on it: still windows and turns, the accelerometer fit, gravity directions,
// the gyro fit. For the gyro tests of core, the .cwa round trip and the CLI.
#pragma once

#include <array>
#include <random>
#include <vector>

#include "core/capture/gyro_simulator.hpp"
#include "core/capture/gyro_turns.hpp"
#include "core/capture/simulator.hpp"
#include "core/capture/stillness.hpp"
#include "core/model/fit.hpp"
#include "core/model/gyro_fit.hpp"

namespace icocal::test_support {

struct GyroTourData {
  std::vector<Sample> samples;
  std::vector<std::array<float, 3>> gyro;  ///< °/s, one per sample
};

/// Plays a tour of `accel` with `gyro` riding along (its own noise stream from `seed`).
inline GyroTourData simulateGyroTour(const SimulatedSensor& accel, const SimulatedGyro& gyro,
                                     TourOptions options, std::uint64_t seed) {
  options.seed = seed;
  SimulatedTour tour(accel, options);
  std::mt19937_64 rng(seed * 7919 + 13);
  GyroTourData d;
  Sample s;
  while (tour.next(s)) {
    d.samples.push_back(s);
    const Vec3 w = gyro.read(tour.rateBody(), rng, s.temperature);
    d.gyro.push_back({float(w.x()), float(w.y()), float(w.z())});
  }
  return d;
}

struct GyroPipeline {
  StillWindows found;
  GyroTrack track;
  bool accel_ok = false;
  FitResult accel;
  GravityDirections gravity;
  Result<GyroFitResult> gyro = Error{"not run"};
};

/// The pipeline `icocal calibrate` runs. `accel_truth`: use the true accelerometer calibration
/// (exact, no uncertainty) for the gravity directions instead of a fit (designs the
/// accelerometer alone cannot fit, such as poses on one great circle).
inline GyroPipeline runGyroPipeline(const GyroTourData& d, const InputUnits& units,
                                    double pose_error_g, const GyroFitOptions& options = {},
                                    const Calibration* accel_truth = nullptr) {
  GyroPipeline p;
  StillnessOptions still;
  still.hold_s = 1.0;
  std::size_t i = 0;
  const Sample* last = nullptr;
  p.found = findStillWindowsAndTurns(
      [&](Sample& s) {
        if (i >= d.samples.size()) return false;
        s = d.samples[i];
        last = &d.samples[i];
        ++i;
        return true;
      },
      [&]() -> const std::array<float, 3>* { return last ? &d.gyro[i - 1] : nullptr; }, still,
      units, GyroUnits{}, p.track);
  if (accel_truth) {
    p.accel.calibration = *accel_truth;
    p.accel_ok = true;
    p.gravity = gravityDirections(*accel_truth, Mat9::Zero(), p.found.windows, pose_error_g);
  } else {
    FitOptions fo;
    fo.pose_model_error_g = pose_error_g;
    auto fit = fitCalibration(p.found.windows, fo);
    if (!fit) return p;
    p.accel = *fit;
    p.accel_ok = true;
    p.gravity =
        gravityDirections(fit->calibration, fit->covariance, p.found.windows, pose_error_g);
  }
  p.gyro = fitGyroscope(p.track.stills, p.gravity, p.track.turns, options);
  return p;
}

}  // namespace icocal::test_support
