// Noisy and fast sensors: the profile's noise density gives the noise at the device's rate,
// the simulator's noise grows with the rate as a real part's does, and the default stillness
// threshold follows the noise, so a 3200 Hz ADXL345 (≈ 23 mg rms) still captures its poses.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/capture/session.hpp"
#include "core/capture/simulator.hpp"
#include "core/capture/stillness.hpp"
#include "device/profile.hpp"
#include "device/source.hpp"

namespace icocal {
namespace {

DeviceProfile adxl345HidProfile() {
  auto p = loadProfile(std::string(ICOCAL_PROFILE_DIR_FOR_TESTS) + "/icocal-mu-imu-hid.json");
  EXPECT_TRUE(p.ok()) << p.error().message;
  return p.ok() ? *p : DeviceProfile{};
}

TEST(Noise, TheProfileGivesTheNoiseAtItsRate) {
  DeviceProfile profile = adxl345HidProfile();
  EXPECT_NEAR(profile.noise_density_g, 566e-6, 1e-9);
  DeviceInfo at100;
  profile.describe(at100);
  EXPECT_NEAR(at100.noise_g, 0.0040, 0.0001);  // the datasheet's 4 mg at 100 Hz
  profile.rate_hz = 3200.0;
  DeviceInfo at3200;
  profile.describe(at3200);
  EXPECT_NEAR(at3200.noise_g, 0.0226, 0.0002);  // × √32
  EXPECT_EQ(at3200.identity().noise_g, at3200.noise_g);
  profile.bandwidth_hz = 400.0;  // a part with its own filter: the bandwidth, not the rate
  DeviceInfo filtered;
  profile.describe(filtered);
  EXPECT_NEAR(filtered.noise_g, 566e-6 * 20.0, 1e-6);

  std::ifstream in(std::string(ICOCAL_PROFILE_DIR_FOR_TESTS) + "/icocal-mu-imu-hid.json");
  nlohmann::json j = nlohmann::json::parse(in);
  j["noise_ug_per_sqrt_hz"] = -3;
  auto bad = parseProfile(j.dump(), "neg.json");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("noise_ug_per_sqrt_hz"), std::string::npos)
      << bad.error().message;
}

TEST(Noise, TheSimulatorsNoiseGrowsWithRate) {
  for (double rate : {100.0, 800.0, 3200.0}) {
    SimulatedSensor sensor = SimulatedSensor::adxl345(3, rate);
    EXPECT_NEAR(sensor.noise_g, 0.004 * std::sqrt(rate / 100.0), 1e-12) << rate;
    EXPECT_NEAR(SimulatedSensor::kAdxl345NoiseDensity, 566e-6, 0.5e-6);
    std::mt19937_64 rng(9);
    double sum = 0.0, sum2 = 0.0;
    const int n = 20000;
    for (int k = 0; k < n; ++k) {
      const double x = sensor.units.toG(sensor.read(Vec3::UnitZ(), k / rate, rng)).x();
      sum += x;
      sum2 += x * x;
    }
    const double sd = std::sqrt(sum2 / n - (sum / n) * (sum / n));
    EXPECT_NEAR(sd, sensor.noise_g, 0.03 * sensor.noise_g + 0.0005) << rate;  // counts round
  }
  // The sim source reports it too.
  SourceOptions options;
  options.sim_rate_hz = 3200.0;
  auto source = openSource("sim:4", options);
  ASSERT_TRUE(source.ok()) << source.error().message;
  EXPECT_NEAR((*source)->info().noise_g, 0.0226, 0.0002);
  EXPECT_EQ((*source)->simulator()->sensor().noise_g, (*source)->info().noise_g);
}

TEST(Noise, TheStillnessThresholdFollowsTheNoise) {
  EXPECT_DOUBLE_EQ(stillThresholdForNoise(0.0, 100.0), 0.013);    // unknown: the 13 mg default
  EXPECT_DOUBLE_EQ(stillThresholdForNoise(0.004, 100.0), 0.013);  // the ADXL345 at 100 Hz
  const double fast = stillThresholdForNoise(0.0226, 3200.0);
  EXPECT_NEAR(fast, std::sqrt(0.013 * 0.013 - 0.004 * 0.004 + 0.0226 * 0.0226), 1e-12);
  EXPECT_GT(fast, 0.0226 * 1.1);
  // Few samples per window: the SD estimate scatters, the threshold keeps 5 standard errors.
  EXPECT_NEAR(stillThresholdForNoise(0.030, 20.0), 0.030 * (1.0 + 5.0 / std::sqrt(20.0)), 1e-12);
  EXPECT_DOUBLE_EQ(stillnessFor(0.0226, 3200.0).max_sd_g, fast);
}

int captures(const SensorIdentity& device, const SessionOptions& options, std::uint64_t seed) {
  TourOptions tour_options;
  tour_options.rate_hz = device.rate_hz;
  tour_options.seed = seed;
  tour_options.aim_uncalibrated_first = 9;  // as a person aims before the fit (issue 22)
  SimulatedTour tour(SimulatedSensor::adxl345(seed, device.rate_hz), tour_options);
  Session session(device, options);
  std::vector<Sample> samples;
  Sample s;
  while (tour.next(s)) samples.push_back(s);
  return session.feed(samples);
}

TEST(Noise, ASimulated3200HzAdxl345SessionCapturesTwelvePosesWithItsProfile) {
  DeviceProfile profile = adxl345HidProfile();
  profile.rate_hz = 3200.0;
  DeviceInfo info;
  profile.describe(info);
  const SensorIdentity device = info.identity();
  SessionOptions options;
  options.stillness = stillnessFor(device.noise_g, device.rate_hz);
  EXPECT_EQ(captures(device, options, 21), 12);
  // With the fixed 13 mg threshold the same session never reads still.
  EXPECT_EQ(captures(device, SessionOptions{}, 21), 0);
}

}  // namespace
}  // namespace icocal
