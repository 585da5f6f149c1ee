// The statistics behind the verdict (issue 10): identifiable sub-models, the outlier test
// (false alarms, power, the antipodal pairs), local gravity. Monte Carlo tests are seeded and
// take their poses from the simulator: the outlier tests draw pose means directly
// (simulatedPose: the mean's noise plus a per-pose model error), the correlated-noise test plays
// tours sample by sample through the stillness detector; each runs in under a second in release.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <clocale>
#include <cstdio>
#include <functional>
#include <numbers>
#include <random>

#include <Eigen/Dense>

#include "core/capture/session.hpp"
#include "core/capture/simulator.hpp"
#include "core/capture/stillness.hpp"
#include "core/model/fit.hpp"
#include "core/model/gravity.hpp"
#include "core/model/outliers.hpp"
#include "tests/support/adxl_truth.hpp"

namespace icocal {
namespace {

using test_support::adxlTruth;

/// A session of realistic poses, from the simulator (simulatedPose): each hold 2 s at 100 Hz
/// of 4 mg white noise per axis (its mean has 0.28 mg of noise, and says so in its covariance)
/// plus a per-pose model error of `model_error_g` per axis (not in the covariance: no hold
/// length averages it away), and a hand that misses the target by ~2°.
struct PoseMaker {
  Calibration truth = adxlTruth();
  double white_g = 0.004;
  std::size_t samples = 200;
  double model_error_g = SimulatedSensor::kMemsPoseErrorG;
  double tilt = 0.03;  // a hand misses the target by ~2°

  Observation pose(const Vec3& target, std::mt19937_64& rng, double bias_g = 0.0) const {
    std::normal_distribution<double> n(0.0, 1.0);
    const Vec3 a = (target + tilt * Vec3(n(rng), n(rng), n(rng))).normalized();
    SimulatedSensor sensor;
    sensor.truth = truth;
    sensor.noise_g = white_g;
    sensor.pose_error_g = model_error_g;
    // A bias along gravity: the pose reads bias_g too much (a knock, a tilt during the hold).
    return simulatedPose(sensor, a, samples, 100.0, rng, bias_g);
  }
};

FitOptions realisticOptions() {
  FitOptions o;
  o.pose_model_error_g = 0.002;  // the documented MEMS default
  return o;
}

std::vector<int> tour(int poses) {
  std::vector<int> t;
  for (int k = 0; k < poses; ++k) t.push_back(k % kTargetCount);
  return t;
}

// --- Sub-models -------------------------------------------------------------------------

std::vector<Vec3> sixPositions(std::mt19937_64& rng, double max_tilt_deg) {
  // Each axis up and down, twice, each within max_tilt_deg of the axis.
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3> d;
  for (int rep = 0; rep < 2; ++rep) {
    for (int axis = 0; axis < 3; ++axis) {
      for (double sign : {1.0, -1.0}) {
        Vec3 a = Vec3::Zero();
        a(axis) = sign;
        const double tilt = u(rng) * max_tilt_deg * std::numbers::pi / 180.0;
        const double phi = u(rng) * 2 * std::numbers::pi;
        Vec3 p = Vec3::Zero();
        p((axis + 1) % 3) = std::cos(phi);
        p((axis + 2) % 3) = std::sin(phi);
        d.push_back((std::cos(tilt) * a + std::sin(tilt) * p).normalized());
      }
    }
  }
  return d;
}

TEST(SubModel, TheIcosahedronIdentifiesAllNine) {
  const auto& ico = icosahedronTargets();
  auto held = identifiableSubModel(ico);
  ASSERT_TRUE(held.ok()) << held.error().message;
  EXPECT_EQ(*held, kFitAll);
  // Its variance inflation is 1 for every parameter (by the definition of the reference).
  const Params vif = varianceInflation(ico);
  EXPECT_LT((vif - Params::Ones()).cwiseAbs().maxCoeff(), 1e-9) << vif.transpose();
}

TEST(SubModel, SixPositionsWithinFiveDegreesHoldTheCrossAxisTerms) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<Vec3> d = sixPositions(rng, 5.0);
    auto held = identifiableSubModel(d);
    ASSERT_TRUE(held.ok()) << held.error().message;
    EXPECT_EQ(*held, kHoldCrossAxis) << trial;
    EXPECT_EQ(modelName(*held), "offset-scale-6");
  }
  // Exactly on the axes: the same, not a refusal.
  std::vector<Vec3> axes;
  for (int axis = 0; axis < 3; ++axis)
    for (double s : {1.0, -1.0}) axes.push_back(s * Vec3::Unit(axis));
  auto held = identifiableSubModel(axes);
  ASSERT_TRUE(held.ok()) << held.error().message;
  EXPECT_EQ(*held, kHoldCrossAxis);
}

