#include "core/files/autocal_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/files/recording.hpp"

namespace icocal {
namespace {

using Json = nlohmann::ordered_json;

Json vec(const Vec3& v) {
  return Json::array({v(0), v(1), v(2)});
}

Json mat(const Mat3& m) {
  Json rows = Json::array();
  for (int i = 0; i < 3; ++i) rows.push_back(Json::array({m(i, 0), m(i, 1), m(i, 2)}));
  return rows;
}

std::string mg(double g, int decimals = 1) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f mg", decimals, g * 1000.0);
  return buf;
}

}  // namespace

std::vector<Observation> epochsToObservations(std::span<const StillEpoch> epochs, double epoch_s) {
  std::vector<Observation> out;
  out.reserve(epochs.size());
  for (const StillEpoch& e : epochs) {
    Observation o;
    o.mean = e.mean;
    o.samples = std::max<std::uint32_t>(e.samples, 1);
    o.covariance = Mat3(e.sd.cwiseAbs2().asDiagonal()) / static_cast<double>(o.samples);
    o.t_start = std::isfinite(e.t_start) ? e.t_start : 0.0;
    o.t_end = o.t_start + (std::isfinite(e.t_start) ? epoch_s : 0.0);
    o.temperature = e.temperature;
    o.target = kFreePose;
    out.push_back(o);
  }
  return out;
}

std::vector<Observation> stillBoutsToObservations(std::span<const StillEpoch> epochs,
                                                  double epoch_s, const BoutMerge& merge) {
  std::vector<Observation> out;
  const double min_cos = std::cos(merge.max_angle_deg * 3.14159265358979323846 / 180.0);
  std::size_t i = 0;
  while (i < epochs.size()) {
    const StillEpoch& first = epochs[i];
    const Vec3 direction = first.mean.normalized();
    std::size_t j = i + 1;
    while (j < epochs.size()) {
      const StillEpoch& e = epochs[j];
      const bool same_temperature =
          std::isnan(first.temperature) == std::isnan(e.temperature) &&
          (std::isnan(first.temperature) ||
           std::abs(e.temperature - first.temperature) <= merge.max_temperature_step_c);
      if (e.run != first.run || !same_temperature || e.mean.normalized().dot(direction) < min_cos)
        break;
      ++j;
    }
    const std::size_t n = j - i;
    Observation o;
    Vec3 sum = Vec3::Zero();
    Mat3 within = Mat3::Zero();
    double temperature = 0.0;
    std::size_t samples = 0;
    for (std::size_t k = i; k < j; ++k) {
      const StillEpoch& e = epochs[k];
      const std::size_t m = std::max<std::uint32_t>(e.samples, 1);
      sum += e.mean;
      within += Mat3(e.sd.cwiseAbs2().asDiagonal()) / static_cast<double>(m);
      temperature += e.temperature;
      samples += m;
    }
    const double dn = static_cast<double>(n);
    o.mean = sum / dn;
    o.covariance = within / (dn * dn);
    if (n >= 3) {
      Mat3 scatter = Mat3::Zero();
      for (std::size_t k = i; k < j; ++k) {
        const Vec3 d = epochs[k].mean - o.mean;
        scatter += d * d.transpose();
      }
      o.covariance += scatter / ((dn - 1.0) * dn);
    }
    o.samples = samples;
    o.temperature = temperature / dn;  // NaN when the epochs have none
    o.t_start = std::isfinite(first.t_start) ? first.t_start : 0.0;
    const StillEpoch& last = epochs[j - 1];
    o.t_end = std::isfinite(last.t_start) ? last.t_start + epoch_s : o.t_start;
    o.target = kFreePose;
    out.push_back(o);
    i = j;
  }
  return out;
}

