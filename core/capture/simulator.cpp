// Virtual ADXL345 and simulated calibration tour (see simulator.hpp).
#include "core/capture/simulator.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

namespace icocal {

double SimulatedSensor::noiseAtRate(double density_g_per_rthz, double rate_hz) {
  return density_g_per_rthz * std::sqrt(rate_hz / 2.0);
}

SimulatedSensor SimulatedSensor::adxl345(std::uint64_t seed, double rate_hz) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> sensitivity(230.0, 282.0);  // LSB/g, datasheet
  std::uniform_real_distribution<double> cross_axis(-0.01, 0.01);    // ±1 %
  std::uniform_real_distribution<double> offset_xy(-0.150, 0.150);   // g
  std::uniform_real_distribution<double> offset_z(-0.250, 0.250);    // g
  SimulatedSensor s;
  s.units.sensitivity = 256.0;
  s.units.zero = Vec3::Zero();
  s.units.range_g = 2.0;
  Mat3 S = Mat3::Zero();
  for (int i = 0; i < 3; ++i) S(i, i) = 256.0 / sensitivity(rng);
  S(0, 1) = S(1, 0) = cross_axis(rng);
  S(0, 2) = S(2, 0) = cross_axis(rng);
  S(1, 2) = S(2, 1) = cross_axis(rng);
  s.truth.S = S;
  s.truth.O = Vec3(offset_xy(rng), offset_xy(rng), offset_z(rng));
  s.noise_g = noiseAtRate(kAdxl345NoiseDensity, rate_hz);
  return s;
}

SimulatedSensor SimulatedSensor::withMemsImperfections() const {
  SimulatedSensor s = *this;
  s.pose_error_g = kMemsPoseErrorG;
  s.noise_correlation_s = kMemsNoiseCorrelationS;
  return s;
}

Vec3 SimulatedSensor::idealReading(const Vec3& gravity_body_g) const {
  // Inverse of eq. 8: A = S (V + O)  ⇒  V = S⁻¹ A − O.
  return truth.S.inverse() * gravity_body_g - truth.O;
}

Sample SimulatedSensor::read(const Vec3& gravity_body_g, double t, std::mt19937_64& rng) const {
  std::normal_distribution<double> noise(0.0, noise_g);
  Vec3 e = Vec3::Zero();
  if (noise_g > 0.0)
    for (int i = 0; i < 3; ++i) e[i] = noise(rng);
  return readWithError(gravity_body_g, t, e);
}

Sample SimulatedSensor::readWithError(const Vec3& gravity_body_g, double t,
                                      const Vec3& error_g) const {
  const Vec3 v = idealReading(gravity_body_g);
  Sample s;
  s.t = t;
  s.temperature = temperature_c;
  const double full_scale = units.range_g * units.sensitivity;  // counts from zero
  for (int i = 0; i < 3; ++i) {
    const double noisy = v[i] + error_g[i];
    double counts = std::round(noisy * units.sensitivity);
    if (std::isfinite(full_scale) && std::abs(counts) >= full_scale) {
      counts = std::copysign(full_scale, counts);
      s.flags |= kSampleSaturated;
    }
    s.axes[static_cast<std::size_t>(i)] = counts + units.zero[i];
  }
  return s;
}

SensorNoise::SensorNoise(const SimulatedSensor& sensor, double rate_hz)
    : sigma_(sensor.noise_g),
      rho_(sensor.noise_correlation_s > 0.0 && rate_hz > 0.0
               ? std::exp(-1.0 / (sensor.noise_correlation_s * rate_hz))
               : 0.0) {}

Vec3 SensorNoise::next(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  if (!(sigma_ > 0.0)) return Vec3::Zero();
  const Vec3 fresh(n(rng), n(rng), n(rng));
  if (!started_ || rho_ == 0.0) {
    state_ = sigma_ * fresh;  // stationary from the first sample
    started_ = true;
  } else {
    state_ = rho_ * state_ + sigma_ * std::sqrt(1.0 - rho_ * rho_) * fresh;
  }
  return state_;
}