TEST(SubModel, OnlyOffsetsAndScalesUnidentifiedAreRefused) {
  // ±x, ±y and +z, twice, but never −z: Oz and Szz cannot be told apart (z reads 0 or 1).
  std::vector<Vec3> no_down;
  for (int rep = 0; rep < 2; ++rep)
    for (const Vec3& d : {Vec3(Vec3::UnitX()), Vec3(-Vec3::UnitX()), Vec3(Vec3::UnitY()),
                          Vec3(-Vec3::UnitY()), Vec3(Vec3::UnitZ())})
      no_down.push_back(d);
  auto held = identifiableSubModel(no_down);
  ASSERT_FALSE(held.ok());
  EXPECT_NE(held.error().message.find("Oz"), std::string::npos) << held.error().message;
  EXPECT_NE(held.error().message.find("Szz"), std::string::npos) << held.error().message;
  // All poses in one plane: Oz and Szz are not identified at all.
  std::vector<Vec3> plane;
  for (int k = 0; k < 12; ++k) plane.push_back(Vec3(std::cos(0.5 * k), std::sin(0.5 * k), 0.0));
  EXPECT_FALSE(identifiableSubModel(plane).ok());
  // A design that leaves one cross-axis term poorly determined holds only that one: the first
  // nine targets of Table 2 are rank 8.
  std::vector<Vec3> nine(icosahedronTargets().begin(), icosahedronTargets().begin() + 9);
  auto some = identifiableSubModel(nine);
  ASSERT_TRUE(some.ok()) << some.error().message;
  EXPECT_EQ(heldNames(*some).size(), 1u);
  EXPECT_EQ(modelName(*some), "symmetric-9-held-1");
}

TEST(SubModel, ASixPositionRecordingCalibratesOffsetsAndScalesWithin3SE) {
  // Issue 10: each axis twice, tilts under 5°, a realistic sensor. The fit holds the three
  // cross-axis terms, says so, and recovers offsets and scales within 3 standard errors.
  std::mt19937_64 rng(23);
  PoseMaker maker;
  Calibration truth = adxlTruth();
  truth.S = Mat3(adxlTruth().S.diagonal().asDiagonal());  // what 6 parameters can represent
  maker.truth = truth;
  maker.tilt = 0.0;
  int within = 0, total = 0;
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<Observation> obs;
    for (const Vec3& d : sixPositions(rng, 5.0)) obs.push_back(maker.pose(d, rng));
    auto fit = fitCalibration(obs, realisticOptions());
    ASSERT_TRUE(fit.ok()) << fit.error().message;
    EXPECT_EQ(fit->model, "offset-scale-6");
    EXPECT_EQ(heldNames(fit->held), (std::vector<std::string>{"Sxy", "Sxz", "Syz"}));
    EXPECT_EQ(fit->dof, 12 - 6);
    const Params p = fit->calibration.toParams(), t = truth.toParams();
    for (int k : {0, 3, 5, 6, 7, 8}) {
      ASSERT_GT(fit->standard_errors(k), 0.0);
      ++total;
      within += std::abs(p(k) - t(k)) < 3.0 * fit->standard_errors(k);
    }
    for (int k : {1, 2, 4}) {
      EXPECT_EQ(p(k), 0.0) << kParameterNames[k];
      EXPECT_EQ(fit->standard_errors(k), 0.0) << kParameterNames[k];
    }
    ASSERT_FALSE(fit->warnings.empty());
    EXPECT_NE(fit->warnings.back().find("Cross-axis terms not calibrated"), std::string::npos);
  }
  // 3 SE covers 99.7 % of a normal estimate; allow for 6 dof in the scale.
  EXPECT_GE(within, total * 97 / 100) << within << " of " << total;
}

TEST(SubModel, TheFullModelIsRefusedOnSixPositionsWhenAskedFor) {
  std::mt19937_64 rng(3);
  PoseMaker maker;
  maker.tilt = 0.0;
  std::vector<Observation> obs;
  for (const Vec3& d : sixPositions(rng, 0.0)) obs.push_back(maker.pose(d, rng));
  FitOptions o = realisticOptions();
  o.held = kFitAll;
  auto fit = fitCalibration(obs, o);
  ASSERT_FALSE(fit.ok());
  EXPECT_NE(fit.error().message.find("Sxy"), std::string::npos) << fit.error().message;
  // Asked for offset-scale-6 on the icosahedron, it holds them though they are identified.
  std::vector<Observation> ico;
  for (const Vec3& d : icosahedronTargets()) ico.push_back(maker.pose(d, rng));
  o.held = kHoldCrossAxis;
  auto six = fitCalibration(ico, o);
  ASSERT_TRUE(six.ok()) << six.error().message;
  EXPECT_EQ(six->model, "offset-scale-6");
  EXPECT_EQ(six->calibration.S(0, 1), 0.0);
  // The closed form holds them too (it drops the product terms of the regression).
  o.method = FitMethod::kClosedForm;
  auto closed = fitCalibration(ico, o);
  ASSERT_TRUE(closed.ok()) << closed.error().message;
  EXPECT_EQ(closed->calibration.S(1, 2), 0.0);
}

