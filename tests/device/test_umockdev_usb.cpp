// usb: against a programmable usbdevfs emulation (umockdev testbed with an ioctl handler):
// string descriptors, the vendor start/stop control transfers, asynchronous bulk IN packets
// produced live (good, malformed, with a gap), an unplug (URB status -19) in mid-stream and
// the reconnect when the device answers again.
#include <linux/usbdevice_fs.h>
#include <sys/ioctl.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstddef>
#include <cstdio>
#include <deque>
#include <fstream>
#include <iterator>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "device/reference_protocol.hpp"
#include "device/source.hpp"
#include "source_wait.hpp"
#include "umockdev_testbed.hpp"

namespace icocal {
namespace {

using namespace std::chrono_literals;

const std::string kData = ICOCAL_TEST_DATA;
constexpr const char* kNode = "/dev/bus/usb/001/005";
constexpr const char* kSysfs = "/sys/devices/pci0000:00/0000:00:14.0/usb1/1-4";

// The emulated reference μ-IMU, USB bulk variant.
class EmulatedImu {
 public:
  struct Packet {
    std::vector<std::uint8_t> bytes;
    bool unplug = false;  ///< complete the URB with -ENODEV and refuse everything after
  };

  void push(Packet p) {
    std::lock_guard lock(mutex_);
    queue_.push_back(std::move(p));
  }
  void replug() {
    std::lock_guard lock(mutex_);
    unplugged_ = false;
    started_ = false;
  }
  int starts() const {
    std::lock_guard lock(mutex_);
    return starts_;
  }
  int stops() const {
    std::lock_guard lock(mutex_);
    return stops_;
  }
  int lastRate() const {
    std::lock_guard lock(mutex_);
    return rate_;
  }
  /// A device slow to give back cancelled URBs: each completes this long after its discard
  /// (the kernel gives them back at once; the source must wait for them however long).
  void setSlowDiscard(std::chrono::milliseconds delay) {
    std::lock_guard lock(mutex_);
    discard_delay_ = delay;
  }
  /// On an unplug, complete only the URB that saw it, not the others waiting (they stay in
  /// flight until cancelled).
  void setHangOnUnplug(bool hang) {
    std::lock_guard lock(mutex_);
    hang_on_unplug_ = hang;
  }

  static gboolean onIoctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer self) {
    return static_cast<EmulatedImu*>(self)->handle(client);
  }

 private:
  gboolean handle(UMockdevIoctlClient* c) {
    const gulong request = umockdev_ioctl_client_get_request(c);
    UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(c);
    GError* error = nullptr;
    std::lock_guard lock(mutex_);
    if (unplugged_ && request != USBDEVFS_REAPURB && request != USBDEVFS_REAPURBNDELAY &&
        request != USBDEVFS_DISCARDURB) {
      umockdev_ioctl_client_complete(c, -1, ENODEV);
      return TRUE;
    }
    if (request == USBDEVFS_SUBMITURB) {
      UMockdevIoctlData* ud = umockdev_ioctl_data_resolve(arg, 0, sizeof(usbdevfs_urb), &error);
      auto* urb = reinterpret_cast<usbdevfs_urb*>(ud->data);
      UMockdevIoctlData* bd = umockdev_ioctl_data_resolve(
          ud, offsetof(usbdevfs_urb, buffer), static_cast<gsize>(urb->buffer_length), &error);
      std::uint8_t* buf = bd ? reinterpret_cast<std::uint8_t*>(bd->data) : nullptr;
      urb->status = 0;
      urb->actual_length = 0;
      if (urb->type == USBDEVFS_URB_TYPE_CONTROL) {
        control(urb, buf);
        done_.push_back(static_cast<UMockdevIoctlData*>(g_object_ref(ud)));
      } else if (urb->endpoint == 0x81) {
        waiting_.push_back(
            Waiting{static_cast<UMockdevIoctlData*>(g_object_ref(ud)), buf, urb->buffer_length});
      } else {
        urb->status = -EPIPE;
        done_.push_back(static_cast<UMockdevIoctlData*>(g_object_ref(ud)));
      }
      umockdev_ioctl_client_complete(c, 0, 0);
      return TRUE;
    }
    if (request == USBDEVFS_DISCARDURB) {
      // Cancel: every waiting IN URB completes with -ENOENT (libusb: cancelled), at once or
      // after the slow device's delay.
      const auto due = std::chrono::steady_clock::now() + discard_delay_;
      for (Waiting& w : waiting_) {
        reinterpret_cast<usbdevfs_urb*>(w.urb->data)->status = -ENOENT;
        if (discard_delay_.count() > 0) {
          cancelled_.push_back({w.urb, due});
        } else {
          done_.push_back(w.urb);
        }
      }
      waiting_.clear();
      umockdev_ioctl_client_complete(c, 0, 0);
      return TRUE;
    }
    if (request == USBDEVFS_REAPURB || request == USBDEVFS_REAPURBNDELAY) {
      while (!cancelled_.empty() && cancelled_.front().due <= std::chrono::steady_clock::now()) {
        done_.push_back(cancelled_.front().urb);
        cancelled_.pop_front();
      }
      feed();
      if (done_.empty()) {
        umockdev_ioctl_client_complete(c, -1, unplugged_ ? ENODEV : EAGAIN);
        return TRUE;
      }
      UMockdevIoctlData* ud = done_.front();
      done_.pop_front();
      UMockdevIoctlData* slot = umockdev_ioctl_data_resolve(arg, 0, sizeof(void*), &error);
      umockdev_ioctl_data_set_ptr(slot, 0, ud);
      g_object_unref(ud);
      umockdev_ioctl_client_complete(c, 0, 0);
      return TRUE;
    }
    return FALSE;  // umockdev's defaults: claim/release interface, no kernel driver, ...
  }

