// Text lines of serial μ-IMUs into Samples: MotionCal/Adafruit `Raw:ax,ay,az,...` and plain
// `x,y,z`, `t,x,y,z`, `t,x,y,z,temp` (comma or whitespace separated).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "core/capture/sample.hpp"
#include "device/profile.hpp"

namespace icocal {

/// What a line was.
enum class LineKind {
  Sample,     ///< a sample; `sample` is filled (t only when has_time)
  Ignored,    ///< blank, `#` comment, a column header, or another known line (`Uni:`, `Cal1:`)
  Malformed,  ///< anything else: counted as malformed
};

/// Result of parsing one line.
struct LineOutcome {
  LineKind kind = LineKind::Ignored;
  Sample sample;
  bool has_time = false;  ///< the line carried t (then sample.t is t × time_scale)
};

/// Parses one line (without its line end; a trailing '\r' is tolerated).
LineOutcome parseLine(std::string_view line, LineFormat format, double time_scale = 1.0);

/// Splits a byte stream into lines: feed() chunks as they arrive, take lines with next().
/// A line longer than kMaxLine is cut and reported as overlong (its remainder is skipped).
class LineSplitter {
 public:
  static constexpr std::size_t kMaxLine = 512;

  /// Appends received bytes.
  void feed(std::string_view bytes) { pending_.append(bytes); }
  /// Takes the next complete line, without its '\n'; false when none is complete yet.
  /// overlong: the line was cut at kMaxLine. The view is valid until the next feed() or next().
  bool next(std::string_view& line, bool& overlong);
  /// Drops a partial line (after a disconnect: its rest never comes).
  void clear() {
    pending_.clear();
    begin_ = scan_ = 0;
    skipping_ = false;
  }

 private:
  std::string pending_;
  std::string cut_;        // the start of an overlong line that had no '\n' yet
  std::size_t begin_ = 0;  // start of the first unread line in pending_
  std::size_t scan_ = 0;   // bytes after begin_ already searched for '\n'
  bool skipping_ = false;  // inside the rest of an overlong line
};

}  // namespace icocal
