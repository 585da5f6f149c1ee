// `icocal demo`: a simulated ADXL345 toured through the 12 targets, captured by the same
// stillness detector and Session the app uses, with the report at the end.
#include <cmath>
#include <cstdio>
#include <memory>

#include "app/commands.hpp"
#include "core/capture/session.hpp"
#include "core/capture/simulator.hpp"

namespace icocal::cli {
namespace {

struct DemoArgs {
  std::uint64_t seed = 1;
  double tilt_deg = 3.0;
  double dropouts = 0.0;
  double hold_s = 3.0;
  double pose_error_mg = 0.0;
  double noise_correlation_s = 0.0;
  std::string journal;
};

void printReport(const SessionSnapshot& snap, const SimulatedSensor& sensor) {
  std::printf("\n%zu poses, %.0f %% of the targets, design rank %d\n", snap.poses.size(),
              100 * snap.coverage, snap.rank);
  if (!snap.fit) {
    std::printf("No fit yet: %s\n", snap.no_fit_reason.c_str());
    return;
  }
  const FitResult& fit = *snap.fit;
  const Params p = fit.calibration.toParams();
  const Params truth = sensor.truth.toParams();
  const Params& se = fit.standard_errors;
  std::printf("\nCalibration A = S (V + O), %s fit (%d iterations)\n",
              std::string(toString(fit.method)).c_str(), fit.iterations);
  std::printf("              estimate ± standard error        truth    error/SE\n");
  for (int i = 0; i < 9; ++i) {
    const double unit = i < 6 ? 1.0 : 1000.0;  // offsets in mg
    std::printf("  %-3s %12.6f ± %-10.6f %s %12.6f  %6.2f\n", kParameterNames[i], p(i) * unit,
                se(i) * unit, i < 6 ? "  " : "mg", truth(i) * unit, (p(i) - truth(i)) / se(i));
  }
  std::printf("\n  D-efficiency (posterior)  %.2f %%\n", 100 * fit.design.d_efficiency);
  std::printf("  G-efficiency              %.2f %%\n", 100 * fit.design.g_efficiency);
  std::printf("  RMS of |a| − 1 g          %.2f mg → %.2f mg\n",
              1000 * std::sqrt(fit.mse_before_g2), 1000 * std::sqrt(fit.mse_after_g2));
  std::printf("\n  pose  target  samples  residual (mg)  leave-one-out (mg)\n");
  for (std::size_t k = 0; k < snap.poses.size(); ++k) {
    const PoseReport& r = snap.poses[k];
    std::printf("  %4zu  %6d  %7zu  %13.2f  %18.2f%s\n", k + 1, r.observation.target + 1,
                r.observation.samples, r.residual_mg, r.loo_residual_mg,
                r.outlier ? "  outlier" : "");
  }
}

int runDemo(const DemoArgs& args) {
  if (!(args.tilt_deg >= 0 && args.tilt_deg < 30) || !(args.dropouts >= 0 && args.dropouts < 1) ||
      !(args.hold_s > 2.6) || !(args.pose_error_mg >= 0 && args.pose_error_mg <= 100) ||
      !(args.noise_correlation_s >= 0 && args.noise_correlation_s <= 10)) {
    std::fprintf(stderr,
                 "icocal demo: --tilt must be 0–30°, --dropouts 0–1, --hold over 2.6 s "
                 "(0.5 s window + 2 s hold), --pose-error 0–100 mg, --noise-correlation "
                 "0–10 s\n");
    return 2;
  }
  SimulatedSensor sensor = SimulatedSensor::adxl345(args.seed);
  sensor.pose_error_g = args.pose_error_mg / 1000.0;
  sensor.noise_correlation_s = args.noise_correlation_s;
  TourOptions tour_options;
  tour_options.seed = args.seed;
  tour_options.tilt_error_deg = args.tilt_deg;
  tour_options.dropout_probability = args.dropouts;
  tour_options.hold_s = args.hold_s;
  SimulatedTour tour(sensor, tour_options);
  SensorIdentity device;
  device.name = "simulated ADXL345 (seed " + std::to_string(args.seed) + ")";
  device.serial = "SIM-" + std::to_string(args.seed);
  device.profile = "adxl345";
  device.input = sensor.units;
  device.rate_hz = tour_options.rate_hz;
  Session session(device);
  if (!args.journal.empty()) {
    auto st = session.startJournal(args.journal);
    if (!st) {
      std::fprintf(stderr, "icocal demo: %s\n", st.error().message.c_str());
      return 1;
    }
  }
  std::printf("icocal demo: %s toured through the 12 icosahedron targets\n", device.name.c_str());
  std::printf(
      "  true S and O drawn from the datasheet ranges, noise %.1f mg rms per axis at "
      "%.0f Hz, tilt errors up to %.1f°, holds of %.1f s\n",
      sensor.noise_g * 1000, tour_options.rate_hz, args.tilt_deg, args.hold_s);
  Sample s;
  while (tour.next(s)) {
    if (!session.feed(s)) continue;
    const SessionSnapshot& snap = session.snapshot();
    const PoseReport& pose = snap.poses.back();
    std::printf("  t = %6.2f s  pose %2zu: target %2d, %zu samples, %4.1f° from it", s.t,
                snap.poses.size(), pose.observation.target + 1, pose.observation.samples,
                pose.target_angle_deg);
    if (snap.fit && snap.fit->dof > 0) {
      std::printf("; D-eff %.1f %%, residual RMS %.2f mg", 100 * snap.fit->design.d_efficiency,
                  snap.residual_rms_mg);
    } else if (snap.fit) {
      std::printf("; D-eff %.1f %%, fits exactly (no residual before a 10th pose)",
                  100 * snap.fit->design.d_efficiency);
    } else {
      std::printf("; rank %d, %zu more target%s needed for a fit", snap.rank,
                  snap.targets_needed.size(), snap.targets_needed.size() == 1 ? "" : "s");
    }
    std::printf("\n");
  }
  const SessionSnapshot& snap = session.snapshot();
  printReport(snap, sensor);
  const RejectedSamples& r = snap.samples.rejected;
  std::printf(
      "\nSamples: %llu received, %llu accepted; %llu gaps (%llu lost to dropouts), "
      "%llu saturated, %llu NaN/Inf, %llu time backwards\n",
      static_cast<unsigned long long>(snap.samples.received),
      static_cast<unsigned long long>(snap.samples.accepted),
      static_cast<unsigned long long>(r.gaps),
      static_cast<unsigned long long>(tour.droppedSamples()),
      static_cast<unsigned long long>(r.saturated), static_cast<unsigned long long>(r.non_finite),
      static_cast<unsigned long long>(r.time_backwards));
  std::printf("\nVerdict: %s\n", snap.verdict.good_enough ? "good enough" : "not yet");
  for (const std::string& reason : snap.verdict.reasons) std::printf("  - %s\n", reason.c_str());
  if (!args.journal.empty()) std::printf("\nSession journal: %s\n", args.journal.c_str());
  return snap.verdict.good_enough ? 0 : 1;
}

}  // namespace

void addDemoCommand(CLI::App& cli, Run& run) {
  auto args = std::make_shared<DemoArgs>();
  auto* cmd = cli.add_subcommand(
      "demo", "Simulate a 12-pose calibration of a virtual ADXL345 and print the report");
  cmd->add_option("--seed", args->seed, "Seed of the simulated sensor and tour (default 1)");
  cmd->add_option("--tilt", args->tilt_deg, "Largest tilt error of a hold, degrees (default 3)");
  cmd->add_option("--dropouts", args->dropouts, "Chance a sample is lost (default 0)");
  cmd->add_option("--hold", args->hold_s, "Seconds held at each target (default 3)");
  cmd->add_option("--pose-error", args->pose_error_mg,
                  "Per-pose model error of the simulated part, mg rms per axis (default 0; a "
                  "MEMS part: 2)");
  cmd->add_option("--noise-correlation", args->noise_correlation_s,
                  "Correlation time of its AR(1) noise, s (default 0: white; hand-held: 0.1)");
  cmd->add_option("--journal", args->journal, "Journal the session to this new file");
  cmd->callback([&run, args] { run = [args] { return runDemo(*args); }; });
}

}  // namespace icocal::cli
