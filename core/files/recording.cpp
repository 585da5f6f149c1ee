#include "core/files/recording.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fast_float/fast_float.h>
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <string_view>

namespace icocal {
namespace {

// What a column holds.
enum ColumnRole : signed char {
  kIgnored = 0,
  kTime = 1,
  kAxisX = 2,
  kAxisY = 3,
  kAxisZ = 4,
  kTemperature = 5,
  kFlags = 6,
  kGyroX = 7,
  kGyroY = 8,
  kGyroZ = 9,
};
constexpr int kRoleCount = 10;

constexpr const char* kRoleNames[] = {"?", "t", "x", "y", "z", "temperature", "flags",
                                      "gx", "gy", "gz"};

bool isBlank(char c) {
  return c == ' ' || c == '\t';
}

const char* skipBlanks(const char* p, const char* last) {
  while (p < last && isBlank(*p)) ++p;
  return p;
}

const char* trimBlanksBack(const char* first, const char* last) {
  while (last > first && isBlank(last[-1])) --last;
  return last;
}

// Splits [first, last) into fields one at a time. Comma mode: fields between commas, blanks
// around them trimmed (an empty field is a field). Blank mode: runs of non-blank characters.
class FieldCursor {
 public:
  FieldCursor(const char* first, const char* last, char delimiter)
      : p_(first), last_(last), delimiter_(delimiter), comma_(delimiter != ' ') {}

  // Next field into [f, l); false when the line has no more fields.
  bool next(const char*& f, const char*& l) {
    if (comma_) {
      if (done_) return false;
      const char* stop = static_cast<const char*>(std::memchr(p_, delimiter_, size_t(last_ - p_)));
      if (stop == nullptr) {
        stop = last_;
        done_ = true;
      }
      f = skipBlanks(p_, stop);
      l = trimBlanksBack(f, stop);
      p_ = stop + (done_ ? 0 : 1);
      return true;
    }
    p_ = skipBlanks(p_, last_);
    if (p_ == last_) return false;
    f = p_;
    while (p_ < last_ && !isBlank(*p_)) ++p_;
    l = p_;
    return true;
  }

  // Fields remaining, for error messages.
  std::size_t countRemaining() {
    std::size_t n = 0;
    const char *f, *l;
    while (next(f, l)) ++n;
    return n;
  }

