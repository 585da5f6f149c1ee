// One interface for every recording format icocal reads: CSV/text, Axivity .cwa, ActiGraph
// .gt3x and GENEActiv .bin. A FormatReader decodes its file block by block, in constant memory,
// and counts what it had to skip and why; RecordingReader (recording.hpp) serves any of them
// sample by sample to the commands (`calibrate`, `autocal`, `apply`, `convert`, `inspect`) and
// to the replay source. The format is chosen from the file's first bytes, never its name.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/capture/sample.hpp"
#include "core/model/result.hpp"

namespace icocal {

/// The formats, as `icocal inspect --json` names them.
enum class RecordingFormat { kCsv, kCwa, kGt3x, kGeneActivBin };

/// "csv", "cwa", "gt3x" or "geneactiv-bin".
std::string_view toString(RecordingFormat f);

/// The format of a file from its first bytes (at least 4; up to 64 help): `MD` with a header
/// length of 1020 is .cwa, a ZIP local header `PK\3\4` is .gt3x, `Device Identity` is a
/// GENEActiv .bin; anything else is read as text.
RecordingFormat detectRecordingFormat(std::span<const unsigned char> first_bytes);

/// What a recording says about itself, known when it is opened (fields a format lacks stay
/// empty, NaN or false).
struct RecordingInfo {
  RecordingFormat format = RecordingFormat::kCsv;
  std::string device;         ///< e.g. "AX3", "AX6", "wGT3X-BT", "GENEActiv 1.1"; empty if unknown
  std::string serial;         ///< device id or serial number; empty if unknown
  std::string firmware;       ///< empty if unknown
  double rate_hz = NAN;       ///< nominal sample rate (GENEActiv: 600/7 exactly), NaN if unknown
  double range_g = INFINITY;  ///< full scale (±), INFINITY if unknown
  /// How Sample::axes map to g. The wearable readers decode to g themselves (sensitivity 1,
  /// `axes_in_g`); a CSV file's units come from its header comments or the user's options.
  InputUnits units;
  bool axes_in_g = false;
  /// Times are Unix seconds (UTC) when true; otherwise seconds on the file's own clock.
  bool unix_time = false;
  /// The offset of the device's local wall clock from UTC in seconds (local = UTC + offset),
  /// when the file says; the readers have already applied it to Sample::t.
  std::optional<int> utc_offset_s;
  bool has_temperature = false;
  bool has_gyroscope = false;  ///< the file carries a gyroscope (AX6, gx,gy,gz columns)
  /// How FormatReader::gyro's readings map to °/s (AX6: already °/s, range from its code; CSV:
  /// °/s unless a column name or a `# gyro_*` header says rad/s or counts).
  GyroUnits gyro_units;
  /// Free-form metadata the file carries (the .cwa annotation, gt3x info.txt, ...), as
  /// `key=value` pairs in file order.
  std::vector<std::pair<std::string, std::string>> metadata;
  /// How the file was understood, in one line for a summary, e.g. "Axivity AX3 .cwa, packed
  /// 10-bit, 100 Hz ±8 g" or "header t,x,y,z (comma-separated)".
  std::string description;
};

/// A block, record or page that a reader discarded, and why.
struct DamagedBlock {
  std::uint64_t offset = 0;  ///< byte offset in the file (in log.bin for .gt3x)
  std::uint64_t index = 0;   ///< block / record / page number in the file, 0-based
  std::string reason;        ///< e.g. "checksum fails", "sequence jumps from 12 to 15"
};

/// A stretch with no samples that the timeline says should have some (a damaged block, an
/// idle-sleep period, a sequence jump). The first sample after it carries kSampleSequenceGap.
struct TimeGap {
  double t_start = NAN;  ///< time of the last sample before the gap (Sample::t scale)
  double t_end = NAN;    ///< time of the first sample after it
  std::string reason;    ///< "idle sleep", "damaged block", ...
};

/// What a reader counted while decoding. The lists keep the first kKeptEntries; the counts
/// are complete.
struct ReadCounts {
  static constexpr std::size_t kKeptEntries = 100;
  std::uint64_t samples = 0;          ///< samples delivered
  std::uint64_t damaged_blocks = 0;   ///< blocks discarded
  std::vector<DamagedBlock> damaged;  ///< the first kKeptEntries of them, in file order
  std::uint64_t gaps = 0;             ///< gaps in the timeline
  std::vector<TimeGap> gap_list;      ///< the first kKeptEntries of them
  std::uint64_t bytes_read = 0;       ///< of the file, for a progress bar
  std::uint64_t total_bytes = 0;      ///< file size, 0 when unknown (a pipe)
  bool truncated_tail = false;        ///< the last block/page/line was cut short
  float temperature_min = NAN;        ///< °C over the samples delivered, NaN if none
  float temperature_max = NAN;
};

/// One file format's decoder. Not thread-safe; one reader per thread.
class FormatReader {
 public:
  virtual ~FormatReader() = default;

  /// Replaces `out` with the next samples in time order (a block's worth, at most a few
  /// thousand); returns false, with `out` empty, at the end of the file or on a read error.
  /// Samples are in the units of info().units, with t as info() says.
  virtual bool readBlock(std::vector<Sample>& out) = 0;

  /// The gyroscope of the samples of the last readBlock, one per sample (in info().gyro_units;
  /// a NaN axis: unknown for that row), when the file has one and the reader was asked to keep
  /// it (ReaderOptions::keep_gyroscope); empty otherwise.
  virtual std::span<const std::array<float, 3>> gyro() const { return {}; }

  const RecordingInfo& info() const { return info_; }
  const ReadCounts& counts() const { return counts_; }
  /// Set when reading failed for a reason that is not damage in the file (an I/O error).
  const std::optional<Error>& readError() const { return read_error_; }

 protected:
  void addDamaged(DamagedBlock block);
  void addGap(TimeGap gap);
  void noteTemperature(float celsius);

  RecordingInfo info_;
  ReadCounts counts_;
  std::optional<Error> read_error_;
};

/// The unit of a CSV file's time column.
enum class TimeUnit { kAuto, kSeconds, kMilliseconds, kMicroseconds, kNanoseconds };

/// "s", "ms", "us" or "ns" (kAuto: "auto").
std::string_view toString(TimeUnit u);
/// Parses "s", "ms", "us" (or "µs"), "ns" or "auto"; nullopt otherwise.
std::optional<TimeUnit> parseTimeUnit(std::string_view text);

/// Options shared by the readers; each ignores what does not apply to its format.
struct ReaderOptions {
  /// Fill FormatReader::gyro (AX6, CSV gx,gy,gz). Off, a reader decodes no gyro values at all,
  /// so reading an accelerometer costs what it did.
  bool keep_gyroscope = false;
  /// CSV/text without a time column: t = row / rate_hz. NaN: the file's `# rate_hz:` header
  /// comment if it has one, else t = row index (a command then asks for --rate).
  double rate_hz = NAN;
  /// CSV/text: the unit of the time column. kAuto: from the column name (`t_ms`, `time [us]`),
  /// else from the values (RecordingLayout::time_note says what was assumed).
  TimeUnit time_unit = TimeUnit::kAuto;
};

/// Opens `path` ("-" is standard input, always text) with the reader its first bytes call
/// for. Refuses a missing or unreadable file, an empty one, or a header that is not what its
/// magic bytes promise, with a message naming the file and what to do.
Result<std::unique_ptr<FormatReader>> openFormatReader(const std::string& path,
                                                       const ReaderOptions& options = {});

}  // namespace icocal
