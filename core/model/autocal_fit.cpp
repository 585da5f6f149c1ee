#include "core/model/autocal_fit.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include <Eigen/Dense>

#include "core/model/fit.hpp"

namespace icocal {
namespace {

using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

/// Indices (into Params12) of the fitted parameters.
std::vector<int> freeParameters(const HeldParameters& held, bool temperature) {
  std::vector<int> free;
  for (int i = 0; i < kTemperatureParameterCount; ++i) {
    if (i < kParameterCount && held[static_cast<std::size_t>(i)]) continue;
    if (i >= kParameterCount && !temperature) continue;
    free.push_back(i);
  }
  return free;
}

/// Sets the held parameters of c to their prior (S = I, O = 0: cross-axis terms 0).
void holdAtPrior(TemperatureCalibration& c, const HeldParameters& held) {
  Params p = c.base.toParams();
  const Params prior = Calibration{}.toParams();
  for (int k = 0; k < kParameterCount; ++k)
    if (held[static_cast<std::size_t>(k)]) p(k) = prior(k);
  c.base = Calibration::fromParams(p);
}

/// Variance of an epoch's residual from its own sample noise: (Sᵀu)ᵀ diag(sd²/n) (Sᵀu).
double sampleVariance(const TemperatureCalibration& c, const StillEpoch& e, double t) {
  if (e.samples == 0) return 0.0;
  const Vec3 a = c.apply(e.mean, t);
  const Vec3 su = c.base.S.transpose() * (a / a.norm());
  const Vec3 var = e.sd.cwiseAbs2() / static_cast<double>(e.samples);
  const double v = su.cwiseAbs2().dot(var);
  return std::isfinite(v) ? v : 0.0;
}

struct Weights {
  std::vector<double> var;    ///< τ² + σ_i²
  std::vector<double> omega;  ///< Huber/IRLS weight ψ(z)/z
  std::vector<double> z;
  double scale = 0.0;  ///< robust SD of the residuals
  double tau2 = 0.0;
};

Weights computeWeights(const TemperatureCalibration& c, std::span<const StillEpoch> e,
                       std::span<const double> temps, double g, const AutocalOptions& o,
                       bool reject) {
  Weights w;
  const std::size_t n = e.size();
  w.var.resize(n);
  w.omega.resize(n);
  w.z.resize(n);
  std::vector<double> abs_r(n), sigma2(n);
  for (std::size_t i = 0; i < n; ++i) {
    abs_r[i] = std::abs(temperatureResidual(c, e[i].mean, temps[i], g));
    sigma2[i] = sampleVariance(c, e[i], temps[i]);
  }
  // MAD about zero: a calibrated sensor's residuals centre on 0 and most epochs are clean.
  w.scale = 1.4826 * median(abs_r);
  const double floor = 1e-5;  // 0.01 mg: keeps the weights finite for a perfect fit
  w.tau2 = std::max(w.scale * w.scale - median(sigma2), floor * floor);
  for (std::size_t i = 0; i < n; ++i) {
    w.var[i] = w.tau2 + sigma2[i];
    const double z = abs_r[i] / std::sqrt(w.var[i]);
    w.z[i] = z;
    w.omega[i] = z <= o.huber_c ? 1.0 : o.huber_c / z;
    if (reject && z > o.reject_z) w.omega[i] = 0.0;
  }
  return w;
}

struct System {
  MatX h;
  VecX g;
  double cost = 0.0;
};

System normalSystem(const TemperatureCalibration& c, std::span<const StillEpoch> e,
                    std::span<const double> temps, double g, const Weights& w,
                    const std::vector<int>& free) {
  const int p = static_cast<int>(free.size());
  System s{MatX::Zero(p, p), VecX::Zero(p), 0.0};
  Params12 j;
  VecX jf(p);
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (w.omega[i] == 0.0) continue;
    const double r = temperatureResidual(c, e[i].mean, temps[i], g, &j);
    for (int k = 0; k < p; ++k) jf(k) = j(free[k]);
    const double wi = w.omega[i] / w.var[i];
    s.h.selfadjointView<Eigen::Lower>().rankUpdate(jf, wi);
    s.g += wi * r * jf;
    s.cost += wi * r * r;
  }
  s.h.triangularView<Eigen::StrictlyUpper>() = s.h.transpose();
  return s;
}

double weightedCost(const TemperatureCalibration& c, std::span<const StillEpoch> e,
                    std::span<const double> temps, double g, const Weights& w) {
  double cost = 0.0;
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (w.omega[i] == 0.0) continue;
    const double r = temperatureResidual(c, e[i].mean, temps[i], g);
    cost += w.omega[i] / w.var[i] * r * r;
  }
  return cost;
}

