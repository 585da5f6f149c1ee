#include "core/files/recording_summary.hpp"

#include <algorithm>
#include <cstdio>
#include <ctime>

namespace icocal {

std::string isoTime(double t, const RecordingInfo& info) {
  if (!info.unix_time || !std::isfinite(t)) return {};
  if (info.utc_offset_s) t += *info.utc_offset_s;  // t is UTC; show the device's wall clock
  const double whole = std::floor(t);
  int ms = int(std::lround((t - whole) * 1000.0));
  std::time_t secs = std::time_t(whole);
  if (ms == 1000) ms = 0, ++secs;
  std::tm tm{};
  if (!gmtime_r(&secs, &tm)) return {};
  char text[64];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[96];
  if (info.utc_offset_s) {
    const int off = *info.utc_offset_s;
    const int a = off < 0 ? -off : off;
    std::snprintf(out, sizeof out, "%s.%03d%c%02d:%02d", text, ms, off < 0 ? '-' : '+', a / 3600,
                  (a / 60) % 60);
  } else {
    std::snprintf(out, sizeof out, "%s.%03dZ", text, ms);
  }
  return out;
}

void RateMeter::add(double t) {
  if (have_ && t > last_) {
    const double dt = t - last_;
    if (first_steps_.size() < 1000) {
      first_steps_.push_back(dt);
      if (first_steps_.size() == 1000) settle();
    } else if (dt <= limit_) {
      sum_ += dt;
      ++n_;
    }
  }
  last_ = t;
  have_ = true;
}

double RateMeter::rate() {
  if (first_steps_.size() < 1000) settle();
  return sum_ > 0 ? double(n_) / sum_ : NAN;
}

void RateMeter::settle() {
  if (settled_ || first_steps_.empty()) return;
  settled_ = true;
  std::vector<double> sorted = first_steps_;
  std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(sorted.size() / 2),
                   sorted.end());
  limit_ = 3.0 * sorted[sorted.size() / 2];
  for (double dt : first_steps_)
    if (dt <= limit_) sum_ += dt, ++n_;
}

RecordingSummary RecordingSummarizer::finish(const RecordingReader& reader) {
  RecordingSummary s;
  s.info = reader.info();
  s.counts = reader.counts();
  s.samples = reader.samplesRead();
  s.first_t = first_t_;
  s.last_t = last_t_;
  s.measured_rate_hz = meter_.rate();
  s.start = isoTime(first_t_, s.info);
  s.end = isoTime(last_t_, s.info);
  return s;
}

Result<RecordingSummary> summarizeRecording(const std::string& path) {
  auto reader = RecordingReader::open(path);
  if (!reader) return reader.error();
  return summarizeRecording(*reader);
}

Result<RecordingSummary> summarizeRecording(RecordingReader& reader) {
  RecordingSummarizer summarizer;
  Sample s;
  while (reader.next(s)) summarizer.add(s.t);
  if (reader.readError()) return *reader.readError();
  return summarizer.finish(reader);
}

namespace {

nlohmann::json numberOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json textOrNull(const std::string& s) {
  return s.empty() ? nlohmann::json(nullptr) : nlohmann::json(s);
}

}  // namespace

nlohmann::json recordingSummaryToJson(const RecordingSummary& s) {
  nlohmann::json j;
  j["format"] = std::string(toString(s.info.format));
  j["device"] = textOrNull(s.info.device);
  j["serial"] = textOrNull(s.info.serial);
  j["rate_hz"] = numberOrNull(s.info.rate_hz);
  j["measured_rate_hz"] = numberOrNull(s.measured_rate_hz);
  j["range_g"] = numberOrNull(s.info.range_g);
  j["start"] = textOrNull(s.start);
  j["end"] = textOrNull(s.end);
  j["samples"] = s.samples;
  j["gaps"] = s.counts.gaps;
  j["damaged_blocks"] = s.counts.damaged_blocks;
  j["temperature_c"] = s.hasTemperature()
                           ? nlohmann::json::array({double(s.counts.temperature_min),
                                                    double(s.counts.temperature_max)})
                           : nlohmann::json(nullptr);
  return j;
}

}  // namespace icocal