double ar1MeanVarianceFactor(double rho, double n) {
  if (rho == 0.0 || n <= 1.0) return 1.0;
  return (1.0 + rho) / (1.0 - rho) -
         2.0 * rho * (1.0 - std::pow(rho, n)) / (n * (1.0 - rho) * (1.0 - rho));
}

Observation simulatedPose(const SimulatedSensor& sensor, const Vec3& gravity_body_g,
                          std::size_t samples, double rate_hz, std::mt19937_64& rng,
                          double bias_g) {
  assert(samples > 0);
  std::normal_distribution<double> n(0.0, 1.0);
  const double count = static_cast<double>(samples);
  const SensorNoise noise(sensor, rate_hz);
  const double se = sensor.noise_g * std::sqrt(ar1MeanVarianceFactor(noise.rho(), count) / count);
  const Vec3 a = gravity_body_g * (1.0 + bias_g);
  Observation o;
  o.mean = sensor.idealReading(a) + se * Vec3(n(rng), n(rng), n(rng)) +
           sensor.pose_error_g * Vec3(n(rng), n(rng), n(rng));
  o.covariance = Mat3::Identity() * se * se;
  o.samples = samples;
  o.t_end = count / rate_hz;
  return o;
}

Eigen::Quaterniond SimulatedTour::orientationFor(const Vec3& d) {
  // The rotation that takes the body vector d onto world up: then q⁻¹·up = d.
  return Eigen::Quaterniond::FromTwoVectors(d.normalized(), Vec3::UnitZ());
}

// The unit specific force whose uncalibrated reading v points along `u`: v = λu with
// |S (v + O)| = 1, the positive root of |Su|² λ² + 2 (Su)·(SO) λ + |SO|² − 1 = 0.
Vec3 specificForceReadingAlong(const Calibration& truth, const Vec3& u) {
  const Vec3 su = truth.S * u.normalized(), so = truth.S * truth.O;
  const double a = su.squaredNorm(), b = 2.0 * su.dot(so), c = so.squaredNorm() - 1.0;
  const double lambda = (-b + std::sqrt(b * b - 4.0 * a * c)) / (2.0 * a);
  return truth.apply(lambda * u.normalized()).normalized();
}

SimulatedTour::SimulatedTour(SimulatedSensor sensor, TourOptions options)
    : sensor_(std::move(sensor)),
      options_(std::move(options)),
      rng_(options_.seed),
      noise_(sensor_, options_.rate_hz) {
  assert(options_.rate_hz > 0.0 && options_.time_scale > 0.0);
  order_ = options_.directions.empty() ? options_.order : std::vector<int>{};
  if (order_.empty()) {
    const std::size_t n = options_.directions.empty() ? kTargetCount : options_.directions.size();
    for (std::size_t k = 0; k < n; ++k) order_.push_back(int(k));
  }
  const std::vector<Vec3> targets =
      options_.directions.empty()
          ? std::vector<Vec3>(icosahedronTargets().begin(), icosahedronTargets().end())
          : options_.directions;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  poses_.push_back(orientationFor(options_.start_direction));
  Vec3 previous = options_.start_direction.normalized();
  for (int k : order_) {
    assert(k >= 0 && std::size_t(k) < targets.size());
    const Vec3 x = targets[static_cast<std::size_t>(k)].normalized();
    // Miss the target by an angle up to tilt_error_deg about a random axis perpendicular to it.
    Vec3 axis = Vec3(gauss(rng_), gauss(rng_), gauss(rng_)).cross(x);
    if (axis.norm() < 1e-9) axis = x.unitOrthogonal();
    const double angle = options_.tilt_error_deg * unit(rng_) * std::numbers::pi / 180.0;
    Vec3 held = Eigen::AngleAxisd(angle, axis.normalized()) * x;
    if (static_cast<int>(held_.size()) < options_.aim_uncalibrated_first)
      held = specificForceReadingAlong(sensor_.truth, held);
    held_.push_back(held);
    // Turn the body the shortest way from the previous direction to this one, so the slerp
    // between holds moves gravity along a great circle (q'⁻¹·up = R·q⁻¹·up = R·d = held).
    const Eigen::Quaterniond turn = Eigen::Quaterniond::FromTwoVectors(previous, held);
    poses_.push_back((poses_.back() * turn.inverse()).normalized());
    previous = held;
  }
  for (double& phase : shake_phase_) phase = 2.0 * std::numbers::pi * unit(rng_);
  // Drawn only when asked for, so the streams of the ideal sensor stay as they were.
  pose_errors_.assign(order_.size(), Vec3::Zero());
  if (sensor_.pose_error_g > 0.0)
    for (Vec3& e : pose_errors_)
      e = sensor_.pose_error_g * Vec3(gauss(rng_), gauss(rng_), gauss(rng_));
  evaluate(0.0);
}

