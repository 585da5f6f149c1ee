#include "core/files/gt3x_reader.hpp"

#include <zip.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string_view>

#include <fast_float/fast_float.h>

namespace icocal {

namespace {

constexpr std::uint8_t kSeparator = 0x1E;
constexpr std::uint8_t kActivity = 0x00;
constexpr std::uint8_t kEvent = 0x03;
constexpr std::uint8_t kMetadata = 0x06;
constexpr std::uint8_t kParameters = 0x15;
constexpr std::uint8_t kActivity2 = 0x1A;
// .NET ticks (100 ns since 0001-01-01) of the Unix epoch.
constexpr long long kTicksAtUnixEpoch = 621355968000000000LL;
// info.txt is a few hundred bytes; refuse to hold more than this.
constexpr zip_uint64_t kMaxInfoBytes = 1 << 20;

std::uint16_t u16(const unsigned char* p) {
  return std::uint16_t(p[0] | (p[1] << 8));
}
std::uint32_t u32(const unsigned char* p) {
  return std::uint32_t(p[0]) | (std::uint32_t(p[1]) << 8) | (std::uint32_t(p[2]) << 16) |
         (std::uint32_t(p[3]) << 24);
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\0'))
    s.remove_prefix(1);
  while (!s.empty() &&
         (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '\0'))
    s.remove_suffix(1);
  return s;
}

// A number written with a decimal point or comma, independent of the locale.
bool parseNumber(std::string_view s, double& v) {
  s = trim(s);
  if (s.empty() || s.size() > 64) return false;
  char tmp[65];
  std::size_t k = 0;
  for (char c : s) tmp[k++] = c == ',' ? '.' : c;
  const char* f = tmp;
  const char* l = tmp + k;
  if (*f == '+') ++f;
  auto r = fast_float::from_chars(f, l, v);
  return r.ec == std::errc() && r.ptr == l && std::isfinite(v);
}

bool parseTicks(std::string_view s, long long& ticks) {
  s = trim(s);
  if (s.empty() || s.size() > 19) return false;
  long long v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + (c - '0');
  }
  ticks = v;
  return true;
}

double ticksToSeconds(long long ticks) {
  return double(ticks - kTicksAtUnixEpoch) / 1e7;
}

// "02:00:00", "-05:00:00", "+05:30", "-04:00": seconds east of UTC.
bool parseTimeZone(std::string_view s, int& seconds) {
  s = trim(s);
  int sign = 1;
  if (!s.empty() && (s.front() == '-' || s.front() == '+')) {
    sign = s.front() == '-' ? -1 : 1;
    s.remove_prefix(1);
  }
  int parts[3] = {0, 0, 0};
  int count = 0;
  while (!s.empty() && count < 3) {
    std::size_t colon = s.find(':');
    std::string_view p = s.substr(0, colon);
    if (p.empty() || p.size() > 2) return false;
    int v = 0;
    for (char c : p) {
      if (c < '0' || c > '9') return false;
      v = v * 10 + (c - '0');
    }
    parts[count++] = v;
    if (colon == std::string_view::npos) break;
    s.remove_prefix(colon + 1);
  }
  if (count == 0 || parts[0] > 14 || parts[1] > 59 || parts[2] > 59) return false;
  seconds = sign * (parts[0] * 3600 + parts[1] * 60 + parts[2]);
  return true;
}

// ActiGraph's float encoding (PARAMETERS): bits 31..24 a signed exponent, 23..0 a signed
// fraction, value = fraction / 2^23 * 2^exponent.
double decodeParameterFloat(std::uint32_t v) {
  if (v == 0x007FFFFFu) return INFINITY;
  if (v == 0x00800000u) return -INFINITY;
  int exponent = std::int8_t(v >> 24);
  std::int32_t fraction = std::int32_t(v & 0x00FFFFFFu);
  if (fraction & 0x00800000) fraction -= 0x01000000;
  return std::ldexp(double(fraction) / double(1 << 23), exponent);
}

int signExtend12(unsigned v) {
  return v >= 2048 ? int(v) - 4096 : int(v);
}

std::string hex2(unsigned v) {
  static const char* d = "0123456789ABCDEF";
  return std::string{"0x"} + d[(v >> 4) & 15] + d[v & 15];
}

std::string zipErrorText(int code) {
  zip_error_t e;
  zip_error_init_with_code(&e, code);
  std::string s = zip_error_strerror(&e);
  zip_error_fini(&e);
  return s;
}

std::string deviceFromSerial(std::string_view serial) {
  if (serial.starts_with("NEO")) return "GT3X+";
  if (serial.starts_with("CLE")) return "wGT3X+";
  if (serial.starts_with("MOS")) return "wGT3X-BT";
  if (serial.starts_with("TAS")) return "GT9X Link";
  if (serial.starts_with("MRA")) return "ActiSleep+";
  return "";
}

}  // namespace

