#include "core/model/outliers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

namespace icocal {
namespace {

/// Continued fraction of the regularised incomplete beta function I_x(a, b) (DLMF 8.17.22),
/// evaluated by the modified Lentz method; converges fast for x < (a + 1)/(a + b + 2).
double betaContinuedFraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300;
  double c = 1.0;
  double d = 1.0 - (a + b) * x / (a + 1.0);
  if (std::abs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double f = d;
  for (int m = 1; m <= 500; ++m) {
    const double mm = static_cast<double>(m);
    // Even step: d_{2m} = m (b − m) x / ((a + 2m − 1)(a + 2m)).
    double num = mm * (b - mm) * x / ((a + 2 * mm - 1) * (a + 2 * mm));
    d = 1.0 + num * d;
    c = 1.0 + num / c;
    if (std::abs(d) < kTiny) d = kTiny;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    f *= c * d;
    // Odd step: d_{2m+1} = −(a + m)(a + b + m) x / ((a + 2m)(a + 2m + 1)).
    num = -(a + mm) * (a + b + mm) * x / ((a + 2 * mm) * (a + 2 * mm + 1));
    d = 1.0 + num * d;
    c = 1.0 + num / c;
    if (std::abs(d) < kTiny) d = kTiny;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = c * d;
    f *= delta;
    if (std::abs(delta - 1.0) < 1e-15) break;
  }
  return f;
}

/// Regularised incomplete beta I_x(a, b).
double incompleteBeta(double a, double b, double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  const double log_front =
      std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  if (x < (a + 1.0) / (a + b + 2.0))
    return std::exp(log_front) * betaContinuedFraction(a, b, x) / a;
  return 1.0 - std::exp(log_front) * betaContinuedFraction(b, a, 1.0 - x) / b;
}

}  // namespace

double studentTUpperTail(double t, double nu) {
  if (std::isinf(nu)) return 0.5 * std::erfc(t / std::sqrt(2.0));
  // P(|T| > t) = I_{ν/(ν+t²)}(ν/2, 1/2).
  const double two_sided = incompleteBeta(nu / 2.0, 0.5, nu / (nu + t * t));
  return t >= 0 ? 0.5 * two_sided : 1.0 - 0.5 * two_sided;
}

double studentTQuantileUpper(double p, double nu) {
  double lo = 0.0, hi = 1.0;
  while (studentTUpperTail(hi, nu) > p && hi < 1e6) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (studentTUpperTail(mid, nu) > p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

namespace {

/// The statistics of every pose in `active` under calibration c (indices into obs).
void studentise(std::span<const Observation> obs, const std::vector<std::size_t>& active,
                const Calibration& c, const FitOptions& fo, const OutlierOptions& oo,
                std::vector<PoseCheck>& out, double& t_dof, int& dof) {
  std::vector<int> free;
  for (int k = 0; k < kParameterCount; ++k)
    if (!fo.held.value_or(kFitAll)[k]) free.push_back(k);
  const int m = static_cast<int>(free.size());
  const int n = static_cast<int>(active.size());
  Eigen::MatrixXd z(n, m);
  Eigen::VectorXd e(n);
  Params j;
  for (int i = 0; i < n; ++i) {
    const Observation& o = obs[active[static_cast<std::size_t>(i)]];
    PoseCheck& p = out[active[static_cast<std::size_t>(i)]];
    p.residual_g = geometricResidual(c, o.mean, &j);
    p.sigma_g = std::sqrt(residualVariance(c, o, fo.fallback_sigma_g, fo.pose_model_error_g));
    for (int k = 0; k < m; ++k) z(i, k) = j(free[static_cast<std::size_t>(k)]) / p.sigma_g;
    e(i) = p.residual_g / p.sigma_g;
  }
  dof = n - m;
  // Standardised residual projector R = I − Z (ZᵀZ)⁻¹ Zᵀ, from a thin QR of Z.
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(z);
  const Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(n, m);
  const Eigen::MatrixXd r = Eigen::MatrixXd::Identity(n, n) - q * q.transpose();
  const double chi2 = e.squaredNorm();
  t_dof = oo.prior_dof + dof - 1;
  for (int i = 0; i < n; ++i) {
    PoseCheck& p = out[active[static_cast<std::size_t>(i)]];
    const double one_minus_h = r(i, i);
    p.leverage = 1.0 - one_minus_h;
    p.twin = -1;
    p.tied.clear();
    p.checkable = one_minus_h > 1e-6 && dof >= 1;
    if (!p.checkable) {
      p.deleted_residual_g = NAN;
      p.t = 0.0;
      continue;
    }
    p.deleted_residual_g = p.residual_g / one_minus_h;
    // χ² of the fit without pose i (exact for the linearised model), then the scale.
    const double chi2_deleted = std::max(0.0, chi2 - e(i) * e(i) / one_minus_h);
    const double s2 = (oo.prior_dof + chi2_deleted) / t_dof;
    p.t = e(i) / std::sqrt(s2 * one_minus_h);
    for (int k = 0; k < n; ++k) {
      if (k == i || r(k, k) <= 1e-6) continue;
      if (std::abs(r(i, k)) / std::sqrt(one_minus_h * r(k, k)) >= oo.twin_correlation)
        p.tied.push_back(active[static_cast<std::size_t>(k)]);
    }
    if (p.tied.size() == 1) p.twin = static_cast<int>(p.tied.front());
  }
}

}  // namespace

OutlierReport checkOutliers(std::span<const Observation> observations, const FitResult& fit,
                            const FitOptions& fit_options, const OutlierOptions& options) {
  OutlierReport report;
  const std::size_t n = observations.size();
  report.poses.assign(n, PoseCheck{});
  report.dof = fit.dof;
  FitOptions fo = fit_options;
  fo.held = fit.held;
  std::vector<std::size_t> active(n);
  for (std::size_t i = 0; i < n; ++i) active[i] = i;
  Calibration c = fit.calibration;
  if (fit.dof < 1) {
    report.more_poses_needed = 1 - fit.dof;
    studentise(observations, active, c, fo, options, report.poses, report.t_dof, report.dof);
    report.dof = fit.dof;
    return report;
  }
  report.tested = true;
  for (;;) {
    int dof = 0;
    studentise(observations, active, c, fo, options, report.poses, report.t_dof, dof);
    if (active.size() == n) report.dof = dof;
    std::size_t checkable = 0;
    for (std::size_t i : active) checkable += report.poses[i].checkable ? 1 : 0;
    if (checkable == 0) break;
    // Bonferroni over the poses of the session, two-sided.
    const double crit =
        studentTQuantileUpper(options.family_alpha / (2.0 * static_cast<double>(n)), report.t_dof);
    if (active.size() == n) report.critical_t = crit;
    std::size_t worst = n;
    double worst_t = 0.0;
    for (std::size_t i : active) {
      const PoseCheck& p = report.poses[i];
      if (p.checkable && std::abs(p.t) > worst_t) worst_t = std::abs(p.t), worst = i;
    }
    if (worst == n || worst_t <= crit) break;
    if (report.poses[worst].tied.size() >= 2) {
      report.undecided = report.poses[worst].tied;
      report.undecided.push_back(worst);
      std::sort(report.undecided.begin(), report.undecided.end());
      break;
    }
    report.poses[worst].outlier = true;
    report.outliers.push_back(worst);
    active.erase(std::find(active.begin(), active.end(), worst));
    if (dof - 1 < 1) break;  // no residual left to check the rest
    std::vector<Observation> rest;
    for (std::size_t i : active) rest.push_back(observations[i]);
    auto refit = estimateCalibration(rest, fo, fit.held);
    if (!refit) break;
    c = refit->calibration;
  }
  return report;
}

}  // namespace icocal
