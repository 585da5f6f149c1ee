// The `usb:VID:PID` source: libusb with asynchronous bulk or interrupt IN transfers completed
// on the reader thread, which is the event thread (libusb_handle_events_timeout_completed).
// Start/stop are vendor control transfers (or bulk OUT) from the profile. A transfer ending
// with LIBUSB_TRANSFER_NO_DEVICE (URB status -ENODEV) is an unplug: Disconnected, then the
// same device (VID, PID, serial) is reopened when it is back (hot-plug callbacks where libusb
// has them, and a scan every SourceOptions::rescan_interval).
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <thread>

#include <libusb-1.0/libusb.h>

#include "device/factories.hpp"
#include "device/profiled_source.hpp"

namespace icocal::detail {
namespace {

constexpr int kTransfers = 4;

std::string usbNode(libusb_device* d) {
  char node[64];
  std::snprintf(node, sizeof node, "/dev/bus/usb/%03u/%03u", libusb_get_bus_number(d),
                libusb_get_device_address(d));
  return node;
}

std::string stringDescriptor(libusb_device_handle* h, std::uint8_t index) {
  if (index == 0) return {};
  unsigned char text[128];
  const int n = libusb_get_string_descriptor_ascii(h, index, text, sizeof text);
  return n > 0 ? std::string(reinterpret_cast<char*>(text), static_cast<std::size_t>(n)) : "";
}

class UsbSource final : public ProfiledSource {
 public:
  UsbSource(std::uint16_t vid, std::uint16_t pid, const SourceOptions& options)
      : ProfiledSource(Transport::Usb, vid, pid, "", "USB device", options) {}
  ~UsbSource() override {
    stop();  // the reader drains its transfers before it returns: none is left in flight
    closeDevice();
    freeTransfers();
    if (hotplug_) libusb_hotplug_deregister_callback(ctx_, hotplug_handle_);
    if (ctx_) libusb_exit(ctx_);
  }

 protected:
  void readerLoop(std::stop_token stop) override {
    while (!stop.stop_requested()) {
      if (!handle_) {
        reconnect(stop);
        continue;
      }
      if (in_flight_ == 0 && !lost_device_) submitTransfers();
      timeval tv{0, 50000};
      libusb_handle_events_timeout_completed(ctx_, &tv, nullptr);
      if (lost_device_) {
        drainTransfers();
        disconnected("no device");
      }
    }
    drainTransfers();
  }

  Status openDevice() override {
    if (!ctx_ && libusb_init(&ctx_) != 0) {
      ctx_ = nullptr;
      return Error{"cannot initialise libusb"};
    }
    libusb_device** list = nullptr;
    const ssize_t n = libusb_get_device_list(ctx_, &list);
    if (n < 0) return Error{"cannot list USB devices"};
    Status result = Error{"no USB device " + hexIds(info_.vid, info_.pid) +
                          " is connected: plug it in (`icocal devices` lists what is connected)"};
    for (ssize_t i = 0; i < n; ++i) {
      libusb_device_descriptor dd{};
      if (libusb_get_device_descriptor(list[i], &dd) != 0) continue;
      if (dd.idVendor != info_.vid || dd.idProduct != info_.pid) continue;
      libusb_device_handle* h = nullptr;
      const int r = libusb_open(list[i], &h);
      if (r == LIBUSB_ERROR_ACCESS) {
        result = Error{permissionAdvice("USB device " + usbNode(list[i]))};
        continue;
      }
      if (r != 0) {
        result = Error{"cannot open USB device " + usbNode(list[i]) + ": " + libusb_error_name(r)};
        continue;
      }
      const std::string serial = stringDescriptor(h, dd.iSerialNumber);
      if (!want_serial_.empty() && serial != want_serial_) {  // reconnect: the same device
        libusb_close(h);
        continue;
      }
      if (libusb_kernel_driver_active(h, profile_.interface_number) == 1) {
        libusb_detach_kernel_driver(h, profile_.interface_number);
      }
      const int claimed = libusb_claim_interface(h, profile_.interface_number);
      if (claimed != 0) {
        libusb_close(h);
        result = Error{claimed == LIBUSB_ERROR_BUSY
                           ? "USB device " + usbNode(list[i]) +
                                 " is in use by another program: close it and retry"
                           : "cannot claim interface " + std::to_string(profile_.interface_number) +
                                 " of " + usbNode(list[i]) + ": " + libusb_error_name(claimed)};
        continue;
      }
      handle_ = h;
      if (status() == ConnectionStatus::Closed) {  // info() is fixed once the source is open
        info_.path = usbNode(list[i]);
        info_.serial = serial;
        const std::string product = stringDescriptor(h, dd.iProduct);
        if (!product.empty()) info_.name = product;
      }
      retry_arrival_until_ = {};
      result = Ok{};
      break;
    }
    libusb_free_device_list(list, 1);
    return result;
  }

