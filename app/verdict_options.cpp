#include "app/verdict_options.hpp"

#include <cstdio>

namespace icocal::cli {

void addVerdictOptions(CLI::App* cmd, VerdictArgs& a) {
  cmd->add_option("--model", a.model,
                  "auto (default: hold the cross-axis terms the poses cannot determine), "
                  "symmetric-9 or offset-scale-6 (GGIR's and actipy's model)");
  cmd->add_option("--gravity", a.gravity_m_s2,
                  "Local gravity in m/s², recorded in the calibration file");
  cmd->add_option("--latitude", a.latitude_deg,
                  "Latitude in degrees (north positive): local gravity from WGS-84");
  cmd->add_option("--altitude", a.altitude_m,
                  "Altitude in metres with --latitude (free-air correction; default 0)");
  cmd->add_option("--pose-error", a.pose_error_mg,
                  "Per-pose model error of the sensor, mg (default: a recording's profile "
                  "figure, else 2, a MEMS part)");
}

void printVerdict(const FitResult& fit, const PosesVerdict& v, const GravitySetting& g) {
  std::printf("\nModel: %s", fit.model.c_str());
  if (fit.held != kFitAll) {
    std::string names;
    for (const std::string& n : heldNames(fit.held)) names += (names.empty() ? "" : ", ") + n;
    std::printf(" (%s held at 0: not calibrated)", names.c_str());
  }
  std::printf("\nLocal gravity: %s\n", gravitySettingText(g).c_str());
  if (std::isfinite(v.temperature_span_c))
    std::printf("Temperature span: %.1f °C over the poses\n", v.temperature_span_c);
  std::printf("\nVerdict: %s\n", v.verdict.good_enough ? "good enough" : "not yet");
  for (const std::string& r : v.verdict.reasons) std::printf("  - %s\n", r.c_str());
}

}  // namespace icocal::cli
