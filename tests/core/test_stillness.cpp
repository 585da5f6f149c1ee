// The stillness detector: holds become observations with the right statistics; motion,
// saturation, NaN rows, gaps and time going backwards are rejected and counted.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <vector>

#include "core/capture/saturation.hpp"
#include "core/capture/simulator.hpp"
#include "core/capture/stillness.hpp"
#include "core/files/recording.hpp"
#include "core/model/fit.hpp"

namespace icocal {
namespace {

// A still sensor at `gravity` for `seconds` at 100 Hz, starting at t0.
std::vector<Sample> hold(const SimulatedSensor& sensor, const Vec3& gravity, double t0,
                         double seconds, std::mt19937_64& rng) {
  std::vector<Sample> out;
  const int n = static_cast<int>(std::lround(seconds * 100.0));
  for (int k = 0; k < n; ++k) out.push_back(sensor.read(gravity, t0 + k * 0.01, rng));
  return out;
}

TEST(Stillness, AStillHoldBecomesAnObservationWithItsStatistics) {
  const auto sensor = SimulatedSensor::adxl345(21);
  std::mt19937_64 rng(1);
  const Vec3 g = Vec3(0.2, -0.4, 0.9).normalized();
  StillnessDetector d({}, sensor.units);
  EXPECT_EQ(d.status().state, StillState::kNoData);
  double hold_at = -1.0, previous_progress = 0.0;
  Observation at_hold;
  for (const Sample& s : hold(sensor, g, 10.0, 4.0, rng)) {
    const StillEvent e = d.push(s);
    EXPECT_GE(d.status().progress, previous_progress - 1e-12);  // the gauge only rises
    previous_progress = d.status().progress;
    if (e == StillEvent::kHoldReached) {
      EXPECT_LT(hold_at, 0.0) << "reported twice";
      hold_at = s.t;
      at_hold = d.currentRun();
    }
  }
  // The window (0.5 s) fills, then the run lasts the hold time (2 s).
  EXPECT_NEAR(hold_at, 10.0 + 0.5 + 2.0, 0.011);
  EXPECT_EQ(d.status().state, StillState::kStill);
  EXPECT_DOUBLE_EQ(d.status().progress, 1.0);
  EXPECT_EQ(at_hold.samples, 201u);
  EXPECT_NEAR(at_hold.t_end - at_hold.t_start, 2.0, 1e-9);
  EXPECT_EQ(at_hold.target, kFreePose);
  EXPECT_TRUE(std::isnan(at_hold.temperature));
  // Mean within 4 standard errors of the true reading; covariance of the mean ≈ σ²/n.
  const double sigma = std::sqrt(0.004 * 0.004 + std::pow(1.0 / 256.0, 2) / 12.0);
  const double se = sigma / std::sqrt(201.0);
  const Vec3 err = at_hold.mean - sensor.idealReading(g);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(err[i]), 4.0 * se);
    EXPECT_NEAR(std::sqrt(at_hold.covariance(i, i)), se, 0.25 * se);
  }
  EXPECT_LT(std::abs(at_hold.covariance(0, 1)), 0.3 * se * se);
  EXPECT_EQ(d.rejected().total(), 0u);
  // The window SD the GUI shows is the sensor's noise.
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(d.status().window_sd_g[i], sigma, 0.0015);
  // The run keeps growing while still; finish() hands it over.
  EXPECT_TRUE(d.finish());
  EXPECT_EQ(d.lastRun().samples, 350u);
}

