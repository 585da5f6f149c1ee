// Estimators of the 9-parameter model from static poses (docs/method.md):
// the paper's recursive linearised LSE (eq. 30–35), the exact closed form, and the weighted
// geometric maximum-likelihood refinement (Gauss–Newton / Levenberg–Marquardt), the default.
#pragma once

#include <array>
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

/// Which of the nine parameters (Params order) are held at their prior instead of fitted.
using HeldParameters = std::array<bool, kParameterCount>;
/// Nothing held: the full symmetric 9-parameter model.
inline constexpr HeldParameters kFitAll{};
/// The cross-axis terms Sxy, Sxz, Syz held (at 0): offsets and scales only, GGIR's and
/// actipy's model.
inline constexpr HeldParameters kHoldCrossAxis{false, true,  true,  false, true,
                                               false, false, false, false};

/// "symmetric-9" (nothing held), "offset-scale-6" (the cross-axis terms held) or
/// "symmetric-9-held-N" (N other parameters held).
std::string modelName(const HeldParameters& held);
/// The names of the held parameters in Params order, e.g. {"Sxy", "Sxz", "Syz"}.
std::vector<std::string> heldNames(const HeldParameters& held);
/// The held set of a model name: "symmetric-9" or "offset-scale-6"; nullopt otherwise.
std::optional<HeldParameters> heldForModel(std::string_view name);

/// When a cross-axis term counts as identified by a design.
struct SubModelOptions {
  /// A cross-axis term is held when its variance, for the design's moment matrix, is more
  /// than this many times what the icosahedron gives with the same number of poses (25: its
  /// standard error would be over 5× the icosahedron's). Poses a few degrees off the axes
  /// (a classic 6-position calibration) give 50–1000 and more.
  double max_variance_inflation = 25.0;
};

/// The sub-model a design identifies (directions need not be unit: they are normalised).
/// Holds the fewest cross-axis terms that leave the rest identified (each kept cross-axis
/// term within max_variance_inflation). Refuses, with describeRankDeficiency's reason, when an
/// offset or a scale is not identified even with all three cross-axis terms held.
Result<HeldParameters> identifiableSubModel(std::span<const Vec3> directions,
                                            const SubModelOptions& options = {});

/// Variance inflation of each parameter of the free (not held) sub-model for a design:
/// (M_free⁻¹)_kk over the icosahedron's value for that kind of term. Held parameters and an
/// unidentified design give +∞ for the free ones.
Params varianceInflation(std::span<const Vec3> directions, const HeldParameters& held = kFitAll);

/// Per-pose model error of a MEMS accelerometer (g) when its device profile gives none: real
/// parts show 1–3 mg from pose to pose (nonlinearity, hysteresis, cross-axis and package
/// stress) beyond their white noise; 2 mg is the middle of that range (docs/core.md).
inline constexpr double kDefaultPoseModelErrorG = 0.002;

struct FitOptions {
  FitMethod method = FitMethod::kGeometric;
  int max_iterations = 100;
  double tolerance = 1e-12;  ///< relative step size that ends an iteration
  /// Per-axis noise (g) assumed for an observation whose covariance is zero (one sample, or
  /// a table of averages without spread): about 4 mg rms at 100 Hz for an ADXL345.
  double fallback_sigma_g = 0.004;
  /// Per-pose model error (g, along gravity): nonlinearity, hysteresis and tilt of a real MEMS
  /// part, independent from pose to pose and not averaged away by a longer hold. Added in
  /// quadrature to each residual's variance (weights, covariance, outlier test). 0: none.
  double pose_model_error_g = 0.0;
  /// Parameters held at `prior` instead of fitted. nullopt: chosen from the design by
  /// identifiableSubModel (cross-axis terms the poses do not determine are held).
  std::optional<HeldParameters> held;
  /// Values of held parameters (S = I, O = 0: cross-axis terms 0).
  Calibration prior;
  SubModelOptions sub_model;
};

/// Everything a fit reports. Covariance and standard errors are of the nine parameters in
/// Params order.
struct FitResult {
  Calibration calibration;
  FitMethod method = FitMethod::kGeometric;
  /// The parameters held at their prior (their standard error is 0: not calibrated), and
  /// the model's name (modelName).
  HeldParameters held{};
  std::string model = "symmetric-9";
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
  /// Weighted residual sum of squares Σ r_i² / var(r_i) and its degrees of freedom N − (free
  /// parameters).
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

/// Estimates S and O from usable (finite) observations with the chosen method, holding
/// `held` at options.prior (options.held is not consulted). The closed form and the
/// recursion can hold only cross-axis terms at 0; they refuse any other held set.
Result<Estimate> estimateCalibration(std::span<const Observation> observations,
                                     const FitOptions& options = {},
                                     const HeldParameters& held = kFitAll);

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
/// Plus model_error_g² (the per-pose model error, FitOptions::pose_model_error_g).
double residualVariance(const Calibration& c, const Observation& o, double fallback_sigma_g,
                        double model_error_g = 0.0);

/// Parameter covariance (Jᵀ W J)⁻¹ at a calibration, W = diag(1/var r_i). At the true
/// parameters this is the Cramér–Rao lower bound for the design and noise. Held parameters
/// have zero rows and columns (the inverse is of the free block).
Result<Mat9> parameterCovariance(const Calibration& c, std::span<const Observation> obs,
                                 double fallback_sigma_g, const HeldParameters& held = kFitAll,
                                 double model_error_g = 0.0);

/// Cramér–Rao lower bound on the nine parameters for a sensor `truth` held at the true gravity
/// directions of a design, each pose's mean carrying noise σ per axis (g): the inverse Fisher
/// information (JᵀWJ)⁻¹ at the truth. No unbiased estimator does better.
Result<Mat9> cramerRaoBound(const Calibration& truth, std::span<const Vec3> directions,
                            double sigma_g);

/// Fits the model to observations. Holds options.held, or (nullopt) the cross-axis terms the
/// design does not determine (identifiableSubModel). Refuses a design that does not identify
/// every offset and scale, or the free parameters of an explicit held set (with the reason
/// from describeRankDeficiency), a non-ellipsoid, or a diverging refinement.
Result<FitResult> fitCalibration(std::span<const Observation> observations,
                                 const FitOptions& options = {});

/// MSE (g²) and mean absolute error (mg) of |a| − 1 over vectors.
struct NormError {
  double mse_g2 = 0.0;
  double mean_abs_mg = 0.0;
};
NormError normError(std::span<const Vec3> a);

}  // namespace icocal
