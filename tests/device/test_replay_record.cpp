// record (any source to CSV with a self-describing header) and replay:FILE.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include <unistd.h>

#include "device/recorder.hpp"
#include "device/source.hpp"

namespace icocal {
namespace {

using namespace std::chrono_literals;

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("icocal_device_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

std::vector<Sample> drainUntilEnded(ImuSource& source, std::chrono::milliseconds timeout = 10s) {
  std::vector<Sample> all, buffer(512);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const std::size_t n = source.read(buffer);
    all.insert(all.end(), buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(n));
    if (n == 0 && source.status() != ConnectionStatus::Streaming) {
      // One more read: samples published just before the status changed.
      const std::size_t rest = source.read(buffer);
      all.insert(all.end(), buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(rest));
      if (rest == 0) break;
    }
    if (n == 0) std::this_thread::sleep_for(1ms);
  }
  return all;
}

DeviceInfo exampleDevice() {
  DeviceInfo info;
  info.transport = Transport::Hid;
  info.name = "icocal reference μ-IMU";
  info.vid = 0x1209;
  info.pid = 0xa345;
  info.serial = "SN0001";
  info.profile = "icocal-mu-imu-hid";
  info.rate_hz = 200.0;
  info.input.sensitivity = 256.0;
  info.input.zero = Vec3(1, -2, 3);
  info.input.range_g = 4.0;
  return info;
}

TEST(Recorder, WritesAHeaderThatReadsBack) {
  const std::string path = tempPath("header.csv");
  auto rec = CsvRecorder::create(path, exampleDevice(), true);
  ASSERT_TRUE(rec.ok()) << rec.error().message;
  Sample a;
  a.t = 0.005;
  a.axes = {12, -256, 3};
  a.temperature = 24.5f;
  Sample b = a;
  b.t = 0.010;
  b.temperature = NAN;
  b.flags = kSampleSaturated | kSampleSequenceGap;
  ASSERT_TRUE(rec->write(std::vector<Sample>{a, b}).ok());
  ASSERT_TRUE(rec->close().ok());
  EXPECT_EQ(rec->written(), 2u);

  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("# units: counts"), std::string::npos);
  EXPECT_NE(text.str().find(
                "t,x,y,z,temp,flags\n0.005000,12,-256,3,24.500,0\n0.010000,12,-256,3,nan,3\n"),
            std::string::npos)
      << text.str();
  std::ifstream again(path);
  RecordingHeader header = readRecordingHeader(again);
  ASSERT_TRUE(header.found);
  EXPECT_EQ(header.info.name, "icocal reference μ-IMU");
  EXPECT_EQ(header.info.vid, 0x1209);
  EXPECT_EQ(header.info.pid, 0xa345);
  EXPECT_EQ(header.info.serial, "SN0001");
  EXPECT_EQ(header.info.profile, "icocal-mu-imu-hid");
  EXPECT_EQ(header.info.units, "counts");
  EXPECT_EQ(header.info.rate_hz, 200.0);
  EXPECT_EQ(header.info.input.sensitivity, 256.0);
  EXPECT_EQ(header.info.input.range_g, 4.0);
  EXPECT_EQ(header.info.input.zero, Vec3(1, -2, 3));
  std::filesystem::remove(path);
}

TEST(Recorder, RefusesAnUnwritablePath) {
  auto rec = CsvRecorder::create("/nonexistent-dir/x.csv", exampleDevice(), false);
  ASSERT_FALSE(rec.ok());
  EXPECT_NE(rec.error().message.find("/nonexistent-dir/x.csv"), std::string::npos);
}

TEST(Recorder, ReportsAFullDisk) {
  auto rec = CsvRecorder::create("/dev/full", exampleDevice(), false);
  ASSERT_TRUE(rec.ok());
  std::vector<Sample> many(20000);
  Status wrote = rec->write(many);
  Status closed = rec->close();
  EXPECT_FALSE(wrote.ok() && closed.ok());
}

// sim → record → replay as fast as possible gives back exactly the recorded samples.
TEST(Replay, RecordedSimulatorPlaysBackExactly) {
  SourceOptions sim_options;
  sim_options.sim_rate_hz = 5000.0;
  sim_options.sim_tour_options.time_scale = 0.02;
  auto sim = openSource("sim:5", sim_options);
  ASSERT_TRUE(sim.ok());
  ASSERT_TRUE((*sim)->start().ok());
  std::vector<Sample> recorded = drainUntilEnded(**sim, 20s);
  (*sim)->stop();
  ASSERT_EQ((*sim)->status(), ConnectionStatus::Ended);
  ASSERT_GT(recorded.size(), 1000u);

  const std::string path = tempPath("sim.csv");
  {
    auto rec = CsvRecorder::create(path, (*sim)->info(), false);
    ASSERT_TRUE(rec.ok());
    ASSERT_TRUE(rec->write(recorded).ok());
    ASSERT_TRUE(rec->close().ok());
  }
  SourceOptions fast;
  fast.replay_speed = 0.0;
  fast.ring_capacity = 256;  // smaller than the file: a fast replay waits, never drops
  auto replay = openSource("replay:" + path, fast);
  ASSERT_TRUE(replay.ok()) << replay.error().message;
  EXPECT_EQ((*replay)->info().transport, Transport::Replay);
  EXPECT_EQ((*replay)->info().input.sensitivity, 256.0);
  EXPECT_EQ((*replay)->info().input.range_g, 2.0);
  EXPECT_EQ((*replay)->info().serial, "sim-5");
  EXPECT_NE((*replay)->info().name.find("simulated ADXL345"), std::string::npos);
  ASSERT_TRUE((*replay)->start().ok());
  std::vector<Sample> played = drainUntilEnded(**replay);
  (*replay)->stop();
  EXPECT_EQ((*replay)->status(), ConnectionStatus::Ended);
  ASSERT_EQ(played.size(), recorded.size());
  for (std::size_t k = 0; k < played.size(); ++k) {
    ASSERT_NEAR(played[k].t, recorded[k].t, 1e-6) << k;
    for (int i = 0; i < 3; ++i) ASSERT_EQ(played[k].axes[i], recorded[k].axes[i]) << k;
  }
  const SourceCounters c = (*replay)->counters();
  EXPECT_EQ(c.samples, recorded.size());
  EXPECT_EQ(c.dropped_full, 0u);
  EXPECT_EQ(c.malformed, 0u);
  std::filesystem::remove(path);
}

TEST(Replay, OwnPaceFollowsTheTimestampsAndCountsMalformedRows) {
  const std::string path = tempPath("paced.csv");
  {
    std::ofstream out(path);
    out << "t,x,y,z\n";
    for (int k = 0; k < 50; ++k) {
      out << k * 0.01 << ",1,2,256\n";
      if (k == 10) out << "0.105,abc,2,3\n";
      if (k == 20) out << "0.205,1,2\n";
    }
  }
  auto replay = openSource("replay:" + path);
  ASSERT_TRUE(replay.ok()) << replay.error().message;
  const auto start = std::chrono::steady_clock::now();
  ASSERT_TRUE((*replay)->start().ok());
  std::vector<Sample> played = drainUntilEnded(**replay);
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  (*replay)->stop();
  EXPECT_EQ(played.size(), 50u);
  EXPECT_EQ((*replay)->counters().malformed, 2u);
  EXPECT_GE(elapsed, 0.49 * 0.99);  // last sample at 0.49 s
  EXPECT_EQ((*replay)->info().units, "as recorded");
  std::filesystem::remove(path);
}

TEST(Replay, MissingFileIsAClearError) {
  auto replay = openSource("replay:/nonexistent/recording.csv");
  ASSERT_FALSE(replay.ok());
  EXPECT_NE(replay.error().message.find("/nonexistent/recording.csv"), std::string::npos);
}

}  // namespace
}  // namespace icocal
