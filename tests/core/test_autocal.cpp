// Free-living autocalibration: the temperature model's Jacobian, GGIR's real windows, a Monte
// Carlo of simulated 7-day recordings, the epoch finder on a sample stream, the desk top-up and
// the degenerate inputs.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/capture/epoch_finder.hpp"
#include "core/capture/free_living.hpp"
#include "core/files/autocal_run.hpp"
#include "core/model/autocal_fit.hpp"

namespace icocal {
namespace {

std::vector<StillEpoch> readGgirSphereData() {
  std::ifstream in(std::string(ICOCAL_TEST_DATA_DIR) + "/ggir_spheredata.csv");
  std::vector<StillEpoch> out;
  std::string line;
  std::getline(in, line);  // header
  std::uint32_t row = 0;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string f;
    std::vector<double> v;
    while (std::getline(ss, f, ',')) v.push_back(std::stod(f));
    if (v.size() != 8) continue;
    StillEpoch e;
    e.mean = Vec3(v[1], v[2], v[3]);
    e.sd = Vec3(v[4], v[5], v[6]);
    e.temperature = v[7];
    e.run = ++row;  // no times: each window its own cluster
    out.push_back(e);
  }
  return out;
}

TEST(AutocalFit, JacobianMatchesCentralDifferences) {
  TemperatureCalibration c = FreeLivingSimulator::randomTruth(3);
  const Vec3 v(0.3, -0.5, 0.8);
  const double t = 30.0;
  Params12 j;
  temperatureResidual(c, v, t, 1.0, &j);
  const Params12 p = c.toParams();
  for (int k = 0; k < kTemperatureParameterCount; ++k) {
    Params12 a = p, b = p;
    const double h = 1e-6;
    a(k) += h;
    b(k) -= h;
    const double ra = temperatureResidual(TemperatureCalibration::fromParams(a, 26, true), v, t, 1);
    const double rb = temperatureResidual(TemperatureCalibration::fromParams(b, 26, true), v, t, 1);
    // Off-diagonal S entries appear twice in the symmetric matrix: fromParams sets both.
    EXPECT_NEAR(j(k), (ra - rb) / (2 * h), 1e-7) << kTemperatureParameterNames[k];
  }
}

TEST(AutocalFit, GgirSphereDataBeatsGgir) {
  const std::vector<StillEpoch> windows = readGgirSphereData();
  ASSERT_EQ(windows.size(), 10958u);
  struct Variant {
    const char* name;
    HeldParameters held;
    TemperatureMode t;
    double huber;
  };
  const Variant variants[] = {
      {"offset-scale-6, no temperature", kHoldCrossAxis, TemperatureMode::kOff, 2.0},
      {"symmetric-9, no temperature", kFitAll, TemperatureMode::kOff, 2.0},
      {"offset-scale-6 + temperature", kHoldCrossAxis, TemperatureMode::kOn, 2.0},
      {"symmetric-9 + temperature (least squares)", kFitAll, TemperatureMode::kOn, 1e9},
      {"symmetric-9 + temperature (robust, default)", kFitAll, TemperatureMode::kAuto, 2.0},
  };
  double err[5];
  int i = 0;
  for (const Variant& v : variants) {
    AutocalOptions o;
    o.held = v.held;
    o.temperature = v.t;
    o.huber_c = v.huber;
    o.reject_z = v.huber > 100 ? 1e9 : o.reject_z;
    const auto start = std::chrono::steady_clock::now();
    auto fit = fitAutocalibration(windows, o);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    ASSERT_TRUE(fit.ok()) << v.name << ": " << fit.error().message;
    err[i++] = fit->error_after_mg;
    std::printf("  %-46s %.2f mg -> %.3f mg  (%d it, %.0f ms, %zu down-weighted, %zu rejected)\n",
                v.name, fit->error_before_mg, fit->error_after_mg, fit->iterations, ms,
                fit->downweighted, fit->rejected);
    EXPECT_NEAR(fit->error_before_mg, 14.89, 0.01);
  }
  EXPECT_LE(err[4], 1.85);  // the bar; GGIR reaches 2.29 mg
  // Temperature is worth about 0.6 mg on these windows, the cross-axis terms about 0.14 mg.
  EXPECT_LT(err[2], err[0] - 0.5);
  EXPECT_LT(err[4], err[1] - 0.5);
  EXPECT_LT(err[4], err[2] - 0.1);
  EXPECT_LT(err[1], err[0] - 0.2);
}

TEST(AutocalFit, GgirSphereDataScalesAndOffsetsAgreeWithGgirs) {
  const std::vector<StillEpoch> windows = readGgirSphereData();
  AutocalOptions o;
  o.held = kHoldCrossAxis;
  auto fit = fitAutocalibration(windows, o);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  ASSERT_TRUE(fit->calibration.uses_temperature);
  // GGIR: a = (v + offset) · scale + (T − T̄) · tempoffset; ours: a = S (v + O + K (T − T0)),
  // so S = scale, O = offset, K = tempoffset / scale. Scales and offsets agree; K does not
  // (ours 0.20, 0.27, 1.3 mg/°C; GGIR's 0.99, 0.39, 1.34): GGIR's K_x is not at the optimum,
  // since its own coefficients give 2.29 mg and ours 1.96 mg with the same model.
  const Vec3 scale(1.0008747, 0.9952452, 0.9977318);
  const Vec3 offset(-0.006805035, 0.003756320, 0.015288441);
  const Vec3 tempoffset(0.000991308, 0.000384318, 0.001337630);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(fit->calibration.base.S(k, k), scale(k), 0.003) << k;
    EXPECT_NEAR(fit->calibration.base.O(k), offset(k), 0.004) << k;
    if (k == 2) {
      EXPECT_NEAR(fit->calibration.K(k), tempoffset(k) / scale(k), 0.0001) << k;
    }
  }
  EXPECT_LT(fit->error_after_mg, 2.0);
}

