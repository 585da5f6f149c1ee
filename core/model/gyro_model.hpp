// The gyroscope model in the accelerometer's form, Ω = T (W + b(θ)), and the integrator of a
// turn (docs/core.md, "Gyroscope from the turns"). W is the rate as read in °/s, Ω the
// calibrated rate in °/s, T a general 3×3 (three scales, six misalignment terms), b the bias
// (°/s) and, with a temperature θ, b(θ) = b + Kg (θ − θ0).
#pragma once

#include <array>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/model/model.hpp"

namespace icocal {

/// The twelve fitted terms in the order the CLI and files use: T row-major, then b.
inline constexpr int kGyroParameterCount = 12;
using GyroParams = Eigen::Matrix<double, kGyroParameterCount, 1>;
using Mat12 = Eigen::Matrix<double, kGyroParameterCount, kGyroParameterCount>;
/// Jacobian of a 3-vector by the twelve terms.
using Mat3x12 = Eigen::Matrix<double, 3, kGyroParameterCount>;
inline constexpr const char* kGyroParameterNames[kGyroParameterCount] = {
    "Txx", "Txy", "Txz", "Tyx", "Tyy", "Tyz", "Tzx", "Tzy", "Tzz", "bx", "by", "bz"};

inline constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

/// A gyroscope calibration Ω = T (W + b + Kg (θ − θ0)), rates in °/s.
struct GyroCalibration {
  Mat3 T = Mat3::Identity();
  Vec3 b = Vec3::Zero();        ///< °/s
  Vec3 kg = Vec3::Zero();       ///< °/s per °C
  double reference_c = NAN;     ///< θ0 (°C); NaN: no temperature term
  bool hasTemperature() const { return std::isfinite(reference_c); }

  /// The bias at a temperature (θ NaN or no term: b).
  Vec3 bias(double temperature_c = NAN) const {
    return hasTemperature() && std::isfinite(temperature_c) ? Vec3(b + kg * (temperature_c -
                                                                             reference_c))
                                                            : b;
  }
  /// Calibrated rate Ω (°/s) of a reading W (°/s).
  Vec3 apply(const Vec3& w, double temperature_c = NAN) const {
    return T * (w + bias(temperature_c));
  }
  GyroParams toParams() const;
  /// T and b from params; kg and reference_c from `rest`.
  static GyroCalibration fromParams(const GyroParams& p, const GyroCalibration& rest);
  /// T and b from params, no temperature term.
  static GyroCalibration fromParams(const GyroParams& p);
};

/// A gyro reading at its own timestamp: t (s), W (°/s).
struct RateSample {
  double t = 0.0;
  Vec3 w = Vec3::Zero();
};

/// The rotation of one turn: the product of the samples' increments, mapping vectors in the
/// body at the end to the body at the start (v_start = R v_end), and the Jacobian G of its
/// left perturbation, R(p + δ) ≈ exp([G δ]×) R(p).
struct TurnRotation {
  Mat3 R = Mat3::Identity();
  Mat3x12 G = Mat3x12::Zero();
};

/// Integrates the calibrated rate over consecutive samples (at their own timestamps): each
/// interval turns by φ = ½(ωᵢ + ωᵢ₊₁)Δt + (Δt²/12) ωᵢ × ωᵢ₊₁ (the trapezoid with the two-sample
/// coning term), accumulated as a unit quaternion. The error for a smooth turn at 100 Hz is
/// O(Δt³) per step (docs/core.md: 0.0004° over a 90° coning turn). `temperature_c` selects the
/// bias b(θ) for the whole turn. The Jacobian is computed only when `with_jacobian`.
TurnRotation integrateTurn(std::span<const RateSample> samples, const GyroCalibration& c,
                           double temperature_c = NAN, bool with_jacobian = false);

/// The mean, over the samples of a still window, of the rotation that carries a direction at
/// the window's middle sample to each sample (Σⱼ R(mid → tⱼ)ᵀ / n): the accelerometer's mean over
/// a window is this matrix times the direction at its middle. I on a window held perfectly
/// still; it models the end of a turn trailing into the window.
Mat3 windowAverage(std::span<const RateSample> window, const GyroCalibration& c,
                   double temperature_c = NAN);

/// The rotation vector of a rotation matrix (axis × angle, rad).
Vec3 rotationVector(const Mat3& R);
/// The rotation matrix of a rotation vector (rad).
Mat3 rotationFromVector(const Vec3& phi);
/// Skew matrix [v]× (a × b = [a]× b).
Mat3 skew(const Vec3& v);

/// The angle (degrees) between two directions.
double angleDeg(const Vec3& a, const Vec3& b);

}  // namespace icocal
