// hid: over hidraw emulated by umockdev: enumeration, streaming with the start command, a
// malformed report, a sequence gap, an unplug in mid-stream and the reconnect.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

#include "device/reference_protocol.hpp"
#include "device/source.hpp"
#include "source_wait.hpp"
#include "umockdev_testbed.hpp"

namespace icocal {
namespace {

using namespace std::chrono_literals;
using testing::Script;
using testing::Testbed;

const std::string kData = ICOCAL_TEST_DATA;
const std::string kHidraw =
    "/sys/devices/pci0000:00/0000:00:14.0/usb1/1-3/1-3:1.0/0003:1209:A345.0001/hidraw/hidraw0";
const std::string kUsbDevice = "/sys/devices/pci0000:00/0000:00:14.0/usb1/1-3";
const std::vector<std::uint8_t> kStart = {2, 1, 0x64, 0, 0, 0, 0, 0};
const std::vector<std::uint8_t> kStop = {2, 0, 0, 0, 0, 0, 0, 0};

std::vector<reference::Frame> frames(int first, int n) {
  std::vector<reference::Frame> f;
  for (int k = 0; k < n; ++k) {
    const int i = first + k;
    f.push_back({static_cast<std::int16_t>(i), static_cast<std::int16_t>(-i),
                 static_cast<std::int16_t>(256 + i)});
  }
  return f;
}

std::string tempFile(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("icocal_umockdev_" + name)).string();
}

// Plugs the device in. A replug gets a new hidraw node (as on real hardware, and umockdev
// keeps a removed node's name taken): the USB and HID parents stay, hidrawN is added.
void plugIn(Testbed& tb, const Script& script, const std::string& name, int hidraw = 0) {
  const std::string node = "/dev/hidraw" + std::to_string(hidraw);
  std::string ioctl = kData + "/hidraw0.ioctl";
  if (hidraw == 0) {
    ASSERT_TRUE(tb.addFromFile(kData + "/mu-imu-hid.umockdev"));
  } else {
    const std::string n = std::to_string(hidraw);
    ASSERT_TRUE(tb.addFromString("P: " + kHidraw.substr(4, kHidraw.size() - 5) + n + "\nN: hidraw" +
                                 n + "\nE: DEVNAME=" + node + "\nE: SUBSYSTEM=hidraw\nA: dev=240:" +
                                 n + "\nL: device=../../../0003:1209:A345.0001\n"));
    ioctl = tempFile(name + ".ioctl");
    std::ofstream(ioctl) << "@DEV " << node << "\nHIDIOCGRDESCSIZE 0 1F000000\n";
  }
  ASSERT_TRUE(tb.loadIoctl(node, ioctl));
  const std::string path = tempFile(name);
  script.save(path);
  ASSERT_TRUE(tb.loadScript(node, path));
}

TEST(UmockdevHid, EnumeratesStreamsCountsLossesAndReconnects) {
  Testbed tb;
  if (!testing::inMockEnvironment()) return;
  Script first;
  first.write(kStart);
  first.read(10, reference::encodeReport(0, frames(0, 3), 2150));
  first.read(10, reference::encodeReport(3, frames(3, 3), 2150));
  auto bad = reference::encodeReport(6, frames(6, 3), 2150);
  bad[0] = 0x07;  // unknown report id: malformed
  first.read(10, bad);
  first.read(10, reference::encodeReport(9, frames(9, 2), reference::kNoTemperature));  // 6..8 lost
  plugIn(tb, first, "first.script");

  // Enumeration: the device, matched to its profile, plus the simulator.
  const auto entries = enumerateSources();
  const SourceEntry* hid = nullptr;
  for (const SourceEntry& e : entries) {
    if (e.info.transport == Transport::Hid) hid = &e;
  }
  ASSERT_NE(hid, nullptr);
  EXPECT_EQ(entries.front().spec, "sim");
  EXPECT_EQ(hid->spec, "hid:1209:a345:REF-0001");
  EXPECT_TRUE(hid->matched);
  EXPECT_EQ(hid->info.profile, "icocal-mu-imu-hid");
  EXPECT_EQ(hid->info.path, "/dev/hidraw0");

  auto source = openSource(hid->spec);
  ASSERT_TRUE(source.ok()) << source.error().message;
  ImuSource& dev = **source;
  EXPECT_EQ(dev.info().name, "icocal reference mu-IMU");
  EXPECT_EQ(dev.info().serial, "REF-0001");
  EXPECT_EQ(dev.info().input.sensitivity, 256.0);
  const auto started = std::chrono::steady_clock::now();
  auto since_start = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  };
  ASSERT_TRUE(dev.start().ok());

