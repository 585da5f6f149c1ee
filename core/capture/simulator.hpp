// A virtual ADXL345 and a simulated calibration tour through the 12 icosahedron targets:
// pure C++/Eigen, seedable, used by the tests, `icocal demo`, the device `sim` source and
// the GUI. The sensor follows the model inverted (eq. 8): V = S⁻¹ A − O.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "core/capture/sample.hpp"
#include "core/model/design.hpp"
#include "core/model/model.hpp"
#include "core/model/observation.hpp"

namespace icocal {

/// A virtual triaxial accelerometer with a known (true) calibration.
struct SimulatedSensor {
  Calibration truth;          ///< the S, O a perfect calibration would recover
  InputUnits units;           ///< nominal sensitivity (counts per g), zero (counts) and range (g)
  double noise_g = 0.004;     ///< noise per axis (g rms), before rounding to counts
  float temperature_c = NAN;  ///< reported temperature (°C), NaN: the device has no sensor
  /// Per-pose model error (g rms per axis): a fixed random bias drawn once for each hold of a
  /// tour (nonlinearity, hysteresis, package stress: what no hold length averages away).
  /// 0: the ideal model (the default, so seeded streams stay as they were).
  double pose_error_g = 0.0;
  /// Correlation time τ (s) of the noise: AR(1) with ρ = exp(−1 / (τ · rate)) per sample and
  /// the same rms noise_g (tremor, drift, an output low-pass filter). 0: white.
  double noise_correlation_s = 0.0;

  /// Realistic imperfections of a MEMS part (docs/core.md): 2 mg of per-pose model error, the
  /// middle of the 1–3 mg real parts show (kDefaultPoseModelErrorG, the fit's default), and
  /// noise correlated over 0.1 s (a hand-held hold at 100 Hz: ρ = 0.905, 19 samples per
  /// independent one; issue 10's figure for tremor and filtered outputs).
  static constexpr double kMemsPoseErrorG = 0.002;
  static constexpr double kMemsNoiseCorrelationS = 0.1;
  /// This sensor with kMemsPoseErrorG and kMemsNoiseCorrelationS.
  SimulatedSensor withMemsImperfections() const;

  /// The ADXL345's noise density: 4 mg rms per axis at 100 Hz, where its bandwidth is half
  /// the output data rate (50 Hz): 4 mg / √50 Hz ≈ 566 µg/√Hz.
  static constexpr double kAdxl345NoiseDensity = 0.004 / 7.0710678118654752;  // g/√Hz
  /// White noise (g rms) of a part of this noise density (g/√Hz) at an output data rate whose
  /// bandwidth is half of it, as for the ADXL345: density × √(rate / 2). 3200 Hz: ≈ 22.6 mg.
  static double noiseAtRate(double density_g_per_rthz, double rate_hz);

  /// An ADXL345 in full resolution (256 LSB/g nominal, ±2 g range, zero at 0 counts) whose
  /// true parameters are drawn from the datasheet ranges (paper Table 1): sensitivity
  /// 230–282 LSB/g (S_ii = 256/k), cross-axis ±1 % (S_ij), 0 g offset ±150 mg on X and Y and
  /// ±250 mg on Z (O), noise kAdxl345NoiseDensity at rate_hz (4 mg rms per axis at 100 Hz,
  /// 22.6 mg at 3200 Hz). Same seed, same sensor (the rate changes only the noise).
  static SimulatedSensor adxl345(std::uint64_t seed, double rate_hz = 100.0);

  /// Uncalibrated reading V (g) of a true specific force A (g, body frame), without noise.
  Vec3 idealReading(const Vec3& gravity_body_g) const;

  /// One sample: V = S⁻¹A − O plus white noise, counts = V·sensitivity + zero rounded to
  /// integers, clamped at ±range (then flagged kSampleSaturated). Timestamp t (s).
  Sample read(const Vec3& gravity_body_g, double t, std::mt19937_64& rng) const;
  /// The same with a given error (g, per axis) in place of the white noise: what SensorNoise
  /// and a pose's model error add.
  Sample readWithError(const Vec3& gravity_body_g, double t, const Vec3& error_g) const;
};

/// A sensor's noise as a stream at a sample rate: white, or AR(1) at its correlation time,
/// started in its stationary state (rms noise_g from the first sample).
class SensorNoise {
 public:
  SensorNoise(const SimulatedSensor& sensor, double rate_hz);
  Vec3 next(std::mt19937_64& rng);
  /// ρ per sample (0: white).
  double rho() const { return rho_; }

