// Recordings, in any format: RecordingReader serves the samples of a FormatReader
// (format_reader.hpp) one at a time, from a block buffer. CsvReader is the FormatReader of
// CSV and whitespace-separated text, in constant memory. Formats accepted
// (docs/calibration-file.md, "Recordings"):
//   - a header naming the columns, e.g. `t,x,y,z` (extra columns ignored; optional `temp` or
//     `temperature` in °C and `flags`); a header `x,y,z` without a time column gives t = row
//     index / rate (ReaderOptions::rate_hz or the `# rate_hz:` header comment), else the row
//     index (0, 1, 2, … over all data lines, malformed ones included);
//   - no header at all: rows of `t x y z` (imu_tk's data files; extra columns ignored) or of
//     `x y z` (t as without a time column);
// fields separated by commas (spaces around them allowed), semicolons, or spaces/tabs, decided
// once per file from its first row; decimal commas are refused; `#` comment lines and blank lines
// skipped; CRLF line ends and a UTF-8 byte order mark accepted. The time column is in seconds
// unless its name (`t_ms`, `time [us]`, …), ReaderOptions::time_unit or its values say
// otherwise (RecordingLayout::time_note says what was assumed). The `# key: value` comments
// before the first row (icocal's own recordings, device/recorder.hpp) fill RecordingInfo:
// device, serial, units (sensitivity_per_g, zero, range_g) and rate_hz.
// A data row with too few fields, a field that is not a number, or a NaN/Inf in t, x, y or z is
// malformed: counted, the first few kept as {line, reason}, and skipped. A NaN temperature is
// not malformed: it means "unknown", as in Sample.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/capture/sample.hpp"
#include "core/files/format_reader.hpp"
#include "core/model/result.hpp"

namespace icocal {

/// A data row that was skipped, and why.
struct MalformedRow {
  std::size_t line = 0;  ///< 1-based line number in the file
  std::string reason;    ///< e.g. "field 'z' is not a number: \"12a\""
};

/// How the columns of a recording were understood when it was opened.
struct RecordingLayout {
  bool has_header = false;
  char delimiter = ',';                   ///< ',', ';' or ' ' (any run of spaces and tabs)
  int time_column = -1;                   ///< 0-based; -1: t is the row index (/ rate)
  int axis_columns[3] = {-1, -1, -1};     ///< 0-based columns of x, y, z
  int temperature_column = -1;            ///< -1 when absent
  int flags_column = -1;                  ///< SampleFlags as an unsigned integer; -1 when absent
  int gyro_columns[3] = {-1, -1, -1};     ///< 0-based columns of gx, gy, gz; -1 when absent
  std::size_t columns = 0;                ///< fields in the header (or the first data row)
  std::vector<std::string> column_names;  ///< empty without a header
  std::string raw_time_name;              ///< the time column's name as written (units kept)
  /// Seconds per unit of the time column (1, 1e-3, 1e-6, 1e-9).
  double time_scale = 1.0;
  /// Without a time column: the rate that t = row / rate assumes; NaN: t is the row index.
  double row_rate_hz = NAN;
  /// What was assumed about time, e.g. "t in ms (column name)", "t in µs (detected from the
  /// values: median step 10000; --time-unit to override)", "t = row / 100 Hz (--rate)".
  std::string time_note;

  /// A one-line description, e.g. "header t,x,y,z (comma-separated; t in s)".
  std::string describe() const;
};

/// The FormatReader of CSV and text recordings. Memory use is a fixed 1 MiB buffer whatever the
/// file size; a line longer than the buffer is reported as malformed and skipped. Malformed
/// rows are also counted as damaged blocks (index: line − 1) in counts().
class CsvReader final : public FormatReader {
 public:
  /// How many malformed rows are kept with their reason (all are counted).
  static constexpr std::size_t kKeptMalformedRows = 10;
  /// Size of the read buffer and so the longest line accepted.
  static constexpr std::size_t kBufferBytes = std::size_t{1} << 20;
  /// Samples per readBlock.
  static constexpr std::size_t kBlockSamples = 4096;

  /// Opens a recording ("-" is standard input) and reads up to its first data row to learn the
  /// layout. Refuses a missing/unreadable file, an empty one (no data line), a header without
  /// x, y and z columns, or decimal commas, with a message naming the file.
  static Result<std::unique_ptr<CsvReader>> open(const std::string& path,
                                                 const ReaderOptions& options = {});
  ~CsvReader() override;
  CsvReader(const CsvReader&) = delete;
  CsvReader& operator=(const CsvReader&) = delete;

  bool readBlock(std::vector<Sample>& out) override;
  std::span<const std::array<float, 3>> gyro() const override { return gyro_; }

  /// The 1-based line number of each sample of the last readBlock.
  const std::vector<std::size_t>& blockLines() const { return block_lines_; }
  /// Malformed rows skipped so far.
  std::size_t malformedCount() const { return malformed_count_; }
  /// The first kKeptMalformedRows malformed rows, in file order.
  const std::vector<MalformedRow>& malformedRows() const { return malformed_; }
  /// True when the file's last line had no line end (it was still read if it had all its
  /// fields, but a file cut short mid-number cannot be told from a complete one).
  bool lastLineUnterminated() const { return last_line_unterminated_; }
  /// How the columns were understood.
  const RecordingLayout& layout() const { return layout_; }

 private:
  CsvReader() = default;
  bool fill();
  bool nextLine(const char*& first, const char*& last);
  bool parseRow(const char* first, const char* last, Sample& s, std::string& reason);
  void addMalformed(std::string reason);
  void readHeaderComment(const char* first, const char* last);
  void readGyroComment(std::string_view key, std::string_view value);
  Status decideTime(const ReaderOptions& options, const std::string& where);

