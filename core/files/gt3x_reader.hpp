// ActiGraph .gt3x reader (GT3X+, wGT3X-BT, GT9X Link): a ZIP archive, read through libzip,
// whose `log.bin` is streamed record by record in a fixed 128 KiB buffer (the entry is inflated
// incrementally, never whole), or, in the older NHANES layout, whose `activity.bin` is one
// continuous 12-bit stream. Layout, scales and time rules: docs/recordings.md ("ActiGraph
// .gt3x") and formats.md §2.
//
//   - `info.txt`: `Key: Value` lines split at the first colon, UTF-8 BOM and CRLF accepted,
//     numbers with a decimal comma read as with a point (`Battery Voltage: 4,03`).
//   - records ACTIVITY (0x00, 12-bit two's complement packed big-endian in Y, X, Z order) and
//     ACTIVITY2 (0x1A, little-endian int16 X, Y, Z); a 1-byte payload is a USB-docking marker,
//     not data; PARAMETERS (0x15) give ACCEL_SCALE (ActiGraph's float encoding), SAMPLE_RATE
//     and FEATURE_ENABLE (idle sleep); EVENT (0x03) 08/09 enter/leave idle sleep; METADATA
//     (0x06) with a LocalTimeLog saying UsedUtc marks record times as UTC.
//   - every record's checksum is verified; a record that fails, or bytes that are not a record,
//     are counted as one damaged block (offset in log.bin, reason) and reading resumes at the
//     next 0x1E whose record is plausible and whose checksum passes. A record whose time does
//     not move forward is skipped and counted too (samples stay in time order).
//   - a missing second (idle sleep, a USB connection, a damaged record) is a gap
//     (ReadCounts::gap_list), and the first sample after it carries kSampleSequenceGap. Gaps are
//     never filled with repeated samples (ActiLife carries the last sample forward).
//   - record times are the device's local wall clock: Sample::t is Unix UTC, converted with
//     info.txt's TimeZone (RecordingInfo::utc_offset_s), unless the METADATA says UsedUtc.
//   - axes in g: counts / ACCEL_SCALE (else info.txt's Acceleration Scale, else 341 LSB/g for
//     NEO/CLE serials and 256 LSB/g otherwise); NHANES files are 341 LSB/g.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/files/format_reader.hpp"

namespace icocal {

class Gt3xReader final : public FormatReader {
 public:
  /// log.bin is read through a buffer of this size (it holds the largest record, 65544 bytes).
  static constexpr std::size_t kBufferBytes = std::size_t{128} << 10;

  /// Opens a .gt3x file. Refuses a file that is not a ZIP archive (or whose central directory
  /// is missing because the copy was cut short), one without log.bin or activity.bin, and an
  /// NHANES file without Start Date or Sample Rate, with a message naming the file.
  static Result<std::unique_ptr<Gt3xReader>> open(const std::string& path);
  /// The same from bytes in memory (the fuzz target); `bytes` must outlive the reader.
  static Result<std::unique_ptr<Gt3xReader>> openMemory(std::span<const unsigned char> bytes,
                                                        const std::string& name = "<memory>");

  ~Gt3xReader() override;
  Gt3xReader(const Gt3xReader&) = delete;
  Gt3xReader& operator=(const Gt3xReader&) = delete;

  bool readBlock(std::vector<Sample>& out) override;

  /// LSB per g used to convert counts.
  double accelScale() const { return scale_; }
  /// True for the older layout (activity.bin, no records).
  bool nhanes() const { return nhanes_; }
  /// Idle sleep enabled (PARAMETERS FEATURE_ENABLE bit 2).
  bool idleSleepEnabled() const { return idle_sleep_enabled_; }
  /// USB-docking markers (1-byte ACTIVITY/ACTIVITY2 payloads) seen so far.
  std::uint64_t usbMarkers() const { return usb_markers_; }

 private:
  struct Zip;
  Gt3xReader();
  static Result<std::unique_ptr<Gt3xReader>> start(std::unique_ptr<Gt3xReader> reader,
                                                   const std::string& name);
  Status readInfo(const std::string& name);
  Status prescan(const std::string& name);

  // The byte stream of log.bin / activity.bin.
  bool ensure(std::size_t need);  // true when at least `need` bytes are buffered
  std::uint64_t offsetOf(std::size_t pos) const { return base_offset_ + pos; }

  enum class Step { kData, kOther, kEnd };
  // Reads the next record; decodes a data record into `out` when `decode` (else leaves it for
  // the next call, at pos_). Counts damage, resynchronises.
  Step nextRecord(std::vector<Sample>* out, bool stop_before_data);
  void handleRecord(std::uint8_t type, std::uint32_t ts, const unsigned char* payload,
                    std::size_t n, std::vector<Sample>* out);
  void decodeActivity(std::uint8_t type, std::uint32_t ts, const unsigned char* payload,
                      std::size_t n, std::vector<Sample>& out);
  bool readNhanes(std::vector<Sample>& out);
  bool plausibleHeader(const unsigned char* h) const;

  std::unique_ptr<Zip> zip_;
  bool nhanes_ = false;
  std::vector<unsigned char> buf_;
  std::size_t pos_ = 0, end_ = 0;
  bool eof_ = false;
  std::uint64_t base_offset_ = 0;    // offset in the entry of buf_[0]
  std::uint64_t records_ = 0;        // records seen (good or damaged), for DamagedBlock::index
  std::uint64_t record_offset_ = 0;  // offset of the record being read

  double scale_ = 0.0;  // LSB/g
  double fs_ = 0.0;     // Hz from info.txt or PARAMETERS; 0 if unknown
  int utc_offset_s_ = 0;
  bool used_utc_ = false;
  bool swap_axes_160_ = false;  // MOS firmware 1.6.0: X_true = Y, Y_true = −X
  bool idle_sleep_enabled_ = false;
  std::uint64_t usb_markers_ = 0;

  // Timeline of the data records.
  bool have_prev_ = false;
  std::uint32_t prev_ts_ = 0;
  double last_t_ = 0.0;
  bool asleep_ = false, slept_ = false, usb_since_ = false;
  std::uint64_t damaged_since_ = 0;
  bool resyncing_ = false;
  std::uint32_t last_good_ts_ = 0;
  bool have_good_ts_ = false;

  // NHANES stream.
  double nhanes_start_ = 0.0;
  std::uint64_t nhanes_index_ = 0;
};

}  // namespace icocal
