// The gyroscope from the turns of a desk tour: the integrator (against closed-form rotations
// and its Jacobian against central differences), the simulator's rates, the fit on Monte Carlo
// tours of a realistic MEMS part and of a much better one (T and b within 3 SE, SEs within
// ±20 % of the spread), the one-axis design, the RMS turn error, a factory-calibrated part.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/model/gyro_fit.hpp"
#include "core/model/gyro_model.hpp"
#include "tests/support/adxl_truth.hpp"
#include "tests/support/gyro_tour.hpp"

namespace icocal {
namespace {

using test_support::GyroTourData;
using test_support::runGyroPipeline;
using test_support::simulateGyroTour;

constexpr double kPi = std::numbers::pi;

// A turn R(t) = exp(a(t) k1) exp(b(t) k2): its body rate ω = ȧ R2ᵀ k1 + ḃ k2 changes axis all
// the time (coning), sampled at `rate_hz`; the exact rotation from start to end is R(0)ᵀ R(T).
struct ConingTurn {
  std::vector<RateSample> samples;
  Mat3 exact;
};

ConingTurn coningTurn(double rate_hz, double duration_s = 2.0) {
  const Vec3 k1 = Vec3(0.3, -0.5, 0.8).normalized(), k2 = Vec3(1, 0.2, 0).normalized();
  const auto a = [&](double t) { return 0.5 * kPi * 0.5 * (1 - std::cos(kPi * t / duration_s)); };
  const auto da = [&](double t) { return 0.25 * kPi * kPi / duration_s * std::sin(kPi * t / duration_s); };
  const auto b = [&](double t) { return kPi / 3 * std::sin(2 * kPi * t / duration_s); };
  const auto db = [&](double t) { return kPi / 3 * 2 * kPi / duration_s * std::cos(2 * kPi * t / duration_s); };
  const auto R = [&](double t) {
    return Mat3(Eigen::AngleAxisd(a(t), k1).toRotationMatrix() *
                Eigen::AngleAxisd(b(t), k2).toRotationMatrix());
  };
  ConingTurn c;
  const int n = int(std::lround(duration_s * rate_hz));
  for (int i = 0; i <= n; ++i) {
    const double t = duration_s * i / n;
    const Mat3 R2 = Eigen::AngleAxisd(b(t), k2).toRotationMatrix();
    const Vec3 w = (da(t) * R2.transpose() * k1 + db(t) * k2) / kDegToRad;  // °/s
    c.samples.push_back(RateSample{t, w});
  }
  c.exact = R(0).transpose() * R(duration_s);
  return c;
}

TEST(GyroIntegrator, ConingTurnAt100HzIsExactToWellUnderTheNoise) {
  const ConingTurn c = coningTurn(100.0);
  const TurnRotation r = integrateTurn(c.samples, GyroCalibration{});
  const double error_deg = rotationVector(c.exact.transpose() * r.R).norm() / kDegToRad;
  const double turned_deg = rotationVector(c.exact).norm() / kDegToRad;
  EXPECT_GT(turned_deg, 60.0);
  // Gravity directions carry ~0.1° of error; the integrator must be far below that, on a turn
  // far faster than a hand's (rates up to 200 °/s, the axis turning all the time).
  EXPECT_LT(error_deg, 0.01) << turned_deg;
  // Second order: 4× the step, 16× the error (within 25 %).
  const ConingTurn slow = coningTurn(25.0);
  const double slow_error = rotationVector(slow.exact.transpose() *
                                           integrateTurn(slow.samples, GyroCalibration{}).R)
                                .norm() /
                            kDegToRad;
  EXPECT_NEAR(slow_error / error_deg, 16.0, 4.0) << slow_error << " vs " << error_deg;
  RecordProperty("coning_error_100hz_deg", std::to_string(error_deg));
}

TEST(GyroIntegrator, JacobianMatchesCentralDifferences) {
  const ConingTurn c = coningTurn(50.0);
  GyroCalibration cal;
  cal.T << 1.02, 0.03, -0.01, -0.02, 0.98, 0.04, 0.01, -0.03, 1.01;
  cal.b = Vec3(0.5, -1.0, 2.0);
  const TurnRotation r = integrateTurn(c.samples, cal, NAN, true);
  const GyroParams p = cal.toParams();
  for (int j = 0; j < kGyroParameterCount; ++j) {
    const double h = 1e-6;
    GyroParams plus = p, minus = p;
    plus(j) += h;
    minus(j) -= h;
    const Mat3 Rp = integrateTurn(c.samples, GyroCalibration::fromParams(plus)).R;
    const Mat3 Rm = integrateTurn(c.samples, GyroCalibration::fromParams(minus)).R;
    const Vec3 numeric = rotationVector(Rp * Rm.transpose()) / (2 * h);
    EXPECT_LT((numeric - r.G.col(j)).norm(), 1e-6 * std::max(1.0, numeric.norm()))
        << kGyroParameterNames[j] << ": " << numeric.transpose() << " vs "
        << r.G.col(j).transpose();
  }
}

TEST(GyroSimulator, TourRatesIntegrateToTheTourOrientation) {
  TourOptions o;
  o.seed = 5;
  SimulatedTour tour(SimulatedSensor::adxl345(1), o);
  std::vector<RateSample> rates;
  Sample s;
  tour.next(s);
  const Eigen::Quaterniond start = tour.orientation();
  rates.push_back(RateSample{s.t, tour.rateBody()});
  while (tour.next(s) && s.t < 12.0) rates.push_back(RateSample{s.t, tour.rateBody()});
  const Mat3 exact = (start.inverse() * tour.orientation()).toRotationMatrix();
  const Mat3 integrated = integrateTurn(rates, GyroCalibration{}).R;
  EXPECT_GT(rotationVector(exact).norm() / kDegToRad, 30.0);
  // Three turns, each in error by O(Δt²) from the trapezoid at the eased ends (~0.005°).
  EXPECT_LT(rotationVector(exact.transpose() * integrated).norm() / kDegToRad, 0.03);
}

// Monte Carlo of tours: per term, the spread of the estimates, the mean reported SE, and how
// often a term was more than 3 SE from the truth.
struct MonteCarlo {
  GyroParams truth_error_sd = GyroParams::Zero();  // MC spread of (estimate − truth)
  GyroParams mean_se = GyroParams::Zero();
  int beyond_3se = 0, terms = 0, trials = 0, scaled = 0;
  double rms_after = 0, rms_before = 0, rms_noise = 0;
};

MonteCarlo monteCarlo(const SimulatedSensor& accel, const SimulatedGyro& gyro, int trials, std::uint64_t seed_base,
                      const GyroFitOptions& options = {}) {
  MonteCarlo mc;
  std::vector<GyroParams> errors;
  for (int k = 0; k < trials; ++k) {
    const GyroTourData d = simulateGyroTour(accel, gyro, TourOptions{}, seed_base + std::uint64_t(k));
    auto p = runGyroPipeline(d, accel.units, accel.pose_error_g, options);
    if (!p.gyro) {
      ADD_FAILURE() << p.gyro.error().message;
      continue;
    }
    const GyroFitResult& g = *p.gyro;
    const GyroParams e = g.calibration.toParams() - gyro.truth.toParams();
    errors.push_back(e);
    mc.mean_se += g.standard_errors;
    for (int j = 0; j < kGyroParameterCount; ++j, ++mc.terms)
      mc.beyond_3se += std::abs(e(j)) > 3 * g.standard_errors(j);
    mc.rms_after += g.rms_turn_error_after_deg;
    mc.rms_before += g.rms_turn_error_before_deg;
    // In-sample, the fit takes up its effective number of terms: the residuals keep dof/2K.
    mc.rms_noise += g.rms_turn_noise_deg * std::sqrt(g.dof / (2.0 * double(g.turns)));
    mc.scaled += g.covariance_scale > 1.0;
    ++mc.trials;
  }
  const double n = double(mc.trials);
  mc.mean_se /= n;
  GyroParams mean = GyroParams::Zero();
  for (const auto& e : errors) mean += e;
  mean /= n;
  for (const auto& e : errors) mc.truth_error_sd += (e - mean).cwiseAbs2();
  mc.truth_error_sd = (mc.truth_error_sd / (n - 1)).cwiseSqrt();
  mc.rms_after /= n;
  mc.rms_before /= n;
  mc.rms_noise /= n;
  return mc;
}

void expectMonteCarloAgrees(const MonteCarlo& mc) {
  ASSERT_GE(mc.trials, 100);
  // The noise model is right: the χ² test widens few fits (1 % expected at its 99 % point).
  EXPECT_LE(mc.scaled, mc.trials / 20) << mc.scaled << " of " << mc.trials << " widened";
  std::printf("widened %d of %d; beyond 3 SE %d of %d; rms before %.3f after %.3f noise %.3f\n",
              mc.scaled, mc.trials, mc.beyond_3se, mc.terms, mc.rms_before, mc.rms_after,
              mc.rms_noise);
  for (int j = 0; j < kGyroParameterCount; ++j)
    std::printf("  %s SE %.3g spread %.3g ratio %.3f\n", kGyroParameterNames[j], mc.mean_se(j),
                mc.truth_error_sd(j), mc.mean_se(j) / mc.truth_error_sd(j));
  for (int j = 0; j < kGyroParameterCount; ++j) {
    const double ratio = mc.mean_se(j) / mc.truth_error_sd(j);
    EXPECT_GT(ratio, 0.8) << kGyroParameterNames[j] << ": SE " << mc.mean_se(j) << ", spread "
                          << mc.truth_error_sd(j);
    EXPECT_LT(ratio, 1.2) << kGyroParameterNames[j] << ": SE " << mc.mean_se(j) << ", spread "
                          << mc.truth_error_sd(j);
  }
  // Beyond 3 SE: 0.27 % for a Gaussian; allow 1 %.
  EXPECT_LE(mc.beyond_3se, std::max(2, mc.terms / 100)) << mc.beyond_3se << " of " << mc.terms;
  // The turn error falls to the noise's level.
  EXPECT_GT(mc.rms_before, 4 * mc.rms_after);
  EXPECT_NEAR(mc.rms_after / mc.rms_noise, 1.0, 0.35) << mc.rms_after << " vs " << mc.rms_noise;
}

TEST(GyroFit, RealisticMemsTourMonteCarlo) {
  const SimulatedSensor accel = SimulatedSensor::adxl345(3).withMemsImperfections();
  const MonteCarlo mc = monteCarlo(accel, SimulatedGyro::mems(3), 200, 3000);
  expectMonteCarloAgrees(mc);
  RecordProperty("rms_turn_error_before_deg", std::to_string(mc.rms_before));
  RecordProperty("rms_turn_error_after_deg", std::to_string(mc.rms_after));
}

TEST(GyroFit, MuchBetterSensorMonteCarlo) {
  SimulatedSensor accel = SimulatedSensor::adxl345(4).withMemsImperfections();
  accel.pose_error_g = 0.0001;
  accel.noise_g = 0.0005;
  accel.units.sensitivity = 16384.0;  // a 16-bit part at ±2 g: its counts dither the noise
  SimulatedGyro gyro = SimulatedGyro::mems(4);
  gyro.noise_dps = 0.01;
  const MonteCarlo mc = monteCarlo(accel, gyro, 200, 1000);
  expectMonteCarloAgrees(mc);
}

TEST(GyroFit, OneAxisDesignNamesWhatItCannotDetermine) {
  // Every hold on the great circle across body z: every turn is about z.
  TourOptions o;
  o.tilt_error_deg = 0.0;
  for (double deg : {0.0, 70.0, 150.0, 230.0, 300.0, 20.0, 110.0, 200.0, 260.0, 340.0})
    o.directions.push_back(Vec3(std::cos(deg * kPi / 180), std::sin(deg * kPi / 180), 0.0));
  o.start_direction = o.directions.front();
  const SimulatedSensor accel = SimulatedSensor::adxl345(5).withMemsImperfections();
  const SimulatedGyro gyro = SimulatedGyro::mems(5);
  const GyroTourData d = simulateGyroTour(accel, gyro, o, 77);
  const auto p = runGyroPipeline(d, accel.units, accel.pose_error_g, {}, &accel.truth);
  ASSERT_TRUE(p.gyro.ok()) << p.gyro.error().message;
  const GyroFitResult& g = *p.gyro;
  EXPECT_GE(g.turns, 8u);
  const std::vector<std::string> expected = {"Txx", "Txy", "Tyx", "Tyy", "Tzx", "Tzy"};
  EXPECT_EQ(g.held_names, expected);
  // Those stay at the prior (T = I), not invented; the z column is calibrated within 3 SE.
  const GyroParams e = g.calibration.toParams() - gyro.truth.toParams();
  for (int j : {2, 5, 8}) {
    EXPECT_GT(g.determined_by_data(j), 0.95) << kGyroParameterNames[j];
    EXPECT_LT(std::abs(e(j)), 3 * g.standard_errors(j)) << kGyroParameterNames[j];
  }
  for (int j : {0, 1, 3, 4, 6, 7}) {
    EXPECT_LT(g.determined_by_data(j), 0.5) << kGyroParameterNames[j];
    EXPECT_LT(std::abs(g.calibration.toParams()(j) - GyroCalibration{}.toParams()(j)),
              2 * GyroPrior{}.sd()(j))
        << kGyroParameterNames[j];
  }
}

// The turn error of a calibration on a fresh tour of the same part (new noise, new poses):
// what a user sees after calibrating.
double heldOutTurnError(const SimulatedSensor& accel, const SimulatedGyro& gyro,
                        const GyroCalibration& c, std::uint64_t seed) {
  const GyroTourData d = simulateGyroTour(accel, gyro, TourOptions{}, seed);
  const auto p = runGyroPipeline(d, accel.units, accel.pose_error_g, {}, &accel.truth);
  double sum2 = 0;
  for (const GyroTurn& t : p.track.turns) {
    const auto from = std::size_t(t.from), to = std::size_t(t.to);
    const double e = turnErrorDeg(t, c, p.gravity.u[from], p.gravity.u[to], &p.track.stills[from],
                                  &p.track.stills[to]);
    sum2 += e * e;
  }
  return std::sqrt(sum2 / double(p.track.turns.size()));
}

TEST(GyroFit, FactoryCalibratedPartIsNeverMadeWorseThanNominal) {
  SimulatedSensor accel = SimulatedSensor::adxl345(6).withMemsImperfections();
  int worse = 0, worse_without_prior = 0;
  double ratio_sum = 0;
  const int parts = 12;
  for (int k = 0; k < parts; ++k) {
    const SimulatedGyro gyro = SimulatedGyro::factoryCalibrated(600 + std::uint64_t(k));
    const GyroTourData d = simulateGyroTour(accel, gyro, TourOptions{}, 900 + std::uint64_t(k));
    GyroFitOptions with_prior;
    with_prior.prior = GyroPrior::factoryCalibrated();
    GyroFitOptions flat;
    flat.prior = GyroPrior{1e3, 1e3, 1e3};  // no prior: nine terms fitted to the noise
    const auto fit = runGyroPipeline(d, accel.units, accel.pose_error_g, with_prior);
    const auto loose = runGyroPipeline(d, accel.units, accel.pose_error_g, flat);
    ASSERT_TRUE(fit.gyro.ok() && loose.gyro.ok());
    // Nominal: T = I with the bias from the same still poses (the part's factory scale).
    GyroCalibration nominal;
    nominal.b = fit.gyro->bias_from_stills;
    // On three fresh tours (new noise, new poses): what a user sees after calibrating.
    double e_nominal = 0, e_fit = 0, e_loose = 0;
    for (std::uint64_t tour = 0; tour < 3; ++tour) {
      const std::uint64_t fresh = 5000 + 10 * std::uint64_t(k) + tour;
      e_nominal += heldOutTurnError(accel, gyro, nominal, fresh) / 3;
      e_fit += heldOutTurnError(accel, gyro, fit.gyro->calibration, fresh) / 3;
      e_loose += heldOutTurnError(accel, gyro, loose.gyro->calibration, fresh) / 3;
    }
    std::printf("part %d: held-out RMS turn error nominal %.4f°, fit %.4f°, no prior %.4f°\n", k,
                e_nominal, e_fit, e_loose);
    ratio_sum += e_fit / e_nominal;
    // Worse by more than the comparison resolves (3 tours of 11 turns: a few %).
    worse += e_fit > e_nominal * 1.03;
    worse_without_prior += e_loose > e_nominal * 1.03;
  }
  EXPECT_EQ(worse, 0);
  EXPECT_LT(ratio_sum / parts, 1.0);  // and better on average
  // Without the prior the same fit does make some parts worse: the guard has something to guard.
  EXPECT_GT(worse_without_prior, 0);
}

TEST(GyroFit, BiasAndTemperatureSlopeFromStillPoses) {
  std::vector<GyroStill> stills;
  GravityDirections g;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  const Vec3 b(1.0, -2.0, 0.5), kg(0.02, -0.01, 0.03);
  for (int i = 0; i < 12; ++i) {
    GyroStill s;
    s.samples = 300;
    s.temperature = 20.0 + i;
    const double se = 0.05 / std::sqrt(300.0);
    s.mean = -(b + kg * (s.temperature - 25.5)) + se * Vec3(n(rng), n(rng), n(rng));
    s.covariance = Mat3::Identity() * se * se;
    s.noise_dps = 0.05;
    stills.push_back(s);
    g.u.push_back(Vec3::UnitZ());
  }
  g.covariance = Eigen::MatrixXd::Identity(36, 36) * 1e-6;
  const auto fit = fitGyroscope(stills, g, {});
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_NEAR(fit->calibration.reference_c, 25.5, 1e-9);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(fit->calibration.b[a], b[a], 3 * fit->standard_errors(9 + a));
    EXPECT_NEAR(fit->calibration.kg[a], kg[a], 3 * fit->kg_se[a]);
    EXPECT_LT(fit->kg_se[a], 0.001);
  }
  EXPECT_EQ(fit->turns, 0u);
  ASSERT_FALSE(fit->warnings.empty());
  // Without any still reading: refused, saying why.
  for (auto& s : stills) s.samples = 0;
  const auto none = fitGyroscope(stills, g, {});
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("no still pose"), std::string::npos);
}

}  // namespace
}  // namespace icocal