double SimulatedTour::duration() const {
  const double segment = (options_.hold_s + options_.move_s) * options_.time_scale;
  return segment * static_cast<double>(order_.size());
}

void SimulatedTour::evaluate(double t) {
  const double move = options_.move_s * options_.time_scale;
  const double hold = options_.hold_s * options_.time_scale;
  const double segment = move + hold;
  const std::size_t count = order_.size();
  std::size_t seg = segment > 0.0 ? static_cast<std::size_t>(std::floor(t / segment)) : count;
  double u = t - static_cast<double>(seg) * segment;
  if (seg >= count) {  // after the tour: hold the last pose
    seg = count - 1;
    u = segment;
  }
  Vec3 shake_world = Vec3::Zero();
  if (u < move) {
    const double phase = u / move;  // 0..1
    const double eased = 0.5 * (1.0 - std::cos(std::numbers::pi * phase));
    orientation_ = poses_[seg].slerp(eased, poses_[seg + 1]);
    // q(s) = q₀ exp(s φ): the body rate is φ ds/dt, φ the rotation vector of q₀⁻¹q₁ (shortest).
    Eigen::Quaterniond rel = poses_[seg].inverse() * poses_[seg + 1];
    if (rel.w() < 0.0) rel.coeffs() *= -1.0;
    const Eigen::AngleAxisd aa(rel);
    const double pace = 0.5 * std::numbers::pi * std::sin(std::numbers::pi * phase) / move;
    rate_body_dps_ = aa.axis() * aa.angle() * pace * 180.0 / std::numbers::pi;
    // Hand shake: a few Hz on each axis, fading in and out with the move.
    const double envelope = std::sin(std::numbers::pi * phase);
    const double freq_hz[3] = {3.1, 4.3, 5.7};
    for (int i = 0; i < 3; ++i) {
      shake_world[i] = options_.motion_jitter_g * envelope *
                       std::sin(2.0 * std::numbers::pi * freq_hz[i] * t + shake_phase_[i]);
    }
    current_target_ = kFreePose;
    current_hold_ = -1;
  } else {
    orientation_ = poses_[seg + 1];
    rate_body_dps_.setZero();
    current_target_ = order_[seg];
    current_hold_ = static_cast<int>(seg);
  }
  gravity_body_ = orientation_.inverse() * (Vec3::UnitZ() + shake_world);
}

bool SimulatedTour::next(Sample& sample) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  bool gap = false;
  const double end = duration();
  for (;;) {
    const double t = static_cast<double>(index_) / options_.rate_hz;
    if (!options_.endless && t > end) return false;
    ++index_;
    if (options_.dropout_probability > 0.0 && unit(rng_) < options_.dropout_probability) {
      ++dropped_;
      gap = true;
      continue;
    }
    t_ = t;
    break;
  }
  evaluate(t_);
  if (sensor_.noise_correlation_s > 0.0 || sensor_.pose_error_g > 0.0) {
    Vec3 e = noise_.next(rng_);
    if (current_hold_ >= 0) e += pose_errors_[static_cast<std::size_t>(current_hold_)];
    sample = sensor_.readWithError(gravity_body_, t_, e);
  } else {
    sample = sensor_.read(gravity_body_, t_, rng_);  // the ideal sensor's stream, unchanged
  }
  if (gap) sample.flags |= kSampleSequenceGap;
  return true;
}

}  // namespace icocal
