#include "core/files/cwa_reader.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "core/files/cwa_format.hpp"

namespace icocal {

namespace {

std::string hex(unsigned v, int digits) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%0*X", digits, v);
  return buf;
}

std::string layoutName(std::uint8_t layout) {
  switch (layout) {
    case cwa::kAx3Packed:
      return "packed 10-bit";
    case cwa::kAccelInt16:
      return "int16 accelerometer";
    case cwa::kGyroAccelInt16:
      return "int16 accelerometer + gyroscope";
    case cwa::kGyroAccelMagInt16:
      return "int16 accelerometer + gyroscope + magnetometer";
    default:
      return "layout " + hex(layout, 2);
  }
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// Sign-extends the 10-bit field of w that starts at bit `lsb`.
inline std::int32_t field10(std::uint32_t w, int lsb) {
  return std::int32_t(w << (22 - lsb)) >> 22;
}

// A sample is flagged saturated when an axis is within 0.1 % of the largest value the block
// can hold at its range (ggirread_ax6_testfile.cwa: 32767, 32766, 32753, −32767 at ±16 g).
constexpr double kSaturation = 0.999;

}  // namespace

Result<std::unique_ptr<CwaReader>> CwaReader::open(const std::string& path,
                                                   const ReaderOptions& options) {
  std::unique_ptr<CwaReader> r(new CwaReader());
  r->path_ = path;
  r->options_ = options;
  r->fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (r->fd_ < 0)
    return Error{"cannot open " + path + ": " + std::strerror(errno) +
                 " (check the path and that you may read it)"};
  struct stat st {};
  if (::fstat(r->fd_, &st) == 0 && S_ISREG(st.st_mode))
    r->counts_.total_bytes = std::uint64_t(st.st_size);
  // A small file needs no more than its size (at least the header and two blocks, so that a
  // file still being written is read the same way); a large one or a pipe gets kChunkBytes.
  const std::uint64_t total = r->counts_.total_bytes;
  r->chunk_.resize(total == 0 ? kChunkBytes
                              : std::size_t(std::clamp<std::uint64_t>(
                                    total, cwa::kHeaderBytes + 2 * cwa::kBlockBytes, kChunkBytes)));
  if (!r->refill() && r->read_error_) return *r->read_error_;
  const std::size_t have = r->chunk_end_;
  const unsigned char* h = r->chunk_.data();
  if (have < 4 || h[0] != 'M' || h[1] != 'D' || cwa::readU16(h + 2) != cwa::kHeaderPacketLength)
    return Error{path +
                 " is not an Axivity .cwa file: it does not start with the 1024-byte \"MD\" "
                 "header. Give the .cwa file as the device wrote it."};
  if (have < cwa::kHeaderBytes)
    return Error{path + ": the .cwa header is cut short (" + std::to_string(have) +
                 " of 1024 bytes), so the file was not copied completely. Copy it from the "
                 "device again."};

  RecordingInfo& info = r->info_;
  info.format = RecordingFormat::kCwa;
  const std::uint8_t hw = h[4];
  info.device = hw == cwa::kHardwareAx6 ? "AX6"
                : (hw == 0x00 || hw == 0xFF || hw == 0x17)
                    ? "AX3"
                    : "Axivity (hardware " + hex(hw, 2) + ")";
  std::uint32_t id_high = cwa::readU16(h + 11);
  if (id_high == 0xFFFF) id_high = 0;
  info.serial = std::to_string(cwa::readU16(h + 5) | (id_high << 16));
  r->session_id_ = cwa::readU32(h + 7);
  info.firmware = std::to_string(h[41]);
  info.metadata =
      cwa::decodeAnnotation(std::string_view(reinterpret_cast<const char*>(h + 64), 448));
  for (auto& kv :
       cwa::decodeAnnotation(std::string_view(reinterpret_cast<const char*>(h + 512), 512)))
    info.metadata.push_back(std::move(kv));
  info.axes_in_g = true;
  info.unix_time = true;
  info.has_temperature = true;
  r->chunk_pos_ = cwa::kHeaderBytes;

  // The first block that passes its checks says what the data are; the header's rate code
  // stands in when there is none.
  std::uint8_t rate_code = h[36];
  std::uint8_t layout = 0;
  for (std::size_t p = cwa::kHeaderBytes; p + cwa::kBlockBytes <= have; p += cwa::kBlockBytes) {
    Block probe;
    if (r->validate(r->chunk_.data() + p, cwa::kBlockBytes, probe).empty() && probe.count > 0) {
      rate_code = probe.rate_code != 0 ? probe.rate_code : rate_code;
      layout = probe.layout;
      break;
    }
  }
  info.rate_hz = cwa::rateFromCode(rate_code);
  info.range_g = cwa::rangeFromCode(rate_code);
  info.units.sensitivity = 1.0;
  info.units.range_g = info.range_g;
  info.has_gyroscope = (layout >> 4) >= 6 ||
                       (layout == 0 && hw == cwa::kHardwareAx6 && h[35] != 0x00 && h[35] != 0xFF);
  info.description = "Axivity " + info.device + " .cwa, " +
                     (layout ? layoutName(layout) : std::string("no data blocks")) + ", " +
                     number(info.rate_hz) + " Hz ±" + number(info.range_g) + " g";
  if (info.has_gyroscope) {
    const int g = (h[35] != 0x00 && h[35] != 0xFF) ? (h[35] & 0x0F) : -1;
    if (g >= 0 && g <= 13) {
      info.description += ", gyroscope ±" + std::to_string(8000 >> g) + " °/s";
      info.gyro_units.range_dps = double(8000 >> g);
    }
  }
  return r;
}

CwaReader::~CwaReader() {
  if (fd_ >= 0) ::close(fd_);
}

bool CwaReader::refill() {
  if (chunk_pos_ > 0) {
    std::memmove(chunk_.data(), chunk_.data() + chunk_pos_, chunk_end_ - chunk_pos_);
    chunk_offset_ += chunk_pos_;
    chunk_end_ -= chunk_pos_;
    chunk_pos_ = 0;
  }
  while (!eof_ && chunk_end_ < chunk_.size()) {
    const ssize_t n = ::read(fd_, chunk_.data() + chunk_end_, chunk_.size() - chunk_end_);
    if (n < 0) {
      if (errno == EINTR) continue;
      read_error_ = Error{"reading " + path_ + " failed: " + std::strerror(errno)};
      eof_ = true;
      break;
    }
    if (n == 0) {
      eof_ = true;
      break;
    }
    chunk_end_ += std::size_t(n);
  }
  return chunk_end_ > chunk_pos_;
}

std::string CwaReader::validate(const unsigned char* p, std::size_t size, Block& b) const {
  if (p[0] != 'A' || p[1] != 'X') {
    if (std::all_of(p, p + size, [](unsigned char c) { return c == 0xFF; }))
      return "an erased (all 0xFF) sector, not a data block";
    return "does not start with \"AX\" (not a data block)";
  }
  const std::uint16_t length = cwa::readU16(p + 2);
  if (length != cwa::kBlockPacketLength)
    return "packet length " + std::to_string(length) + ", not 508";
  b.rate_code = p[24];
  const bool legacy = b.rate_code == 0;
  if (size == cwa::kBlockBytes && !legacy && cwa::blockWordSum(p) != 0)
    return "checksum fails (word sum " + hex(cwa::blockWordSum(p), 4) + ", not 0)";
  const std::uint32_t session = cwa::readU32(p + 6);
  if (session != session_id_)
    return "session id " + std::to_string(session) + ", not the header's " +
           std::to_string(session_id_);
  b.layout = p[25];
  const int capacity = cwa::blockCapacity(b.layout);
  if (capacity == 0) return "unknown sample layout " + hex(b.layout, 2);
  const int count = cwa::readU16(p + 28);
  if (count > capacity)
    return "sample count " + std::to_string(count) + " exceeds the block's " +
           std::to_string(capacity);
  const std::uint32_t packed_time = cwa::readU32(p + 14);
  const auto seconds = cwa::unpackTime(packed_time);
  if (!seconds) return "timestamp " + hex(packed_time, 8) + " is not a valid date";
  const auto offset = std::int16_t(cwa::readU16(p + 26));
  b.sequence = cwa::readU32(p + 10);
  b.count = count;
  b.resumed = (p[22] & 1) != 0;
  if (legacy) {
    // Very old files: timestampOffset holds the rate in Hz, no fraction, no checksum.
    if (offset <= 0) return "an old-format block without a sample rate";
    b.rate_hz = offset;
    b.t_anchor = double(*seconds);
    b.k = 0;
  } else {
    b.rate_hz = cwa::rateFromCode(b.rate_code);
    const std::uint16_t w = cwa::readU16(p + 4);
    const int frac16 = (w & 0x8000) ? (w & 0x7FFF) << 1 : 0;
    b.t_anchor = double(*seconds) + frac16 / 65536.0;
    b.k = (w & 0x8000) ? offset + ((frac16 * int(b.rate_hz)) >> 16) : offset;
  }
  return {};
}

bool CwaReader::fetch(Block& b) {
  damaged_since_ = 0;
  while (true) {
    if (chunk_end_ - chunk_pos_ < cwa::kBlockBytes && !eof_) refill();
    const std::size_t avail = chunk_end_ - chunk_pos_;
    if (avail == 0) {
      counts_.bytes_read = chunk_offset_ + chunk_pos_;
      return false;
    }
    const unsigned char* p = chunk_.data() + chunk_pos_;
    b.offset = chunk_offset_ + chunk_pos_;
    b.index = (b.offset - cwa::kHeaderBytes) / cwa::kBlockBytes;
    const std::size_t size = std::min(avail, cwa::kBlockBytes);
    chunk_pos_ += size;
    counts_.bytes_read = chunk_offset_ + chunk_pos_;
    std::string reason;
    if (size < cwa::kBlockBytes) {
      // The last block is cut short: no checksum to verify, but its whole samples count.
      counts_.truncated_tail = true;
      if (size < cwa::kBlockHeaderBytes) {
        reason = "the last block is cut short (" + std::to_string(size) + " of 512 bytes)";
      } else {
        reason = validate(p, size, b);
        if (reason.empty()) {
          b.count = std::min<int>(b.count, int((size - cwa::kBlockHeaderBytes) /
                                               std::size_t(cwa::bytesPerSample(b.layout))));
          if (b.count == 0)
            reason = "the last block is cut short (" + std::to_string(size) +
                     " of 512 bytes) before its first whole sample";
        } else {
          reason = "the last block is cut short (" + std::to_string(size) + " of 512 bytes) and " +
                   reason;
        }
      }
    } else {
      reason = validate(p, size, b);
    }
    if (!reason.empty()) {
      addDamaged(DamagedBlock{b.offset, b.index, std::move(reason)});
      ++damaged_since_;
      continue;
    }
    std::memcpy(b.bytes, p, size);
    if (b.count == 0) {  // a valid empty block: nothing to deliver, the sequence goes on
      last_sequence_ = b.sequence;
      any_block_ = true;
      continue;
    }
    return true;
  }
}

bool CwaReader::continues(const Block& prev, const Block& next, std::string& reason,
                          bool& lost) const {
  lost = false;
  const std::uint32_t expected = last_sequence_ + 1;
  if (damaged_since_ > 0) {
    lost = true;
    reason = std::to_string(damaged_since_) + " damaged block" + (damaged_since_ > 1 ? "s" : "");
    if (next.sequence != expected && next.sequence > expected + damaged_since_)
      reason += "; sequence jumps from " + std::to_string(last_sequence_) + " to " +
                std::to_string(next.sequence);
    return false;
  }
  if (next.sequence != expected) {
    lost = next.sequence > expected;
    reason = next.sequence > expected ? "sequence jumps from " + std::to_string(last_sequence_) +
                                            " to " + std::to_string(next.sequence)
                                      : "sequence restarts at " + std::to_string(next.sequence) +
                                            " after " + std::to_string(last_sequence_);
    return false;
  }
  if (next.rate_code != prev.rate_code || next.layout != prev.layout) {
    reason = "configuration changes (rate code " + hex(prev.rate_code, 2) + " → " +
             hex(next.rate_code, 2) + ", layout " + hex(prev.layout, 2) + " → " +
             hex(next.layout, 2) + ")";
    return false;
  }
  if (next.resumed) {
    reason = "logging resumed";
    return false;
  }
  // The anchors must imply a rate near the nominal one.
  const double g_prev = double(prev.first) + prev.k;
  const double g_next = double(prev.first + prev.count) + next.k;
  const double dt = next.t_anchor - prev.t_anchor;
  const double implied = (g_next - g_prev) / dt;
  if (!(dt > 0) || !(g_next > g_prev) ||
      !(std::fabs(implied / prev.rate_hz - 1.0) <= kMaxRateDeviation)) {
    reason = "time jumps by " + number(dt - (g_next - g_prev) / prev.rate_hz) + " s";
    return false;
  }
  return true;
}

void CwaReader::startSegment(Block& b) {
  b.first = 0;
  anchor_count_ = 0;
  pushAnchor(b);
}

void CwaReader::pushAnchor(const Block& b) {
  if (anchor_count_ == int(anchors_.size())) {
    std::rotate(anchors_.begin(), anchors_.begin() + 1, anchors_.end());
    --anchor_count_;
  }
  anchors_[std::size_t(anchor_count_++)] = Anchor{double(b.first) + b.k, b.t_anchor};
}

bool CwaReader::readBlock(std::vector<Sample>& out) {
  gyro_.clear();
  if (pending_ < 0) {
    Block& b = blocks_[0];
    if (!fetch(b)) {
      out.clear();
      return false;
    }
    // The first valid block of the file: no sample before it, so no gap to record (damaged
    // blocks before it are counted all the same).
    gap_reason_.clear();
    gap_lost_ = false;
    startSegment(b);
    last_sequence_ = b.sequence;
    any_block_ = true;
    pending_ = 0;
  }
  Block& cur = blocks_[pending_];
  Block& next = blocks_[1 - pending_];
  const bool got = fetch(next);
  std::string reason;
  bool lost = false;
  bool same = false;
  if (got) {
    next.first = cur.first + cur.count;
    same = continues(cur, next, reason, lost);
    if (same) pushAnchor(next);
  }
  emit(cur, out);
  if (got) {
    if (!same) {
      startSegment(next);
      gap_reason_ = reason;
      gap_lost_ = lost;
    }
    last_sequence_ = next.sequence;
    pending_ = 1 - pending_;
  } else {
    pending_ = -1;
  }
  return true;
}

void CwaReader::emit(const Block& b, std::vector<Sample>& out) {
  const int n = b.count;
  out.resize(std::size_t(n));  // no work when the caller's vector has this size already
  Sample* const o = out.data();
  const unsigned char* d = b.bytes + cwa::kBlockHeaderBytes;
  const std::uint16_t light_scale = cwa::readU16(b.bytes + 18);
  const float temperature = cwa::temperatureCelsius(cwa::readU16(b.bytes + 20));
  const int range = b.rate_code == 0 ? int(info_.range_g) : 16 >> (b.rate_code >> 6);
  noteTemperature(temperature);

  // Times: piecewise linear through the segment's anchors (formats.md §1.6).
  const double g0 = double(b.first);
  if (anchor_count_ < 2) {
    const double period = 1.0 / b.rate_hz;
    const Anchor& a = anchors_[0];
    for (int i = 0; i < n; ++i) o[i].t = a.t + (g0 + i - a.g) * period;
  } else {
    int j = 0;
    double slope = (anchors_[1].t - anchors_[0].t) / (anchors_[1].g - anchors_[0].g);
    for (int i = 0; i < n; ++i) {
      const double g = g0 + i;
      while (j + 2 < anchor_count_ && anchors_[std::size_t(j + 1)].g <= g) {
        ++j;
        slope = (anchors_[std::size_t(j + 1)].t - anchors_[std::size_t(j)].t) /
                (anchors_[std::size_t(j + 1)].g - anchors_[std::size_t(j)].g);
      }
      o[i].t = anchors_[std::size_t(j)].t + (g - anchors_[std::size_t(j)].g) * slope;
    }
  }

  // Axes, temperature, flags in one pass; saturation compared in counts.
  if (b.layout == cwa::kAx3Packed) {
    // ±2 g holds 511 (e = 0), ±4 g 511 << 1, ±8 g 511 << 2, ±16 g 511 << 3, in 1/256 g.
    const int e_range = range >= 16 ? 3 : range >= 8 ? 2 : range >= 4 ? 1 : 0;
    const auto saturated_at = std::int32_t(std::ceil(kSaturation * double(511 << e_range)));
    for (int i = 0; i < n; ++i) {
      const std::uint32_t w = cwa::readU32(d + 4 * i);
      const int e = int(w >> 30);
      const std::int32_t x = field10(w, 0) * (1 << e);
      const std::int32_t y = field10(w, 10) * (1 << e);
      const std::int32_t z = field10(w, 20) * (1 << e);
      Sample& s = o[i];
      s.axes[0] = double(x) * (1.0 / 256.0);
      s.axes[1] = double(y) * (1.0 / 256.0);
      s.axes[2] = double(z) * (1.0 / 256.0);
      s.temperature = temperature;
      const std::int32_t peak = std::max(std::max(std::abs(x), std::abs(y)), std::abs(z));
      s.flags = peak >= saturated_at ? kSampleSaturated : 0u;
    }
  } else {
    const int axes = b.layout >> 4;
    const int accel_at = axes >= 6 ? 3 : 0;  // Gx Gy Gz Ax Ay Az [Mx My Mz]
    const int a_code = light_scale >> 13;
    const double lsb_per_g = double(1 << (8 + a_code));
    const double to_g = 1.0 / lsb_per_g;
    const auto saturated_at =
        std::int32_t(std::ceil(kSaturation * std::min(double(range) * lsb_per_g - 1.0, 32767.0)));
    const int stride = 2 * axes;
    for (int i = 0; i < n; ++i) {
      const unsigned char* q = d + stride * i + 2 * accel_at;
      const std::int32_t x = std::int16_t(cwa::readU16(q));
      const std::int32_t y = std::int16_t(cwa::readU16(q + 2));
      const std::int32_t z = std::int16_t(cwa::readU16(q + 4));
      Sample& s = o[i];
      s.axes[0] = double(x) * to_g;
      s.axes[1] = double(y) * to_g;
      s.axes[2] = double(z) * to_g;
      s.temperature = temperature;
      const std::int32_t peak = std::max(std::max(std::abs(x), std::abs(y)), std::abs(z));
      s.flags = peak >= saturated_at ? kSampleSaturated : 0u;
    }
    if (axes >= 6 && options_.keep_gyroscope) {
      const double to_dps = double(8000 >> ((light_scale >> 10) & 7)) / 32768.0;
      gyro_.resize(std::size_t(n));
      for (int i = 0; i < n; ++i) {
        const unsigned char* q = d + stride * i;
        for (int a = 0; a < 3; ++a)
          gyro_[std::size_t(i)][std::size_t(a)] =
              float(double(std::int16_t(cwa::readU16(q + 2 * a))) * to_dps);
      }
    }
  }

  // A gap before this block: recorded once, on its first sample.
  if (!std::isnan(last_t_) && n > 0) {
    const double dt = out[0].t - last_t_;
    const bool jump = !gap_reason_.empty() && std::fabs(dt) > 1.5 / b.rate_hz;
    if (gap_lost_ || jump) {
      addGap(TimeGap{last_t_, out[0].t, gap_reason_});
      out[0].flags |= kSampleSequenceGap;
    }
  }
  gap_reason_.clear();
  gap_lost_ = false;
  if (n > 0) last_t_ = out[std::size_t(n - 1)].t;
  counts_.samples += std::uint64_t(n);
}

}  // namespace icocal
