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
};

constexpr const char* kRoleNames[] = {"?", "t", "x", "y", "z", "temperature", "flags"};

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
      : p_(first), last_(last), comma_(delimiter == ',') {}

  // Next field into [f, l); false when the line has no more fields.
  bool next(const char*& f, const char*& l) {
    if (comma_) {
      if (done_) return false;
      const char* stop = static_cast<const char*>(std::memchr(p_, ',', size_t(last_ - p_)));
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
  };
  for (const auto& [n, role] : kNames)
    if (name == n) return role;
  return kIgnored;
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
  s += delimiter == ',' ? " (comma-separated" : " (whitespace-separated";
  if (time_column < 0) s += "; t = row index";
  return s + ")";
}

RecordingReader::RecordingReader(RecordingReader&& o) noexcept {
  *this = std::move(o);
}

RecordingReader& RecordingReader::operator=(RecordingReader&& o) noexcept {
  if (this == &o) return *this;
  if (owns_fd_ && fd_ >= 0) ::close(fd_);
  path_ = std::move(o.path_);
  fd_ = o.fd_;
  owns_fd_ = o.owns_fd_;
  o.fd_ = -1;
  o.owns_fd_ = false;
  buffer_ = std::move(o.buffer_);
  begin_ = o.begin_;
  end_ = o.end_;
  eof_ = o.eof_;
  layout_ = std::move(o.layout_);
  column_roles_ = std::move(o.column_roles_);
  line_number_ = o.line_number_;
  data_rows_ = o.data_rows_;
  samples_ = o.samples_;
  malformed_count_ = o.malformed_count_;
  malformed_ = std::move(o.malformed_);
  bytes_consumed_ = o.bytes_consumed_;
  total_bytes_ = o.total_bytes_;
  last_line_unterminated_ = o.last_line_unterminated_;
  line_overlong_ = o.line_overlong_;
  read_error_ = std::move(o.read_error_);
  return *this;
}

RecordingReader::~RecordingReader() {
  if (owns_fd_ && fd_ >= 0) ::close(fd_);
}

bool RecordingReader::fill() {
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

bool RecordingReader::nextLine(const char*& first, const char*& last) {
  for (;;) {
    const char* base = buffer_.get();
    const void* nl = std::memchr(base + begin_, '\n', end_ - begin_);
    if (nl != nullptr || (eof_ && begin_ < end_)) {
      const std::size_t stop = nl ? std::size_t(static_cast<const char*>(nl) - base) : end_;
      first = base + begin_;
      last = base + stop;
      const std::size_t next_begin = nl ? stop + 1 : stop;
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
      bytes_consumed_ += end_;
      end_ = 0;
      line_overlong_ = true;
    }
    if (!fill()) return false;
  }
}

void RecordingReader::addMalformed(std::string reason) {
  ++malformed_count_;
  if (malformed_.size() < kKeptMalformedRows)
    malformed_.push_back(MalformedRow{line_number_, std::move(reason)});
}

bool RecordingReader::parseRow(const char* first, const char* last, Sample& s,
                               std::string& reason) {
  FieldCursor cursor(first, last, layout_.delimiter);
  double values[7] = {0.0, double(data_rows_ - 1), 0.0, 0.0, 0.0, NAN, 0.0};  // by ColumnRole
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
    if (f == l) {
      if (role == kTemperature) continue;  // an empty temperature is unknown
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
      return false;
    }
    if (!std::isfinite(v) && !(role == kTemperature && std::isnan(v))) {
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
  s.t = values[kTime];
  s.axes = {values[kAxisX], values[kAxisY], values[kAxisZ]};
  s.temperature = static_cast<float>(values[kTemperature]);
  s.flags = flags;
  return true;
}

bool RecordingReader::next(Sample& s) {
  const char *first, *last;
  std::string reason;
  while (nextLine(first, last)) {
    const char* p = skipBlanks(first, last);
    if (p == last || *p == '#') continue;
    ++data_rows_;
    if (parseRow(p, last, s, reason)) {
      ++samples_;
      return true;
    }
    addMalformed(std::move(reason));
  }
  return false;
}

Result<RecordingReader> RecordingReader::open(const std::string& path) {
  RecordingReader r;
  r.path_ = path;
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
      if (S_ISREG(st.st_mode)) r.total_bytes_ = std::uint64_t(st.st_size);
    }
  }
  r.buffer_.reset(new char[kBufferBytes]);

  // The first line that is neither blank nor a comment decides the layout.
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
    if (p == last || *p == '#') continue;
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
  lay.delimiter = std::memchr(first, ',', std::size_t(last - first)) ? ',' : ' ';
  std::vector<std::string> fields;
  bool all_numbers = true;
  {
    FieldCursor cursor(first, last, lay.delimiter);
    const char *f, *l;
    double v;
    while (cursor.next(f, l)) {
      fields.emplace_back(f, l);
      if (!parseDouble(f, l, v)) all_numbers = false;
    }
  }
  lay.columns = fields.size();
  std::vector<signed char> roles(fields.size(), kIgnored);
  const std::string where = path + " line " + std::to_string(r.line_number_);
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
      if (role == kTime) lay.time_column = int(i);
      if (role >= kAxisX && role <= kAxisZ) lay.axis_columns[role - kAxisX] = int(i);
      if (role == kTemperature) lay.temperature_column = int(i);
      if (role == kFlags) lay.flags_column = int(i);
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
  }
  // Roles up to the last column used; later columns are never parsed.
  std::size_t used = 0;
  for (std::size_t i = 0; i < roles.size(); ++i)
    if (roles[i] != kIgnored) used = i + 1;
  roles.resize(used);
  r.column_roles_ = std::move(roles);
  return r;
}

}  // namespace icocal