// The standard error a hold reports against the spread of hold means, for white noise and
// AR(1) noise of 30 ms and 100 ms correlation time (ρ = 0.72, 0.905 at 100 Hz), 4 mg rms,
// rounded to counts at 256 LSB/g (white noise on top: 1.1 mg rms). 1,500 holds of 3 s each.
TEST(Stillness, AHoldsStandardErrorMatchesTheSpreadOfItsMeanUnderCorrelatedNoise) {
  for (const double tau : {0.0, 0.03, 0.1}) {
    SimulatedSensor sensor = SimulatedSensor::adxl345(23);
    sensor.noise_correlation_s = tau;
    std::mt19937_64 rng(static_cast<std::uint64_t>(1000.0 * tau) + 5);
    std::normal_distribution<double> normal(0.0, 1.0);
    const int holds = 1500;
    double reported = 0.0, spread2 = 0.0, white = 0.0;
    for (int h = 0; h < holds; ++h) {
      const Vec3 g = Vec3(normal(rng), normal(rng), normal(rng)).normalized();
      SensorNoise noise(sensor, 100.0);
      StillnessDetector d({}, sensor.units);
      for (int k = 0; k < 300; ++k) d.push(sensor.readWithError(g, k * 0.01, noise.next(rng)));
      ASSERT_TRUE(d.finish()) << "tau " << tau << " hold " << h;
      const Observation& o = d.lastRun();
      ASSERT_GE(o.samples, 240u);  // the first window (0.5 s) is not part of the run
      const Vec3 err = o.mean - sensor.idealReading(g);
      for (int a = 0; a < 3; ++a) {
        reported += std::sqrt(o.covariance(a, a));
        spread2 += err[a] * err[a];
      }
      white += std::sqrt(0.004 * 0.004 / static_cast<double>(o.samples));
    }
    const double ratio = (reported / (3.0 * holds)) / std::sqrt(spread2 / (3.0 * holds));
    // Pooled over 4,500 hold-axes: the spread is known to ±1.1 %. Measured: 1.031, 1.000,
    // 1.014. Broken once each: AR(1) from lag 1 alone (no lag-2 ratio) reads 0.92 and 0.77 at
    // 30 and 100 ms; without the mean's bias, 0.97 and 0.92.
    EXPECT_NEAR(ratio, 1.0, 0.05) << "tau " << tau;
    if (tau == 0.1) {
      EXPECT_GT(reported / (3.0 * holds), 3.5 * white / holds);  // not the white-noise SE
    }
  }
}

TEST(RunMeanVariance, WhiteOrTooShortRunsGiveTheSampleVarianceOverN) {
  RunAutocovariance white;
  white.n = 200.0;
  white.c0 = 199.0 * 1.6e-5;  // sample variance 16 mg²
  // c₁ = 0 about the sample mean is a slightly positive true lag 1 (the mean's bias): +1 %.
  EXPECT_NEAR(runMeanVariance(white), 1.6e-5 / 200.0, 0.02 * 1.6e-5 / 200.0);
  RunAutocovariance negative = white;  // anticorrelated: never shrunk below white
  negative.c1 = -0.3 * white.c0;
  negative.c2 = 0.1 * white.c0;
  EXPECT_NEAR(runMeanVariance(negative), 1.6e-5 / 200.0, 0.02 * 1.6e-5 / 200.0);
  RunAutocovariance short_run;
  short_run.n = 5.0;
  short_run.c0 = 4.0 * 1.6e-5;
  short_run.c1 = 0.9 * short_run.c0;
  EXPECT_DOUBLE_EQ(runMeanVariance(short_run), 1.6e-5 / 5.0);
  EXPECT_EQ(runMeanVariance(RunAutocovariance{}), 0.0);
  // Strongly correlated: the lag-2 ratio is used, and the result is finite and larger.
  RunAutocovariance ar1 = white;
  ar1.c1 = 0.85 * white.c0;
  ar1.c2 = 0.85 * 0.9 * white.c0;
  const double v = runMeanVariance(ar1);
  EXPECT_TRUE(std::isfinite(v));
  EXPECT_GT(v, 10.0 * 1.6e-5 / 200.0);
  EXPECT_LT(v, 200.0 * 1.6e-5 / 200.0);
}

TEST(Stillness, TemperatureIsAveraged) {
  auto sensor = SimulatedSensor::adxl345(22);
  sensor.temperature_c = 31.5f;
  std::mt19937_64 rng(2);
  StillnessDetector d({}, sensor.units);
  for (const Sample& s : hold(sensor, Vec3::UnitZ(), 0.0, 3.0, rng)) d.push(s);
  EXPECT_NEAR(d.currentRun().temperature, 31.5, 1e-6);
}

TEST(Stillness, ContinuousMotionIsNeverStill) {
  const auto sensor = SimulatedSensor::adxl345(23);
  std::mt19937_64 rng(3);
  StillnessDetector d({}, sensor.units);
  int moving = 0;
  for (int k = 0; k < 2000; ++k) {
    const double t = k * 0.01;
    const double angle = t * 20.0 * std::numbers::pi / 180.0;  // turning at 20°/s
    const Vec3 g(std::sin(angle), 0.0, std::cos(angle));
    EXPECT_NE(d.push(sensor.read(g, t, rng)), StillEvent::kHoldReached);
    if (d.status().state == StillState::kMoving) ++moving;
    EXPECT_LT(d.status().progress, 1.0);
  }
  EXPECT_GT(moving, 1900);
  EXPECT_EQ(toString(d.status().state), "moving");
  EXPECT_FALSE(d.finish());
}

