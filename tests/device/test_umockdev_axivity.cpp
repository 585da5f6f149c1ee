// An AX3 as the kernel presents it, under umockdev (run by umockdev-wrapper): USB device
// 04d8:0057 with serial CWA40123, its CDC-ACM interface with the tty child ttyACM0 (an
// umockdev pty, answered by the emulated AX3 of axivity_emulator.hpp), and its mass-storage
// interface with the block device sdc and its partition sdc1. The partition is "mounted" by a
// mount table written to disk ($ICOCAL_MOUNT_TABLE) at a real directory holding a real
// CWA-DATA.CWA. So detection (sysfs walk, tty, block device, mount table, the recording's
// header), `axivity:SERIAL` (the port found by serial number in sysfs), `icocal devices` and
// `send` run as they do on a clinic's machine.
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "ax3_umockdev.hpp"
#include "axivity_emulator.hpp"
#include "core/files/axivity_key.hpp"
#include "core/files/cwa_writer.hpp"
#include "device/axivity.hpp"
#include "device/source.hpp"
#include "source_wait.hpp"
#include "umockdev_testbed.hpp"

namespace icocal {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

Calibration keyCalibration() {
  Calibration c;
  c.S << 1.012, 0.002, -0.003, 0.002, 0.991, 0.001, -0.003, 0.001, 1.004;
  c.O = Vec3(0.021, -0.012, 0.033);
  return c;
}

class UmockdevAxivity : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!testing::inMockEnvironment()) GTEST_SKIP();
    ASSERT_TRUE(bed_.addFromString(testing::ax3Description()));
    const int master = umockdev_testbed_get_dev_fd(bed_.get(), "/dev/ttyACM0");
    ASSERT_GE(master, 0) << "umockdev gave no pty for /dev/ttyACM0";
    testing::AxivityEmulatorOptions o;
    o.adopt_master_fd = master;
    o.adopt_port = "/dev/ttyACM0";
    o.metadata = "_sc=Clinic%20A&_se=left%20wrist";
    o.fixed_counts = std::array<int, 6>{3, -5, 256, 0, 0, 0};
    device_ = std::make_unique<testing::AxivityEmulator>(o);

    // The drive: a real directory with a real recording (one minute at 100 Hz from
    // 2026-12-01 09:00:00 UTC) whose header carries an _icocal key, mounted per the table.
    dir_ = fs::temp_directory_path() / ("icocal-umockdev-ax3-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    mount_ = dir_ / "media/AX3 40123";
    fs::create_directories(mount_);
    CwaWriterOptions w;
    w.annotation = {{"_sc", "Clinic A"},
                    {"_icocal", encodeIcocalKeyValue(keyCalibration(), "20261130")}};
    auto writer = CwaWriter::create((mount_ / "CWA-DATA.CWA").string(), w);
    ASSERT_TRUE(writer.ok()) << writer.error().message;
    for (int i = 0; i < 6000; ++i) {
      Sample s;
      s.t = 1796115600.0 + i / 100.0;  // 2026-12-01 09:00:00 UTC
      s.axes = {0.0, 0.0, 1.0};
      s.temperature = 24.0;
      ASSERT_TRUE((*writer)->add(s).ok());
    }
    ASSERT_TRUE((*writer)->close().ok());
    mounts_ = (dir_ / "mounts").string();
    testing::writeAx3MountTable(mounts_, mount_);
    ::setenv("ICOCAL_MOUNT_TABLE", mounts_.c_str(), 1);
  }
  void TearDown() override {
    ::unsetenv("ICOCAL_MOUNT_TABLE");
    device_.reset();
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  testing::Testbed bed_;
  std::unique_ptr<testing::AxivityEmulator> device_;
  fs::path dir_, mount_;
  std::string mounts_;
};