struct Gt3xReader::Zip {
  zip_t* archive = nullptr;
  zip_file_t* entry = nullptr;
  ~Zip() {
    if (entry) zip_fclose(entry);
    if (archive) zip_discard(archive);
  }
};

Gt3xReader::Gt3xReader() : zip_(std::make_unique<Zip>()) {}
Gt3xReader::~Gt3xReader() = default;

Result<std::unique_ptr<Gt3xReader>> Gt3xReader::open(const std::string& path) {
  int code = 0;
  zip_t* za = zip_open(path.c_str(), ZIP_RDONLY, &code);
  if (!za) {
    std::string why = zipErrorText(code);
    if (code == ZIP_ER_NOENT || code == ZIP_ER_OPEN || code == ZIP_ER_READ)
      return Error{"cannot open the .gt3x file " + path + ": " + why +
                   ". Check the path and that the file is readable."};
    return Error{path + " is not a readable .gt3x (ZIP) archive: " + why +
                 ". A .gt3x whose copy was cut short loses the ZIP directory at its end; copy "
                 "the file again from the device or from ActiLife."};
  }
  auto reader = std::unique_ptr<Gt3xReader>(new Gt3xReader());
  reader->zip_->archive = za;
  return start(std::move(reader), path);
}

Result<std::unique_ptr<Gt3xReader>> Gt3xReader::openMemory(std::span<const unsigned char> bytes,
                                                           const std::string& name) {
  zip_error_t err;
  zip_error_init(&err);
  zip_source_t* src = zip_source_buffer_create(bytes.data(), bytes.size(), 0, &err);
  if (!src) {
    std::string why = zip_error_strerror(&err);
    zip_error_fini(&err);
    return Error{name + ": " + why};
  }
  zip_t* za = zip_open_from_source(src, ZIP_RDONLY, &err);
  if (!za) {
    std::string why = zip_error_strerror(&err);
    zip_error_fini(&err);
    zip_source_free(src);
    return Error{name + " is not a readable .gt3x (ZIP) archive: " + why};
  }
  zip_error_fini(&err);
  auto reader = std::unique_ptr<Gt3xReader>(new Gt3xReader());
  reader->zip_->archive = za;
  return start(std::move(reader), name);
}

Result<std::unique_ptr<Gt3xReader>> Gt3xReader::start(std::unique_ptr<Gt3xReader> r,
                                                      const std::string& name) {
  r->info_.format = RecordingFormat::kGt3x;
  r->info_.axes_in_g = true;
  r->info_.unix_time = true;
  if (Status s = r->readInfo(name); !s) return s.error();

  zip_t* za = r->zip_->archive;
  zip_int64_t idx = zip_name_locate(za, "log.bin", ZIP_FL_NOCASE);
  if (idx < 0) {
    idx = zip_name_locate(za, "activity.bin", ZIP_FL_NOCASE);
    if (idx < 0)
      return Error{name +
                   " holds neither log.bin nor activity.bin: it is a ZIP archive but not "
                   "an ActiGraph .gt3x recording."};
    r->nhanes_ = true;
  }
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat_index(za, zip_uint64_t(idx), 0, &st) == 0 && (st.valid & ZIP_STAT_SIZE))
    r->counts_.total_bytes = st.size;
  r->zip_->entry = zip_fopen_index(za, zip_uint64_t(idx), 0);
  if (!r->zip_->entry)
    return Error{name + ": cannot read " + (r->nhanes_ ? "activity.bin" : "log.bin") + ": " +
                 zip_strerror(za) + "."};
  r->buf_.resize(kBufferBytes);

  if (r->nhanes_) {
    // The NHANES layout: 12-bit samples at 341 LSB/g from Start Date at Sample Rate.
    r->scale_ = 341.0;
    if (r->fs_ <= 0)
      return Error{name +
                   ": the NHANES-layout .gt3x has no usable 'Sample Rate' in info.txt, so "
                   "its samples have no times."};
    bool have_start = false;
    for (auto& [k, v] : r->info_.metadata)
      if (k == "Start Date") {
        long long ticks = 0;
        if (parseTicks(v, ticks) && ticks > kTicksAtUnixEpoch) {
          r->nhanes_start_ = ticksToSeconds(ticks) - r->utc_offset_s_;
          have_start = true;
        }
      }
    if (!have_start)
      return Error{name +
                   ": the NHANES-layout .gt3x has no usable 'Start Date' in info.txt, so "
                   "its samples have no times."};
  } else {
    if (Status s = r->prescan(name); !s) return s.error();
  }

  // What the file is, in one line.
  RecordingInfo& in = r->info_;
  if (in.range_g == INFINITY || !(in.range_g > 0)) in.range_g = std::round(2048.0 / r->scale_);
  if (r->fs_ > 0) in.rate_hz = r->fs_;
  in.units.sensitivity = 1.0;
  in.units.range_g = in.range_g;
  char line[256];
  std::snprintf(line, sizeof line, "ActiGraph %s .gt3x%s, %s, %g Hz ±%g g, %g LSB/g%s%s",
                in.device.empty() ? "?" : in.device.c_str(),
                r->nhanes_ ? " (NHANES layout, activity.bin)" : "",
                r->nhanes_ ? "12-bit stream" : "log.bin records", r->fs_, in.range_g, r->scale_,
                r->idle_sleep_enabled_ ? ", idle sleep on" : "", r->used_utc_ ? ", times UTC" : "");
  in.description = line;
  return r;
}

