// `icocal inspect FILE [--json]`: what a recording of any format holds: format, device, rate
// (nominal and measured), range, start and end, samples, gaps, damaged blocks, temperature.
// Exit status: 0 read to its end; 1 it cannot be opened or reading failed.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/commands.hpp"
#include "core/files/recording.hpp"

namespace icocal::cli {
namespace {

struct InspectArgs {
  std::string input;
  bool json = false;
};

// Sample::t (UTC) as ISO 8601 with milliseconds: UTC ("…Z"), or the device's local time with
// its offset ("…+01:00") when the file gives one. Empty when the file's clock is not Unix time.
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

// The measured rate: steps no longer than 3× the median of the first 1000 (gaps left out).
class RateMeter {
 public:
  void add(double t) {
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
  double rate() {
    if (first_steps_.size() < 1000) settle();
    return sum_ > 0 ? double(n_) / sum_ : NAN;
  }

 private:
  void settle() {
    if (settled_ || first_steps_.empty()) return;
    settled_ = true;
    std::vector<double> sorted = first_steps_;
    std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(sorted.size() / 2),
                     sorted.end());
    limit_ = 3.0 * sorted[sorted.size() / 2];
    for (double dt : first_steps_)
      if (dt <= limit_) sum_ += dt, ++n_;
  }
  std::vector<double> first_steps_;
  bool settled_ = false, have_ = false;
  double last_ = 0.0, limit_ = INFINITY, sum_ = 0.0;
  std::uint64_t n_ = 0;
};

nlohmann::json numberOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json textOrNull(const std::string& s) {
  return s.empty() ? nlohmann::json(nullptr) : nlohmann::json(s);
}

int runInspect(const InspectArgs& args) {
  auto reader = RecordingReader::open(args.input);
  if (!reader) {
    std::fprintf(stderr, "icocal inspect: %s\n", reader.error().message.c_str());
    return 1;
  }
  Sample s;
  double first_t = NAN, last_t = NAN;
  RateMeter meter;
  while (reader->next(s)) {
    if (std::isnan(first_t)) first_t = s.t;
    last_t = s.t;
    meter.add(s.t);
  }
  if (reader->readError()) {
    std::fprintf(stderr, "icocal inspect: %s\n", reader->readError()->message.c_str());
    return 1;
  }
  const RecordingInfo& info = reader->info();
  const ReadCounts& counts = reader->counts();
  const double measured = meter.rate();
  const std::string start = isoTime(first_t, info), end = isoTime(last_t, info);
  const bool has_temperature = !std::isnan(counts.temperature_min);

  if (args.json) {
    nlohmann::json j;
    j["format"] = std::string(toString(info.format));
    j["device"] = textOrNull(info.device);
    j["serial"] = textOrNull(info.serial);
    j["rate_hz"] = numberOrNull(info.rate_hz);
    j["measured_rate_hz"] = numberOrNull(measured);
    j["range_g"] = numberOrNull(info.range_g);
    j["start"] = textOrNull(start);
    j["end"] = textOrNull(end);
    j["samples"] = reader->samplesRead();
    j["gaps"] = counts.gaps;
    j["damaged_blocks"] = counts.damaged_blocks;
    j["temperature_c"] = has_temperature ? nlohmann::json::array({double(counts.temperature_min),
                                                                  double(counts.temperature_max)})
                                         : nlohmann::json(nullptr);
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("%s: %s (%s)\n", args.input.c_str(), std::string(toString(info.format)).c_str(),
              info.description.c_str());
  std::printf("Device       %s, serial %s\n",
              info.device.empty() ? "(unknown)" : info.device.c_str(),
              info.serial.empty() ? "(unknown)" : info.serial.c_str());
  if (std::isfinite(info.rate_hz))
    std::printf("Rate         %g Hz nominal, ", info.rate_hz);
  else
    std::printf("Rate         nominal unknown, ");
  if (std::isfinite(measured))
    std::printf("%.3f Hz measured\n", measured);
  else
    std::printf("not measurable (fewer than 2 samples)\n");
  if (std::isfinite(info.range_g))
    std::printf("Range        ±%g g\n", info.range_g);
  else
    std::printf("Range        unknown\n");
  if (!start.empty())
    std::printf("Start        %s\nEnd          %s\n", start.c_str(), end.c_str());
  else if (std::isfinite(first_t))
    std::printf("Time         %.3f s to %.3f s on the file's own clock (not Unix time)\n", first_t,
                last_t);
  std::printf("Samples      %zu\n", reader->samplesRead());
  std::printf("Gaps         %llu\n", static_cast<unsigned long long>(counts.gaps));
  std::printf("Damaged      %llu %s\n", static_cast<unsigned long long>(counts.damaged_blocks),
              info.format == RecordingFormat::kCsv ? "malformed rows" : "blocks skipped");
  for (const DamagedBlock& b : counts.damaged)
    std::printf("             #%llu at byte %llu: %s\n", static_cast<unsigned long long>(b.index),
                static_cast<unsigned long long>(b.offset), b.reason.c_str());
  if (counts.damaged_blocks > counts.damaged.size())
    std::printf("             ... and %llu more\n",
                static_cast<unsigned long long>(counts.damaged_blocks - counts.damaged.size()));
  if (has_temperature)
    std::printf("Temperature  %.2f to %.2f °C\n", double(counts.temperature_min),
                double(counts.temperature_max));
  else
    std::printf("Temperature  none\n");
  if (counts.truncated_tail) std::printf("The file's last block or line was cut short.\n");
  return 0;
}

}  // namespace

void addInspectCommand(CLI::App& cli, Run& run) {
  auto args = std::make_shared<InspectArgs>();
  auto* cmd = cli.add_subcommand(
      "inspect",
      "Describe a recording (CSV/text, Axivity .cwa, ActiGraph .gt3x, GENEActiv .bin; the format "
      "is read from the file's first bytes): device, rate, range, times, samples, gaps, damage");
  cmd->add_option("file", args->input, "The recording")->required();
  cmd->add_flag("--json", args->json,
                "Print JSON: format, device, serial, rate_hz, measured_rate_hz, range_g, start, "
                "end, samples, gaps, damaged_blocks, temperature_c");
  cmd->callback([&run, args] { run = [args] { return runInspect(*args); }; });
}

}  // namespace icocal::cli
