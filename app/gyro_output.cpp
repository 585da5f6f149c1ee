// The gyroscope part of `icocal calibrate` (see gyro_output.hpp).
#include "app/gyro_output.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace icocal::cli {

void addGyroOptions(CLI::App* cmd, GyroArgs& args) {
  cmd->add_flag("--no-gyro", args.skip, "Do not calibrate the gyroscope of a 6-axis recording");
  cmd->add_option("--gyro-scale", args.scale,
                  "Gyro input units per °/s (default: the file's; °/s for a CSV's gx,gy,gz)");
  cmd->add_option("--gyro-zero", args.zero,
                  "Gyro zero-rate reading in input units, one value or x y z")
      ->expected(1, 3);
  cmd->add_option("--gyro-prior", args.prior,
                  "Prior for T and b: mems (±3 %, ±10 °/s; default) or factory (a calibrated "
                  "part: ±0.2 % scales, ±0.1 % misalignment, ±1 °/s)");
}

std::string checkGyroOptions(const GyroArgs& args) {
  if (!std::isnan(args.scale) && !(args.scale > 0 && std::isfinite(args.scale)))
    return "--gyro-scale must be a positive number of input units per °/s (rad/s: 0.0174533)";
  if (!args.zero.empty() && args.zero.size() != 1 && args.zero.size() != 3)
    return "--gyro-zero takes one value, or three (x y z)";
  if (args.prior != "mems" && args.prior != "factory")
    return "--gyro-prior takes mems or factory, not '" + args.prior + "'";
  return {};
}

StillWindows findWindowsWithGyro(RecordingReader& reader, const StillnessOptions& still,
                                 const InputUnits& units, const GyroArgs& args,
                                 GyroOutcome& gyro) {
  const auto next = [&](Sample& s) { return reader.next(s); };
  gyro.present = reader.info().has_gyroscope && !args.skip;
  if (!gyro.present) return findStillWindows(next, still, units);
  gyro.units = reader.info().gyro_units;
  if (!std::isnan(args.scale)) {
    gyro.units.per_deg_s = args.scale;
    gyro.units.name = std::abs(args.scale - kDegToRad) < 1e-6 * kDegToRad ? "rad/s"
                      : args.scale == 1.0                                  ? "°/s"
                                                                           : "counts";
  }
  if (!args.zero.empty())
    gyro.units.zero = args.zero.size() == 3 ? Vec3(args.zero[0], args.zero[1], args.zero[2])
                                            : Vec3::Constant(args.zero[0]);
  return findStillWindowsAndTurns(
      next, [&] { return reader.gyro(); }, still, units, gyro.units, gyro.track);
}

void fitRecordingGyro(GyroOutcome& gyro, const std::vector<Observation>& windows,
                      const FitResult& accel, const FitOptions& accel_options,
                      const GyroArgs& args) {
  if (!gyro.present) return;
  const GravityDirections g =
      gravityDirections(accel.calibration, accel.covariance, windows,
                        accel_options.pose_model_error_g, accel_options.fallback_sigma_g);
  GyroFitOptions options;
  if (args.prior == "factory") options.prior = GyroPrior::factoryCalibrated();
  gyro.fit = fitGyroscope(gyro.track.stills, g, gyro.track.turns, options);
}

Status attachGyro(CalibrationFile& file, const GyroOutcome& gyro) {
  if (!gyro.present || !gyro.fit || !*gyro.fit) return Ok{};
  auto block = makeGyroBlock(gyro.fit->value(), gyro.units);
  if (!block) return block.error();
  file.gyro = std::move(*block);
  return Ok{};
}

namespace {

std::string unitsNote(const GyroUnits& u) {
  char text[160];
  if (u.name == "counts") {
    std::snprintf(text, sizeof text, "input in counts: W = (reading − (%g, %g, %g)) / %g per °/s",
                  u.zero.x(), u.zero.y(), u.zero.z(), u.per_deg_s);
  } else {
    std::snprintf(text, sizeof text, "input in %s", u.name.c_str());
  }
  std::string s = text;
  if (std::isfinite(u.range_dps)) s += ", range ±" + std::to_string(int(u.range_dps)) + " °/s";
  return s;
}

}  // namespace

