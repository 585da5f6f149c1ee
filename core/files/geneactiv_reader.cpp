#include "core/files/geneactiv_reader.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include <fast_float/fast_float.h>

namespace icocal {

namespace {

constexpr std::string_view kRecordedData = "Recorded Data";
constexpr std::size_t kDataChars = 12 * GeneActivReader::kSamplesPerPage;  // 3600
// The header is 59 lines; free text can add some, but not thousands.
constexpr int kMaxHeaderLines = 5000;

std::string_view trim(std::string_view s) {
  auto junk = [](char c) { return c == ' ' || c == '\t' || c == '\0' || c == '\r'; };
  while (!s.empty() && junk(s.front())) s.remove_prefix(1);
  while (!s.empty() && junk(s.back())) s.remove_suffix(1);
  return s;
}

bool parseInt(std::string_view s, long long& v) {
  s = trim(s);
  if (s.empty() || s.size() > 18) return false;
  bool neg = false;
  if (s.front() == '-' || s.front() == '+') {
    neg = s.front() == '-';
    s.remove_prefix(1);
  }
  if (s.empty()) return false;
  long long r = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    r = r * 10 + (c - '0');
  }
  v = neg ? -r : r;
  return true;
}

bool parseDouble(std::string_view s, double& v) {
  s = trim(s);
  if (s.empty()) return false;
  const char* f = s.data();
  const char* l = s.data() + s.size();
  if (*f == '+') ++f;
  auto r = fast_float::from_chars(f, l, v);
  return r.ec == std::errc() && std::isfinite(v);  // a unit may follow ("85.7 Hz")
}

// Days since 1970-01-01 of a proleptic Gregorian date (Hinnant's civil-from-days inverse).
long long daysFromCivil(long long y, unsigned m, unsigned d) {
  y -= m <= 2;
  const long long era = (y >= 0 ? y : y - 399) / 400;
  const unsigned yoe = unsigned(y - era * 400);
  const unsigned doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + (long long)doe - 719468;
}

// "YYYY-MM-DD HH:MM:SS:mmm" (milliseconds after a colon; '.' accepted too), as seconds since
// 1970 on the same wall clock.
bool parseTime(std::string_view s, double& t) {
  s = trim(s);
  int v[7] = {0, 0, 0, 0, 0, 0, 0};
  int field = 0;
  int digits = 0;
  int ms_digits = 0;
  for (char c : s) {
    if (c >= '0' && c <= '9') {
      if (field == 6) {
        if (ms_digits < 3) v[6] = v[6] * 10 + (c - '0');
        ++ms_digits;
      } else {
        if (++digits > (field == 0 ? 4 : 2)) return false;
        v[field] = v[field] * 10 + (c - '0');
      }
    } else if ((c == '-' && field < 2) || (c == ' ' && field == 2) ||
               (c == ':' && field >= 3 && field <= 5) || (c == '.' && field == 5)) {
      if (digits == 0) return false;
      ++field;
      digits = 0;
    } else {
      return false;
    }
  }
  if (field < 5 || (field == 5 && digits == 0)) return false;
  while (ms_digits > 0 && ms_digits < 3) {
    v[6] *= 10;
    ++ms_digits;
  }
  if (v[0] < 1970 || v[0] > 9999 || v[1] < 1 || v[1] > 12 || v[2] < 1 || v[2] > 31 || v[3] > 23 ||
      v[4] > 59 || v[5] > 60)
    return false;
  const long long days = daysFromCivil(v[0], unsigned(v[1]), unsigned(v[2]));
  t = double(days * 86400 + v[3] * 3600 + v[4] * 60 + v[5]) + v[6] / 1000.0;
  return true;
}

// "GMT +01:00", "GMT -04:00", "GMT +05:30", "GMT": seconds east of UTC.
bool parseTimeZone(std::string_view s, int& seconds) {
  s = trim(s);
  if (s.starts_with("GMT") || s.starts_with("UTC")) s.remove_prefix(3);
  s = trim(s);
  if (s.empty()) {
    seconds = 0;
    return true;
  }
  int sign = 1;
  if (s.front() == '+' || s.front() == '-') {
    sign = s.front() == '-' ? -1 : 1;
    s.remove_prefix(1);
  } else {
    return false;
  }
  std::size_t colon = s.find(':');
  long long h = 0, m = 0;
  if (!parseInt(s.substr(0, colon), h)) return false;
  if (colon != std::string_view::npos && !parseInt(s.substr(colon + 1), m)) return false;
  if (h < 0 || h > 14 || m < 0 || m > 59) return false;
  seconds = sign * int(h * 3600 + m * 60);
  return true;
}

struct HexTable {
  signed char v[256];
  constexpr HexTable() : v{} {
    for (int i = 0; i < 256; ++i) v[i] = -1;
    for (int i = 0; i < 10; ++i) v['0' + i] = static_cast<signed char>(i);
    for (int i = 0; i < 6; ++i) {
      v['A' + i] = static_cast<signed char>(10 + i);
      v['a' + i] = static_cast<signed char>(10 + i);
    }
  }
};
constexpr HexTable kHex;

}  // namespace

