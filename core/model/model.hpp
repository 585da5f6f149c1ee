// The 9-parameter accelerometer model of Ye & Su (2015), eq. 8 and 29: A = S (V + O),
// with S symmetric (3 sensitivities, 3 cross-axis terms) and O the offset, all in g.
#pragma once

#include <Eigen/Core>

namespace icocal {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
/// The nine parameters in the order the CLI and files use: Sxx Sxy Sxz Syy Syz Szz Ox Oy Oz.
using Params = Eigen::Matrix<double, 9, 1>;
using Mat9 = Eigen::Matrix<double, 9, 9>;

inline constexpr int kParameterCount = 9;
/// Names of the parameters in Params order, for reports.
inline constexpr const char* kParameterNames[kParameterCount] = {"Sxx", "Sxy", "Sxz", "Syy", "Syz",
                                                                 "Szz", "Ox",  "Oy",  "Oz"};

/// A calibration: the symmetric scale matrix S and the offset O (g) of A = S (V + O).
struct Calibration {
  Mat3 S = Mat3::Identity();
  Vec3 O = Vec3::Zero();

  /// Calibrated acceleration A = S (v + O) of an uncalibrated reading v (g).
  Vec3 apply(const Vec3& v) const { return S * (v + O); }

  /// Packs into Params order (S is assumed symmetric; its upper triangle is read).
  Params toParams() const;
  /// Unpacks from Params order, making S symmetric.
  static Calibration fromParams(const Params& p);
};

}  // namespace icocal
