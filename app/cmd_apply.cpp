// `icocal apply`: calibrate every sample of a recording with a calibration file.
// Exit status: 0 done; 1 nothing written (bad calibration, unreadable input, write error);
// 3 written, but malformed input rows were skipped (listed on stderr).
#include <unistd.h>

#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "app/commands.hpp"
#include "core/files/calibration_file.hpp"
#include "core/files/export.hpp"
#include "core/files/recording.hpp"

namespace icocal::cli {
namespace {

struct ApplyArgs {
  std::string calibration;
  std::string input;
  std::string output;
  CalibrationUse use;
  bool quiet = false;
};

constexpr int kExitMalformedRows = 3;
// Files smaller than this finish before a progress bar would be worth drawing.
constexpr std::uint64_t kProgressMinBytes = std::uint64_t{32} << 20;

bool sameFile(const std::string& a, const std::string& b) {
  char ra[PATH_MAX], rb[PATH_MAX];
  return ::realpath(a.c_str(), ra) && ::realpath(b.c_str(), rb) && std::string(ra) == rb;
}

// A one-line progress bar on stderr, redrawn at most 5 times a second.
class ProgressBar {
 public:
  void update(std::uint64_t bytes_in, std::uint64_t total_in, std::uint64_t bytes_out) {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(200)) return;
    last_ = now;
    const double seconds = std::chrono::duration<double>(now - start_).count();
    const double fraction = double(bytes_in) / double(total_in);
    const int width = 30, filled = int(fraction * width);
    std::fprintf(stderr, "\r[%.*s%*s] %3.0f %%  %.0f of %.0f MB  %.0f MB/s in+out ", filled,
                 "##############################", width - filled, "", 100 * fraction,
                 double(bytes_in) / 1e6, double(total_in) / 1e6,
                 seconds > 0 ? double(bytes_in + bytes_out) / 1e6 / seconds : 0.0);
    drawn_ = true;
  }
  void finish() {
    if (drawn_) std::fprintf(stderr, "\r%*s\r", 90, "");
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_ = start_;
  bool drawn_ = false;
};

int runApply(const ApplyArgs& args) {
  // --cal auto: the calibration in the recording's own header (read once the input is open).
  const bool from_key = args.calibration == "auto";
  Result<CalibrationFile> cal = Error{""};
  if (!from_key) {
    cal = readCalibrationFile(args.calibration);
    if (!cal) {
      std::fprintf(stderr, "icocal apply: %s\n", cal.error().message.c_str());
      return 1;
    }
  }
  if (args.output != "-" && sameFile(args.input, args.output)) {
    std::fprintf(stderr, "icocal apply: the output %s is the input; choose another file\n",
                 args.output.c_str());
    return 1;
  }
  auto input = RecordingReader::open(args.input);
  if (!input) {
    std::fprintf(stderr, "icocal apply: %s\n", input.error().message.c_str());
    return 1;
  }
  if (from_key) {
    cal = calibrationFromRecording(*input);
    if (!cal) {
      std::fprintf(stderr, "icocal apply: %s\n", cal.error().message.c_str());
      return 1;
    }
  }
  const std::string cal_name = from_key ? "the _icocal key in its header" : args.calibration;
  ProgressBar bar;
  ApplyProgress progress;
  if (!args.quiet && ::isatty(STDERR_FILENO) && input->totalBytes() >= kProgressMinBytes)
    progress = [&bar](std::uint64_t in, std::uint64_t total, std::uint64_t out) {
      bar.update(in, total, out);
    };
  const auto start = std::chrono::steady_clock::now();
  auto summary = applyCalibrationToRecording(*cal, *input, args.output, progress, args.use);
  bar.finish();
  if (!summary) {
    std::fprintf(stderr, "icocal apply: %s\n", summary.error().message.c_str());
    return 1;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const ApplySummary& s = *summary;
  if (!args.quiet)
    std::fprintf(stderr,
                 "icocal apply: %zu samples of %s calibrated with %s (%s, %s) -> %s, "
                 "%.1f MB in + %.1f MB out in %.2f s\n",
                 s.samples, args.input.c_str(), cal_name.c_str(), cal->sensor.name.c_str(),
                 cal->created.c_str(), args.output.c_str(), double(s.bytes_in) / 1e6,
                 double(s.bytes_out) / 1e6, seconds);
  // What was done with the temperature term is said even with --quiet: it changes every value.
  if (const std::string t = describeTemperatureTerm(*cal, s, args.use); !t.empty())
    std::fprintf(stderr, "icocal apply: %s\n", t.c_str());
  else if (!std::isnan(args.use.temperature_c))
    std::fprintf(stderr,
                 "icocal apply: note: --temperature ignored: the calibration has no temperature "
                 "term\n");
  if (cal->failed)
    std::fprintf(stderr,
                 "icocal apply: warning: %s is marked failed; it was applied only because of "
                 "--allow-failed\n",
                 args.calibration.c_str());
  if (s.saturated)
    std::fprintf(stderr,
                 "icocal apply: warning: %zu samples reach the sensor's range of %g g (first on "
                 "line %zu); their calibrated values are clipped and not reliable\n",
                 s.saturated, cal->sensor.input.range_g, s.first_saturated_line);
  if (s.last_line_unterminated)
    std::fprintf(stderr,
                 "icocal apply: warning: the last line of %s has no line end; if the recording "
                 "was cut short, its last value may be incomplete\n",
                 args.input.c_str());
  for (const MalformedRow& row : s.malformed_rows)
    std::fprintf(stderr, "icocal apply: %s:%zu skipped: %s\n", args.input.c_str(), row.line,
                 row.reason.c_str());
  if (!input->csv())
    for (const DamagedBlock& b : input->counts().damaged)
      std::fprintf(stderr, "icocal apply: %s: block %llu at byte %llu skipped: %s\n",
                   args.input.c_str(), static_cast<unsigned long long>(b.index),
                   static_cast<unsigned long long>(b.offset), b.reason.c_str());
  if (input->csv() && s.malformed > s.malformed_rows.size())
    std::fprintf(stderr, "icocal apply: ... and %zu more malformed rows\n",
                 s.malformed - s.malformed_rows.size());
  if (s.malformed) {
    std::fprintf(stderr,
                 "icocal apply: %zu malformed rows were skipped (exit status %d); the other "
                 "rows were written\n",
                 s.malformed, kExitMalformedRows);
    return kExitMalformedRows;
  }
  return 0;
}

}  // namespace

void addApplyCommand(CLI::App& cli, Run& run) {
  auto args = std::make_shared<ApplyArgs>();
  auto* cmd = cli.add_subcommand(
      "apply",
      "Calibrate every sample of a recording (CSV, .cwa, .gt3x, GENEActiv .bin): A = S (V + O), "
      "or S (V + O + K (T - T0)) with a temperature term, written as CSV t,x,y,z in g. A file "
      "marked failed is refused. Exit status 3 when malformed rows or damaged blocks were "
      "skipped.");
  cmd->add_option("--cal,-c", args->calibration,
                  "Calibration file (*.icocal.json), or 'auto': the _icocal key in the "
                  "recording's header (an Axivity .cwa whose device was given one with `icocal "
                  "send`)")
      ->required();
  cmd->add_option("--input,-i", args->input,
                  "Recording in the calibration's raw units: CSV or whitespace-separated (header "
                  "t,x,y,z, x,y,z or none), or a .cwa, .gt3x or GENEActiv .bin file (in g); '-' "
                  "for standard input")
      ->required();
  cmd->add_option("--output,-o", args->output, "Calibrated CSV to write; '-' for standard output")
      ->required();
  cmd->add_option("--temperature", args->use.temperature_c,
                  "Temperature (°C) for the calibration's temperature term where the recording "
                  "gives none (without it such a recording is refused)")
      ->check(CLI::Range(-60.0, 120.0));
  cmd->add_flag("--allow-failed", args->use.allow_failed,
                "Apply a calibration file marked failed (autocal --force) anyway");
  cmd->add_flag("--quiet,-q", args->quiet, "No summary or progress bar (warnings still shown)");
  cmd->callback([&run, args] { run = [args] { return runApply(*args); }; });
}

}  // namespace icocal::cli