// --- The t distribution --------------------------------------------------------------------

TEST(StudentT, QuantilesMatchTables) {
  // Published two-sided 95 % and 99 % points.
  EXPECT_NEAR(studentTQuantileUpper(0.025, 1), 12.706, 1e-3);
  EXPECT_NEAR(studentTQuantileUpper(0.025, 3), 3.182, 1e-3);
  EXPECT_NEAR(studentTQuantileUpper(0.005, 10), 3.169, 1e-3);
  EXPECT_NEAR(studentTQuantileUpper(0.025, 30), 2.042, 1e-3);
  EXPECT_NEAR(studentTQuantileUpper(0.025, INFINITY), 1.960, 1e-3);
  EXPECT_NEAR(studentTUpperTail(0.0, 7), 0.5, 1e-12);
  EXPECT_NEAR(studentTUpperTail(-2.0, 5) + studentTUpperTail(2.0, 5), 1.0, 1e-12);
}

// --- The outlier test ------------------------------------------------------------------------

int oppositeOf(int k) {
  const auto& t = icosahedronTargets();
  for (int j = 0; j < kTargetCount; ++j)
    if ((t[static_cast<std::size_t>(j)] + t[static_cast<std::size_t>(k)]).norm() < 1e-9) return j;
  return -1;
}

struct Rates {
  int sessions = 0;
  int flagged = 0;      // sessions with any outlier
  int found = 0;        // sessions whose first outlier is the biased pose (or its twin)
  int found_exact = 0;  // … is exactly the biased pose
};

Rates outlierMonteCarlo(int poses, int biased, double bias_g, int sessions, std::uint64_t seed,
                        const std::vector<int>& extra = {}, const OutlierOptions& oo = {}) {
  std::mt19937_64 rng(seed);
  PoseMaker maker;
  const FitOptions fo = realisticOptions();
  Rates rates;
  std::vector<int> targets = tour(poses);
  targets.insert(targets.end(), extra.begin(), extra.end());
  for (int s = 0; s < sessions; ++s) {
    std::vector<Observation> obs;
    for (std::size_t i = 0; i < targets.size(); ++i) {
      const Vec3& t = icosahedronTargets()[static_cast<std::size_t>(targets[i])];
      obs.push_back(maker.pose(t, rng, static_cast<int>(i) == biased ? bias_g : 0.0));
    }
    auto fit = fitCalibration(obs, fo);
    if (!fit) {
      ADD_FAILURE() << fit.error().message;
      continue;
    }
    ++rates.sessions;
    const OutlierReport report = checkOutliers(obs, *fit, fo, oo);
    EXPECT_TRUE(report.tested);
    if (report.outliers.empty()) continue;
    ++rates.flagged;
    const std::size_t first = report.outliers.front();
    const int twin = report.poses[first].twin;
    rates.found_exact += static_cast<int>(first) == biased;
    rates.found += static_cast<int>(first) == biased || twin == biased;
  }
  return rates;
}

TEST(Outliers, CleanSessionsOf10To12PosesRarelyFlagAPose) {
  // 4 mg white noise and 2 mg per-pose model error: at most 2 % of sessions flag a pose.
  for (int poses : {10, 11, 12}) {
    const Rates r = outlierMonteCarlo(poses, -1, 0.0, 1000, 100 + poses);
    EXPECT_LE(r.flagged, r.sessions * 2 / 100)
        << poses << " poses: " << r.flagged << " of " << r.sessions;
  }
}

TEST(Outliers, AThirtyMgPoseIsFlaggedAtTwelvePoses) {
  const Rates r = outlierMonteCarlo(12, 4, 0.030, 1000, 7);
  EXPECT_GE(r.found, r.sessions * 95 / 100) << r.found << " of " << r.sessions;
}

TEST(Outliers, AFifteenMgPoseIsFlaggedAtTwentyFourPoses) {
  const Rates r = outlierMonteCarlo(24, 16, 0.015, 1000, 8);
  EXPECT_GE(r.found_exact, r.sessions * 95 / 100) << r.found_exact << " of " << r.sessions;
}

