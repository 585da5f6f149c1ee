// libFuzzer: the profile-driven report parser on arbitrary bytes, with the reference layout and
// with a layout derived from the input itself (offsets, types, endianness, frames).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "device/report_parser.hpp"

using namespace icocal;

namespace {

ReportLayout referenceLayout() {
  ReportLayout r;
  r.report_id = 1;
  r.length = 64;
  r.sequence = {2, FieldType::UInt16, false};
  r.frame_count = {4, FieldType::UInt8, false};
  r.temperature = {6, FieldType::Int16, false};
  r.temperature_scale = 0.01;
  r.has_temperature_invalid = true;
  r.temperature_invalid = -32768;
  r.frames_offset = 8;
  r.frame_stride = 6;
  r.max_frames = 9;
  for (int i = 0; i < 3; ++i)
    r.axes[static_cast<std::size_t>(i)] = {2 * i, FieldType::Int16, false};
  return r;
}

void check(const ReportOutcome& r, const Sample* out, std::size_t max_frames) {
  if (r.malformed && r.frames != 0) __builtin_trap();
  if (r.frames > max_frames) __builtin_trap();
  for (std::size_t k = 0; k < r.frames; ++k) {
    if (!out[k].finite()) __builtin_trap();  // integers in, finite numbers out
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const InputUnits ten_bit = [] {
    InputUnits u;
    u.sensitivity = 256.0;
    u.range_g = 2.0;
    return u;
  }();
  static ReportParser reference(referenceLayout(), 100.0, ten_bit);
  std::vector<Sample> out(9);
  // Split the input into reports of varying length, so sequences and gaps are exercised.
  std::size_t at = 0;
  while (at < size) {
    const std::size_t len = std::min<std::size_t>(size - at, 1 + data[at] % 70);
    ReportOutcome r =
        reference.parse(std::span(data + at, len), static_cast<double>(at), out.data());
    check(r, out.data(), 9);
    at += len;
  }
  // A layout taken from the first bytes: every field placed where the input says.
  if (size >= 12) {
    ReportLayout l;
    l.length = 1 + data[0] % 64;
    auto field = [&](std::uint8_t a, std::uint8_t b, int limit) {
      ReportField f;
      f.type = static_cast<FieldType>(b % 6);
      f.big_endian = (b & 0x80) != 0;
      const int room = limit - f.size();
      f.offset = room >= 0 ? a % (room + 1) : -1;
      return f;
    };
    l.frame_stride = 1 + data[1] % l.length;
    l.max_frames = std::max(1, (l.length) / l.frame_stride);
    l.frames_offset = 0;
    for (int i = 0; i < 3; ++i) {
      l.axes[static_cast<std::size_t>(i)] = field(data[2 + i], data[5 + i], l.frame_stride);
      if (!l.axes[static_cast<std::size_t>(i)].present()) return 0;  // a frame too small: skip
    }
    l.sequence = field(data[8], static_cast<std::uint8_t>(1 + 2 * (data[9] % 3)), l.length);
    if (data[10] & 1) l.frame_count = field(data[10], 1, l.length);
    l.report_id = (data[11] & 1) ? data[11] : -1;
    InputUnits units;
    units.sensitivity = 50.0;
    units.range_g = 2.0;  // ±100 counts
    ReportParser p(l, 1 + data[9], units);
    std::vector<Sample> frames(p.maxFrames());
    for (std::size_t i = 12; i + l.length <= size; i += static_cast<std::size_t>(l.length)) {
      check(p.parse(std::span(data + i, static_cast<std::size_t>(l.length)), 0.0, frames.data()),
            frames.data(), p.maxFrames());
    }
  }
  return 0;
}
