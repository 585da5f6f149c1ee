#include "core/files/calibrate_run.hpp"

#include <charconv>
#include <cstdio>
#include <functional>

#include "core/files/export.hpp"
#include "core/files/fit_json.hpp"

namespace icocal {

Result<GravitySetting> applyVerdictOptions(const VerdictFlags& a, FitOptions& fit,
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

namespace {

Error refuse(CalibrateRefusal kind, CalibrateRefusal* why, std::string message) {
  if (why) *why = kind;
  return Error{std::move(message)};
}

// The options that need no file, checked before any is opened.
Result<FitMethod> checkFlags(const CalibrateFlags& a, CalibrateRefusal* why) {
  const auto usage = [&](std::string m) { return refuse(CalibrateRefusal::kOptions, why, m); };
  const auto method = parseFitMethod(a.method);
  if (!method)
    return usage("unknown method '" + a.method + "' (geometric, closed, recursive)");
  if (!std::isnan(a.scale) && (!(a.scale > 0) || !std::isfinite(a.scale)))
    return usage("--scale must be a positive number of units per g");
  if (!a.zero.empty() && a.zero.size() != 1 && a.zero.size() != 3)
    return usage("--zero takes one value, or three (x y z)");
  if (!(a.hold_s > 0 && a.window_s > 0 && a.max_sd_mg > 0))
    return usage("--hold, --window and --max-sd must be positive");
  if (!std::isnan(a.rate_hz) && (!(a.rate_hz > 0) || !std::isfinite(a.rate_hz)))
    return usage("--rate must be a positive sample rate in Hz");
  if (!parseTimeUnit(a.time_unit))
    return usage("--time-unit takes s, ms, us or ns, not '" + a.time_unit + "'");
  return *method;
}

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

// The file's own units (an icocal recording's header, a wearable's g) unless an option says.
void chooseUnits(CalibrateRun& run, const RecordingInfo& info, const CalibrateFlags& a) {
  InputUnits units = info.units;
  bool from_file = false;
  if (!std::isnan(a.scale)) {
    units.sensitivity = a.scale;
  } else if (units.sensitivity != 1.0) {
    from_file = true;
  }
  if (!a.zero.empty()) {
    units.zero =
        a.zero.size() == 3 ? Vec3(a.zero[0], a.zero[1], a.zero[2]) : Vec3::Constant(a.zero[0]);
  } else if (!units.zero.isZero()) {
    from_file = true;
  }
  if (!std::isnan(a.range_g)) {
    units.range_g = a.range_g;
  } else if (std::isfinite(units.range_g)) {
    from_file = true;
  }
  run.units = units;
  if (from_file) run.units_note = " (units from the file)";
}

// Still poses read about 1 g. Far from it, the units are wrong, not the sensor.
std::string unitsHint(const std::vector<Observation>& windows) {
  double mean_norm = 0.0;
  for (const Observation& o : windows) mean_norm += o.mean.norm();
  if (windows.empty()) return {};
  mean_norm /= static_cast<double>(windows.size());
  if (!(mean_norm > 1.5 || mean_norm < 0.5)) return {};
  char text[320];
  std::snprintf(text, sizeof text,
                "The still windows read %.3g g on average, not about 1 g: check --scale (input "
                "units per g) and --zero (the zero-g reading; 32768 for a 16-bit ADC centred "
                "on it).",
                mean_norm);
  return text;
}

// Fits the windows (after the prior's bouts) and judges the fit.
Status fitAndJudge(CalibrateRun& run, const RecordingInfo& info, FitMethod method,
                   const CalibrateFlags& a, CalibrateRefusal* why) {
  FitOptions& fit_options = run.fit_options;
  fit_options.method = method;
  // A recording by `icocal stream --record` carries its profile's per-pose model error.
  double profile_pose_error_g = NAN;
  for (const auto& [key, value] : info.metadata)
    if (double mg = NAN;
        key == "pose_error_mg" &&
        std::from_chars(value.data(), value.data() + value.size(), mg).ec == std::errc{})
      profile_pose_error_g = mg / 1000.0;
  auto gravity = applyVerdictOptions(a.verdict, fit_options, profile_pose_error_g, &run.pose_error);
  if (!gravity) return refuse(CalibrateRefusal::kOptions, why, gravity.error().message);
  run.gravity = *gravity;
  // With a prior, its bouts come first (the order of the fit's residuals), then the desk poses.
  const std::vector<Observation> fitted =
      run.prior ? combinedObservations(run.prior->base, run.found.windows) : run.found.windows;
  const std::size_t bouts = run.prior ? run.prior->base.bouts.size() : 0;
  auto fit = fitCalibration(fitted, fit_options);
  run.error = fit ? std::string() : fit.error().message;
  run.hint = unitsHint(run.found.windows);
  if (!fit && !run.hint.empty()) run.error = run.hint + " " + run.error;
  if (fit) {
    run.fit = std::move(*fit);
    const VerdictThresholds thresholds = run.prior
                                             ? thresholdsWithBase(VerdictThresholds{}, run.prior->base)
                                             : VerdictThresholds{};
    run.verdict = judgePoses(fitted, *run.fit, 1000.0 * std::sqrt(run.fit->mse_after_g2),
                             fit_options, thresholds, bouts);
  } else {
    run.verdict.verdict.reasons.push_back(run.error);
    run.verdict.temperature_span_c = temperatureSpan(fitted);
  }
  return Ok{};
}

// The run once the recording is open: the calibration in use, the units, the still windows,
// the fit and the verdict.
Result<CalibrateRun> runOnReader(RecordingReader& reader, CalibrateRun run, FitMethod method,
                                 const CalibrateFlags& a, CalibrateRefusal* why,
                                 const CalibrateHooks& hooks) {
  if (!a.in_use.empty()) {
    InUseCheck check;
    auto file = a.in_use == "auto" ? calibrationFromRecording(reader)
                                   : readCalibrationFile(a.in_use);
    if (!file) return refuse(CalibrateRefusal::kFile, why, "--cal: " + file.error().message);
    check.name = a.in_use == "auto" ? "the _icocal key in its header" : a.in_use;
    check.file = std::move(*file);
    run.in_use = std::move(check);
  }
  if (reader.csv() && reader.layout().time_column < 0 &&
      !std::isfinite(reader.layout().row_rate_hz))
    return refuse(CalibrateRefusal::kOptions, why,
                  run.input +
                      " has no time column: give its sample rate with --rate HZ (e.g. --rate "
                      "100), or add a column t in seconds");
  chooseUnits(run, reader.info(), a);
  run.serial = reader.info().serial;
  if (run.prior && !run.prior->serial.empty() && !run.serial.empty() &&
      run.prior->serial != run.serial)
    return refuse(CalibrateRefusal::kOptions, why,
                  "--prior " + a.prior + " is from device " + run.prior->serial + ", " +
                      run.input + " from device " + run.serial +
                      ": a calibration belongs to one device; give the prior of this device");
  StillnessOptions still;
  still.hold_s = a.hold_s;
  still.window_s = a.window_s;
  still.max_sd_g = a.max_sd_mg / 1000.0;
  run.found = hooks.find_windows
                  ? hooks.find_windows(reader, still, run.units)
                  : findStillWindows([&](Sample& s) { return reader.next(s); }, still, run.units);
  if (reader.readError()) return refuse(CalibrateRefusal::kFile, why, reader.readError()->message);
  run.malformed = reader.malformedCount();
  run.malformed_rows = reader.malformedRows();
  run.samples_read = reader.samplesRead();
  run.description = reader.describe();
  if (auto st = fitAndJudge(run, reader.info(), method, a, why); !st) return st.error();
  if (run.in_use) measureInUse(*run.in_use, run.found.windows);
  return run;
}

// Checks the flags, reads the prior, opens the recording (`open`) and runs.
Result<CalibrateRun> calibrate(const std::string& input, const CalibrateFlags& a,
                               const std::function<Result<RecordingReader*>()>& open,
                               CalibrateRefusal* why, const CalibrateHooks& hooks) {
  auto method = checkFlags(a, why);
  if (!method) return method.error();
  CalibrateRun run;
  run.input = input;
  if (!a.prior.empty()) {
    auto read = readRecordingBase(a.prior);
    if (!read)
      return refuse(CalibrateRefusal::kFile, why, "--prior " + a.prior + ": " + read.error().message);
    run.prior = std::move(*read);
  }
  if (hooks.check_options)
    if (const std::string bad = hooks.check_options(); !bad.empty())
      return refuse(CalibrateRefusal::kOptions, why, bad);
  auto reader = open();
  if (!reader) return refuse(CalibrateRefusal::kFile, why, reader.error().message);
  return runOnReader(**reader, std::move(run), *method, a, why, hooks);
}

}  // namespace

Result<CalibrateRun> calibrateRecording(const std::string& path, const CalibrateFlags& a,
                                        CalibrateRefusal* why, const CalibrateHooks& hooks) {
  std::optional<RecordingReader> reader;
  return calibrate(path, a, [&]() -> Result<RecordingReader*> {
    ReaderOptions options;
    options.keep_gyroscope = a.keep_gyroscope;
    options.rate_hz = a.rate_hz;
    options.time_unit = parseTimeUnit(a.time_unit).value_or(TimeUnit::kAuto);
    auto opened = RecordingReader::open(path, options);
    if (!opened) return opened.error();
    reader.emplace(std::move(*opened));
    return &*reader;
  }, why, hooks);
}

Result<CalibrateRun> calibrateRecording(RecordingReader& reader, const CalibrateFlags& a,
                                        CalibrateRefusal* why) {
  return calibrate(reader.path(), a, [&]() -> Result<RecordingReader*> { return &reader; }, why,
                   {});
}

nlohmann::json calibrateRunToJson(const CalibrateRun& run, const CalibrateFlags& a) {
  const FitResult* result = run.fit ? &*run.fit : nullptr;
  nlohmann::json j = result ? fitResultToJson(*result) : nlohmann::json::object();
  if (run.in_use) {
    const InUseCheck& in_use = *run.in_use;
    j["calibration_in_use"] = {{"source", in_use.name},
                               {"created", in_use.file.created},
                               {"poses", in_use.poses},
                               {"rms_mg", in_use.rms_mg},
                               {"max_mg", in_use.max_mg}};
    if (result) {
      const double fit_mg = 1000.0 * std::sqrt(result->mse_after_g2);
      j["calibration_in_use"]["fit_rms_mg"] = fit_mg;
      j["calibration_in_use"]["still_good"] = in_use.rms_mg <= fit_mg + kStillGoodMarginMg;
    }
  }
  addVerdictJson(j, run.verdict, run.gravity);
  j["pose_error_mg"] = run.pose_error.g * 1000.0;
  j["pose_error_source"] = run.pose_error.source;
  if (!result) j["error"] = run.error;
  if (!run.hint.empty()) j["hint"] = run.hint;
  const StillWindows& found = run.found;
  j["windows"] = found.windows.size();
  j["rejected_samples"] = found.rejected.total() + run.malformed;
  j["rejected_by_cause"] = {{"malformed_rows", run.malformed},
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
  if (run.prior) {
    const RecordingBase& b = run.prior->base;
    nlohmann::json top_up = nlohmann::json::array();
    for (int k : b.top_up_targets) top_up.push_back(k + 1);
    j["prior"] = {{"input", a.prior},
                  {"bouts", b.bouts.size()},
                  {"hours", b.hours},
                  {"d_efficiency", b.d_efficiency},
                  {"suggested_targets", top_up},
                  {"temperature_coefficients",
                   b.has_temperature ? toJson(b.k_g_per_c) : nlohmann::json(nullptr)},
                  {"reference_temperature_c",
                   b.has_temperature ? nlohmann::json(b.reference_c) : nlohmann::json(nullptr)},
                  {"warnings", run.prior->warnings}};
  }
  return j;
}

Result<CalibrationFile> calibrateRunCalibrationFile(const CalibrateRun& run) {
  if (!run.fit) return Error{"no calibration: " + run.error};
  SensorIdentity sensor;
  sensor.name = "recording " + run.input;
  sensor.serial = run.serial;
  sensor.transport = "replay";
  sensor.units = "input units";
  sensor.input = run.units;
  const StillWindows& found = run.found;
  const double span = found.t_last - found.t_first;
  sensor.rate_hz =
      span > 0 && found.accepted > 1 ? static_cast<double>(found.accepted - 1) / span : 0.0;
  auto file = run.prior ? makeCombinedCalibrationFile(sensor, *run.fit, run.prior->base,
                                                      found.windows, run.input)
                        : makeCalibrationFile(sensor, *run.fit, found.windows);
  if (file) file->gravity = run.gravity;
  return file;
}

}  // namespace icocal