  std::string path_;
  int fd_ = -1;
  bool owns_fd_ = false;
  std::unique_ptr<char[]> buffer_;  ///< kBufferBytes, allocated once, not zeroed
  std::size_t begin_ = 0;           ///< first unconsumed byte in buffer_
  std::size_t end_ = 0;             ///< one past the last valid byte in buffer_
  bool eof_ = false;
  RecordingLayout layout_;
  std::vector<signed char> column_roles_;  ///< role of each column up to the last one used
  std::size_t line_number_ = 0;
  std::size_t data_rows_ = 0;  ///< data lines seen (well-formed or not): the row index
  std::size_t malformed_count_ = 0;
  std::vector<MalformedRow> malformed_;
  std::vector<std::size_t> block_lines_;
  std::uint64_t bytes_consumed_ = 0;
  std::uint64_t line_offset_ = 0;  ///< byte offset of the line last returned by nextLine
  bool last_line_unterminated_ = false;
  bool line_overlong_ = false;
  double row_dt_ = 1.0;  ///< t step per row without a time column
  double previous_t_ = NAN;
  bool keep_gyro_ = false;                  ///< gx, gy, gz parsed into gyro_
  std::vector<std::array<float, 3>> gyro_;  ///< of the last readBlock's samples
};

/// Reads a recording of any format sample by sample: the facade over a FormatReader that every
/// command and the replay source use.
class RecordingReader {
 public:
  /// How many malformed rows are kept with their reason (all are counted).
  static constexpr std::size_t kKeptMalformedRows = CsvReader::kKeptMalformedRows;
  /// Size of the CSV read buffer and so the longest line accepted.
  static constexpr std::size_t kBufferBytes = CsvReader::kBufferBytes;

  /// Opens a recording of any format (openFormatReader: by its first bytes; "-" is standard
  /// input, read as text). Refuses it with a message naming the file and what to do.
  static Result<RecordingReader> open(const std::string& path, const ReaderOptions& options = {});
  /// Serves the samples of an open reader.
  RecordingReader(std::unique_ptr<FormatReader> reader, std::string path);

  RecordingReader(RecordingReader&&) noexcept = default;
  RecordingReader& operator=(RecordingReader&&) noexcept = default;
  RecordingReader(const RecordingReader&) = delete;
  RecordingReader& operator=(const RecordingReader&) = delete;
  ~RecordingReader();

  /// Reads the next sample into s (a CSV file's malformed rows and a wearable file's damaged
  /// blocks are skipped and counted). Returns false at the end of the file or on a read error
  /// (then readError() says what).
  bool next(Sample& s) {
    if (pos_ < block_.size()) {
      s = block_[pos_++];
      ++samples_;
      return true;
    }
    return refill(s);
  }

  /// Hands over the samples next() would return next, a block at a time (the rest of the
  /// current block, or the next one); false at the end. For CSV, csv()->blockLines() ends with
  /// their line numbers. next() and nextBlock() may be mixed.
  bool nextBlock(std::vector<Sample>& out);

  /// The gyroscope reading of the sample next() returned last (in info().gyro_units), or
  /// nullptr when the file has none or it was opened without ReaderOptions::keep_gyroscope.
  const std::array<float, 3>* gyro() const {
    const auto g = reader_->gyro();
    return pos_ > 0 && pos_ <= g.size() ? &g[pos_ - 1] : nullptr;
  }
  /// The gyroscope readings of the samples nextBlock() handed over last, one per sample, or
  /// empty (as gyro()).
  std::span<const std::array<float, 3>> blockGyro() const;

  /// What the file says about itself (format, device, rate, units, ...).
  const RecordingInfo& info() const { return reader_->info(); }
  /// What the reader counted so far (it reads a block ahead of next()).
  const ReadCounts& counts() const { return reader_->counts(); }
  /// The format reader itself (e.g. for its gyro()).
  const FormatReader& formatReader() const { return *reader_; }
  /// The CSV reader when the file is CSV/text, else nullptr.
  const CsvReader* csv() const { return csv_; }

  /// CSV: line number of the sample last returned by next() (1-based); other formats: its
  /// 1-based sample number.
  std::size_t line() const;
  /// Samples returned so far.
  std::size_t samplesRead() const { return samples_; }
  /// Rows (CSV) or blocks (other formats) skipped so far.
  std::size_t malformedCount() const;
  /// CSV: the first kKeptMalformedRows malformed rows, in file order; empty for other formats
  /// (see counts().damaged).
  const std::vector<MalformedRow>& malformedRows() const;
  /// Bytes of the file consumed so far (for a progress bar).
  std::uint64_t bytesRead() const { return counts().bytes_read; }
  /// Size of the file in bytes, or 0 when unknown (a pipe or standard input).
  std::uint64_t totalBytes() const { return counts().total_bytes; }
  /// True when the file's last line (CSV) or block ended without its end.
  bool lastLineUnterminated() const;
  /// Set when reading failed (an I/O error, not a malformed row).
  const std::optional<Error>& readError() const { return reader_->readError(); }
  /// CSV: how the columns were understood; other formats: an empty layout.
  const RecordingLayout& layout() const;
  /// How the file was understood, in one line (RecordingInfo::description).
  const std::string& describe() const { return info().description; }
  /// The path given to open().
  const std::string& path() const { return path_; }

 private:
  bool refill(Sample& s);

  std::unique_ptr<FormatReader> reader_;
  const CsvReader* csv_ = nullptr;
  std::string path_;
  std::vector<Sample> block_;
  std::size_t pos_ = 0;
  std::size_t samples_ = 0;
  std::size_t last_line_ = 0;  ///< line() of the last sample before a refill
  std::size_t block_gyro_from_ = 0;  ///< first sample of the reader's block nextBlock handed over
};

}  // namespace icocal
