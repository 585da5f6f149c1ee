// The Axivity AX3/AX6 `.cwa` layout (shared/docs/formats.md §1): constants and the small
// conversions that the reader (cwa_reader.hpp) and the writer (cwa_writer.hpp) share.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace icocal::cwa {

inline constexpr std::size_t kHeaderBytes = 1024;  ///< "MD" header, packetLength 1020 + 4
inline constexpr std::size_t kBlockBytes = 512;    ///< "AX" data block, packetLength 508 + 4
inline constexpr std::size_t kBlockHeaderBytes = 30;
inline constexpr std::size_t kBlockDataBytes = 480;
inline constexpr std::uint16_t kHeaderPacketLength = 1020;
inline constexpr std::uint16_t kBlockPacketLength = 508;

/// Hardware types of header byte 4.
inline constexpr std::uint8_t kHardwareAx3 = 0x17;  ///< 0x00 and 0xFF also mean AX3
inline constexpr std::uint8_t kHardwareAx6 = 0x64;

/// numAxesBPS of a block: high nibble axes, low nibble packing (0 packed 10-bit, 2 int16).
inline constexpr std::uint8_t kAx3Packed = 0x30;
inline constexpr std::uint8_t kAccelInt16 = 0x32;
inline constexpr std::uint8_t kGyroAccelInt16 = 0x62;
inline constexpr std::uint8_t kGyroAccelMagInt16 = 0x92;

/// Samples a block of this numAxesBPS holds, and bytes per sample; 0 for an unknown layout.
inline constexpr int blockCapacity(std::uint8_t num_axes_bps) {
  switch (num_axes_bps) {
    case kAx3Packed:
      return 120;
    case kAccelInt16:
      return 80;
    case kGyroAccelInt16:
      return 40;
    case kGyroAccelMagInt16:
      return 26;
    default:
      return 0;
  }
}
inline constexpr int bytesPerSample(std::uint8_t num_axes_bps) {
  return num_axes_bps == kAx3Packed ? 4 : 2 * (num_axes_bps >> 4);
}

/// Sample rate of a rate code (header byte 36, block byte 24): 3200 / 2^(15 − bits 3..0) Hz.
inline double rateFromCode(std::uint8_t code) {
  return 3200.0 / double(1u << (15 - (code & 0x0F)));
}
/// Full scale of a rate code: ±(16 >> bits 7..6) g.
inline double rangeFromCode(std::uint8_t code) {
  return double(16 >> (code >> 6));
}
/// The rate code of a nominal rate (6.25 … 3200 Hz, a power-of-two step) and range (2, 4, 8,
/// 16 g); nullopt for anything else.
std::optional<std::uint8_t> rateCode(double rate_hz, double range_g);

/// Temperature of a block in °C from its raw 10-bit value: raw × 75/256 − 50 (MCP9700 read by a
/// 10-bit ADC with a 3 V reference; formats.md §1.8, as GGIRread). The other formulas in use
/// are below, for comparison only.
inline float temperatureCelsius(std::uint16_t raw) {
  return float(double(raw & 0x3FF) * 75.0 / 256.0 - 50.0);
}
inline double temperatureOmcalibrate(int raw) {
  return raw * 0.15 - 20.5;
}  ///< actipy
inline double temperatureSkdh(int raw) {
  return (raw - 171) / 3.142;
}
inline double temperatureCwaConvertSql(int raw) {
  return raw * 19.0 / 64.0 - 50.0;
}
/// The raw value of a temperature (the writer's inverse of temperatureCelsius), clamped.
std::uint16_t temperatureRaw(double celsius);

/// A packed RTC time (`YYYYYYMM MMDDDDDh hhhhmmmm mmssssss`, year − 2000) as Unix seconds,
/// the device wall clock read as UTC; nullopt when a field is out of range (month 0 or 13,
/// day 0 or past the month's end, hour 24, ...).
std::optional<std::int64_t> unpackTime(std::uint32_t packed);
/// Unix seconds (read as the device wall clock) packed; nullopt outside 2000–2063.
std::optional<std::uint32_t> packTime(std::int64_t unix_seconds);

/// Days since 1970-01-01 of a civil date (proleptic Gregorian), and back.
std::int64_t daysFromCivil(int year, int month, int day);
void civilFromDays(std::int64_t days, int& year, int& month, int& day);

/// Decodes a URL-encoded annotation `key=value&key=value` ('+' is a space, %XX a byte) into
/// pairs in file order; a field without '=' has an empty value. Trailing 0x20, 0x00 and 0xFF
/// bytes of the fixed-size field are trimmed first.
std::vector<std::pair<std::string, std::string>> decodeAnnotation(std::string_view field);
/// The inverse: pairs URL-encoded (unreserved characters kept, space as '+', others %XX).
std::string encodeAnnotation(const std::vector<std::pair<std::string, std::string>>& pairs);

inline std::uint16_t readU16(const unsigned char* p) {
  return std::uint16_t(p[0] | (p[1] << 8));
}
inline std::uint32_t readU32(const unsigned char* p) {
  return std::uint32_t(p[0]) | (std::uint32_t(p[1]) << 8) | (std::uint32_t(p[2]) << 16) |
         (std::uint32_t(p[3]) << 24);
}
inline void writeU16(unsigned char* p, std::uint16_t v) {
  p[0] = std::uint8_t(v);
  p[1] = std::uint8_t(v >> 8);
}
inline void writeU32(unsigned char* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = std::uint8_t(v >> (8 * i));
}

/// The sum of the 256 little-endian words of a block, mod 2^16; 0 for a valid block.
inline std::uint16_t blockWordSum(const unsigned char* block) {
  std::uint32_t sum = 0;
  for (std::size_t i = 0; i < kBlockBytes; i += 2) sum += readU16(block + i);
  return std::uint16_t(sum);
}

}  // namespace icocal::cwa