double GeneActivReader::exactRate(double written) {
  if (!(written > 0) || !std::isfinite(written)) return written;
  const double k = std::round(600.0 / written);
  if (k < 1 || k > 60000) return written;
  const double r = 600.0 / k;
  // Equal to what is written at its one decimal: the device writes 600/k rounded.
  if (std::round(r * 10.0) == std::round(written * 10.0) &&
      std::abs(written * 10.0 - std::round(written * 10.0)) < 1e-6)
    return r;
  return written;
}

GeneActivReader::~GeneActivReader() {
  if (file_) std::fclose(file_);
}

Result<std::unique_ptr<GeneActivReader>> GeneActivReader::open(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f)
    return Error{"cannot open the GENEActiv file " + path + ": " + std::strerror(errno) +
                 ". Check the path and that the file is readable."};
  auto r = std::unique_ptr<GeneActivReader>(new GeneActivReader());
  r->file_ = f;
  if (std::fseek(f, 0, SEEK_END) == 0) {
    long size = std::ftell(f);
    if (size > 0) r->counts_.total_bytes = std::uint64_t(size);
    std::fseek(f, 0, SEEK_SET);
  }
  return start(std::move(r), path);
}

Result<std::unique_ptr<GeneActivReader>> GeneActivReader::openMemory(
    std::span<const unsigned char> bytes, const std::string& name) {
  if (bytes.empty()) return Error{name + " is empty: it is not a GENEActiv .bin file."};
  std::FILE* f = fmemopen(const_cast<unsigned char*>(bytes.data()), bytes.size(), "rb");
  if (!f) return Error{name + ": " + std::strerror(errno)};
  auto r = std::unique_ptr<GeneActivReader>(new GeneActivReader());
  r->file_ = f;
  r->counts_.total_bytes = bytes.size();
  return start(std::move(r), name);
}

Result<std::unique_ptr<GeneActivReader>> GeneActivReader::start(std::unique_ptr<GeneActivReader> r,
                                                                const std::string& name) {
  r->buf_.resize(kBufferBytes);
  r->info_.format = RecordingFormat::kGeneActivBin;
  r->info_.axes_in_g = true;
  r->info_.unix_time = true;
  r->info_.has_temperature = true;
  if (Status s = r->readHeader(name); !s) return s.error();
  return r;
}

