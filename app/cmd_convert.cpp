// `icocal convert --input FILE --output OUT.csv [--cal FILE.icocal.json]`: any recording (CSV,
// .cwa, .gt3x, GENEActiv .bin) to CSV `t,x,y,z,temperature`: t in Unix seconds with µs
// resolution (the file's own seconds when it has no Unix clock), x, y, z in g as the device
// reports them, or calibrated with --cal (the same path as `apply`).
// Exit status: 0 done; 1 nothing written; 3 written, but damaged blocks or malformed rows were
// skipped (listed on stderr).
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>

#include "app/commands.hpp"
#include "core/files/calibration_file.hpp"
#include "core/files/export.hpp"
#include "core/files/recording.hpp"

namespace icocal::cli {
namespace {

struct ConvertArgs {
  std::string input;
  std::string output;
  std::string calibration;
  double scale = NAN;
  CalibrationUse use;
  bool quiet = false;
};

constexpr int kExitSkipped = 3;

bool sameFile(const std::string& a, const std::string& b) {
  char ra[PATH_MAX], rb[PATH_MAX];
  return ::realpath(a.c_str(), ra) && ::realpath(b.c_str(), rb) && std::string(ra) == rb;
}

int runConvert(const ConvertArgs& args) {
  std::optional<CalibrationFile> cal;
  const bool from_key = args.calibration == "auto";
  if (!args.calibration.empty() && !from_key) {
    auto file = readCalibrationFile(args.calibration);
    if (!file) {
      std::fprintf(stderr, "icocal convert: %s\n", file.error().message.c_str());
      return 1;
    }
    cal = std::move(file).value();
  }
  if (!std::isnan(args.scale) && (!(args.scale > 0) || !std::isfinite(args.scale))) {
    std::fprintf(stderr, "icocal convert: --scale must be a positive number of units per g\n");
    return 2;
  }
  if (args.output != "-" && sameFile(args.input, args.output)) {
    std::fprintf(stderr, "icocal convert: the output %s is the input; choose another file\n",
                 args.output.c_str());
    return 1;
  }
  auto input = RecordingReader::open(args.input);
  if (!input) {
    std::fprintf(stderr, "icocal convert: %s\n", input.error().message.c_str());
    return 1;
  }
  if (from_key) {
    // --cal auto: the calibration in the recording's own header.
    auto file = calibrationFromRecording(*input);
    if (!file) {
      std::fprintf(stderr, "icocal convert: %s\n", file.error().message.c_str());
      return 1;
    }
    cal = std::move(file).value();
  }
  RecordingCsvOptions options;
  options.always_temperature = true;
  options.time_microseconds = true;
  options.units = input->info().units;
  if (!std::isnan(args.scale)) options.units.sensitivity = args.scale;
  if (!input->info().axes_in_g && options.units.sensitivity == 1.0 && !cal && !args.quiet &&
      std::isnan(args.scale))
    std::fprintf(stderr,
                 "icocal convert: note: %s does not say its units; its axes are written as read "
                 "(give --scale UNITS_PER_G if they are counts)\n",
                 args.input.c_str());
  if (cal) {
    // The calibration's own units and S, O: the path `apply` takes.
    if (auto fits = calibrationFitsInput(*cal, *input, args.use); !fits) {
      std::fprintf(stderr, "icocal convert: %s\n", fits.error().message.c_str());
      return 1;
    }
    options.calibration = &*cal;
    options.use = args.use;
  }
  Result<ApplySummary> summary = writeRecordingCsv(*input, args.output, options);
  if (!summary) {
    std::fprintf(stderr, "icocal convert: %s\n", summary.error().message.c_str());
    return 1;
  }
  const ApplySummary& s = *summary;
  const ReadCounts& counts = input->counts();
  if (!args.quiet)
    std::fprintf(
        stderr, "icocal convert: %zu samples of %s (%s) -> %s%s\n", s.samples, args.input.c_str(),
        input->describe().c_str(), args.output.c_str(),
        cal ? (", calibrated with " + (from_key ? std::string("the _icocal key in its "
                                                              "header (" +
                                                              cal->created.substr(0, 10) + ")")
                                                : args.calibration))
                  .c_str()
            : "");
  if (cal) {
    if (const std::string t = describeTemperatureTerm(*cal, s, args.use); !t.empty())
      std::fprintf(stderr, "icocal convert: %s\n", t.c_str());
    if (cal->failed)
      std::fprintf(stderr,
                   "icocal convert: warning: %s is marked failed; it was used only because of "
                   "--allow-failed\n",
                   args.calibration.c_str());
  }
  for (const MalformedRow& row : s.malformed_rows)
    std::fprintf(stderr, "icocal convert: %s:%zu skipped: %s\n", args.input.c_str(), row.line,
                 row.reason.c_str());
  if (!input->csv())
    for (const DamagedBlock& b : counts.damaged)
      std::fprintf(stderr, "icocal convert: %s: block %llu at byte %llu skipped: %s\n",
                   args.input.c_str(), static_cast<unsigned long long>(b.index),
                   static_cast<unsigned long long>(b.offset), b.reason.c_str());
  if (s.malformed) {
    std::fprintf(stderr,
                 "icocal convert: %zu %s skipped (exit status %d); the other samples were "
                 "written\n",
                 s.malformed, input->csv() ? "malformed rows were" : "damaged blocks were",
                 kExitSkipped);
    return kExitSkipped;
  }
  return 0;
}

}  // namespace

void addConvertCommand(CLI::App& cli, Run& run) {
  auto args = std::make_shared<ConvertArgs>();
  auto* cmd = cli.add_subcommand(
      "convert",
      "Convert a recording (CSV, .cwa, .gt3x, GENEActiv .bin) to CSV t,x,y,z,temperature: t in "
      "Unix seconds (µs), axes in g as the device reports them, or calibrated with --cal");
  cmd->add_option("--input,-i", args->input, "The recording; its format is read from its bytes")
      ->required();
  cmd->add_option("--output,-o", args->output, "CSV to write; '-' for standard output")->required();
  cmd->add_option("--cal,-c", args->calibration,
                  "Calibrate with this file (*.icocal.json), as `icocal apply` does; 'auto': "
                  "with the _icocal key in the recording's header");
  cmd->add_option("--temperature", args->use.temperature_c,
                  "With --cal: temperature (°C) for its temperature term where the recording "
                  "gives none")
      ->check(CLI::Range(-60.0, 120.0));
  cmd->add_flag("--allow-failed", args->use.allow_failed,
                "With --cal: use a calibration file marked failed anyway");
  cmd->add_option("--scale", args->scale,
                  "Input units per g of a CSV file in counts without an icocal header");
  cmd->add_flag("--quiet,-q", args->quiet, "No summary (warnings still shown)");
  cmd->callback([&run, args] { run = [args] { return runConvert(*args); }; });
}

}  // namespace icocal::cli
