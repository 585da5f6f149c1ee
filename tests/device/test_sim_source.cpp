// The `sim` source: pacing, a held orientation's statistics, dropouts, and a scripted tour whose
// true calibration the core fit recovers.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <thread>
#include <vector>

#include "core/model/fit.hpp"
#include "device/source.hpp"

namespace icocal {
namespace {

using namespace std::chrono_literals;

// Reads from a started source until `count` samples arrived or `timeout` passed.
std::vector<Sample> collect(ImuSource& source, std::size_t count,
                            std::chrono::milliseconds timeout = 10s) {
  std::vector<Sample> all;
  std::vector<Sample> buffer(1024);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (all.size() < count && std::chrono::steady_clock::now() < deadline) {
    const std::size_t n = source.read(buffer);
    all.insert(all.end(), buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(n));
    if (n == 0) std::this_thread::sleep_for(2ms);
  }
  return all;
}

// start() and stop() from several threads at once: serialised, never a double join (which
// threw std::system_error and ended the program).
TEST(SimSource, StartAndStopMayBeCalledFromManyThreadsAtOnce) {
  auto source = openSource("sim:5");
  ASSERT_TRUE(source.ok()) << source.error().message;
  ImuSource& sim = **source;
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&sim] {
      for (int k = 0; k < 150; ++k) {
        EXPECT_TRUE(sim.start().ok());
        sim.stop();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(sim.status(), ConnectionStatus::Open);
  ASSERT_TRUE(sim.start().ok());
  EXPECT_GE(collect(sim, 5).size(), 5u);
  sim.stop();
}

TEST(SimSource, OpensByDefaultSpecAndDescribesItself) {
  auto source = openSource("sim:7");
  ASSERT_TRUE(source.ok()) << source.error().message;
  const DeviceInfo& info = (*source)->info();
  EXPECT_EQ(info.transport, Transport::Sim);
  EXPECT_EQ(info.rate_hz, 100.0);
  EXPECT_EQ(info.input.sensitivity, 256.0);
  EXPECT_EQ(info.input.range_g, 2.0);
  EXPECT_EQ((*source)->status(), ConnectionStatus::Open);
  const SensorIdentity id = info.identity();
  EXPECT_EQ(id.transport, "sim");
  EXPECT_EQ(id.serial, "sim-7");
  ASSERT_NE((*source)->simulator(), nullptr);
  // Same seed, same true sensor; another seed, another.
  auto again = openSource("sim:7");
  auto other = openSource("sim:8");
  EXPECT_TRUE(
      (*source)->simulator()->sensor().truth.S.isApprox((*again)->simulator()->sensor().truth.S));
  EXPECT_FALSE(
      (*source)->simulator()->sensor().truth.S.isApprox((*other)->simulator()->sensor().truth.S));
}

TEST(SimSource, RejectsBadSpecsWithTheListOfValidOnes) {
  auto bad = makeSource("sim:abc");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("seed"), std::string::npos);
  EXPECT_NE(bad.error().message.find("hid:VID:PID"), std::string::npos);
  auto unknown = makeSource("bluetooth:1");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message.find("unknown kind 'bluetooth'"), std::string::npos);
  EXPECT_FALSE(makeSource("hid:12345:1").ok());
  EXPECT_FALSE(makeSource("usb:zz:01").ok());
  EXPECT_FALSE(makeSource("serial:/dev/ttyACM0:fast").ok());
  EXPECT_FALSE(makeSource("replay:").ok());
}

TEST(SimSource, StartRefusesAnUnopenedSource) {
  auto made = makeSource("sim");
  ASSERT_TRUE(made.ok());
  Status started = (*made)->start();
  ASSERT_FALSE(started.ok());
  EXPECT_NE(started.error().message.find("not open"), std::string::npos);
}

/// Options of the ideal simulated sensor (the model exactly, white noise), for the tests of the
/// model and the datasheet noise; the default is as imperfect as a real part.
SourceOptions idealSensor() {
  SourceOptions options;
  options.sim_pose_error_g = 0.0;
  options.sim_noise_correlation_s = 0.0;
  return options;
}

TEST(SimSource, HeldOrientationGivesTheTrueReadingWithDatasheetNoise) {
  SourceOptions options = idealSensor();
  options.sim_rate_hz = 4000.0;
  options.sim_tour = false;
  auto source = openSource("sim:3", options);
  ASSERT_TRUE(source.ok());
  ImuSource& sim = **source;
  // Tilted: specific force along body (1, 1, 1)/√3.
  const Vec3 d = Vec3(1, 1, 1).normalized();
  sim.simulator()->setOrientation(SimulatedTour::orientationFor(d));
  ASSERT_TRUE(sim.start().ok());
  EXPECT_EQ(sim.status(), ConnectionStatus::Streaming);
  const auto samples = collect(sim, 4000);
  sim.stop();
  ASSERT_GE(samples.size(), 4000u);
  EXPECT_EQ(sim.status(), ConnectionStatus::Open);

  const SimulatedSensor sensor = sim.simulator()->sensor();
  const Vec3 expected = sensor.idealReading(d) * 256.0;  // counts (zero 0)
  Vec3 mean = Vec3::Zero();
  for (const Sample& s : samples) mean += Vec3(s.axes[0], s.axes[1], s.axes[2]);
  mean /= static_cast<double>(samples.size());
  Vec3 var = Vec3::Zero();
  for (const Sample& s : samples) {
    var += (Vec3(s.axes[0], s.axes[1], s.axes[2]) - mean).cwiseAbs2();
  }
  var /= static_cast<double>(samples.size() - 1);
  // Noise: the ADXL345's 4 mg rms at 100 Hz grows as √rate: 25.3 mg = 6.48 counts at 4000 Hz,
  // plus rounding (1/12 count²).
  EXPECT_NEAR(sensor.noise_g, 0.004 * std::sqrt(4000.0 / 100.0), 1e-9);
  const double sigma = std::sqrt(std::pow(sensor.noise_g * 256.0, 2) + 1.0 / 12.0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(mean[i], expected[i], 5.0 * sigma / std::sqrt(4000.0)) << i;
    EXPECT_NEAR(std::sqrt(var[i]), sigma, 0.1 * sigma) << i;
  }
  // Uniform timestamps at the rate, all integer counts.
  for (std::size_t k = 1; k < samples.size(); ++k) {
    ASSERT_NEAR(samples[k].t - samples[k - 1].t, 1.0 / 4000.0, 1e-9);
    ASSERT_EQ(samples[k].axes[0], std::round(samples[k].axes[0]));
  }
  const SourceCounters c = sim.counters();
  EXPECT_GE(c.samples, samples.size());
  EXPECT_EQ(c.dropped_gap + c.dropped_full + c.malformed, 0u);
}

TEST(SimSource, PacesInRealTime) {
  SourceOptions options;
  options.sim_rate_hz = 1000.0;
  options.sim_tour = false;
  auto source = openSource("sim", options);
  ASSERT_TRUE(source.ok());
  const auto start = std::chrono::steady_clock::now();
  ASSERT_TRUE((*source)->start().ok());
  std::this_thread::sleep_for(300ms);
  (*source)->stop();
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double produced = static_cast<double>((*source)->counters().samples);
  // Not faster than real time (one sample of slack), and not hopelessly behind.
  EXPECT_LE(produced, elapsed * 1000.0 + 2.0);
  EXPECT_GE(produced, 0.5 * 300.0);
}

TEST(SimSource, DropoutsAreFlaggedAndCounted) {
  SourceOptions options;
  options.sim_rate_hz = 5000.0;
  options.sim_tour = false;
  options.sim_dropout_probability = 0.05;
  auto source = openSource("sim:4", options);
  ASSERT_TRUE(source.ok());
  ASSERT_TRUE((*source)->start().ok());
  const auto samples = collect(**source, 4000);
  (*source)->stop();
  ASSERT_GE(samples.size(), 4000u);
  std::size_t flagged = 0, missing = 0;
  for (std::size_t k = 1; k < samples.size(); ++k) {
    const double step = (samples[k].t - samples[k - 1].t) * 5000.0;
    const auto lost = static_cast<std::size_t>(std::lround(step)) - 1;
    missing += lost;
    if (samples[k].afterGap()) ++flagged;
    EXPECT_EQ(lost > 0, samples[k].afterGap()) << k;
  }
  EXPECT_GT(flagged, 0u);
  const SourceCounters c = (*source)->counters();
  EXPECT_GE(c.dropped_gap, missing);
  EXPECT_NEAR(static_cast<double>(c.dropped_gap) / static_cast<double>(c.dropped_gap + c.samples),
              0.05, 0.02);
}

// Averages each hold of the tour (inner 80 %), fits, and compares with the truth: on the ideal
// sensor, whose holds' white-noise covariance the test computes (the realistic tour is below).
TEST(SimSource, ScriptedTourTrueParametersAreRecoveredByTheFit) {
  SourceOptions options = idealSensor();
  options.sim_rate_hz = 10000.0;
  options.sim_tour = true;
  options.sim_tour_options.time_scale = 0.04;  // hold 0.12 s = 1200 samples, move 0.08 s
  auto source = openSource("sim:11", options);
  ASSERT_TRUE(source.ok());
  ImuSource& sim = **source;
  ASSERT_TRUE(sim.start().ok());
  std::vector<Sample> samples;
  std::vector<Sample> buffer(4096);
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (std::chrono::steady_clock::now() < deadline) {
    const std::size_t n = sim.read(buffer);
    samples.insert(samples.end(), buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(n));
    if (n == 0 && sim.status() == ConnectionStatus::Ended) break;
    if (n == 0) std::this_thread::sleep_for(2ms);
  }
  sim.stop();
  ASSERT_EQ(sim.status(), ConnectionStatus::Ended) << sim.statusMessage();
  EXPECT_EQ(sim.counters().dropped_full, 0u);

  const double move = 2.0 * 0.04, hold = 3.0 * 0.04, segment = move + hold;
  std::vector<Observation> observations;
  for (int k = 0; k < 12; ++k) {
    const double begin = k * segment + move + 0.1 * hold, end = (k + 1) * segment - 0.1 * hold;
    std::vector<Vec3> v;
    for (const Sample& s : samples) {
      if (s.t >= begin && s.t < end) v.push_back(Vec3(s.axes[0], s.axes[1], s.axes[2]) / 256.0);
    }
    ASSERT_GT(v.size(), 500u) << k;
    Observation o;
    for (const Vec3& x : v) o.mean += x;
    o.mean /= static_cast<double>(v.size());
    Mat3 cov = Mat3::Zero();
    for (const Vec3& x : v) cov += (x - o.mean) * (x - o.mean).transpose();
    o.covariance = cov / static_cast<double>(v.size() - 1) / static_cast<double>(v.size());
    o.samples = v.size();
    o.target = k;
    observations.push_back(o);
  }
  auto fit = fitCalibration(observations);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  const Calibration truth = sim.simulator()->sensor().truth;
  const Params estimated = fit->calibration.toParams(), expected = truth.toParams();
  for (int i = 0; i < kParameterCount; ++i) {
    // Within 5 standard errors, and the errors themselves small (< 2e-3 in S, < 2 mg in O).
    EXPECT_NEAR(estimated[i], expected[i], 5.0 * fit->standard_errors[i] + 1e-4)
        << kParameterNames[i];
    EXPECT_LT(fit->standard_errors[i], 2e-3) << kParameterNames[i];
  }
}

/// Mean reading (g) of `n` samples of a source held at `d`, taken after the turn: what was read
/// before setOrientation returned is dropped (the reader publishes under the same lock).
Vec3 holdMean(ImuSource& sim, const Vec3& d, std::size_t n, std::vector<Sample>* kept = nullptr) {
  sim.simulator()->setOrientation(SimulatedTour::orientationFor(d));
  std::vector<Sample> buffer(4096);
  while (sim.read(buffer) > 0) {
  }
  const std::vector<Sample> samples = collect(sim, n);
  EXPECT_GE(samples.size(), n);
  Vec3 mean = Vec3::Zero();
  for (std::size_t k = 0; k < n && k < samples.size(); ++k)
    mean += Vec3(samples[k].axes[0], samples[k].axes[1], samples[k].axes[2]) / 256.0;
  if (kept) *kept = samples;
  return mean / static_cast<double>(n);
}

/// Lag-1 autocorrelation of the x counts about their mean.
double lagOneCorrelation(const std::vector<Sample>& s) {
  double mean = 0.0;
  for (const Sample& x : s) mean += x.axes[0] / static_cast<double>(s.size());
  double c0 = 0.0, c1 = 0.0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    c0 += (s[k].axes[0] - mean) * (s[k].axes[0] - mean);
    if (k > 0) c1 += (s[k].axes[0] - mean) * (s[k - 1].axes[0] - mean);
  }
  return c1 / c0;
}