 private:
  const char* p_;
  const char* last_;
  char delimiter_;
  bool comma_;
  bool done_ = false;
};

// Parses a whole field as a double (a leading '+' allowed). False unless every character is used.
bool parseDouble(const char* f, const char* l, double& v) {
  if (f < l && *f == '+' && l - f > 1 && f[1] != '-' && f[1] != '+') ++f;
  auto r = fast_float::from_chars(f, l, v);
  return r.ec == std::errc() && r.ptr == l && f != l;
}

// A field quoted for an error message: at most 24 characters, non-printable bytes as '?'.
std::string quoteField(const char* f, const char* l) {
  std::string out = "\"";
  const std::size_t n = std::min<std::size_t>(std::size_t(l - f), 24);
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char c = static_cast<unsigned char>(f[i]);
    out += (c >= 0x20 && c < 0x7f) ? char(c) : '?';
  }
  if (std::size_t(l - f) > n) out += "...";
  return out + "\"";
}

std::string lowerTrimmed(std::string_view name) {
  std::string s;
  for (char c : name) s += (c >= 'A' && c <= 'Z') ? char(c - 'A' + 'a') : c;
  // Unit suffixes such as "t [s]" or "x(counts)" are dropped.
  const auto cut = s.find_first_of("[(");
  if (cut != std::string::npos) s.erase(cut);
  while (!s.empty() && (isBlank(s.back()) || s.back() == '"' || s.back() == '\'')) s.pop_back();
  std::size_t i = 0;
  while (i < s.size() && (isBlank(s[i]) || s[i] == '"' || s[i] == '\'')) ++i;
  return s.substr(i);
}

ColumnRole roleOfColumn(const std::string& name) {
  static const std::pair<const char*, ColumnRole> kNames[] = {
      {"t", kTime},
      {"time", kTime},
      {"timestamp", kTime},
      {"t_s", kTime},
      {"time_s", kTime},
      {"t_ms", kTime},
      {"time_ms", kTime},
      {"timestamp_ms", kTime},
      {"t_us", kTime},
      {"time_us", kTime},
      {"timestamp_us", kTime},
      {"t_ns", kTime},
      {"time_ns", kTime},
      {"timestamp_ns", kTime},
      {"x", kAxisX},
      {"ax", kAxisX},
      {"acc_x", kAxisX},
      {"accel_x", kAxisX},
      {"y", kAxisY},
      {"ay", kAxisY},
      {"acc_y", kAxisY},
      {"accel_y", kAxisY},
      {"z", kAxisZ},
      {"az", kAxisZ},
      {"acc_z", kAxisZ},
      {"accel_z", kAxisZ},
      {"temp", kTemperature},
      {"temperature", kTemperature},
      {"temp_c", kTemperature},
      {"temperature_c", kTemperature},
      {"flags", kFlags},
      {"gx", kGyroX},
      {"gy", kGyroY},
      {"gz", kGyroZ},
      {"gyro_x", kGyroX},
      {"gyro_y", kGyroY},
      {"gyro_z", kGyroZ},
      {"gyr_x", kGyroX},
      {"gyr_y", kGyroY},
      {"gyr_z", kGyroZ},
      {"wx", kGyroX},
      {"wy", kGyroY},
      {"wz", kGyroZ},
  };
  for (const auto& [n, role] : kNames)
    if (name == n) return role;
  return kIgnored;
}

// The unit a time column's name gives: a suffix `_ms`, `_us`, `_ns`, `_s`, or a bracketed unit
// (`time [ms]`, `t(us)`); kAuto when it gives none.
TimeUnit unitOfTimeName(std::string_view raw) {
  std::string s;
  for (char c : raw) s += (c >= 'A' && c <= 'Z') ? char(c - 'A' + 'a') : c;
  const auto open = s.find_first_of("[(");
  std::string unit;
  if (open != std::string::npos) {
    const auto close = s.find_first_of("])", open);
    unit = s.substr(open + 1, close == std::string::npos ? std::string::npos : close - open - 1);
  } else {
    const auto underscore = s.rfind('_');
    if (underscore != std::string::npos) unit = s.substr(underscore + 1);
  }
  while (!unit.empty() && isBlank(unit.back())) unit.pop_back();
  while (!unit.empty() && isBlank(unit.front())) unit.erase(0, 1);
  const auto u = parseTimeUnit(unit);
  return u ? *u : TimeUnit::kAuto;
}

double secondsPer(TimeUnit u) {
  switch (u) {
    case TimeUnit::kMilliseconds:
      return 1e-3;
    case TimeUnit::kMicroseconds:
      return 1e-6;
    case TimeUnit::kNanoseconds:
      return 1e-9;
    default:
      return 1.0;
  }
}

// A number written with a decimal comma: optional sign, digits, one comma, digits.
bool looksLikeDecimalComma(const char* f, const char* l) {
  if (f < l && (*f == '-' || *f == '+')) ++f;
  const char* comma = static_cast<const char*>(std::memchr(f, ',', std::size_t(l - f)));
  if (comma == nullptr || comma == f || comma + 1 == l) return false;
  for (const char* p = f; p < l; ++p)
    if (p != comma && !(*p >= '0' && *p <= '9')) return false;
  return true;
}

std::string decimalCommaMessage(const std::string& where, const char* f, const char* l) {
  return where + " writes numbers with a decimal comma (" + quoteField(f, l) +
         "); icocal reads only decimal points. Export the file with '.' as the decimal "
         "separator (e.g. a spreadsheet set to an English locale), or replace the commas";
}

/// The time column's values (finite ones) in the first `rows` data rows of [p, end): what the
/// time unit and the Unix-time test are decided from before the rows are read.
std::vector<double> leadingTimes(const char* p, const char* end, const RecordingLayout& lay,
                                 std::size_t rows) {
  std::vector<double> times;
  for (std::size_t seen = 0; p < end && seen < rows;) {
    const char* nl = static_cast<const char*>(std::memchr(p, '\n', std::size_t(end - p)));
    const char* line_end = nl ? nl : end;
    const char* q = skipBlanks(p, line_end);
    if (q < line_end && *q != '#') {
      ++seen;
      FieldCursor cursor(q, line_end, lay.delimiter);
      const char *f = nullptr, *l = nullptr;
      bool got = false;
      for (int i = 0; i <= lay.time_column; ++i) got = cursor.next(f, l);
      if (got) {
        l = trimBlanksBack(f, l);
        if (l > f && l[-1] == '\r') --l;
        double v;
        if (parseDouble(f, l, v) && std::isfinite(v)) times.push_back(v);
      }
    }
    if (!nl) break;
    p = nl + 1;
  }
  return times;
}

// A gyro column's unit from its name as written: `gx [rad/s]`, `gyro_x(dps)`, `wx (deg/s)`.
// No unit in the name leaves `units` as the header comments (or the default, °/s) set it.
void gyroUnitFromName(const std::string& raw, GyroUnits& units) {
  std::string s;
  for (char c : raw) s += (c >= 'A' && c <= 'Z') ? char(c - 'A' + 'a') : c;
  const auto open = s.find_first_of("[(");
  if (open == std::string::npos) return;
  const std::string unit = s.substr(open);
  if (unit.find("rad") != std::string::npos) {
    const Vec3 zero = units.zero;
    const double range = units.range_dps;
    units = GyroUnits::radPerS();
    units.zero = zero;
    units.range_dps = range;
  } else if (unit.find("deg") != std::string::npos || unit.find("dps") != std::string::npos ||
             unit.find("\xc2\xb0") != std::string::npos) {
    units.per_deg_s = 1.0;
    units.name = "°/s";
  }
}

}  // namespace

