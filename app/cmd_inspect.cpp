// `icocal inspect FILE [--json]`: what a recording of any format holds: format, device, rate
// (nominal and measured), range, start and end, samples, gaps, damaged blocks, temperature.
// Exit status: 0 read to its end; 1 it cannot be opened or reading failed.
#include <cmath>
#include <cstdio>
#include <memory>

#include "app/commands.hpp"
#include "core/files/recording_summary.hpp"

namespace icocal::cli {
namespace {

struct InspectArgs {
  std::string input;
  bool json = false;
};

int runInspect(const InspectArgs& args) {
  auto read = summarizeRecording(args.input);
  if (!read) {
    std::fprintf(stderr, "icocal inspect: %s\n", read.error().message.c_str());
    return 1;
  }
  const RecordingSummary& summary = *read;
  if (args.json) {
    std::printf("%s\n", recordingSummaryToJson(summary).dump(2).c_str());
    return 0;
  }
  const RecordingInfo& info = summary.info;
  const ReadCounts& counts = summary.counts;
  const double measured = summary.measured_rate_hz;
  const std::string &start = summary.start, &end = summary.end;
  const double first_t = summary.first_t, last_t = summary.last_t;
  const bool has_temperature = summary.hasTemperature();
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
  std::printf("Samples      %zu\n", summary.samples);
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
