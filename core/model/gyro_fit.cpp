// The gyroscope fit (see gyro_fit.hpp and docs/core.md, "Gyroscope from the turns").
#include "core/model/gyro_fit.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>

namespace icocal {

GyroParams GyroPrior::sd() const {
  GyroParams s;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) s(3 * r + c) = r == c ? scale_sd : misalignment_sd;
  s.tail<3>().setConstant(bias_sd_dps);
  return s;
}

namespace {

Vec3 unitDirection(const Calibration& c, const Vec3& v) {
  return c.apply(v).normalized();
}

// Two unit vectors across u (3 × 2, orthonormal).
Eigen::Matrix<double, 3, 2> tangentBasis(const Vec3& u) {
  Eigen::Matrix<double, 3, 2> B;
  const Vec3 e1 = u.unitOrthogonal();
  B.col(0) = e1;
  B.col(1) = u.cross(e1);
  return B;
}

// Bias (and, with temperatures, its slope) from the still poses, axis by axis: each pose's mean
// rate weighted by the inverse variance of that mean; b = −intercept at θ0 (the weighted mean
// temperature, so that intercept and slope are uncorrelated).
void biasFromStills(std::span<const GyroStill> stills, const GyroFitOptions& options,
                    GyroFitResult& out) {
  double t_min = INFINITY, t_max = -INFINITY;
  for (const GyroStill& s : stills)
    if (s.samples > 0 && std::isfinite(s.temperature))
      t_min = std::min(t_min, s.temperature), t_max = std::max(t_max, s.temperature);
  std::size_t with_temperature = 0;
  for (const GyroStill& s : stills) with_temperature += s.samples > 0 && std::isfinite(s.temperature);
  const bool slope = with_temperature >= 3 && with_temperature == out.stills &&
                     t_max - t_min >= options.min_temperature_span_c;
  double theta0 = NAN;
  for (int a = 0; a < 3; ++a) {
    double sw = 0, swx = 0, swt = 0;
    for (const GyroStill& s : stills) {
      if (s.samples == 0) continue;
      const double var = std::max(s.covariance(a, a), 1e-12);
      sw += 1.0 / var;
      swx += s.mean[a] / var;
      swt += slope ? s.temperature / var : 0.0;
    }
    const double mean = swx / sw;
    out.bias_from_stills[a] = -mean;
    out.bias_from_stills_se[a] = std::sqrt(1.0 / sw);
    if (!slope) continue;
    theta0 = swt / sw;
    double stt = 0, stx = 0;
    for (const GyroStill& s : stills) {
      if (s.samples == 0) continue;
      const double var = std::max(s.covariance(a, a), 1e-12);
      const double d = s.temperature - theta0;
      stt += d * d / var;
      stx += d * (s.mean[a] - mean) / var;
    }
    out.calibration.kg[a] = -stx / stt;
    out.kg_se[a] = std::sqrt(1.0 / stt);
  }
  out.calibration.reference_c = slope ? theta0 : NAN;
  if (!slope) out.calibration.kg.setZero();
}

// One Gauss–Newton linearisation of the turns: residuals, Jacobian and their covariance.
struct TurnSystem {
  Eigen::VectorXd r;  // 2 per turn (rad)
  Eigen::MatrixXd J;  // 2K × 12
  Eigen::MatrixXd C;  // 2K × 2K
};

TurnSystem linearise(std::span<const GyroStill> stills, std::span<const GyroTurn> turns,
                     const GravityDirections& g, const GyroCalibration& c,
                     double rate_noise_dps) {
  const Eigen::Index K = Eigen::Index(turns.size());
  const Eigen::Index P = Eigen::Index(g.u.size());
  TurnSystem s;
  s.r.resize(2 * K);
  s.J.resize(2 * K, kGyroParameterCount);
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(2 * K, 3 * P);
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(2 * K, 2 * K);
  std::vector<Mat3> average(stills.size()), average_inverse(stills.size());
  for (std::size_t i = 0; i < stills.size(); ++i) {
    average[i] = windowAverage(stills[i].window, c, stills[i].temperature);
    average_inverse[i] = average[i].inverse();
  }
  for (Eigen::Index k = 0; k < K; ++k) {
    const GyroTurn& turn = turns[std::size_t(k)];
    const std::size_t from = std::size_t(turn.from), to = std::size_t(turn.to);
    const Vec3& u1 = g.u[to];
    // The direction at the middle of the first window, carried to the middle of the next, and
    // averaged over that window as the accelerometer averaged it.
    const Vec3 w0 = average_inverse[from] * g.u[from];
    const TurnRotation rot = integrateTurn(turn.samples, c, turn.temperature, true);
    const Mat3 carry = average[to] * rot.R.transpose();
    const Vec3 v = carry * w0;
    const auto B = tangentBasis(u1);
    s.r.segment<2>(2 * k) = B.transpose() * (v - u1);
    s.J.block<2, kGyroParameterCount>(2 * k, 0) = B.transpose() * carry * skew(w0) * rot.G;
    D.block<2, 3>(2 * k, 3 * turn.from) += B.transpose() * carry * average_inverse[from];
    D.block<2, 3>(2 * k, 3 * turn.to) -= B.transpose();
    // Angle random walk: white rate noise σ per sample integrates to σ²·Δt·duration (rad²).
    const double n = double(turn.samples.size() - 1);
    const double dt = turn.duration() / std::max(n, 1.0);
    const double walk = std::pow(rate_noise_dps * kDegToRad, 2) * dt * turn.duration();
    const Eigen::Matrix<double, 2, 3> BC = B.transpose() * carry;
    N.block<2, 2>(2 * k, 2 * k) =
        walk * BC * (Mat3::Identity() - w0 * w0.transpose()) * BC.transpose();
  }
  s.C = D * g.covariance * D.transpose() + N;
  return s;
}

// The χ²/ν quantile 0.99 (Wilson–Hilferty).
double chi2Quantile99PerDof(double nu) {
  if (!(nu > 0)) return INFINITY;
  const double a = 2.0 / (9.0 * nu);
  return std::pow(1.0 - a + 2.326 * std::sqrt(a), 3);
}

double rms(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / double(v.size()));
}

}  // namespace

