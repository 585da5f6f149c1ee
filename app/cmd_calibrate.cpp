// `icocal calibrate`: find the still windows of a raw recording (free poses), fit, report.
#include <cmath>
#include <cstdio>
#include <memory>

#include "app/commands.hpp"
#include "app/gyro_output.hpp"
#include "app/verdict_options.hpp"
#include "core/files/calibrate_run.hpp"

namespace icocal::cli {
namespace {

// The run's options (CalibrateFlags, shared with the Python module) and the command's own.
struct CalibrateArgs : CalibrateFlags {
  std::string input;
  bool json = false;
  std::string out;
  GyroArgs gyro;
};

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

void printReport(const CalibrateArgs& args, const CalibrateRun& run) {
  const StillWindows& found = run.found;
  const RecordingOutcome* prior = run.prior ? &*run.prior : nullptr;
  const FitResult* fit = run.fit ? &*run.fit : nullptr;
  const double span = found.t_last - found.t_first;
  std::printf("Recording %s: %s\n", args.input.c_str(), run.description.c_str());
  std::printf("  %zu samples over %.1f s", run.samples_read, span);
  if (span > 0 && found.accepted > 1)
    std::printf(" (%.1f Hz)", static_cast<double>(found.accepted - 1) / span);
  std::printf("; v = (x − %g) / %g per g%s\n", run.units.zero.x(), run.units.sensitivity,
              run.units_note.c_str());
  const RejectedSamples& r = found.rejected;
  std::printf(
      "  rejected: %zu malformed rows, %llu NaN/Inf, %llu time backwards, %llu saturated, "
      "%llu gaps\n",
      run.malformed, static_cast<unsigned long long>(r.non_finite),
      static_cast<unsigned long long>(r.time_backwards),
      static_cast<unsigned long long>(r.saturated), static_cast<unsigned long long>(r.gaps));
  for (const MalformedRow& row : run.malformed_rows)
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
    std::printf("\nNo calibration: %s\n", run.error.c_str());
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
  // The gyroscope's block (app/gyro_output.hpp) rides along the core's run.
  GyroOutcome gyro;
  CalibrateFlags flags = args;
  flags.keep_gyroscope = !args.gyro.skip;
  CalibrateHooks hooks;
  hooks.check_options = [&] { return checkGyroOptions(args.gyro); };
  hooks.find_windows = [&](RecordingReader& reader, const StillnessOptions& still,
                           const InputUnits& units) {
    return findWindowsWithGyro(reader, still, units, args.gyro, gyro);
  };
  CalibrateRefusal why = CalibrateRefusal::kFile;
  auto calibrated = calibrateRecording(args.input, flags, &why, hooks);
  if (!calibrated) {
    std::fprintf(stderr, "icocal calibrate: %s\n", calibrated.error().message.c_str());
    return static_cast<int>(why);
  }
  const CalibrateRun& run = *calibrated;
  const FitResult* result = run.fit ? &*run.fit : nullptr;
  if (result) fitRecordingGyro(gyro, run.found.windows, *result, run.fit_options, args.gyro);
  if (args.json) {
    nlohmann::json j = calibrateRunToJson(run, args);
    if (gyro.present) j["gyro"] = gyroJson(gyro);
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    printReport(args, run);
    if (result && !run.hint.empty()) std::printf("\nwarning: %s\n", run.hint.c_str());
    if (result) {
      std::printf("\nPer-pose model error: %.1f mg (%s)", run.pose_error.g * 1000.0,
                  run.pose_error.source.c_str());
      printVerdict(*result, run.verdict, run.gravity);
    }
    if (run.in_use) printInUse(*run.in_use, result);
    printGyro(gyro);
  }
  if (!result) {
    if (!args.json)
      std::fprintf(stderr, "icocal calibrate: cannot calibrate: %s\n", run.error.c_str());
    return 1;
  }
  if (!args.out.empty()) {
    auto file = calibrateRunCalibrationFile(run);
    if (file)
      if (auto st = attachGyro(*file, gyro); !st) file = st.error();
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