// The app's simulator held by hand is as imperfect as a real part by default: AR(1) noise
// (τ = 0.1 s) and a fixed model error per hold (2 mg rms per axis), kept while the hand only
// trembles and drawn anew when it turns the sensor to a new orientation (> kSimNewHoldDeg).
TEST(SimSource, HeldByHandItIsAsImperfectAsARealPart) {
  SourceOptions options;  // the defaults: a MEMS part
  EXPECT_EQ(options.sim_pose_error_g, SimulatedSensor::kMemsPoseErrorG);
  EXPECT_EQ(options.sim_noise_correlation_s, SimulatedSensor::kMemsNoiseCorrelationS);
  options.sim_tour = false;
  options.sim_speed = 1000.0;  // 60 s of samples at 100 Hz in 60 ms
  auto source = openSource("sim:21", options);
  ASSERT_TRUE(source.ok()) << source.error().message;
  ImuSource& sim = **source;
  ASSERT_TRUE(sim.start().ok());
  const SimulatedSensor sensor = sim.simulator()->sensor();
  EXPECT_EQ(sensor.pose_error_g, 0.002);
  std::mt19937_64 rng(21);
  std::normal_distribution<double> normal(0.0, 1.0);
  const std::size_t n = 6000;  // a mean's noise: 4 mg · √(19 / 6000) ≈ 0.23 mg per axis
  std::vector<Vec3> errors;    // each hold's mean minus the model's reading
  double small_turn_ms = 0.0;  // mean square change over a 1° turn (g²)
  std::vector<Sample> samples;
  for (int hold = 0; hold < 16; ++hold) {
    const Vec3 d = Vec3(normal(rng), normal(rng), normal(rng)).normalized();
    const Vec3 first = holdMean(sim, d, n, &samples);
    errors.push_back(first - sensor.idealReading(d));
    // A 1° turn (a hand settling): the same hold, the same error; only the noise differs.
    const Vec3 axis = d.unitOrthogonal();
    const Vec3 turned = Eigen::AngleAxisd(1.0 * std::numbers::pi / 180.0, axis) * d;
    const Vec3 second = holdMean(sim, turned, n);
    small_turn_ms += ((second - sensor.idealReading(turned)) - errors.back()).squaredNorm() / 3.0;
    if (hold == 0) {
      // AR(1): ρ = e^(−1/(0.1 s · 100 Hz)) = 0.905, less the white rounding to counts
      // (1/12 count² beside 1.05 count²): 0.84.
      EXPECT_GT(lagOneCorrelation(samples), 0.75);
      EXPECT_LT(lagOneCorrelation(samples), 0.92);
    }
  }
  sim.stop();
  // Their spread from hold to hold (one error for all would spread by the noise alone): 2 mg of
  // model error beside ~0.23 mg of noise (45 degrees of freedom: within ±25 %).
  Vec3 centre = Vec3::Zero();
  for (const Vec3& e : errors) centre += e / static_cast<double>(errors.size());
  double ss = 0.0;
  for (const Vec3& e : errors) ss += (e - centre).squaredNorm();
  const double sd_mg = std::sqrt(ss / (3.0 * static_cast<double>(errors.size() - 1))) * 1e3;
  EXPECT_GT(sd_mg, 1.5);
  EXPECT_LT(sd_mg, 2.6);
  // Over a 1° turn only the noise of the two means: √2 · 0.23 ≈ 0.33 mg (not 2.8 mg).
  EXPECT_LT(std::sqrt(small_turn_ms / 16.0) * 1e3, 0.8);

  // The ideal sensor, asked for: no model error, white noise.
  SourceOptions ideal = idealSensor();
  ideal.sim_tour = false;
  ideal.sim_speed = 1000.0;
  auto exact = openSource("sim:21", ideal);
  ASSERT_TRUE(exact.ok());
  ASSERT_TRUE((*exact)->start().ok());
  double ideal_ms = 0.0;
  for (int hold = 0; hold < 8; ++hold) {
    const Vec3 d = Vec3(normal(rng), normal(rng), normal(rng)).normalized();
    ideal_ms += (holdMean(**exact, d, n, &samples) - sensor.idealReading(d)).squaredNorm() / 3.0;
    if (hold == 0) {
      EXPECT_LT(std::abs(lagOneCorrelation(samples)), 0.06);
    }
  }
  (*exact)->stop();
  // White noise of a 6000-sample mean: 4 mg / √6000 = 0.05 mg.
  EXPECT_LT(std::sqrt(ideal_ms / 8.0) * 1e3, 0.15);
}