  void closeDevice() override {
    if (!handle_) return;
    libusb_release_interface(handle_, profile_.interface_number);
    libusb_close(handle_);
    handle_ = nullptr;
    lost_device_ = false;
  }

  bool deviceOpen() const override { return handle_ != nullptr; }

  Status sendCommand(const DeviceCommand& c) override {
    int r = 0;
    std::vector<unsigned char> data(c.bytes.begin(), c.bytes.end());
    if (c.kind == DeviceCommand::Kind::UsbControl) {
      r = libusb_control_transfer(handle_, c.request_type, c.request, c.value, c.index,
                                  data.empty() ? nullptr : data.data(),
                                  static_cast<std::uint16_t>(data.size()), 1000);
    } else if (c.kind == DeviceCommand::Kind::UsbBulkOut) {
      int sent = 0;
      r = libusb_bulk_transfer(handle_, c.endpoint, data.data(), static_cast<int>(data.size()),
                               &sent, 1000);
    }
    if (r < 0) return Error{libusb_error_name(r)};
    return Ok{};
  }

  void afterOpen() override {
    if (libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG) && !hotplug_) {
      hotplug_ = libusb_hotplug_register_callback(ctx_, LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED,
                                                  LIBUSB_HOTPLUG_NO_FLAGS, info_.vid, info_.pid,
                                                  LIBUSB_HOTPLUG_MATCH_ANY, &UsbSource::onHotplug,
                                                  this, &hotplug_handle_) == LIBUSB_SUCCESS;
    }
  }

  bool waitBeforeReopen(const std::stop_token& stop) override {
    // Let hot-plug callbacks run while waiting: an arrival ends the wait at once. A device
    // that has just arrived may not answer yet (still initialising, or udev not done with
    // its permissions): it is tried again every 100 ms for two seconds, then at the rescan
    // interval.
    const auto now = Clock::now();
    const auto until = now + (now < retry_arrival_until_ ? std::chrono::milliseconds(100)
                                                         : options_.rescan_interval);
    while (!arrived_ && Clock::now() < until && !stop.stop_requested()) {
      timeval tv{0, 50000};
      libusb_handle_events_timeout_completed(ctx_, &tv, nullptr);
    }
    if (arrived_.exchange(false)) retry_arrival_until_ = Clock::now() + std::chrono::seconds(2);
    return !stop.stop_requested();
  }

 private:
  // One asynchronous IN transfer and the buffer it reads into. The buffer is allocated once
  // (the profile's report length) and lives as long as the transfer: neither is freed or
  // reallocated while libusb may still call back for it.
  struct Slot {
    libusb_transfer* transfer = nullptr;
    std::vector<unsigned char> buffer;
    bool in_flight = false;
  };

  static int LIBUSB_CALL onHotplug(libusb_context*, libusb_device*, libusb_hotplug_event,
                                   void* self) {
    static_cast<UsbSource*>(self)->arrived_ = true;
    return 0;  // stay registered
  }

  static void LIBUSB_CALL onTransfer(libusb_transfer* t) {
    static_cast<UsbSource*>(t->user_data)->completed(t);
  }

  // Runs on the reader thread, inside libusb_handle_events.
  void completed(libusb_transfer* t) {
    switch (t->status) {
      case LIBUSB_TRANSFER_COMPLETED:
        deliver(std::span(t->buffer, static_cast<std::size_t>(t->actual_length)));
        consecutive_errors_ = 0;
        break;
      case LIBUSB_TRANSFER_TIMED_OUT:
        break;
      case LIBUSB_TRANSFER_NO_DEVICE:
        lost_device_ = true;
        break;
      case LIBUSB_TRANSFER_CANCELLED:
        break;
      default:  // ERROR, STALL, OVERFLOW: a bad packet; many in a row: the device is gone
        countMalformed();
        if (++consecutive_errors_ > 20) lost_device_ = true;
        break;
    }
    if (t->status != LIBUSB_TRANSFER_CANCELLED && !lost_device_ && !stopping_) {
      if (libusb_submit_transfer(t) == 0) return;
      lost_device_ = true;
    }
    for (Slot& slot : slots_) {
      if (slot.transfer == t && slot.in_flight) {
        slot.in_flight = false;
        --in_flight_;
      }
    }
  }

