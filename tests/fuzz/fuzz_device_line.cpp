// libFuzzer: serial line splitting and parsing (MotionCal Raw:, x,y,z, t,x,y,z) on arbitrary
// bytes fed in arbitrary chunks, and the single-pass parser checked against a slow reference
// that splits a line into fields first and converts each field on its own.
#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "device/line_parser.hpp"

using namespace icocal;

namespace {

bool blank(char c) {
  return c == ' ' || c == '\t';
}
bool comma(char c) {
  return c == ',' || c == ';';
}

// The field rules, spelled out: fields separated by a comma or semicolon (blanks around it
// allowed) or by a run of blanks; no empty field, no trailing separator, at most 12 fields.
std::optional<std::vector<std::string_view>> fields(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size() && blank(s[i])) ++i;
  while (i < s.size()) {
    if (comma(s[i])) return std::nullopt;
    const std::size_t start = i;
    while (i < s.size() && !blank(s[i]) && !comma(s[i])) ++i;
    out.push_back(s.substr(start, i - start));
    if (out.size() > 12) return std::nullopt;
    while (i < s.size() && blank(s[i])) ++i;
    if (i < s.size() && comma(s[i])) {
      ++i;
      while (i < s.size() && blank(s[i])) ++i;
      if (i == s.size()) return std::nullopt;
    }
  }
  return out;
}

template <typename T>
std::optional<T> number(std::string_view f) {
  if (!f.empty() && f.front() == '+') f.remove_prefix(1);
  T v{};
  const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
  if (f.empty() || ec != std::errc{} || end != f.data() + f.size()) return std::nullopt;
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(v)) return std::nullopt;
  }
  return v;
}

bool letter(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
}

LineOutcome reference(std::string_view line, LineFormat format, double time_scale) {
  LineOutcome out, bad;
  bad.kind = LineKind::Malformed;
  while (!line.empty() && (line.back() == '\r' || blank(line.back()))) line.remove_suffix(1);
  while (!line.empty() && blank(line.front())) line.remove_prefix(1);
  if (line.empty() || line.front() == '#') return out;
  const std::size_t colon = line.find(':');
  if (colon != std::string_view::npos && colon > 0 && colon <= 8) {
    const std::string_view tag = line.substr(0, colon);
    bool tagged = letter(tag.front());
    for (char c : tag) tagged = tagged && (letter(c) || (c >= '0' && c <= '9'));
    if (tagged) {
      if (tag != "Raw") return out;
      if (format != LineFormat::Auto && format != LineFormat::Raw) return bad;
      const auto f = fields(line.substr(colon + 1));
      if (!f || f->size() < 3) return bad;
      for (std::size_t i = 0; i < f->size(); ++i) {
        const auto v = number<long long>((*f)[i]);
        if (!v) return bad;
        if (i < 3) out.sample.axes[i] = static_cast<double>(*v);
      }
      out.kind = LineKind::Sample;
      return out;
    }
  }
  if (format == LineFormat::Raw) return bad;
  const auto f = fields(line);
  if (!f || f->empty()) return bad;
  bool header = true;
  for (std::string_view w : *f) {
    header = header && !w.empty();
    for (char c : w) header = header && (letter(c) || c == '_');
  }
  if (header) return out;
  const std::size_t n = f->size();
  if (n > 5) return bad;
  double v[5] = {};
  for (std::size_t i = 0; i < n; ++i) {
    const auto x = number<double>((*f)[i]);
    if (!x) return bad;
    v[i] = *x;
  }
  if (format == LineFormat::Xyz && n != 3) return bad;
  if (format == LineFormat::Txyz && n != 4 && n != 5) return bad;
  if (format == LineFormat::Auto && n < 3) return bad;
  if (format == LineFormat::Txyz || (format == LineFormat::Auto && n >= 4)) {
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

bool same(const LineOutcome& a, const LineOutcome& b) {
  if (a.kind != b.kind) return false;
  if (a.kind != LineKind::Sample) return true;
  const bool temperatures =
      (std::isnan(a.sample.temperature) && std::isnan(b.sample.temperature)) ||
      a.sample.temperature == b.sample.temperature;
  return a.has_time == b.has_time && a.sample.axes == b.sample.axes && a.sample.t == b.sample.t &&
         temperatures;
}

void check(std::string_view line, LineFormat format, double time_scale) {
  const LineOutcome o = parseLine(line, format, time_scale);
  if (o.kind == LineKind::Sample && !o.sample.finite()) __builtin_trap();
  if (!same(o, reference(line, format, time_scale))) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto format = static_cast<LineFormat>(data[0] % 4);
  LineSplitter split;
  std::string_view line;
  bool overlong = false;
  std::size_t at = 1;
  while (at < size) {
    const std::size_t chunk = std::min<std::size_t>(size - at, 1 + data[at] % 97);
    split.feed(std::string_view(reinterpret_cast<const char*>(data + at), chunk));
    at += chunk;
    while (split.next(line, overlong)) {
      if (line.size() > LineSplitter::kMaxLine) __builtin_trap();
      if (line.find('\n') != std::string::npos) __builtin_trap();
      check(line, format, 0.001);
    }
  }
  // The whole input as one line, too.
  check(std::string_view(reinterpret_cast<const char*>(data), size), format, 1.0);
  return 0;
}
