#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Dense>

#include "core/model/fit.hpp"
#include "tests/support/adxl_truth.hpp"

namespace icocal {
namespace {

using test_support::adxlTruth;

/// V for a true gravity direction a: a = S (V + O) ⇒ V = S⁻¹ a − O.
Vec3 reading(const Calibration& truth, const Vec3& a) {
  return truth.S.inverse() * a - truth.O;
}

std::vector<Observation> exactPoses(const Calibration& truth, std::span<const Vec3> directions) {
  std::vector<Observation> obs;
  for (const Vec3& a : directions) {
    Observation o;
    o.mean = reading(truth, a);
    o.covariance = Mat3::Identity() * 1e-6;  // 1 mg per axis
    obs.push_back(o);
  }
  return obs;
}

std::vector<Vec3> tiltedIcosahedron() {
  // The targets as a person holds them: a few degrees off, as a fixed rotation per pose.
  std::vector<Vec3> d;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0, 0.05);
  for (const Vec3& t : icosahedronTargets())
    d.push_back((t + Vec3(n(rng), n(rng), n(rng))).normalized());
  return d;
}

void expectRecovers(const Calibration& got, const Calibration& truth, double tol) {
  EXPECT_LT((got.S - truth.S).cwiseAbs().maxCoeff(), tol) << got.S;
  EXPECT_LT((got.O - truth.O).cwiseAbs().maxCoeff(), tol) << got.O.transpose();
}

class EachMethod : public ::testing::TestWithParam<FitMethod> {};

TEST_P(EachMethod, RecoversKnownParametersFromExactData) {
  const Calibration truth = adxlTruth();
  FitOptions options;
  options.method = GetParam();
  auto fit = fitCalibration(exactPoses(truth, tiltedIcosahedron()), options);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  expectRecovers(fit->calibration, truth, 1e-9);
  EXPECT_EQ(fit->method, GetParam());
  EXPECT_EQ(fit->observations, 12u);
  EXPECT_LT(fit->mse_after_g2, 1e-18);
  EXPECT_GT(fit->mse_before_g2, 1e-3);
  EXPECT_GT(fit->error_before_mg, 10.0);
  EXPECT_LT(fit->error_after_mg, 1e-6);
  EXPECT_GT(fit->design.d_efficiency, 0.9);
  EXPECT_LE(fit->design.d_efficiency, 1.0 + 1e-12);
  EXPECT_TRUE(fit->warnings.empty());
}

INSTANTIATE_TEST_SUITE_P(Fit, EachMethod,
                         ::testing::Values(FitMethod::kGeometric, FitMethod::kClosedForm,
                                           FitMethod::kRecursive),
                         [](const auto& p) { return std::string(toString(p.param)); });

TEST(Fit, PosteriorDEfficiencyOfTheExactIcosahedronIsOne) {
  const auto& t = icosahedronTargets();
  auto fit = fitCalibration(exactPoses(adxlTruth(), t));
  ASSERT_TRUE(fit.ok());
  EXPECT_NEAR(fit->design.d_efficiency, 1.0, 1e-9);
  EXPECT_NEAR(fit->design.g_efficiency, 1.0, 1e-6);
}

TEST(Fit, RecursionConvergesQuicklyAndAgreesWithClosedFormOnNoisyData) {
  const Calibration truth = adxlTruth();
  std::vector<Observation> obs = exactPoses(truth, tiltedIcosahedron());
  std::mt19937_64 rng(17);
  std::normal_distribution<double> noise(0, 0.002);
  for (Observation& o : obs) o.mean += Vec3(noise(rng), noise(rng), noise(rng));
  FitOptions recursive, closed;
  recursive.method = FitMethod::kRecursive;
  closed.method = FitMethod::kClosedForm;
  auto a = fitCalibration(obs, recursive);
  auto b = fitCalibration(obs, closed);
  ASSERT_TRUE(a.ok() && b.ok());
  // The recursion converges linearly with a ratio of the order of the offsets' size: 5 steps
  // to a relative step of 1e-12 on these poses (measured). One more is allowed, not the 100 of
  // max_iterations: a recursion that corrects in the wrong coordinates takes dozens or stalls.
  EXPECT_GE(a->iterations, 3);
  EXPECT_LE(a->iterations, 6);
  // Both minimise the algebraic residual, but of differently normalised quadrics (the
  // recursion in corrected coordinates), so on noisy data they agree to O(σ²), not exactly.
  expectRecovers(a->calibration, b->calibration, 2e-5);
  expectRecovers(a->calibration, truth, 0.01);
}

TEST(Fit, PaperMappingAloneIsOnlyApproximate) {
  // One step of eq. 15 is off by the neglected offset terms; that is why the paper recurses.
  const Calibration truth = adxlTruth();
  std::vector<Vec3> v;
  for (const Observation& o : exactPoses(truth, icosahedronTargets())) v.push_back(o.mean);
  auto beta = linearRegression(v);
  ASSERT_TRUE(beta.ok());
  auto one_step = approximateFromBeta(*beta);
  ASSERT_TRUE(one_step.ok());
  EXPECT_GT((one_step->O - truth.O).cwiseAbs().maxCoeff(), 1e-3);
  auto exact = exactFromBeta(*beta);
  ASSERT_TRUE(exact.ok());
  expectRecovers(*exact, truth, 1e-10);
}

TEST(Fit, CanonicalFormRemovesTheUnobservableRotation) {
  const Calibration truth = adxlTruth();
  const Mat3 r = Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Mat3 T = r * truth.S;
  const Vec3 t = T * truth.O;
  expectRecovers(canonicalForm(T, t), truth, 1e-12);
}

TEST(Fit, AnalyticJacobianMatchesCentralDifferences) {
  std::mt19937_64 rng(23);
  std::normal_distribution<double> n(0, 1);
  const Calibration c = adxlTruth();
  for (int trial = 0; trial < 20; ++trial) {
    const Vec3 v(n(rng), n(rng), n(rng));
    Params analytic;
    geometricResidual(c, v, &analytic);
    const Params p = c.toParams();
    for (int k = 0; k < 9; ++k) {
      const double h = 1e-6;
      Params up = p, down = p;
      up(k) += h;
      down(k) -= h;
      const double numeric = (geometricResidual(Calibration::fromParams(up), v) -
                              geometricResidual(Calibration::fromParams(down), v)) /
                             (2 * h);
      EXPECT_NEAR(analytic(k), numeric, 1e-8) << kParameterNames[k];
    }
  }
}

TEST(Fit, SixAxisAlignedPosesFitOffsetsAndScalesOrRefuseTheFullModel) {
  const std::vector<Vec3> six = {Vec3::UnitX(),  -Vec3::UnitX(), Vec3::UnitY(),
                                 -Vec3::UnitY(), Vec3::UnitZ(),  -Vec3::UnitZ()};
  std::vector<Vec3> many(six);
  many.insert(many.end(), six.begin(), six.end());
  Calibration diagonal = adxlTruth();
  diagonal.S = Mat3(adxlTruth().S.diagonal().asDiagonal());
  for (FitMethod m : {FitMethod::kGeometric, FitMethod::kClosedForm, FitMethod::kRecursive}) {
    FitOptions options;
    options.method = m;
    // Left to choose, the fit holds the cross-axis terms the poses cannot see.
    auto sub = fitCalibration(exactPoses(diagonal, many), options);
    ASSERT_TRUE(sub.ok()) << toString(m) << ": " << sub.error().message;
    EXPECT_EQ(sub->model, "offset-scale-6");
    expectRecovers(sub->calibration, diagonal, 1e-7);
    // Asked for all nine, it refuses and says why.
    options.held = kFitAll;
    auto fit = fitCalibration(exactPoses(adxlTruth(), many), options);
    ASSERT_FALSE(fit.ok());
    const std::string& why = fit.error().message;
    EXPECT_NE(why.find("Sxy"), std::string::npos) << why;
    EXPECT_NE(why.find("cross-axis"), std::string::npos) << why;
    EXPECT_NE(why.find("tilted"), std::string::npos) << why;
  }
}

TEST(Fit, FewerThanNinePosesAreRefused) {
  std::vector<Vec3> eight(icosahedronTargets().begin(), icosahedronTargets().begin() + 8);
  auto fit = fitCalibration(exactPoses(adxlTruth(), eight));
  ASSERT_FALSE(fit.ok());
  EXPECT_NE(fit.error().message.find("at least 1 more"), std::string::npos) << fit.error().message;
}

TEST(Fit, NonEllipsoidDataAreRefused) {
  // Readings on a hyperboloid x² + y² − z² = 1: a quadric, but not an ellipsoid.
  std::vector<Observation> obs;
  for (int i = 0; i < 12; ++i) {
    const double z = -0.8 + 0.15 * i, r = std::sqrt(1 + z * z), phi = 2.1 * i;
    Observation o;
    o.mean = Vec3(r * std::cos(phi), r * std::sin(phi), z);
    obs.push_back(o);
  }
  for (FitMethod m : {FitMethod::kGeometric, FitMethod::kClosedForm, FitMethod::kRecursive}) {
    FitOptions options;
    options.method = m;
    auto fit = fitCalibration(obs, options);
    ASSERT_FALSE(fit.ok()) << toString(m);
    EXPECT_NE(fit.error().message.find("ellipsoid"), std::string::npos) << fit.error().message;
  }
}

TEST(Fit, NanRowsAreRejectedAndCounted) {
  std::vector<Observation> obs = exactPoses(adxlTruth(), tiltedIcosahedron());
  Observation bad;
  bad.mean = Vec3(NAN, 0, 1);
  obs.insert(obs.begin() + 3, bad);
  bad.mean = Vec3(0, INFINITY, 1);
  obs.push_back(bad);
  auto fit = fitCalibration(obs);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_EQ(fit->rejected, 2u);
  EXPECT_EQ(fit->observations, 12u);
  expectRecovers(fit->calibration, adxlTruth(), 1e-9);
}

TEST(Fit, ReadingsNotInGAreFlagged) {
  std::vector<Observation> obs = exactPoses(adxlTruth(), tiltedIcosahedron());
  for (Observation& o : obs) o.mean *= 256.0;  // counts, --scale forgotten
  auto fit = fitCalibration(obs);
  ASSERT_TRUE(fit.ok());
  ASSERT_FALSE(fit->warnings.empty());
  EXPECT_NE(fit->warnings[0].find("--scale"), std::string::npos);
}

/// The Cramér–Rao bound on the nine parameters, computed independently of fit.cpp: the full
/// model of N poses, V_i = S⁻¹ a_i − O + e_i with e_i ~ N(0, σ² I), has 9 + 2N parameters (the
/// nine, and each pose's unknown direction a_i: two angles in its tangent plane). Its Fisher
/// information is JᵀJ / σ², J the central-difference Jacobian of the 3N readings; the bound on
/// the nine is the top-left block of its inverse (the directions profiled out).
Mat9 nuisanceCramerRao(const Calibration& truth, std::span<const Vec3> directions, double sigma) {
  const int n = static_cast<int>(directions.size()), p = 9 + 2 * n;
  const auto readings = [&](const Eigen::VectorXd& theta) {
    const Calibration c = Calibration::fromParams(theta.head<9>());
    const Mat3 s_inv = c.S.inverse();
    Eigen::VectorXd v(3 * n);
    for (int i = 0; i < n; ++i) {
      const Vec3 a0 = directions[static_cast<std::size_t>(i)].normalized();
      const Vec3 t1 = a0.unitOrthogonal(), t2 = a0.cross(t1);
      const Vec3 a = (a0 + theta(9 + 2 * i) * t1 + theta(10 + 2 * i) * t2).normalized();
      v.segment<3>(3 * i) = s_inv * a - c.O;
    }
    return v;
  };
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(p);
  theta.head<9>() = truth.toParams();
  Eigen::MatrixXd jac(3 * n, p);
  const double h = 1e-6;
  for (int k = 0; k < p; ++k) {
    Eigen::VectorXd up = theta, down = theta;
    up(k) += h;
    down(k) -= h;
    jac.col(k) = (readings(up) - readings(down)) / (2 * h);
  }
  const Eigen::MatrixXd info = jac.transpose() * jac / (sigma * sigma);
  const Eigen::MatrixXd inv = info.ldlt().solve(Eigen::MatrixXd::Identity(p, p));
  return inv.topLeftCorner<9, 9>();
}

/// E[√max(1, X/ν)] for X ~ χ²(ν = 3): the mean factor by which the fit's covariance scale
/// max(1, χ²/dof) widens a standard error when the poses' stated noise is right and dof = 3.
double meanScaleFactorChi2With3Dof() {
  // χ²(3) density √x e^{−x/2} / √(2π); midpoint rule to x = 80 (the tail beyond is < 1e-15).
  const int steps = 400000;
  const double top = 80.0, dx = top / steps;
  double sum = 0.0;
  for (int i = 0; i < steps; ++i) {
    const double x = (i + 0.5) * dx;
    sum += std::sqrt(std::max(1.0, x / 3.0)) * std::sqrt(x / (2 * std::numbers::pi)) *
           std::exp(-x / 2) * dx;
  }
  return sum;
}

TEST(Fit, StandardErrorsGrowWithScatterBeyondTheStatedNoise) {
  const Calibration truth = adxlTruth();
  std::vector<Observation> obs = exactPoses(truth, tiltedIcosahedron());  // states 1 mg
  std::mt19937_64 rng(29);
  std::normal_distribution<double> noise(0, 0.010);  // but scatters by 10 mg
  for (Observation& o : obs) o.mean += Vec3(noise(rng), noise(rng), noise(rng));
  auto fit = fitCalibration(obs);
  ASSERT_TRUE(fit.ok());
  EXPECT_GT(fit->covariance_scale, 4.0);
  auto crlb = parameterCovariance(truth, exactPoses(truth, tiltedIcosahedron()), 0.001);
  ASSERT_TRUE(crlb.ok());
  EXPECT_GT(fit->standard_errors(6), 2.0 * std::sqrt((*crlb)(6, 6)));
}

TEST(Fit, WithoutPoseCovarianceTheNoiseIsEstimatedFromTheScatter) {
  // A table of averages: no covariance, true scatter 0.5 mg, far below the 4 mg fallback.
  const Calibration truth = adxlTruth();
  auto crlb = cramerRaoBound(truth, tiltedIcosahedron(), 0.0005);
  ASSERT_TRUE(crlb.ok());
  // The bound at 0.5 mg, from the independent computation (the readings' Jacobian).
  const Mat9 bound = nuisanceCramerRao(truth, tiltedIcosahedron(), 0.0005);
  ASSERT_LT((*crlb - bound).cwiseAbs().maxCoeff(), 1e-6 * bound.cwiseAbs().maxCoeff());
  // One session: SE² is the bound at σ = 1 times the residual scatter s² = Σ r² / (N − 9).
  // Over many: s² estimates σ², so the mean SE² is the bound at the true 0.5 mg (3 dof each:
  // the mean of 600 has an SD of √(2/3)/√600 = 3.3 %). Trusting the 4 mg fallback would give
  // 64× the bound; dividing by N instead of N − 9 would give 1/4 of it.
  std::mt19937_64 rng(37);
  std::normal_distribution<double> noise(0, 0.0005);
  const int trials = 600;
  Params se2 = Params::Zero();
  for (int trial = 0; trial < trials; ++trial) {
    std::vector<Observation> obs = exactPoses(truth, tiltedIcosahedron());
    for (Observation& o : obs) {
      o.covariance.setZero();
      o.mean += Vec3(noise(rng), noise(rng), noise(rng));
    }
    auto fit = fitCalibration(obs);
    ASSERT_TRUE(fit.ok());
    ASSERT_TRUE(fit->noise_from_residuals);
    ASSERT_EQ(fit->dof, 3);
    if (trial == 0) {
      // Each residual in units of its own scale |Sᵀu| (the fallback's weights).
      double rss = 0;
      for (std::size_t i = 0; i < obs.size(); ++i) {
        const Vec3 a = fit->calibration.apply(obs[i].mean);
        const double su = (fit->calibration.S.transpose() * a.normalized()).norm();
        rss += std::pow(fit->residuals_g[i] / su, 2);
      }
      const double s2 = rss / fit->dof;
      for (int k = 0; k < 9; ++k)
        EXPECT_NEAR(fit->standard_errors(k), std::sqrt(bound(k, k) / 0.0005 / 0.0005 * s2),
                    0.01 * fit->standard_errors(k))
            << kParameterNames[k];
    }
    se2 += fit->standard_errors.cwiseAbs2();
  }
  for (int k = 0; k < 9; ++k)
    EXPECT_NEAR(se2(k) / trials / bound(k, k), 1.0, 0.12) << kParameterNames[k];
}

struct MonteCarlo {
  Params rmse_over_crlb;
  Params mean_stderr_over_crlb;
  Params mean_stderr_over_spread;  ///< mean reported SE over the SD of the estimates
};

MonteCarlo monteCarlo(std::span<const Vec3> directions, double sigma, int trials,
                      std::uint64_t seed) {
  const Calibration truth = adxlTruth();
  std::vector<Observation> clean = exactPoses(truth, directions);
  for (Observation& o : clean) o.covariance = Mat3::Identity() * sigma * sigma;
  auto crlb = parameterCovariance(truth, clean, sigma);
  EXPECT_TRUE(crlb.ok());
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, sigma);
  Params sum = Params::Zero(), sq = Params::Zero(), se = Params::Zero();
  const Params p0 = truth.toParams();
  for (int t = 0; t < trials; ++t) {
    std::vector<Observation> obs = clean;
    for (Observation& o : obs) o.mean += Vec3(noise(rng), noise(rng), noise(rng));
    auto fit = fitCalibration(obs);
    EXPECT_TRUE(fit.ok());
    if (!fit.ok()) continue;
    const Params d = fit->calibration.toParams() - p0;
    sum += d;
    sq += d.cwiseAbs2();
    se += fit->standard_errors;
  }
  MonteCarlo mc;
  mc.rmse_over_crlb = (sq / trials).cwiseSqrt().cwiseQuotient(crlb->diagonal().cwiseSqrt());
  mc.mean_stderr_over_crlb = (se / trials).cwiseQuotient(crlb->diagonal().cwiseSqrt());
  const Params mean = sum / trials;
  const Params spread = ((sq / trials - mean.cwiseAbs2()) * trials / (trials - 1.0)).cwiseSqrt();
  mc.mean_stderr_over_spread = (se / trials).cwiseQuotient(spread);
  return mc;
}