bool GeneActivReader::nextLine(std::string_view& line) {
  line_overlong_ = false;
  line_unterminated_ = false;
  while (true) {
    const char* b = buf_.data() + pos_;
    const void* nl = std::memchr(b, '\n', end_ - pos_);
    if (nl) {
      const std::size_t len = std::size_t(static_cast<const char*>(nl) - b);
      line_offset_ = base_offset_ + pos_;
      line = std::string_view(b, len);
      pos_ += len + 1;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      return true;
    }
    if (eof_) {
      if (pos_ == end_) return false;
      line_offset_ = base_offset_ + pos_;
      line = std::string_view(b, end_ - pos_);
      pos_ = end_;
      line_unterminated_ = true;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      return true;
    }
    if (pos_ == 0 && end_ == buf_.size()) {
      // A line longer than the buffer: return its start, drop the rest up to the newline.
      line_offset_ = base_offset_;
      line_overlong_ = true;
      std::size_t skipped = end_;
      while (true) {
        std::size_t got = std::fread(buf_.data(), 1, buf_.size(), file_);
        counts_.bytes_read += got;
        if (got == 0) {
          eof_ = true;
          base_offset_ += skipped;
          pos_ = end_ = 0;
          break;
        }
        const void* q = std::memchr(buf_.data(), '\n', got);
        if (q) {
          const std::size_t at = std::size_t(static_cast<const char*>(q) - buf_.data()) + 1;
          base_offset_ += skipped;
          pos_ = at;
          end_ = got;
          break;
        }
        skipped += got;
      }
      line = std::string_view();  // nothing usable
      return true;
    }
    if (pos_ > 0) {
      std::memmove(buf_.data(), buf_.data() + pos_, end_ - pos_);
      base_offset_ += pos_;
      end_ -= pos_;
      pos_ = 0;
    }
    std::size_t got = std::fread(buf_.data() + end_, 1, buf_.size() - end_, file_);
    if (got == 0) {
      eof_ = true;
      if (std::ferror(file_))
        read_error_ = Error{std::string("reading failed: ") + std::strerror(errno)};
    }
    end_ += got;
    counts_.bytes_read += got;
  }
}

Status GeneActivReader::readHeader(const std::string& name) {
  std::string section;
  std::string serial, type, model, firmware;
  bool have_cal[6] = {false, false, false, false, false, false};
  bool have_tz = false;
  bool saw_identity = false;
  std::string_view line;
  int lines = 0;
  while (nextLine(line)) {
    if (++lines > kMaxHeaderLines) break;
    std::string_view t = trim(line);
    if (t == kRecordedData) {
      page_pending_ = true;
      page_offset_ = line_offset_;
      break;
    }
    if (t.empty()) continue;
    std::size_t colon = t.find(':');
    if (colon == std::string_view::npos) {
      section = std::string(t);
      if (section == "Device Identity") saw_identity = true;
      continue;
    }
    std::string_view key = trim(t.substr(0, colon));
    std::string_view value = trim(t.substr(colon + 1));
    info_.metadata.emplace_back(std::string(key), std::string(value));
    long long iv = 0;
    double dv = 0;
    if (section == "Calibration Data") {
      static constexpr std::string_view kKeys[6] = {"x gain",   "x offset", "y gain",
                                                    "y offset", "z gain",   "z offset"};
      for (int k = 0; k < 6; ++k)
        if (key == kKeys[k] && parseInt(value, iv) && iv > -1000000 && iv < 1000000) {
          (k % 2 == 0 ? gain_ : offset_)[std::size_t(k / 2)] = int(iv);
          have_cal[k] = true;
        }
    } else if (key == "Device Unique Serial Code" && serial.empty()) {
      serial = value;
    } else if (key == "Device Type") {
      type = value;
    } else if (key == "Device Model") {
      model = value;
    } else if (key == "Device Firmware Version") {
      firmware = value;
    } else if (key == "Measurement Frequency" && parseDouble(value, dv) && dv >= 0.1 &&
               dv <= 10000) {
      header_rate_ = exactRate(dv);
    } else if (key == "Accelerometer Range") {
      // "-8 to 8"
      std::size_t to = value.find("to");
      if (to != std::string_view::npos && parseDouble(value.substr(to + 2), dv) && dv > 0)
        info_.range_g = dv;
    } else if (key == "Time Zone") {
      int tz = 0;
      if (parseTimeZone(value, tz)) {
        utc_offset_s_ = tz;
        have_tz = true;
      }
    }
  }
  if (!saw_identity)
    return Error{name + " does not start with a GENEActiv 'Device Identity' header."};
  static constexpr const char* kNames[6] = {"x gain",   "x offset", "y gain",
                                            "y offset", "z gain",   "z offset"};
  for (int k = 0; k < 6; ++k)
    if (!have_cal[k] || (k % 2 == 0 && gain_[std::size_t(k / 2)] == 0))
      return Error{name + ": the GENEActiv header's 'Calibration Data' has no usable '" +
                   kNames[k] +
                   "' (an integer, non-zero for a gain), so counts cannot be turned into g. "
                   "Extract the file again with the GENEActiv software."};
  info_.serial = serial;
  info_.firmware = firmware;
  info_.device = (type.empty() ? std::string("GENEActiv") : type) +
                 (model.empty() ? std::string() : " " + model);
  if (have_tz) info_.utc_offset_s = utc_offset_s_;
  if (header_rate_ > 0) info_.rate_hz = header_rate_;
  char text[200];
  std::snprintf(text, sizeof text, "%s .bin, %.6g Hz%s ±%g g, page-anchored times%s",
                info_.device.c_str(), header_rate_,
                std::abs(header_rate_ - std::round(header_rate_)) > 1e-9 ? " (exact ratio)" : "",
                info_.range_g, have_tz ? "" : ", no time zone: local time as written");
  info_.description = text;
  info_.units.range_g = info_.range_g;
  return Ok{};
}