std::string RecordingLayout::describe() const {
  std::string s;
  if (has_header) {
    s = "header ";
    for (std::size_t i = 0; i < column_names.size(); ++i) {
      if (i) s += ',';
      s += column_names[i];
    }
  } else {
    s = time_column < 0 ? "no header, columns x y z" : "no header, columns t x y z";
  }
  s += delimiter == ','   ? " (comma-separated"
       : delimiter == ';' ? " (semicolon-separated"
                          : " (whitespace-separated";
  if (!time_note.empty()) s += "; " + time_note;
  return s + ")";
}

CsvReader::~CsvReader() {
  if (owns_fd_ && fd_ >= 0) ::close(fd_);
}

bool CsvReader::fill() {
  if (begin_ > 0) {
    std::memmove(buffer_.get(), buffer_.get() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  while (end_ < kBufferBytes) {
    const ssize_t n = ::read(fd_, buffer_.get() + end_, kBufferBytes - end_);
    if (n > 0) {
      end_ += std::size_t(n);
      return true;
    }
    if (n == 0) {
      eof_ = true;
      return true;
    }
    if (errno == EINTR) continue;
    read_error_ = Error{path_ + ": read failed after " + std::to_string(bytes_consumed_) +
                        " bytes: " + std::strerror(errno)};
    eof_ = true;
    return false;
  }
  return true;
}

bool CsvReader::nextLine(const char*& first, const char*& last) {
  for (;;) {
    const char* base = buffer_.get();
    const void* nl = std::memchr(base + begin_, '\n', end_ - begin_);
    if (nl != nullptr || (eof_ && begin_ < end_)) {
      const std::size_t stop = nl ? std::size_t(static_cast<const char*>(nl) - base) : end_;
      first = base + begin_;
      last = base + stop;
      const std::size_t next_begin = nl ? stop + 1 : stop;
      line_offset_ = bytes_consumed_;
      bytes_consumed_ += next_begin - begin_;
      begin_ = next_begin;
      ++line_number_;
      if (nl == nullptr) last_line_unterminated_ = true;
      if (line_overlong_) {
        line_overlong_ = false;
        ++data_rows_;
        addMalformed("line longer than " + std::to_string(kBufferBytes >> 20) +
                     " MiB (not a recording row?)");
        continue;
      }
      if (last > first && last[-1] == '\r') --last;
      return true;
    }
    if (eof_) {
      if (line_overlong_) {  // an overlong last line without a line end
        line_overlong_ = false;
        ++line_number_;
        ++data_rows_;
        last_line_unterminated_ = true;
        addMalformed("line longer than " + std::to_string(kBufferBytes >> 20) +
                     " MiB (not a recording row?)");
      }
      return false;
    }
    if (begin_ == 0 && end_ == kBufferBytes) {  // no line end in a full buffer: discard it
      if (!line_overlong_) line_offset_ = bytes_consumed_;
      bytes_consumed_ += end_;
      end_ = 0;
      line_overlong_ = true;
    }
    if (!fill()) return false;
  }
}

void CsvReader::addMalformed(std::string reason) {
  ++malformed_count_;
  addDamaged(DamagedBlock{line_offset_, line_number_ - 1, reason});
  if (malformed_.size() < kKeptMalformedRows)
    malformed_.push_back(MalformedRow{line_number_, std::move(reason)});
}

bool CsvReader::parseRow(const char* first, const char* last, Sample& s, std::string& reason) {
  FieldCursor cursor(first, last, layout_.delimiter);
  double values[kRoleCount] = {0.0, double(data_rows_ - 1) * row_dt_, 0.0, 0.0, 0.0, NAN,
                               0.0, NAN, NAN, NAN};  // by ColumnRole
  std::uint32_t flags = 0;
  const std::size_t needed = column_roles_.size();
  const char *f, *l;
  for (std::size_t i = 0; i < needed; ++i) {
    if (!cursor.next(f, l)) {
      reason =
          "expected at least " + std::to_string(needed) + " fields, found " + std::to_string(i);
      return false;
    }
    const int role = column_roles_[i];
    if (role == kIgnored) continue;
    const auto fieldName = [&] {
      return layout_.has_header ? layout_.column_names[i] : std::string(kRoleNames[role]);
    };
    const bool may_be_unknown = role == kTemperature || role >= kGyroX;
    if (f == l) {
      if (may_be_unknown) continue;  // an empty temperature or gyro field is unknown
      reason = "field '" + fieldName() + "' is empty";
      return false;
    }
    if (role == kFlags) {
      auto r = std::from_chars(f, l, flags);
      if (r.ec != std::errc() || r.ptr != l) {
        reason = "field 'flags' is not an unsigned integer: " + quoteField(f, l);
        return false;
      }
      continue;
    }
    double v;
    if (!parseDouble(f, l, v)) {
      reason = "field '" + fieldName() + "' is not a number: " + quoteField(f, l);
      if (looksLikeDecimalComma(f, l)) reason += " (a decimal comma: use a decimal point)";
      return false;
    }
    if (!std::isfinite(v) && !(may_be_unknown && std::isnan(v))) {
      reason = "field '" + fieldName() + "' is " + quoteField(f, l) + ", not a finite number";
      return false;
    }
    values[role] = v;
  }
  if (last_line_unterminated_ && needed < layout_.columns) {
    // The last line, without a line end: it must have every column, or it was cut short.
    const std::size_t found = needed + cursor.countRemaining();
    if (found < layout_.columns) {
      reason = "last line cut short: no line end and " + std::to_string(found) + " of " +
               std::to_string(layout_.columns) + " fields";
      return false;
    }
  }
  s.t = layout_.time_column >= 0 ? values[kTime] * layout_.time_scale : values[kTime];
  s.axes = {values[kAxisX], values[kAxisY], values[kAxisZ]};
  s.temperature = static_cast<float>(values[kTemperature]);
  s.flags = flags;
  if (keep_gyro_)
    gyro_.push_back({float(values[kGyroX]), float(values[kGyroY]), float(values[kGyroZ])});
  return true;
}

bool CsvReader::readBlock(std::vector<Sample>& out) {
  gyro_.clear();
  out.resize(kBlockSamples);
  block_lines_.resize(kBlockSamples);
  std::size_t n = 0;
  const char *first, *last;
  std::string reason;
  const bool with_temperature = layout_.temperature_column >= 0;
  const bool with_flags = layout_.flags_column >= 0;
  while (n < kBlockSamples && nextLine(first, last)) {
    const char* p = skipBlanks(first, last);
    if (p == last || *p == '#') continue;
    ++data_rows_;
    Sample& s = out[n];
    if (!parseRow(p, last, s, reason)) {
      addMalformed(std::move(reason));
      continue;
    }
    if (with_temperature) noteTemperature(s.temperature);
    if (with_flags && s.afterGap())
      addGap(TimeGap{previous_t_, s.t, "gap flagged in the recording"});
    previous_t_ = s.t;
    block_lines_[n] = line_number_;
    ++n;
  }
  out.resize(n);
  block_lines_.resize(n);
  counts_.samples += n;
  counts_.bytes_read = bytes_consumed_;
  counts_.truncated_tail = last_line_unterminated_;
  return n > 0;
}

void CsvReader::readHeaderComment(const char* first, const char* last) {
  // `# key: value`, as device/recorder.cpp writes them.
  std::string_view body(first, std::size_t(last - first));
  body.remove_prefix(1);  // '#'
  while (!body.empty() && isBlank(body.front())) body.remove_prefix(1);
  while (!body.empty() && (isBlank(body.back()) || body.back() == '\r')) body.remove_suffix(1);
  if (body == "icocal recording") {
    info_.metadata.emplace_back("icocal recording", "");
    return;
  }
  const auto colon = body.find(':');
  if (colon == std::string_view::npos || colon == 0) return;
  std::string_view key = body.substr(0, colon), value = body.substr(colon + 1);
  while (!key.empty() && isBlank(key.back())) key.remove_suffix(1);
  while (!value.empty() && isBlank(value.front())) value.remove_prefix(1);
  if (key.find_first_of(" \t") != std::string_view::npos) return;  // prose, not a key
  if (info_.metadata.size() < 64) info_.metadata.emplace_back(std::string(key), std::string(value));
  double number = 0.0;
  const auto number_of = [&](std::string_view v) {
    const char* f = v.data();
    const char* l = v.data() + v.size();
    return parseDouble(f, trimBlanksBack(f, l), number);
  };
  if (key == "device") {
    info_.device = std::string(value);
  } else if (key == "serial") {
    info_.serial = std::string(value);
  } else if (key == "sensitivity_per_g") {
    if (number_of(value) && number > 0.0 && std::isfinite(number)) info_.units.sensitivity = number;
  } else if (key == "range_g") {
    if (number_of(value) && number > 0.0) info_.units.range_g = number, info_.range_g = number;
  } else if (key == "rate_hz") {
    if (number_of(value) && number > 0.0 && std::isfinite(number)) info_.rate_hz = number;
  } else if (key == "zero") {
    Vec3 zero;
    std::size_t k = 0;
    while (k < 3) {
      const auto comma = value.find(',');
      if (!number_of(value.substr(0, comma)) || !std::isfinite(number)) break;
      zero[Eigen::Index(k++)] = number;
      if (comma == std::string_view::npos) break;
      value.remove_prefix(comma + 1);
      while (!value.empty() && isBlank(value.front())) value.remove_prefix(1);
    }
    if (k == 3) info_.units.zero = zero;
  } else if (key == "gyro_units" || key == "gyro_per_deg_s" || key == "gyro_zero" ||
             key == "gyro_range_dps") {
    readGyroComment(key, value);
  }
}

void CsvReader::readGyroComment(std::string_view key, std::string_view value) {
  // `# gyro_units: rad/s`, `# gyro_per_deg_s: 16.4`, `# gyro_zero: 0,0,0`, `# gyro_range_dps:`
  // (device/recorder.cpp writes them for a source with a gyroscope).
  GyroUnits& g = info_.gyro_units;
  double number = 0.0;
  const auto number_of = [&](std::string_view v) {
    const char* f = v.data();
    return parseDouble(f, trimBlanksBack(f, v.data() + v.size()), number) && std::isfinite(number);
  };
  if (key == "gyro_units") {
    const std::string name = lowerTrimmed(value);
    if (name.find("rad") != std::string::npos) {
      const Vec3 zero = g.zero;
      const double range = g.range_dps;
      g = GyroUnits::radPerS();
      g.zero = zero;
      g.range_dps = range;
    } else if (name == "counts" || name == "lsb") {
      g.name = "counts";
    }
  } else if (key == "gyro_per_deg_s") {
    if (number_of(value) && number > 0.0) g.per_deg_s = number;
  } else if (key == "gyro_range_dps") {
    if (number_of(value) && number > 0.0) g.range_dps = number;
  } else if (key == "gyro_zero") {
    Vec3 zero;
    std::size_t k = 0;
    while (k < 3) {
      const auto comma = value.find(',');
      if (!number_of(value.substr(0, comma))) break;
      zero[Eigen::Index(k++)] = number;
      if (comma == std::string_view::npos) break;
      value.remove_prefix(comma + 1);
      while (!value.empty() && isBlank(value.front())) value.remove_prefix(1);
    }
    if (k == 3) g.zero = zero;
  }
}

Status CsvReader::decideTime(const ReaderOptions& options, const std::string& where) {
  RecordingLayout& lay = layout_;
  if (lay.time_column < 0) {
    const double rate = std::isfinite(options.rate_hz) ? options.rate_hz : info_.rate_hz;
    if (std::isfinite(rate) && rate > 0.0) {
      lay.row_rate_hz = rate;
      row_dt_ = 1.0 / rate;
      char text[96];
      std::snprintf(text, sizeof text, "no time column: t = row / %g Hz%s", rate,
                    std::isfinite(options.rate_hz) ? " (--rate)" : " (# rate_hz header)");
      lay.time_note = text;
    } else {
      lay.time_note = "no time column: t = row index (give --rate HZ)";
    }
    return Ok{};
  }
  if (options.time_unit != TimeUnit::kAuto) {
    lay.time_scale = secondsPer(options.time_unit);
    lay.time_note = "t in " + std::string(toString(options.time_unit)) + " (--time-unit)";
    return Ok{};
  }
  const std::string raw_name = lay.has_header ? lay.raw_time_name : std::string();
  const TimeUnit named = unitOfTimeName(raw_name);
  if (named != TimeUnit::kAuto) {
    lay.time_scale = secondsPer(named);
    lay.time_note = "t in " + std::string(toString(named)) + " (column name)";
    return Ok{};
  }
  // From the values: the first data rows in the buffer (never more than it holds).
  const std::vector<double> times =
      leadingTimes(buffer_.get() + begin_, buffer_.get() + end_, lay, 257);
  (void)where;
  TimeUnit unit = TimeUnit::kSeconds;
  std::string why;
  char text[160];
  if (!times.empty() && std::fabs(times.front()) >= 1e11) {
    // Unix time: 1e9–1e10 in s (2001–2286); ms, µs and ns are 1e3, 1e6, 1e9 times larger.
    const double t0 = std::fabs(times.front());
    unit = t0 < 1e14   ? TimeUnit::kMilliseconds
           : t0 < 1e17 ? TimeUnit::kMicroseconds
                       : TimeUnit::kNanoseconds;
    std::snprintf(text, sizeof text, "first time %.6g is Unix time in %s", times.front(),
                  std::string(toString(unit)).c_str());
    why = text;
  } else if (times.size() >= 3) {
    std::vector<double> steps;
    for (std::size_t i = 1; i < times.size(); ++i)
      if (times[i] > times[i - 1]) steps.push_back(times[i] - times[i - 1]);
    if (!steps.empty()) {
      std::nth_element(steps.begin(), steps.begin() + std::ptrdiff_t(steps.size() / 2),
                       steps.end());
      const double step = steps[steps.size() / 2];
      // The first unit in which the rate is at least 1 Hz (a step of at most 1 unit-second).
      unit = step <= 1.0   ? TimeUnit::kSeconds
             : step <= 1e3 ? TimeUnit::kMilliseconds
             : step <= 1e6 ? TimeUnit::kMicroseconds
                           : TimeUnit::kNanoseconds;
      if (unit != TimeUnit::kSeconds) {
        std::snprintf(text, sizeof text, "median step %g, %.4g Hz", step,
                      1.0 / (step * secondsPer(unit)));
        why = text;
      }
    }
  }
  lay.time_scale = secondsPer(unit);
  lay.time_note = "t in " + std::string(toString(unit));
  if (!why.empty()) lay.time_note += " (detected: " + why + "; --time-unit to override)";
  return Ok{};
}

Result<std::unique_ptr<CsvReader>> CsvReader::open(const std::string& path,
                                                   const ReaderOptions& options) {
  std::unique_ptr<CsvReader> owner(new CsvReader());
  CsvReader& r = *owner;
  r.path_ = path;
  r.info_.format = RecordingFormat::kCsv;
  if (path == "-") {
    r.fd_ = STDIN_FILENO;
    r.owns_fd_ = false;
  } else {
    r.fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (r.fd_ < 0) return Error{"cannot open recording " + path + ": " + std::strerror(errno)};
    r.owns_fd_ = true;
    struct stat st {};
    if (::fstat(r.fd_, &st) == 0) {
      if (S_ISDIR(st.st_mode)) return Error{path + " is a directory, not a recording"};
      if (S_ISREG(st.st_mode)) r.counts_.total_bytes = std::uint64_t(st.st_size);
    }
  }
  r.buffer_.reset(new char[kBufferBytes]);

  // The first line that is neither blank nor a comment decides the layout; the `# key: value`
  // comments before it are the file's metadata.
  const char *first = nullptr, *last = nullptr;
  std::size_t line_begin = 0;
  std::uint64_t bytes_before = 0;
  bool found = false;
  for (;;) {
    if (!r.nextLine(first, last)) {
      if (r.read_error_) return *r.read_error_;
      break;
    }
    if (r.line_number_ == 1 && last - first >= 3 && std::memcmp(first, "\xEF\xBB\xBF", 3) == 0) {
      first += 3;  // UTF-8 byte order mark
    }
    // Where this line starts, to re-read it as data if it is not a header (fill() may have
    // moved the buffer, so this is taken after nextLine).
    line_begin = std::size_t(first - r.buffer_.get());
    bytes_before = r.bytes_consumed_ - (r.begin_ - line_begin);
    const char* p = skipBlanks(first, last);
    if (p == last) continue;
    if (*p == '#') {
      r.readHeaderComment(p, last);
      continue;
    }
    first = p;
    found = true;
    break;
  }
  if (!found) {
    if (r.malformed_count_ > 0)
      return Error{path + " is not a recording: line " + std::to_string(r.malformed_.front().line) +
                   " is longer than 1 MiB"};
    return Error{path +
                 " is empty: no data rows (expected a header such as t,x,y,z and rows "
                 "of numbers)"};
  }

  RecordingLayout& lay = r.layout_;
  const std::string where = path + " line " + std::to_string(r.line_number_);
  const std::size_t first_length = std::size_t(last - first);
  if (std::memchr(first, ';', first_length)) {
    lay.delimiter = ';';
  } else if (std::memchr(first, ',', first_length)) {
    lay.delimiter = ',';
    // `1 2,5 3` or `1<TAB>2,5<TAB>3`: whitespace-separated numbers with decimal commas.
    FieldCursor blanks(first, last, ' ');
    const char *f, *l;
    std::size_t fields = 0, decimal_commas = 0, numbers = 0;
    const char *comma_f = nullptr, *comma_l = nullptr;
    double v;
    while (blanks.next(f, l)) {
      ++fields;
      if (looksLikeDecimalComma(f, l)) {
        if (!comma_f) comma_f = f, comma_l = l;
        ++decimal_commas;
      } else if (parseDouble(f, l, v)) {
        ++numbers;
      }
    }
    if (fields >= 3 && decimal_commas > 0 && decimal_commas + numbers == fields)
      return Error{decimalCommaMessage(where, comma_f, comma_l)};
  } else {
    lay.delimiter = ' ';
  }
  std::vector<std::string> fields;
  std::vector<std::string> raw_fields;
  bool all_numbers = true;
  {
    FieldCursor cursor(first, last, lay.delimiter);
    const char *f, *l;
    double v;
    while (cursor.next(f, l)) {
      fields.emplace_back(f, l);
      if (!parseDouble(f, l, v)) {
        all_numbers = false;
        if (lay.delimiter != ',' && looksLikeDecimalComma(f, l))
          return Error{decimalCommaMessage(where, f, l)};
      }
    }
  }
  lay.columns = fields.size();
  std::vector<signed char> roles(fields.size(), kIgnored);
  if (all_numbers) {
    // No header: t x y z (extra columns ignored) or x y z.
    if (fields.size() < 3)
      return Error{where + " has " + std::to_string(fields.size()) +
                   " numbers; a recording without a header needs rows of t x y z or x y z"};
    const int offset = fields.size() >= 4 ? 1 : 0;
    if (offset) lay.time_column = 0, roles[0] = kTime;
    for (int a = 0; a < 3; ++a) {
      lay.axis_columns[a] = offset + a;
      roles[std::size_t(offset + a)] = static_cast<signed char>(kAxisX + a);
    }
    // Re-read this line as data.
    r.begin_ = line_begin;
    r.bytes_consumed_ = bytes_before;
    --r.line_number_;
    r.last_line_unterminated_ = false;
  } else {
    lay.has_header = true;
    for (std::size_t i = 0; i < fields.size(); ++i) {
      lay.column_names.push_back(lowerTrimmed(fields[i]));
      const ColumnRole role = roleOfColumn(lay.column_names.back());
      if (role == kIgnored) continue;
      for (std::size_t j = 0; j < i; ++j)
        if (roles[j] == role)
          return Error{where + ": columns " + std::to_string(j + 1) + " and " +
                       std::to_string(i + 1) + " both give " + kRoleNames[role] +
                       "; keep one of them"};
      roles[i] = role;
      if (role == kTime) lay.time_column = int(i), lay.raw_time_name = fields[i];
      if (role >= kAxisX && role <= kAxisZ) lay.axis_columns[role - kAxisX] = int(i);
      if (role == kTemperature) lay.temperature_column = int(i);
      if (role == kFlags) lay.flags_column = int(i);
      if (role >= kGyroX) {
        lay.gyro_columns[role - kGyroX] = int(i);
        gyroUnitFromName(fields[i], r.info_.gyro_units);
      }
    }
    if (lay.axis_columns[0] < 0 || lay.axis_columns[1] < 0 || lay.axis_columns[2] < 0) {
      std::string names;
      for (std::size_t i = 0; i < fields.size() && i < 8; ++i)
        names +=
            (i ? ", " : "") + quoteField(fields[i].data(), fields[i].data() + fields[i].size());
      if (fields.size() > 8) names += ", ...";
      return Error{where + " is a header without x, y and z columns (found " + names +
                   "); name the columns t,x,y,z (or ax,ay,az), or give rows of numbers only"};
    }
    // A semicolon file's first data row tells whether its numbers have decimal commas.
    if (lay.delimiter == ';') {
      const char* p = r.buffer_.get() + r.begin_;
      const char* end = r.buffer_.get() + r.end_;
      while (p < end) {
        const char* nl = static_cast<const char*>(std::memchr(p, '\n', std::size_t(end - p)));
        const char* line_end = nl ? nl : end;
        const char* q = skipBlanks(p, line_end);
        if (q < line_end && *q != '#') {
          FieldCursor cursor(q, line_end, ';');
          const char *f, *l;
          while (cursor.next(f, l))
            if (looksLikeDecimalComma(f, l))
              return Error{decimalCommaMessage(path + " (first data row)", f, l)};
          break;
        }
        if (!nl) break;
        p = nl + 1;
      }
    }
  }
  // Gyro columns: all three or none; parsed only when asked for (keep_gyroscope).
  const int gyro_named = (lay.gyro_columns[0] >= 0) + (lay.gyro_columns[1] >= 0) +
                         (lay.gyro_columns[2] >= 0);
  if (gyro_named != 0 && gyro_named != 3)
    return Error{where + " names " + std::to_string(gyro_named) +
                 " of the three gyroscope columns gx, gy, gz; give all three or none"};
  r.info_.has_gyroscope = gyro_named == 3;
  r.keep_gyro_ = r.info_.has_gyroscope && options.keep_gyroscope;
  if (!r.keep_gyro_)
    for (auto& role : roles)
      if (role >= kGyroX) role = kIgnored;
  // Roles up to the last column used; later columns are never parsed.
  std::size_t used = 0;
  for (std::size_t i = 0; i < roles.size(); ++i)
    if (roles[i] != kIgnored) used = i + 1;
  roles.resize(used);
  r.column_roles_ = std::move(roles);
  if (auto st = r.decideTime(options, where); !st) return st.error();

  r.info_.has_temperature = lay.temperature_column >= 0;
  // From 1973 on (10⁸ s), a time column is Unix time (UTC): `inspect` shows dates.
  if (lay.time_column >= 0) {
    const std::vector<double> t0 =
        leadingTimes(r.buffer_.get() + r.begin_, r.buffer_.get() + r.end_, lay, 1);
    if (!t0.empty()) r.info_.unix_time = t0.front() * lay.time_scale >= 1e8;
  }
  r.info_.description = lay.describe();
  r.counts_.bytes_read = r.bytes_consumed_;
  return owner;
}

RecordingReader::RecordingReader(std::unique_ptr<FormatReader> reader, std::string path)
    : reader_(std::move(reader)), path_(std::move(path)) {
  csv_ = dynamic_cast<const CsvReader*>(reader_.get());
}

RecordingReader::~RecordingReader() = default;

Result<RecordingReader> RecordingReader::open(const std::string& path,
                                              const ReaderOptions& options) {
  auto reader = openFormatReader(path, options);
  if (!reader) return reader.error();
  return RecordingReader(std::move(reader).value(), path);
}

bool RecordingReader::refill(Sample& s) {
  last_line_ = line();
  pos_ = 0;
  if (!reader_->readBlock(block_) || block_.empty()) {
    block_.clear();
    return false;
  }
  s = block_[pos_++];
  ++samples_;
  return true;
}

bool RecordingReader::nextBlock(std::vector<Sample>& out) {
  if (pos_ >= block_.size()) {
    last_line_ = line();
    pos_ = 0;
    block_.clear();
    if (!reader_->readBlock(block_) || block_.empty()) {
      block_.clear();
      return false;
    }
  }
  block_gyro_from_ = pos_;
  if (pos_ == 0) {
    out.swap(block_);
  } else {
    out.assign(block_.begin() + std::ptrdiff_t(pos_), block_.end());
  }
  samples_ += out.size();
  block_.clear();
  pos_ = 0;
  if (csv_ && !csv_->blockLines().empty()) last_line_ = csv_->blockLines().back();
  return true;
}

std::span<const std::array<float, 3>> RecordingReader::blockGyro() const {
  const auto all = reader_->gyro();
  if (all.empty() || block_gyro_from_ > all.size()) return {};
  return all.subspan(block_gyro_from_);
}

std::size_t RecordingReader::line() const {
  if (!csv_) return samples_;
  if (pos_ > 0 && pos_ <= csv_->blockLines().size()) return csv_->blockLines()[pos_ - 1];
  return last_line_;
}

std::size_t RecordingReader::malformedCount() const {
  return csv_ ? csv_->malformedCount() : std::size_t(counts().damaged_blocks);
}

const std::vector<MalformedRow>& RecordingReader::malformedRows() const {
  static const std::vector<MalformedRow> kNone;
  return csv_ ? csv_->malformedRows() : kNone;
}

bool RecordingReader::lastLineUnterminated() const {
  return csv_ ? csv_->lastLineUnterminated() : counts().truncated_tail;
}

const RecordingLayout& RecordingReader::layout() const {
  static const RecordingLayout kNone;
  return csv_ ? csv_->layout() : kNone;
}

}  // namespace icocal