/// Names the parameters that the eigenvector of the smallest eigenvalue of the (correlation-
/// scaled) information loads on: those are what the epochs do not determine.
std::string undetermined(const MatX& h, const std::vector<int>& free, double* ratio) {
  const VecX d = h.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const MatX corr = d.asDiagonal() * h * d.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<MatX> eig(corr);
  *ratio = eig.eigenvalues()(0) / std::max(eig.eigenvalues().maxCoeff(), 1e-300);
  std::string names;
  const VecX v = eig.eigenvectors().col(0);
  for (int k = 0; k < static_cast<int>(free.size()); ++k)
    if (std::abs(v(k)) > 0.3) {
      if (!names.empty()) names += ", ";
      names += kTemperatureParameterNames[free[k]];
    }
  return names;
}

}  // namespace

Vec3 TemperatureCalibration::apply(const Vec3& v, double t) const {
  if (!uses_temperature || !std::isfinite(t)) return base.apply(v);
  return base.S * (v + base.O + K * (t - reference_c));
}

Params12 TemperatureCalibration::toParams() const {
  Params12 p;
  p.head<9>() = base.toParams();
  p.tail<3>() = K;
  return p;
}

TemperatureCalibration TemperatureCalibration::fromParams(const Params12& p, double reference_c,
                                                          bool uses_t) {
  TemperatureCalibration c;
  c.base = Calibration::fromParams(p.head<9>());
  c.K = p.tail<3>();
  c.reference_c = reference_c;
  c.uses_temperature = uses_t;
  return c;
}

std::vector<std::string> AutocalFit::heldParameterNames() const {
  std::vector<std::string> names = heldNames(held);
  if (!calibration.uses_temperature)
    for (int k = kParameterCount; k < kTemperatureParameterCount; ++k)
      names.emplace_back(kTemperatureParameterNames[k]);
  return names;
}

bool AutocalFit::isHeld(int k) const {
  if (k < kParameterCount) return held[static_cast<std::size_t>(k)];
  return !calibration.uses_temperature;
}

std::optional<TemperatureMode> parseTemperatureMode(std::string_view name) {
  if (name == "auto") return TemperatureMode::kAuto;
  if (name == "on") return TemperatureMode::kOn;
  if (name == "off") return TemperatureMode::kOff;
  return std::nullopt;
}

double temperatureResidual(const TemperatureCalibration& c, const Vec3& v, double t, double g,
                           Params12* jacobian) {
  const double dt = c.uses_temperature ? t - c.reference_c : 0.0;
  // The 9-parameter residual of v + K dT; ∂r/∂K_i = ∂r/∂O_i · dT.
  Params nine;
  const double r = geometricResidual(c.base, v + c.K * dt, jacobian ? &nine : nullptr);
  if (jacobian) {
    jacobian->head<9>() = nine;
    jacobian->tail<3>() = nine.segment<3>(6) * dt;
  }
  return r - (g - 1.0);
}

