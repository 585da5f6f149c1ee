#include "core/model/fit.hpp"

#include <algorithm>
#include <cmath>
#include <locale>
#include <sstream>

#include <Eigen/Dense>

namespace icocal {
namespace {

using Vec9 = Params;

/// Symmetric positive square root of an SPD matrix (eigen-decomposition).
Mat3 sqrtSpd(const Mat3& q) {
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(q);
  return eig.eigenvectors() * eig.eigenvalues().cwiseSqrt().asDiagonal() *
         eig.eigenvectors().transpose();
}

bool finite(const Observation& o) {
  return o.mean.allFinite() && o.covariance.allFinite();
}

std::vector<Vec3> means(std::span<const Observation> obs) {
  std::vector<Vec3> v;
  v.reserve(obs.size());
  for (const Observation& o : obs) v.push_back(o.mean);
  return v;
}

std::string rankError(std::span<const Vec3> v) {
  std::string why = describeRankDeficiency(v);
  if (why.empty())
    why = "The poses do not identify all 9 parameters; add poses at the icosahedron targets.";
  return why;
}

/// Params index → index of the regressor term f(v) that mainly determines it.
constexpr int kRegressorOf[kParameterCount] = {3, 6, 7, 4, 8, 5, 0, 1, 2};
/// Diagonal of M⁻¹ for the icosahedron by regressor term (docs/method.md): 3 (linear),
/// 6 (squares), 15 (products).
constexpr double kIcosahedronInverseDiagonal[kParameterCount] = {3, 3, 3, 6, 6, 6, 15, 15, 15};

bool onlyCrossAxis(const HeldParameters& held) {
  for (int k = 0; k < kParameterCount; ++k)
    if (held[k] && !kHoldCrossAxis[k]) return false;
  return true;
}

int freeCount(const HeldParameters& held) {
  return static_cast<int>(std::count(held.begin(), held.end(), false));
}

/// Regressor terms left out of the linear regression for a held set.
std::array<bool, kParameterCount> droppedTerms(const HeldParameters& held) {
  std::array<bool, kParameterCount> drop{};
  for (int k = 0; k < kParameterCount; ++k) drop[kRegressorOf[k]] = held[k];
  return drop;
}

/// Least squares of Xβ = 1 over the kept regressor terms (dropped ones are 0 in β). Refuses
/// a rank-deficient kept block.
Result<Regressor> reducedRegression(std::span<const Vec3> v,
                                    const std::array<bool, kParameterCount>& drop) {
  std::vector<int> keep;
  for (int k = 0; k < kParameterCount; ++k)
    if (!drop[k]) keep.push_back(k);
  const int m = static_cast<int>(keep.size());
  if (v.size() < keep.size()) return Error{rankError(v)};
  Eigen::MatrixXd xtx = Eigen::MatrixXd::Zero(m, m);
  Eigen::VectorXd xty = Eigen::VectorXd::Zero(m);
  Eigen::VectorXd f(m);
  for (const Vec3& x : v) {
    const Regressor full = regressor(x);
    for (int i = 0; i < m; ++i) f(i) = full(keep[i]);
    xtx.selfadjointView<Eigen::Lower>().rankUpdate(f);
    xty += f;
  }
  xtx.triangularView<Eigen::StrictlyUpper>() = xtx.transpose();
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(xtx);
  const Eigen::VectorXd d = ldlt.vectorD();
  const double largest = d.cwiseAbs().maxCoeff();
  if (ldlt.info() != Eigen::Success || !(largest > 0) || d.minCoeff() <= 1e-10 * largest)
    return Error{rankError(v)};
  const Eigen::VectorXd b = ldlt.solve(xty);
  if (!b.allFinite()) return Error{"The linear regression produced non-finite values."};
  Regressor beta = Regressor::Zero();
  for (int i = 0; i < m; ++i) beta(keep[i]) = b(i);
  return beta;
}

/// The free block of a 9×9 symmetric matrix, inverted and put back (held rows/columns 0).
/// Fails when the block is singular relative to its largest eigenvalue.
std::optional<Mat9> invertFree(const Mat9& a, const HeldParameters& held, double tolerance) {
  std::vector<int> keep;
  for (int k = 0; k < kParameterCount; ++k)
    if (!held[k]) keep.push_back(k);
  const int m = static_cast<int>(keep.size());
  Eigen::MatrixXd block(m, m);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) block(i, j) = a(keep[i], keep[j]);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(block);
  if (m == 0) return Mat9::Zero();
  const double largest = eig.eigenvalues().cwiseAbs().maxCoeff();
  if (!(largest > 0) || eig.eigenvalues()(0) <= tolerance * largest) return std::nullopt;
  const Eigen::MatrixXd inv = eig.eigenvectors() * eig.eigenvalues().cwiseInverse().asDiagonal() *
                              eig.eigenvectors().transpose();
  Mat9 out = Mat9::Zero();
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) out(keep[i], keep[j]) = inv(i, j);
  return out;
}