TEST(Stillness, ASaturatedBurstEndsTheRunAndIsNeverCaptured) {
  const auto sensor = SimulatedSensor::adxl345(24);
  std::mt19937_64 rng(4);
  StillnessDetector d({}, sensor.units);
  std::vector<Sample> stream = hold(sensor, Vec3::UnitZ(), 0.0, 3.0, rng);
  for (int k = 0; k < 7; ++k) stream.push_back(sensor.read(Vec3(0, 0, 4.0), 3.0 + k * 0.01, rng));
  for (const Sample& s : hold(sensor, Vec3::UnitZ(), 3.07, 3.0, rng)) stream.push_back(s);
  std::vector<Observation> runs;
  bool saw_saturated_state = false;
  for (const Sample& s : stream) {
    if (d.push(s) == StillEvent::kRunEnded) runs.push_back(d.lastRun());
    saw_saturated_state = saw_saturated_state || d.status().state == StillState::kSaturated;
  }
  if (d.finish()) runs.push_back(d.lastRun());
  EXPECT_TRUE(saw_saturated_state);
  EXPECT_EQ(d.rejected().saturated, 7u);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_LT(runs[0].t_end, 3.0);
  EXPECT_GT(runs[1].t_start, 3.06 + 0.5);  // a fresh window after the burst
  for (const Observation& o : runs)
    EXPECT_LT((o.mean - sensor.idealReading(Vec3::UnitZ())).norm(), 0.002);
}

TEST(Stillness, OutOfRangeWithoutTheFlagIsSaturatedToo) {
  InputUnits units;
  units.sensitivity = 1.0;
  units.range_g = 2.0;
  StillnessDetector d({}, units);
  Sample s;
  s.axes = {0.0, 2.5, 0.5};
  d.push(s);
  EXPECT_EQ(d.rejected().saturated, 1u);
  EXPECT_EQ(d.status().state, StillState::kSaturated);
  EXPECT_EQ(toString(d.status().state), "saturated");
}

// One rule everywhere (core/capture/saturation.hpp): within one count of full scale. int16 at
// 8192 counts/g and ±4 g tops out at 32767 counts = 3.99988 g, which is clipped.
TEST(Stillness, TheInt16CeilingIsSaturated) {
  InputUnits units;
  units.sensitivity = 8192.0;
  units.range_g = 4.0;
  StillnessDetector d({}, units);
  Sample s;
  s.axes = {0.0, 0.0, 8192.0};
  d.push(s);
  EXPECT_EQ(d.rejected().saturated, 0u);
  s.t = 0.01;
  s.axes = {0.0, 32767.0, 0.0};
  d.push(s);
  EXPECT_EQ(d.rejected().saturated, 1u);
  EXPECT_EQ(d.status().state, StillState::kSaturated);
  s.t = 0.02;
  s.axes = {-32768.0, 0.0, 0.0};
  d.push(s);
  EXPECT_EQ(d.rejected().saturated, 2u);

  EXPECT_TRUE(axisSaturated(32767.0, 0.0, units));
  EXPECT_TRUE(axisSaturated(-32768.0, 0.0, units));
  EXPECT_FALSE(axisSaturated(32766.0, 0.0, units));
  EXPECT_FALSE(axisSaturated(-32766.0, 0.0, units));
  // An unsigned 16-bit ADC with its zero at 32768: 0 and 65535 are the rails.
  units.zero = Vec3::Constant(32768.0);
  EXPECT_TRUE(axisSaturated(65535.0, 32768.0, units));
  EXPECT_TRUE(axisSaturated(0.0, 32768.0, units));
  EXPECT_FALSE(axisSaturated(65534.0, 32768.0, units));
  // Continuous units (g): there is no last count, the range itself is the limit.
  InputUnits in_g;
  in_g.sensitivity = 1.0;
  in_g.range_g = 4.0;
  EXPECT_FALSE(axisSaturated(3.9999, 0.0, in_g));
  EXPECT_TRUE(axisSaturated(4.0, 0.0, in_g));
}