void GeneActivReader::readPage(std::vector<Sample>& out) {
  const std::uint64_t offset = page_offset_;
  const std::uint64_t index = page_index_++;
  auto damaged = [&](std::string reason) {
    addDamaged({offset, index, std::move(reason)});
    ++damaged_since_;
  };
  long long seq = -1;
  bool have_seq = false, have_time = false, have_rate = false;
  double page_local = 0, rate = 0;
  float temperature = NAN;
  std::string_view line;
  std::string_view data;
  bool have_data = false;
  for (int k = 0; k < 12; ++k) {
    if (!nextLine(line)) {
      counts_.truncated_tail = true;  // the file ends inside a page header
      return;
    }
    if (line_overlong_) {
      damaged("a line of the page is longer than " + std::to_string(kBufferBytes) + " bytes");
      return;
    }
    std::string_view t = trim(line);
    if (t == kRecordedData) {
      damaged("page cut short: a new 'Recorded Data' before its data line");
      page_pending_ = true;
      page_offset_ = line_offset_;
      return;
    }
    std::size_t colon = t.find(':');
    if (colon == std::string_view::npos) {
      data = t;
      have_data = true;
      break;
    }
    std::string_view key = trim(t.substr(0, colon));
    std::string_view value = trim(t.substr(colon + 1));
    double dv = 0;
    if (key == "Sequence Number") {
      have_seq = parseInt(value, seq) && seq >= 0;
    } else if (key == "Page Time") {
      have_time = parseTime(value, page_local);
    } else if (key == "Temperature") {
      if (parseDouble(value, dv) && dv > -60 && dv < 120) temperature = float(dv);
    } else if (key == "Measurement Frequency") {
      have_rate = parseDouble(value, dv) && dv >= 0.1 && dv <= 10000;
      if (have_rate) rate = exactRate(dv);
    }
  }
  if (!have_data) {
    damaged("no data line within 12 lines of 'Recorded Data'");
    return;
  }
  const bool cut = line_unterminated_ && data.size() < kDataChars;
  if (cut && (!have_time || !have_seq)) {
    counts_.truncated_tail = true;  // the file ends inside the page's header lines
    return;
  }
  if (data.size() != kDataChars && !cut) {
    damaged("data line has " + std::to_string(data.size()) + " characters, not 3600");
    return;
  }
  const std::size_t count = data.size() / 12;
  for (std::size_t i = 0; i < count * 12; ++i)
    if (kHex.v[static_cast<unsigned char>(data[i])] < 0) {
      damaged("data line: character " + std::to_string(i + 1) + " is not a hex digit");
      return;
    }
  if (!have_time) {
    damaged("Page Time missing or not a date and time");
    return;
  }
  if (!have_seq) {
    damaged("Sequence Number missing or not a number");
    return;
  }
  if (!have_rate) {
    if (header_rate_ > 0) {
      rate = header_rate_;
    } else {
      damaged("Measurement Frequency missing, in the page and the header");
      return;
    }
  }
  if (have_prev_ && seq <= prev_seq_) {
    damaged("sequence number " + std::to_string(seq) + " does not follow " +
            std::to_string(prev_seq_));
    return;
  }
  if (cut) counts_.truncated_tail = true;
  if (count == 0) return;

  // Timing: page-anchored, gaps reported, never running back.
  const double page_t = page_local - utc_offset_s_;
  double t0 = page_t;
  std::uint32_t flags0 = 0;
  if (have_prev_) {
    const double predicted = prev_page_t_ + kSamplesPerPage / prev_rate_;
    if (page_t < last_t_ + 0.5 / rate) {
      t0 = predicted;
      ++steps_back_;
    } else if (page_t - predicted > 1.0 / rate) {
      std::string reason;
      if (damaged_since_ > 0)
        reason = "damaged page";
      else if (seq != prev_seq_ + 1)
        reason = "sequence jumps from " + std::to_string(prev_seq_) + " to " + std::to_string(seq);
      else {
        char b[96];
        std::snprintf(b, sizeof b, "page time %.3f s later than the previous page predicts",
                      page_t - predicted);
        reason = b;
      }
      addGap({last_t_, page_t, std::move(reason)});
      flags0 = kSampleSequenceGap;
    } else if (damaged_since_ > 0 || seq != prev_seq_ + 1) {
      // Pages are missing but the clock does not show it: still a gap in the data.
      addGap({last_t_, page_t, damaged_since_ > 0 ? "damaged page" : "sequence jumps"});
      flags0 = kSampleSequenceGap;
    }
  }
  damaged_since_ = 0;
  const double dt = 1.0 / rate;
  const double inv_gain[3] = {1.0 / gain_[0], 1.0 / gain_[1], 1.0 / gain_[2]};
  const std::size_t first = out.size();
  out.resize(first + count);
  const unsigned char* q = reinterpret_cast<const unsigned char*>(data.data());
  for (std::size_t i = 0; i < count; ++i, q += 12) {
    Sample& s = out[first + i];
    s.flags = 0;
    for (int a = 0; a < 3; ++a) {
      const unsigned raw = unsigned(kHex.v[q[3 * a]]) << 8 | unsigned(kHex.v[q[3 * a + 1]]) << 4 |
                           unsigned(kHex.v[q[3 * a + 2]]);
      const int c = raw >= 2048 ? int(raw) - 4096 : int(raw);
      if (c == 2047 || c == -2048) s.flags |= kSampleSaturated;
      s.axes[std::size_t(a)] = (c * 100.0 - offset_[std::size_t(a)]) * inv_gain[a];
    }
    s.t = t0 + double(i) * dt;
    s.temperature = temperature;
  }
  out[first].flags |= flags0;
  noteTemperature(temperature);
  have_prev_ = true;
  prev_seq_ = seq;
  prev_page_t_ = t0;
  prev_rate_ = rate;
  last_rate_ = rate;
  last_t_ = out.back().t;
  counts_.samples += count;
}

bool GeneActivReader::readBlock(std::vector<Sample>& out) {
  out.clear();
  std::string_view line;
  while (out.empty()) {
    if (!page_pending_) {
      // Resynchronise: skip to the next `Recorded Data` line.
      bool found = false;
      std::uint64_t junk = 0, junk_offset = 0;
      while (nextLine(line)) {
        std::string_view t = trim(line);
        if (t == kRecordedData) {
          found = true;
          page_offset_ = line_offset_;
          break;
        }
        if (!t.empty() && junk++ == 0) junk_offset = line_offset_;
      }
      if (junk > 0) {
        addDamaged({junk_offset, page_index_,
                    std::to_string(junk) + " line(s) that belong to no page (no 'Recorded Data' "
                                           "before them)"});
        ++damaged_since_;
      }
      if (!found) return false;
    }
    page_pending_ = false;
    readPage(out);
    if (out.empty() && eof_ && pos_ == end_ && !page_pending_) return false;
  }
  return true;
}

}  // namespace icocal
