// `icocal calibrate`: find the still windows of a raw recording (free poses), fit, report.
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include "app/commands.hpp"
#include "app/gyro_output.hpp"
#include "app/verdict_options.hpp"
#include "core/capture/stillness.hpp"
#include "core/files/calibration_file.hpp"
#include "core/files/export.hpp"
#include "core/files/fit_json.hpp"
#include "core/files/recording.hpp"
#include "core/files/recording_base.hpp"
#include "core/model/fit.hpp"

namespace icocal::cli {
namespace {

// Recordings keep their whole still segments, so a pose needs less hold than the live capture's
// 2 s (which leaves room for the operator): 1 s of stillness after the 0.5 s window and the
// onset trim finds 2.5 s holds (docs/calibration-file.md, "Recordings"). --hold overrides it.
constexpr double kRecordingHoldS = 1.0;

struct CalibrateArgs {
  std::string input;
  double scale = NAN;        ///< NaN: the file's own units (header), else 1
  std::vector<double> zero;  ///< empty: the file's own zero, else 0
  double range_g = NAN;      ///< NaN: the file's own range, else none
  double rate_hz = NAN;      ///< files without a time column
  std::string time_unit = "auto";
  double hold_s = kRecordingHoldS;
  double window_s = StillnessOptions{}.window_s;
  double max_sd_mg = StillnessOptions{}.max_sd_g * 1000.0;
  std::string method = "geometric";
  bool json = false;
  std::string out;
  std::string in_use;  ///< --cal FILE|auto: the calibration in use, checked on the same poses
  std::string prior;   ///< a free-living result or recording whose still bouts join the fit
  VerdictArgs verdict;
  GyroArgs gyro;
};

// --cal: the calibration the device uses now, on the same still poses as the new fit, so the
// user sees whether it is still good. RMS and largest of |A(v)| − 1 g over the windows.
struct InUseCheck {
  std::string name;  ///< the file, or "the _icocal key in its header"
  CalibrationFile file;
  double rms_mg = NAN, max_mg = NAN;
  std::size_t poses = 0;
};

// The calibration in use is "still good" when its RMS on the poses is within this of the new
// fit's (which is fitted to these very poses, so it is the lower one as a rule).
constexpr double kStillGoodMarginMg = 1.0;

void measureInUse(InUseCheck& check, const std::vector<Observation>& windows) {
  double sum2 = 0.0, worst = 0.0;
  for (const Observation& o : windows) {
    const double r = (check.file.calibratedFromG(o.mean, o.temperature).norm() - 1.0) * 1000.0;
    sum2 += r * r;
    worst = std::max(worst, std::abs(r));
  }
  check.poses = windows.size();
  if (!windows.empty()) {
    check.rms_mg = std::sqrt(sum2 / static_cast<double>(windows.size()));
    check.max_mg = worst;
  }
}

void printInUse(const InUseCheck& check, const FitResult* fit) {
  std::printf("\nCalibration in use: %s (%s, created %s)\n", check.name.c_str(),
              check.file.sensor.name.c_str(), check.file.created.c_str());
  if (check.poses == 0) {
    std::printf("  no still pose to check it on\n");
    return;
  }
  std::printf("  RMS of |a| − 1 g on these %zu poses  %.2f mg (largest %.2f mg)\n", check.poses,
              check.rms_mg, check.max_mg);
  if (!fit) return;
  const double now_mg = 1000.0 * std::sqrt(fit->mse_after_g2);
  std::printf("  the new fit on the same poses         %.2f mg\n", now_mg);
  std::printf("  %s\n", check.rms_mg <= now_mg + kStillGoodMarginMg
                            ? "The calibration in use is within 1 mg of the new fit: it is still "
                              "good."
                            : "The new fit is better by more than 1 mg: the calibration in use "
                              "has drifted; consider replacing it (icocal send for an Axivity).");
}

void printReport(const CalibrateArgs& args, const RecordingReader& reader, const InputUnits& units,
                 const std::string& units_note, const StillWindows& found, std::size_t malformed,
                 const RecordingOutcome* prior, const FitResult* fit, const std::string& error) {
  const double span = found.t_last - found.t_first;
  std::printf("Recording %s: %s\n", args.input.c_str(), reader.describe().c_str());
  std::printf("  %zu samples over %.1f s", reader.samplesRead(), span);
  if (span > 0 && found.accepted > 1)
    std::printf(" (%.1f Hz)", static_cast<double>(found.accepted - 1) / span);
  std::printf("; v = (x − %g) / %g per g%s\n", units.zero.x(), units.sensitivity,
              units_note.c_str());
  const RejectedSamples& r = found.rejected;
  std::printf(
      "  rejected: %zu malformed rows, %llu NaN/Inf, %llu time backwards, %llu saturated, "
      "%llu gaps\n",
      malformed, static_cast<unsigned long long>(r.non_finite),
      static_cast<unsigned long long>(r.time_backwards),
      static_cast<unsigned long long>(r.saturated), static_cast<unsigned long long>(r.gaps));
  for (const MalformedRow& row : reader.malformedRows())
    std::printf("    line %zu: %s\n", row.line, row.reason.c_str());
  if (prior) {
    std::printf("\nPrior (free-living) %s\n  %s\n", args.prior.c_str(), prior->summary.c_str());
    if (prior->base.has_temperature) {
      const Vec3& k = prior->base.k_g_per_c;
      std::printf(
          "  its temperature term K = (%.4f, %.4f, %.4f) mg/°C at T0 = %.2f °C moves the "
          "bouts and the desk poses with a temperature to T0\n",
          1000 * k.x(), 1000 * k.y(), 1000 * k.z(), prior->base.reference_c);
    }
    for (const std::string& w : prior->warnings)
      std::printf("  note: on its own the free-living fit did not pass: %s\n", w.c_str());
  }
  std::printf("\nStill windows (each axis SD < %.1f mg over %.2f s, held ≥ %.1f s): %zu\n",
              args.max_sd_mg, args.window_s, args.hold_s, found.windows.size());
  std::printf(
      "     #   t_start     t_end       n     mean x     mean y     mean z (g)  |V|−1 (mg)");
  std::printf(fit ? "  |A|−1 (mg)\n" : "\n");
  for (std::size_t k = 0; k < found.windows.size(); ++k) {
    const Observation& o = found.windows[k];
    std::printf("  %4zu  %8.2f  %8.2f  %6zu  %9.5f  %9.5f  %9.5f  %10.2f", k + 1, o.t_start,
                o.t_end, o.samples, o.mean.x(), o.mean.y(), o.mean.z(),
                (o.mean.norm() - 1.0) * 1000.0);
    if (fit) std::printf("  %10.2f", geometricResidual(fit->calibration, o.mean) * 1000.0);
    std::printf("\n");
  }
  if (!fit) {
    std::printf("\nNo calibration: %s\n", error.c_str());
    return;
  }
  const Params p = fit->calibration.toParams();
  const Params& se = fit->standard_errors;
  if (prior) {
    std::printf(
        "\nCalibration A = S (V + O), %s fit of %zu still bouts of the prior and %zu desk "
        "poses (%d iterations)\n",
        std::string(toString(fit->method)).c_str(), prior->base.bouts.size(), found.windows.size(),
        fit->iterations);
  } else {
    std::printf("\nCalibration A = S (V + O), %s fit of %zu poses (%d iterations)\n",
                std::string(toString(fit->method)).c_str(), fit->observations, fit->iterations);
  }
  for (int i = 0; i < 6; ++i) {
    if (fit->held[i])
      std::printf("  %-3s = %10.6f   held (not calibrated)\n", kParameterNames[i], p(i));
    else
      std::printf("  %-3s = %10.6f ± %.6f\n", kParameterNames[i], p(i), se(i));
  }
  for (int i = 6; i < 9; ++i)
    std::printf("  %-3s = %9.3f ± %.3f mg\n", kParameterNames[i], 1000 * p(i), 1000 * se(i));
  std::printf("  D-efficiency (posterior)  %.2f %%\n", 100 * fit->design.d_efficiency);
  std::printf("  G-efficiency              %.2f %%\n", 100 * fit->design.g_efficiency);
  std::printf("  MSE of |a| − 1 g          %.3e g² → %.3e g²\n", fit->mse_before_g2,
              fit->mse_after_g2);
  std::printf("  RMS of |a| − 1 g          %.2f mg → %.2f mg\n",
              1000 * std::sqrt(fit->mse_before_g2), 1000 * std::sqrt(fit->mse_after_g2));
  for (const std::string& w : fit->warnings) std::printf("\nwarning: %s\n", w.c_str());
}

int runCalibrate(const CalibrateArgs& args) {
  const auto method = parseFitMethod(args.method);
  if (!method) {
    std::fprintf(stderr, "icocal calibrate: unknown method '%s' (geometric, closed, recursive)\n",
                 args.method.c_str());
    return 2;
  }
  if (!std::isnan(args.scale) && (!(args.scale > 0) || !std::isfinite(args.scale))) {
    std::fprintf(stderr, "icocal calibrate: --scale must be a positive number of units per g\n");
    return 2;
  }
  if (!args.zero.empty() && args.zero.size() != 1 && args.zero.size() != 3) {
    std::fprintf(stderr, "icocal calibrate: --zero takes one value, or three (x y z)\n");
    return 2;
  }
  if (!(args.hold_s > 0 && args.window_s > 0 && args.max_sd_mg > 0)) {
    std::fprintf(stderr, "icocal calibrate: --hold, --window and --max-sd must be positive\n");
    return 2;
  }
  if (!std::isnan(args.rate_hz) && (!(args.rate_hz > 0) || !std::isfinite(args.rate_hz))) {
    std::fprintf(stderr, "icocal calibrate: --rate must be a positive sample rate in Hz\n");
    return 2;
  }
  const auto time_unit = parseTimeUnit(args.time_unit);
  if (!time_unit) {
    std::fprintf(stderr, "icocal calibrate: --time-unit takes s, ms, us or ns, not '%s'\n",
                 args.time_unit.c_str());
    return 2;
  }
  std::optional<RecordingOutcome> prior;
  if (!args.prior.empty()) {
    auto read = readRecordingBase(args.prior);
    if (!read) {
      std::fprintf(stderr, "icocal calibrate: --prior %s: %s\n", args.prior.c_str(),
                   read.error().message.c_str());
      return 1;
    }
    prior = std::move(*read);
  }
  if (const std::string bad = checkGyroOptions(args.gyro); !bad.empty()) {
    std::fprintf(stderr, "icocal calibrate: %s\n", bad.c_str());
    return 2;
  }
  ReaderOptions read_options;
  read_options.keep_gyroscope = !args.gyro.skip;
  read_options.rate_hz = args.rate_hz;
  read_options.time_unit = *time_unit;
  auto reader = RecordingReader::open(args.input, read_options);
  if (!reader) {
    std::fprintf(stderr, "icocal calibrate: %s\n", reader.error().message.c_str());
    return 1;
  }
  std::optional<InUseCheck> in_use;
  if (!args.in_use.empty()) {
    InUseCheck check;
    auto file = args.in_use == "auto" ? calibrationFromRecording(*reader)
                                      : readCalibrationFile(args.in_use);
    if (!file) {
      std::fprintf(stderr, "icocal calibrate: --cal: %s\n", file.error().message.c_str());
      return 1;
    }
    check.name = args.in_use == "auto" ? "the _icocal key in its header" : args.in_use;
    check.file = std::move(*file);
    in_use = std::move(check);
  }
  if (reader->csv() && reader->layout().time_column < 0 &&
      !std::isfinite(reader->layout().row_rate_hz)) {
    std::fprintf(stderr,
                 "icocal calibrate: %s has no time column: give its sample rate with --rate HZ "
                 "(e.g. --rate 100), or add a column t in seconds\n",
                 args.input.c_str());
    return 2;
  }
  // The file's own units (an icocal recording's header, a wearable's g) unless an option says.
  InputUnits units = reader->info().units;
  std::string units_note;
  bool from_file = false;
  if (!std::isnan(args.scale)) {
    units.sensitivity = args.scale;
  } else if (units.sensitivity != 1.0) {
    from_file = true;
  }
  if (!args.zero.empty()) {
    units.zero = args.zero.size() == 3 ? Vec3(args.zero[0], args.zero[1], args.zero[2])
                                       : Vec3::Constant(args.zero[0]);
  } else if (!units.zero.isZero()) {
    from_file = true;
  }
  if (!std::isnan(args.range_g)) {
    units.range_g = args.range_g;
  } else if (std::isfinite(units.range_g)) {
    from_file = true;
  }
  if (from_file) units_note = " (units from the file)";
  if (prior && !prior->serial.empty() && !reader->info().serial.empty() &&
      prior->serial != reader->info().serial) {
    std::fprintf(stderr,
                 "icocal calibrate: --prior %s is from device %s, %s from device %s: a "
                 "calibration belongs to one device; give the prior of this device\n",
                 args.prior.c_str(), prior->serial.c_str(), args.input.c_str(),
                 reader->info().serial.c_str());
    return 2;
  }
  StillnessOptions still;
  still.hold_s = args.hold_s;
  still.window_s = args.window_s;
  still.max_sd_g = args.max_sd_mg / 1000.0;

  GyroOutcome gyro;
  const StillWindows found = findWindowsWithGyro(*reader, still, units, args.gyro, gyro);
  if (reader->readError()) {
    std::fprintf(stderr, "icocal calibrate: %s\n", reader->readError()->message.c_str());
    return 1;
  }
  const std::size_t malformed = reader->malformedCount();
  FitOptions fit_options;
  fit_options.method = *method;
  // A recording by `icocal stream --record` carries its profile's per-pose model error.
  double profile_pose_error_g = NAN;
  for (const auto& [key, value] : reader->info().metadata)
    if (double mg = NAN;
        key == "pose_error_mg" &&
        std::from_chars(value.data(), value.data() + value.size(), mg).ec == std::errc{})
      profile_pose_error_g = mg / 1000.0;
  PoseErrorSetting pose_error;
  auto gravity = applyVerdictOptions(args.verdict, fit_options, profile_pose_error_g, &pose_error);
  if (!gravity) {
    std::fprintf(stderr, "icocal calibrate: %s\n", gravity.error().message.c_str());
    return 2;
  }
  // With a prior, its bouts come first (the order of the fit's residuals), then the desk poses.
  const std::vector<Observation> fitted =
      prior ? combinedObservations(prior->base, found.windows) : found.windows;
  const std::size_t bouts = prior ? prior->base.bouts.size() : 0;
  auto fit = fitCalibration(fitted, fit_options);
  std::string error = fit ? std::string() : fit.error().message;
  // Still poses read about 1 g. Far from it, the units are wrong, not the sensor.
  double mean_norm = 0.0;
  for (const Observation& o : found.windows) mean_norm += o.mean.norm();
  if (!found.windows.empty()) mean_norm /= static_cast<double>(found.windows.size());
  std::string hint;
  if (!found.windows.empty() && (mean_norm > 1.5 || mean_norm < 0.5)) {
    char text[320];
    std::snprintf(text, sizeof text,
                  "The still windows read %.3g g on average, not about 1 g: check --scale (input "
                  "units per g) and --zero (the zero-g reading; 32768 for a 16-bit ADC centred "
                  "on it).",
                  mean_norm);
    hint = text;
    if (!fit) error = hint + " " + error;
  }
  const FitResult* result = fit ? &fit.value() : nullptr;
  PosesVerdict verdict;
  if (result) {
    const VerdictThresholds thresholds =
        prior ? thresholdsWithBase(VerdictThresholds{}, prior->base) : VerdictThresholds{};
    verdict = judgePoses(fitted, *result, 1000.0 * std::sqrt(result->mse_after_g2), fit_options,
                         thresholds, bouts);
  } else {
    verdict.verdict.reasons.push_back(error);
    verdict.temperature_span_c = temperatureSpan(fitted);
  }

  if (in_use) measureInUse(*in_use, found.windows);
  if (result) fitRecordingGyro(gyro, found.windows, *result, fit_options, args.gyro);

  if (args.json) {
    nlohmann::json j = result ? fitResultToJson(*result) : nlohmann::json::object();
    if (in_use) {
      j["calibration_in_use"] = {{"source", in_use->name},
                                 {"created", in_use->file.created},
                                 {"poses", in_use->poses},
                                 {"rms_mg", in_use->rms_mg},
                                 {"max_mg", in_use->max_mg}};
      if (result) {
        const double fit_mg = 1000.0 * std::sqrt(result->mse_after_g2);
        j["calibration_in_use"]["fit_rms_mg"] = fit_mg;
        j["calibration_in_use"]["still_good"] = in_use->rms_mg <= fit_mg + kStillGoodMarginMg;
      }
    }
    addVerdictJson(j, verdict, *gravity);
    j["pose_error_mg"] = pose_error.g * 1000.0;
    j["pose_error_source"] = pose_error.source;
    if (!result) j["error"] = error;
    if (!hint.empty()) j["hint"] = hint;
    if (gyro.present) j["gyro"] = gyroJson(gyro);
    j["windows"] = found.windows.size();
    j["rejected_samples"] = found.rejected.total() + malformed;
    j["rejected_by_cause"] = {{"malformed_rows", malformed},
                              {"non_finite", found.rejected.non_finite},
                              {"time_backwards", found.rejected.time_backwards},
                              {"saturated", found.rejected.saturated},
                              {"gaps", found.rejected.gaps}};
    nlohmann::json list = nlohmann::json::array();
    for (const Observation& o : found.windows) {
      list.push_back(
          {{"t_start", o.t_start}, {"t_end", o.t_end}, {"n", o.samples}, {"mean", toJson(o.mean)}});
    }
    j["still_windows"] = list;
    if (prior) {
      const RecordingBase& b = prior->base;
      nlohmann::json top_up = nlohmann::json::array();
      for (int k : b.top_up_targets) top_up.push_back(k + 1);
      j["prior"] = {{"input", args.prior},
                    {"bouts", b.bouts.size()},
                    {"hours", b.hours},
                    {"d_efficiency", b.d_efficiency},
                    {"suggested_targets", top_up},
                    {"temperature_coefficients",
                     b.has_temperature ? toJson(b.k_g_per_c) : nlohmann::json(nullptr)},
                    {"reference_temperature_c",
                     b.has_temperature ? nlohmann::json(b.reference_c) : nlohmann::json(nullptr)},
                    {"warnings", prior->warnings}};
    }
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    printReport(args, *reader, units, units_note, found, malformed, prior ? &*prior : nullptr,
                result, error);
    if (result && !hint.empty()) std::printf("\nwarning: %s\n", hint.c_str());
    if (result) {
      std::printf("\nPer-pose model error: %.1f mg (%s)", pose_error.g * 1000.0,
                  pose_error.source.c_str());
      printVerdict(*result, verdict, *gravity);
    }
    if (in_use) printInUse(*in_use, result);
    printGyro(gyro);
  }
  if (!result) {
    if (!args.json) std::fprintf(stderr, "icocal calibrate: cannot calibrate: %s\n", error.c_str());
    return 1;
  }
  if (!args.out.empty()) {
    SensorIdentity sensor;
    sensor.name = "recording " + args.input;
    sensor.serial = reader->info().serial;
    sensor.transport = "replay";
    sensor.units = "input units";
    sensor.input = units;
    const double span = found.t_last - found.t_first;
    sensor.rate_hz =
        span > 0 && found.accepted > 1 ? static_cast<double>(found.accepted - 1) / span : 0.0;
    auto file =
        prior ? makeCombinedCalibrationFile(sensor, *result, prior->base, found.windows, args.input)
              : makeCalibrationFile(sensor, *result, found.windows);
    if (file) file->gravity = *gravity;
    if (!file) {
      std::fprintf(stderr, "icocal calibrate: %s\n", file.error().message.c_str());
      return 1;
    }
    auto st = writeCalibrationFile(args.out, *file);
    if (!st) {
      std::fprintf(stderr, "icocal calibrate: %s\n", st.error().message.c_str());
      return 1;
    }
    if (!args.json) std::printf("\nWrote %s\n", args.out.c_str());
  }
  return 0;
}

}  // namespace

void addCalibrateCommand(CLI::App& cli, Run& run) {
  auto args = std::make_shared<CalibrateArgs>();
  auto* cmd = cli.add_subcommand(
      "calibrate",
      "Calibrate from a raw recording: its still windows become free poses (header t,x,y,z or "
      "plain 't x y z' rows)");
  cmd->add_option("--input,-i", args->input, "Recording (CSV or whitespace-separated)")->required();
  cmd->add_option("--scale", args->scale,
                  "Input units per g (default: the file's '# sensitivity_per_g:' header, else 1)");
  cmd->add_option("--zero", args->zero,
                  "Zero-g reading in input units, one value or x y z (a 16-bit ADC: 32768)")
      ->expected(1, 3);
  cmd->add_option("--range", args->range_g,
                  "Full-scale range in g: readings at it are saturated (default: the file's)");
  cmd->add_option("--rate", args->rate_hz,
                  "Sample rate in Hz of a file without a time column (t = row / rate)");
  cmd->add_option("--time-unit", args->time_unit,
                  "Unit of the time column: s, ms, us or ns (default: from its name or values)");
  cmd->add_option("--hold", args->hold_s,
                  "Seconds a pose must stay still after the window (default 1 for recordings)");
  cmd->add_option("--window", args->window_s, "Seconds of the motion window (default 0.5)");
  cmd->add_option("--max-sd", args->max_sd_mg, "Per-axis SD under which it is still, mg (13)");
  cmd->add_option("--method", args->method, "geometric (default), closed or recursive");
  cmd->add_flag("--json", args->json, "Print JSON");
  cmd->add_option("--out,-o", args->out, "Write the calibration file (*.icocal.json)");
  cmd->add_option("--cal,-c", args->in_use,
                  "The calibration in use (*.icocal.json, or 'auto': the _icocal key in a .cwa "
                  "header): its error on the same poses is shown beside the new fit's");
  cmd->add_option("--prior", args->prior,
                  "A free-living result (icocal autocal --out) or recording of the same device: "
                  "its still bouts join the desk poses in one fit");
  addVerdictOptions(cmd, args->verdict);
  addGyroOptions(cmd, args->gyro);
  cmd->callback([&run, args] { run = [args] { return runCalibrate(*args); }; });
}

}  // namespace icocal::cli
