#include "ui/control/demo_mode.hpp"

namespace icocal::ui {

DemoTour::DemoTour(int samples_per_frame, double pose_error_g, double noise_correlation_s)
    : samples_per_frame_(samples_per_frame) {
  TourOptions tour;
  tour.seed = 7;
  tour.hold_s = 3.0;
  tour.move_s = 2.0;
  tour.tilt_error_deg = 3.0;
  tour.aim_uncalibrated_first = 9;  // as a person aims before the app knows the offsets
  SimulatedSensor sensor = SimulatedSensor::adxl345(7);
  sensor.pose_error_g = pose_error_g;
  sensor.noise_correlation_s = noise_correlation_s;
  tour_ = std::make_unique<SimulatedTour>(sensor, tour);
}

SensorIdentity DemoTour::identity() const {
  SensorIdentity d;
  d.name = "simulated ADXL345 (demo tour)";
  d.transport = "sim";
  d.serial = "demo-7";
  d.units = "counts";
  d.input = tour_->sensor().units;
  d.rate_hz = 100.0;
  return d;
}

bool DemoTour::next(std::vector<Sample>& buffer) {
  buffer.clear();
  if (done_) return false;
  Sample s;
  for (int i = 0; i < samples_per_frame_; ++i) {
    if (!tour_->next(s)) {
      done_ = true;
      break;
    }
    buffer.push_back(s);
  }
  return !done_;
}

}  // namespace icocal::ui
