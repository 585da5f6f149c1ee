#include <gtest/gtest.h>

#include <random>

#include <Eigen/Dense>

#include "core/model/fit.hpp"

namespace icocal {
namespace {

/// An ADXL345-sized truth: sensitivities a few % off, ±1 % cross-axis, offsets of 100–200 mg.
Calibration adxlTruth() {
  Calibration c;
  c.S << 1.04, 0.008, -0.006,  //
      0.008, 0.97, 0.009,      //
      -0.006, 0.009, 1.02;
  c.O << 0.12, -0.09, 0.21;
  return c;
}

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
  EXPECT_LE(a->iterations, 12);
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
  std::vector<Observation> obs = exactPoses(truth, tiltedIcosahedron());
  std::mt19937_64 rng(37);
  std::normal_distribution<double> noise(0, 0.0005);
  for (Observation& o : obs) {
    o.covariance.setZero();
    o.mean += Vec3(noise(rng), noise(rng), noise(rng));
  }
  auto fit = fitCalibration(obs);
  ASSERT_TRUE(fit.ok());
  EXPECT_TRUE(fit->noise_from_residuals);
  EXPECT_LT(fit->covariance_scale, 1.0);
  auto crlb = parameterCovariance(truth, exactPoses(truth, tiltedIcosahedron()), 0.0005);
  ASSERT_TRUE(crlb.ok());
  // Mis-set by 8x if the fallback were trusted; within a factor of 3 from 3 dof of scatter.
  for (int k = 0; k < 9; ++k) {
    // The bound was taken at 1 mg; the true scatter is 0.5 mg.
    const double ratio = fit->standard_errors(k) / std::sqrt((*crlb)(k, k) * 0.25);
    EXPECT_GT(ratio, 1.0 / 6) << kParameterNames[k];
    EXPECT_LT(ratio, 3.0) << kParameterNames[k];
  }
}

struct MonteCarlo {
  Params rmse_over_crlb;
  Params mean_stderr_over_crlb;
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
  Params sq = Params::Zero(), se = Params::Zero();
  const Params p0 = truth.toParams();
  for (int t = 0; t < trials; ++t) {
    std::vector<Observation> obs = clean;
    for (Observation& o : obs) o.mean += Vec3(noise(rng), noise(rng), noise(rng));
    auto fit = fitCalibration(obs);
    EXPECT_TRUE(fit.ok());
    if (!fit.ok()) continue;
    sq += (fit->calibration.toParams() - p0).cwiseAbs2();
    se += fit->standard_errors;
  }
  MonteCarlo mc;
  mc.rmse_over_crlb = (sq / trials).cwiseSqrt().cwiseQuotient(crlb->diagonal().cwiseSqrt());
  mc.mean_stderr_over_crlb = (se / trials).cwiseQuotient(crlb->diagonal().cwiseSqrt());
  return mc;
}

TEST(Fit, CramerRaoBoundScalesWithNoiseAndFavoursTheIcosahedron) {
  const Calibration truth = adxlTruth();
  const auto& ico = icosahedronTargets();
  auto at1 = cramerRaoBound(truth, ico, 0.001);
  auto at2 = cramerRaoBound(truth, ico, 0.002);
  ASSERT_TRUE(at1.ok() && at2.ok());
  EXPECT_LT((*at2 - 4.0 * *at1).cwiseAbs().maxCoeff(), 1e-12 * at2->cwiseAbs().maxCoeff());
  // The same as parameterCovariance on the noise-free poses.
  std::vector<Observation> clean = exactPoses(truth, ico);
  auto direct = parameterCovariance(truth, clean, 0.001);
  ASSERT_TRUE(direct.ok());
  EXPECT_LT((*direct - *at1).cwiseAbs().maxCoeff(), 1e-9 * at1->cwiseAbs().maxCoeff());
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
  for (int k = 0; k < 9; ++k) {
    EXPECT_GE(mc.rmse_over_crlb(k), 0.9) << kParameterNames[k];
    EXPECT_LE(mc.rmse_over_crlb(k), 1.1) << kParameterNames[k];
    // Reported standard errors are honest: not below the bound, and not far above it.
    EXPECT_GE(mc.mean_stderr_over_crlb(k), 0.95) << kParameterNames[k];
    EXPECT_LE(mc.mean_stderr_over_crlb(k), 1.5) << kParameterNames[k];
  }
}

}  // namespace
}  // namespace icocal