void judgeAutocalibration(AutocalReport& report, const AutocalRunOptions& options) {
  AutocalOptions fit_options = options.fit;
  report.gravity_m_s2 = options.gravity_m_s2;
  if (std::isfinite(options.gravity_m_s2))
    fit_options.gravity_norm = options.gravity_m_s2 / kStandardGravity;
  report.coverage = SphereCoverage{};
  for (const StillEpoch& e : report.epochs) report.coverage.add(e.mean);
  report.sphere_covered = report.coverage.covered(options.sphere_crit_g);

  AutocalVerdict& v = report.verdict;
  v = AutocalVerdict{};
  auto fit = fitAutocalibration(report.epochs, fit_options);
  if (fit) {
    report.fit = std::move(fit.value());
    report.fit_error.clear();
  } else {
    report.fit.reset();
    report.fit_error = fit.error().message;
  }

  // The desk top-up, from the calibrated directions when there is a fit, else the raw ones.
  std::vector<Vec3> directions;
  directions.reserve(report.epochs.size());
  for (const StillEpoch& e : report.epochs)
    directions.push_back(report.fit ? report.fit->calibration.apply(e.mean, e.temperature)
                                    : e.mean);
  report.top_up = suggestDeskTopUp(directions);

  const EpochCounts& c = report.counts;
  if (report.epochs.empty()) {
    char buf[256];
    std::snprintf(
        buf, sizeof buf,
        "no non-movement data: none of the %llu complete %g s epochs was still "
        "(%llu moving, %llu idle, %llu non-wear, %llu clipped)",
        static_cast<unsigned long long>(c.epochs), report.epoch_s,
        static_cast<unsigned long long>(c.moving), static_cast<unsigned long long>(c.idle),
        static_cast<unsigned long long>(c.non_wear), static_cast<unsigned long long>(c.clipped));
    v.reasons.push_back(buf);
    v.qc_message = "recalibration not done because no non-movement data available";
  } else if (!report.sphere_covered) {
    std::string axes;
    const char* names = "xyz";
    for (int k = 0; k < 3; ++k)
      if (!(report.coverage.min(k) < -options.sphere_crit_g &&
            report.coverage.max(k) > options.sphere_crit_g)) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%s%c spans %.2f to %.2f g", axes.empty() ? "" : "; ",
                      names[k], report.coverage.min(k), report.coverage.max(k));
        axes += buf;
      }
    v.reasons.push_back(
        "not enough points on all sides of the sphere: each axis needs a still "
        "mean below −" +
        std::to_string(options.sphere_crit_g).substr(0, 3) + " g and one above +" +
        std::to_string(options.sphere_crit_g).substr(0, 3) + " g (" + axes +
        "); add the suggested desk poses");
    v.qc_message = "recalibration not done because not enough points on all sides of the sphere";
  }
  if (!report.fit && v.qc_message.empty()) {
    v.reasons.push_back("recalibration not possible: " + report.fit_error);
    v.qc_message = "recalibration not done because the fit failed";
  }
  if (report.fit) {
    const AutocalFit& f = *report.fit;
    if (f.error_after_mg >= options.max_error_after_mg) {
      v.reasons.push_back("calibration error after recalibration is " +
                          mg(f.error_after_mg / 1000) + " (the limit is " +
                          mg(options.max_error_after_mg / 1000, 0) + ")");
      if (v.qc_message.empty())
        v.qc_message =
            "recalibration attempted with all available data, but possibly not good enough";
    }
    // The fit minimises a weighted, robust criterion, not GGIR's mean |‖a‖ − 1|, so on data
    // that are already calibrated the figure can rise by a hair (1e-8 mg was seen): only a
    // rise of more than 1 % or 0.01 mg is a calibration that made things worse.
    if (f.error_after_mg > std::max(1.01 * f.error_before_mg, f.error_before_mg + 0.01)) {
      v.reasons.push_back("recalibration does not decrease the error (" +
                          mg(f.error_before_mg / 1000) + " → " + mg(f.error_after_mg / 1000) + ")");
      if (v.qc_message.empty())
        v.qc_message = "recalibration not done because recalibration does not decrease error";
    }
    for (int k : {0, 3, 5})
      if (f.standard_errors(k) > options.max_scale_se) {
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "%s is determined only to ±%.2f %% (the limit is ±%.2f %%): the still "
                      "epochs do not constrain it; add the suggested desk poses",
                      kTemperatureParameterNames[k], 100 * f.standard_errors(k),
                      100 * options.max_scale_se);
        v.reasons.push_back(buf);
      }
    for (int k = 6; k < 9; ++k)
      if (f.standard_errors(k) > options.max_offset_se_g)
        v.reasons.push_back(std::string(kTemperatureParameterNames[k]) +
                            " is determined only to ±" + mg(f.standard_errors(k), 2) +
                            " (the limit is ±" + mg(options.max_offset_se_g, 1) + ")");
    if (!v.reasons.empty() && v.qc_message.empty())
      v.qc_message =
          "recalibration attempted with all available data, but possibly not good enough";
  }
  v.good_enough = v.reasons.empty();
  if (v.good_enough) {
    v.qc_message = "recalibration done, no problems detected";
    v.reasons.push_back(v.qc_message);
  }
}