TEST(Outliers, AtTwelvePosesABadPoseAndItsOppositeCannotBeToldApart) {
  // Target k and −target k have residual correlation −1 at the 12 icosahedron poses.
  std::mt19937_64 rng(5);
  PoseMaker maker;
  maker.tilt = 0.0;
  maker.model_error_g = 0.0;
  std::vector<Observation> obs;
  for (const Vec3& t : icosahedronTargets()) obs.push_back(maker.pose(t, rng));
  const FitOptions fo = realisticOptions();
  auto fit = fitCalibration(obs, fo);
  ASSERT_TRUE(fit.ok());
  const OutlierReport report = checkOutliers(obs, *fit, fo);
  const auto& targets = icosahedronTargets();
  for (std::size_t i = 0; i < obs.size(); ++i) {
    EXPECT_NEAR(report.poses[i].leverage, 0.75, 0.01) << i;
    ASSERT_GE(report.poses[i].twin, 0) << i;
    const Vec3 sum = targets[i] + targets[static_cast<std::size_t>(report.poses[i].twin)];
    EXPECT_LT(sum.norm(), 1e-9) << "pose " << i << " twin " << report.poses[i].twin;
    EXPECT_NEAR(std::abs(report.poses[i].t),
                std::abs(report.poses[static_cast<std::size_t>(report.poses[i].twin)].t), 0.02);
  }
  // The biased pose is found as "it or its twin" (~all sessions), exactly only by chance.
  const Rates r = outlierMonteCarlo(12, 4, 0.030, 400, 17);
  EXPECT_GE(r.found, r.sessions * 95 / 100);
  EXPECT_LT(r.found_exact, r.sessions * 70 / 100);
}

TEST(Outliers, AThirteenthPoseAtTheBadTargetFindsIt) {
  // Pose 4 (target 5) is off by 15 mg. A second pose at it tells it from its opposite.
  const int bad = 4, opposite = oppositeOf(bad);
  ASSERT_GE(opposite, 0);
  const Rates r = outlierMonteCarlo(12, bad, 0.015, 1000, 31, {bad});
  EXPECT_GE(r.found_exact, r.sessions * 95 / 100) << r.found_exact << " of " << r.sessions;
  // A 13th pose at any other target leaves the pair tied: the bad one is named as "it or its
  // opposite" but picked out no better than by a coin.
  for (int other = 0; other < kTargetCount; ++other) {
    if (other == bad || other == opposite) continue;
    const Rates e = outlierMonteCarlo(12, bad, 0.015, 200, 50 + other, {other});
    EXPECT_LT(e.found_exact, e.sessions * 75 / 100) << "13th at target " << other + 1;
  }
}

TEST(Outliers, NoResidualDegreeOfFreedomMeansNoTest) {
  // Nine poses for nine parameters: the fit passes through them all.
  std::mt19937_64 rng(2);
  PoseMaker maker;
  maker.tilt = 0.15;  // a generic (rank 9) set of nine
  std::vector<Observation> obs;
  for (int k = 0; k < 9; ++k) obs.push_back(maker.pose(icosahedronTargets()[k], rng));
  FitOptions fo = realisticOptions();
  fo.held = kFitAll;
  auto fit = fitCalibration(obs, fo);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  ASSERT_EQ(fit->dof, 0);
  const OutlierReport report = checkOutliers(obs, *fit, fo);
  EXPECT_FALSE(report.tested);
  EXPECT_EQ(report.more_poses_needed, 1);
  EXPECT_TRUE(report.outliers.empty());
}

// --- Correlated noise ------------------------------------------------------------------------