TEST(AutocalFit, SimulatedWeeksRecoverTruthWithHonestStandardErrors) {
  // Monte Carlo over 7-day schedules and noise with one truth: every estimate within 3 of its
  // standard errors, and the mean standard error within ±25 % of the spread of the estimates.
  const TemperatureCalibration truth = FreeLivingSimulator::randomTruth(42);
  constexpr int kRuns = 60;
  std::vector<Params12> est;
  Params12 se_sum = Params12::Zero();
  int outside = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int r = 0; r < kRuns; ++r) {
    FreeLivingOptions fo;
    fo.seed = 1000 + static_cast<std::uint64_t>(r);
    const FreeLivingSimulator sim(truth, fo);
    const std::vector<StillEpoch> epochs = sim.stillEpochs();
    auto fit = fitAutocalibration(epochs);
    ASSERT_TRUE(fit.ok()) << fit.error().message;
    ASSERT_EQ(fit->model, "symmetric-9");
    ASSERT_TRUE(fit->calibration.uses_temperature);
    // K is estimated at T0 = the epochs' mean temperature; the truth's O is at 26 °C.
    TemperatureCalibration shifted = truth;
    shifted.base.O += truth.K * (fit->calibration.reference_c - truth.reference_c);
    const Params12 d = fit->calibration.toParams() - shifted.toParams();
    for (int k = 0; k < 12; ++k)
      if (std::abs(d(k)) > 3 * fit->standard_errors(k)) ++outside;
    est.push_back(d);
    se_sum += fit->standard_errors;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  Params12 mean = Params12::Zero();
  for (const Params12& d : est) mean += d / kRuns;
  Params12 spread = Params12::Zero();
  for (const Params12& d : est) spread += (d - mean).cwiseAbs2() / (kRuns - 1);
  spread = spread.cwiseSqrt();
  const Params12 se = se_sum / kRuns;
  std::printf("  %d runs in %.2f s; parameter: mean SE / MC spread\n", kRuns, seconds);
  for (int k = 0; k < 12; ++k) {
    std::printf("  %-3s SE %.3g  spread %.3g  ratio %.2f  bias %.2f SE\n",
                kTemperatureParameterNames[k], se(k), spread(k), se(k) / spread(k),
                mean(k) / se(k));
    EXPECT_GT(se(k) / spread(k), 0.75) << kTemperatureParameterNames[k];
    EXPECT_LT(se(k) / spread(k), 1.25) << kTemperatureParameterNames[k];
    EXPECT_LT(std::abs(mean(k)), 3 * se(k) / std::sqrt(kRuns)) << kTemperatureParameterNames[k];
  }
  // 3 SE covers 99.7 %: 12 × 60 = 720 estimates, expect about 2 outside.
  EXPECT_LE(outside, 10);
}