Status Gt3xReader::readInfo(const std::string& name) {
  zip_t* za = zip_->archive;
  zip_int64_t idx = zip_name_locate(za, "info.txt", ZIP_FL_NOCASE);
  std::string text;
  if (idx >= 0) {
    zip_file_t* f = zip_fopen_index(za, zip_uint64_t(idx), 0);
    if (f) {
      char chunk[4096];
      zip_int64_t got;
      while ((got = zip_fread(f, chunk, sizeof chunk)) > 0 && text.size() < kMaxInfoBytes)
        text.append(chunk, std::size_t(got));
      zip_fclose(f);
    }
  }
  std::string_view rest(text);
  if (rest.starts_with("\xEF\xBB\xBF")) rest.remove_prefix(3);
  std::string serial, device_type, firmware;
  double info_scale = 0, accel_max = 0;
  bool have_tz = false;
  while (!rest.empty()) {
    std::size_t nl = rest.find('\n');
    std::string_view ln = rest.substr(0, nl);
    rest.remove_prefix(nl == std::string_view::npos ? rest.size() : nl + 1);
    std::size_t colon = ln.find(':');
    if (colon == std::string_view::npos) continue;
    std::string_view key = trim(ln.substr(0, colon));
    std::string_view value = trim(ln.substr(colon + 1));
    if (key.empty()) continue;
    info_.metadata.emplace_back(std::string(key), std::string(value));
    double d = 0;
    if (key == "Serial Number")
      serial = value;
    else if (key == "Device Type")
      device_type = value;
    else if (key == "Firmware")
      firmware = value;
    else if (key == "Sample Rate" && parseNumber(value, d) && d > 0 && d <= 10000)
      fs_ = d;
    else if (key == "Acceleration Scale" && parseNumber(value, d) && d >= 1 && d <= 100000)
      info_scale = d;
    else if (key == "Acceleration Max" && parseNumber(value, d) && d > 0)
      accel_max = d;
    else if (key == "TimeZone") {
      int tz = 0;
      if (parseTimeZone(value, tz)) {
        utc_offset_s_ = tz;
        have_tz = true;
      }
    }
  }
  info_.serial = serial;
  info_.firmware = firmware;
  info_.device = device_type.empty() ? deviceFromSerial(serial) : device_type;
  if (have_tz) info_.utc_offset_s = utc_offset_s_;
  if (accel_max > 0) info_.range_g = accel_max;
  swap_axes_160_ = serial.starts_with("MOS") && firmware == "1.6.0";
  if (info_scale > 0)
    scale_ = info_scale;
  else
    scale_ = (serial.starts_with("NEO") || serial.starts_with("CLE")) ? 341.0 : 256.0;
  (void)name;
  return Ok{};
}

// Reads the records before the first data record (PARAMETERS, METADATA, EVENTs), so that the
// scale, rate and clock are known before any sample is delivered.
Status Gt3xReader::prescan(const std::string& name) {
  while (true) {
    Step s = nextRecord(nullptr, true);
    if (s == Step::kData || s == Step::kEnd) break;
  }
  if (!(scale_ > 0) || !std::isfinite(scale_))
    return Error{name + ": the accelerometer scale in the file is not a positive number."};
  if (used_utc_) {
    info_.utc_offset_s.reset();
    utc_offset_s_ = 0;
  }
  return Ok{};
}