  auto samples = testing::readAtLeast(dev, 8);
  ASSERT_EQ(samples.size(), 8u);
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(samples[k].axes, (std::array<double, 3>{double(k), double(-k), 256.0 + k})) << k;
    EXPECT_FLOAT_EQ(samples[k].temperature, 21.5f);
  }
  EXPECT_EQ(samples[6].axes[0], 9.0);
  EXPECT_TRUE(samples[6].afterGap());
  EXPECT_FALSE(samples[6].hasTemperature());
  EXPECT_NEAR(samples[6].t - samples[5].t, 4.0 / 100.0, 1e-9);  // 3 frames lost in between
  SourceCounters c = dev.counters();
  EXPECT_EQ(c.samples, 8u);
  EXPECT_EQ(c.malformed, 1u);
  EXPECT_EQ(c.dropped_gap, 3u);

  // Unplug in mid-stream: disconnected, the session keeps what it has.
  tb.remove(kHidraw);
  ASSERT_TRUE(testing::waitFor(dev, ConnectionStatus::Disconnected, 3s))
      << statusName(dev.status());
  EXPECT_NE(dev.statusMessage().find("unplugged"), std::string::npos);

  // It comes back: the same device is reopened, started again, and streams.
  Script second;
  second.write(kStart);
  second.read(10, reference::encodeReport(100, frames(100, 2), 2200));
  second.read(10, reference::encodeReport(102, frames(102, 2), 2200));
  second.write(kStop);
  const double replugged = since_start();
  plugIn(tb, second, "second.script", 1);
  ASSERT_TRUE(testing::waitFor(dev, ConnectionStatus::Streaming, 5s)) << dev.statusMessage();
  samples = testing::readAtLeast(dev, 4);
  const double received = since_start();
  ASSERT_EQ(samples.size(), 4u);
  EXPECT_EQ(samples[0].axes[0], 100.0);
  EXPECT_EQ(samples[3].axes[0], 103.0);
  // The first sample after the outage flags the gap and is on the host clock (when it came),
  // not 10 ms after the last sample before the unplug as if there had been no outage.
  EXPECT_TRUE(samples[0].afterGap());
  EXPECT_FALSE(samples[1].afterGap());
  EXPECT_GT(samples[0].t, replugged - 0.05) << "the old frame index gave ~0.12 s";
  EXPECT_LT(samples[0].t, received + 0.05);
  EXPECT_NEAR(samples[3].t - samples[0].t, 3.0 / 100.0, 1e-9);  // the device's rate again
  EXPECT_EQ(dev.counters().reconnects, 1u);
  EXPECT_EQ(dev.counters().dropped_gap, 3u);  // a restarted counter is not a counted loss
  dev.stop();
  EXPECT_EQ(dev.status(), ConnectionStatus::Open);
}

TEST(UmockdevHid, AbsentDeviceAndMissingProfileAreClearErrors) {
  Testbed tb;  // empty: nothing plugged in
  if (!testing::inMockEnvironment()) return;
  auto absent = openSource("hid:1209:a345");
  ASSERT_FALSE(absent.ok());
  EXPECT_NE(absent.error().message.find("no HID device 1209:a345"), std::string::npos)
      << absent.error().message;
  auto unknown = openSource("hid:1209:0001");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message.find("no device profile for hid device 1209:0001"),
            std::string::npos);
}

}  // namespace
}  // namespace icocal