 private:
  double sigma_ = 0.0;
  double rho_ = 0.0;
  Vec3 state_ = Vec3::Zero();
  bool started_ = false;
};

/// Variance factor of the mean of n samples of AR(1) noise over that of n white ones:
/// (1 + ρ)/(1 − ρ) − 2ρ (1 − ρⁿ) / (n (1 − ρ)²). 1 for ρ = 0. (For tests and docs: the
/// stillness detector estimates ρ from the samples.)
double ar1MeanVarianceFactor(double rho, double n);

/// A still pose drawn directly, for Monte Carlo tests of thousands of sessions: the mean of
/// `samples` readings of `sensor` (its noise at rate_hz, white or AR(1)) at the true direction
/// `gravity_body_g`, plus a fresh per-pose model error (pose_error_g per axis) and `bias_g` along
/// gravity (a knocked pose). Its covariance is the exact covariance of that mean's noise (what
/// a perfect stillness detector reports; the model error is not in it: no hold averages it
/// away). In g, without rounding to counts.
Observation simulatedPose(const SimulatedSensor& sensor, const Vec3& gravity_body_g,
                          std::size_t samples, double rate_hz, std::mt19937_64& rng,
                          double bias_g = 0.0);

/// The unit specific force (body frame) at which a sensor with calibration `truth` reads along
/// `u` (its uncalibrated reading's direction is u): where a person holds it when the screen
/// shows the uncalibrated direction at u.
Vec3 specificForceReadingAlong(const Calibration& truth, const Vec3& u);

/// How a simulated tour is played.
struct TourOptions {
  std::vector<int> order;                ///< target indices to visit; empty: 0, 1, …, 11
  /// Directions to hold in place of the targets (then `order` is ignored and currentTarget()
  /// is an index into them): e.g. all on one great circle, so that every turn is about one
  /// body axis (the gyroscope's one-axis design).
  std::vector<Vec3> directions;
  double rate_hz = 100.0;                ///< output data rate
  double hold_s = 3.0;                   ///< time held still at each target
  double move_s = 2.0;                   ///< time moving between holds (also from the start pose)
  double time_scale = 1.0;               ///< multiplies hold_s and move_s: 0.25 plays 4× faster
  double tilt_error_deg = 3.0;           ///< each hold misses its target by up to this angle
  double motion_jitter_g = 0.05;         ///< hand shake (linear acceleration) while moving
  double dropout_probability = 0;        ///< chance a sample is lost (the next one flags the gap)
  bool endless = false;                  ///< after the last hold, keep holding it forever
  Vec3 start_direction = Vec3::UnitZ();  ///< specific force before the first move (flat)
  /// The first this-many holds are aimed as a person aims them before the app knows the
  /// sensor's offsets (its fit from 9 poses on calibrates the direction): the uncalibrated
  /// reading, not the true specific force, points at the target. 0: every hold at the truth.
  int aim_uncalibrated_first = 0;
  std::uint64_t seed = 1;  ///< noise, tilt errors and dropouts
};

/// A sample stream of a person turning the sensor through the targets: smooth motion
/// (slerp with cosine easing, plus hand shake) between still holds at each target.
class SimulatedTour {
 public:
  SimulatedTour(SimulatedSensor sensor, TourOptions options);

  /// Produces the next sample; false when the tour is over (never, when endless).
  bool next(Sample& sample);

  /// True orientation of the body at the last sample: rotates body vectors into the world
  /// frame (world z up), so orientation().inverse() * UnitZ is the specific force in g.
  Eigen::Quaterniond orientation() const { return orientation_; }
  /// True specific force in the body frame at the last sample (g), including hand shake.
  Vec3 gravityBody() const { return gravity_body_; }
  /// True angular rate of the body at the last sample (°/s, body frame): the slerp between two
  /// holds turns about one body axis at the eased pace; 0 while holding. A gyroscope reads it.
  Vec3 rateBody() const { return rate_body_dps_; }
  /// Index of the target being held at the last sample, or kFreePose while moving.
  int currentTarget() const { return current_target_; }
  /// Whether the last sample was inside a hold.
  bool holding() const { return current_target_ >= 0; }
  /// Timestamp of the last sample (s).
  double time() const { return t_; }
  /// Length of the tour (s), from the first move to the end of the last hold.
  double duration() const;
  /// Directions actually held (unit, body frame), one per visited target, after tilt errors.
  const std::vector<Vec3>& heldDirections() const { return held_; }
  /// The visit order used.
  const std::vector<int>& order() const { return order_; }
  /// The sensor being toured.
  const SimulatedSensor& sensor() const { return sensor_; }
  /// Samples lost to dropouts so far.
  std::uint64_t droppedSamples() const { return dropped_; }
  /// The model error (g, per axis) of each hold, in visit order: zero unless the sensor's
  /// pose_error_g is set.
  const std::vector<Vec3>& poseErrors() const { return pose_errors_; }

  /// Body orientation (body→world) whose measured specific force is the unit vector d.
  static Eigen::Quaterniond orientationFor(const Vec3& d);

 private:
  void evaluate(double t);

  SimulatedSensor sensor_;
  TourOptions options_;
  std::vector<int> order_;
  std::vector<Vec3> held_;
  std::vector<Eigen::Quaterniond> poses_;  // start pose, then one per hold
  std::vector<Vec3> pose_errors_;
  std::mt19937_64 rng_;
  SensorNoise noise_;
  int current_hold_ = -1;  // index into order_ of the hold at the last sample, −1 moving
  std::uint64_t index_ = 0;
  std::uint64_t dropped_ = 0;
  double t_ = 0.0;
  double shake_phase_[3] = {0.0, 0.0, 0.0};
  Eigen::Quaterniond orientation_ = Eigen::Quaterniond::Identity();
  Vec3 gravity_body_ = Vec3::UnitZ();
  Vec3 rate_body_dps_ = Vec3::Zero();
  int current_target_ = kFreePose;
};

}  // namespace icocal