/// M of the directions permuted into Params order (row k = the term of parameter k).
Mat9 momentInParamOrder(std::span<const Vec3> directions) {
  std::vector<Vec3> unit;
  unit.reserve(directions.size());
  for (const Vec3& d : directions) unit.push_back(d.normalized());
  const Mat9 m = momentMatrix(unit);
  Mat9 p;
  for (int i = 0; i < kParameterCount; ++i)
    for (int j = 0; j < kParameterCount; ++j) p(i, j) = m(kRegressorOf[i], kRegressorOf[j]);
  return p;
}

Result<Estimate> recursiveEstimate(std::span<const Vec3> v, const FitOptions& options,
                                   const std::array<bool, kParameterCount>& drop) {
  // Eq. 30–35: refit on the corrected readings until the correction is the identity, while
  // composing the total affine map A = T v + t; then take its symmetric representative.
  std::vector<Vec3> w(v.begin(), v.end());
  Mat3 T = Mat3::Identity();
  Vec3 t = Vec3::Zero();
  const double tolerance = std::max(options.tolerance, 1e-13);
  for (int it = 1; it <= options.max_iterations; ++it) {
    auto beta = reducedRegression(w, drop);
    if (!beta) return beta.error();
    auto step = approximateFromBeta(*beta);
    if (!step) return step.error();
    for (Vec3& x : w) x = step->apply(x);
    T = step->S * T;
    t = step->S * (t + step->O);
    const double change =
        std::max(step->O.cwiseAbs().maxCoeff(), (step->S - Mat3::Identity()).cwiseAbs().maxCoeff());
    if (!std::isfinite(change))
      return Error{
          "The recursive fit diverged (non-finite step); use --method closed or geometric."};
    if (change < tolerance) return Estimate{canonicalForm(T, t), it};
  }
  return Error{"The recursive fit did not converge in " + std::to_string(options.max_iterations) +
               " iterations; the readings may be far from calibrated (check --scale) — try "
               "--method closed or geometric."};
}

Result<Calibration> closedFormEstimate(std::span<const Vec3> v,
                                       const std::array<bool, kParameterCount>& drop) {
  auto beta = reducedRegression(v, drop);
  if (!beta) return beta.error();
  return exactFromBeta(*beta);
}

/// Weights 1/var(r_i) at a calibration.
std::vector<double> residualWeights(const Calibration& c, std::span<const Observation> obs,
                                    double fallback_sigma_g, double model_error_g) {
  std::vector<double> w;
  w.reserve(obs.size());
  for (const Observation& o : obs)
    w.push_back(1.0 / residualVariance(c, o, fallback_sigma_g, model_error_g));
  return w;
}

struct NormalEquations {
  Mat9 jtj = Mat9::Zero();
  Vec9 jtr = Vec9::Zero();
  double cost = 0.0;
};

NormalEquations normalEquations(const Calibration& c, std::span<const Observation> obs,
                                std::span<const double> weights) {
  NormalEquations ne;
  Params j;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const double r = geometricResidual(c, obs[i].mean, &j);
    ne.jtj.selfadjointView<Eigen::Lower>().rankUpdate(j, weights[i]);
    ne.jtr += weights[i] * r * j;
    ne.cost += weights[i] * r * r;
  }
  ne.jtj.triangularView<Eigen::StrictlyUpper>() = ne.jtj.transpose();
  return ne;
}