bool Gt3xReader::ensure(std::size_t need) {
  if (end_ - pos_ >= need) return true;
  if (eof_) return false;
  if (pos_ > 0) {
    std::memmove(buf_.data(), buf_.data() + pos_, end_ - pos_);
    base_offset_ += pos_;
    end_ -= pos_;
    pos_ = 0;
  }
  while (end_ - pos_ < need && !eof_) {
    zip_int64_t got = zip_fread(zip_->entry, buf_.data() + end_, buf_.size() - end_);
    if (got > 0) {
      end_ += std::size_t(got);
      counts_.bytes_read = base_offset_ + end_;
    } else {
      eof_ = true;
      if (got < 0) {
        // Damage in the archive (a CRC that fails, deflate data cut short): what was read is
        // kept, the rest is lost, and says so.
        addDamaged({base_offset_ + end_, records_,
                    std::string(nhanes_ ? "activity.bin" : "log.bin") +
                        " cannot be read past this byte: " + zip_file_strerror(zip_->entry)});
        counts_.truncated_tail = true;
      }
    }
  }
  return end_ - pos_ >= need;
}

bool Gt3xReader::plausibleHeader(const unsigned char* h) const {
  if (h[0] != kSeparator || h[1] >= 0x20) return false;
  if (have_good_ts_) {
    // Records' times move forward, by up to months of idle sleep; allow a little back.
    std::int64_t d = std::int64_t(u32(h + 2)) - std::int64_t(last_good_ts_);
    if (d < -60 || d > 400LL * 86400) return false;
  }
  return true;
}

Gt3xReader::Step Gt3xReader::nextRecord(std::vector<Sample>* out, bool stop_before_data) {
  while (true) {
    if (!ensure(1)) return Step::kEnd;
    const unsigned char b = buf_[pos_];
    if (b != kSeparator) {
      if (b != 0 && !resyncing_) {
        addDamaged({offsetOf(pos_), records_,
                    "byte " + hex2(b) + " where a record (0x1E) should start; resynchronising"});
        ++damaged_since_;
        resyncing_ = true;
      }
      // Zero bytes between records are documented padding, not damage.
      ++pos_;
      continue;
    }
    if (!ensure(8)) {
      if (end_ - pos_ > 0) counts_.truncated_tail = true;
      pos_ = end_;
      return Step::kEnd;
    }
    const unsigned char* h = buf_.data() + pos_;
    if (resyncing_ && !plausibleHeader(h)) {
      ++pos_;
      continue;
    }
    const std::uint8_t type = h[1];
    const std::uint32_t ts = u32(h + 2);
    record_offset_ = offsetOf(pos_);
    const std::size_t n = u16(h + 6);
    if (!ensure(9 + n)) {
      // The record runs past the end of log.bin. A data record of the size the rate calls for
      // is the last one of a file cut short: it gives its whole samples (its checksum is lost,
      // the bytes present are as written). Anything else is a damaged size field (or a cut
      // inside some other record): counted, and the bytes after it are searched for records.
      h = buf_.data() + pos_;
      const std::size_t have = end_ - pos_ - 8;
      const bool data = (type == kActivity || type == kActivity2) && n > 1;
      const std::size_t expected = !(fs_ > 0)          ? 0
                                   : type == kActivity ? (std::size_t(fs_) * 36 + 7) / 8
                                                       : std::size_t(fs_) * 6;
      if (!resyncing_ && data && n == expected && plausibleHeader(h)) {
        if (stop_before_data) return Step::kData;  // left at pos_ for readBlock
        counts_.truncated_tail = true;
        ++records_;
        if (out) decodeActivity(type, ts, h + 8, have, *out);
        pos_ = end_;
        return Step::kData;
      }
      if (!resyncing_) {
        addDamaged({record_offset_, records_,
                    "record (type " + hex2(type) + ", " + std::to_string(n) +
                        " bytes) runs past the end of log.bin; resynchronising"});
        ++records_;
        ++damaged_since_;
        resyncing_ = true;
      }
      ++pos_;
      continue;
    }
    h = buf_.data() + pos_;  // ensure() may have moved the buffer
    unsigned char x = 0;
    for (std::size_t i = 0; i < 8 + n; ++i) x ^= h[i];
    if (std::uint8_t(~x) != h[8 + n]) {
      if (!resyncing_) {
        addDamaged({offsetOf(pos_), records_,
                    "checksum fails (record type " + hex2(type) + ", " + std::to_string(n) +
                        " bytes, time " + std::to_string(ts) + "); resynchronising"});
        ++records_;
        ++damaged_since_;
        resyncing_ = true;
      }
      ++pos_;
      continue;
    }
    const bool data = (type == kActivity || type == kActivity2) && n > 1;
    if (data && stop_before_data) return Step::kData;  // left at pos_ for readBlock
    resyncing_ = false;
    last_good_ts_ = ts;
    have_good_ts_ = true;
    ++records_;
    pos_ += 9 + n;
    handleRecord(type, ts, h + 8, n, out);
    if (data) return Step::kData;
    // The buffer holds at least this record until the next ensure(); nothing else to do.
    if (stop_before_data) continue;
    return Step::kOther;
  }
}