TEST(CorrelatedNoise, StandardErrorsOfAr1NoiseMatchTheMonteCarloSpread) {
  // AR(1) noise, correlation time 0.1 s at 100 Hz (ρ = e^−0.1 = 0.905), 4 mg per axis: the
  // simulator's tour (two tours of 3 s holds, counts rounded at 256 LSB/g) through the
  // stillness detector. The reported standard errors must be within ±20 % of the spread of
  // the estimates (with white-noise SEs they are 4.4× too small).
  SimulatedSensor sensor = SimulatedSensor::adxl345(41);
  sensor.noise_correlation_s = 0.1;
  ASSERT_NEAR(sensor.noise_g, 0.004, 1e-9);
  TourOptions tour;
  tour.order = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
  tour.hold_s = 3.0;
  tour.move_s = 1.0;
  tour.tilt_error_deg = 3.0;
  const int trials = 300;
  Params sum = Params::Zero(), sum2 = Params::Zero(), se = Params::Zero();
  double chi2_per_dof = 0.0;
  const Params p0 = sensor.truth.toParams();
  for (int trial = 0; trial < trials; ++trial) {
    tour.seed = 1000 + static_cast<std::uint64_t>(trial);
    SimulatedTour t(sensor, tour);
    StillnessDetector d({}, sensor.units);
    std::vector<Observation> obs;
    Sample s;
    while (t.next(s))
      if (d.push(s) == StillEvent::kRunEnded) obs.push_back(d.lastRun());
    if (d.finish()) obs.push_back(d.lastRun());
    ASSERT_EQ(obs.size(), 24u) << "trial " << trial;
    for (const Observation& o : obs) ASSERT_GE(o.samples, 200u) << "trial " << trial;
    auto fit = fitCalibration(obs);  // no per-pose model error here: the noise alone
    ASSERT_TRUE(fit.ok()) << fit.error().message;
    const Params dp = fit->calibration.toParams() - p0;
    sum += dp;
    sum2 += dp.cwiseAbs2();
    se += fit->standard_errors;
    chi2_per_dof += fit->chi2 / fit->dof;
  }
  // The poses' own covariances are right: χ²/dof is 1.07 on average (measured; a little over
  // 1 because each pose's variance is itself estimated from ~15 independent samples' worth).
  // Broken once each: AR(1) from the lag-1 autocorrelation alone gives 1.82 (the white part of
  // the noise, here the rounding to counts, hides the correlation: 1.74 before this estimator),
  // without the mean's bias 1.28, without any effective sample size about 19. The SE ratio
  // below alone would not show it: max(1, χ²/dof) widens white-noise SEs by the same 4.4×.
  EXPECT_GT(chi2_per_dof / trials, 0.95);
  EXPECT_LT(chi2_per_dof / trials, 1.2);
  const Params mean = sum / trials;
  const Params spread = ((sum2 / trials - mean.cwiseAbs2()) * trials / (trials - 1.0)).cwiseSqrt();
  const Params reported = se / trials;
  for (int k = 0; k < kParameterCount; ++k) {
    const double ratio = reported(k) / spread(k);
    EXPECT_GT(ratio, 0.8) << kParameterNames[k];
    EXPECT_LT(ratio, 1.2) << kParameterNames[k];
  }
}

// --- Local gravity ---------------------------------------------------------------------------

TEST(Gravity, Wgs84NormalGravityMatchesPublishedValues) {
  EXPECT_NEAR(normalGravityWgs84(0.0), 9.7803, 5e-5);
  EXPECT_NEAR(normalGravityWgs84(90.0), 9.8322, 5e-5);
  EXPECT_NEAR(normalGravityWgs84(-90.0), 9.8322, 5e-5);
  EXPECT_NEAR(normalGravityWgs84(45.0), 9.8062, 5e-5);
  EXPECT_NEAR(normalGravityWgs84(60.0), 9.8192, 5e-5);
  auto up = localGravity(60.0, 1000.0);
  ASSERT_TRUE(up.ok());
  EXPECT_NEAR(*up, 9.8192 - 0.003086, 5e-5);
  EXPECT_FALSE(localGravity(91.0).ok());
  EXPECT_FALSE(localGravity(0.0, 20000.0).ok());
  EXPECT_FALSE(checkGravity(1.0).ok());  // in g, not m/s²
  EXPECT_NE(checkGravity(1.0).error().message.find("m/s²"), std::string::npos);
  EXPECT_TRUE(checkGravity(9.81).ok());
}

// The one conversion from what a person gives to the setting a calibration file records, shared
// by the CLI (--gravity, --latitude/--altitude) and the app's Local gravity setting.
TEST(Gravity, ValueAndLatitudeBecomeTheSettingTheFileRecords) {
  const auto value = gravityFromValue(9.8123);
  ASSERT_TRUE(value.ok());
  EXPECT_EQ(value->g_m_s2, 9.8123);
  EXPECT_TRUE(value->set);
  EXPECT_EQ(value->source, "given by the user");
  EXPECT_EQ(gravitySettingText(*value),
            "9.81230 m/s² (given by the user); output in units of local g");
  const auto located = gravityFromLatitude(60.0, 1000.0);
  ASSERT_TRUE(located.ok());
  EXPECT_NEAR(located->g_m_s2, 9.8192 - 0.003086, 5e-5);
  EXPECT_EQ(located->g_m_s2, *localGravity(60.0, 1000.0));
  EXPECT_TRUE(located->set);
  EXPECT_EQ(located->source, "WGS-84 normal gravity at latitude 60.0000°, altitude 1000 m");
  EXPECT_EQ(gravityFromLatitude(-33.8688)->source,
            "WGS-84 normal gravity at latitude -33.8688°, altitude 0 m");
  // Out of range: refused with what was wrong, never a setting.
  const auto in_g = gravityFromValue(1.0);
  ASSERT_FALSE(in_g.ok());
  EXPECT_NE(in_g.error().message.find("m/s²"), std::string::npos) << in_g.error().message;
  EXPECT_FALSE(gravityFromValue(std::nan("")).ok());
  const auto north = gravityFromLatitude(95.0);
  ASSERT_FALSE(north.ok());
  EXPECT_NE(north.error().message.find("-90 and 90"), std::string::npos) << north.error().message;
  EXPECT_FALSE(gravityFromLatitude(45.0, 12000.0).ok());
  // Not set: standard g assumed, and the text says how to set it.
  EXPECT_EQ(gravitySettingText(GravitySetting{}),
            "not set: standard g assumed (9.80665 m/s²); output in units of local g (give the "
            "latitude or the local gravity when calibrating)");
}

