// Streaming reader of accelerometer recordings (CSV or whitespace-separated text), in constant
// memory. Formats accepted (docs/calibration-file.md, "Recordings"):
//   - a header naming the columns, e.g. `t,x,y,z` (extra columns ignored; optional `temp` or
//     `temperature` in °C and `flags`); a header `x,y,z` without a time column gives t = row
//     index (0, 1, 2, … over all data lines, malformed ones included);
//   - no header at all: rows of `t x y z` (imu_tk's data files; extra columns ignored) or of
//     `x y z` (t = row index);
// fields separated by commas (spaces around them allowed) or by spaces/tabs; `#` comment lines
// and blank lines skipped; CRLF line ends and a UTF-8 byte order mark accepted.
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
  char delimiter = ',';                   ///< ',' or ' ' (any run of spaces and tabs)
  int time_column = -1;                   ///< 0-based; -1: t is the row index
  int axis_columns[3] = {-1, -1, -1};     ///< 0-based columns of x, y, z
  int temperature_column = -1;            ///< -1 when absent
  int flags_column = -1;                  ///< SampleFlags as an unsigned integer; -1 when absent
  std::size_t columns = 0;                ///< fields in the header (or the first data row)
  std::vector<std::string> column_names;  ///< empty without a header

  /// A one-line description, e.g. "header t,x,y,z (comma-separated)".
  std::string describe() const;
};

/// Reads a recording sample by sample. Memory use is a fixed 1 MiB buffer whatever the file size;
/// a line longer than the buffer is reported as malformed and skipped.
class RecordingReader {
 public:
  /// How many malformed rows are kept with their reason (all are counted).
  static constexpr std::size_t kKeptMalformedRows = 10;
  /// Size of the read buffer and so the longest line accepted.
  static constexpr std::size_t kBufferBytes = std::size_t{1} << 20;

  /// Opens a recording ("-" is standard input) and reads up to its first data row to learn the
  /// layout. Refuses a missing/unreadable file, an empty one (no data line), or a header without
  /// x, y and z columns, with a message naming the file.
  static Result<RecordingReader> open(const std::string& path);

  RecordingReader(RecordingReader&& other) noexcept;
  RecordingReader& operator=(RecordingReader&& other) noexcept;
  RecordingReader(const RecordingReader&) = delete;
  RecordingReader& operator=(const RecordingReader&) = delete;
  ~RecordingReader();

  /// Reads the next well-formed sample into s, skipping (and counting) malformed rows. Returns
  /// false at the end of the file or on a read error (then readError() says what).
  bool next(Sample& s);

  /// Line number of the row last returned by next() (1-based).
  std::size_t line() const { return line_number_; }
  /// Well-formed samples returned so far.
  std::size_t samplesRead() const { return samples_; }
  /// Malformed rows skipped so far.
  std::size_t malformedCount() const { return malformed_count_; }
  /// The first kKeptMalformedRows malformed rows, in file order.
  const std::vector<MalformedRow>& malformedRows() const { return malformed_; }
  /// Bytes of the file consumed so far (for a progress bar).
  std::uint64_t bytesRead() const { return bytes_consumed_; }
  /// Size of the file in bytes, or 0 when unknown (a pipe or standard input).
  std::uint64_t totalBytes() const { return total_bytes_; }
  /// True when the file's last line had no line end (it was still read if it had all its
  /// fields, but a file cut short mid-number cannot be told from a complete one).
  bool lastLineUnterminated() const { return last_line_unterminated_; }
  /// Set when reading failed (an I/O error, not a malformed row).
  const std::optional<Error>& readError() const { return read_error_; }
  /// How the columns were understood.
  const RecordingLayout& layout() const { return layout_; }
  /// The path given to open().
  const std::string& path() const { return path_; }

 private:
  RecordingReader() = default;
  bool fill();
  bool nextLine(const char*& first, const char*& last);
  bool parseRow(const char* first, const char* last, Sample& s, std::string& reason);
  void addMalformed(std::string reason);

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
  std::size_t samples_ = 0;
  std::size_t malformed_count_ = 0;
  std::vector<MalformedRow> malformed_;
  std::uint64_t bytes_consumed_ = 0;
  std::uint64_t total_bytes_ = 0;
  bool last_line_unterminated_ = false;
  bool line_overlong_ = false;
  std::optional<Error> read_error_;
};

}  // namespace icocal
