// `icocal info FILE`: validate a calibration file and summarise it.
// Exit status: 0 the file is valid; 1 it is not (the message names the field).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "app/commands.hpp"
#include "core/files/calibration_file.hpp"

namespace icocal::cli {
namespace {

int runInfo(const std::string& path) {
  auto file = readCalibrationFile(path);
  if (!file) {
    std::fprintf(stderr, "icocal info: invalid: %s\n", file.error().message.c_str());
    return 1;
  }
  const CalibrationFile& f = *file;
  const FitResult& fit = f.fit;
  const SensorIdentity& id = f.sensor;
  std::printf("%s: valid %s version %d, written by icocal %s\n", path.c_str(),
              kCalibrationFileFormat, kCalibrationFileVersion, f.software_version.c_str());
  std::printf("\nDevice      %s\n", id.name.c_str());
  std::printf("            transport %s, VID:PID %04x:%04x, serial %s, profile %s\n",
              id.transport.c_str(), unsigned(id.vid), unsigned(id.pid),
              id.serial.empty() ? "(none)" : id.serial.c_str(),
              id.profile.empty() ? "(none)" : id.profile.c_str());
  std::printf("Calibrated  %s (UTC)\n", f.created.c_str());
  std::printf("Units       raw %s, nominal %g per g, zero (%g, %g, %g)", id.units.c_str(),
              id.input.sensitivity, id.input.zero(0), id.input.zero(1), id.input.zero(2));
  if (std::isfinite(id.input.range_g)) std::printf(", range ±%g g", id.input.range_g);
  std::printf(", %g Hz\n", id.rate_hz);

  std::printf("\nModel %s%s: A = S (V + O%s), %s fit, %d iterations\n", fit.model.c_str(),
              f.temperature ? " + temperature" : "", f.temperature ? " + K (T − T0)" : "",
              std::string(toString(fit.method)).c_str(), fit.iterations);
  const Params p = fit.calibration.toParams();
  for (int i = 0; i < 6; ++i)
    if (fit.held[std::size_t(i)])
      std::printf("  %-3s = %10.6f   held\n", kParameterNames[i], p(i));
    else
      std::printf("  %-3s = %10.6f ± %.6f\n", kParameterNames[i], p(i), fit.standard_errors(i));
  for (int i = 6; i < 9; ++i)
    if (fit.held[std::size_t(i)])
      std::printf("  %-3s = %9.3f   held (mg)\n", kParameterNames[i], 1000 * p(i));
    else
      std::printf("  %-3s = %9.3f ± %.3f mg\n", kParameterNames[i], 1000 * p(i),
                  1000 * fit.standard_errors(i));
  if (f.temperature) {
    const TemperatureTerm& t = *f.temperature;
    static const char* const kNames[] = {"Kx", "Ky", "Kz"};
    for (int i = 0; i < 3; ++i)
      std::printf("  %-3s = %9.3f ± %.3f mg/°C\n", kNames[i], 1000 * t.coefficients_g_per_c(i),
                  1000 * t.stderr_g_per_c(i));
    std::printf("  T0  = %9.2f °C (reference temperature)\n", t.reference_c);
  }
  std::printf("Gravity     %s\n", gravityText(f).c_str());
  for (const CalibrationSource& src : f.sources) {
    std::printf("Source      %s: %s, %zu %s", src.kind.c_str(), src.input.c_str(), src.observations,
                src.kind == "desk" ? "poses" : "still epochs");
    if (src.hours > 0) std::printf(", %.1f h", src.hours);
    std::printf("\n");
  }
  if (f.failed) {
    std::printf("FAILED      written only because it was forced; apply refuses it:\n");
    for (const std::string& r : f.failed_reasons) std::printf("            - %s\n", r.c_str());
  }

  std::size_t targets = 0, free_poses = 0;
  bool seen[kTargetCount] = {};
  double t_min = INFINITY, t_max = -INFINITY;
  for (const Observation& o : f.observations) {
    if (o.target == kFreePose) {
      ++free_poses;
    } else if (!seen[o.target]) {
      seen[o.target] = true;
      ++targets;
    }
    if (!std::isnan(o.temperature)) {
      t_min = std::min(t_min, o.temperature);
      t_max = std::max(t_max, o.temperature);
    }
  }
  double worst_mg = 0;
  for (double r : fit.residuals_g) worst_mg = std::max(worst_mg, 1000 * std::abs(r));
  std::printf("\nPoses       %zu (%zu of %d targets, %zu free)", f.observations.size(), targets,
              kTargetCount, free_poses);
  if (fit.rejected) std::printf(", %zu rejected by the fit", fit.rejected);
  std::printf("\n");
  if (std::isfinite(t_min)) std::printf("Temperature %.1f to %.1f °C\n", t_min, t_max);
  std::printf("D-efficiency %.2f %%, G-efficiency %.2f %%\n", 100 * fit.design.d_efficiency,
              100 * fit.design.g_efficiency);
  std::printf(
      "Error of |a| − 1 g: %.2f mg before, %.2f mg after (mean absolute); worst pose "
      "%.2f mg\n",
      fit.error_before_mg, fit.error_after_mg, worst_mg);
  if (f.gyro) std::printf("%s", gyroBlockText(*f.gyro).c_str());
  for (const std::string& w : fit.warnings) std::printf("warning: %s\n", w.c_str());
  return 0;
}

}  // namespace

void addInfoCommand(CLI::App& cli, Run& run) {
  auto path = std::make_shared<std::string>();
  auto* cmd = cli.add_subcommand("info", "Validate a calibration file and summarise it");
  cmd->add_option("file", *path, "Calibration file (*.icocal.json)")->required();
  cmd->callback([&run, path] { run = [path] { return runInfo(*path); }; });
}

}  // namespace icocal::cli