TEST(Stillness, NanRowsBackwardTimeAndGapsAreCountedNotFatal) {
  const auto sensor = SimulatedSensor::adxl345(25);
  std::mt19937_64 rng(5);
  StillnessDetector d({}, sensor.units);
  std::vector<Sample> stream = hold(sensor, Vec3::UnitX(), 0.0, 3.0, rng);
  Sample nan_row = stream.back();
  nan_row.t += 0.005;
  nan_row.axes[1] = std::numeric_limits<double>::quiet_NaN();
  Sample inf_row = nan_row;
  inf_row.axes[1] = 0.0;
  inf_row.axes[2] = std::numeric_limits<double>::infinity();
  Sample nan_time = stream.back();
  nan_time.t = std::numeric_limits<double>::quiet_NaN();
  stream.push_back(nan_row);
  stream.push_back(inf_row);
  stream.push_back(nan_time);
  std::size_t runs = 0;
  for (const Sample& s : stream) runs += d.push(s) == StillEvent::kRunEnded ? 1 : 0;
  EXPECT_EQ(d.rejected().non_finite, 3u);
  EXPECT_EQ(runs, 1u);  // the NaN ended the hold (it was long enough to be kept)
  EXPECT_EQ(d.status().state, StillState::kGap);
  EXPECT_EQ(toString(d.status().state), "gap in data");
  EXPECT_TRUE(d.lastRun().mean.allFinite());

  // Time going backwards: dropped, counted, and the new clock is followed.
  for (const Sample& s : hold(sensor, Vec3::UnitX(), 1.0, 3.0, rng)) d.push(s);
  EXPECT_EQ(d.rejected().time_backwards, 1u);
  EXPECT_EQ(d.status().state, StillState::kStill);

  // A sequence-gap flag and a jump in time each count as a gap.
  std::vector<Sample> more = hold(sensor, Vec3::UnitX(), 4.0, 1.0, rng);
  more[10].flags |= kSampleSequenceGap;
  for (const Sample& s : more) d.push(s);
  for (const Sample& s : hold(sensor, Vec3::UnitX(), 6.0, 1.0, rng)) d.push(s);
  EXPECT_EQ(d.rejected().gaps, 2u);
  EXPECT_EQ(d.rejected().total(), 6u);
}

TEST(Stillness, ATourGivesOneFreeWindowPerHoldWithoutTheMotion) {
  TourOptions options;
  options.seed = 3;
  SimulatedTour tour(SimulatedSensor::adxl345(26), options);
  StillnessDetector d({}, tour.sensor().units);
  std::vector<Observation> runs;
  Sample s;
  while (tour.next(s)) {
    if (d.push(s) == StillEvent::kRunEnded) runs.push_back(d.lastRun());
  }
  if (d.finish()) runs.push_back(d.lastRun());
  ASSERT_EQ(runs.size(), 12u);
  const double segment = 5.0;  // 2 s move + 3 s hold
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const double hold_start = static_cast<double>(k) * segment + 2.0;
    const double hold_end = hold_start + 3.0;
    EXPECT_GE(runs[k].t_start, hold_start - 0.3) << k;
    EXPECT_LE(runs[k].t_end, hold_end + 0.1) << k;
    EXPECT_GE(runs[k].t_end - runs[k].t_start, 2.0) << k;
    // The mean is the held pose's reading, not smeared by the motion around it.
    const Vec3 ideal = tour.sensor().idealReading(tour.heldDirections()[k]);
    EXPECT_LT((runs[k].mean - ideal).norm(), 0.0015) << k;
  }
}

// Creeping at `deg_per_s` for 30 s; returns the runs that reached the hold time.
std::vector<Observation> creep(double deg_per_s, int& holds_reached) {
  const auto sensor = SimulatedSensor::adxl345(27);
  std::mt19937_64 rng(6);
  StillnessDetector d({}, sensor.units);
  std::vector<Observation> runs;
  holds_reached = 0;
  for (int k = 0; k < 3000; ++k) {
    const double t = k * 0.01;
    const double angle = t * deg_per_s * std::numbers::pi / 180.0;
    const StillEvent e = d.push(sensor.read(Vec3(std::sin(angle), 0.0, std::cos(angle)), t, rng));
    if (e == StillEvent::kRunEnded) runs.push_back(d.lastRun());
    if (e == StillEvent::kHoldReached) ++holds_reached;
  }
  return runs;
}

