// What a recording holds, as `icocal inspect` shows it: format, device, rate (nominal and
// measured), range, start and end, samples, gaps, damaged blocks, temperature. One builder for
// the CLI's `inspect --json` and the Python module's `icocal.inspect`/`icocal.read` info.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/files/recording.hpp"
#include "core/model/result.hpp"

namespace icocal {

/// The measured rate: steps no longer than 3× the median of the first 1000 (gaps left out).
class RateMeter {
 public:
  /// Adds the time (s) of the next sample.
  void add(double t);
  /// Samples per second over the steps counted; NaN with fewer than 2 samples.
  double rate();

 private:
  void settle();
  std::vector<double> first_steps_;
  bool settled_ = false, have_ = false;
  double last_ = 0.0, limit_ = INFINITY, sum_ = 0.0;
  std::uint64_t n_ = 0;
};

/// A recording's summary, after reading it to its end.
struct RecordingSummary {
  RecordingInfo info;
  ReadCounts counts;
  std::size_t samples = 0;
  double first_t = NAN, last_t = NAN;  ///< Sample::t of the first and last sample
  double measured_rate_hz = NAN;
  std::string start, end;  ///< ISO 8601 (isoTime), empty when the clock is not Unix time
  bool hasTemperature() const { return !std::isnan(counts.temperature_min); }
};

/// Sample::t (UTC) as ISO 8601 with milliseconds: UTC ("…Z"), or the device's local time with
/// its offset ("…+01:00") when the file gives one. Empty when the file's clock is not Unix time.
std::string isoTime(double t, const RecordingInfo& info);

/// Collects a summary while the samples go by (for a caller that reads them anyway).
class RecordingSummarizer {
 public:
  void add(double t) {
    if (std::isnan(first_t_)) first_t_ = t;
    last_t_ = t;
    meter_.add(t);
  }
  /// The summary once the reader has reached its end.
  RecordingSummary finish(const RecordingReader& reader);

 private:
  RateMeter meter_;
  double first_t_ = NAN, last_t_ = NAN;
};

/// Opens and reads a recording to its end. Errors name the file (open, or read).
Result<RecordingSummary> summarizeRecording(const std::string& path);
/// Reads an open recording to its end; the error is the reader's read error.
Result<RecordingSummary> summarizeRecording(RecordingReader& reader);

/// `icocal inspect --json`: format, device, serial, rate_hz, measured_rate_hz, range_g, start,
/// end, samples, gaps, damaged_blocks, temperature_c ([min, max] or null); null for unknowns.
nlohmann::json recordingSummaryToJson(const RecordingSummary& summary);

}  // namespace icocal