// The scripted tour too: each hold carries its own model error, and the noise is AR(1). Read
// through the true calibration, a hold's |a| is off 1 g by about the 2 mg error along gravity
// (plus the hold mean's noise, ~1 mg: 4.4× a white-noise mean's), against 0.26 mg on the ideal
// sensor.
TEST(SimSource, TheScriptedTourIsAsImperfectAsARealPart) {
  const auto holdNormErrorsMg = [](SourceOptions options) {
    options.sim_tour = true;
    options.sim_speed = 1000.0;  // the 60 s tour in 60 ms
    auto source = openSource("sim:11", options);
    EXPECT_TRUE(source.ok());
    ImuSource& sim = **source;
    EXPECT_TRUE(sim.start().ok());
    std::vector<Sample> samples, buffer(4096);
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    while (std::chrono::steady_clock::now() < deadline) {
      const std::size_t n = sim.read(buffer);
      samples.insert(samples.end(), buffer.begin(),
                     buffer.begin() + static_cast<std::ptrdiff_t>(n));
      if (n == 0 && sim.status() == ConnectionStatus::Ended) break;
      if (n == 0) std::this_thread::sleep_for(2ms);
    }
    sim.stop();
    EXPECT_EQ(sim.status(), ConnectionStatus::Ended);
    const Calibration truth = sim.simulator()->sensor().truth;
    std::vector<double> errors;
    for (int k = 0; k < 12; ++k) {  // holds of 3 s after moves of 2 s: the inner 2.4 s
      const double begin = k * 5.0 + 2.0 + 0.3, end = (k + 1) * 5.0 - 0.3;
      Vec3 mean = Vec3::Zero();
      double count = 0;
      for (const Sample& s : samples)
        if (s.t >= begin && s.t < end) {
          mean += Vec3(s.axes[0], s.axes[1], s.axes[2]) / 256.0;
          ++count;
        }
      EXPECT_GT(count, 200) << k;
      errors.push_back((truth.apply(mean / count).norm() - 1.0) * 1e3);
    }
    return errors;
  };
  const auto rms = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x * x;
    return std::sqrt(s / static_cast<double>(v.size()));
  };
  const double realistic = rms(holdNormErrorsMg(SourceOptions{}));
  const double ideal = rms(holdNormErrorsMg(idealSensor()));
  EXPECT_GT(realistic, 1.3);  // AR(1) noise alone gives 0.87 mg here
  EXPECT_LT(realistic, 4.0);
  EXPECT_LT(ideal, 0.6);
}

}  // namespace
}  // namespace icocal
