// Writes valid Axivity AX3/AX6 `.cwa` files (shared/docs/formats.md §1) from samples: the
// 1024-byte "MD" header, then 512-byte "AX" blocks with their sequence numbers, fractional
// timestamps and checksums. Used by the .cwa benchmark, the reader's tests (which damage its
// files on purpose), the free-living simulator and the device emulator.
//
// Timing: each block's anchor is its last sample, stored as the firmware stores it (the
// whole-second RTC time, the 15-bit fraction in deviceFractional, and timestampOffset =
// k − ⌊frac16·f/65536⌋), so a reader that interpolates between anchors (formats.md §1.6)
// reproduces the samples' times to 1/65536 s.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/capture/sample.hpp"
#include "core/model/result.hpp"

namespace icocal {

/// What the writer writes.
struct CwaWriterOptions {
  enum class Device { kAx3, kAx6 };
  enum class Packing {
    kPacked10,  ///< AX3 only: 10-bit axes with a shared 2-bit exponent, 1/256 g (120 / block)
    kInt16,     ///< int16 axes (AX3: 256 LSB/g; AX6: 2048 LSB/g at ±16 g … 16384 at ±2 g)
  };
  Device device = Device::kAx3;
  Packing packing = Packing::kPacked10;
  bool gyroscope = false;     ///< AX6 only: gyro + accel per sample (40 / block)
  double rate_hz = 100.0;     ///< nominal rate: 6.25, 12.5, … 3200 Hz (the rate code)
  double range_g = 8.0;       ///< 2, 4, 8 or 16
  int gyro_range_dps = 2000;  ///< 125, 250, 500, 1000 or 2000
  std::uint32_t device_id = 10000;
  std::uint32_t session_id = 1;
  std::uint8_t firmware = 45;
  bool fractional_time = true;  ///< store the sub-second fraction (as all current firmware)
  /// The header's annotation, URL-encoded into its 448 bytes (longer is refused).
  std::vector<std::pair<std::string, std::string>> annotation;
};

/// A .cwa file being written. Samples go in with t in Unix seconds (written as the device's
/// wall clock, i.e. read back as UTC), axes in g (rounded to the file's resolution and clamped
/// to what it can hold), temperature in °C (one per block: its first sample's), gyro in °/s.
class CwaWriter {
 public:
  /// Creates (truncates) `path` and writes the header. Refuses options the format cannot
  /// express (packed AX6, gyroscope on AX3, a rate or range without a code, ...).
  static Result<std::unique_ptr<CwaWriter>> create(const std::string& path,
                                                   const CwaWriterOptions& options);
  ~CwaWriter();
  CwaWriter(const CwaWriter&) = delete;
  CwaWriter& operator=(const CwaWriter&) = delete;

  /// Appends a sample; writes a block each time one is full. Refuses a time outside
  /// 2000–2063 or earlier than the block's previous sample, or a non-finite value.
  Status add(const Sample& s, const std::array<float, 3>& gyro_dps = {0.f, 0.f, 0.f});
  /// Writes the last, partly full block, flushes and closes the file.
  Status close();

  std::uint64_t blocksWritten() const { return blocks_written_; }
  std::uint64_t samplesWritten() const { return samples_written_; }
  /// Samples per full block for these options (120, 80 or 40).
  int blockCapacity() const { return capacity_; }

 private:
  CwaWriter() = default;
  Status writeBlock();
  Status flushBuffer();

  CwaWriterOptions opt_;
  std::string path_;
  std::FILE* file_ = nullptr;
  std::uint8_t rate_code_ = 0;
  std::uint8_t num_axes_bps_ = 0;
  int capacity_ = 0;
  int accel_scale_code_ = 0;  ///< A: int16 units of 1/2^(8+A) g
  int gyro_code_ = 0;         ///< G: range 8000/2^G dps
  std::vector<Sample> pending_;
  std::vector<std::array<float, 3>> pending_gyro_;
  std::vector<unsigned char> buffer_;  ///< blocks waiting for one fwrite
  std::uint64_t blocks_written_ = 0;
  std::uint64_t samples_written_ = 0;
  bool failed_ = false;
};

}  // namespace icocal