GravityDirections gravityDirections(const Calibration& accel, const Mat9& accel_covariance,
                                    std::span<const Observation> poses, double model_error_g,
                                    double fallback_sigma_g) {
  const Eigen::Index P = Eigen::Index(poses.size());
  GravityDirections g;
  g.covariance = Eigen::MatrixXd::Zero(3 * P, 3 * P);
  Eigen::MatrixXd dU(3 * P, kParameterCount);
  const Params p0 = accel.toParams();
  for (Eigen::Index i = 0; i < P; ++i) {
    const Observation& o = poses[std::size_t(i)];
    const Vec3 A = accel.apply(o.mean);
    const Vec3 u = A.normalized();
    g.u.push_back(u);
    const Mat3 across = (Mat3::Identity() - u * u.transpose()) / A.norm();
    const Mat3 noise = o.covariance.isZero() ? Mat3(Mat3::Identity() * fallback_sigma_g * fallback_sigma_g)
                                             : o.covariance;
    const Mat3 cov_a = accel.S * noise * accel.S.transpose() +
                       model_error_g * model_error_g * Mat3::Identity();
    g.covariance.block<3, 3>(3 * i, 3 * i) = across * cov_a * across.transpose();
    for (int j = 0; j < kParameterCount; ++j) {
      constexpr double h = 1e-6;
      Params plus = p0, minus = p0;
      plus(j) += h;
      minus(j) -= h;
      dU.block<3, 1>(3 * i, j) = (unitDirection(Calibration::fromParams(plus), o.mean) -
                                  unitDirection(Calibration::fromParams(minus), o.mean)) /
                                 (2 * h);
    }
  }
  g.covariance += dU * accel_covariance * dU.transpose();
  return g;
}

double turnErrorDeg(const GyroTurn& turn, const GyroCalibration& c, const Vec3& u_from,
                    const Vec3& u_to, const GyroStill* still_from, const GyroStill* still_to) {
  const TurnRotation rot = integrateTurn(turn.samples, c, turn.temperature, false);
  const Mat3 a_from = still_from ? windowAverage(still_from->window, c, still_from->temperature)
                                 : Mat3::Identity();
  const Mat3 a_to =
      still_to ? windowAverage(still_to->window, c, still_to->temperature) : Mat3::Identity();
  return angleDeg(a_to * rot.R.transpose() * a_from.inverse() * u_from, u_to);
}