Result<AutocalFit> fitAutocalibration(std::span<const StillEpoch> all,
                                      const AutocalOptions& options) {
  AutocalFit fit;
  std::vector<StillEpoch> epochs;
  epochs.reserve(all.size());
  for (const StillEpoch& e : all)
    if (e.mean.allFinite() && e.sd.allFinite()) epochs.push_back(e);
  fit.epochs = epochs.size();
  const double g = options.gravity_norm;
  if (!(g > 0) || !std::isfinite(g))
    return Error{"The gravity norm must be a positive number (1 for output in local g)."};
  if (epochs.empty()) return Error{"No non-movement data: no still epoch to calibrate from."};

  // Temperature term: in or out (the sub-model logic for K).
  const bool all_t = std::all_of(epochs.begin(), epochs.end(),
                                 [](const StillEpoch& e) { return std::isfinite(e.temperature); });
  double t_mean = 0.0, t_sd = 0.0;
  if (all_t) {
    for (const StillEpoch& e : epochs) t_mean += e.temperature;
    t_mean /= static_cast<double>(epochs.size());
    for (const StillEpoch& e : epochs) t_sd += (e.temperature - t_mean) * (e.temperature - t_mean);
    t_sd = std::sqrt(t_sd / static_cast<double>(epochs.size()));
  }
  bool use_t = false;
  std::ostringstream why;
  why.precision(3);
  if (options.temperature == TemperatureMode::kOff) {
    why << "temperature term off (--temperature off)";
  } else if (!all_t) {
    if (options.temperature == TemperatureMode::kOn)
      return Error{
          "--temperature on, but the recording gives no temperature for some or all still "
          "epochs: use --temperature auto or off."};
    why << "no temperature term: the device gives no temperature";
  } else if (options.temperature == TemperatureMode::kAuto && t_sd < options.min_temperature_sd_c) {
    why << "no temperature term: the still epochs' temperature varies too little (SD " << t_sd
        << " °C < " << options.min_temperature_sd_c << " °C) to tell its effect from the offset";
  } else if (!(t_sd > 0)) {
    return Error{"--temperature on, but the temperature is constant: use --temperature off."};
  } else {
    use_t = true;
    why << "temperature term fitted: T0 = " << t_mean << " °C, SD " << t_sd << " °C";
  }
  fit.temperature_reason = why.str();
  std::vector<double> temps(epochs.size(), NAN);
  for (std::size_t i = 0; i < epochs.size(); ++i) temps[i] = epochs[i].temperature;

  const auto too_few = [&](std::size_t parameters) {
    return Error{std::to_string(epochs.size()) +
                 (epochs.size() == 1 ? " still epoch" : " still epochs") + " cannot determine " +
                 std::to_string(parameters) +
                 " parameters: record longer, or top up with desk poses."};
  };
  if (const std::size_t n = freeParameters(options.held.value_or(kFitAll), use_t).size();
      epochs.size() < n + 1)
    return too_few(n);

  // The sub-model of S and O: given, or what the epochs' directions identify (the rule of a
  // desk fit, identifiableSubModel), refusing when an offset or a scale is not determined.
  HeldParameters held{};
  if (options.held) {
    held = *options.held;
  } else {
    std::vector<Vec3> directions;
    directions.reserve(epochs.size());
    for (const StillEpoch& e : epochs) directions.push_back(e.mean);
    auto sub = identifiableSubModel(directions);
    if (!sub)
      return Error{sub.error().message +
                   " The still epochs do not cover enough of the sphere (GGIR: \"not enough "
                   "points on all sides of the sphere\"): top up with desk poses at the "
                   "suggested targets."};
    held = *sub;
  }
  std::vector<int> free = freeParameters(held, use_t);
  if (epochs.size() < free.size() + 1) return too_few(free.size());

  // Start: the exact closed form of the 9-parameter model when the epochs allow it, else the
  // identity (a sensor near nominal), with K = 0.
  TemperatureCalibration c;
  c.reference_c = use_t ? t_mean : 0.0;
  c.uses_temperature = use_t;
  {
    std::vector<Vec3> v;
    v.reserve(epochs.size());
    for (const StillEpoch& e : epochs) v.push_back(e.mean / g);
    if (designRank(v) == kParameterCount)
      if (auto beta = linearRegression(v))
        if (auto start = exactFromBeta(*beta)) {
          c.base = *start;
          c.base.S *= g;
        }
    holdAtPrior(c, held);
  }

  // Identifiability of the chosen model at the start.
  {
    Weights w = computeWeights(c, epochs, temps, g, options, false);
    for (;;) {
      const System s = normalSystem(c, epochs, temps, g, w, free);
      double ratio = 0.0;
      const std::string names = undetermined(s.h, free, &ratio);
      if (ratio > 1e-9 && s.h.allFinite()) break;
      if (!options.held && held != kHoldCrossAxis) {
        held = kHoldCrossAxis;
        free = freeParameters(held, use_t);
        holdAtPrior(c, held);
        continue;
      }
      return Error{"The still epochs do not determine " + names +
                   ": they do not cover enough of the sphere (GGIR: \"not enough points on all "
                   "sides of the sphere\"). Top up with desk poses at the suggested targets."};
    }
  }
  fit.held = held;
  fit.model = modelName(held);

  // Iteratively reweighted Gauss–Newton with Levenberg damping on the Huber-weighted cost.
  const int p = static_cast<int>(free.size());
  double lambda = 1e-6;
  Weights w;
  bool converged = false;
  for (int it = 1; it <= options.max_iterations; ++it) {
    fit.iterations = it;
    if (options.progress &&
        !options.progress(std::min(0.95, static_cast<double>(it) / (options.max_iterations / 4.0))))
      return Error{"cancelled"};
    w = computeWeights(c, epochs, temps, g, options, it > 2);
    const System s = normalSystem(c, epochs, temps, g, w, free);
    if (!std::isfinite(s.cost)) return Error{"The autocalibration fit diverged (non-finite cost)."};
    const Params12 p0 = c.toParams();
    bool stepped = false;
    double step = 0.0;
    for (int tries = 0; tries < 30 && !stepped; ++tries) {
      MatX a = s.h;
      a.diagonal() += lambda * s.h.diagonal().cwiseMax(1e-12);
      const VecX delta = a.ldlt().solve(-s.g);
      if (!delta.allFinite()) return Error{"The autocalibration fit diverged (singular system)."};
      Params12 p1 = p0;
      for (int k = 0; k < p; ++k) p1(free[k]) += delta(k);
      const TemperatureCalibration trial =
          TemperatureCalibration::fromParams(p1, c.reference_c, use_t);
      if (weightedCost(trial, epochs, temps, g, w) <= s.cost) {
        c = trial;
        lambda = std::max(lambda * 0.1, 1e-12);
        stepped = true;
        step = delta.norm() / (p0.norm() + 1e-12);
      } else {
        lambda *= 10.0;
      }
    }
    if (it > 3 && (!stepped || step <= options.tolerance)) {
      converged = true;
      break;
    }
  }
  if (!converged)
    return Error{"The autocalibration fit did not converge in " +
                 std::to_string(options.max_iterations) +
                 " iterations: the still epochs may hide motion, or the units may be wrong."};
  if (!(Eigen::SelfAdjointEigenSolver<Mat3>(c.base.S).eigenvalues().minCoeff() > 0))
    return Error{
        "The autocalibration fit left a scale matrix that is not positive definite: "
        "the still epochs are not consistent with an accelerometer at rest."};
  fit.calibration = c;

  // Cluster-robust sandwich covariance of the Huber M-estimator: H⁻¹ B H⁻¹ with
  // H = Σ ψ'(z_i) J_i J_iᵀ / σ_i², B = Σ_runs (Σ_i ψ(z_i) J_i / σ_i)(…)ᵀ.
  w = computeWeights(c, epochs, temps, g, options, true);
  MatX h = MatX::Zero(p, p), b = MatX::Zero(p, p);
  std::unordered_map<std::uint32_t, VecX> score;
  Params12 j;
  VecX jf(p);
  std::size_t used = 0;
  for (std::size_t i = 0; i < epochs.size(); ++i) {
    const double r = temperatureResidual(c, epochs[i].mean, temps[i], g, &j);
    const double sigma = std::sqrt(w.var[i]);
    const double z = r / sigma;
    double psi = 0.0, dpsi = 0.0;
    if (std::abs(z) <= options.huber_c) {
      psi = z;
      dpsi = 1.0;
    } else if (std::abs(z) <= options.reject_z) {
      psi = std::copysign(options.huber_c, z);
      ++fit.downweighted;
    } else {
      ++fit.rejected;
      continue;
    }
    ++used;
    for (int k = 0; k < p; ++k) jf(k) = j(free[k]);
    h.selfadjointView<Eigen::Lower>().rankUpdate(jf, dpsi / w.var[i]);
    auto [slot, fresh] = score.try_emplace(epochs[i].run, VecX::Zero(p));
    slot->second += psi / sigma * jf;
  }
  h.triangularView<Eigen::StrictlyUpper>() = h.transpose();
  for (const auto& [run, s] : score) b.selfadjointView<Eigen::Lower>().rankUpdate(s);
  b.triangularView<Eigen::StrictlyUpper>() = b.transpose();
  fit.clusters = score.size();
  const Eigen::LDLT<MatX> hl(h);
  if (hl.info() != Eigen::Success || used <= static_cast<std::size_t>(p) || fit.clusters < 2)
    return Error{"Too few clean still epochs remain to estimate the uncertainty."};
  const double G = static_cast<double>(fit.clusters), N = static_cast<double>(used);
  const MatX hinv = hl.solve(MatX::Identity(p, p));
  const MatX cov = hinv * b * hinv * (G / (G - 1.0)) * ((N - 1.0) / (N - p));
  for (int a = 0; a < p; ++a)
    for (int k = 0; k < p; ++k) fit.covariance(free[a], free[k]) = cov(a, k);
  fit.standard_errors = fit.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  fit.residual_sd_mg = 1000.0 * w.scale;
  fit.excess_sd_mg = 1000.0 * std::sqrt(w.tau2);

  std::vector<Vec3> after;
  after.reserve(epochs.size());
  for (std::size_t i = 0; i < epochs.size(); ++i) {
    after.push_back(c.apply(epochs[i].mean, temps[i]));
    fit.error_before_mg += std::abs(epochs[i].mean.norm() - g);
    fit.error_after_mg += std::abs(after.back().norm() - g);
  }
  fit.error_before_mg *= 1000.0 / static_cast<double>(epochs.size());
  fit.error_after_mg *= 1000.0 / static_cast<double>(epochs.size());
  fit.design = evaluateDesign(after);
  if (options.progress) options.progress(1.0);
  return fit;
}

