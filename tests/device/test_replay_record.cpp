// record (any source to CSV with a self-describing header) and replay:FILE.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <thread>
#include <vector>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "core/capture/simulator.hpp"
#include "core/files/calibration_file.hpp"
#include "core/files/cwa_reader.hpp"
#include "device/recorder.hpp"
#include "device/source.hpp"

#ifndef ICOCAL_CORE_TEST_DATA
#error "ICOCAL_CORE_TEST_DATA must name tests/data"
#endif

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

// A real AX3's own file (tests/data, from GGIRread: 100 Hz, ±8 g, packed, 17,400 samples) as a
// live source: the device, serial, range and rate its reader found, in g, every sample as the
// reader decodes it, at the file's own pace or as fast as possible.
TEST(Replay, ARealAx3CwaFilePlaysBackAsASource) {
  const std::string path = std::string(ICOCAL_CORE_TEST_DATA) + "/ggirread_ax3_testfile.cwa";
  std::vector<Sample> decoded;
  {
    auto reader = CwaReader::open(path);
    ASSERT_TRUE(reader.ok()) << reader.error().message;
    std::vector<Sample> block;
    while ((*reader)->readBlock(block)) decoded.insert(decoded.end(), block.begin(), block.end());
  }
  ASSERT_EQ(decoded.size(), 17400u);

  SourceOptions fast;
  fast.replay_speed = 0.0;
  fast.ring_capacity = 1024;  // smaller than the file: a fast replay waits, never drops
  auto replay = openSource("replay:" + path, fast);
  ASSERT_TRUE(replay.ok()) << replay.error().message;
  ImuSource& source = **replay;
  const DeviceInfo& info = source.info();
  EXPECT_EQ(info.transport, Transport::Replay);
  EXPECT_EQ(info.serial, "39434");
  EXPECT_NE(info.name.find("AX3 39434"), std::string::npos) << info.name;
  EXPECT_EQ(info.units, "g");
  EXPECT_EQ(info.input.sensitivity, 1.0);
  EXPECT_EQ(info.input.range_g, 8.0);
  EXPECT_EQ(info.rate_hz, 100.0);
  ASSERT_TRUE(source.start().ok());
  const std::vector<Sample> played = drainUntilEnded(source);
  source.stop();
  EXPECT_EQ(source.status(), ConnectionStatus::Ended) << source.statusMessage();
  ASSERT_EQ(played.size(), decoded.size());
  for (std::size_t k = 0; k < played.size(); ++k) {
    ASSERT_EQ(played[k].t, decoded[k].t) << k;
    ASSERT_EQ(played[k].axes, decoded[k].axes) << k;
    ASSERT_EQ(played[k].flags, decoded[k].flags) << k;
  }
  // The wrist it was worn on moved: readings up to a few g, about 1 g on average.
  double norm = 0.0;
  for (const Sample& s : played) norm += info.input.toG(s).norm();
  norm /= static_cast<double>(played.size());
  EXPECT_GT(norm, 0.8);
  EXPECT_LT(norm, 1.3);
  const SourceCounters c = source.counters();
  EXPECT_EQ(c.samples, decoded.size());
  EXPECT_EQ(c.dropped_full, 0u);
  EXPECT_EQ(c.malformed, 0u);

  // At its own pace: 0.5 s of it takes 0.5 s (the first samples, then stopped).
  auto paced = openSource("replay:" + path);
  ASSERT_TRUE(paced.ok());
  const auto start = std::chrono::steady_clock::now();
  ASSERT_TRUE((*paced)->start().ok());
  std::this_thread::sleep_for(500ms);
  (*paced)->stop();
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::vector<Sample> first(4096);
  const std::size_t n = (*paced)->read(first);
  ASSERT_GT(n, 10u);
  const double span = first[n - 1].t - first[0].t;
  EXPECT_LE(span, elapsed + 0.02);
  EXPECT_GT(span, 0.3);
  EXPECT_EQ(first[0].axes, decoded[0].axes);
}

// The damaged copy of that file: the reader skips the six damaged blocks and the replay plays
// what is left, each jump flagged as a gap, and ends (not fails).
TEST(Replay, ADamagedCwaFilePlaysWhatIsIntactWithItsGapsFlagged) {
  const std::string path = std::string(ICOCAL_CORE_TEST_DATA) +
                           "/ggirread_ax3_testfile_corrupt_blocks_0_13_14_142_143_144.cwa";
  SourceOptions fast;
  fast.replay_speed = 0.0;
  auto replay = openSource("replay:" + path, fast);
  ASSERT_TRUE(replay.ok()) << replay.error().message;
  ASSERT_TRUE((*replay)->start().ok());
  const std::vector<Sample> played = drainUntilEnded(**replay);
  (*replay)->stop();
  EXPECT_EQ((*replay)->status(), ConnectionStatus::Ended) << (*replay)->statusMessage();
  EXPECT_EQ(played.size(), 17400u - 6 * 120);
  std::size_t gaps = 0;
  for (std::size_t k = 1; k < played.size(); ++k) {
    ASSERT_GT(played[k].t, played[k - 1].t) << k;
    if (played[k].afterGap()) {
      ++gaps;
      EXPECT_GT(played[k].t - played[k - 1].t, 1.0) << k;  // 120 samples at 100 Hz or more
    }
  }
  // Blocks 13–14: one gap. Block 0 comes before the first sample and 142–144 are the file's
  // last three, after the last one.
  EXPECT_EQ(gaps, 1u);
}

