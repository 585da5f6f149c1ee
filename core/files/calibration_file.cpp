#include "core/files/calibration_file.hpp"

#include "core/model/number_text.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>

#include "core/capture/durable.hpp"

namespace icocal {
namespace {

using Json = nlohmann::ordered_json;

// Residuals stored in the file must agree with |S(V + O)| − 1 to this many g.
constexpr double kResidualTolerance_g = 1e-9;
// A calibration file is a few hundred kB at most; anything far larger is not one.
constexpr off_t kMaxFileBytes = off_t{64} << 20;

// A field that is missing, mistyped or out of range; caught at the boundary and turned into an
// Error, so a file is loaded whole or not at all.
struct FieldError {
  std::string path;
  std::string problem;
};

std::string typeName(const Json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number_integer() || j.is_number_unsigned()) return "an integer";
  if (j.is_number_float()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  return "an object";
}

std::string key(const std::string& parent, const char* name) {
  return parent.empty() ? std::string(name) : parent + "." + name;
}
std::string index(const std::string& parent, std::size_t i) {
  return parent + "[" + std::to_string(i) + "]";
}

const Json& requireObject(const Json& j, const std::string& path) {
  if (!j.is_object()) throw FieldError{path, "is " + typeName(j) + "; expected an object"};
  return j;
}

const Json& member(const Json& object, const std::string& parent, const char* name) {
  auto it = object.find(name);
  if (it == object.end()) throw FieldError{key(parent, name), "is missing"};
  return *it;
}

const Json& requireArray(const Json& j, const std::string& path, std::size_t size) {
  if (!j.is_array()) throw FieldError{path, "is " + typeName(j) + "; expected an array"};
  if (size != std::size_t(-1) && j.size() != size)
    throw FieldError{
        path, "has " + std::to_string(j.size()) + " elements; expected " + std::to_string(size)};
  return j;
}

double finiteNumber(const Json& j, const std::string& path) {
  if (j.is_null())
    throw FieldError{path,
                     "is null (a NaN or Inf written by a JSON library?); expected a "
                     "finite number"};
  if (!j.is_number()) throw FieldError{path, "is " + typeName(j) + "; expected a number"};
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw FieldError{path, "is not a finite number"};
  return v;
}

double nonNegative(const Json& j, const std::string& path) {
  const double v = finiteNumber(j, path);
  if (v < 0) throw FieldError{path, "is negative (" + j.dump() + "); expected ≥ 0"};
  return v;
}

std::int64_t integer(const Json& j, const std::string& path, std::int64_t lo, std::int64_t hi) {
  if (!j.is_number_integer()) throw FieldError{path, "is " + typeName(j) + "; expected an integer"};
  if (j.is_number_unsigned() && j.get<std::uint64_t>() > std::uint64_t(hi))
    throw FieldError{path, "is " + j.dump() + "; expected at most " + std::to_string(hi)};
  const std::int64_t v = j.get<std::int64_t>();
  if (v < lo || v > hi)
    throw FieldError{path, "is " + std::to_string(v) + "; expected " + std::to_string(lo) + " to " +
                               std::to_string(hi)};
  return v;
}

std::string text(const Json& j, const std::string& path) {
  if (!j.is_string()) throw FieldError{path, "is " + typeName(j) + "; expected a string"};
  return j.get<std::string>();
}

Vec3 vec3(const Json& j, const std::string& path) {
  requireArray(j, path, 3);
  Vec3 v;
  for (std::size_t i = 0; i < 3; ++i) v(int(i)) = finiteNumber(j[i], index(path, i));
  return v;
}

template <int N>
Eigen::Matrix<double, N, N> matrix(const Json& j, const std::string& path) {
  requireArray(j, path, N);
  Eigen::Matrix<double, N, N> m;
  for (std::size_t r = 0; r < std::size_t(N); ++r) {
    const std::string row = index(path, r);
    requireArray(j[r], row, N);
    for (std::size_t c = 0; c < std::size_t(N); ++c)
      m(int(r), int(c)) = finiteNumber(j[r][c], index(row, c));
  }
  return m;
}

template <int N>
Json matrixToJson(const Eigen::Matrix<double, N, N>& m) {
  Json rows = Json::array();
  for (int r = 0; r < N; ++r) {
    Json row = Json::array();
    for (int c = 0; c < N; ++c) row.push_back(m(r, c));
    rows.push_back(std::move(row));
  }
  return rows;
}

Json vec3ToJson(const Vec3& v) {
  return Json::array({v(0), v(1), v(2)});
}

// "YYYY-MM-DDTHH:MM:SS[.fff]Z" with plausible ranges.
bool isIso8601Utc(const std::string& s) {
  auto digits = [&](std::size_t at, std::size_t n, int lo, int hi) {
    if (at + n > s.size()) return false;
    int v = 0;
    for (std::size_t i = at; i < at + n; ++i) {
      if (s[i] < '0' || s[i] > '9') return false;
      v = v * 10 + (s[i] - '0');
    }
    return v >= lo && v <= hi;
  };
  if (s.size() < 20 || !digits(0, 4, 1970, 9999) || s[4] != '-' || !digits(5, 2, 1, 12) ||
      s[7] != '-' || !digits(8, 2, 1, 31) || s[10] != 'T' || !digits(11, 2, 0, 23) ||
      s[13] != ':' || !digits(14, 2, 0, 59) || s[16] != ':' || !digits(17, 2, 0, 60))
    return false;
  std::size_t i = 19;
  if (i < s.size() && s[i] == '.') {
    ++i;
    const std::size_t first = i;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9') ++i;
    if (i == first) return false;
  }
  return i + 1 == s.size() && s[i] == 'Z';
}

bool observationUsable(const Observation& o) {
  return o.mean.allFinite() && o.covariance.allFinite();
}

Json observationToJson(const Observation& o) {
  Json j;
  j["target"] = o.target;
  j["mean"] = vec3ToJson(o.mean);
  j["covariance"] = matrixToJson<3>(o.covariance);
  j["samples"] = o.samples;
  j["t_start"] = o.t_start;
  j["t_end"] = o.t_end;
  j["temperature"] = std::isnan(o.temperature) ? Json(nullptr) : Json(o.temperature);
  return j;
}

Observation observationFromJson(const Json& j, const std::string& path) {
  requireObject(j, path);
  Observation o;
  o.target =
      int(integer(member(j, path, "target"), key(path, "target"), kFreePose, kTargetCount - 1));
  o.mean = vec3(member(j, path, "mean"), key(path, "mean"));
  o.covariance = matrix<3>(member(j, path, "covariance"), key(path, "covariance"));
  o.samples =
      std::size_t(integer(member(j, path, "samples"), key(path, "samples"), 1, INT64_C(1) << 53));
  o.t_start = finiteNumber(member(j, path, "t_start"), key(path, "t_start"));
  o.t_end = finiteNumber(member(j, path, "t_end"), key(path, "t_end"));
  if (o.t_end < o.t_start)
    throw FieldError{key(path, "t_end"), "is before t_start; expected t_start ≤ t_end"};
  const Json& temperature = member(j, path, "temperature");
  o.temperature = temperature.is_null() ? NAN : finiteNumber(temperature, key(path, "temperature"));
  return o;
}

CalibrationFile fromJsonOrThrow(const Json& doc) {
  requireObject(doc, "(top level)");
  const std::string format = text(member(doc, "", "format"), "format");
  if (format != kCalibrationFileFormat)
    throw FieldError{"format", "is \"" + format + "\"; this is not an icocal calibration file"};
  const std::int64_t version = integer(member(doc, "", "version"), "version", 0, INT32_MAX);
  if (version != kCalibrationFileVersion)
    throw FieldError{"version", "is " + std::to_string(version) +
                                    "; icocal " ICOCAL_VERSION " reads version " +
                                    std::to_string(kCalibrationFileVersion) +
                                    " only (a newer icocal may read this file)"};

  CalibrationFile f;
  f.created = text(member(doc, "", "created"), "created");
  if (!isIso8601Utc(f.created))
    throw FieldError{
        "created", "is \"" + f.created + "\"; expected ISO 8601 UTC such as 2026-12-13T05:30:00Z"};
  const Json& software = requireObject(member(doc, "", "software"), "software");
  if (text(member(software, "software", "name"), "software.name") != "icocal")
    throw FieldError{"software.name", "is not \"icocal\""};
  f.software_version = text(member(software, "software", "version"), "software.version");

  const Json& sensor = requireObject(member(doc, "", "sensor"), "sensor");
  SensorIdentity& id = f.sensor;
  id.name = text(member(sensor, "sensor", "name"), "sensor.name");
  id.transport = text(member(sensor, "sensor", "transport"), "sensor.transport");
  id.vid = std::uint16_t(integer(member(sensor, "sensor", "vid"), "sensor.vid", 0, 0xffff));
  id.pid = std::uint16_t(integer(member(sensor, "sensor", "pid"), "sensor.pid", 0, 0xffff));
  id.serial = text(member(sensor, "sensor", "serial"), "sensor.serial");
  id.profile = text(member(sensor, "sensor", "profile"), "sensor.profile");
  id.rate_hz = nonNegative(member(sensor, "sensor", "rate_hz"), "sensor.rate_hz");

  const Json& units = requireObject(member(doc, "", "units"), "units");
  id.units = text(member(units, "units", "raw"), "units.raw");
  id.input.sensitivity =
      finiteNumber(member(units, "units", "sensitivity_per_g"), "units.sensitivity_per_g");
  if (!(id.input.sensitivity > 0))
    throw FieldError{"units.sensitivity_per_g", "is not positive; expected raw units per g"};
  id.input.zero = vec3(member(units, "units", "zero"), "units.zero");
  const Json& range = member(units, "units", "range_g");
  id.input.range_g = range.is_null() ? INFINITY : finiteNumber(range, "units.range_g");
  if (!(id.input.range_g > 0)) throw FieldError{"units.range_g", "is not positive"};
  if (text(member(units, "units", "calibrated"), "units.calibrated") != "g")
    throw FieldError{"units.calibrated", "is not \"g\"; version 1 calibrates to g"};

  // "held" and "gravity" are absent from files written before they existed (nothing held, gravity
  // not set); when present they are checked.
  static const Json kNoneHeld = Json::array(), kNoGravity = nullptr;
  const auto optionalKey = [&](const char* name, const Json& fallback) -> const Json& {
    auto it = doc.find(name);
    return it == doc.end() ? fallback : *it;
  };
  const std::string model = text(member(doc, "", "model"), "model");
  HeldParameters held{};
  {
    const Json& list = requireArray(optionalKey("held", kNoneHeld), "held", -1);
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string name = text(list[i], index("held", i));
      const auto* at = std::find_if(std::begin(kParameterNames), std::end(kParameterNames),
                                    [&](const char* p) { return name == p; });
      if (at == std::end(kParameterNames))
        throw FieldError{index("held", i), "is \"" + name + "\"; not a parameter name"};
      held[static_cast<std::size_t>(at - std::begin(kParameterNames))] = true;
    }
  }
  if (model != modelName(held))
    throw FieldError{"model", "is \"" + model + "\" but the held parameters make it \"" +
                                  modelName(held) +
                                  "\"; icocal knows symmetric-9 and offset-scale-6"};
  f.fit.held = held;
  f.fit.model = model;
  if (const Json& gj = optionalKey("gravity", kNoGravity); !gj.is_null()) {
    requireObject(gj, "gravity");
    f.gravity.g_m_s2 = finiteNumber(member(gj, "gravity", "m_s2"), "gravity.m_s2");
    if (!checkGravity(f.gravity.g_m_s2))
      throw FieldError{"gravity.m_s2",
                       "is not a value of gravity on the Earth; expected 9.76–9.84 m/s²"};
    f.gravity.source = text(member(gj, "gravity", "source"), "gravity.source");
    const Json& set = member(gj, "gravity", "set");
    if (!set.is_boolean())
      throw FieldError{"gravity.set", "is " + typeName(set) + "; expected true or false"};
    f.gravity.set = set.get<bool>();
    const std::string output = text(member(gj, "gravity", "output"), "gravity.output");
    if (output != "local g" && output != "standard g")
      throw FieldError{"gravity.output",
                       "is \"" + output + "\"; expected \"local g\" or \"standard g\""};
    f.gravity.output_in_standard_g = output == "standard g";
    text(member(gj, "gravity", "note"), "gravity.note");
  } else {
    f.gravity_recorded = false;
  }
  const Json& names = requireArray(member(doc, "", "parameters"), "parameters", kParameterCount);
  for (std::size_t i = 0; i < std::size_t(kParameterCount); ++i)
    if (text(names[i], index("parameters", i)) != kParameterNames[i])
      throw FieldError{index("parameters", i),
                       "is \"" + names[i].get<std::string>() + "\"; expected \"" +
                           kParameterNames[i] + "\" (the order Sxx Sxy Sxz Syy Syz Szz Ox Oy Oz)"};

