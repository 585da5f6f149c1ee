// The gyroscope fit from a desk tour (docs/core.md, "Gyroscope from the turns"; Tedaldi, Pretto
// & Menegatti, ICRA 2014): the bias from the still poses (and, with temperatures, its slope
// Kg), then T and a refined bias by Gauss–Newton on the turns' angle residuals, with priors
// (T near the identity, b near 0) as extra rows so that terms the turns cannot determine stay
// at the prior and are named, and a factory-calibrated part never comes out worse than nominal.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/model/gyro_model.hpp"
#include "core/model/model.hpp"
#include "core/model/observation.hpp"
#include "core/model/result.hpp"

namespace icocal {

/// A still pose as the gyroscope saw it.
struct GyroStill {
  Vec3 mean = Vec3::Zero();        ///< mean rate W while still (°/s)
  Mat3 covariance = Mat3::Zero();  ///< covariance of that mean ((°/s)²)
  std::size_t samples = 0;         ///< 0: no gyro reading in the window (not used)
  double noise_dps = NAN;          ///< per-sample rate noise (°/s rms per axis)
  double temperature = NAN;        ///< °C
  /// The window's gyro samples, for windowAverage (empty: held perfectly still; a window longer
  /// than a minute is not kept, its trailing turn weighs nothing in its mean).
  std::vector<RateSample> window;
};

/// The gyro samples of one turn between two still poses (indices into the poses), from the
/// middle of the first still window to the middle of the next (a window's mean direction is
/// that of its middle; the end of a turn trails into the start of the next window).
struct GyroTurn {
  int from = 0, to = 1;
  std::vector<RateSample> samples;
  double temperature = NAN;  ///< °C, NaN unknown
  double duration() const { return samples.size() < 2 ? 0.0 : samples.back().t - samples[0].t; }
};

/// The gravity directions of the still poses by the accelerometer's calibration: unit vectors
/// in the body and their joint covariance (3P × 3P, rad²).
struct GravityDirections {
  std::vector<Vec3> u;
  Eigen::MatrixXd covariance;
};

/// u_i = A_i/|A_i| with A_i = S(v_i + O), and its covariance: each pose's own noise and per-pose
/// model error across u (independent of the |A| − 1 residuals the accelerometer was fitted on,
/// for an isotropic error), plus the accelerometer calibration's uncertainty `accel_covariance`
/// (Params order), shared by all poses.
GravityDirections gravityDirections(const Calibration& accel, const Mat9& accel_covariance,
                                    std::span<const Observation> poses, double model_error_g,
                                    double fallback_sigma_g = 0.004);

/// Gaussian priors on the twelve terms: T about I, b about 0.
struct GyroPrior {
  double scale_sd = 0.03;          ///< T_ii − 1: a MEMS part's ±3 % sensitivity tolerance
  double misalignment_sd = 0.03;   ///< T_ij: cross-axis sensitivity and mounting, ±3 %
  double bias_sd_dps = 10.0;       ///< b: zero-rate offset, a MEMS part's ±10 °/s
  /// A factory-calibrated part (output already in °/s or rad/s, small residual errors, e.g.
  /// a trimmed IMU): 0.2 % scales, 0.1 % misalignments, 1 °/s bias.
  static GyroPrior factoryCalibrated() { return GyroPrior{0.002, 0.001, 1.0}; }
  /// The prior standard deviation of each term (GyroParams order).
  GyroParams sd() const;
};

struct GyroFitOptions {
  GyroPrior prior;
  /// A term is named as not determined by the turns (`held`: it stays near its prior) when the
  /// data gave less than this share of its information, 1 − Var_post/τ².
  double determined_fraction = 0.5;
  int max_iterations = 30;
  double tolerance = 1e-10;  ///< largest step (T units, °/s for b) that ends the iteration
  /// Per-sample rate noise (°/s rms per axis) for the angle random walk of a turn; NaN: from
  /// the still poses.
  double rate_noise_dps = NAN;
  /// Smallest span of the still poses' temperatures that fits Kg (°C).
  double min_temperature_span_c = 2.0;
};

/// Everything the fit reports; covariance and standard errors in GyroParams order (T, b in
/// °/s); angles in degrees.
struct GyroFitResult {
  GyroCalibration calibration;
  Mat12 covariance = Mat12::Zero();  ///< posterior covariance
  GyroParams standard_errors = GyroParams::Zero();
  /// Per term, the share of its information the data gave, 1 − Var_post/τ² (≈ 1: the data;
  /// ≈ 0: the prior).
  GyroParams determined_by_data = GyroParams::Zero();
  std::array<bool, kGyroParameterCount> held{};  ///< determined_by_data < determined_fraction
  std::vector<std::string> held_names;           ///< their names, e.g. {"Txx", "Tyx", ...}
  Vec3 bias_from_stills = Vec3::Zero();          ///< −mean rate of the still poses (°/s)
  Vec3 bias_from_stills_se = Vec3::Zero();
  Vec3 kg_se = Vec3::Zero();                     ///< of calibration.kg, when fitted
  std::size_t stills = 0;                        ///< still poses with a gyro reading
  std::size_t turns = 0;                         ///< turns used
  std::vector<double> turn_error_before_deg;     ///< per turn, T = I and b = 0
  std::vector<double> turn_error_after_deg;      ///< per turn, the fit
  double rms_turn_error_before_deg = NAN;
  double rms_turn_error_after_deg = NAN;
  /// The RMS turn error the noise alone leaves (gravity directions and angle random walk):
  /// what a perfect calibration would show on these turns.
  double rms_turn_noise_deg = NAN;
  double rate_noise_dps = NAN;  ///< per-sample rate noise used
  double chi2 = 0.0;            ///< of the whitened turn residuals at the estimate
  double dof = 0.0;             ///< 2·turns − the information the turns gave (a sum of shares)
  double covariance_scale = 1.0;  ///< χ²/dof when it is beyond its 99 % point, else 1
  int iterations = 0;
  std::vector<std::string> warnings;
};

/// Fits the gyroscope from still poses (one GyroStill per gravity direction, same order) and
/// turns between them. Refuses fewer than one still pose with a gyro reading, or a turn whose
/// indices are out of range.
Result<GyroFitResult> fitGyroscope(std::span<const GyroStill> stills,
                                   const GravityDirections& gravity,
                                   std::span<const GyroTurn> turns,
                                   const GyroFitOptions& options = {});

/// The angle (degrees) between the gravity direction carried over a turn by a calibration and
/// the one measured after it (with the still windows, each window's windowAverage).
double turnErrorDeg(const GyroTurn& turn, const GyroCalibration& c, const Vec3& u_from,
                    const Vec3& u_to, const GyroStill* still_from = nullptr,
                    const GyroStill* still_to = nullptr);

}  // namespace icocal
