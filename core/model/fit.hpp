// Estimators of the 9-parameter model from static poses (docs/method.md):
// the paper's recursive linearised LSE (eq. 30–35), the exact closed form, and the weighted
// geometric maximum-likelihood refinement (Gauss–Newton / Levenberg–Marquardt), the default.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/model/design.hpp"
#include "core/model/model.hpp"
#include "core/model/observation.hpp"
#include "core/model/result.hpp"

namespace icocal {

enum class FitMethod { kGeometric, kClosedForm, kRecursive };

/// "geometric", "closed" or "recursive".
std::string_view toString(FitMethod m);
std::optional<FitMethod> parseFitMethod(std::string_view name);

struct FitOptions {
  FitMethod method = FitMethod::kGeometric;
  int max_iterations = 100;
  double tolerance = 1e-12;  ///< relative step size that ends an iteration
  /// Per-axis noise (g) assumed for an observation whose covariance is zero (one sample, or
  /// a table of averages without spread): about 4 mg rms at 100 Hz for an ADXL345.
  double fallback_sigma_g = 0.004;
};

/// Everything a fit reports. Covariance and standard errors are of the nine parameters in
/// Params order.
struct FitResult {
  Calibration calibration;
  FitMethod method = FitMethod::kGeometric;
  int iterations = 0;
  std::size_t observations = 0;  ///< used in the fit
  std::size_t rejected = 0;      ///< NaN/Inf rows dropped before fitting
  Mat9 covariance = Mat9::Zero();
  Params standard_errors = Params::Zero();
  double mse_before_g2 = 0.0;       ///< mean((|V| − 1)²)
  double mse_after_g2 = 0.0;        ///< mean((|A| − 1)²)
  double error_before_mg = 0.0;     ///< mean |(|V| − 1)| · 1000
  double error_after_mg = 0.0;      ///< mean |(|A| − 1)| · 1000
  std::vector<double> residuals_g;  ///< |A_i| − 1 per used observation
  /// Weighted residual sum of squares Σ r_i² / var(r_i) and its degrees of freedom N − 9.
  double chi2 = 0.0;
  int dof = 0;
  /// The covariance is (JᵀWJ)⁻¹ · scale. When the poses carry their own noise (a covariance
  /// of the mean), scale = max(1, χ²/dof): poses that scatter more than their noise predicts (a
  /// tilt during a hold) widen the uncertainty, and it never shrinks below the noise. When no
  /// pose carries a covariance (a table of averages), the noise is unknown and is estimated from
  /// the scatter: scale = χ²/dof relative to fallback_sigma_g.
  bool noise_from_residuals = false;
  double covariance_scale = 1.0;
  DesignMetrics design;               ///< posterior design metrics from calibrated directions
  std::vector<std::string> warnings;  ///< things the user should check, in words
};

/// Only the estimate (no covariance, no design metrics): what the benchmarks time.
struct Estimate {
  Calibration calibration;
  int iterations = 0;
};

/// Estimates S and O from usable (finite) observations with the chosen method.
Result<Estimate> estimateCalibration(std::span<const Observation> observations,
                                     const FitOptions& options = {});

/// Least-squares β of the linear regression Xβ = 1 (eq. 18). Refuses rank < 9.
Result<Regressor> linearRegression(std::span<const Vec3> v);

/// The paper's approximate mapping β → (S, O) (eq. 15, with its lost factor 2 restored).
/// Refuses β with a non-positive square term (no real sensitivity).
Result<Calibration> approximateFromBeta(const Regressor& beta);

/// Exact mapping β → (S, O): Q' from β, O = ½Q'⁻¹b', Q = Q'/(1+OᵀQ'O), S = sqrt(Q).
/// Refuses a Q' that is not positive definite (the data are not on an ellipsoid).
Result<Calibration> exactFromBeta(const Regressor& beta);

/// Symmetric representative of the affine map A = T v + t: T = R P (polar), S = P, O = T⁻¹t.
Calibration canonicalForm(const Mat3& T, const Vec3& t);

/// Geometric residual r = |S(v + O)| − 1 and, when asked, its gradient dr/dp (Params order).
double geometricResidual(const Calibration& c, const Vec3& v, Params* jacobian = nullptr);

/// Variance of a residual from the covariance Σ of the observation mean: uᵀ S Σ Sᵀ u.
double residualVariance(const Calibration& c, const Observation& o, double fallback_sigma_g);

/// Parameter covariance (Jᵀ W J)⁻¹ at a calibration, W = diag(1/var r_i). At the true
/// parameters this is the Cramér–Rao lower bound for the design and noise.
Result<Mat9> parameterCovariance(const Calibration& c, std::span<const Observation> obs,
                                 double fallback_sigma_g);

/// Cramér–Rao lower bound on the nine parameters for a sensor `truth` held at the true gravity
/// directions of a design, each pose's mean carrying noise σ per axis (g): the inverse Fisher
/// information (JᵀWJ)⁻¹ at the truth. No unbiased estimator does better.
Result<Mat9> cramerRaoBound(const Calibration& truth, std::span<const Vec3> directions,
                            double sigma_g);

/// Fits the model to observations. Refuses fewer than 9 usable observations, rank < 9 (with
/// the reason from describeRankDeficiency), a non-ellipsoid, or a diverging refinement.
Result<FitResult> fitCalibration(std::span<const Observation> observations,
                                 const FitOptions& options = {});

/// MSE (g²) and mean absolute error (mg) of |a| − 1 over vectors.
struct NormError {
  double mse_g2 = 0.0;
  double mean_abs_mg = 0.0;
};
NormError normError(std::span<const Vec3> a);

}  // namespace icocal