  FitResult& fit = f.fit;
  Mat3 S = matrix<3>(member(doc, "", "S"), "S");
  const double scale = std::max(1.0, S.cwiseAbs().maxCoeff());
  for (int r = 0; r < 3; ++r)
    for (int c = r + 1; c < 3; ++c)
      if (std::abs(S(r, c) - S(c, r)) > 1e-12 * scale) {
        std::ostringstream m;
        m.precision(17);
        m << "is not symmetric: S[" << r << "][" << c << "] = " << S(r, c) << " but S[" << c << "]["
          << r << "] = " << S(c, r) << "; the symmetric-9 model needs S = Sᵀ";
        throw FieldError{"S", m.str()};
      }
  if (Eigen::LLT<Mat3>(S).info() != Eigen::Success)
    throw FieldError{"S", "is not positive definite: not a matrix of sensitivities"};
  fit.calibration.S = S;
  fit.calibration.O = vec3(member(doc, "", "O"), "O");

  const Json& se = requireArray(member(doc, "", "stderr"), "stderr", kParameterCount);
  for (std::size_t i = 0; i < std::size_t(kParameterCount); ++i)
    fit.standard_errors(int(i)) = nonNegative(se[i], index("stderr", i));
  fit.covariance = matrix<kParameterCount>(member(doc, "", "covariance"), "covariance");
  for (int i = 0; i < kParameterCount; ++i)
    if (fit.covariance(i, i) < 0)
      throw FieldError{"covariance", "has a negative variance on its diagonal"};
  fit.design.d_efficiency = nonNegative(member(doc, "", "d_efficiency"), "d_efficiency");
  fit.design.g_efficiency = nonNegative(member(doc, "", "g_efficiency"), "g_efficiency");
  fit.mse_before_g2 = nonNegative(member(doc, "", "mse_before_g2"), "mse_before_g2");
  fit.mse_after_g2 = nonNegative(member(doc, "", "mse_after_g2"), "mse_after_g2");
  fit.error_before_mg = nonNegative(member(doc, "", "error_before_mg"), "error_before_mg");
  fit.error_after_mg = nonNegative(member(doc, "", "error_after_mg"), "error_after_mg");