TEST(Fit, CramerRaoBoundScalesWithNoiseAndFavoursTheIcosahedron) {
  const Calibration truth = adxlTruth();
  const auto& ico = icosahedronTargets();
  auto at1 = cramerRaoBound(truth, ico, 0.001);
  auto at2 = cramerRaoBound(truth, ico, 0.002);
  ASSERT_TRUE(at1.ok() && at2.ok());
  EXPECT_LT((*at2 - 4.0 * *at1).cwiseAbs().maxCoeff(), 1e-12 * at2->cwiseAbs().maxCoeff());
  // The same as the bound of the full model with each pose's direction unknown, computed
  // without fit.cpp (finite differences of the readings).
  for (const std::vector<Vec3>& design :
       {std::vector<Vec3>(ico.begin(), ico.end()), tiltedIcosahedron()}) {
    auto bound = cramerRaoBound(truth, design, 0.001);
    ASSERT_TRUE(bound.ok());
    const Mat9 independent = nuisanceCramerRao(truth, design, 0.001);
    EXPECT_LT((*bound - independent).cwiseAbs().maxCoeff(),
              1e-6 * independent.cwiseAbs().maxCoeff())
        << *bound << "\n\n"
        << independent;
  }
  // A D-optimal design has a smaller generalised variance than a perturbed one.
  auto tilted = cramerRaoBound(truth, tiltedIcosahedron(), 0.001);
  ASSERT_TRUE(tilted.ok());
  EXPECT_LT(at1->determinant(), tilted->determinant());
  // Axis-aligned poses have no bound: the cross-axis terms carry no information.
  const std::vector<Vec3> six = {Vec3::UnitX(),  -Vec3::UnitX(), Vec3::UnitY(),
                                 -Vec3::UnitY(), Vec3::UnitZ(),  -Vec3::UnitZ()};
  std::vector<Vec3> twelve(six);
  twelve.insert(twelve.end(), six.begin(), six.end());
  EXPECT_FALSE(cramerRaoBound(truth, twelve, 0.001).ok());
}