Result<GyroFitResult> fitGyroscope(std::span<const GyroStill> stills,
                                   const GravityDirections& gravity,
                                   std::span<const GyroTurn> turns,
                                   const GyroFitOptions& options) {
  if (stills.size() != gravity.u.size())
    return Error{"the gyroscope fit needs one still reading per gravity direction (" +
                 std::to_string(stills.size()) + " and " + std::to_string(gravity.u.size()) + ")"};
  GyroFitResult out;
  std::vector<double> noises;
  for (const GyroStill& s : stills)
    if (s.samples > 0) {
      ++out.stills;
      if (std::isfinite(s.noise_dps)) noises.push_back(s.noise_dps);
    }
  if (out.stills == 0)
    return Error{"no still pose has a gyroscope reading: the gyroscope cannot be calibrated"};
  for (const GyroTurn& t : turns)
    if (t.from < 0 || t.to < 0 || std::size_t(t.from) >= stills.size() ||
        std::size_t(t.to) >= stills.size() || t.samples.size() < 2)
      return Error{"a turn names a still pose that is not there, or has fewer than 2 samples"};
  biasFromStills(stills, options, out);
  std::sort(noises.begin(), noises.end());
  out.rate_noise_dps = std::isfinite(options.rate_noise_dps) ? options.rate_noise_dps
                       : noises.empty()                      ? 0.0
                                                             : noises[noises.size() / 2];

  const GyroParams tau = options.prior.sd();
  GyroParams mu = GyroCalibration{}.toParams();
  const Eigen::Matrix<double, kGyroParameterCount, 1> prior_info = tau.cwiseInverse().cwiseAbs2();
  GyroParams still_info = GyroParams::Zero();
  GyroParams still_mean = GyroParams::Zero();
  for (int a = 0; a < 3; ++a) {
    still_info(9 + a) = 1.0 / std::pow(out.bias_from_stills_se[a], 2);
    still_mean(9 + a) = out.bias_from_stills[a];
  }
  GyroParams p = mu;
  p.tail<3>() = out.bias_from_stills;
  GyroCalibration cal = GyroCalibration::fromParams(p, out.calibration);
  Mat12 H = Mat12::Identity();
  TurnSystem sys;
  Eigen::VectorXd rw;
  Eigen::MatrixXd Jw;
  for (int it = 0; it < options.max_iterations; ++it) {
    out.iterations = it + 1;
    sys = linearise(stills, turns, gravity, cal, out.rate_noise_dps);
    if (!turns.empty()) {
      const Eigen::LLT<Eigen::MatrixXd> L(sys.C);
      if (L.info() != Eigen::Success)
        return Error{"the turns' residual covariance is not positive definite (two turns with "
                     "the same still poses?)"};
      rw = L.matrixL().solve(sys.r);
      Jw = L.matrixL().solve(sys.J);
    } else {
      rw.resize(0);
      Jw.resize(0, kGyroParameterCount);
    }
    H = Jw.transpose() * Jw;
    H.diagonal() += prior_info + still_info;
    const GyroParams grad = Jw.transpose() * rw + prior_info.cwiseProduct(p - mu) +
                            still_info.cwiseProduct(p - still_mean);
    const GyroParams step = -H.ldlt().solve(grad);
    if (!step.allFinite()) return Error{"the gyroscope fit diverged (a non-finite step)"};
    p += step;
    cal = GyroCalibration::fromParams(p, out.calibration);
    if (step.cwiseAbs().maxCoeff() < options.tolerance) break;
  }
  out.calibration = cal;
  out.covariance = H.inverse();
  out.turns = turns.size();
  out.chi2 = rw.squaredNorm();
  const Mat12 data_info = Jw.transpose() * Jw;
  out.dof = 2.0 * double(turns.size()) - (out.covariance * data_info).trace();
  if (out.dof > 0.5 && out.chi2 / out.dof > chi2Quantile99PerDof(out.dof)) {
    out.covariance_scale = out.chi2 / out.dof;
    char text[240];
    std::snprintf(text, sizeof text,
                  "the turns disagree more than their noise predicts (χ²/dof = %.2f at %.1f "
                  "dof): the standard errors are widened by %.2f. A pose knocked during a "
                  "hold, or turns with the sensor slipping in the hand?",
                  out.chi2 / out.dof, out.dof, std::sqrt(out.covariance_scale));
    out.warnings.push_back(text);
  }
  out.covariance *= out.covariance_scale;
  for (int j = 0; j < kGyroParameterCount; ++j) {
    out.standard_errors(j) = std::sqrt(out.covariance(j, j));
    out.determined_by_data(j) =
        std::clamp(1.0 - out.covariance(j, j) / (out.covariance_scale * tau(j) * tau(j)), 0.0, 1.0);
    out.held[std::size_t(j)] = out.determined_by_data(j) < options.determined_fraction;
    if (out.held[std::size_t(j)]) out.held_names.push_back(kGyroParameterNames[j]);
  }
  double noise2 = 0;
  const GyroCalibration nominal;
  for (std::size_t k = 0; k < turns.size(); ++k) {
    const Vec3& u0 = gravity.u[std::size_t(turns[k].from)];
    const Vec3& u1 = gravity.u[std::size_t(turns[k].to)];
    const GyroStill* s0 = &stills[std::size_t(turns[k].from)];
    const GyroStill* s1 = &stills[std::size_t(turns[k].to)];
    out.turn_error_before_deg.push_back(turnErrorDeg(turns[k], nominal, u0, u1, s0, s1));
    out.turn_error_after_deg.push_back(turnErrorDeg(turns[k], cal, u0, u1, s0, s1));
    noise2 += sys.C.block<2, 2>(Eigen::Index(2 * k), Eigen::Index(2 * k)).trace();
  }
  out.rms_turn_error_before_deg = rms(out.turn_error_before_deg);
  out.rms_turn_error_after_deg = rms(out.turn_error_after_deg);
  if (!turns.empty()) out.rms_turn_noise_deg = std::sqrt(noise2 / double(turns.size())) / kDegToRad;
  if (turns.empty())
    out.warnings.push_back("no turn between two still poses: only the bias is calibrated");
  return out;
}

}  // namespace icocal