  // Moves queued packets into waiting IN URBs (one per reap, so the stream is paced).
  void feed() {
    if (waiting_.empty() || queue_.empty() || !started_) return;
    Waiting w = waiting_.front();
    waiting_.pop_front();
    Packet p = std::move(queue_.front());
    queue_.pop_front();
    auto* urb = reinterpret_cast<usbdevfs_urb*>(w.urb->data);
    if (p.unplug) {
      urb->status = -ENODEV;  // -19: the device went away
      unplugged_ = true;
      if (!hang_on_unplug_) {
        for (Waiting& other : waiting_) {
          reinterpret_cast<usbdevfs_urb*>(other.urb->data)->status = -ENODEV;
          done_.push_back(other.urb);
        }
        waiting_.clear();
      }
    } else {
      const int n = std::min<int>(w.length, static_cast<int>(p.bytes.size()));
      std::copy(p.bytes.begin(), p.bytes.begin() + n, w.buffer);
      urb->actual_length = n;
    }
    done_.push_front(w.urb);
  }

  void control(usbdevfs_urb* urb, std::uint8_t* buf) {
    const int request_type = buf[0], request = buf[1];
    const int value = buf[2] | buf[3] << 8, length = buf[6] | buf[7] << 8;
    if (request_type == 0x80 && request == 6 && (value >> 8) == 3) {  // GET_DESCRIPTOR(STRING)
      const char* strings[] = {nullptr, "icocal", "icocal reference mu-IMU (USB)", "USB-0042"};
      std::vector<std::uint8_t> d;
      const int index = value & 0xff;
      if (index == 0) {
        d = {4, 3, 0x09, 0x04};
      } else if (index < 4) {
        d = {0, 3};
        for (const char* p = strings[index]; *p; ++p) {
          d.push_back(static_cast<std::uint8_t>(*p));
          d.push_back(0);
        }
        d[0] = static_cast<std::uint8_t>(d.size());
      } else {
        urb->status = -EPIPE;
        return;
      }
      const int n = std::min<int>(length, static_cast<int>(d.size()));
      std::copy(d.begin(), d.begin() + n, buf + 8);
      urb->actual_length = n;
    } else if (request_type == 0x40 && request == reference::kUsbRequestStart) {
      started_ = true;
      rate_ = value;
      ++starts_;
    } else if (request_type == 0x40 && request == reference::kUsbRequestStop) {
      started_ = false;
      ++stops_;
    } else {
      urb->status = -EPIPE;  // STALL anything else
    }
  }