double weightedCost(const Calibration& c, std::span<const Observation> obs,
                    std::span<const double> weights) {
  double cost = 0.0;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const double r = geometricResidual(c, obs[i].mean);
    cost += weights[i] * r * r;
  }
  return cost;
}

/// Levenberg–Marquardt on Σ w_i r_i², weights fixed. Returns iterations used.
/// Held parameters do not move (their rows of the normal equations are the identity).
Result<int> levenbergMarquardt(Calibration& c, std::span<const Observation> obs,
                               std::span<const double> weights, const FitOptions& options,
                               const HeldParameters& held) {
  double lambda = 1e-6;
  for (int it = 1; it <= options.max_iterations; ++it) {
    NormalEquations ne = normalEquations(c, obs, weights);
    for (int k = 0; k < kParameterCount; ++k) {
      if (!held[k]) continue;
      ne.jtj.row(k).setZero();
      ne.jtj.col(k).setZero();
      ne.jtj(k, k) = 1.0;
      ne.jtr(k) = 0.0;
    }
    if (!std::isfinite(ne.cost))
      return Error{"The geometric refinement diverged (non-finite cost)."};
    const Params p = c.toParams();
    bool stepped = false;
    for (int tries = 0; tries < 30 && !stepped; ++tries) {
      Mat9 a = ne.jtj;
      a.diagonal() += lambda * ne.jtj.diagonal().cwiseMax(1e-12);
      const Params delta = a.ldlt().solve(-ne.jtr);
      if (!delta.allFinite()) return Error{"The geometric refinement diverged (singular system)."};
      const Calibration trial = Calibration::fromParams(p + delta);
      const double cost = weightedCost(trial, obs, weights);
      if (cost <= ne.cost) {
        c = trial;
        lambda = std::max(lambda * 0.1, 1e-12);
        stepped = true;
        if (delta.norm() <= options.tolerance * (p.norm() + options.tolerance) ||
            ne.cost - cost <= 1e-15 * ne.cost)
          return it;
      } else {
        lambda *= 10.0;
      }
    }
    if (!stepped) return it;  // no descent direction left: at the minimum to rounding
  }
  return Error{"The geometric refinement did not converge in " +
               std::to_string(options.max_iterations) +
               " iterations; the poses may not be static or the units may be wrong (--scale)."};
}

}  // namespace

std::string_view toString(FitMethod m) {
  switch (m) {
    case FitMethod::kGeometric:
      return "geometric";
    case FitMethod::kClosedForm:
      return "closed";
    case FitMethod::kRecursive:
      return "recursive";
  }
  return "?";
}

std::string modelName(const HeldParameters& held) {
  if (held == kFitAll) return "symmetric-9";
  if (held == kHoldCrossAxis) return "offset-scale-6";
  return "symmetric-9-held-" + std::to_string(kParameterCount - freeCount(held));
}

std::vector<std::string> heldNames(const HeldParameters& held) {
  std::vector<std::string> names;
  for (int k = 0; k < kParameterCount; ++k)
    if (held[k]) names.emplace_back(kParameterNames[k]);
  return names;
}

std::optional<HeldParameters> heldForModel(std::string_view name) {
  if (name == "symmetric-9") return kFitAll;
  if (name == "offset-scale-6") return kHoldCrossAxis;
  return std::nullopt;
}

Params varianceInflation(std::span<const Vec3> directions, const HeldParameters& held) {
  Params vif = Params::Constant(INFINITY);
  for (int k = 0; k < kParameterCount; ++k)
    if (held[k]) vif(k) = 0.0;
  if (directions.empty()) return vif;
  const auto inv = invertFree(momentInParamOrder(directions), held, 1e-10);
  if (!inv) return vif;
  for (int k = 0; k < kParameterCount; ++k)
    if (!held[k]) vif(k) = (*inv)(k, k) / kIcosahedronInverseDiagonal[kRegressorOf[k]];
  return vif;
}