TEST(AutocalFit, RobustLossResistsSlowMotionHiddenInStillEpochs) {
  // 5 % of the epochs read 20–40 mg long (a still-looking epoch in a vehicle): least squares
  // shrinks the scales by several standard errors, the robust loss rejects those epochs.
  const TemperatureCalibration truth = FreeLivingSimulator::randomTruth(7);
  FreeLivingOptions fo;
  fo.seed = 5;
  fo.contaminated_fraction = 0;
  const FreeLivingSimulator sim(truth, fo);
  auto epochs = sim.stillEpochs();
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0, 1);
  std::size_t bad = 0;
  for (StillEpoch& e : epochs)
    if (u(rng) < 0.05) {
      e.mean *= 1.0 + 0.020 + 0.020 * u(rng);
      ++bad;
    }
  AutocalOptions robust, plain;
  plain.huber_c = 1e9;
  plain.reject_z = 1e9;
  auto a = fitAutocalibration(epochs, robust);
  auto b = fitAutocalibration(epochs, plain);
  ASSERT_TRUE(a.ok() && b.ok());
  TemperatureCalibration shifted = truth;
  shifted.base.O += truth.K * (a->calibration.reference_c - truth.reference_c);
  const Params12 da = a->calibration.toParams() - shifted.toParams();
  const Params12 db = b->calibration.toParams() - shifted.toParams();
  for (int k : {0, 3, 5}) {
    EXPECT_LT(std::abs(da(k)), 3 * a->standard_errors(k)) << kTemperatureParameterNames[k];
    EXPECT_GT(std::abs(db(k)), 3 * a->standard_errors(k)) << kTemperatureParameterNames[k];
  }
  EXPECT_GE(a->rejected, bad * 9 / 10);
  EXPECT_LT(a->error_after_mg, b->error_after_mg);
}

TEST(AutocalFit, NoTemperatureTermWhenItVariesTooLittleOrIsMissing) {
  const TemperatureCalibration truth = FreeLivingSimulator::randomTruth(9);
  FreeLivingOptions fo;
  fo.days = 3;
  const FreeLivingSimulator sim(truth, fo);
  auto epochs = sim.stillEpochs();
  for (StillEpoch& e : epochs) e.temperature = 25.0 + 0.1 * std::sin(e.t_start);
  auto fit = fitAutocalibration(epochs);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_FALSE(fit->calibration.uses_temperature);
  EXPECT_NE(fit->temperature_reason.find("varies too little"), std::string::npos);
  EXPECT_EQ(fit->heldParameterNames(), (std::vector<std::string>{"Kx", "Ky", "Kz"}));
  for (StillEpoch& e : epochs) e.temperature = NAN;
  fit = fitAutocalibration(epochs);
  ASSERT_TRUE(fit.ok());
  EXPECT_NE(fit->temperature_reason.find("gives no temperature"), std::string::npos);
  AutocalOptions on;
  on.temperature = TemperatureMode::kOn;
  EXPECT_FALSE(fitAutocalibration(epochs, on).ok());
}

