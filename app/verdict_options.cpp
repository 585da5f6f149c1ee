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

Result<GravitySetting> applyVerdictOptions(const VerdictArgs& a, FitOptions& fit,
                                           double profile_pose_error_g, PoseErrorSetting* used) {
  if (a.model == "auto") {
    fit.held.reset();
  } else if (auto held = heldForModel(a.model)) {
    fit.held = *held;
  } else {
    return Error{"--model must be auto, symmetric-9 or offset-scale-6 (not '" + a.model + "')"};
  }
  PoseErrorSetting pose;
  if (!std::isnan(a.pose_error_mg)) {
    if (!(a.pose_error_mg >= 0.0 && a.pose_error_mg <= 100.0))
      return Error{"--pose-error must be 0–100 mg (a MEMS part: 1–3)"};
    pose.g = a.pose_error_mg / 1000.0;
    pose.source = "given (--pose-error)";
  } else if (profile_pose_error_g >= 0.0 && profile_pose_error_g <= 0.1) {
    pose.g = profile_pose_error_g;
    pose.source = "the sensor profile's, from the recording";
  }
  fit.pose_model_error_g = pose.g;
  if (used) *used = pose;
  const bool given = std::isfinite(a.gravity_m_s2), located = std::isfinite(a.latitude_deg);
  if (given && located) return Error{"give --gravity or --latitude, not both"};
  if (given) {
    auto g = gravityFromValue(a.gravity_m_s2);
    if (!g) return Error{"--gravity: " + g.error().message};
    return g;
  }
  if (located) {
    auto g = gravityFromLatitude(a.latitude_deg, a.altitude_m);
    if (!g) return Error{"--latitude/--altitude: " + g.error().message};
    return g;
  }
  if (a.altitude_m != 0.0) return Error{"--altitude needs --latitude"};
  return GravitySetting{};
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
