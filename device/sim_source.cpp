// The `sim` source: a virtual ADXL345 (core/capture/simulator.hpp) in a reader thread, paced in
// real time. Its orientation is held where the caller sets it, or follows a scripted tour. By
// default it is as imperfect as a real MEMS part, in both: AR(1) noise (SensorNoise) and a
// per-hold model error, a fixed bias redrawn at each new hold (SourceOptions::sim_pose_error_g,
// kSimNewHoldDeg).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <numbers>
#include <optional>
#include <random>
#include <thread>

#include "device/factories.hpp"

namespace icocal::detail {
namespace {

class SimulatedSource final : public ImuSource, public SimulatorControl {
 public:
  SimulatedSource(std::uint64_t seed, const SourceOptions& options)
      : ImuSource(options),
        seed_(seed),
        sensor_(imperfect(
            SimulatedSensor::adxl345(seed, options.sim_rate_hz > 0.0 ? options.sim_rate_hz : 100.0),
            options)),
        rng_(seed ^ 0x5eed),
        noise_(sensor_, options.sim_rate_hz > 0.0 ? options.sim_rate_hz : 100.0) {
    info_.transport = Transport::Sim;
    info_.name = "simulated ADXL345 (seed " + std::to_string(seed) + ")";
    info_.serial = "sim-" + std::to_string(seed);
    info_.units = "counts";
    info_.rate_hz = options.sim_rate_hz > 0.0 ? options.sim_rate_hz : 100.0;
    info_.input = sensor_.units;
    info_.noise_g = sensor_.noise_g;  // grows with the rate, as a real part's does
    if (options.sim_tour) startTour(options.sim_tour_options, 0.0);
  }
  ~SimulatedSource() override { stop(); }

  Status open() override {
    setStatus(ConnectionStatus::Open);
    return Ok{};
  }
  SimulatorControl* simulator() override { return this; }

  void setOrientation(const Eigen::Quaterniond& body_to_world) override {
    std::lock_guard lock(mutex_);
    tour_.reset();
    orientation_ = body_to_world.normalized();
    target_ = kFreePose;
  }
  void playTour(const TourOptions& options) override {
    std::lock_guard lock(mutex_);
    TourOptions tour = options;
    tour.start_direction = orientation_.inverse() * Vec3::UnitZ();
    startTour(tour, next_t_);
  }
  Eigen::Quaterniond orientation() const override {
    std::lock_guard lock(mutex_);
    return orientation_;
  }
  int currentTarget() const override {
    std::lock_guard lock(mutex_);
    return target_;
  }
  SimulatedSensor sensor() const override { return sensor_; }

 protected:
  void readerLoop(std::stop_token stop) override {
    using Clock = std::chrono::steady_clock;
    const double dt = 1.0 / info_.rate_hz;
    const auto started = Clock::now();
    const double t0 = next_t_;
    const double speed = options_.sim_speed > 0.0 ? options_.sim_speed : 1.0;
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    bool gap = false;
    while (!stop.stop_requested()) {
      const double elapsed = std::chrono::duration<double>(Clock::now() - started).count();
      const double due = t0 + elapsed * speed;
      {
        std::lock_guard lock(mutex_);
        while (next_t_ <= due) {
          Sample s;
          if (tour_) {
            const std::uint64_t lost_before = tour_->droppedSamples();
            if (!tour_->next(s)) {
              tour_.reset();
              setStatus(ConnectionStatus::Ended, "the scripted tour is over");
              return;
            }
            countGap(tour_->droppedSamples() - lost_before);
            s.t += tour_start_t_;
            orientation_ = tour_->orientation();
            target_ = tour_->currentTarget();
            next_t_ = s.t + dt;
          } else {
            const double t = next_t_;
            next_t_ += dt;
            if (options_.sim_dropout_probability > 0.0 &&
                unit(rng_) < options_.sim_dropout_probability) {
              countGap(1);
              gap = true;
              continue;
            }
            const Vec3 gravity = orientation_.inverse() * Vec3::UnitZ();
            s = sensor_.readWithError(gravity, t, noise_.next(rng_) + holdError(gravity));
            if (gap) s.flags |= kSampleSequenceGap;
            gap = false;
          }
          publish(s);
        }
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(dt < 0.005 ? dt : 0.005));
    }
  }

 private:
  static SimulatedSensor imperfect(SimulatedSensor sensor, const SourceOptions& options) {
    sensor.pose_error_g = std::max(0.0, options.sim_pose_error_g);
    sensor.noise_correlation_s = std::max(0.0, options.sim_noise_correlation_s);
    return sensor;
  }

  // Held by hand: the model error of the hold at this direction of gravity (body frame), drawn
  // anew when the direction has turned more than kSimNewHoldDeg from where it was drawn.
  // Caller holds mutex_.
  Vec3 holdError(const Vec3& gravity) {
    if (sensor_.pose_error_g <= 0.0) return Vec3::Zero();
    const double cos_new = std::cos(kSimNewHoldDeg * std::numbers::pi / 180.0);
    if (!hold_drawn_ || gravity.normalized().dot(hold_direction_) < cos_new) {
      std::normal_distribution<double> error(0.0, sensor_.pose_error_g);
      hold_error_ = Vec3(error(rng_), error(rng_), error(rng_));
      hold_direction_ = gravity.normalized();
      hold_drawn_ = true;
    }
    return hold_error_;
  }

  // Caller holds mutex_ (or is the constructor).
  void startTour(TourOptions options, double t_start) {
    options.rate_hz = info_.rate_hz;
    options.seed = seed_;
    if (options.dropout_probability == 0.0) {
      options.dropout_probability = options_.sim_dropout_probability;
    }
    tour_.emplace(sensor_, options);
    tour_start_t_ = t_start;
  }

  std::uint64_t seed_;
  SimulatedSensor sensor_;
  mutable std::mutex mutex_;
  std::mt19937_64 rng_;
  SensorNoise noise_;  // held by hand (a tour has its own)
  bool hold_drawn_ = false;
  Vec3 hold_direction_ = Vec3::UnitZ();
  Vec3 hold_error_ = Vec3::Zero();
  std::optional<SimulatedTour> tour_;
  double tour_start_t_ = 0.0;
  double next_t_ = 0.0;  // timestamp of the next sample (s)
  Eigen::Quaterniond orientation_ = Eigen::Quaterniond::Identity();
  int target_ = kFreePose;
};

}  // namespace

std::unique_ptr<ImuSource> makeSimSource(std::uint64_t seed, const SourceOptions& options) {
  return std::make_unique<SimulatedSource>(seed, options);
}

}  // namespace icocal::detail