  struct Waiting {
    UMockdevIoctlData* urb;
    std::uint8_t* buffer;
    int length;
  };
  struct Cancelled {
    UMockdevIoctlData* urb;
    std::chrono::steady_clock::time_point due;
  };
  mutable std::mutex mutex_;
  std::deque<Packet> queue_;
  std::deque<Waiting> waiting_;
  std::deque<UMockdevIoctlData*> done_;
  std::deque<Cancelled> cancelled_;
  std::chrono::milliseconds discard_delay_{0};
  bool hang_on_unplug_ = false;
  bool started_ = false;
  bool unplugged_ = false;
  int starts_ = 0, stops_ = 0, rate_ = 0;
};

std::vector<reference::Frame> frames(int first, int n) {
  std::vector<reference::Frame> f;
  for (int k = 0; k < n; ++k) {
    const int i = first + k;
    f.push_back({static_cast<std::int16_t>(i), static_cast<std::int16_t>(2 * i),
                 static_cast<std::int16_t>(-256)});
  }
  return f;
}

std::vector<std::uint8_t> report(std::uint16_t seq, int first, int n) {
  const auto r = reference::encodeReport(seq, frames(first, n), 2000);
  return {r.begin(), r.end()};
}

// The testbed with the emulated device plugged in (run under umockdev-wrapper, as ctest does).
class UmockdevUsb : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(testing::inMockEnvironment());
    handler_ = static_cast<UMockdevIoctlBase*>(g_object_new(UMOCKDEV_TYPE_IOCTL_BASE, nullptr));
    g_signal_connect(handler_, "handle-ioctl", G_CALLBACK(&EmulatedImu::onIoctl), &imu_);
    plugIn(5);
  }
  void TearDown() override {
    if (handler_) g_object_unref(handler_);
  }
  /// Plugs the device into port 1-4 with this device address (a replugged device gets a new
  /// one, as on a real bus).
  void plugIn(int address) {
    std::ifstream in(kData + "/mu-imu-usb.umockdev");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    char number[4], node[32];
    std::snprintf(number, sizeof number, "%03d", address);
    std::snprintf(node, sizeof node, "/dev/bus/usb/001/%03d", address);
    replaceAll(text, "001/005", std::string("001/") + number);
    replaceAll(text, "DEVNUM=005", std::string("DEVNUM=") + number);
    replaceAll(text, "devnum=5", "devnum=" + std::to_string(address));
    replaceAll(text, "dev=189:4", "dev=189:" + std::to_string(address - 1));
    ASSERT_TRUE(tb_.addFromString(text));
    ASSERT_TRUE(tb_.attachIoctl(node, handler_));
    node_ = node;
  }
  /// The device leaves: udev says so, and its node goes.
  void unplug() {
    tb_.uevent(kSysfs, "remove");
    ASSERT_TRUE(tb_.detachIoctl(node_));
    tb_.remove(kSysfs);
  }
  static void replaceAll(std::string& text, const std::string& from, const std::string& to) {
    for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + 1))
      text.replace(at, from.size(), to);
  }

  testing::Testbed tb_;
  EmulatedImu imu_;
  UMockdevIoctlBase* handler_ = nullptr;
  std::string node_;
};

TEST_F(UmockdevUsb, StreamsBulkReportsSurvivesAnUnplugAndReconnects) {
  EmulatedImu& imu = imu_;

  // Enumeration lists it with its profile.
  bool listed = false;
  for (const SourceEntry& e : enumerateSources()) {
    if (e.spec == "usb:1209:a346") {
      listed = true;
      EXPECT_TRUE(e.matched);
      EXPECT_EQ(e.info.profile, "icocal-mu-imu-usb");
      EXPECT_EQ(e.info.path, kNode);
    }
  }
  EXPECT_TRUE(listed);

  imu.push({report(0, 0, 9)});
  auto bad = report(9, 9, 3);
  bad[4] = 0;  // zero frames: malformed
  imu.push({bad});
  imu.push({report(12, 12, 3)});  // 9..11 lost
  imu.push({{}, true});           // unplug

  auto source = openSource("usb:1209:a346");
  ASSERT_TRUE(source.ok()) << source.error().message;
  ImuSource& dev = **source;
  EXPECT_EQ(dev.info().name, "icocal reference mu-IMU (USB)");
  EXPECT_EQ(dev.info().serial, "USB-0042");
  ASSERT_TRUE(dev.start().ok());
  EXPECT_EQ(imu.starts(), 1);
  EXPECT_EQ(imu.lastRate(), 100);

  auto samples = testing::readAtLeast(dev, 12);
  ASSERT_EQ(samples.size(), 12u);
  for (int k = 0; k < 9; ++k) {
    EXPECT_EQ(samples[k].axes, (std::array<double, 3>{double(k), 2.0 * k, -256.0})) << k;
    EXPECT_FLOAT_EQ(samples[k].temperature, 20.0f);
  }
  EXPECT_EQ(samples[9].axes[0], 12.0);
  EXPECT_TRUE(samples[9].afterGap());
  ASSERT_TRUE(testing::waitFor(dev, ConnectionStatus::Disconnected, 3s))
      << statusName(dev.status());
  EXPECT_NE(dev.statusMessage().find("unplugged"), std::string::npos);
  SourceCounters c = dev.counters();
  EXPECT_EQ(c.malformed, 1u);
  EXPECT_EQ(c.dropped_gap, 3u);
  EXPECT_EQ(c.samples, 12u);

  // The device answers again: reopened, started again, streaming.
  imu.push({report(500, 100, 4)});
  imu.replug();
  ASSERT_TRUE(testing::waitFor(dev, ConnectionStatus::Streaming, 5s)) << dev.statusMessage();
  samples = testing::readAtLeast(dev, 4);
  ASSERT_EQ(samples.size(), 4u);
  EXPECT_EQ(samples[0].axes[0], 100.0);
  EXPECT_TRUE(samples[0].afterGap());  // the outage is a gap (a restarted counter: no loss)
  EXPECT_FALSE(samples[1].afterGap());
  EXPECT_EQ(c.dropped_gap, 3u);
  EXPECT_EQ(imu.starts(), 2);
  EXPECT_EQ(dev.counters().reconnects, 1u);
  dev.stop();
  EXPECT_EQ(imu.stops(), 1);
  source->reset();
}

