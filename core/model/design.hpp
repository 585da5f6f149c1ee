// Design of experiments for the linearised 9-parameter model (Ye & Su 2015, §3):
// regressor f(x), the icosahedron design, moment matrix, scaled prediction variance,
// G- and posterior D-efficiency, and the rule that picks the next pose.
#pragma once

#include <array>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/model/model.hpp"

namespace icocal {

using Regressor = Eigen::Matrix<double, 9, 1>;

/// f(v) = [v1, v2, v3, v1², v2², v3², v1·v2, v1·v3, v2·v3] (eq. 16–18).
Regressor regressor(const Vec3& v);

inline constexpr int kTargetCount = 12;

/// The 12 icosahedron vertices on the unit sphere, in the order of the paper's Table 2.
const std::array<Vec3, kTargetCount>& icosahedronTargets();

/// Tilt angle (degrees) between each axis and gravity for a direction x: acos(x_i / |x|).
Vec3 tiltAnglesDeg(const Vec3& x);

/// det M(ξ*) of the icosahedron design (≈ 6.50307e-8).
double icosahedronDetMoment();

/// M(ξ) = XᵀX / N with rows f(x_i) (eq. 4). Empty input gives zero.
Mat9 momentMatrix(std::span<const Vec3> points);

/// d(x, ξ) = f(x)ᵀ M⁻¹ f(x) (eq. 7), given M⁻¹.
double predictionVariance(const Vec3& x, const Mat9& moment_inverse);

/// Where on the unit sphere d(x, ξ) is largest, and its value.
struct PredictionVarianceMaximum {
  double value = 0.0;
  Vec3 direction = Vec3::UnitZ();
};

/// Maximum of d(x, ξ) over the unit sphere: a dense spherical grid, each of the best cells
/// polished by projected gradient ascent (so it is not just evaluated at the targets).
PredictionVarianceMaximum maxPredictionVariance(const Mat9& moment_inverse);

/// Figures of merit of a set of (calibrated, unit) directions as a design.
struct DesignMetrics {
  std::size_t points = 0;
  int rank = 0;               ///< numerical rank of M (9 when identifiable)
  double det_moment = 0.0;    ///< det M(ξ_N)
  double d_efficiency = 0.0;  ///< (det M(ξ_N) / det M(ξ*))^(1/9), eq. 28 with det
  double g_efficiency = 0.0;  ///< 9 / max d; 0 when rank < 9
  double max_prediction_variance = INFINITY;
  Vec3 max_direction = Vec3::UnitZ();  ///< where d is largest: the best next pose
  Mat9 moment = Mat9::Zero();
  Mat9 moment_inverse = Mat9::Zero();  ///< valid only when rank == 9
};

/// Evaluates a design. Directions are normalised before use (posterior D-efficiency: pass the
/// calibrated outputs A_i; they stand in for the unmeasurable inputs).
DesignMetrics evaluateDesign(std::span<const Vec3> directions);

/// Rank of the moment matrix of the directions: eigenvalues below 1e-5 of the largest count as
/// zero (poses within about a degree of the axes do not identify the cross-axis terms).
int designRank(std::span<const Vec3> directions);

/// Explains, in words a user can act on, why a set of directions cannot identify all nine
/// parameters (which terms are unidentified and what poses to add). Empty when rank is 9.
std::string describeRankDeficiency(std::span<const Vec3> directions);

/// Next pose to take. Before 9 independent poses: the uncaptured target farthest (largest
/// minimum angle) from those captured. After: the uncaptured target of largest d(x, ξ)
/// (Wynn–Fedorov). nullopt when all 12 targets are captured; `direction` is then the
/// free direction of largest d, useful for an optional 13th pose.
struct NextPose {
  std::optional<int> target;  ///< index into icosahedronTargets()
  Vec3 direction = Vec3::UnitZ();
  double prediction_variance = NAN;  ///< d at direction, NaN before rank 9
};
NextPose nextPose(std::span<const Vec3> captured_directions,
                  const std::array<bool, kTargetCount>& target_captured);

}  // namespace icocal