TEST_F(UmockdevAxivity, SysfsShowsTheDeviceItsPortItsDriveAndTheRecordingOnIt) {
  const auto found = axivity::findDevices();  // /sys and the mount table, as in the app
  ASSERT_EQ(found.size(), 1u);
  const axivity::FoundDevice& d = found[0];
  EXPECT_EQ(d.serial, "CWA40123");
  EXPECT_EQ(d.tty, "/dev/ttyACM0");
  EXPECT_EQ(d.block, "/dev/sdc1");
  EXPECT_EQ(d.mount_point, mount_.string());
  EXPECT_EQ(d.data_file, (mount_ / "CWA-DATA.CWA").string());
  EXPECT_EQ(d.data_size, fs::file_size(mount_ / "CWA-DATA.CWA"));
  EXPECT_EQ(d.recording_start.substr(0, 16), "2026-12-01 09:00");
  EXPECT_NEAR(d.recording_s, 60.0, 2.0);
  EXPECT_TRUE(d.recording_has_icocal_key);

  // The list of sources (what `icocal devices` and the app show): asked ID, battery, clock
  // and rate through the port found in sysfs; the port itself is not listed again.
  const auto entries = enumerateSources();
  const SourceEntry* ax3 = nullptr;
  for (const SourceEntry& e : entries) {
    if (e.spec == "axivity:CWA40123") ax3 = &e;
    EXPECT_FALSE(e.spec == "serial:/dev/ttyACM0") << "the CDC port is listed twice";
  }
  ASSERT_NE(ax3, nullptr);
  EXPECT_EQ(ax3->info.path, "/dev/ttyACM0");
  const std::string& note = ax3->note;
  EXPECT_NE(note.find("ID CWA,17,45,40123"), std::string::npos) << note;
  EXPECT_NE(note.find("battery 98 % (4160 mV)"), std::string::npos) << note;
  EXPECT_NE(note.find("clock 2026-12-16,05:00:00"), std::string::npos) << note;
  EXPECT_NE(note.find("rate code 138 (100 Hz, ±4 g)"), std::string::npos) << note;
  EXPECT_NE(note.find("CWA-DATA.CWA"), std::string::npos) << note;
  EXPECT_NE(note.find("from 2026-12-01 09:00"), std::string::npos) << note;
  EXPECT_NE(note.find("carries an _icocal calibration"), std::string::npos) << note;
  EXPECT_EQ(device_->rateCode(), 138);  // listing sets nothing
  EXPECT_FALSE(device_->received("RATE 74"));

  // Unmounted: the drive is named, no recording guessed.
  std::ofstream(mounts_) << "proc /proc proc rw 0 0\n";
  const auto unmounted = axivity::findDevices();
  ASSERT_EQ(unmounted.size(), 1u);
  EXPECT_EQ(unmounted[0].block, "/dev/sdc1");
  EXPECT_TRUE(unmounted[0].data_file.empty());
}

TEST_F(UmockdevAxivity, TheSerialNumberOpensThePortFoundInSysfsAndStreams) {
  for (const std::string spec : {"axivity:CWA40123", "axivity:cwa40123", "axivity"}) {
    auto source = openSource(spec);
    ASSERT_TRUE(source.ok()) << spec << ": " << source.error().message;
    ImuSource& ax3 = **source;
    EXPECT_EQ(ax3.info().serial, "CWA40123");
    ASSERT_TRUE(ax3.start().ok());
    const auto samples = testing::readAtLeast(ax3, 10);
    ASSERT_GE(samples.size(), 10u) << spec;
    EXPECT_EQ(samples.back().axes[2], 256.0);
    ax3.stop();
    EXPECT_EQ(device_->rateCode(), 138) << spec;
  }
  EXPECT_TRUE(device_->received("RATE 74"));
  EXPECT_FALSE(device_->received("COMMIT"));
  EXPECT_FALSE(device_->received("FORMAT"));
  auto other = openSource("axivity:CWA99999");
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.error().message.find("found CWA40123"), std::string::npos)
      << other.error().message;
}

TEST_F(UmockdevAxivity, SendByItsSerialNumberKeepsTheOtherKeys) {
  const Calibration c = keyCalibration();
  auto sent = axivity::sendCalibration("CWA40123", c, "20261216");
  ASSERT_TRUE(sent.ok()) << sent.error().message;
  EXPECT_EQ(sent->port, "/dev/ttyACM0");
  EXPECT_EQ(device_->metadata().substr(0, 32), "_sc=Clinic%20A&_se=left%20wrist&");
  auto key = findIcocalKey(parseUrlMetadata(device_->metadata()));
  ASSERT_TRUE(key.ok()) << key.error().message;
  EXPECT_EQ(key->date, "20261216");
}

TEST_F(UmockdevAxivity, UnpluggedTheSerialNumberIsNotFound) {
  bed_.remove(std::string("/sys") + testing::kAx3UsbPath);
  EXPECT_TRUE(axivity::findDevices().empty());
  auto gone = openSource("axivity:CWA40123");
  ASSERT_FALSE(gone.ok());
  EXPECT_NE(gone.error().message.find("no Axivity AX3/AX6 is connected"), std::string::npos)
      << gone.error().message;
}

#ifdef ICOCAL_CLI_FOR_TESTS
// `icocal devices` in another process: the umockdev preload and $UMOCKDEV_DIR are inherited,
// the emulated AX3 in this process answers on the pty.
TEST_F(UmockdevAxivity, IcocalDevicesListsItWithItsRecording) {
  const std::string log = (dir_ / "devices.log").string();
  const std::string command = std::string(ICOCAL_CLI_FOR_TESTS) + " devices > " + log + " 2>&1";
  const int status = std::system(command.c_str());
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  ASSERT_EQ(WEXITSTATUS(status), 0) << text;
  EXPECT_NE(text.find("axivity:CWA40123"), std::string::npos) << text;
  EXPECT_NE(text.find("Axivity AX3 CWA40123"), std::string::npos) << text;
  EXPECT_NE(text.find("battery 98 %"), std::string::npos) << text;
  EXPECT_NE(text.find("rate code 138"), std::string::npos) << text;
  EXPECT_NE(text.find(mount_.string() + "/CWA-DATA.CWA"), std::string::npos) << text;
}
#endif

}  // namespace
}  // namespace icocal
