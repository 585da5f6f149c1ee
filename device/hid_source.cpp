// The `hid:VID:PID[:SERIAL]` source: hidapi (hidraw backend). Input reports are parsed by the
// device profile; start/stop are HID output or feature reports. An unplug (read error, or the
// device no longer enumerated after a silence) sets Disconnected; the same device (VID, PID,
// serial) is reopened when it is enumerated again.
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <mutex>
#include <thread>

#include <hidapi/hidapi.h>

#include "device/factories.hpp"
#include "device/profiled_source.hpp"

namespace icocal::detail {
namespace {

bool initHid() {
  static std::once_flag once;
  static bool ok = false;
  std::call_once(once, [] { ok = hid_init() == 0; });
  return ok;
}

std::string utf8(const wchar_t* w) {
  std::string out;
  if (!w) return out;
  for (; *w; ++w) {
    const auto c = static_cast<std::uint32_t>(*w);
    if (c < 0x80) {
      out += static_cast<char>(c);
    } else if (c < 0x800) {
      out += static_cast<char>(0xc0 | (c >> 6));
      out += static_cast<char>(0x80 | (c & 0x3f));
    } else if (c < 0x10000) {
      out += static_cast<char>(0xe0 | (c >> 12));
      out += static_cast<char>(0x80 | ((c >> 6) & 0x3f));
      out += static_cast<char>(0x80 | (c & 0x3f));
    } else {
      out += static_cast<char>(0xf0 | (c >> 18));
      out += static_cast<char>(0x80 | ((c >> 12) & 0x3f));
      out += static_cast<char>(0x80 | ((c >> 6) & 0x3f));
      out += static_cast<char>(0x80 | (c & 0x3f));
    }
  }
  return out;
}

// A device currently enumerated with these ids (and serial, if given).
struct FoundHid {
  std::string path, serial, product, manufacturer;
};

std::optional<FoundHid> findHid(std::uint16_t vid, std::uint16_t pid, const std::string& serial) {
  hid_device_info* list = hid_enumerate(vid, pid);
  std::optional<FoundHid> found;
  for (hid_device_info* d = list; d && !found; d = d->next) {
    const std::string sn = utf8(d->serial_number);
    if (!serial.empty() && sn != serial) continue;
    found =
        FoundHid{d->path ? d->path : "", sn, utf8(d->product_string), utf8(d->manufacturer_string)};
  }
  hid_free_enumeration(list);
  return found;
}

class HidSource final : public ProfiledSource {
 public:
  HidSource(std::uint16_t vid, std::uint16_t pid, std::string serial, const SourceOptions& options)
      : ProfiledSource(Transport::Hid, vid, pid, std::move(serial), "HID device", options) {}
  ~HidSource() override {
    stop();
    closeDevice();
  }

 protected:
  void readerLoop(std::stop_token stop) override {
    // Exactly one report per read: hidraw returns whole reports (report id first), and a
    // byte-stream emulation (umockdev scripts) stays aligned.
    std::vector<std::uint8_t> report(static_cast<std::size_t>(profile_.report.length));
    auto last_data = Clock::now();
    while (!stop.stop_requested()) {
      if (!device_) {
        reconnect(stop);
        last_data = Clock::now();
        continue;
      }
      const int n = hid_read_timeout(device_, report.data(), report.size(), 50);
      if (n < 0) {
        disconnected("read failed (" + utf8(hid_error(device_)) + ")");
        continue;
      }
      if (n == 0) {
        // Silence: an unplugged hidraw node may just stop; check it is still there.
        if (Clock::now() - last_data > std::chrono::milliseconds(300)) {
          last_data = Clock::now();
          auto present = findHid(info_.vid, info_.pid, info_.serial);
          if (!present || present->path != current_path_) disconnected("device no longer present");
        }
        continue;
      }
      last_data = Clock::now();
      deliver(std::span(report.data(), static_cast<std::size_t>(n)));
    }
  }

  Status openDevice() override {
    if (!initHid()) return Error{"cannot initialise hidapi (hid_init failed)"};
    auto found = findHid(info_.vid, info_.pid, want_serial_);
    if (!found) {
      return Error{"no HID device " + hexIds(info_.vid, info_.pid) +
                   (want_serial_.empty() ? "" : " with serial " + want_serial_) +
                   " is connected: plug it in (`icocal devices` lists what is connected)"};
    }
    hid_device* device = hid_open_path(found->path.c_str());
    if (!device) {
      if (::access(found->path.c_str(), R_OK | W_OK) != 0 && (errno == EACCES || errno == EPERM)) {
        return Error{permissionAdvice("HID device " + found->path)};
      }
      return Error{"cannot open HID device " + found->path + ": " + utf8(hid_error(nullptr))};
    }
    device_ = device;
    current_path_ = found->path;
    if (status() == ConnectionStatus::Closed) {  // info() is fixed once the source is open
      info_.path = found->path;
      info_.serial = found->serial;
      if (!found->product.empty()) info_.name = found->product;
    }
    return Ok{};
  }

  void closeDevice() override {
    if (device_) hid_close(device_);
    device_ = nullptr;
  }

  bool deviceOpen() const override { return device_ != nullptr; }

  Status sendCommand(const DeviceCommand& c) override {
    int sent = 0;
    if (c.kind == DeviceCommand::Kind::HidOutput) {
      sent = hid_write(device_, c.bytes.data(), c.bytes.size());
    } else if (c.kind == DeviceCommand::Kind::HidFeature) {
      sent = hid_send_feature_report(device_, c.bytes.data(), c.bytes.size());
    }
    if (sent < 0) return Error{utf8(hid_error(device_))};
    return Ok{};
  }

 private:
  hid_device* device_ = nullptr;
  std::string current_path_;  // hidraw node now open (a replug may give a new one)
};

}  // namespace

std::unique_ptr<ImuSource> makeHidSource(std::uint16_t vid, std::uint16_t pid,
                                         const std::string& serial, const SourceOptions& options) {
  return std::make_unique<HidSource>(vid, pid, serial, options);
}

void enumerateHid(const ProfileSet& profiles, std::vector<SourceEntry>& out) {
  if (!initHid()) return;
  hid_device_info* list = hid_enumerate(0, 0);
  for (hid_device_info* d = list; d; d = d->next) {
    const DeviceProfile* profile = profiles.find(Transport::Hid, d->vendor_id, d->product_id);
    if (!profile) continue;  // only devices icocal can read
    SourceEntry e;
    e.info.transport = Transport::Hid;
    e.info.vid = d->vendor_id;
    e.info.pid = d->product_id;
    e.info.serial = utf8(d->serial_number);
    e.info.path = d->path ? d->path : "";
    e.info.name = d->product_string ? utf8(d->product_string) : profile->description;
    e.info.profile = profile->name;
    e.info.rate_hz = profile->rate_hz;
    e.info.units = profile->units;
    e.info.input = profile->inputUnits();
    e.spec = "hid:" + hexIds(d->vendor_id, d->product_id) +
             (e.info.serial.empty() ? "" : ":" + e.info.serial);
    e.matched = true;
    e.note = "profile " + profile->name;
    if (!e.info.path.empty() && ::access(e.info.path.c_str(), R_OK | W_OK) != 0 &&
        errno == EACCES) {
      e.note = "no permission: install assets/udev/70-icocal.rules (docs/devices.md)";
    }
    out.push_back(std::move(e));
  }
  hid_free_enumeration(list);
}

}  // namespace icocal::detail