  void submitTransfers() {
    const int length = profile_.report.length;
    for (Slot& slot : slots_) {
      if (slot.in_flight) continue;
      if (!slot.transfer) slot.transfer = libusb_alloc_transfer(0);
      if (!slot.transfer) return;
      slot.buffer.resize(static_cast<std::size_t>(length));  // not in flight: safe to resize
      libusb_transfer* t = slot.transfer;
      if (profile_.interrupt) {
        libusb_fill_interrupt_transfer(t, handle_, profile_.in_endpoint, slot.buffer.data(), length,
                                       &UsbSource::onTransfer, this, 0);
      } else {
        libusb_fill_bulk_transfer(t, handle_, profile_.in_endpoint, slot.buffer.data(), length,
                                  &UsbSource::onTransfer, this, 0);
      }
      const int r = libusb_submit_transfer(t);
      if (r == 0) {
        slot.in_flight = true;
        ++in_flight_;
      } else if (r == LIBUSB_ERROR_NO_DEVICE) {
        lost_device_ = true;
        return;
      }
    }
  }

  // Cancels every transfer in flight and waits for each one's callback: only then may its
  // transfer and buffer go, and `this` with them. The kernel completes a cancelled URB at
  // once; a device (or an emulation) that has not after kDrainLimit is cut off by closing
  // the handle, after which libusb never calls back for those transfers (libusb_close takes
  // them off its in-flight list), so they are safe to free too.
  void drainTransfers() {
    constexpr auto kDrainLimit = std::chrono::seconds(5);
    stopping_ = true;
    for (Slot& slot : slots_) {
      if (slot.in_flight) libusb_cancel_transfer(slot.transfer);
    }
    const auto deadline = Clock::now() + kDrainLimit;
    while (in_flight_ > 0 && Clock::now() < deadline) {
      timeval tv{0, 20000};
      libusb_handle_events_timeout_completed(ctx_, &tv, nullptr);
    }
    if (in_flight_ > 0) {
      closeDevice();  // no callback can come for them any more
      for (Slot& slot : slots_) slot.in_flight = false;
      in_flight_ = 0;
    }
    freeTransfers();
    stopping_ = false;
  }

  // Frees every transfer and buffer; none is in flight (drainTransfers, or never submitted).
  void freeTransfers() {
    for (Slot& slot : slots_) {
      if (slot.in_flight) continue;  // (never: drained first)
      if (slot.transfer) libusb_free_transfer(slot.transfer);
      slot.transfer = nullptr;
      slot.buffer = {};
    }
  }

  libusb_context* ctx_ = nullptr;
  libusb_device_handle* handle_ = nullptr;
  std::array<Slot, kTransfers> slots_;
  int in_flight_ = 0;           // reader thread only
  bool lost_device_ = false;    // reader thread only
  bool stopping_ = false;       // reader thread only
  int consecutive_errors_ = 0;  // reader thread only
  std::atomic<bool> arrived_{false};
  Clock::time_point retry_arrival_until_{};  // reader thread only
  bool hotplug_ = false;
  libusb_hotplug_callback_handle hotplug_handle_{};
};

}  // namespace

std::unique_ptr<ImuSource> makeUsbSource(std::uint16_t vid, std::uint16_t pid,
                                         const SourceOptions& options) {
  return std::make_unique<UsbSource>(vid, pid, options);
}

void enumerateUsb(const ProfileSet& profiles, std::vector<SourceEntry>& out) {
  libusb_context* ctx = nullptr;
  if (libusb_init(&ctx) != 0) return;
  libusb_device** list = nullptr;
  const ssize_t n = libusb_get_device_list(ctx, &list);
  for (ssize_t i = 0; i < n; ++i) {
    libusb_device_descriptor dd{};
    if (libusb_get_device_descriptor(list[i], &dd) != 0) continue;
    const DeviceProfile* profile = profiles.find(Transport::Usb, dd.idVendor, dd.idProduct);
    if (!profile) continue;
    SourceEntry e;
    e.spec = "usb:" + hexIds(dd.idVendor, dd.idProduct);
    e.info.transport = Transport::Usb;
    e.info.vid = dd.idVendor;
    e.info.pid = dd.idProduct;
    e.info.path = usbNode(list[i]);
    e.info.name = profile->description;
    e.info.profile = profile->name;
    e.info.rate_hz = profile->rate_hz;
    e.info.units = profile->units;
    e.info.input = profile->inputUnits();
    e.matched = true;
    e.note = "profile " + profile->name;
    if (::access(e.info.path.c_str(), R_OK | W_OK) != 0 && errno == EACCES) {
      e.note = "no permission: install assets/udev/70-icocal.rules (docs/devices.md)";
    }
    out.push_back(std::move(e));
  }
  if (n >= 0) libusb_free_device_list(list, 1);
  libusb_exit(ctx);
}

}  // namespace icocal::detail
