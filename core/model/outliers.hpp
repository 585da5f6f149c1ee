// Which poses disagree with the others: externally studentised deleted residuals of the
// weighted geometric fit, with the noise scale taken from a prior per-pose error combined with
// what the residuals show, compared with a Student t quantile at a family-wise false-alarm
// rate (Bonferroni over the poses). docs/core.md, "Judging a fit", says why and what it can
// detect.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "core/model/fit.hpp"
#include "core/model/observation.hpp"

namespace icocal {

/// Upper-tail probability P(T > t) of Student's t with ν degrees of freedom (ν > 0; ν = ∞
/// is the normal distribution).
double studentTUpperTail(double t, double nu);
/// The t with P(T > t) = p (0 < p < 0.5).
double studentTQuantileUpper(double p, double nu);

struct OutlierOptions {
  /// Probability that a session with no bad pose flags one (Bonferroni over the poses).
  double family_alpha = 0.01;
  /// Weight of the prior noise scale (FitOptions::pose_model_error_g plus each pose's own
  /// noise), in residual degrees of freedom: the scale is s² = (ν₀ + χ²₍ᵢ₎)/(ν₀ + dof − 1).
  /// 12 poses leave 3 dof, too few to estimate a scale alone; 50 lets a session whose
  /// residuals are twice the prior raise the scale by ~20 % at 12 poses and ~45 % at 24.
  double prior_dof = 50.0;
  /// Two poses whose residuals correlate beyond ±this cannot be told apart: a bias on either
  /// leaves (nearly) the same residuals (the antipodal pairs of the 12 icosahedron poses:
  /// exactly −1; every pair when one residual degree of freedom is left, e.g. 10 poses for 9
  /// parameters). At 0.9 rather than 0.99 the test names a wrong pose at 12 poses and 30 mg in
  /// 0.2 % of sessions instead of 1.5 %, at 11 poses in 4 % instead of 8 % (docs/core.md).
  double twin_correlation = 0.9;
};

/// One pose under the test.
struct PoseCheck {
  double residual_g = 0.0;          ///< |A| − 1 under the fit of all unflagged poses
  double sigma_g = 0.0;             ///< its prior SD: own noise and per-pose model error
  double leverage = 0.0;            ///< h_i of the weighted fit
  double deleted_residual_g = 0.0;  ///< r_i / (1 − h_i): how far the others' fit misses it
  double t = 0.0;                   ///< externally studentised deleted residual
  bool checkable = false;           ///< h_i < 1: the other poses predict it at all
  bool outlier = false;
  /// The poses this one cannot be told from (|residual correlation| ≥ twin_correlation).
  std::vector<std::size_t> tied;
  /// The one pose this one cannot be told from, when there is exactly one (at the 12
  /// icosahedron poses: its opposite), or −1.
  int twin = -1;
};

/// The outcome for a session's poses (indices are into the observations passed).
struct OutlierReport {
  bool tested = false;        ///< false: too few poses for a test
  int more_poses_needed = 0;  ///< poses to add before there is a test (when not tested)
  int dof = 0;                ///< residual degrees of freedom of the full fit
  double t_dof = 0.0;         ///< degrees of freedom of the t reference (ν₀ + dof − 1)
  double critical_t = 0.0;    ///< |t| above which a pose is flagged
  std::vector<PoseCheck> poses;
  std::vector<std::size_t> outliers;  ///< worst first
  /// A pose beyond the critical value tied with two or more others (too few residual degrees
  /// of freedom to tell them apart): one of these is off, and no test can say which. Nothing is
  /// flagged then; sorted, empty otherwise.
  std::vector<std::size_t> undecided;
};

/// Tests the poses of a fit: the worst pose beyond the critical value is flagged, the others
/// refitted without it (same held parameters), and so on while degrees of freedom remain. A
/// worst pose tied with two or more others ends the test with them as `undecided`.
/// `fit` is fitCalibration's result on `observations` with `fit_options` (all finite).
OutlierReport checkOutliers(std::span<const Observation> observations, const FitResult& fit,
                            const FitOptions& fit_options, const OutlierOptions& options = {});

}  // namespace icocal
