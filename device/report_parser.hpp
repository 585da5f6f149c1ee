// Turns binary input reports into Samples as a device profile describes them: frames, axis
// order and signs, sequence gaps, temperature. Stateful only for the sequence counter.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "core/capture/sample.hpp"
#include "device/profile.hpp"

namespace icocal {

/// What one report gave.
struct ReportOutcome {
  std::size_t frames = 0;   ///< samples written to out
  std::uint64_t lost = 0;   ///< samples lost before this report (sequence gap)
  bool malformed = false;   ///< the report was refused (then frames == 0)
  const char* reason = "";  ///< why it was refused
};

/// Parses reports of one device. Timestamps: with a sequence counter, t = t0 + n / rate where n
/// counts frames since the first report (gaps included), t0 the host time of the first report;
/// without one, the last frame gets the host time and earlier frames step back by 1 / rate.
class ReportParser {
 public:
  /// `units` (the profile's zero, sensitivity and range) flag saturated frames by the rule of
  /// core/capture/saturation.hpp; the default (no range) flags none.
  ReportParser(const ReportLayout& layout, double rate_hz, const InputUnits& units = {});

  /// Parses one report received at host time t_host (s); writes up to maxFrames() samples.
  ReportOutcome parse(std::span<const std::uint8_t> report, double t_host, Sample* out);

  /// Frames a report can hold: the size out must have.
  std::size_t maxFrames() const { return static_cast<std::size_t>(layout_.max_frames); }
  /// Forgets the sequence and the time base: after a reconnect the device restarts its
  /// counter and the outage took host time, so the next report is timed by the host clock
  /// again (t0 = its host time), not by the old frame index. flag_gap: its first frame carries
  /// kSampleSequenceGap (an outage is a gap, though no counted loss).
  void reanchor(bool flag_gap) {
    have_sequence_ = false;
    have_t0_ = false;
    frame_index_ = 0;
    gap_pending_ = flag_gap;
  }

  /// Reads an integer field of a report (the caller checked that it fits).
  static std::int64_t readField(const ReportField& field, const std::uint8_t* base);

 private:
  ReportLayout layout_;
  double rate_hz_;
  InputUnits units_;
  std::size_t required_bytes_ = 0;
  std::uint64_t sequence_modulus_ = 0;
  bool have_sequence_ = false;
  std::uint64_t expected_sequence_ = 0;
  bool have_t0_ = false;
  bool gap_pending_ = false;  // the next report's first frame follows an outage
  double t0_ = 0.0;
  std::uint64_t frame_index_ = 0;  // frames since the first report, gaps included
};

}  // namespace icocal