void printGyro(const GyroOutcome& gyro) {
  if (!gyro.present || !gyro.fit) return;
  const GyroTrack& t = gyro.track;
  if (!*gyro.fit) {
    std::printf("\nGyroscope: not calibrated: %s\n", gyro.fit->error().message.c_str());
    return;
  }
  const GyroFitResult& g = gyro.fit->value();
  std::printf(
      "\nGyroscope Ω = T (W + b), rates in °/s (%s), from %zu still poses and %zu turns "
      "(%zu too long, %zu broken by a gap or saturation)\n",
      unitsNote(gyro.units).c_str(), g.stills, g.turns, t.long_turns, t.broken_turns);
  const GyroParams p = g.calibration.toParams();
  for (int r = 0; r < 3; ++r) {
    std::printf("  T%c = ", "xyz"[r]);
    for (int c = 0; c < 3; ++c) {
      const int j = 3 * r + c;
      std::printf("%9.5f ± %.5f%s  ", p(j), g.standard_errors(j), g.held[std::size_t(j)] ? "*" : " ");
    }
    std::printf("\n");
  }
  std::printf("  scales (T_ii − 1)  ");
  for (int a = 0; a < 3; ++a)
    std::printf("%+.3f %% ± %.3f %%  ", 100 * (p(4 * a) - 1), 100 * g.standard_errors(4 * a));
  std::printf("\n  b  = (%.4f ± %.4f, %.4f ± %.4f, %.4f ± %.4f) °/s\n", p(9), g.standard_errors(9),
              p(10), g.standard_errors(10), p(11), g.standard_errors(11));
  if (g.calibration.hasTemperature())
    std::printf("  Kg = (%.4f ± %.4f, %.4f ± %.4f, %.4f ± %.4f) °/s per °C at θ0 = %.2f °C\n",
                g.calibration.kg.x(), g.kg_se.x(), g.calibration.kg.y(), g.kg_se.y(),
                g.calibration.kg.z(), g.kg_se.z(), g.calibration.reference_c);
  if (!g.held_names.empty()) {
    std::string names;
    for (const auto& n : g.held_names) names += (names.empty() ? "" : ", ") + n;
    std::printf(
        "  * not determined by the turns (they stay near the prior, T = I): %s; turn the sensor "
        "about other axes too, e.g. the 12 targets\n",
        names.c_str());
  }
  const double in_sample =
      g.turns ? g.rms_turn_noise_deg * std::sqrt(std::max(g.dof, 0.0) / (2.0 * double(g.turns)))
              : NAN;
  std::printf(
      "  RMS turn error     %.3f° → %.3f° (the noise level: %.3f° on new turns, %.3f° on the "
      "turns fitted)\n",
      g.rms_turn_error_before_deg, g.rms_turn_error_after_deg, g.rms_turn_noise_deg, in_sample);
  std::printf("  rate noise         %.4f °/s rms per sample\n", g.rate_noise_dps);
  for (const std::string& w : g.warnings) std::printf("  warning: %s\n", w.c_str());
}

nlohmann::json gyroJson(const GyroOutcome& gyro) {
  if (!gyro.present) return nullptr;
  nlohmann::json j;
  j["input_units"] = gyro.units.name;
  j["units"] = "°/s";
  if (std::isfinite(gyro.units.range_dps)) j["range_dps"] = gyro.units.range_dps;
  j["turns_too_long"] = gyro.track.long_turns;
  j["turns_broken"] = gyro.track.broken_turns;
  if (!gyro.fit) {
    j["error"] = "no accelerometer calibration to give the gravity directions";
    return j;
  }
  if (!*gyro.fit) {
    j["error"] = gyro.fit->error().message;
    return j;
  }
  const GyroFitResult& g = gyro.fit->value();
  const GyroParams p = g.calibration.toParams();
  const auto list = [](const GyroParams& v, int from, int n) {
    nlohmann::json a = nlohmann::json::array();
    for (int i = from; i < from + n; ++i) a.push_back(v(i));
    return a;
  };
  j["T"] = list(p, 0, 9);
  j["b"] = list(p, 9, 3);
  j["stderr"] = {{"T", list(g.standard_errors, 0, 9)}, {"b", list(g.standard_errors, 9, 3)}};
  j["determined_by_data"] = list(g.determined_by_data, 0, 12);
  j["held"] = g.held_names;
  if (g.calibration.hasTemperature()) {
    j["kg"] = {g.calibration.kg.x(), g.calibration.kg.y(), g.calibration.kg.z()};
    j["kg_stderr"] = {g.kg_se.x(), g.kg_se.y(), g.kg_se.z()};
    j["reference_temperature_c"] = g.calibration.reference_c;
  }
  j["stills"] = g.stills;
  j["turns"] = g.turns;
  j["rms_turn_error_deg"] = {{"before", g.rms_turn_error_before_deg},
                             {"after", g.rms_turn_error_after_deg},
                             {"noise", g.rms_turn_noise_deg}};
  j["rate_noise_dps"] = g.rate_noise_dps;
  j["chi2"] = g.chi2;
  j["dof"] = g.dof;
  j["warnings"] = g.warnings;
  return j;
}

}  // namespace icocal::cli
