// GENEActiv .bin reader: a text header (found by its section titles, not line numbers), then
// pages of 300 samples, each with its own time, temperature and frequency, read line by line
// in a fixed 64 KiB buffer. Layout and the choices made: docs/recordings.md ("GENEActiv .bin")
// and formats.md §3.
//
//   - samples: 12 hex digits = 48 bits, x, y, z as 12-bit two's complement (>= 2048 is
//     negative), then light and button (not kept); g = (count * 100 - offset) / gain per axis,
//     with the header's Calibration Data.
//   - rate: the page's Measurement Frequency, read as 600/k Hz when that rounds to what is
//     written (85.7 -> 600/7 exactly, pages 3.5 s apart), otherwise as written.
//   - timing policy, page-anchored: sample i of a page is at its Page Time + i/f. The Page Time
//     is the device's own clock at each page; anchoring to it keeps any error within one page
//     and shows real jumps. When a page starts more than one sample period after the previous
//     page predicts (300/f later), that is a gap (addGap, kSampleSequenceGap on its first
//     sample). A page whose time would run back into the previous page keeps the continuous
//     time instead (times stay in order; counted by clockStepsBack()).
//   - times are local wall clock: Sample::t is Unix UTC through the header's `Time Zone`
//     (RecordingInfo::utc_offset_s); without one, the local time is used as it is.
//   - a page that does not start with `Recorded Data`, whose data line is not 3600 hex digits,
//     whose Page Time or sequence number cannot be read, or whose sequence number does not move
//     forward is skipped and counted (offset, page index, reason); reading resumes at the next
//     `Recorded Data` line. A sequence number that jumps forward keeps the page and reports a
//     gap. The last page of a file cut short gives its whole samples (ReadCounts::truncated_tail):
//     each sample is self-contained and there is no checksum to lose, so the bytes present are
//     as good as any other page's.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/files/format_reader.hpp"

namespace icocal {

class GeneActivReader final : public FormatReader {
 public:
  static constexpr std::size_t kBufferBytes = std::size_t{64} << 10;
  static constexpr int kSamplesPerPage = 300;

  /// Opens a GENEActiv .bin file and reads its header. Refuses a file whose header has no
  /// `Calibration Data` section with six integer gains and offsets (gains non-zero), with a
  /// message naming the file.
  static Result<std::unique_ptr<GeneActivReader>> open(const std::string& path);
  /// The same from bytes in memory (the fuzz target); `bytes` must outlive the reader.
  static Result<std::unique_ptr<GeneActivReader>> openMemory(std::span<const unsigned char> bytes,
                                                             const std::string& name = "<memory>");

  ~GeneActivReader() override;
  GeneActivReader(const GeneActivReader&) = delete;
  GeneActivReader& operator=(const GeneActivReader&) = delete;

  bool readBlock(std::vector<Sample>& out) override;

  /// The calibration in the header, x, y, z.
  const std::array<int, 3>& gains() const { return gain_; }
  const std::array<int, 3>& offsets() const { return offset_; }
  /// The rate of the last page read (Hz, exact: 600/7 for "85.7").
  double pageRate() const { return last_rate_; }
  /// Pages whose Page Time ran back into the previous page (kept on the continuous time).
  std::uint64_t clockStepsBack() const { return steps_back_; }

  /// "85.7" -> 600/7, "50.0" -> 50, "33.3" -> 100/3; a value that is no 600/k stays as it is.
  static double exactRate(double written);

 private:
  GeneActivReader() = default;
  static Result<std::unique_ptr<GeneActivReader>> start(std::unique_ptr<GeneActivReader> r,
                                                        const std::string& name);
  Status readHeader(const std::string& name);
  // The next line (without CR/LF), valid until the next call; false at the end of the file.
  bool nextLine(std::string_view& line);
  // Reads one page, the `Recorded Data` line already consumed; appends its samples.
  void readPage(std::vector<Sample>& out);

  std::FILE* file_ = nullptr;
  std::vector<char> buf_;
  std::size_t pos_ = 0, end_ = 0;
  std::uint64_t base_offset_ = 0;  // file offset of buf_[0]
  bool eof_ = false;
  // The last line returned: its file offset, whether it was cut at the end of the file (no
  // newline after it) or was longer than the buffer.
  std::uint64_t line_offset_ = 0;
  bool line_unterminated_ = false;
  bool line_overlong_ = false;

  std::array<int, 3> gain_{0, 0, 0};
  std::array<int, 3> offset_{0, 0, 0};
  double header_rate_ = 0.0;
  int utc_offset_s_ = 0;

  bool page_pending_ = false;  // a `Recorded Data` line has been read
  std::uint64_t page_offset_ = 0;
  std::uint64_t page_index_ = 0;  // pages started, for DamagedBlock::index
  bool have_prev_ = false;
  long long prev_seq_ = 0;
  double prev_page_t_ = 0.0, prev_rate_ = 0.0, last_t_ = 0.0;
  double last_rate_ = 0.0;
  std::uint64_t damaged_since_ = 0;
  long long seq_jump_from_ = -1;
  std::uint64_t steps_back_ = 0;
};

}  // namespace icocal