TEST(Stillness, ASlowCreepIsNotOneLongHold) {
  // At 2°/s each 0.5 s window looks still, but no run stays under 13 mg for the hold time.
  int holds = 0;
  EXPECT_TRUE(creep(2.0, holds).empty());
  EXPECT_EQ(holds, 0);
  // At 0.5°/s runs of a few seconds pass, each cut when its own spread reaches 13 mg.
  const std::vector<Observation> runs = creep(0.5, holds);
  ASSERT_GE(runs.size(), 3u);
  for (const Observation& o : runs) {
    EXPECT_LT(o.t_end - o.t_start, 8.0);
    // A creeping mean makes the samples of a run correlated: the covariance of its mean is
    // well above the white-noise value (4 mg)²/n on the axis that creeps (x), not on y.
    EXPECT_GT(std::sqrt(o.covariance(0, 0) * static_cast<double>(o.samples)), 0.008);
    EXPECT_LT(std::sqrt(o.covariance(1, 1) * static_cast<double>(o.samples)), 0.006);
  }
}

TEST(Stillness, ASixteenBitAdcCentredOnItsZero) {
  auto sensor = SimulatedSensor::adxl345(28);
  sensor.units.zero = Vec3::Constant(32768.0);
  sensor.units.sensitivity = 8192.0;
  sensor.units.range_g = 4.0;
  std::mt19937_64 rng(7);
  StillnessDetector d({}, sensor.units);
  for (const Sample& s : hold(sensor, Vec3::UnitY(), 0.0, 3.0, rng)) d.push(s);
  EXPECT_EQ(d.status().state, StillState::kStill);
  EXPECT_LT((d.currentRun().mean - sensor.idealReading(Vec3::UnitY())).norm(), 0.002);
}

// A recording of a tour from a 16-bit ADC centred on 32768 (16384 counts/g), written as a
// real file in the format given, with a malformed row and a NaN row in the middle.
std::string writeRecording(const SimulatedTour& proto, bool csv, const std::string& name) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            (name + "-" + std::to_string(::getpid()) + (csv ? ".csv" : ".txt")))
                               .string();
  std::ofstream out(path);
  SimulatedTour tour = proto;
  if (csv) out << "t,x,y,z,extra\n";
  Sample s;
  std::size_t k = 0;
  char line[160];
  while (tour.next(s)) {
    if (++k == 2500) out << (csv ? "12.5,abc,1,2,0\n" : "12.5 abc 1 2\n");
    if (k == 3700) out << (csv ? "18.5,nan,1,2,0\n" : "18.5 nan 1 2\n");
    std::snprintf(line, sizeof line, csv ? "%.4f,%.0f,%.0f,%.0f,7\n" : "%.4f %.0f %.0f %.0f\n", s.t,
                  s.axes[0], s.axes[1], s.axes[2]);
    out << line;
  }
  return path;
}

TEST(StillWindows, ARecordingFromASixteenBitAdcIsCalibratedWithFreePoses) {
  auto sensor = SimulatedSensor::adxl345(29);
  sensor.units.zero = Vec3::Constant(32768.0);
  sensor.units.sensitivity = 16384.0;
  sensor.units.range_g = 2.0;
  sensor.noise_g = 0.004;
  TourOptions options;
  options.seed = 30;
  const SimulatedTour tour(sensor, options);
  for (bool csv : {true, false}) {
    const std::string path = writeRecording(tour, csv, "icocal-still-windows");
    auto reader = RecordingReader::open(path);
    ASSERT_TRUE(reader) << reader.error().message;
    const StillWindows found = findStillWindows([&](Sample& s) { return reader->next(s); },
                                                StillnessOptions{}, sensor.units);
    std::filesystem::remove(path);
    EXPECT_EQ(reader->malformedCount(), 2u);
    ASSERT_EQ(found.windows.size(), 12u) << (csv ? "csv" : "txt");
    EXPECT_NEAR(found.t_first, 0.0, 1e-9);
    EXPECT_NEAR(found.t_last, 60.0, 1e-6);
    auto fit = fitCalibration(found.windows);
    ASSERT_TRUE(fit) << fit.error().message;
    const Params truth = sensor.truth.toParams();
    const Params estimate = fit->calibration.toParams();
    for (int k = 0; k < kParameterCount; ++k) {
      EXPECT_LT(std::abs(estimate[k] - truth[k]), 3.0 * fit->standard_errors[k])
          << kParameterNames[k];
    }
    EXPECT_GT(fit->design.d_efficiency, 0.98);
  }
}

}  // namespace
}  // namespace icocal
