// The part the HID and USB sources share: a device found by VID/PID (and serial), read by a
// device profile's report layout, started and stopped by the profile's commands, and reopened
// after an unplug. Each transport provides opening, closing and sending one command; the
// profile, the parser, the clock, the commands and the reconnect live here, once.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <stop_token>
#include <string>
#include <vector>

#include "device/profile.hpp"
#include "device/report_parser.hpp"
#include "device/source.hpp"

namespace icocal::detail {

/// "1209:a345".
std::string hexIds(std::uint16_t vid, std::uint16_t pid);

class ProfiledSource : public ImuSource {
 public:
  /// Resolves the profile, opens the device, fills info() and builds the report parser.
  Status open() final;

 protected:
  using Clock = std::chrono::steady_clock;

  /// kind: how messages name the device ("HID device", "USB device").
  ProfiledSource(Transport transport, std::uint16_t vid, std::uint16_t pid, std::string serial,
                 std::string kind, const SourceOptions& options);

  // What each transport provides.
  /// Opens the device with info_.vid, info_.pid and want_serial_ (any serial when empty); at
  /// the first open (status Closed) it fills info_.path, info_.serial and info_.name.
  virtual Status openDevice() = 0;
  /// Closes the device (reader thread, or after it joined). Idempotent.
  virtual void closeDevice() = 0;
  virtual bool deviceOpen() const = 0;
  /// Sends one command of the profile (kinds of other transports: Ok, nothing sent). The
  /// error is the transport's own detail (e.g. libusb's error name).
  virtual Status sendCommand(const DeviceCommand& command) = 0;
  /// Waits before the next attempt to reopen an unplugged device; false when stop was
  /// requested. Default: SourceOptions::rescan_interval.
  virtual bool waitBeforeReopen(const std::stop_token& stop) { return waitForRescan(stop); }
  /// Called once the profile is known and the device opened by open() (USB: hot-plug).
  virtual void afterOpen() {}

  /// Reopens the device if stop() had to close it, anchors the clock, sends the start commands.
  Status beginStreaming() override;
  /// Sends the stop commands if the device is open.
  void endStreaming() override;

  /// Parses one report received now and publishes its frames (reader thread).
  void deliver(std::span<const std::uint8_t> report);
  /// The device went away: closes it and says so; reconnect() reopens it (reader thread).
  void disconnected(const std::string& why);
  /// Waits, reopens the same device (same serial), sends the start commands and re-anchors
  /// the parser to the host clock, its first sample flagged as after a gap (reader thread).
  void reconnect(const std::stop_token& stop);
  /// Host time (s) since streaming began: the clock every sample's t is on.
  double hostTime() const { return std::chrono::duration<double>(Clock::now() - started_).count(); }

  DeviceProfile profile_;
  std::optional<ReportParser> parser_;
  std::string want_serial_;  ///< the serial to reopen (the first device's, once opened)

 private:
  Status sendCommands(const std::vector<DeviceCommand>& commands, const char* what);

  std::string kind_;
  std::vector<Sample> frames_;
  Clock::time_point started_ = Clock::now();
};

}  // namespace icocal::detail