Result<HeldParameters> identifiableSubModel(std::span<const Vec3> directions,
                                            const SubModelOptions& options) {
  // The rank test of designRank (eigenvalues below 1e-5 of the largest are zero) on the free
  // block, then the variance inflation of each free cross-axis term. Fewest held first; of
  // equally many, the smallest worst inflation.
  const int cross[3] = {1, 2, 4};
  const Mat9 m = momentInParamOrder(directions);
  std::optional<HeldParameters> best;
  int best_held = 4;
  double best_worst = INFINITY;
  for (int mask = 0; mask < 8; ++mask) {
    HeldParameters held{};
    int count = 0;
    for (int b = 0; b < 3; ++b)
      if (mask & (1 << b)) held[cross[b]] = true, ++count;
    if (count > best_held || directions.size() < static_cast<std::size_t>(freeCount(held)))
      continue;
    const auto inv = invertFree(m, held, 1e-5);
    if (!inv) continue;
    double worst = 0.0;
    for (int c : cross)
      if (!held[c]) worst = std::max(worst, (*inv)(c, c) / kIcosahedronInverseDiagonal[6]);
    if (worst > options.max_variance_inflation) continue;
    if (count < best_held || worst < best_worst) best = held, best_held = count, best_worst = worst;
  }
  if (!best) {
    if (directions.size() < static_cast<std::size_t>(kParameterCount - 3))
      return Error{rankError(directions)};
    // Not even offsets and scales: name those in the null space of their block.
    const Eigen::Matrix<double, 6, 6> block = [&] {
      const int keep[6] = {0, 3, 5, 6, 7, 8};
      Eigen::Matrix<double, 6, 6> b;
      for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j) b(i, j) = m(keep[i], keep[j]);
      return b;
    }();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(block);
    const double largest = eig.eigenvalues().cwiseAbs().maxCoeff();
    const char* names[6] = {"Sxx", "Syy", "Szz", "Ox", "Oy", "Oz"};
    std::string missing;
    int count = 0;
    for (int i = 0; i < 6; ++i) {
      double weight = 0.0;
      for (int k = 0; k < 6; ++k)
        if (eig.eigenvalues()(k) <= 1e-5 * largest)
          weight += eig.eigenvectors()(i, k) * eig.eigenvectors()(i, k);
      if (weight > 0.25) missing += (missing.empty() ? "" : ", ") + std::string(names[i]), ++count;
    }
    if (missing.empty()) return Error{rankError(directions)};
    return Error{"The " + std::to_string(directions.size()) + " poses do not determine " + missing +
                 ", even with the cross-axis terms held at 0: each axis must point " +
                 "both up and down (or be tilted well away from level) in some poses. Add poses "
                 "at the 12 icosahedron targets."};
  }
  return *best;
}

std::optional<FitMethod> parseFitMethod(std::string_view name) {
  if (name == "geometric") return FitMethod::kGeometric;
  if (name == "closed") return FitMethod::kClosedForm;
  if (name == "recursive") return FitMethod::kRecursive;
  return std::nullopt;
}

Result<Regressor> linearRegression(std::span<const Vec3> v) {
  if (v.size() < static_cast<std::size_t>(kParameterCount)) return Error{rankError(v)};
  Mat9 xtx = Mat9::Zero();
  Regressor xty = Regressor::Zero();
  for (const Vec3& x : v) {
    const Regressor f = regressor(x);
    xtx.selfadjointView<Eigen::Lower>().rankUpdate(f);
    xty += f;
  }
  xtx.triangularView<Eigen::StrictlyUpper>() = xtx.transpose();
  // A pivoted LDLT both solves and reveals rank: a pivot that vanishes relative to the
  // largest means a direction of β the poses never excite.
  const Eigen::LDLT<Mat9> ldlt(xtx);
  const auto d = ldlt.vectorD();
  const double largest = d.cwiseAbs().maxCoeff();
  if (ldlt.info() != Eigen::Success || !(largest > 0) || d.minCoeff() <= 1e-10 * largest)
    return Error{rankError(v)};
  const Regressor beta = ldlt.solve(xty);
  if (!beta.allFinite()) return Error{"The linear regression produced non-finite values."};
  return beta;
}