void Gt3xReader::handleRecord(std::uint8_t type, std::uint32_t ts, const unsigned char* p,
                              std::size_t n, std::vector<Sample>* out) {
  switch (type) {
    case kActivity:
    case kActivity2:
      if (n == 1) {
        // A USB-docking marker: the device was connected; no data until the next record.
        ++usb_markers_;
        usb_since_ = true;
      } else if (out) {
        decodeActivity(type, ts, p, n, *out);
      }
      break;
    case kEvent:
      if (n >= 1 && p[0] == 0x08) {
        asleep_ = true;
        slept_ = true;
      } else if (n >= 1 && p[0] == 0x09) {
        asleep_ = false;
      }
      break;
    case kParameters:
      for (std::size_t i = 0; i + 8 <= n; i += 8) {
        const std::uint16_t space = u16(p + i), key = u16(p + i + 2);
        const std::uint32_t value = u32(p + i + 4);
        if (space == 0 && key == 55) {
          double s = decodeParameterFloat(value);
          if (std::isfinite(s) && s >= 1 && s <= 100000)
            scale_ = s;  // else no accelerometer's: keep the last
        } else if (space == 1 && key == 2) {
          idle_sleep_enabled_ = (value & 0x4u) != 0;
        } else if (space == 1 && key == 10 && value > 0 && value <= 10000 && !(fs_ > 0)) {
          fs_ = double(value);
        }
      }
      break;
    case kMetadata: {
      std::string_view text(reinterpret_cast<const char*>(p), n);
      std::size_t log = text.find("LocalTimeLog");
      if (log != std::string_view::npos) {
        std::size_t k = text.find("UsedUtc", log);
        if (k != std::string_view::npos) {
          std::string_view after = text.substr(k + 7, 16);
          std::size_t t = after.find("true");
          std::size_t f = after.find("false");
          if (t != std::string_view::npos && (f == std::string_view::npos || t < f)) {
            if (have_prev_) {
              // Too late to change the clock of samples already delivered: say so.
              info_.metadata.emplace_back("warning",
                                          "a LocalTimeLog saying UsedUtc comes after the first "
                                          "samples; their times were read as local");
            } else {
              used_utc_ = true;
            }
          }
        }
      }
      break;
    }
    default:
      break;  // battery, lux, capsense, unknown types: not needed for calibration
  }
}

