#include "core/files/cwa_writer.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "core/files/cwa_format.hpp"

namespace icocal {

namespace {

constexpr std::size_t kBlocksPerWrite = 256;  // 128 KiB per fwrite

Error fail(const std::string& path, const std::string& what) {
  return Error{"cannot write the .cwa file " + path + ": " + what};
}

std::int32_t clampRound(double v, std::int32_t lo, std::int32_t hi) {
  const double r = std::round(v);
  if (r <= lo) return lo;
  if (r >= hi) return hi;
  return std::int32_t(r);
}

// One packed AX3 sample: three 10-bit two's complement values sharing the exponent e, unit
// 1/256 g (formats.md §1.5). The smallest e that holds all three axes is used.
std::uint32_t packSample(const std::array<double, 3>& g) {
  std::int32_t q[3] = {0, 0, 0};
  std::uint32_t e = 0;
  for (; e <= 3; ++e) {
    bool fits = true;
    for (int i = 0; i < 3; ++i) {
      q[i] = clampRound(g[i] * 256.0 / double(1 << e), -4096, 4095);
      if (q[i] < -512 || q[i] > 511) fits = false;
    }
    if (fits) break;
  }
  if (e > 3) {
    e = 3;
    for (int i = 0; i < 3; ++i) q[i] = clampRound(g[i] * 32.0, -512, 511);
  }
  return (e << 30) | ((std::uint32_t(q[2]) & 0x3FF) << 20) | ((std::uint32_t(q[1]) & 0x3FF) << 10) |
         (std::uint32_t(q[0]) & 0x3FF);
}

}  // namespace

Result<std::unique_ptr<CwaWriter>> CwaWriter::create(const std::string& path,
                                                     const CwaWriterOptions& options) {
  using Opt = CwaWriterOptions;
  std::unique_ptr<CwaWriter> w(new CwaWriter());
  w->opt_ = options;
  w->path_ = path;
  const bool ax6 = options.device == Opt::Device::kAx6;
  if (ax6 && options.packing == Opt::Packing::kPacked10)
    return fail(path, "the AX6 writes int16 samples only (choose Packing::kInt16)");
  if (!ax6 && options.gyroscope) return fail(path, "the AX3 has no gyroscope");
  const auto code = cwa::rateCode(options.rate_hz, options.range_g);
  if (!code)
    return fail(path, "no .cwa rate code for " + std::to_string(options.rate_hz) + " Hz at ±" +
                          std::to_string(options.range_g) +
                          " g (rates 6.25·2^n up to 3200 Hz; ranges 2, 4, 8, 16 g)");
  w->rate_code_ = *code;
  w->num_axes_bps_ = options.packing == Opt::Packing::kPacked10 ? cwa::kAx3Packed
                     : options.gyroscope                        ? cwa::kGyroAccelInt16
                                                                : cwa::kAccelInt16;
  w->capacity_ = cwa::blockCapacity(w->num_axes_bps_);
  // AX3 int16 is 256 LSB/g (A = 0); the AX6 scales with its range: 2048 LSB/g at ±16 g.
  w->accel_scale_code_ = ax6 ? 3 + int(std::lround(std::log2(16.0 / options.range_g))) : 0;
  w->gyro_code_ = -1;
  for (int g = 2; g <= 6; ++g)
    if ((8000 >> g) == options.gyro_range_dps) w->gyro_code_ = g;
  if (w->gyro_code_ < 0) {
    if (options.gyroscope)
      return fail(path, "gyroscope range " + std::to_string(options.gyro_range_dps) +
                            " dps is not one of 125, 250, 500, 1000, 2000");
    w->gyro_code_ = 0;
  }
  const std::string annotation = cwa::encodeAnnotation(options.annotation);
  if (annotation.size() > 448)
    return fail(path, "the annotation takes " + std::to_string(annotation.size()) +
                          " bytes URL-encoded; the header holds 448");

  unsigned char h[cwa::kHeaderBytes];
  std::memset(h, 0xFF, sizeof h);
  h[0] = 'M';
  h[1] = 'D';
  cwa::writeU16(h + 2, cwa::kHeaderPacketLength);
  h[4] = ax6 ? cwa::kHardwareAx6 : cwa::kHardwareAx3;
  cwa::writeU16(h + 5, std::uint16_t(options.device_id));
  cwa::writeU32(h + 7, options.session_id);
  const auto id_high = std::uint16_t(options.device_id >> 16);
  cwa::writeU16(h + 11, id_high == 0 ? 0xFFFF : id_high);
  cwa::writeU32(h + 13, 0);           // loggingStartTime: always
  cwa::writeU32(h + 17, 0xFFFFFFFF);  // loggingEndTime: never
  cwa::writeU32(h + 21, 0);           // loggingCapacity (deprecated)
  h[26] = 0;                          // flashLed
  h[35] = options.gyroscope ? std::uint8_t(w->gyro_code_) : 0xFF;
  h[36] = w->rate_code_;
  cwa::writeU32(h + 37, 0);  // lastChangeTime
  h[41] = options.firmware;
  cwa::writeU16(h + 42, 0xFFFF);  // timeZone: unused
  std::memset(h + 64, ' ', 448);
  std::memcpy(h + 64, annotation.data(), annotation.size());

  w->file_ = std::fopen(path.c_str(), "wb");
  if (!w->file_) return fail(path, std::strerror(errno));
  if (std::fwrite(h, 1, sizeof h, w->file_) != sizeof h) return fail(path, std::strerror(errno));
  w->pending_.reserve(std::size_t(w->capacity_));
  w->pending_gyro_.reserve(std::size_t(w->capacity_));
  w->buffer_.reserve(kBlocksPerWrite * cwa::kBlockBytes);
  return w;
}

CwaWriter::~CwaWriter() {
  if (file_) (void)close();
}

Status CwaWriter::add(const Sample& s, const std::array<float, 3>& gyro_dps) {
  if (failed_ || !file_) return fail(path_, "the writer is closed or failed before");
  if (!s.finite() || !std::isfinite(gyro_dps[0]) || !std::isfinite(gyro_dps[1]) ||
      !std::isfinite(gyro_dps[2]))
    return fail(path_, "a sample with a non-finite time or value");
  if (!cwa::packTime(std::int64_t(std::floor(s.t))) ||
      !cwa::packTime(std::int64_t(std::floor(s.t)) + 1))
    return fail(path_, "time " + std::to_string(s.t) +
                           " is outside 2000–2063, which .cwa timestamps can hold");
  if (!pending_.empty() && s.t < pending_.back().t)
    return fail(path_, "samples must come in time order");
  pending_.push_back(s);
  pending_gyro_.push_back(gyro_dps);
  ++samples_written_;
  if (int(pending_.size()) == capacity_) return writeBlock();
  return Ok{};
}

Status CwaWriter::writeBlock() {
  const int n = int(pending_.size());
  if (n == 0) return Ok{};
  buffer_.resize(buffer_.size() + cwa::kBlockBytes);
  unsigned char* b = buffer_.data() + buffer_.size() - cwa::kBlockBytes;
  std::memset(b, 0, cwa::kBlockBytes);
  b[0] = 'A';
  b[1] = 'X';
  cwa::writeU16(b + 2, cwa::kBlockPacketLength);

  // The anchor: the block's last sample k at time T.
  const int k = n - 1;
  const double t_anchor = pending_[std::size_t(k)].t;
  auto whole = std::int64_t(std::floor(t_anchor));
  const int f_int = int(opt_.rate_hz);
  int offset = 0;
  std::uint16_t device_fractional = 0;
  if (opt_.fractional_time) {
    auto frac15 = std::int64_t(std::llround((t_anchor - double(whole)) * 32768.0));
    if (frac15 >= 32768) {
      ++whole;
      frac15 -= 32768;
    }
    const auto frac16 = std::int32_t(frac15 << 1);
    device_fractional = std::uint16_t(0x8000 | frac15);
    offset = k - ((frac16 * f_int) >> 16);
  } else {
    device_fractional = std::uint16_t(opt_.device_id & 0x7FFF);
    offset = int(std::lround(double(k) - (t_anchor - double(whole)) * opt_.rate_hz));
  }
  cwa::writeU16(b + 4, device_fractional);
  cwa::writeU32(b + 6, opt_.session_id);
  cwa::writeU32(b + 10, std::uint32_t(blocks_written_));
  cwa::writeU32(b + 14, *cwa::packTime(whole));
  cwa::writeU16(b + 18, std::uint16_t((accel_scale_code_ << 13) | (gyro_code_ << 10)));
  cwa::writeU16(b + 20, cwa::temperatureRaw(pending_[0].temperature));
  b[22] = blocks_written_ == 0 ? 1 : 0;  // events: "resumed logging" on the first block
  b[23] = 180;                           // battery: (180 + 512) · 6/1024 = 4.05 V
  b[24] = rate_code_;
  b[25] = num_axes_bps_;
  cwa::writeU16(b + 26, std::uint16_t(std::int16_t(offset)));
  cwa::writeU16(b + 28, std::uint16_t(n));

  unsigned char* d = b + cwa::kBlockHeaderBytes;
  if (num_axes_bps_ == cwa::kAx3Packed) {
    for (int i = 0; i < n; ++i) cwa::writeU32(d + 4 * i, packSample(pending_[std::size_t(i)].axes));
  } else {
    const double lsb_per_g = double(1 << (8 + accel_scale_code_));
    const double lsb_per_dps = 32768.0 / double(8000 >> gyro_code_);
    const bool gyro = num_axes_bps_ == cwa::kGyroAccelInt16;
    for (int i = 0; i < n; ++i) {
      const Sample& s = pending_[std::size_t(i)];
      if (gyro) {
        for (int a = 0; a < 3; ++a)
          cwa::writeU16(d + 2 * a,
                        std::uint16_t(std::int16_t(clampRound(
                            double(pending_gyro_[std::size_t(i)][std::size_t(a)]) * lsb_per_dps,
                            -32768, 32767))));
        d += 6;
      }
      for (int a = 0; a < 3; ++a)
        cwa::writeU16(d + 2 * a, std::uint16_t(std::int16_t(clampRound(
                                     s.axes[std::size_t(a)] * lsb_per_g, -32768, 32767))));
      d += 6;
    }
  }
  // Checksum: the 256 words sum to 0 mod 2^16.
  cwa::writeU16(b + 510, 0);
  cwa::writeU16(b + 510, std::uint16_t(0x10000u - cwa::blockWordSum(b)));

  ++blocks_written_;
  pending_.clear();
  pending_gyro_.clear();
  if (buffer_.size() >= kBlocksPerWrite * cwa::kBlockBytes) return flushBuffer();
  return Ok{};
}

Status CwaWriter::flushBuffer() {
  if (!buffer_.empty() && std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size()) {
    failed_ = true;
    return fail(path_, std::strerror(errno));
  }
  buffer_.clear();
  return Ok{};
}

Status CwaWriter::close() {
  if (!file_) return failed_ ? Status(fail(path_, "writing failed before")) : Status(Ok{});
  Status st = failed_ ? Status(fail(path_, "writing failed before")) : writeBlock();
  if (st.ok()) st = flushBuffer();
  if (std::fclose(file_) != 0 && st.ok()) st = fail(path_, std::strerror(errno));
  file_ = nullptr;
  if (!st.ok()) failed_ = true;
  return st;
}

}  // namespace icocal