TEST(Gravity, ACalibrationAtLatitude60ReadsOneLocalG) {
  // A sensor whose sensitivity is exact per standard g, calibrated at 60° N: it reads
  // |v| = 9.8192 / 9.80665 = 1.00128 standard g. Calibrated, it reads 1 local g, and
  // converts to 9.8192 m/s² with the local value (not 9.80665).
  const double g_local = normalGravityWgs84(60.0);
  std::mt19937_64 rng(60);
  PoseMaker maker;
  maker.truth = Calibration{};
  maker.model_error_g = 0.0;
  std::vector<Observation> obs;
  for (const Vec3& t : icosahedronTargets()) {
    Observation o = maker.pose(t, rng);
    o.mean *= g_local / kStandardGravity;
    obs.push_back(o);
  }
  auto fit = fitCalibration(obs, realisticOptions());
  ASSERT_TRUE(fit.ok());
  for (const Observation& o : obs) {
    const double a = fit->calibration.apply(o.mean).norm();
    EXPECT_NEAR(a, 1.0, 0.002);
    EXPECT_NEAR(a * g_local, 9.8192, 0.02);
  }
  EXPECT_NEAR(fit->calibration.S.trace() / 3.0, kStandardGravity / g_local, 3e-4);
}

// --- Temperature span and the reasons' numbers --------------------------------------------

/// A Session (the app's) of the 12 targets, each pose at the temperature temp(k).
Session sessionAt(const std::function<double(int)>& temp, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  PoseMaker maker;
  Session session;
  for (int k = 0; k < kTargetCount; ++k) {
    Observation o = maker.pose(icosahedronTargets()[static_cast<std::size_t>(k)], rng);
    o.temperature = temp(k);
    o.target = k;
    auto added = session.addObservation(o);
    EXPECT_TRUE(added.ok()) << added.error().message;
  }
  return session;
}

TEST(Verdict, APoseSpanOfMoreThanTwoDegreesIsWarnedInTheSession) {
  Session warm = sessionAt([](int k) { return 20.0 + 0.26 * k; }, 61);  // 2.86 °C
  const SessionSnapshot& w = warm.snapshot();
  EXPECT_NEAR(w.temperature_span_c, 2.86, 1e-9);
  ASSERT_FALSE(w.verdict.reasons.empty());
  EXPECT_EQ(w.verdict.reasons.back(),
            "Warning: the temperature changed by 2.9 °C over the poses (more than 2.0 °C); the "
            "model has no temperature term, so calibrate at a steady temperature.");
  Session steady = sessionAt([](int k) { return 20.0 + 0.15 * k; }, 61);  // 1.65 °C
  EXPECT_NEAR(steady.snapshot().temperature_span_c, 1.65, 1e-9);
  for (const std::string& r : steady.snapshot().verdict.reasons)
    EXPECT_EQ(r.find("temperature"), std::string::npos) << r;
  // The limit is a setting (VerdictThresholds::max_temperature_span_c, 2 °C by default).
  EXPECT_EQ(VerdictThresholds{}.max_temperature_span_c, 2.0);
}

TEST(Verdict, ReasonsKeepTheirDecimalPointUnderAGermanLocale) {
  // printf's "%.1f" follows setlocale(LC_ALL, …): "2,9 °C" under de_DE. The reasons do not.
  ASSERT_NE(std::setlocale(LC_ALL, "de_DE.UTF-8"), nullptr)
      << "the de_DE.UTF-8 locale is missing: scripts/setup generates it";
  char probe[16];
  std::snprintf(probe, sizeof probe, "%.1f", 2.5);
  EXPECT_STREQ(probe, "2,5");  // the locale is really in force
  Session warm = sessionAt([](int k) { return 20.0 + 0.26 * k; }, 61);
  const std::vector<std::string> reasons = warm.snapshot().verdict.reasons;
  std::setlocale(LC_ALL, "C");
  ASSERT_FALSE(reasons.empty());
  EXPECT_NE(reasons.back().find("changed by 2.9 °C"), std::string::npos) << reasons.back();
  EXPECT_NE(reasons.back().find("more than 2.0 °C"), std::string::npos) << reasons.back();
  for (const std::string& r : reasons) {
    // No digit, comma, digit anywhere ("99,9 %", "0,0012").
    for (std::size_t i = 1; i + 1 < r.size(); ++i)
      EXPECT_FALSE(r[i] == ',' && std::isdigit(static_cast<unsigned char>(r[i - 1])) &&
                   std::isdigit(static_cast<unsigned char>(r[i + 1])))
          << r;
  }
}

