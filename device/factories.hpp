// Constructors of the concrete sources, used by makeSource() (not part of the public API:
// include device/source.hpp and open sources by spec).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "device/profile.hpp"
#include "device/source.hpp"

namespace icocal::detail {

/// The simulated ADXL345 (sim, sim:SEED).
std::unique_ptr<ImuSource> makeSimSource(std::uint64_t seed, const SourceOptions& options);
/// A recording played back (replay:FILE).
std::unique_ptr<ImuSource> makeReplaySource(const std::string& path, const SourceOptions& options);
/// A HID device by hidapi's hidraw backend (hid:VID:PID[:SERIAL]).
std::unique_ptr<ImuSource> makeHidSource(std::uint16_t vid, std::uint16_t pid,
                                         const std::string& serial, const SourceOptions& options);
/// A USB device by libusb (usb:VID:PID).
std::unique_ptr<ImuSource> makeUsbSource(std::uint16_t vid, std::uint16_t pid,
                                         const SourceOptions& options);
/// A serial port by libserialport (serial:PORT[:BAUD]).
std::unique_ptr<ImuSource> makeSerialSource(const std::string& port, int baud,
                                            const SourceOptions& options);
/// An Axivity AX3/AX6 on its CDC serial port (axivity:SERIAL, axivity:/dev/PORT, axivity).
std::unique_ptr<ImuSource> makeAxivitySource(const std::string& spec, const SourceOptions& options);

/// HID, USB and serial devices present now, matched against the profiles (enumerateSources()
/// adds sim first).
void enumerateHid(const ProfileSet& profiles, std::vector<SourceEntry>& out);
void enumerateUsb(const ProfileSet& profiles, std::vector<SourceEntry>& out);
void enumerateSerial(const ProfileSet& profiles, std::vector<SourceEntry>& out);
/// Axivity AX3/AX6 devices (sysfs), each asked for ID, battery, clock and rate code.
void enumerateAxivity(std::vector<SourceEntry>& out);

/// The message for a device node that exists but cannot be opened (EACCES/EPERM).
std::string permissionAdvice(const std::string& what);

}  // namespace icocal::detail