  const Json& fj = requireObject(member(doc, "", "fit"), "fit");
  const std::string method = text(member(fj, "fit", "method"), "fit.method");
  const auto parsed = parseFitMethod(method);
  if (!parsed)
    throw FieldError{"fit.method",
                     "is \"" + method + "\"; expected geometric, closed or recursive"};
  fit.method = *parsed;
  fit.iterations = int(integer(member(fj, "fit", "iterations"), "fit.iterations", 0, INT32_MAX));
  fit.observations =
      std::size_t(integer(member(fj, "fit", "observations"), "fit.observations", 0, INT32_MAX));
  fit.rejected = std::size_t(integer(member(fj, "fit", "rejected"), "fit.rejected", 0, INT32_MAX));
  fit.chi2 = nonNegative(member(fj, "fit", "chi2"), "fit.chi2");
  fit.dof = int(integer(member(fj, "fit", "dof"), "fit.dof", INT32_MIN, INT32_MAX));
  fit.covariance_scale =
      finiteNumber(member(fj, "fit", "covariance_scale"), "fit.covariance_scale");
  if (!(fit.covariance_scale > 0)) throw FieldError{"fit.covariance_scale", "is not positive"};
  const Json& residuals = requireArray(member(fj, "fit", "residuals_g"), "fit.residuals_g", -1);
  for (std::size_t i = 0; i < residuals.size(); ++i)
    fit.residuals_g.push_back(finiteNumber(residuals[i], index("fit.residuals_g", i)));
  const Json& warnings = requireArray(member(fj, "fit", "warnings"), "fit.warnings", -1);
  for (std::size_t i = 0; i < warnings.size(); ++i)
    fit.warnings.push_back(text(warnings[i], index("fit.warnings", i)));

