// The axivity: source, `send` and detection against the emulated AX3/AX6 on a real pty
// (axivity_emulator.hpp), the _icocal metadata key, and detection through a sysfs tree and
// a mount table on disk.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "axivity_emulator.hpp"
#include "core/capture/session.hpp"
#include "core/files/axivity_key.hpp"
#include "core/files/cwa_reader.hpp"
#include "core/files/cwa_writer.hpp"
#include "device/axivity.hpp"
#include "device/source.hpp"
#include "source_wait.hpp"

namespace icocal {
namespace {

using namespace std::chrono_literals;
using testing::AxivityEmulator;
using testing::AxivityEmulatorOptions;

Calibration trueCalibration() {
  Calibration c;
  c.S << 1.021, 0.004, -0.006,  //
      0.004, 0.982, 0.003,      //
      -0.006, 0.003, 1.013;
  c.O = Vec3(0.031, -0.022, 0.047);
  return c;
}

// ---- the _icocal key --------------------------------------------------------------------------

TEST(AxivityKey, RoundTripsAndChecksItsChecksum) {
  const Calibration c = trueCalibration();
  const std::string value = encodeIcocalKeyValue(c, "20261216");
  EXPECT_LT(value.size(), 140u) << value;
  for (const char ch : value) {  // its own URL encoding: unreserved characters only
    EXPECT_TRUE(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' ||
                ch == '.' || ch == '~')
        << value;
  }
  auto key = decodeIcocalKeyValue(value);
  ASSERT_TRUE(key.ok()) << key.error().message;
  EXPECT_EQ(key->date, "20261216");
  EXPECT_EQ(key->model, "symmetric-9");
  EXPECT_LT((key->calibration.S - c.S).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((key->calibration.O - c.O).cwiseAbs().maxCoeff(), 1e-7);

  std::string damaged = value;
  damaged[20] = damaged[20] == '1' ? '2' : '1';  // one digit of S changed
  auto refused = decodeIcocalKeyValue(damaged);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("checksum does not match"), std::string::npos);
  EXPECT_FALSE(decodeIcocalKeyValue(value.substr(0, value.size() - 3)).ok());
  EXPECT_FALSE(decodeIcocalKeyValue("2" + value.substr(1)).ok());
}

TEST(AxivityKey, KeepsEveryOtherByteAndReplacesItsOwnKey) {
  const std::string value = encodeIcocalKeyValue(trueCalibration(), "20261216");
  const std::string old = "_sc=Clinic%20A&_se=left%20wrist&&weird=%ZZ+x&_p=42";
  auto added = withIcocalKey(old + "      ", value);
  ASSERT_TRUE(added.ok()) << added.error().message;
  EXPECT_EQ(*added, old + "&_icocal=" + value);
  // Sent again (another calibration): the old key goes, the rest stays, in order.
  const std::string value2 = encodeIcocalKeyValue(Calibration{}, "20270101");
  auto replaced = withIcocalKey(*added, value2);
  ASSERT_TRUE(replaced.ok());
  EXPECT_EQ(*replaced, old + "&_icocal=" + value2);
  // A key in the middle, and a leading '?'.
  auto middle = withIcocalKey("?a=1&_icocal=" + value + "&b=2", value2);
  ASSERT_TRUE(middle.ok());
  EXPECT_EQ(*middle, "?a=1&b=2&_icocal=" + value2);
  EXPECT_EQ(*withIcocalKey("", value2), "_icocal=" + value2);
  // And the pairs, decoded.
  const auto pairs = parseUrlMetadata(*replaced);
  ASSERT_EQ(pairs.size(), 5u);
  EXPECT_EQ(pairs[0].second, "Clinic A");
  EXPECT_EQ(pairs[2].second, "%ZZ x");  // a malformed escape is kept as it is
  auto found = findIcocalKey(pairs);
  ASSERT_TRUE(found.ok()) << found.error().message;
  EXPECT_EQ(found->date, "20270101");
}

TEST(AxivityKey, AFullBlockIsRefusedWithTheReason) {
  const std::string value = encodeIcocalKeyValue(trueCalibration(), "20261216");
  const std::string full = "_notes=" + std::string(420, 'x');
  auto refused = withIcocalKey(full, value);
  ASSERT_FALSE(refused.ok());
  const std::string& m = refused.error().message;
  EXPECT_NE(m.find("427 of 448"), std::string::npos) << m;
  EXPECT_NE(m.find("nothing was written"), std::string::npos) << m;
  // Exactly 448 fits.
  const std::string fits(448 - 9 - value.size(), 'y');
  auto ok = withIcocalKey("a=" + fits.substr(2), value);
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_EQ(ok->size(), 448u);
}

TEST(AxivityKey, TheCwaReaderFindsTheKeyInAFileHeaderThatCarriesIt) {
  const Calibration c = trueCalibration();
  const std::string path = "/tmp/icocal-key-" + std::to_string(::getpid()) + ".cwa";
  CwaWriterOptions w;
  w.annotation = {
      {"_sc", "Clinic A"}, {"_icocal", encodeIcocalKeyValue(c, "20261216")}, {"_se", "left wrist"}};
  {
    auto writer = CwaWriter::create(path, w);
    ASSERT_TRUE(writer.ok()) << writer.error().message;
    for (int i = 0; i < 300; ++i) {
      Sample s;
      s.t = 1.8e9 + i / 100.0;
      s.axes = {0.0, 0.0, 1.0};
      ASSERT_TRUE((*writer)->add(s).ok());
    }
    ASSERT_TRUE((*writer)->close().ok());
  }
  auto reader = CwaReader::open(path);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  auto key = findIcocalKey((*reader)->info().metadata);
  ASSERT_TRUE(key.ok()) << key.error().message;
  EXPECT_EQ(key->date, "20261216");
  EXPECT_LT((key->calibration.S - c.S).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((key->calibration.O - c.O).cwiseAbs().maxCoeff(), 1e-7);
  // A file without it says so.
  w.annotation = {{"_sc", "Clinic A"}};
  {
    auto writer = CwaWriter::create(path, w);
    ASSERT_TRUE(writer.ok());
    ASSERT_TRUE((*writer)->close().ok());
  }
  auto plain = CwaReader::open(path);
  ASSERT_TRUE(plain.ok());
  auto none = findIcocalKey((*plain)->info().metadata);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("no _icocal key"), std::string::npos);
  std::filesystem::remove(path);
}

// ---- the live source ---------------------------------------------------------------------

AxivityEmulatorOptions tourOptions() {
  AxivityEmulatorOptions o;
  o.truth = trueCalibration();
  // Holds of 2.4 s: a pose needs 1.1 s of still lines (0.3 s window + 0.8 s hold), and a stall
  // of the emulator or reader thread longer than 0.2 s (a loaded machine) breaks a still run;
  // at 1.6 s one stall per hold lost the pose, and the test captured 2 poses at load 14.
  o.tour.hold_s = 2.4;
  o.tour.move_s = 0.6;
  o.tour.motion_jitter_g = 0.02;
  o.pose_error_g = 0.001;  // 1.5 mg put the S standard error at 0.0020–0.0022, on the limit
  o.tour.tilt_error_deg = 3.0;
  o.tour.seed = 11;
  return o;
}

TEST(AxivityEmulated, TwelvePoseSessionReachesGoodEnoughAndRestoresTheRate) {
  AxivityEmulator device(tourOptions());
  auto source = openSource("axivity:" + device.port());
  ASSERT_TRUE(source.ok()) << source.error().message;
  ImuSource& ax3 = **source;
  EXPECT_EQ(ax3.info().input.sensitivity, 256.0);
  EXPECT_EQ(ax3.info().input.range_g, 8.0);
  EXPECT_EQ(ax3.info().serial, "CWA40123");
  EXPECT_NE(ax3.info().name.find("Axivity AX3"), std::string::npos) << ax3.info().name;
  auto* live = dynamic_cast<axivity::LiveDevice*>(&ax3);
  ASSERT_NE(live, nullptr);
  EXPECT_EQ(live->rateFound().code, 138);

  SessionOptions so;
  so.stillness.window_s = 0.3;
  so.stillness.hold_s = 0.8;
  Session session(ax3.info().identity(), so);  // the outlier test on, as in the app
  ASSERT_TRUE(ax3.start().ok());
  std::vector<Sample> buffer(512);
  // The tour takes 12 × 3 s; good enough comes at 9 to 12 poses. The deadline is for a loaded
  // machine (its own ctest entry allows 120 s).
  const auto deadline = std::chrono::steady_clock::now() + 90s;
  bool rate_set_while_streaming = false;
  while (std::chrono::steady_clock::now() < deadline) {
    const std::size_t n = ax3.read(buffer);
    session.feed(std::span<const Sample>(buffer.data(), n));
    rate_set_while_streaming = rate_set_while_streaming || device.rateCode() == 74;
    if (session.snapshot().verdict.good_enough) break;
    if (device.tourDone() && n == 0) break;
    if (n == 0) std::this_thread::sleep_for(5ms);
  }
  const SessionSnapshot& snap = session.snapshot();
  ax3.stop();
  EXPECT_TRUE(rate_set_while_streaming);
  std::string reasons;
  for (const auto& r : snap.verdict.reasons) reasons += r + "; ";
  for (const auto& p : snap.poses) {
    reasons += "\n pose " + std::to_string(p.observation.target) + " residual " +
               std::to_string(p.residual_mg) + " mg, " + std::to_string(p.observation.samples) +
               " samples, " + std::to_string(p.observation.t_end - p.observation.t_start) +
               " s, mean " + std::to_string(p.observation.mean(0)) + " " +
               std::to_string(p.observation.mean(1)) + " " + std::to_string(p.observation.mean(2)) +
               " loo " + std::to_string(p.loo_residual_mg) + " sd " +
               std::to_string(std::sqrt(p.observation.covariance(0, 0)) * 1000);
  }
  EXPECT_TRUE(snap.verdict.good_enough) << snap.poses.size() << " poses: " << reasons;
  EXPECT_GE(snap.poses.size(), 9u);  // good enough can come before the 12th
  for (const PoseReport& p : snap.poses) EXPECT_LT(std::abs(p.residual_mg), 5.0) << reasons;
  ASSERT_TRUE(snap.fit.has_value());
  const Params truth = trueCalibration().toParams(), est = snap.fit->calibration.toParams();
  for (int i = 0; i < 9; ++i) {
    EXPECT_LT(std::abs(est(i) - truth(i)), 5 * snap.fit->standard_errors(i) + 1e-4)
        << "parameter " << i << ": " << est(i) << " vs " << truth(i);
  }
  EXPECT_EQ(ax3.counters().malformed, 0u);
  // Restored, and nothing that rewrites the file or erases the drive.
  EXPECT_EQ(device.rateCode(), 138);
  EXPECT_FALSE(device.received("COMMIT"));
  EXPECT_FALSE(device.received("FORMAT"));
  const auto commands = device.commands();
  ASSERT_FALSE(commands.empty());
  EXPECT_EQ(commands.front(), "ID");
  EXPECT_EQ(commands.back(), "RATE 138");
  EXPECT_TRUE(device.received("STREAM"));
  EXPECT_FALSE(device.streaming());
}

TEST(AxivityEmulated, Ax6ScalesBy4096AndCarriesTheGyroscope) {
  AxivityEmulatorOptions o;
  o.ax6 = true;
  o.fixed_counts = std::array<int, 6>{205, -410, 4096, 1638, -3277, 0};
  AxivityEmulator device(o);
  auto source = openSource("axivity:" + device.port());
  ASSERT_TRUE(source.ok()) << source.error().message;
  ImuSource& ax6 = **source;
  EXPECT_EQ(ax6.info().input.sensitivity, 4096.0);
  EXPECT_EQ(ax6.info().serial, "AX640123");
  ASSERT_TRUE(ax6.start().ok());
  const auto samples = testing::readAtLeast(ax6, 20);
  ASSERT_GE(samples.size(), 20u);
  const Vec3 g = ax6.info().input.toG(samples.back());
  EXPECT_DOUBLE_EQ(g(2), 1.0);
  EXPECT_DOUBLE_EQ(g(0), 205.0 / 4096.0);
  EXPECT_DOUBLE_EQ(g(1), -410.0 / 4096.0);
  auto* live = dynamic_cast<axivity::LiveDevice*>(&ax6);
  ASSERT_NE(live, nullptr);
  std::vector<axivity::GyroSample> gyro(64);
  const std::size_t n = live->readGyro(gyro);
  ASSERT_GE(n, 20u);
  EXPECT_NEAR(gyro[n - 1].dps[0], 1638 * 2000.0 / 32768.0, 1e-9);  // 99.98 °/s
  EXPECT_NEAR(gyro[n - 1].dps[1], -3277 * 2000.0 / 32768.0, 1e-9);
  EXPECT_EQ(gyro[n - 1].dps[2], 0.0);
  ax6.stop();
  EXPECT_EQ(device.rateCode(), 138);
  // Time stamps from the host clock, at the preview's jittery rate.
  const double span = samples.back().t - samples.front().t;
  const double hz = static_cast<double>(samples.size() - 1) / span;
  EXPECT_GT(hz, 40.0);
  EXPECT_LT(hz, 120.0);
}

// Issue 26, item 3: the live source set no temperature, so desk poses on a recording base with a
// temperature term were fitted as if at the recording's T0. It asks SAMPLE 3 before each preview
// run and every sample carries the answer; a device that does not answer gives NaN, not a guess.
TEST(AxivityEmulated, SamplesCarryTheTemperatureOfSample3) {
  for (const double celsius : {21.3, double(NAN)}) {
    AxivityEmulatorOptions o;
    o.fixed_counts = std::array<int, 6>{0, 0, 256, 0, 0, 0};
    o.temperature_c = celsius;
    AxivityEmulator device(o);
    auto source = openSource("axivity:" + device.port());
    ASSERT_TRUE(source.ok()) << source.error().message;
    ImuSource& ax3 = **source;
    ASSERT_TRUE(ax3.start().ok());
    const auto samples = testing::readAtLeast(ax3, 10);
    ax3.stop();
    ASSERT_GE(samples.size(), 10u);
    EXPECT_TRUE(device.received("SAMPLE 3"));
    for (const Sample& s : samples) {
      if (std::isnan(celsius)) {
        EXPECT_FALSE(s.hasTemperature()) << s.temperature;
      } else {
        EXPECT_NEAR(s.temperature, celsius, 1e-5);
      }
    }
  }
}

// The rule of core/capture/saturation.hpp: within one count of full scale. At ±8 g the AX3's
// preview reads −2048..2047 (1/256 g) and the AX6's −32768..32767 (1/4096 g): the ceilings,
// 7.996 g and 7.9998 g, are clipped readings below 8 g.
TEST(AxivityEmulated, TheCeilingOfEitherModelIsSaturated) {
  struct Case {
    bool ax6;
    std::array<int, 6> counts;
    bool saturated;
  };
  const Case cases[] = {
      {false, {2047, 0, 256, 0, 0, 0}, true},      {false, {0, -2048, 256, 0, 0, 0}, true},
      {false, {2046, -2046, 256, 0, 0, 0}, false}, {true, {0, 0, 32767, 0, 0, 0}, true},
      {true, {-32768, 0, 4096, 0, 0, 0}, true},    {true, {32766, 0, 4096, 0, 0, 0}, false},
  };
  for (const Case& c : cases) {
    AxivityEmulatorOptions o;
    o.ax6 = c.ax6;
    o.fixed_counts = c.counts;
    AxivityEmulator device(o);
    auto source = openSource("axivity:" + device.port());
    ASSERT_TRUE(source.ok()) << source.error().message;
    ImuSource& dev = **source;
    EXPECT_EQ(dev.info().input.range_g, 8.0);
    ASSERT_TRUE(dev.start().ok());
    const auto samples = testing::readAtLeast(dev, 5);
    dev.stop();
    ASSERT_GE(samples.size(), 5u);
    for (const Sample& s : samples) {
      EXPECT_EQ(s.axes[0], c.counts[0]);
      EXPECT_EQ(s.saturated(), c.saturated)
          << (c.ax6 ? "AX6 " : "AX3 ") << c.counts[0] << "," << c.counts[1] << "," << c.counts[2];
    }
  }
}

TEST(AxivityEmulated, UnplugMidStreamSetsTheStatusAndReconnects) {
  AxivityEmulatorOptions o = tourOptions();
  o.tour.endless = true;
  AxivityEmulator device(o);
  SourceOptions options;
  options.rescan_interval = 50ms;
  auto source = openSource("axivity:" + device.port(), options);
  ASSERT_TRUE(source.ok()) << source.error().message;
  ImuSource& ax3 = **source;
  ASSERT_TRUE(ax3.start().ok());
  const auto streamed = testing::readAtLeast(ax3, 10);
  ASSERT_GE(streamed.size(), 10u);
  device.unplug();
  ASSERT_TRUE(testing::waitFor(ax3, ConnectionStatus::Disconnected, 3s))
      << statusName(ax3.status());
  EXPECT_NE(ax3.statusMessage().find("went away"), std::string::npos) << ax3.statusMessage();
  std::this_thread::sleep_for(200ms);  // still away: the rescans find nothing
  EXPECT_EQ(ax3.status(), ConnectionStatus::Disconnected);
  // Everything from before the unplug (the port is closed now: nothing more arrives).
  std::vector<Sample> before(4096);
  const std::size_t n_before = ax3.read(before);
  const double last_before = n_before > 0 ? before[n_before - 1].t : streamed.back().t;
  for (std::size_t k = 0; k < n_before; ++k) EXPECT_FALSE(before[k].afterGap()) << k;
  device.replug();
  ASSERT_TRUE(testing::waitFor(ax3, ConnectionStatus::Streaming, 3s)) << ax3.statusMessage();
  EXPECT_EQ(ax3.counters().reconnects, 1u);
  const auto after = testing::readAtLeast(ax3, 10);
  ASSERT_GE(after.size(), 10u);
  // The first sample after the outage carries the gap flag, and its host-clock time shows the
  // outage (at least the 200 ms it was away), the next ones carry no flag.
  EXPECT_TRUE(after[0].afterGap());
  EXPECT_GT(after[0].t - last_before, 0.2);
  for (std::size_t k = 1; k < after.size(); ++k) EXPECT_FALSE(after[k].afterGap()) << k;
  ax3.stop();
  EXPECT_EQ(device.rateCode(), 138);
  EXPECT_FALSE(device.received("COMMIT"));
  EXPECT_FALSE(device.received("FORMAT"));
}

TEST(AxivityEmulated, APortHeldByAnotherProgramIsAClearError) {
  AxivityEmulator device(tourOptions());
  const int fd = ::open(device.port().c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  auto source = openSource("axivity:" + device.port());
  ASSERT_FALSE(source.ok());
  const std::string& m = source.error().message;
  EXPECT_NE(m.find("held by another program"), std::string::npos) << m;
  EXPECT_NE(m.find("pid " + std::to_string(::getpid())), std::string::npos) << m;
  ::close(fd);
  EXPECT_TRUE(openSource("axivity:" + device.port()).ok());
}

TEST(AxivityEmulated, NotAnAxivityOrMissingIsAClearError) {
  auto missing = openSource("axivity:/dev/ttyICOCAL_NOPE");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("/dev/ttyICOCAL_NOPE"), std::string::npos);
  auto serial = openSource("axivity:CWA99999");
  ASSERT_FALSE(serial.ok());
  EXPECT_NE(serial.error().message.find("04d8:0057"), std::string::npos) << serial.error().message;
}

// ---- send ---------------------------------------------------------------------------------

TEST(AxivitySend, KeepsTheOtherKeysByteForByteAndReadsBack) {
  AxivityEmulatorOptions o;
  o.metadata = "_sc=Newcastle%20clinic&_se=left%20wrist&_sn=Study%2042&_p=1234";
  AxivityEmulator device(o);
  const Calibration c = trueCalibration();
  auto sent = axivity::sendCalibration(device.port(), c, "20261216");
  ASSERT_TRUE(sent.ok()) << sent.error().message;
  EXPECT_EQ(sent->before, o.metadata);
  const std::string now = device.metadata();
  EXPECT_EQ(now.substr(0, o.metadata.size() + 1), o.metadata + "&");
  EXPECT_EQ(std::string(trimAxivityMetadata(now)), sent->after);
  auto key = findIcocalKey(parseUrlMetadata(now));
  ASSERT_TRUE(key.ok()) << key.error().message;
  EXPECT_LT((key->calibration.S - c.S).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_FALSE(device.received("COMMIT"));
  EXPECT_FALSE(device.received("FORMAT"));
  EXPECT_FALSE(device.received("RATE"));
  // Sent again: one key, not two; the others still as they were.
  ASSERT_TRUE(axivity::sendCalibration(device.port(), Calibration{}, "20270101").ok());
  const auto pairs = parseUrlMetadata(device.metadata());
  ASSERT_EQ(pairs.size(), 5u);
  EXPECT_EQ(device.metadata().substr(0, o.metadata.size() + 1), o.metadata + "&");
  EXPECT_EQ(findIcocalKey(pairs)->date, "20270101");
}

TEST(AxivitySend, AFullMetadataBlockIsRefusedAndNothingIsWritten) {
  AxivityEmulatorOptions o;
  o.metadata = "_notes=" + std::string(400, 'n');
  AxivityEmulator device(o);
  auto sent = axivity::sendCalibration(device.port(), trueCalibration(), "20261216");
  ASSERT_FALSE(sent.ok());
  EXPECT_NE(sent.error().message.find("407 of 448"), std::string::npos) << sent.error().message;
  for (const std::string& c : device.commands()) {
    EXPECT_EQ(c.find('='), std::string::npos) << "a write was sent: " << c;
  }
  std::string expected = o.metadata;
  expected.resize(448, ' ');
  EXPECT_EQ(device.metadata(), expected);
}

#ifdef ICOCAL_CLI_FOR_TESTS
TEST(AxivitySend, TheSendCommandWritesTheKeyOfACalibrationFile) {
  AxivityEmulatorOptions o;
  o.metadata = "_sc=Clinic";
  AxivityEmulator device(o);
  const std::string file = std::string(ICOCAL_TEST_DATA) + "/../../data/golden.icocal.json";
  const std::string dir = "/tmp/icocal-send-" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const std::string send = std::string(ICOCAL_CLI_FOR_TESTS) + " send --cal " + file +
                           " --source axivity:" + device.port() + " > " + dir + "/send.log 2>&1";
  const int status = std::system(send.c_str());
  std::ifstream log(dir + "/send.log");
  const std::string text((std::istreambuf_iterator<char>(log)), {});
  ASSERT_EQ(WEXITSTATUS(status), 0) << text;
  EXPECT_NE(text.find("read back"), std::string::npos) << text;
  EXPECT_EQ(device.metadata().substr(0, 11), "_sc=Clinic&");
  EXPECT_TRUE(findIcocalKey(parseUrlMetadata(device.metadata())).ok());
  std::filesystem::remove_all(dir);
}
#endif

// ---- detection ----------------------------------------------------------------------------

void writeText(const std::filesystem::path& p, const std::string& text) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p) << text << "\n";
}

std::uint32_t packCwaTime(int y, int mo, int d, int h, int mi, int s) {
  return static_cast<std::uint32_t>(y - 2000) << 26 | static_cast<std::uint32_t>(mo) << 22 |
         static_cast<std::uint32_t>(d) << 17 | static_cast<std::uint32_t>(h) << 12 |
         static_cast<std::uint32_t>(mi) << 6 | static_cast<std::uint32_t>(s);
}

TEST(AxivityDetect, FindsTheDeviceItsPortAndItsMountedRecordingThroughSysfs) {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / ("icocal-sysfs-" + std::to_string(::getpid()));
  fs::remove_all(root);
  const fs::path dev = root / "sys/devices/pci0000:00/usb1/1-2";
  writeText(dev / "idVendor", "04d8");
  writeText(dev / "idProduct", "0057");
  writeText(dev / "serial", "CWA40123");
  fs::create_directories(dev / "1-2:1.0/tty/ttyACM3");
  fs::create_directories(dev / "1-2:1.2/host6/target6:0:0/6:0:0:0/block/sdc/sdc1");
  writeText(dev / "1-2:1.2/host6/target6:0:0/6:0:0:0/block/sdc/sdc1/partition", "1");
  const fs::path other = root / "sys/devices/pci0000:00/usb1/1-3";  // another vendor's device
  writeText(other / "idVendor", "1209");
  writeText(other / "idProduct", "a345");
  fs::create_directories(root / "sys/bus/usb/devices");
  fs::create_directory_symlink(dev, root / "sys/bus/usb/devices/1-2");
  fs::create_directory_symlink(other, root / "sys/bus/usb/devices/1-3");
  // The drive, mounted at a path with a space; a recording of 2 blocks, 1 h 30 min apart.
  const fs::path mount = root / "media/AX3 drive";
  fs::create_directories(mount);
  std::vector<unsigned char> cwa(1024 + 3 * 512, 0);
  cwa[0] = 'M';
  cwa[1] = 'D';
  const std::string annotation =
      "_sc=A&_icocal=" + encodeIcocalKeyValue(trueCalibration(), "20261216");
  std::copy(annotation.begin(), annotation.end(), cwa.begin() + 64);
  auto block = [&](std::size_t at, std::uint32_t t) {
    cwa[at] = 'A';
    cwa[at + 1] = 'X';
    for (int i = 0; i < 4; ++i) cwa[at + 14 + static_cast<std::size_t>(i)] = (t >> (8 * i)) & 0xff;
  };
  block(1024, packCwaTime(2026, 12, 1, 9, 0, 0));
  block(1024 + 512, packCwaTime(2026, 12, 1, 9, 45, 0));
  block(1024 + 1024, packCwaTime(2026, 12, 1, 10, 30, 0));
  std::ofstream(mount / "CWA-DATA.CWA", std::ios::binary)
      .write(reinterpret_cast<const char*>(cwa.data()), static_cast<std::streamsize>(cwa.size()));
  std::string escaped = mount.string();
  escaped.replace(escaped.find(' '), 1, "\\040");
  writeText(root / "mounts", "proc /proc proc rw 0 0\n/dev/sdc1 " + escaped + " vfat rw 0 0");

  const auto found = axivity::findDevices((root / "sys").string(), (root / "mounts").string());
  ASSERT_EQ(found.size(), 1u);
  const axivity::FoundDevice& d = found[0];
  EXPECT_EQ(d.serial, "CWA40123");
  EXPECT_EQ(d.tty, "/dev/ttyACM3");
  EXPECT_EQ(d.block, "/dev/sdc1");
  EXPECT_EQ(d.mount_point, mount.string());
  EXPECT_EQ(d.data_file, (mount / "CWA-DATA.CWA").string());
  EXPECT_EQ(d.data_size, cwa.size());
  EXPECT_EQ(d.recording_start, "2026-12-01 09:00:00");
  EXPECT_EQ(d.recording_end, "2026-12-01 10:30:00");
  EXPECT_DOUBLE_EQ(d.recording_s, 5400.0);
  EXPECT_TRUE(d.recording_has_icocal_key);

  // Not mounted: the drive is named, no recording guessed.
  writeText(root / "mounts", "proc /proc proc rw 0 0");
  const auto unmounted = axivity::findDevices((root / "sys").string(), (root / "mounts").string());
  ASSERT_EQ(unmounted.size(), 1u);
  EXPECT_EQ(unmounted[0].block, "/dev/sdc1");
  EXPECT_TRUE(unmounted[0].mount_point.empty());
  EXPECT_TRUE(unmounted[0].data_file.empty());
  fs::remove_all(root);
}

TEST(AxivityProtocol, RateCodesAndAnswers) {
  EXPECT_EQ(axivity::rateFrequencyHz(74), 100.0);
  EXPECT_EQ(axivity::rateRangeG(74), 8);
  EXPECT_EQ(axivity::rateRangeG(0xC0 | 10), 2);
  EXPECT_EQ(axivity::rateRangeG(10), 16);
  EXPECT_EQ(axivity::rateFrequencyHz(6), 6.25);
  auto r = axivity::parseRate("RATE=74,100,2000");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->code, 74);
  EXPECT_EQ(r->gyro_range_dps.value_or(0), 2000);
  EXPECT_FALSE(axivity::parseRate("RATE=x,100").ok());
  auto b = axivity::parseBattery("$BATT=718,4160,mV,98,1");
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->millivolts, 4160);
  EXPECT_EQ(b->percent, 98);
  EXPECT_TRUE(b->charged);
  auto t = axivity::parseTemperature("$TEMP=348,236,0.1dC");
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_EQ(t->raw, 348);
  EXPECT_DOUBLE_EQ(t->celsius, 23.6);
  EXPECT_DOUBLE_EQ(axivity::parseTemperature("$TEMP=170,-5,0.1dC")->celsius, -0.5);
  EXPECT_FALSE(axivity::parseTemperature("$TEMP=348,236").ok());
  EXPECT_FALSE(axivity::parseTemperature("$BATT=718,4160,mV,98,1").ok());
  auto id = axivity::parseIdentity("ID=AX6,17,45,40123");
  ASSERT_TRUE(id.ok());
  EXPECT_TRUE(id->ax6());
  EXPECT_FALSE(axivity::parseIdentity("ID=CWA,17").ok());
  std::array<int, 6> v{};
  int n = 0;
  EXPECT_TRUE(axivity::parsePreviewLine("-12,256,3", v, n));
  EXPECT_EQ(n, 3);
  EXPECT_FALSE(axivity::parsePreviewLine("RATE=74,100", v, n));
  EXPECT_FALSE(axivity::parsePreviewLine("1,2", v, n));
  EXPECT_FALSE(axivity::parsePreviewLine("1,2,x", v, n));
}

}  // namespace
}  // namespace icocal