TEST(AutocalFit, DegenerateInputsAreRefusedInWords) {
  EXPECT_NE(fitAutocalibration({}).error().message.find("No non-movement data"), std::string::npos);
  StillEpoch one;
  one.mean = Vec3(0, 0, 1);
  auto r = fitAutocalibration(std::span<const StillEpoch>(&one, 1));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("1 still epoch cannot"), std::string::npos);
  // One side of the sphere: z always up.
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n(0, 0.2);
  std::vector<StillEpoch> half;
  for (int i = 0; i < 500; ++i) {
    StillEpoch e;
    e.mean = Vec3(n(rng), n(rng), 1).normalized();
    e.mean.z() = std::abs(e.mean.z());
    e.sd = Vec3::Constant(0.003);
    e.samples = 1000;
    e.run = static_cast<std::uint32_t>(i);
    half.push_back(e);
  }
  AutocalReport report;
  report.epochs = half;
  judgeAutocalibration(report, AutocalRunOptions{});
  EXPECT_FALSE(report.sphere_covered);
  EXPECT_FALSE(report.verdict.good_enough);
  EXPECT_EQ(report.verdict.qc_message,
            "recalibration not done because not enough points on all sides of the sphere");
  EXPECT_NE(report.verdict.reasons[0].find("z spans"), std::string::npos)
      << report.verdict.reasons[0];
  ASSERT_FALSE(report.top_up.targets.empty());
  EXPECT_LT(icosahedronTargets()[static_cast<std::size_t>(report.top_up.targets[0] - 1)].z(), 0);
  // No epochs at all: GGIR's "no non-movement data".
  AutocalReport none;
  judgeAutocalibration(none, AutocalRunOptions{});
  EXPECT_FALSE(none.verdict.good_enough);
  EXPECT_EQ(none.verdict.qc_message,
            "recalibration not done because no non-movement data available");
}

TEST(DeskTopUp, SuggestsTheMissingHemisphere) {
  std::vector<Vec3> up;
  std::mt19937_64 rng(2);
  std::normal_distribution<double> n(0, 0.4);
  for (int i = 0; i < 300; ++i) {
    Vec3 d(n(rng), n(rng), 1.0);
    up.push_back(d.normalized());
  }
  const DeskTopUp t = suggestDeskTopUp(up);
  EXPECT_LT(t.d_free_living, 0.2);
  ASSERT_FALSE(t.targets.empty());
  // The first suggestions point down (z < 0): where the free-living data never were.
  EXPECT_LT(icosahedronTargets()[static_cast<std::size_t>(t.targets[0] - 1)].z(), 0.0);
  ASSERT_TRUE(t.to_reach.has_value());
  EXPECT_LE(*t.to_reach, 36);
  std::printf("  a cap of directions: D %.3f alone; %d desk poses reach 90 %%\n", t.d_free_living,
              *t.to_reach);
  EXPECT_GE(t.d_after[static_cast<std::size_t>(*t.to_reach - 1)], 0.9);
  for (std::size_t k = 1; k < t.d_after.size(); ++k)
    EXPECT_GE(t.d_after[k], t.d_after[k - 1] - 1e-9);

  std::vector<Vec3> ico(icosahedronTargets().begin(), icosahedronTargets().end());
  const DeskTopUp full = suggestDeskTopUp(ico);
  EXPECT_NEAR(full.d_free_living, 1.0, 1e-9);
  EXPECT_EQ(full.to_reach, 0);
}