  const Json& obs = requireArray(member(doc, "", "observations"), "observations", -1);
  for (std::size_t i = 0; i < obs.size(); ++i)
    f.observations.push_back(observationFromJson(obs[i], index("observations", i)));
  if (fit.observations != f.observations.size())
    throw FieldError{"fit.observations", "is " + std::to_string(fit.observations) + " but " +
                                             std::to_string(f.observations.size()) +
                                             " observations are stored"};
  if (fit.residuals_g.size() != f.observations.size())
    throw FieldError{"fit.residuals_g",
                     "has " + std::to_string(fit.residuals_g.size()) + " residuals for " +
                         std::to_string(f.observations.size()) + " observations"};
  // Optional keys (absent from files of earlier icocal and from desk-only fits).
  static const Json kNull = nullptr, kEmpty = Json::array(), kFalse = false;
  const auto optional = [&](const char* name, const Json& fallback) -> const Json& {
    auto it = doc.find(name);
    return it == doc.end() ? fallback : *it;
  };
  const Json& temperature = optional("temperature", kNull);
  if (!temperature.is_null()) {
    requireObject(temperature, "temperature");
    TemperatureTerm t;
    t.coefficients_g_per_c = vec3(member(temperature, "temperature", "coefficients_g_per_c"),
                                  "temperature.coefficients_g_per_c");
    t.reference_c =
        finiteNumber(member(temperature, "temperature", "reference_c"), "temperature.reference_c");
    t.stderr_g_per_c =
        vec3(member(temperature, "temperature", "stderr_g_per_c"), "temperature.stderr_g_per_c");
    for (int i = 0; i < 3; ++i)
      if (t.stderr_g_per_c(i) < 0)
        throw FieldError{"temperature.stderr_g_per_c", "has a negative standard error"};
    f.temperature = t;
  }
  const Json& sources = requireArray(optional("sources", kEmpty), "sources", -1);
  for (std::size_t i = 0; i < sources.size(); ++i) {
    const std::string path = index("sources", i);
    requireObject(sources[i], path);
    CalibrationSource src;
    src.kind = text(member(sources[i], path, "kind"), key(path, "kind"));
    if (src.kind != "desk" && src.kind != "free-living")
      throw FieldError{key(path, "kind"), "is \"" + src.kind + "\"; expected desk or free-living"};
    src.input = text(member(sources[i], path, "input"), key(path, "input"));
    src.observations = std::size_t(integer(member(sources[i], path, "observations"),
                                           key(path, "observations"), 0, INT64_C(1) << 53));
    src.hours = nonNegative(member(sources[i], path, "hours"), key(path, "hours"));
    f.sources.push_back(src);
  }
  const Json& failed = optional("failed", kFalse);
  if (!failed.is_boolean())
    throw FieldError{"failed", "is " + typeName(failed) + "; expected a boolean"};
  f.failed = failed.get<bool>();
  const Json& reasons = requireArray(optional("failed_reasons", kEmpty), "failed_reasons", -1);
  for (std::size_t i = 0; i < reasons.size(); ++i)
    f.failed_reasons.push_back(text(reasons[i], index("failed_reasons", i)));