TEST(Verdict, AtTwelvePosesTheVerdictNamesTheBadPoseAndItsOpposite) {
  // Target 5 (index 4) knocked by 30 mg at the 12 poses: the verdict cannot say which of the
  // pair is off, so it names both, and what to retake first.
  const int opposite = oppositeOf(4);
  ASSERT_GE(opposite, 0);
  std::mt19937_64 rng(81);
  PoseMaker maker;
  std::vector<Observation> obs;
  for (int k = 0; k < kTargetCount; ++k) {
    obs.push_back(
        maker.pose(icosahedronTargets()[static_cast<std::size_t>(k)], rng, k == 4 ? 0.030 : 0.0));
    obs.back().target = k;
  }
  const FitOptions fo = realisticOptions();
  auto fit = fitCalibration(obs, fo);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  const PosesVerdict v = judgePoses(obs, *fit, 1000 * std::sqrt(fit->mse_after_g2), fo, {});
  ASSERT_FALSE(v.verdict.good_enough);
  const std::string o = std::to_string(opposite + 1);
  const std::string a = "Target 5 or its opposite, target " + o + ", is off by about ";
  const std::string b = " mg: retake target 5; if they still disagree, retake target " + o + ".";
  const std::string c = "Target " + o + " or its opposite, target 5, is off by about ";
  const std::string d = " mg: retake target " + o + "; if they still disagree, retake target 5.";
  bool named = false;
  for (const std::string& r : v.verdict.reasons)
    named = named || (r.find(a) == 0 && r.find(b) != std::string::npos) ||
            (r.find(c) == 0 && r.find(d) != std::string::npos);
  EXPECT_TRUE(named) << ::testing::PrintToString(v.verdict.reasons);
  // Named once, as a pair: no second line for the opposite alone.
  int lines = 0;
  for (const std::string& r : v.verdict.reasons)
    lines += r.find("is off by about") != std::string::npos;
  EXPECT_EQ(lines, 1) << ::testing::PrintToString(v.verdict.reasons);
}

TEST(Verdict, StandardErrorsOverTheLimitAskForMorePosesNotLongerHoldsWhenModelErrorRules) {
  // 3 mg of per-pose model error against 0.28 mg of hold noise: at 12 poses the scales' SEs
  // are over 0.2 %, and holding longer would not change that.
  const auto advice = [](double model_error_g, double white_g) {
    std::mt19937_64 rng(85);
    PoseMaker maker;
    maker.model_error_g = model_error_g;
    maker.white_g = white_g;
    std::vector<Observation> obs;
    for (int k = 0; k < kTargetCount; ++k) {
      obs.push_back(maker.pose(icosahedronTargets()[static_cast<std::size_t>(k)], rng));
      obs.back().target = k;
    }
    FitOptions fo;
    fo.pose_model_error_g = model_error_g;
    auto fit = fitCalibration(obs, fo);
    EXPECT_TRUE(fit.ok());
    const PosesVerdict v = judgePoses(obs, *fit, 1000 * std::sqrt(fit->mse_after_g2), fo, {});
    std::string lines;
    for (const std::string& r : v.verdict.reasons)
      if (r.rfind("Standard error of", 0) == 0) lines += r + "\n";
    return lines;
  };
  const std::string model = advice(0.003, 0.004);
  ASSERT_FALSE(model.empty());
  EXPECT_EQ(model.find("hold each longer"), std::string::npos) << model;
  EXPECT_NE(model.find("take more poses, e.g. between the targets (holding each longer "
                       "does not help: the part's 3.0 mg of per-pose error outweighs a hold's "
                       "0.3 mg of noise)."),
            std::string::npos)
      << model;
  // Noisy holds (40 mg white noise: 2.8 mg per 2 s mean) and little model error: a longer hold
  // does help.
  const std::string noisy = advice(0.0005, 0.040);
  ASSERT_FALSE(noisy.empty());
  EXPECT_NE(noisy.find("): take more poses or hold each longer."), std::string::npos) << noisy;
}

