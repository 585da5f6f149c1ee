// `icocal fit`: calibrate from a table of averaged static poses.
#include <cmath>
#include <cstdio>

#include "app/commands.hpp"
#include "core/files/fit_json.hpp"
#include "core/files/recording.hpp"
#include "core/model/fit.hpp"

namespace icocal::cli {
namespace {

struct FitArgs {
  std::string input;
  double scale = 1.0;
  std::string method = "geometric";
  bool json = false;
};

void printFit(const FitResult& fit, double fallback_sigma_g) {
  const Params p = fit.calibration.toParams();
  const Params& se = fit.standard_errors;
  std::printf("Calibration A = S (V + O), %s fit of %zu poses (%d iterations)\n",
              std::string(toString(fit.method)).c_str(), fit.observations, fit.iterations);
  std::printf("\nS (dimensionless)                      ± standard error\n");
  for (int i = 0; i < 3; ++i) {
    std::printf("  ");
    for (int k = 0; k < 3; ++k) std::printf(" %10.6f", fit.calibration.S(i, k));
    std::printf("\n");
  }
  for (int i = 0; i < 6; ++i)
    std::printf("  %-3s = %10.6f ± %.6f\n", kParameterNames[i], p(i), se(i));
  std::printf("\nO (mg)\n");
  for (int i = 6; i < 9; ++i)
    std::printf("  %-3s = %9.3f ± %.3f mg\n", kParameterNames[i], 1000 * p(i), 1000 * se(i));
  std::printf("\nD-efficiency (posterior)  %.2f %%\n", 100 * fit.design.d_efficiency);
  std::printf("G-efficiency              %.2f %%\n", 100 * fit.design.g_efficiency);
  std::printf("MSE of |a| − 1 g          %.3e g² → %.3e g²\n", fit.mse_before_g2, fit.mse_after_g2);
  std::printf("RMS of |a| − 1 g          %.2f mg → %.2f mg\n", 1000 * std::sqrt(fit.mse_before_g2),
              1000 * std::sqrt(fit.mse_after_g2));
  std::printf("calibration error         %.2f mg → %.2f mg (mean |(|a| − 1 g)|)\n",
              fit.error_before_mg, fit.error_after_mg);
  if (fit.dof > 0 && fit.noise_from_residuals)
    std::printf("pose noise                %.2f mg per axis, estimated from the scatter (%d dof)\n",
                1000 * fallback_sigma_g * std::sqrt(fit.covariance_scale), fit.dof);
  else if (fit.dof > 0)
    std::printf("χ²/dof                    %.2f (%d dof; standard errors scaled by %.2f)\n",
                fit.chi2 / fit.dof, fit.dof, std::sqrt(fit.covariance_scale));
  if (fit.rejected) std::printf("rejected rows             %zu\n", fit.rejected);
  for (const std::string& w : fit.warnings) std::printf("\nwarning: %s\n", w.c_str());
}

int runFit(const FitArgs& args) {
  const auto method = parseFitMethod(args.method);
  if (!method) {
    std::fprintf(stderr, "icocal fit: unknown method '%s' (use geometric, closed or recursive)\n",
                 args.method.c_str());
    return 2;
  }
  if (!(args.scale > 0) || !std::isfinite(args.scale)) {
    std::fprintf(stderr, "icocal fit: --scale must be a positive number of input units per g\n");
    return 2;
  }
  auto reader = RecordingReader::open(args.input);
  if (!reader) {
    std::fprintf(stderr, "icocal fit: %s\n", reader.error().message.c_str());
    return 1;
  }
  std::vector<Observation> poses;
  Sample s;
  while (reader->next(s)) {
    Observation o;
    o.mean = Vec3(s.axes[0], s.axes[1], s.axes[2]) / args.scale;
    o.temperature = s.temperature;
    poses.push_back(o);
  }
  if (reader->readError()) {
    std::fprintf(stderr, "icocal fit: %s\n", reader->readError()->message.c_str());
    return 1;
  }
  for (const MalformedRow& row : reader->malformedRows())
    std::fprintf(stderr, "icocal fit: %s:%zu rejected: %s\n", args.input.c_str(), row.line,
                 row.reason.c_str());

  FitOptions options;
  options.method = *method;
  auto fit = fitCalibration(poses, options);
  if (!fit) {
    std::fprintf(stderr, "icocal fit: cannot calibrate from %s: %s\n", args.input.c_str(),
                 fit.error().message.c_str());
    return 1;
  }
  fit->rejected += reader->malformedCount();
  if (args.json) {
    std::printf("%s\n", fitResultToJson(*fit).dump(2).c_str());
  } else {
    printFit(*fit, options.fallback_sigma_g);
  }
  return 0;
}

}  // namespace

void addFitCommand(CLI::App& cli, Run& run) {
  auto args = std::make_shared<FitArgs>();
  auto* cmd = cli.add_subcommand("fit",
                                 "Calibrate from averaged static poses (one per row, "
                                 "header x,y,z)");
  cmd->add_option("--input,-i", args->input, "CSV of poses, header x,y,z")->required();
  cmd->add_option("--scale", args->scale, "Input units per g (default 1: input in g)");
  cmd->add_option("--method", args->method, "geometric (default), closed or recursive");
  cmd->add_flag("--json", args->json, "Print JSON");
  cmd->callback([&run, args] { run = [args] { return runFit(*args); }; });
}

}  // namespace icocal::cli
