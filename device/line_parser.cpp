// Serial line parsing.
#include "device/line_parser.hpp"

#include <array>
#include <cctype>
#include <charconv>
#include <cmath>

namespace icocal {
namespace {

constexpr std::size_t kMaxFields = 12;

bool isSeparator(char c) {
  return c == ',' || c == ' ' || c == '\t' || c == ';';
}

// Splits on commas (with optional blanks) or on runs of blanks. Returns false on an empty
// field between two commas or more than kMaxFields fields.
bool splitFields(std::string_view s, std::array<std::string_view, kMaxFields>& fields,
                 std::size_t& count) {
  count = 0;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    if (i >= s.size()) break;
    if (s[i] == ',' || s[i] == ';') return false;  // empty field
    const std::size_t start = i;
    while (i < s.size() && !isSeparator(s[i])) ++i;
    if (count == kMaxFields) return false;
    fields[count++] = s.substr(start, i - start);
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    if (i < s.size() && (s[i] == ',' || s[i] == ';')) {
      ++i;
      // a trailing comma is an empty field
      std::size_t j = i;
      while (j < s.size() && (s[j] == ' ' || s[j] == '\t')) ++j;
      if (j >= s.size()) return false;
    }
  }
  return true;
}

bool toNumber(std::string_view f, double& out) {
  if (!f.empty() && f.front() == '+') f.remove_prefix(1);
  if (f.empty()) return false;
  const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), out);
  return ec == std::errc{} && end == f.data() + f.size() && std::isfinite(out);
}

bool toInteger(std::string_view f, long long& out) {
  if (!f.empty() && f.front() == '+') f.remove_prefix(1);
  if (f.empty()) return false;
  const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), out);
  return ec == std::errc{} && end == f.data() + f.size();
}

bool isWord(std::string_view f) {
  if (f.empty()) return false;
  for (char c : f) {
    if (!std::isalpha(static_cast<unsigned char>(c)) && c != '_') return false;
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
    bool alnum = std::isalpha(static_cast<unsigned char>(tag.front())) != 0;
    for (char c : tag) alnum = alnum && std::isalnum(static_cast<unsigned char>(c)) != 0;
    if (alnum) {
      if (tag != "Raw") return out;  // Uni:, Ori:, Cal1:, ... : known, not samples
      if (format != LineFormat::Auto && format != LineFormat::Raw) return malformed();
      std::array<std::string_view, kMaxFields> fields;
      std::size_t n = 0;
      if (!splitFields(line.substr(colon + 1), fields, n) || n < 3) return malformed();
      for (std::size_t i = 0; i < n; ++i) {
        long long v = 0;
        if (!toInteger(fields[i], v)) return malformed();  // Raw: carries integers only
        if (i < 3) out.sample.axes[i] = static_cast<double>(v);
      }
      out.kind = LineKind::Sample;
      return out;
    }
  }
  if (format == LineFormat::Raw) return malformed();

  std::array<std::string_view, kMaxFields> fields;
  std::size_t n = 0;
  if (!splitFields(line, fields, n) || n == 0) return malformed();
  // A column header such as `t,x,y,z`: every field a word.
  bool header = true;
  for (std::size_t i = 0; i < n; ++i) header = header && isWord(fields[i]);
  if (header) return out;  // Ignored

  double v[5] = {0, 0, 0, 0, 0};
  if (n > 5) return malformed();
  for (std::size_t i = 0; i < n; ++i) {
    if (!toNumber(fields[i], v[i])) return malformed();
  }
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

bool LineSplitter::next(std::string& line, bool& overlong) {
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
        if (report) line.assign(pending_, 0, kMaxLine);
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
    line.assign(pending_, start, overlong ? kMaxLine : length);
    return true;
  }
}

}  // namespace icocal