#ifdef ICOCAL_CLI_FOR_TESTS
// `icocal stream --record` of the simulated device, then `icocal calibrate` of that file as a
// separate process with no --scale: the header's sensitivity, zero and range are read and the
// simulated sensor's true S and O come back.
TEST(Replay, ARecordingOfTheSimulatorCalibratesWithoutScale) {
  const std::string rec = tempPath("stream.csv"), cal = tempPath("stream.icocal.json");
  const std::string cli = ICOCAL_CLI_FOR_TESTS;
  // The tour is 12 × (3 s hold + 2 s move) = 60 s of samples, run 40 times faster.
  const std::string stream = cli + " stream --source sim:11 --sim-speed 40 --seconds 20 --record " +
                             rec + " > " + rec + ".out 2>&1";
  ASSERT_EQ(std::system(stream.c_str()), 0) << stream;
  std::string header;
  {
    std::ifstream in(rec);
    std::string line;
    while (std::getline(in, line) && line.rfind('#', 0) == 0) header += line + "\n";
  }
  EXPECT_NE(header.find("sensitivity_per_g"), std::string::npos) << header;

  const std::string calibrate =
      cli + " calibrate --input " + rec + " --out " + cal + " > " + rec + ".cal 2>&1";
  const int status = std::system(calibrate.c_str());
  std::ifstream report(rec + ".cal");
  const std::string text((std::istreambuf_iterator<char>(report)), {});
  ASSERT_EQ(status, 0) << text;
  EXPECT_NE(text.find("units from the file"), std::string::npos) << text;
  auto file = readCalibrationFile(cal);
  ASSERT_TRUE(file.ok()) << file.error().message;
  EXPECT_EQ(file->sensor.input.sensitivity, 256.0);
  EXPECT_EQ(file->observations.size(), 12u) << text;
  const SimulatedSensor sensor = SimulatedSensor::adxl345(11);
  const Params truth = sensor.truth.toParams(), est = file->calibration().toParams();
  for (int i = 0; i < 9; ++i) {
    EXPECT_LT(std::abs(est(i) - truth(i)), 5 * file->fit.standard_errors(i) + 1e-4)
        << "parameter " << i << ": " << est(i) << " vs " << truth(i) << "\n"
        << text;
  }
  // A saturated burst flagged in the file's flags column (0.3 s inside the second hold, the
  // values left as they are) is refused by calibrate, and no still window covers it.
  const std::string flagged = tempPath("flagged.csv");
  std::size_t burst = 0;
  {
    std::ifstream in(rec);
    std::ofstream out(flagged);
    std::string line;
    bool rows = false;
    while (std::getline(in, line)) {
      if (rows) {
        const double t = std::strtod(line.c_str(), nullptr);
        const std::size_t comma = line.rfind(',');
        if (t >= 8.0 && t < 8.3 && comma != std::string::npos) {
          line = line.substr(0, comma + 1) + "1";
          ++burst;
        }
      } else if (line.rfind('#', 0) != 0) {
        rows = true;
        EXPECT_NE(line.find("flags"), std::string::npos) << line;
      }
      out << line << "\n";
    }
  }
  EXPECT_GE(burst, 29u);
  EXPECT_LE(burst, 31u);
  const std::string flagged_json = tempPath("flagged.json");
  ASSERT_EQ(
      std::system(
          (cli + " calibrate --json --input " + flagged + " > " + flagged_json + " 2>&1").c_str()),
      0);
  std::ifstream flagged_in(flagged_json);
  const auto j = nlohmann::json::parse(flagged_in, nullptr, false);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["rejected_by_cause"]["saturated"].get<std::size_t>(), burst) << j.dump(2);
  for (const auto& w : j["still_windows"]) {
    const double a = w["t_start"].get<double>(), b = w["t_end"].get<double>();
    EXPECT_TRUE(b < 8.0 || a >= 8.29) << a << " .. " << b;
  }
  std::filesystem::remove(flagged);
  std::filesystem::remove(flagged_json);

  // An explicit option still wins over the header: with --scale 1 the same file is read as
  // 1 unit per g (and then everything is far beyond the header's ±2 g range).
  EXPECT_NE(text.find("/ 256 per g (units from the file)"), std::string::npos) << text;
  const std::string wrong =
      cli + " calibrate --scale 1 --input " + rec + " > " + rec + ".wrong 2>&1";
  EXPECT_NE(std::system(wrong.c_str()), 0);
  std::ifstream wrong_out(rec + ".wrong");
  const std::string wrong_text((std::istreambuf_iterator<char>(wrong_out)), {});
  EXPECT_NE(wrong_text.find("/ 1 per g"), std::string::npos) << wrong_text;
  for (const std::string& p : {rec, cal, rec + ".out", rec + ".cal", rec + ".wrong"})
    std::filesystem::remove(p);
}
#endif

TEST(Replay, MissingFileIsAClearError) {
  auto replay = openSource("replay:/nonexistent/recording.csv");
  ASSERT_FALSE(replay.ok());
  EXPECT_NE(replay.error().message.find("/nonexistent/recording.csv"), std::string::npos);
}

}  // namespace
}  // namespace icocal