TEST(Verdict, AtTenPosesABadPoseIsNotPinnedOnAnother) {
  // Ten poses for nine parameters leave one residual degree of freedom: every pose's residual
  // is the same number up to its sign and scale, so the test sees that one pose is off but not
  // which. It must say so, name none as the outlier, and not call two of them opposite.
  const int bad = 2;
  std::mt19937_64 rng(83);
  PoseMaker maker;
  std::vector<Observation> obs;
  for (int k = 0; k < 10; ++k) {
    obs.push_back(
        maker.pose(icosahedronTargets()[static_cast<std::size_t>(k)], rng, k == bad ? 0.060 : 0.0));
    obs.back().target = k;
  }
  const FitOptions fo = realisticOptions();
  auto fit = fitCalibration(obs, fo);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  ASSERT_EQ(fit->dof, 1);
  const PosesVerdict v = judgePoses(obs, *fit, 1000 * std::sqrt(fit->mse_after_g2), fo, {});
  ASSERT_TRUE(v.outliers.tested);
  for (const PoseCheck& c : v.outliers.poses) EXPECT_EQ(c.tied.size(), 9u);
  EXPECT_FALSE(v.verdict.good_enough);
  EXPECT_TRUE(v.verdict.outliers.empty()) << ::testing::PrintToString(v.verdict.outliers);
  ASSERT_EQ(v.verdict.undecided.size(), 10u);
  bool said = false;
  for (const std::string& r : v.verdict.reasons) {
    EXPECT_EQ(r.find("opposite"), std::string::npos) << r;
    EXPECT_EQ(r.find("is an outlier"), std::string::npos) << r;
    said =
        said || (r.find("The poses disagree: one of target 1, target 2, target 3, ") == 0 &&
                 r.find("and 10 poses cannot tell which. Capture more poses") != std::string::npos);
  }
  EXPECT_TRUE(said) << ::testing::PrintToString(v.verdict.reasons);
  // Clean, the same ten poses pass the test: the undecided line is the bias, not the count.
  std::mt19937_64 clean_rng(83);
  std::vector<Observation> clean;
  for (int k = 0; k < 10; ++k)
    clean.push_back(maker.pose(icosahedronTargets()[static_cast<std::size_t>(k)], clean_rng));
  auto clean_fit = fitCalibration(clean, fo);
  ASSERT_TRUE(clean_fit.ok());
  const PosesVerdict cv =
      judgePoses(clean, *clean_fit, 1000 * std::sqrt(clean_fit->mse_after_g2), fo, {});
  EXPECT_TRUE(cv.verdict.undecided.empty());
  EXPECT_TRUE(cv.outliers.outliers.empty());
}

TEST(Outliers, ElevenPosesNameTheBadOneOrLeaveItUndecidedNeverAnother) {
  // Two residual degrees of freedom: a 40 mg pose is found (as it or its tied pose) in over
  // half the sessions; when the test cannot tell, it says so instead of naming a good pose.
  std::mt19937_64 rng(84);
  PoseMaker maker;
  const FitOptions fo = realisticOptions();
  int found = 0, undecided = 0, wrong = 0;
  const int sessions = 300;
  for (int s = 0; s < sessions; ++s) {
    const int bad = s % 11;
    std::vector<Observation> obs;
    for (int k = 0; k < 11; ++k)
      obs.push_back(maker.pose(icosahedronTargets()[static_cast<std::size_t>(k)], rng,
                               k == bad ? 0.040 : 0.0));
    auto fit = fitCalibration(obs, fo);
    ASSERT_TRUE(fit.ok());
    const OutlierReport r = checkOutliers(obs, *fit, fo);
    if (!r.undecided.empty()) {
      ++undecided;
      EXPECT_TRUE(std::find(r.undecided.begin(), r.undecided.end(), bad) != r.undecided.end());
      continue;
    }
    if (r.outliers.empty()) continue;
    const std::size_t first = r.outliers.front();
    const auto& tied = r.poses[first].tied;
    if (static_cast<int>(first) == bad || std::find(tied.begin(), tied.end(), bad) != tied.end())
      ++found;
    else
      ++wrong;
  }
  // Measured: 177 found, 95 undecided, 1 wrong of 300. With ties only at |correlation| ≥ 0.99
  // (broken once), 7 of 300 name a good pose.
  EXPECT_GE(found, sessions * 50 / 100) << found << " found, " << undecided << " undecided";
  EXPECT_GE(found + undecided, sessions * 85 / 100) << found << " + " << undecided;
  EXPECT_LE(wrong, sessions * 2 / 100) << wrong << " wrong";
}

}  // namespace
}  // namespace icocal