// The calibration file stores still bouts: consecutive epochs of one run in one direction and at
// one temperature are one observation whose calibrated mean is the mean of theirs.
TEST(StillBouts, MergeARunInOneDirectionAndSplitOnRunAngleAndTemperature) {
  const auto epoch = [](Vec3 mean, double t_start, std::uint32_t run, double temperature) {
    StillEpoch e;
    e.mean = mean;
    e.sd = Vec3::Constant(0.002);
    e.samples = 1000;
    e.t_start = t_start;
    e.run = run;
    e.temperature = temperature;
    return e;
  };
  const Vec3 up(0.01, -0.02, 1.0), tilted = Eigen::AngleAxisd(1.5 * M_PI / 180, Vec3::UnitX()) * up;
  std::vector<StillEpoch> epochs = {
      epoch(up, 0, 1, 30.0),
      epoch(up + Vec3(3e-4, 0, 0), 10, 1, 30.4),
      epoch(up - Vec3(3e-4, 0, 0), 20, 1, 30.8),  // one bout of 3
      epoch(up, 30, 1, 31.5),                     // 1.5 °C from the bout's first: a new bout
      epoch(tilted, 40, 1, 31.5),                 // 1.5° away: a new bout
      epoch(tilted, 50, 2, 31.5),                 // another run: a new bout
  };
  const auto obs = stillBoutsToObservations(epochs, 10.0);
  ASSERT_EQ(obs.size(), 4u);
  EXPECT_NEAR((obs[0].mean - up).norm(), 0.0, 1e-15);
  EXPECT_NEAR(obs[0].temperature, 30.4, 1e-12);
  EXPECT_EQ(obs[0].samples, 3000u);
  EXPECT_EQ(obs[0].t_start, 0.0);
  EXPECT_EQ(obs[0].t_end, 30.0);
  // Covariance: the epochs' own (sd²/n, 3 of them, / 3²) plus the means' scatter / 3.
  const double own = 0.002 * 0.002 / 1000 / 3;
  EXPECT_NEAR(obs[0].covariance(1, 1), own, 1e-18);
  EXPECT_NEAR(obs[0].covariance(0, 0), own + 9e-8 / 3, 1e-18);  // scatter (2 · 9e-8) / 2
  EXPECT_NEAR(obs[0].covariance(0, 1), 0.0, 1e-18);
  EXPECT_EQ(obs[1].temperature, 31.5);
  EXPECT_EQ(obs[1].t_end, 40.0);
  EXPECT_EQ(obs[2].t_start, 40.0);
  EXPECT_EQ(obs[3].t_start, 50.0);
  // The calibrated mean of a bout is the mean of its calibrated epochs (A is linear in V, T).
  TemperatureCalibration c;
  c.base.S << 1.01, 0.002, 0, 0.002, 0.99, 0.001, 0, 0.001, 1.005;
  c.base.O = Vec3(0.02, -0.01, 0.03);
  c.K = Vec3(1e-3, -5e-4, 2e-4);
  c.reference_c = 28.0;
  c.uses_temperature = true;
  Vec3 sum = Vec3::Zero();
  for (int k = 0; k < 3; ++k) sum += c.apply(epochs[k].mean, epochs[k].temperature);
  EXPECT_NEAR((c.apply(obs[0].mean, obs[0].temperature) - sum / 3).norm(), 0.0, 1e-15);
  // Without temperature: NaN stays NaN and epochs still merge.
  for (auto& e : epochs) e.temperature = NAN;
  const auto no_t = stillBoutsToObservations(epochs, 10.0);
  EXPECT_EQ(no_t.size(), 3u);
  EXPECT_TRUE(std::isnan(no_t[0].temperature));
}

TEST(EpochFinder, ClassifiesASimulatedDayAndFeedsAFitThatRecoversTheTruth) {
  const TemperatureCalibration truth = FreeLivingSimulator::randomTruth(11);
  FreeLivingOptions fo;
  fo.days = 2;
  fo.rate_hz = 25;
  fo.idle_sleep_minutes = 30;
  fo.seed = 3;
  FreeLivingSimulator sim(truth, fo);
  EpochOptions eo;
  eo.range_g = fo.range_g;
  EpochFinder finder(eo);
  Sample s;
  while (sim.next(s)) finder.add(s);
  finder.finish();
  const EpochCounts& c = finder.counts();
  EXPECT_EQ(c.samples, sim.totalSamples());
  EXPECT_NEAR(finder.rateHz(), 25.0, 1e-6);
  EXPECT_EQ(c.epochs + c.incomplete, static_cast<std::uint64_t>(2 * 8640));
  EXPECT_EQ(c.still + c.moving + c.idle + c.non_wear + c.clipped, c.epochs);
  // 30 min of idle sleep twice a day, minus the epochs at its edges.
  EXPECT_NEAR(static_cast<double>(c.idle), 2 * 2 * 180, 8);
  EXPECT_GT(c.moving, 1000u);
  EXPECT_TRUE(finder.coverage().covered());
  // The still epochs the fast path predicts, within a few per bout edge.
  const auto direct = sim.stillEpochs();
  EXPECT_NEAR(static_cast<double>(c.still), static_cast<double>(direct.size()),
              0.03 * static_cast<double>(direct.size()));
  auto fit = fitAutocalibration(finder.epochs());
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  TemperatureCalibration shifted = truth;
  shifted.base.O += truth.K * (fit->calibration.reference_c - truth.reference_c);
  const Params12 d = fit->calibration.toParams() - shifted.toParams();
  for (int k = 0; k < 12; ++k)
    EXPECT_LT(std::abs(d(k)), 4 * fit->standard_errors(k)) << kTemperatureParameterNames[k];
  EXPECT_LT(fit->error_after_mg, 2.5);
}