TEST_F(UmockdevUsb, AHotPlugArrivalReopensTheDeviceWithoutARescan) {
  EmulatedImu& imu = imu_;
  imu.push({report(0, 0, 3)});
  imu.push({{}, true});  // unplug

  // No rescan within the test: only libusb's hot-plug event can bring the device back.
  SourceOptions options;
  options.rescan_interval = std::chrono::minutes(10);
  auto source = openSource("usb:1209:a346", options);
  ASSERT_TRUE(source.ok()) << source.error().message;
  ImuSource& dev = **source;
  ASSERT_TRUE(dev.start().ok());
  ASSERT_EQ(testing::readAtLeast(dev, 3).size(), 3u);
  ASSERT_TRUE(testing::waitFor(dev, ConnectionStatus::Disconnected, 3s))
      << statusName(dev.status());

  // The device leaves, and comes back with a new address (so libusb reports an arrival even
  // when its monitor has not handled the removal yet).
  unplug();
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(dev.status(), ConnectionStatus::Disconnected);
  imu.replug();
  imu.push({report(3, 3, 4)});
  plugIn(6);
  tb_.uevent(kSysfs, "add");

  ASSERT_TRUE(testing::waitFor(dev, ConnectionStatus::Streaming, 5s)) << dev.statusMessage();
  const auto samples = testing::readAtLeast(dev, 4);
  ASSERT_EQ(samples.size(), 4u);
  EXPECT_EQ(samples[0].axes[0], 3.0);
  EXPECT_EQ(imu.starts(), 2);
  EXPECT_EQ(dev.counters().reconnects, 1u);
  dev.stop();
  source->reset();
}

// Transfer lifetime: cancelled transfers that come back late (1.5 s, past the 1 s the source
// used to wait) are waited for before their transfers and buffers are freed or reused, so
// the reconnect streams again and ASan sees no use after free and no leak.
TEST_F(UmockdevUsb, TransfersThatCompleteLateSurviveAReconnect) {
  EmulatedImu& imu = imu_;
  imu.setSlowDiscard(1500ms);
  imu.setHangOnUnplug(true);  // the other three IN transfers stay in flight
  imu.push({report(0, 0, 3)});
  imu.push({{}, true});  // unplug

  auto source = openSource("usb:1209:a346");
  ASSERT_TRUE(source.ok()) << source.error().message;
  ImuSource& dev = **source;
  ASSERT_TRUE(dev.start().ok());
  ASSERT_EQ(testing::readAtLeast(dev, 3).size(), 3u);
  ASSERT_TRUE(testing::waitFor(dev, ConnectionStatus::Disconnected, 5s))
      << statusName(dev.status());

  imu.push({report(3, 3, 4)});
  imu.replug();
  ASSERT_TRUE(testing::waitFor(dev, ConnectionStatus::Streaming, 5s)) << dev.statusMessage();
  const auto samples = testing::readAtLeast(dev, 4);
  ASSERT_EQ(samples.size(), 4u) << "no transfer was submitted after the reconnect";
  EXPECT_EQ(samples[0].axes[0], 3.0);
  EXPECT_EQ(samples[3].axes[0], 6.0);
  EXPECT_EQ(dev.counters().reconnects, 1u);
  dev.stop();
  EXPECT_EQ(imu.stops(), 1);
  source->reset();
}

// A device that never sends anything and gives cancelled transfers back late: destroying the
// source waits for every callback (none may reach a destroyed source), frees every transfer
// (LeakSanitizer checks), and still sends the stop command.
TEST_F(UmockdevUsb, ASourceWhoseTransfersNeverCompleteIsDestroyedCleanly) {
  EmulatedImu& imu = imu_;
  imu.setSlowDiscard(1500ms);
  auto source = openSource("usb:1209:a346");
  ASSERT_TRUE(source.ok()) << source.error().message;
  ASSERT_TRUE((*source)->start().ok());
  std::this_thread::sleep_for(200ms);  // four IN transfers in flight, none ever completes
  EXPECT_EQ((*source)->status(), ConnectionStatus::Streaming);
  EXPECT_EQ((*source)->counters().samples, 0u);
  const auto t0 = std::chrono::steady_clock::now();
  source->reset();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 6s);
  EXPECT_EQ(imu.stops(), 1);
  EXPECT_EQ(imu.starts(), 1);
}

}  // namespace
}  // namespace icocal