Result<AutocalRunOptions> autocalRunOptions(const AutocalFlags& a) {
  AutocalRunOptions o;
  const auto t = parseTemperatureMode(a.temperature);
  if (!t) return Error{"--temperature must be auto, on or off (not '" + a.temperature + "')"};
  o.fit.temperature = *t;
  if (a.model == "auto") {
    o.fit.held.reset();
  } else if (const auto m = heldForModel(a.model)) {
    o.fit.held = *m;
  } else {
    return Error{"--model must be auto, symmetric-9 or offset-scale-6 (not '" + a.model + "')"};
  }
  if (!(a.epoch_s >= 1 && a.epoch_s <= 600)) return Error{"--epoch must be 1 to 600 seconds"};
  if (!(a.max_sd_mg > 0 && a.max_sd_mg <= 1000)) return Error{"--max-sd must be 0 to 1000 mg"};
  if (!std::isnan(a.gravity))
    if (auto ok = checkGravity(a.gravity); !ok)
      return Error{"--gravity is local gravity in m/s² (e.g. 9.8127): " + ok.error().message};
  if (!(a.scale > 0) || !std::isfinite(a.scale))
    return Error{"--scale must be a positive number of input units per g"};
  if (a.zero.size() != 1 && a.zero.size() != 3)
    return Error{"--zero takes one value, or three (x y z)"};
  o.epochs.epoch_s = a.epoch_s;
  o.epochs.max_sd_g = a.max_sd_mg / 1000.0;
  o.epochs.range_g = a.range_g;
  o.gravity_m_s2 = a.gravity;
  o.units.sensitivity = a.scale;
  o.units.zero =
      a.zero.size() == 3 ? Vec3(a.zero[0], a.zero[1], a.zero[2]) : Vec3::Constant(a.zero[0]);
  return o;
}

Result<AutocalReport> autocalibrateRecording(const std::string& path,
                                             const AutocalRunOptions& options) {
  // Every format through openFormatReader (RecordingReader wraps it): the first bytes decide.
  auto reader = RecordingReader::open(path);
  if (!reader) return reader.error();
  return autocalibrateRecording(*reader, options);
}