TEST(Fit, GeometricEstimatorReachesTheCramerRaoBound) {
  // Seeded: 2000 trials put the RMSE ratio within ±1.6 % (1 SD) of its expectation.
  const auto& t = icosahedronTargets();
  const MonteCarlo mc = monteCarlo(t, 0.001, 2000, 31);
  // The poses state their noise and 3 dof are left, so each reported SE is the bound's times
  // √max(1, χ²₃/3): on average this factor (1.122), not 1 (a reported SE without the scale, or
  // with χ²/dof unclamped, or a wrong bound, each moves the mean by more than the 3 % allowed).
  const double factor = meanScaleFactorChi2With3Dof();
  EXPECT_NEAR(factor, 1.1222, 0.001);  // a 2·10⁶-draw Monte Carlo in Python gives 1.1222
  for (int k = 0; k < 9; ++k) {
    EXPECT_GE(mc.rmse_over_crlb(k), 0.95) << kParameterNames[k];
    EXPECT_LE(mc.rmse_over_crlb(k), 1.05) << kParameterNames[k];
    EXPECT_NEAR(mc.mean_stderr_over_crlb(k), factor, 0.03) << kParameterNames[k];
    // Against the spread of the estimates themselves (no formula of fit.cpp in the reference).
    EXPECT_NEAR(mc.mean_stderr_over_spread(k), factor, 0.06) << kParameterNames[k];
  }
}

}  // namespace
}  // namespace icocal