TEST(EpochFinder, CountsClippedNonWearAndGaps) {
  EpochOptions eo;
  eo.range_g = 8;
  eo.rate_hz = 10;
  EpochFinder f(eo);
  std::mt19937_64 rng(4);
  std::normal_distribution<double> n(0, 0.003);
  double t = 0;
  const auto still = [&](int epochs, Vec3 d, bool noise) {
    for (int i = 0; i < epochs * 100; ++i, t += 0.1) {
      Sample s;
      s.t = t;
      for (int k = 0; k < 3; ++k)
        s.axes[static_cast<std::size_t>(k)] = d(k) + (noise ? n(rng) : 0.0);
      f.add(s);
    }
  };
  still(3, Vec3(0, 0, 1), true);  // 3 still
  // 2 epochs repeating one non-zero-SD pattern: identical means, SD > 0 → non-wear.
  for (int e = 0; e < 2; ++e)
    for (int i = 0; i < 100; ++i, t += 0.1) {
      Sample s;
      s.t = t;
      s.axes = {0.001 * (i % 2), 0, 1.0};
      f.add(s);
    }
  still(2, Vec3(0, 0, 1), false);  // 2 idle (SD 0)
  {                                // 1 clipped
    for (int i = 0; i < 100; ++i, t += 0.1) {
      Sample s;
      s.t = t;
      s.axes = {i == 50 ? 8.0 : 0.0, 0, 1.0};
      f.add(s);
    }
  }
  {  // 1 with corrupt values of 2e7 (biobank #201): out of range, clipped
    for (int i = 0; i < 100; ++i, t += 0.1) {
      Sample s;
      s.t = t;
      s.axes = {2e7, 2e7, 2e7};
      f.add(s);
    }
  }
  t += 25;  // a 2.5-epoch gap, then a sample that says so, mid-epoch
  still(2, Vec3(1, 0, 0), true);
  f.finish();
  const EpochCounts& c = f.counts();
  EXPECT_EQ(c.non_wear, 2u);
  EXPECT_EQ(c.idle, 2u);
  EXPECT_EQ(c.clipped, 2u);
  EXPECT_EQ(c.still, 3u + 1u);  // the epoch cut by the gap is incomplete
  EXPECT_GE(c.incomplete, 1u);
  ASSERT_EQ(f.epochs().size(), 4u);
  EXPECT_EQ(f.epochs()[0].run, f.epochs()[2].run);
  EXPECT_NE(f.epochs()[2].run, f.epochs()[3].run);
  EXPECT_NEAR(f.epochs()[0].sd.z(), 0.003, 0.0006);
}

// Issue 26, item 7: a gap-flagged sample inside an epoch made that slot incomplete twice (the
// epoch was closed, then the same slot reopened and found "eaten" by the gap), so epochs +
// incomplete exceeded the 10 s slots of the recording.
TEST(EpochFinder, AGapInsideAnEpochMakesItsSlotIncompleteOnce) {
  for (const double skip_s : {0.0, 2.0}) {  // a lost-report flag alone, and with lost time
    EpochOptions eo;
    eo.rate_hz = 10;
    EpochFinder f(eo);
    std::mt19937_64 rng(7);
    std::normal_distribution<double> n(0, 0.003);
    double t = 0;
    int slots = 0;
    for (int slot = 0; slot < 6; ++slot, ++slots)
      for (int i = 0; i < 100; ++i, t += 0.1) {
        Sample s;
        s.t = t;
        if (slot == 3 && i == 50) {
          s.flags = kSampleSequenceGap;
          s.t = t += skip_s;  // the samples that follow keep to the slot's grid
          i += int(skip_s * 10);
        }
        s.axes = {n(rng), n(rng), 1.0 + n(rng)};
        f.add(s);
      }
    f.finish();
    const EpochCounts& c = f.counts();
    EXPECT_EQ(c.incomplete, 1u) << "skip " << skip_s << " s";
    EXPECT_EQ(c.epochs + c.incomplete, std::uint64_t(slots)) << "skip " << skip_s << " s";
    EXPECT_EQ(c.still, 5u);
  }
}

}  // namespace
}  // namespace icocal