  if (const auto it = doc.find("gyro"); it != doc.end() && !it->is_null()) {
    auto gyro = gyroBlockFromJson(*it);
    if (!gyro) throw FieldError{"gyro", "is not a valid gyro block: " + gyro.error().message};
    f.gyro = std::move(*gyro);
  }
  for (std::size_t i = 0; i < f.observations.size(); ++i) {
    const double r =
        f.calibratedFromG(f.observations[i].mean, f.observations[i].temperature).norm() - 1.0;
    if (!(std::abs(r - fit.residuals_g[i]) <= kResidualTolerance_g))
      throw FieldError{index("fit.residuals_g", i),
                       "does not match observation " + std::to_string(i) +
                           " under S, O and K (|S(V+O+K(T−T0))|−1 = " + std::to_string(r) +
                           " g): the file was edited or is corrupt"};
  }
  return f;
}

}  // namespace

std::string currentUtc(const char* format) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[64];
  const std::size_t n = std::strftime(buf, sizeof buf, format, &tm);
  return std::string(buf, n);
}

std::string currentUtcIso8601() {
  return currentUtc("%Y-%m-%dT%H:%M:%SZ");
}

Result<CalibrationFile> makeCalibrationFile(const SensorIdentity& sensor, const FitResult& fit,
                                            std::span<const Observation> observations) {
  CalibrationFile f;
  f.sensor = sensor;
  f.created = currentUtcIso8601();
  f.fit = fit;
  for (const Observation& o : observations)
    if (observationUsable(o)) f.observations.push_back(o);
  if (f.observations.size() != fit.residuals_g.size())
    return Error{"The fit has " + std::to_string(fit.residuals_g.size()) + " residuals but " +
                 std::to_string(f.observations.size()) +
                 " usable observations were given: pass the observations the fit was made from."};
  if (!fit.calibration.S.allFinite() || !fit.calibration.O.allFinite())
    return Error{"The calibration has non-finite parameters; it cannot be saved."};
  if (!fit.covariance.allFinite() || !fit.standard_errors.allFinite())
    return Error{
        "The fit's parameter covariance is not finite (the poses do not determine all "
        "nine parameters); it cannot be saved. Capture more poses and fit again."};
  // Every other number is checked by the reader when the file is written.
  return f;
}