DeskTopUp suggestDeskTopUp(std::span<const Vec3> directions, double goal, double free_living_weight,
                           int max_poses) {
  DeskTopUp out;
  const auto& targets = icosahedronTargets();
  Mat9 m = Mat9::Zero();
  double weight = 0.0;
  if (!directions.empty()) {
    std::vector<Vec3> unit;
    unit.reserve(directions.size());
    for (const Vec3& d : directions) unit.push_back(d.normalized());
    m = momentMatrix(unit) * free_living_weight;
    weight = free_living_weight;
  }
  const auto dEff = [](const Mat9& moment, double wsum) {
    if (!(wsum > 0)) return 0.0;
    const double det = (moment / wsum).determinant();
    return det > 0 ? std::pow(det / icosahedronDetMoment(), 1.0 / kParameterCount) : 0.0;
  };
  out.d_free_living = dEff(m, weight);
  if (out.d_free_living >= goal) out.to_reach = 0;
  for (int k = 0; k < max_poses; ++k) {
    int best = -1;
    double best_d = -1.0, best_logdet = -INFINITY;
    for (int t = 0; t < kTargetCount; ++t) {
      const Regressor f = regressor(targets[static_cast<std::size_t>(t)]);
      const Mat9 trial = m + f * f.transpose();
      // Rank by log det (finite even while the design is still singular: a small ridge).
      const double logdet =
          (trial + 1e-9 * Mat9::Identity()).ldlt().vectorD().array().abs().log().sum();
      if (logdet > best_logdet) {
        best_logdet = logdet;
        best = t;
        best_d = dEff(trial, weight + 1.0);
      }
    }
    const Regressor f = regressor(targets[static_cast<std::size_t>(best)]);
    m += f * f.transpose();
    weight += 1.0;
    out.targets.push_back(best + 1);
    out.d_after.push_back(best_d);
    if (!out.to_reach && best_d >= goal) {
      out.to_reach = k + 1;
      break;
    }
  }
  return out;
}

}  // namespace icocal
