// The icocal reference μ-IMU protocol (docs/device-protocol.md) from the device's side:
// building input reports. Used by tests, benchmarks, fuzz seeds and device emulators.
#pragma once

#include <array>
#include <cstdint>
#include <span>

namespace icocal::reference {

inline constexpr std::uint16_t kVendorId = 0x1209;
inline constexpr std::uint16_t kHidProductId = 0xa345;
inline constexpr std::uint16_t kUsbProductId = 0xa346;
inline constexpr std::uint8_t kInputReportId = 0x01;
inline constexpr std::uint8_t kOutputReportId = 0x02;
inline constexpr int kReportBytes = 64;
inline constexpr int kMaxFrames = 9;
inline constexpr std::int16_t kNoTemperature = -32768;
inline constexpr std::uint8_t kUsbRequestStart = 0x01;
inline constexpr std::uint8_t kUsbRequestStop = 0x02;

/// One accelerometer frame in counts.
struct Frame {
  std::int16_t x = 0, y = 0, z = 0;
};

/// A 64-byte input report: id, status, sequence (index of the first frame), frame count,
/// temperature (0.01 °C, kNoTemperature when none), frames.
inline std::array<std::uint8_t, kReportBytes> encodeReport(std::uint16_t sequence,
                                                           std::span<const Frame> frames,
                                                           std::int16_t temperature_centi_c,
                                                           std::uint8_t status = 0x01) {
  std::array<std::uint8_t, kReportBytes> r{};
  auto put16 = [&](int at, std::uint16_t v) {
    r[static_cast<std::size_t>(at)] = static_cast<std::uint8_t>(v & 0xff);
    r[static_cast<std::size_t>(at + 1)] = static_cast<std::uint8_t>(v >> 8);
  };
  r[0] = kInputReportId;
  r[1] = status;
  put16(2, sequence);
  const std::size_t n = frames.size() < kMaxFrames ? frames.size() : kMaxFrames;
  r[4] = static_cast<std::uint8_t>(n);
  put16(6, static_cast<std::uint16_t>(temperature_centi_c));
  for (std::size_t k = 0; k < n; ++k) {
    const int at = 8 + 6 * static_cast<int>(k);
    put16(at, static_cast<std::uint16_t>(frames[k].x));
    put16(at + 2, static_cast<std::uint16_t>(frames[k].y));
    put16(at + 4, static_cast<std::uint16_t>(frames[k].z));
  }
  return r;
}

}  // namespace icocal::reference