nlohmann::ordered_json calibrationFileToJson(const CalibrationFile& f) {
  const FitResult& fit = f.fit;
  Json doc;
  doc["format"] = kCalibrationFileFormat;
  doc["version"] = kCalibrationFileVersion;
  doc["created"] = f.created;
  doc["software"] = {{"name", "icocal"}, {"version", f.software_version}};
  doc["sensor"] = {{"name", f.sensor.name},      {"transport", f.sensor.transport},
                   {"vid", f.sensor.vid},        {"pid", f.sensor.pid},
                   {"serial", f.sensor.serial},  {"profile", f.sensor.profile},
                   {"rate_hz", f.sensor.rate_hz}};
  doc["units"] = {{"raw", f.sensor.units},
                  {"sensitivity_per_g", f.sensor.input.sensitivity},
                  {"zero", vec3ToJson(f.sensor.input.zero)},
                  {"range_g", std::isfinite(f.sensor.input.range_g) ? Json(f.sensor.input.range_g)
                                                                    : Json(nullptr)},
                  {"calibrated", "g"}};
  doc["model"] = fit.model;
  doc["held"] = heldNames(fit.held);
  doc["gravity"] = {{"m_s2", f.gravity.g_m_s2},
                    {"source", f.gravity.source},
                    {"set", f.gravity.set},
                    {"output", f.gravity.output_in_standard_g ? "standard g" : "local g"},
                    {"note", f.gravity.output_in_standard_g
                                 ? "calibrated output is in standard g (9.80665 m/s²); |a| at "
                                   "rest is m_s2 / 9.80665"
                                 : "calibrated output is in units of this local g; multiply "
                                   "by m_s2 for m/s²"}};
  doc["parameters"] = Json::array();
  for (const char* name : kParameterNames) doc["parameters"].push_back(name);
  doc["S"] = matrixToJson<3>(fit.calibration.S);
  doc["O"] = vec3ToJson(fit.calibration.O);
  doc["stderr"] = Json::array();
  for (int i = 0; i < kParameterCount; ++i) doc["stderr"].push_back(fit.standard_errors(i));
  doc["covariance"] = matrixToJson<kParameterCount>(fit.covariance);
  doc["d_efficiency"] = fit.design.d_efficiency;
  doc["g_efficiency"] = fit.design.g_efficiency;
  doc["mse_before_g2"] = fit.mse_before_g2;
  doc["mse_after_g2"] = fit.mse_after_g2;
  doc["error_before_mg"] = fit.error_before_mg;
  doc["error_after_mg"] = fit.error_after_mg;
  doc["fit"] = {{"method", std::string(toString(fit.method))},
                {"iterations", fit.iterations},
                {"observations", fit.observations},
                {"rejected", fit.rejected},
                {"chi2", fit.chi2},
                {"dof", fit.dof},
                {"covariance_scale", fit.covariance_scale},
                {"residuals_g", fit.residuals_g},
                {"warnings", fit.warnings}};
  doc["observations"] = Json::array();
  for (const Observation& o : f.observations) doc["observations"].push_back(observationToJson(o));
  if (f.temperature)
    doc["temperature"] = {{"coefficients_g_per_c", vec3ToJson(f.temperature->coefficients_g_per_c)},
                          {"reference_c", f.temperature->reference_c},
                          {"stderr_g_per_c", vec3ToJson(f.temperature->stderr_g_per_c)}};
  if (!f.sources.empty()) doc["sources"] = Json::array();
  for (const CalibrationSource& s : f.sources)
    doc["sources"].push_back({{"kind", s.kind},
                              {"input", s.input},
                              {"observations", s.observations},
                              {"hours", s.hours}});
  if (f.failed) {
    doc["failed"] = true;
    doc["failed_reasons"] = f.failed_reasons;
  }
  if (f.gyro) doc["gyro"] = gyroBlockToJson(*f.gyro);
  return doc;
}

