// Serial line parsing.
#include "device/line_parser.hpp"

#include <array>
#include <charconv>
#include <cmath>

namespace icocal {
namespace {

constexpr std::size_t kMaxFields = 12;

bool isBlank(char c) {
  return c == ' ' || c == '\t';
}

bool isComma(char c) {
  return c == ',' || c == ';';
}

bool isSeparator(char c) {
  return isBlank(c) || isComma(c);
}

// ASCII only, unlike <cctype>: no locale, and a byte above 127 is never a letter.
bool isAsciiAlpha(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
}

bool isAsciiAlnum(char c) {
  return isAsciiAlpha(c) || (c >= '0' && c <= '9');
}

const char* skipBlanks(const char* p, const char* end) {
  while (p != end && isBlank(*p)) ++p;
  return p;
}

bool finite(long long) {
  return true;
}

bool finite(double v) {
  return std::isfinite(v);
}

// Reads the numbers of a line in one pass: fields separated by a comma or semicolon (with
// optional blanks around it) or by a run of blanks, each a whole number of type T with an
// optional leading '+'. Keeps the first `capacity` values; `count` is how many there were.
// Fails on an empty field, a trailing separator, more than kMaxFields fields, or a field that
// is not entirely a finite number.
template <typename T>
bool scanNumbers(std::string_view s, T* values, std::size_t capacity, std::size_t& count) {
  count = 0;
  const char* p = skipBlanks(s.data(), s.data() + s.size());
  const char* const end = s.data() + s.size();
  while (p != end) {
    if (isComma(*p)) return false;  // empty field
    if (*p == '+') ++p;
    T v{};
    const auto [q, ec] = std::from_chars(p, end, v);
    if (ec != std::errc{} || q == p || !finite(v)) return false;
    if (q != end && !isSeparator(*q)) return false;  // e.g. "12x" or "1.5" for an integer
    if (count == kMaxFields) return false;
    if (count < capacity) values[count] = v;
    ++count;
    p = skipBlanks(q, end);
    if (p != end && isComma(*p)) {
      p = skipBlanks(p + 1, end);
      if (p == end) return false;  // a trailing comma is an empty field
    }
  }
  return true;
}

// Splits on commas (with optional blanks) or on runs of blanks, for lines that are not all
// numbers. Returns false on an empty field between two commas or more than kMaxFields fields.
bool splitFields(std::string_view s, std::array<std::string_view, kMaxFields>& fields,
                 std::size_t& count) {
  count = 0;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && isBlank(s[i])) ++i;
    if (i >= s.size()) break;
    if (isComma(s[i])) return false;  // empty field
    const std::size_t start = i;
    while (i < s.size() && !isSeparator(s[i])) ++i;
    if (count == kMaxFields) return false;
    fields[count++] = s.substr(start, i - start);
    while (i < s.size() && isBlank(s[i])) ++i;
    if (i < s.size() && isComma(s[i])) {
      ++i;
      // a trailing comma is an empty field
      std::size_t j = i;
      while (j < s.size() && isBlank(s[j])) ++j;
      if (j >= s.size()) return false;
    }
  }
  return true;
}

bool isWord(std::string_view f) {
  if (f.empty()) return false;
  for (char c : f) {
    if (!isAsciiAlpha(c) && c != '_') return false;
  }
  return true;
}

LineOutcome malformed() {
  LineOutcome o;
  o.kind = LineKind::Malformed;
  return o;
}

}  // namespace

LineOutcome parseLine(std::string_view line, LineFormat format, double time_scale) {
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) {
    line.remove_suffix(1);
  }
  while (!line.empty() && (line.front() == ' ' || line.front() == '\t')) line.remove_prefix(1);
  LineOutcome out;
  if (line.empty() || line.front() == '#') return out;  // Ignored

  // Tagged lines: `Raw:` carries samples; other MotionCal/Adafruit tags are known, not data.
  const std::size_t colon = line.find(':');
  if (colon != std::string_view::npos && colon > 0 && colon <= 8) {
    const std::string_view tag = line.substr(0, colon);
    bool alnum = isAsciiAlpha(tag.front());
    for (char c : tag) alnum = alnum && isAsciiAlnum(c);
    if (alnum) {
      if (tag != "Raw") return out;  // Uni:, Ori:, Cal1:, ... : known, not samples
      if (format != LineFormat::Auto && format != LineFormat::Raw) return malformed();
      long long v[3] = {0, 0, 0};  // Raw: carries integers only
      std::size_t n = 0;
      if (!scanNumbers(line.substr(colon + 1), v, 3, n) || n < 3) return malformed();
      out.sample.axes = {static_cast<double>(v[0]), static_cast<double>(v[1]),
                         static_cast<double>(v[2])};
      out.kind = LineKind::Sample;
      return out;
    }
  }
  if (format == LineFormat::Raw) return malformed();

  double v[5] = {0, 0, 0, 0, 0};
  std::size_t n = 0;
  if (!scanNumbers(line, v, 5, n)) {
    // Not all numbers: a column header such as `t,x,y,z` (every field a word) is ignored.
    std::array<std::string_view, kMaxFields> fields;
    if (!splitFields(line, fields, n) || n == 0) return malformed();
    bool header = true;
    for (std::size_t i = 0; i < n; ++i) header = header && isWord(fields[i]);
    return header ? out : malformed();
  }
  if (n > 5) return malformed();
  const bool want_time = format == LineFormat::Txyz || (format == LineFormat::Auto && n >= 4);
  if (format == LineFormat::Xyz && n != 3) return malformed();
  if (format == LineFormat::Txyz && n != 4 && n != 5) return malformed();
  if (format == LineFormat::Auto && n < 3) return malformed();
  if (want_time) {
    out.has_time = true;
    out.sample.t = v[0] * time_scale;
    out.sample.axes = {v[1], v[2], v[3]};
    if (n == 5) out.sample.temperature = static_cast<float>(v[4]);
  } else {
    out.sample.axes = {v[0], v[1], v[2]};
  }
  out.kind = LineKind::Sample;
  return out;
}

bool LineSplitter::next(std::string_view& line, bool& overlong) {
  overlong = false;
  for (;;) {
    const std::size_t nl = pending_.find('\n', begin_ + scan_);
    if (nl == std::string::npos) {
      const std::size_t partial = pending_.size() - begin_;
      scan_ = partial;
      if (begin_ > 0) {  // compact: keep only the partial line
        pending_.erase(0, begin_);
        begin_ = 0;
      }
      if (partial > kMaxLine) {
        const bool report = !skipping_;
        if (report) {
          cut_.assign(pending_, 0, kMaxLine);
          line = cut_;
        }
        pending_.clear();
        scan_ = 0;
        skipping_ = true;
        overlong = report;
        if (report) return true;
      }
      return false;
    }
    const std::size_t length = nl - begin_;
    const std::size_t start = begin_;
    begin_ = nl + 1;
    scan_ = 0;
    if (skipping_) {  // the rest of an overlong line: already reported
      skipping_ = false;
      continue;
    }
    overlong = length > kMaxLine;
    line = std::string_view(pending_).substr(start, overlong ? kMaxLine : length);
    return true;
  }
}

}  // namespace icocal
