// The `sim` source: pacing, a held orientation's statistics, dropouts, and a scripted tour whose
// true calibration the core fit recovers.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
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

TEST(SimSource, HeldOrientationGivesTheTrueReadingWithDatasheetNoise) {
  SourceOptions options;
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

// Averages each hold of the tour (inner 80 %), fits, and compares with the truth.
TEST(SimSource, ScriptedTourTrueParametersAreRecoveredByTheFit) {
  SourceOptions options;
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

}  // namespace
}  // namespace icocal
