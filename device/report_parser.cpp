// Report parsing driven by a profile.
#include "device/report_parser.hpp"

#include <algorithm>
#include <cassert>

#include "core/capture/saturation.hpp"

namespace icocal {

std::int64_t ReportParser::readField(const ReportField& field, const std::uint8_t* base) {
  const std::uint8_t* p = base + field.offset;
  const int n = field.size();
  std::uint32_t u = 0;
  for (int i = 0; i < n; ++i) {
    const int shift = 8 * (field.big_endian ? n - 1 - i : i);
    u |= static_cast<std::uint32_t>(p[i]) << shift;
  }
  switch (field.type) {
    case FieldType::Int8:
      return static_cast<std::int8_t>(u);
    case FieldType::UInt8:
      return static_cast<std::uint8_t>(u);
    case FieldType::Int16:
      return static_cast<std::int16_t>(u);
    case FieldType::UInt16:
      return static_cast<std::uint16_t>(u);
    case FieldType::Int32:
      return static_cast<std::int32_t>(u);
    case FieldType::UInt32:
      return u;
  }
  return 0;
}

ReportParser::ReportParser(const ReportLayout& layout, double rate_hz, const InputUnits& units)
    : layout_(layout), rate_hz_(rate_hz > 0.0 ? rate_hz : 100.0), units_(units) {
  auto need = [&](const ReportField& f, int base) {
    if (f.present()) {
      required_bytes_ =
          std::max(required_bytes_, static_cast<std::size_t>(base + f.offset + f.size()));
    }
  };
  need(layout_.sequence, 0);
  need(layout_.frame_count, 0);
  need(layout_.temperature, 0);
  if (layout_.report_id >= 0) required_bytes_ = std::max<std::size_t>(required_bytes_, 1);
  if (layout_.sequence.present()) {
    sequence_modulus_ = std::uint64_t{1} << (8 * layout_.sequence.size());
  }
}

ReportOutcome ReportParser::parse(std::span<const std::uint8_t> report, double t_host,
                                  Sample* out) {
  ReportOutcome r;
  auto refuse = [&](const char* why) {
    r.malformed = true;
    r.reason = why;
    return r;
  };
  if (report.size() < required_bytes_) return refuse("report too short for its header fields");
  if (layout_.report_id >= 0 && report[0] != layout_.report_id) return refuse("wrong report id");
  std::size_t frames = static_cast<std::size_t>(layout_.max_frames);
  if (layout_.frame_count.present()) {
    const std::int64_t n = readField(layout_.frame_count, report.data());
    if (n < 1 || n > layout_.max_frames) return refuse("frame count out of range");
    frames = static_cast<std::size_t>(n);
  }
  const std::size_t frames_end = static_cast<std::size_t>(layout_.frames_offset) +
                                 frames * static_cast<std::size_t>(layout_.frame_stride);
  if (report.size() < frames_end) return refuse("report too short for its frames");

  // Sequence: the counter of this report against the one expected after the last.
  if (layout_.sequence.present()) {
    const auto seq = static_cast<std::uint64_t>(readField(layout_.sequence, report.data()));
    if (have_sequence_) {
      const std::uint64_t gap = (seq + sequence_modulus_ - expected_sequence_) % sequence_modulus_;
      // A jump backwards (more than half the range ahead) is a restart or a duplicate, not a loss.
      if (gap != 0 && gap < sequence_modulus_ / 2) {
        r.lost = layout_.sequence_counts_frames ? gap : gap * frames;
      }
    }
    const std::uint64_t advance = layout_.sequence_counts_frames ? frames : 1;
    expected_sequence_ = (seq + advance) % sequence_modulus_;
    have_sequence_ = true;
  }

  float temperature = NAN;
  if (layout_.temperature.present()) {
    const std::int64_t raw = readField(layout_.temperature, report.data());
    if (!(layout_.has_temperature_invalid && raw == layout_.temperature_invalid)) {
      temperature = static_cast<float>(static_cast<double>(raw) * layout_.temperature_scale +
                                       layout_.temperature_offset);
    }
  }

  const double dt = 1.0 / rate_hz_;
  if (layout_.sequence.present()) {
    if (!have_t0_) {
      t0_ = t_host;
      have_t0_ = true;
    }
    frame_index_ += r.lost;
  }
  for (std::size_t k = 0; k < frames; ++k) {
    const std::uint8_t* frame =
        report.data() + layout_.frames_offset + k * static_cast<std::size_t>(layout_.frame_stride);
    double raw[3];
    for (int i = 0; i < 3; ++i) raw[i] = static_cast<double>(readField(layout_.axes[i], frame));
    Sample& s = out[k];
    s = Sample{};
    bool saturated = false;
    for (int i = 0; i < 3; ++i) {
      const double v = raw[layout_.axis_order[i]];
      s.axes[i] = layout_.axis_sign[i] * v;
      saturated |= axisSaturated(s.axes[i], units_.zero[i], units_);
    }
    s.temperature = temperature;
    if (saturated) s.flags |= kSampleSaturated;
    if (k == 0 && (r.lost > 0 || gap_pending_)) s.flags |= kSampleSequenceGap;
    if (layout_.sequence.present()) {
      s.t = t0_ + static_cast<double>(frame_index_ + k) * dt;
    } else {
      s.t = t_host - static_cast<double>(frames - 1 - k) * dt;
    }
  }
  if (layout_.sequence.present()) frame_index_ += frames;
  gap_pending_ = false;
  r.frames = frames;
  return r;
}

}  // namespace icocal