Result<Calibration> approximateFromBeta(const Regressor& beta) {
  // Eq. 15: S_ii = sqrt(β_ii), O_i = β_i / (2 β_ii), S_ij = β_ij / (2 (S_ii + S_jj)).
  if (!(beta(3) > 0 && beta(4) > 0 && beta(5) > 0))
    return Error{
        "The data do not lie on an ellipsoid (a square term of the regression is not "
        "positive): check that the poses were static and the units are right."};
  Calibration c;
  for (int i = 0; i < 3; ++i) {
    c.S(i, i) = std::sqrt(beta(3 + i));
    c.O(i) = beta(i) / (2.0 * beta(3 + i));
  }
  const int pair[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  for (int k = 0; k < 3; ++k) {
    const int i = pair[k][0], j = pair[k][1];
    c.S(i, j) = c.S(j, i) = beta(6 + k) / (2.0 * (c.S(i, i) + c.S(j, j)));
  }
  return c;
}

Result<Calibration> exactFromBeta(const Regressor& beta) {
  // |S(V+O)|² = (V+O)ᵀQ(V+O) = 1 ⇔ VᵀQ'V + b'ᵀV = 1 with Q' = Q/(1−OᵀQO), b' = 2Q'O.
  Mat3 qp;
  qp << beta(3), beta(6) / 2, beta(7) / 2,  //
      beta(6) / 2, beta(4), beta(8) / 2,    //
      beta(7) / 2, beta(8) / 2, beta(5);
  const Vec3 bp(beta(0), beta(1), beta(2));
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(qp);
  if (!(eig.eigenvalues().minCoeff() > 0))
    return Error{
        "The data do not lie on an ellipsoid (the fitted quadric Q' is not positive "
        "definite): check that the device was still in each pose and that the input "
        "units are right (--scale)."};
  Calibration c;
  c.O = 0.5 * qp.ldlt().solve(bp);
  const double s = c.O.dot(qp * c.O);
  c.S = sqrtSpd(qp / (1.0 + s));
  return c;
}

Calibration canonicalForm(const Mat3& T, const Vec3& t) {
  // T = R P with P = V Σ Vᵀ from T = U Σ Vᵀ; |R x| = |x| so A' = Rᵀ A = P (v + T⁻¹ t).
  const Eigen::JacobiSVD<Mat3> svd(T, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Calibration c;
  c.S = svd.matrixV() * svd.singularValues().asDiagonal() * svd.matrixV().transpose();
  c.S = 0.5 * (c.S + c.S.transpose());
  c.O = T.fullPivLu().solve(t);
  return c;
}

double geometricResidual(const Calibration& c, const Vec3& v, Params* jacobian) {
  const Vec3 w = v + c.O;
  const Vec3 a = c.S * w;
  const double norm = a.norm();
  if (jacobian) {
    // r = |A| − 1, A = S w: ∂r/∂S_jk = u_j w_k + u_k w_j (j<k), ∂r/∂S_jj = u_j w_j, ∂r/∂O = S u.
    const Vec3 u = a / norm;
    Params& j = *jacobian;
    j(0) = u(0) * w(0);
    j(1) = u(0) * w(1) + u(1) * w(0);
    j(2) = u(0) * w(2) + u(2) * w(0);
    j(3) = u(1) * w(1);
    j(4) = u(1) * w(2) + u(2) * w(1);
    j(5) = u(2) * w(2);
    j.tail<3>() = c.S.transpose() * u;
  }
  return norm - 1.0;
}

double residualVariance(const Calibration& c, const Observation& o, double fallback_sigma_g,
                        double model_error_g) {
  const Vec3 a = c.apply(o.mean);
  const Vec3 u = a / a.norm();
  const Vec3 su = c.S.transpose() * u;
  double var = su.dot(o.covariance * su);
  if (!(var > 0) || !std::isfinite(var)) {
    const double n = static_cast<double>(std::max<std::size_t>(o.samples, 1));
    var = su.squaredNorm() * fallback_sigma_g * fallback_sigma_g / n;
  }
  return var + model_error_g * model_error_g;
}

Result<Mat9> parameterCovariance(const Calibration& c, std::span<const Observation> obs,
                                 double fallback_sigma_g, const HeldParameters& held,
                                 double model_error_g) {
  const std::vector<double> w = residualWeights(c, obs, fallback_sigma_g, model_error_g);
  const NormalEquations ne = normalEquations(c, obs, w);
  auto inv = invertFree(ne.jtj, held, 1e-12);
  if (!inv)
    return Error{"The Fisher information of the poses is singular: " + rankError(means(obs))};
  return *inv;
}

Result<Mat9> cramerRaoBound(const Calibration& truth, std::span<const Vec3> directions,
                            double sigma_g) {
  // The reading that gives A = a exactly: V = S⁻¹ a − O.
  const Mat3 s_inv = truth.S.inverse();
  std::vector<Observation> poses;
  poses.reserve(directions.size());
  for (const Vec3& a : directions) {
    Observation o;
    o.mean = s_inv * a.normalized() - truth.O;
    o.covariance = Mat3::Identity() * sigma_g * sigma_g;
    poses.push_back(o);
  }
  return parameterCovariance(truth, poses, sigma_g);
}

NormError normError(std::span<const Vec3> a) {
  NormError e;
  if (a.empty()) return e;
  for (const Vec3& x : a) {
    const double r = x.norm() - 1.0;
    e.mse_g2 += r * r;
    e.mean_abs_mg += std::abs(r);
  }
  e.mse_g2 /= static_cast<double>(a.size());
  e.mean_abs_mg *= 1000.0 / static_cast<double>(a.size());
  return e;
}

Result<Estimate> estimateCalibration(std::span<const Observation> observations,
                                     const FitOptions& options, const HeldParameters& held) {
  const std::vector<Vec3> v = means(observations);
  const auto drop = droppedTerms(held);
  const bool algebraic_ok = onlyCrossAxis(held) && (held == kFitAll || [&] {
                              const Params prior = options.prior.toParams();
                              for (int k = 0; k < kParameterCount; ++k)
                                if (held[k] && prior(k) != 0.0) return false;
                              return true;
                            }());
  if (options.method != FitMethod::kGeometric && !algebraic_ok)
    return Error{"The " + std::string(toString(options.method)) +
                 " method can hold only the cross-axis terms, at 0; use --method geometric."};
  switch (options.method) {
    case FitMethod::kRecursive:
      return recursiveEstimate(v, options, drop);
    case FitMethod::kClosedForm: {
      auto c = closedFormEstimate(v, drop);
      if (!c) return c.error();
      return Estimate{*c, 1};
    }
    case FitMethod::kGeometric: {
      auto start = closedFormEstimate(v, drop);
      if (!start) return start.error();
      // Held parameters start (and stay) at their prior.
      Params p = start->toParams();
      const Params prior = options.prior.toParams();
      for (int k = 0; k < kParameterCount; ++k)
        if (held[k]) p(k) = prior(k);
      Calibration c = Calibration::fromParams(p);
      // Weights from the start, refine, then once more with weights at the refined estimate.
      int iterations = 0;
      for (int pass = 0; pass < 2; ++pass) {
        const std::vector<double> w =
            residualWeights(c, observations, options.fallback_sigma_g, options.pose_model_error_g);
        auto used = levenbergMarquardt(c, observations, w, options, held);
        if (!used) return used.error();
        iterations += *used;
      }
      if (!(Eigen::SelfAdjointEigenSolver<Mat3>(c.S).eigenvalues().minCoeff() > 0))
        return Error{
            "The geometric refinement left a scale matrix that is not positive "
            "definite; the poses are not consistent with an accelerometer at rest."};
      return Estimate{c, iterations};
    }
  }
  return Error{"unknown fit method"};
}

Result<FitResult> fitCalibration(std::span<const Observation> observations,
                                 const FitOptions& options) {
  std::vector<Observation> usable;
  usable.reserve(observations.size());
  for (const Observation& o : observations)
    if (finite(o)) usable.push_back(o);

  FitResult r;
  r.method = options.method;
  r.rejected = observations.size() - usable.size();
  r.observations = usable.size();
  if (usable.size() < static_cast<std::size_t>(kParameterCount)) {
    std::string msg = rankError(means(usable));
    if (r.rejected) msg += " (" + std::to_string(r.rejected) + " rows with NaN/Inf were rejected.)";
    return Error{msg};
  }

  if (options.held) {
    r.held = *options.held;
    if (!invertFree(momentInParamOrder(means(usable)), r.held, 1e-5))
      return Error{"The poses do not identify the free parameters of the " + modelName(r.held) +
                   " model. " + rankError(means(usable))};
  } else {
    auto held = identifiableSubModel(means(usable), options.sub_model);
    if (!held) return held.error();
    r.held = *held;
  }
  r.model = modelName(r.held);
  const int free = freeCount(r.held);
  if (usable.size() < static_cast<std::size_t>(free)) return Error{rankError(means(usable))};
  auto estimate = estimateCalibration(usable, options, r.held);
  if (!estimate) return estimate.error();
  r.calibration = estimate->calibration;
  r.iterations = estimate->iterations;

  auto covariance = parameterCovariance(r.calibration, usable, options.fallback_sigma_g, r.held,
                                        options.pose_model_error_g);
  if (!covariance) return covariance.error();

  std::vector<Vec3> before = means(usable), after;
  after.reserve(usable.size());
  const std::vector<double> w =
      residualWeights(r.calibration, usable, options.fallback_sigma_g, options.pose_model_error_g);
  for (std::size_t i = 0; i < usable.size(); ++i) {
    after.push_back(r.calibration.apply(usable[i].mean));
    const double res = after.back().norm() - 1.0;
    r.residuals_g.push_back(res);
    r.chi2 += w[i] * res * res;
  }
  r.dof = static_cast<int>(usable.size()) - free;
  r.noise_from_residuals = std::none_of(
      usable.begin(), usable.end(), [](const Observation& o) { return o.covariance.trace() > 0; });
  if (r.dof > 0)
    r.covariance_scale = r.noise_from_residuals ? r.chi2 / r.dof : std::max(1.0, r.chi2 / r.dof);
  r.covariance = *covariance * r.covariance_scale;
  r.standard_errors = r.covariance.diagonal().cwiseSqrt();

  const NormError eb = normError(before), ea = normError(after);
  r.mse_before_g2 = eb.mse_g2, r.error_before_mg = eb.mean_abs_mg;
  r.mse_after_g2 = ea.mse_g2, r.error_after_mg = ea.mean_abs_mg;
  r.design = evaluateDesign(after);

  double mean_norm = 0.0;
  for (const Vec3& v : before) mean_norm += v.norm();
  mean_norm /= static_cast<double>(before.size());
  if (mean_norm < 0.5 || mean_norm > 2.0) {
    std::ostringstream msg;
    msg.imbue(std::locale::classic());  // a '.' whatever std::locale::global says
    msg << "The readings average |v| = " << mean_norm
        << " rather than about 1 g: are they in g? Give the device's units per g (--scale).";
    r.warnings.push_back(msg.str());
  }
  if (r.dof == 0)
    r.warnings.push_back("Exactly " + std::to_string(free) +
                         " poses for as many parameters: the fit interpolates them, so nothing "
                         "checks it. Capture all 12 targets.");
  if (!options.held && r.held != kFitAll) {
    std::string names;
    for (const std::string& n : heldNames(r.held)) names += (names.empty() ? "" : ", ") + n;
    r.warnings.push_back("Cross-axis terms not calibrated (" + names +
                         " held at 0): the poses lie too close to the axes to determine them. "
                         "Add tilted poses (the icosahedron targets) to calibrate them.");
  }
  return r;
}

}  // namespace icocal