Result<AutocalReport> autocalibrateRecording(RecordingReader& reader,
                                             const AutocalRunOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  AutocalReport report;
  report.input = reader.path();
  report.epoch_s = options.epochs.epoch_s;
  const RecordingInfo& info = reader.info();
  report.format = std::string(toString(info.format));
  report.device = info.device;
  report.serial = info.serial;
  report.unix_time = info.unix_time;
  EpochOptions eo = options.epochs;
  if (!std::isfinite(eo.range_g)) eo.range_g = info.range_g;
  EpochFinder finder(eo);
  // The wearables' readers give g; a text recording is in options.units (g unless told).
  const InputUnits& u = options.units;
  const bool to_g = !info.axes_in_g && !(u.sensitivity == 1.0 && u.zero.isZero());
  std::vector<Sample> block;
  std::uint64_t blocks = 0;
  const std::uint64_t total = reader.totalBytes();
  while (reader.nextBlock(block)) {
    for (Sample& s : block) {
      if (to_g) {
        const Vec3 g = u.toG(s);
        s.axes = {g(0), g(1), g(2)};
      }
      finder.add(s);
    }
    if ((++blocks & 0x3FF) == 0 && options.progress && total > 0 &&
        !options.progress(0.9 * static_cast<double>(reader.bytesRead()) /
                          static_cast<double>(total)))
      return Error{"cancelled"};
  }
  if (reader.readError()) return *reader.readError();
  if (reader.csv()) report.malformed_rows = reader.malformedCount();
  finder.finish();
  report.counts = finder.counts();
  report.rate_hz = finder.rateHz();
  report.start_unix_s = report.counts.t_first;
  report.epochs = finder.takeEpochs();
  AutocalRunOptions o = options;
  if (options.progress) o.fit.progress = [&](double f) { return options.progress(0.9 + 0.1 * f); };
  judgeAutocalibration(report, o);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

Json autocalReportToJson(const AutocalReport& r) {
  Json j;
  j["file"] = r.input;
  j["format"] = r.format;
  j["device"] = r.device;
  j["serial"] = r.serial;
  j["start"] = std::isfinite(r.start_unix_s) ? Json(r.start_unix_s) : Json(nullptr);
  j["rate_hz"] = r.rate_hz;
  const AutocalFit* f = r.fit ? &*r.fit : nullptr;
  if (f) {
    const TemperatureCalibration& c = f->calibration;
    j["S"] = mat(c.base.S);
    j["O"] = vec(c.base.O);
    j["temperature_coefficients"] = c.uses_temperature ? vec(c.K) : Json(nullptr);
    j["reference_temperature_c"] = c.uses_temperature ? Json(c.reference_c) : Json(nullptr);
    Json se = Json::array();
    for (int k = 0; k < kTemperatureParameterCount; ++k) {
      const bool held = f->isHeld(k);
      se.push_back(held ? Json(nullptr) : Json(f->standard_errors(k)));
    }
    j["stderr"] = se;
    j["parameters"] = Json::array();
    for (const char* name : kTemperatureParameterNames) j["parameters"].push_back(name);
  } else {
    j["S"] = nullptr;
    j["O"] = nullptr;
    j["temperature_coefficients"] = nullptr;
    j["reference_temperature_c"] = nullptr;
    j["stderr"] = nullptr;
  }
  j["windows"] = r.epochs.size();
  j["windows_excluded"] = {{"moving", r.counts.moving},
                           {"idle", r.counts.idle},
                           {"non_wear", r.counts.non_wear},
                           {"clipped", r.counts.clipped},
                           {"incomplete", r.counts.incomplete}};
  j["hours_used"] = r.counts.hours(r.epoch_s);
  j["sphere_covered"] = r.sphere_covered;
  Json range = Json::array();
  for (int k = 0; k < 3; ++k)
    range.push_back(r.epochs.empty() ? Json::array({nullptr, nullptr})
                                     : Json::array({r.coverage.min(k), r.coverage.max(k)}));
  j["axis_range_g"] = range;
  double before = 0.0;
  const double g = std::isfinite(r.gravity_m_s2) ? r.gravity_m_s2 / kStandardGravity : 1.0;
  for (const StillEpoch& e : r.epochs) before += std::abs(e.mean.norm() - g);
  j["error_before_mg"] = r.epochs.empty()
                             ? Json(nullptr)
                             : Json(1000.0 * before / static_cast<double>(r.epochs.size()));
  j["error_after_mg"] = f ? Json(f->error_after_mg) : Json(nullptr);
  j["d_efficiency"] = f ? Json(f->design.d_efficiency) : Json(r.top_up.d_free_living);
  j["g_efficiency"] = f ? Json(f->design.g_efficiency) : Json(0.0);
  const std::size_t take =
      r.top_up.to_reach ? static_cast<std::size_t>(*r.top_up.to_reach) : r.top_up.targets.size();
  j["suggested_targets"] = std::vector<int>(
      r.top_up.targets.begin(), r.top_up.targets.begin() + static_cast<std::ptrdiff_t>(take));
  j["desk_top_up"] = {
      {"targets", r.top_up.targets},
      {"d_efficiency_after", r.top_up.d_after},
      {"poses_to_reach_90", r.top_up.to_reach ? Json(*r.top_up.to_reach) : Json(nullptr)},
      {"free_living_weight_in_poses", 12}};
  j["model"] = f ? f->model : modelName(kFitAll);
  j["held"] = f ? f->heldParameterNames() : std::vector<std::string>{};
  j["temperature"] = f ? f->temperature_reason : std::string();
  if (f)
    j["robust"] = {{"loss", "Huber, redescending to 0"},
                   {"downweighted", f->downweighted},
                   {"rejected", f->rejected},
                   {"clusters", f->clusters},
                   {"residual_sd_mg", f->residual_sd_mg},
                   {"excess_sd_mg", f->excess_sd_mg},
                   {"iterations", f->iterations}};
  j["gravity_m_s2"] = std::isfinite(r.gravity_m_s2) ? Json(r.gravity_m_s2) : Json(nullptr);
  j["verdict"] = {{"good_enough", r.verdict.good_enough},
                  {"reasons", r.verdict.reasons},
                  {"outliers", Json::array()},
                  {"qc_message", r.verdict.qc_message}};
  if (!r.fit_error.empty()) j["fit_error"] = r.fit_error;
  j["samples"] = r.counts.samples;
  j["malformed_rows"] = r.malformed_rows;
  j["seconds"] = r.seconds;
  return j;
}

Result<CalibrationFile> autocalCalibrationFile(const AutocalReport& r) {
  if (!r.fit)
    return Error{"No calibration to write: " +
                 (r.fit_error.empty() ? std::string("the fit failed") : r.fit_error)};
  const AutocalFit& f = *r.fit;
  FitResult fit;
  fit.calibration = f.calibration.base;
  fit.method = FitMethod::kGeometric;
  fit.iterations = f.iterations;
  fit.covariance = f.covariance.topLeftCorner<9, 9>();
  fit.standard_errors = f.standard_errors.head<9>();
  fit.error_before_mg = f.error_before_mg;
  fit.error_after_mg = f.error_after_mg;
  // One observation per still bout (a few thousand for a week, not one per 10 s epoch): the
  // file and its check stay small (issue 13: 64 MB peak for a 7-day file with --out).
  std::vector<Observation> obs = stillBoutsToObservations(r.epochs, r.epoch_s);
  fit.observations = obs.size();
  for (const Observation& o : obs)
    fit.residuals_g.push_back(f.calibration.apply(o.mean, o.temperature).norm() - 1.0);
  // The errors are the fit's, over the epochs it used.
  double mse_b = 0.0, mse_a = 0.0;
  for (const StillEpoch& e : r.epochs) {
    const double rb = e.mean.norm() - 1.0;
    const double ra = f.calibration.apply(e.mean, e.temperature).norm() - 1.0;
    mse_b += rb * rb;
    mse_a += ra * ra;
  }
  const double epochs = static_cast<double>(r.epochs.size());
  fit.mse_before_g2 = r.epochs.empty() ? 0.0 : mse_b / epochs;
  fit.mse_after_g2 = r.epochs.empty() ? 0.0 : mse_a / epochs;
  fit.dof = static_cast<int>(r.epochs.size()) -
            static_cast<int>(kTemperatureParameterCount - f.heldParameterNames().size());
  fit.chi2 = std::max(0, fit.dof);
  fit.design = f.design;
  fit.warnings.push_back("free-living autocalibration: " + f.temperature_reason);
  fit.warnings.push_back("observations: " + std::to_string(obs.size()) + " still bouts of " +
                         std::to_string(r.epochs.size()) +
                         " still epochs (consecutive epochs within 1° and 1 °C merged); the "
                         "fit, its errors and degrees of freedom are over the epochs");
  fit.held = f.held;
  fit.model = f.model;
  if (const auto names = f.heldParameterNames(); !names.empty()) {
    std::string held;
    for (const std::string& h : names) held += (held.empty() ? "" : " ") + h;
    fit.warnings.push_back("held at 0: " + held);
  }
  SensorIdentity sensor;
  sensor.name = r.device.empty() ? "recording " + r.input : r.device;
  sensor.transport = "recording";
  sensor.serial = r.serial;
  sensor.units = "g";
  sensor.input.sensitivity = 1.0;
  sensor.rate_hz = r.rate_hz;
  auto file = makeCalibrationFile(sensor, fit, obs);
  if (!file) return file.error();
  if (std::isfinite(r.gravity_m_s2)) {
    file->gravity.g_m_s2 = r.gravity_m_s2;
    file->gravity.source = "given (autocal --gravity)";
    file->gravity.set = true;
    file->gravity.output_in_standard_g = true;
  }
  if (f.calibration.uses_temperature)
    file->temperature =
        TemperatureTerm{f.calibration.K, f.calibration.reference_c, f.standard_errors.tail<3>()};
  file->sources.push_back(
      CalibrationSource{"free-living", r.input, r.epochs.size(), r.counts.hours(r.epoch_s)});
  if (!r.verdict.good_enough) {
    file->failed = true;
    file->failed_reasons = r.verdict.reasons;
  }
  return file;
}

}  // namespace icocal