void Gt3xReader::decodeActivity(std::uint8_t type, std::uint32_t ts, const unsigned char* p,
                                std::size_t n, std::vector<Sample>& out) {
  if (have_prev_ && ts <= prev_ts_) {
    addDamaged({record_offset_, records_ - 1,
                "time does not move forward (" + std::to_string(ts) + " after " +
                    std::to_string(prev_ts_) + "); record skipped"});
    return;
  }
  const std::size_t count = type == kActivity ? (8 * n) / 36 : n / 6;
  if (count == 0) return;
  const double spacing = 1.0 / std::max(fs_ > 0 ? fs_ : double(count), double(count));
  const double t0 = double(ts) - utc_offset_s_;
  std::uint32_t flags0 = 0;
  if (have_prev_ && ts > prev_ts_ + 1) {
    std::string reason = slept_           ? "idle sleep"
                         : damaged_since_ ? "damaged record"
                         : usb_since_     ? "USB connection"
                                          : "records missing";
    addGap({last_t_, t0, reason});
    flags0 = kSampleSequenceGap;
  }
  slept_ = false;
  usb_since_ = false;
  damaged_since_ = 0;
  const double inv = 1.0 / scale_;
  const double range_counts = info_.range_g * scale_;
  const std::size_t first = out.size();
  out.resize(first + count);
  Sample* s = out.data() + first;
  // Sample i from counts in the record's axes: the swap of swap_axes_160_, g, flags.
  auto emit = [&](std::size_t i, int xs, int ys, int zs, bool saturated) {
    if (swap_axes_160_) {
      const int x_true = ys, y_true = -xs;
      xs = x_true;
      ys = y_true;
    }
    Sample& o = s[i];
    o.t = t0 + double(i) * spacing;
    o.axes = {xs * inv, ys * inv, zs * inv};
    o.temperature = NAN;
    o.flags = 0;
    if (saturated) o.flags |= kSampleSaturated;
  };
  if (type == kActivity) {
    for (std::size_t i = 0; i < count; ++i) {
      int v[3];
      const std::size_t bit = 36 * i;
      for (int j = 0; j < 3; ++j) {
        const std::size_t o = bit + 12 * std::size_t(j);
        const unsigned char* q = p + (o >> 3);
        unsigned raw = (o & 7) == 0 ? (unsigned(q[0]) << 4) | (q[1] >> 4)
                                    : (unsigned(q[0] & 0x0F) << 8) | q[1];
        v[j] = signExtend12(raw);
      }
      bool saturated = false;
      for (int j = 0; j < 3; ++j) saturated |= v[j] == 2047 || v[j] == -2048;
      emit(i, v[1], v[0], v[2], saturated);  // stored Y, X, Z
    }
  } else {
    for (std::size_t i = 0; i < count; ++i) {
      const unsigned char* q = p + 6 * i;
      const int xs = std::int16_t(u16(q)), ys = std::int16_t(u16(q + 2)),
                zs = std::int16_t(u16(q + 4));
      emit(i, xs, ys, zs,
           std::abs(xs) >= range_counts || std::abs(ys) >= range_counts ||
               std::abs(zs) >= range_counts);
    }
  }
  s[0].flags |= flags0;
  have_prev_ = true;
  prev_ts_ = ts;
  last_t_ = s[count - 1].t;
  counts_.samples += count;
}

bool Gt3xReader::readNhanes(std::vector<Sample>& out) {
  // Two samples are 9 bytes; decode up to 4096 samples per block.
  constexpr std::size_t kPairs = 2048;
  const std::size_t want = 9 * kPairs;
  ensure(want);
  const std::size_t avail = end_ - pos_;
  std::size_t pairs = std::min(avail / 9, kPairs);
  std::size_t count = pairs * 2;
  // At the end, a lone sample takes 4.5 bytes (5 with its padding nibble).
  const bool tail = eof_ && avail < want && avail % 9 >= 5;
  if (tail) ++count;
  if (count == 0) {
    if (avail > 0) counts_.truncated_tail = true;
    pos_ = end_;
    return false;
  }
  const unsigned char* p = buf_.data() + pos_;
  const double inv = 1.0 / scale_;
  const double dt = 1.0 / fs_;
  out.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    int v[3];
    const std::size_t bit = 36 * i;
    for (int j = 0; j < 3; ++j) {
      const std::size_t o = bit + 12 * std::size_t(j);
      const unsigned char* q = p + (o >> 3);
      unsigned raw =
          (o & 7) == 0 ? (unsigned(q[0]) << 4) | (q[1] >> 4) : (unsigned(q[0] & 0x0F) << 8) | q[1];
      v[j] = signExtend12(raw);
    }
    Sample& o = out[i];
    o.t = nhanes_start_ + double(nhanes_index_ + i) * dt;
    o.axes = {v[1] * inv, v[0] * inv, v[2] * inv};
    o.temperature = NAN;
    o.flags = 0;
    for (int j = 0; j < 3; ++j)
      if (v[j] >= 2046 || v[j] <= -2046) o.flags |= kSampleSaturated;
  }
  pos_ += tail ? avail : pairs * 9;
  if (tail && avail % 9 > 5) counts_.truncated_tail = true;
  nhanes_index_ += count;
  counts_.samples += count;
  return true;
}

bool Gt3xReader::readBlock(std::vector<Sample>& out) {
  out.clear();
  if (nhanes_) return readNhanes(out);
  // A few hundred records' worth of samples per call.
  constexpr std::size_t kTarget = 2048;
  while (out.size() < kTarget) {
    if (nextRecord(&out, false) == Step::kEnd) break;
  }
  return !out.empty();
}

}  // namespace icocal