namespace {

bool isScalar(const Json& j) {
  return !j.is_object() && !j.is_array();
}

// Two-space indented JSON with every array of scalars (a vector, a matrix row) on one line.
// Scalars are nlohmann's own dump: shortest round-trip doubles, escaped strings (invalid UTF-8
// in a device string is replaced, never a throw).
void pretty(const Json& j, int depth, std::string& out) {
  const std::string pad(std::size_t(2 * (depth + 1)), ' ');
  const std::string close_pad(std::size_t(2 * depth), ' ');
  if (isScalar(j)) {
    out += j.dump(-1, ' ', false, Json::error_handler_t::replace);
  } else if (j.empty()) {
    out += j.is_array() ? "[]" : "{}";
  } else if (j.is_array() && std::all_of(j.begin(), j.end(), isScalar)) {
    out += '[';
    for (std::size_t i = 0; i < j.size(); ++i) {
      if (i) out += ", ";
      pretty(j[i], depth + 1, out);
    }
    out += ']';
  } else {
    const bool object = j.is_object();
    out += object ? "{\n" : "[\n";
    std::size_t i = 0;
    for (auto it = j.begin(); it != j.end(); ++it, ++i) {
      if (i) out += ",\n";
      out += pad;
      if (object) {
        out += Json(it.key()).dump(-1, ' ', false, Json::error_handler_t::replace);
        out += ": ";
      }
      pretty(*it, depth + 1, out);
    }
    out += '\n' + close_pad + (object ? '}' : ']');
  }
}

}  // namespace

