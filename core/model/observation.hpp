// One captured static pose: the mean of a still window and its uncertainty.
#pragma once

#include <cmath>
#include <cstddef>

#include "core/model/model.hpp"

namespace icocal {

/// Marks an observation taken away from any of the 12 targets.
inline constexpr int kFreePose = -1;

/// A static pose: mean uncalibrated acceleration V (g) and the covariance of that mean (g²).
struct Observation {
  Vec3 mean = Vec3::Zero();
  Mat3 covariance = Mat3::Zero();  ///< covariance of the mean = sample covariance / n
  std::size_t samples = 1;
  double t_start = 0.0;      ///< s
  double t_end = 0.0;        ///< s
  double temperature = NAN;  ///< °C, NaN when unknown
  int target = kFreePose;    ///< index 0..11 into the icosahedron targets, or kFreePose
};

}  // namespace icocal