std::string gravityText(const CalibrationFile& f) {
  if (!f.gravity_recorded)
    return "not recorded: standard g assumed (" + fixedText(kStandardGravity, 5) +
           " m/s²; the file predates the gravity key or comes from another tool)";
  return gravitySettingText(f.gravity);
}

std::string formatCalibrationFile(const CalibrationFile& f) {
  std::string out;
  pretty(calibrationFileToJson(f), 0, out);
  return out + "\n";
}

Result<CalibrationFile> calibrationFileFromJson(const nlohmann::ordered_json& doc,
                                                std::string_view source) {
  try {
    return fromJsonOrThrow(doc);
  } catch (const FieldError& e) {
    return Error{std::string(source) + ": field '" + e.path + "' " + e.problem};
  }
}

Result<CalibrationFile> parseCalibrationFile(std::string_view text, std::string_view source) {
  Json doc;
  try {
    doc = Json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    std::string msg = std::string(source) + " is not valid JSON: " + e.what();
    // Python and others write NaN/Infinity literals, which JSON does not have: say so.
    std::size_t at = std::min<std::size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    while (at > 0 &&
           (std::isalpha(static_cast<unsigned char>(text[at - 1])) || text[at - 1] == '-'))
      --at;
    std::string token;
    for (std::size_t i = at; i < text.size() && token.size() < 4; ++i)
      token += char(std::tolower(static_cast<unsigned char>(text[i])));
    if (token.rfind("nan", 0) == 0 || token.rfind("inf", 0) == 0 || token.rfind("-inf", 0) == 0)
      msg += " (NaN and Infinity cannot be stored in a calibration file)";
    return Error{msg};
  } catch (const nlohmann::json::exception& e) {  // e.g. a number that overflows a double
    return Error{std::string(source) + " cannot be read: " + e.what()};
  }
  return calibrationFileFromJson(doc, source);
}

Status writeTextFileAtomically(const std::string& path, std::string_view text) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Error{"cannot write " + tmp + ": " + std::strerror(errno)};
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      return Error{"cannot write " + tmp + ": " + why};
    }
    done += std::size_t(n);
  }
  const bool synced = ::fsync(fd) == 0;
  const std::string sync_error = synced ? "" : std::strerror(errno);
  if (::close(fd) != 0 || !synced) {
    const std::string why = synced ? std::strerror(errno) : sync_error;
    ::unlink(tmp.c_str());
    return Error{"cannot write " + tmp + ": " + why};
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    return Error{"cannot rename " + tmp + " to " + path + ": " + why};
  }
  syncParentDirectory(path);
  return Ok{};
}

Status writeCalibrationFile(const std::string& path, const CalibrationFile& f) {
  const std::string text = formatCalibrationFile(f);
  // The reader must accept what is written: check before touching the disk.
  if (auto check = parseCalibrationFile(text, "the calibration to be written"); !check)
    return Error{"Refusing to write " + path + ": " + check.error().message};
  return writeTextFileAtomically(path, text);
}

Result<CalibrationFile> readCalibrationFile(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    return Error{"cannot open calibration file " + path + ": " + std::strerror(errno)};
  if (!S_ISREG(st.st_mode)) return Error{path + " is not a regular file: not a calibration file"};
  if (st.st_size > kMaxFileBytes)
    return Error{path + " is " + std::to_string(st.st_size >> 20) +
                 " MiB: too large for a calibration file (the limit is 64 MiB)"};
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{"cannot open calibration file " + path + ": " + std::strerror(errno)};
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) return Error{"cannot read calibration file " + path};
  const std::string text = buffer.str();
  if (text.empty()) return Error{path + " is empty: not a calibration file"};
  return parseCalibrationFile(text, path);
}

}  // namespace icocal
