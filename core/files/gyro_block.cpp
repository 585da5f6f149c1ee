// The calibration file's gyro block (see gyro_block.hpp).
#include "core/files/gyro_block.hpp"

#include <cmath>
#include <cstdio>

namespace icocal {
namespace {

using Json = nlohmann::ordered_json;

struct BlockError {
  std::string message;
};

const Json& field(const Json& j, const char* name) {
  const auto it = j.find(name);
  if (it == j.end()) throw BlockError{std::string("gyro.") + name + " is missing"};
  return *it;
}

double number(const Json& j, const std::string& path) {
  if (!j.is_number() || !std::isfinite(j.get<double>()))
    throw BlockError{path + " is " + (j.is_null() ? "null" : j.dump()) + "; expected a finite number"};
  return j.get<double>();
}

template <int N>
Eigen::Matrix<double, N, 1> numbers(const Json& j, const std::string& path) {
  if (!j.is_array() || j.size() != std::size_t(N))
    throw BlockError{path + (j.is_array() ? " has " + std::to_string(j.size()) + " elements"
                                          : std::string(" is not an array")) +
                     "; expected " + std::to_string(N) + " numbers"};
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) v(i) = number(j[std::size_t(i)], path + "[" + std::to_string(i) + "]");
  return v;
}

Json list(const double* v, int n) {
  Json a = Json::array();
  for (int i = 0; i < n; ++i) a.push_back(v[i]);
  return a;
}

}  // namespace

Result<GyroBlock> makeGyroBlock(const GyroFitResult& fit, const GyroUnits& units) {
  GyroBlock b;
  b.calibration = fit.calibration;
  b.standard_errors = fit.standard_errors;
  b.determined_by_data = fit.determined_by_data;
  b.held = fit.held_names;
  b.kg_stderr = fit.kg_se;
  b.units = units;
  b.stills = fit.stills;
  b.turns = fit.turns;
  b.rms_turn_error_before_deg = std::isfinite(fit.rms_turn_error_before_deg) ? fit.rms_turn_error_before_deg : 0.0;
  b.rms_turn_error_after_deg = std::isfinite(fit.rms_turn_error_after_deg) ? fit.rms_turn_error_after_deg : 0.0;
  if (!b.calibration.toParams().allFinite() || !b.standard_errors.allFinite() ||
      !b.calibration.kg.allFinite())
    return Error{"the gyroscope fit has non-finite numbers; it cannot be stored"};
  return b;
}

nlohmann::ordered_json gyroBlockToJson(const GyroBlock& b) {
  const GyroParams p = b.calibration.toParams();
  Json j;
  j["units"] = "°/s";
  j["input_units"] = b.units.name;
  j["per_deg_s"] = b.units.per_deg_s;
  j["zero"] = list(b.units.zero.data(), 3);
  j["range_dps"] = std::isfinite(b.units.range_dps) ? Json(b.units.range_dps) : Json(nullptr);
  j["T"] = list(p.data(), 9);
  j["b"] = list(p.data() + 9, 3);
  j["stderr"] = {{"T", list(b.standard_errors.data(), 9)},
                 {"b", list(b.standard_errors.data() + 9, 3)}};
  const bool temperature = b.calibration.hasTemperature();
  j["kg"] = temperature ? list(b.calibration.kg.data(), 3) : Json(nullptr);
  j["kg_stderr"] = temperature ? list(b.kg_stderr.data(), 3) : Json(nullptr);
  j["reference_temperature_c"] = temperature ? Json(b.calibration.reference_c) : Json(nullptr);
  j["determined_by_data"] = list(b.determined_by_data.data(), 12);
  j["held"] = b.held;
  j["stills"] = b.stills;
  j["turns"] = b.turns;
  j["rms_turn_error_deg"] = {{"before", b.rms_turn_error_before_deg},
                             {"after", b.rms_turn_error_after_deg}};
  return j;
}

std::string gyroBlockText(const GyroBlock& b) {
  const GyroParams p = b.calibration.toParams();
  const GyroParams& se = b.standard_errors;
  std::string s;
  char line[256];
  std::snprintf(line, sizeof line,
                "\nGyroscope   Ω = T (W + b), °/s; raw in %s (%g per °/s, zero %g, %g, %g)%s; %zu "
                "still poses, %zu turns\n",
                b.units.name.c_str(), b.units.per_deg_s, b.units.zero.x(), b.units.zero.y(),
                b.units.zero.z(), std::isfinite(b.units.range_dps) ? ", range known" : "", b.stills,
                b.turns);
  s += line;
  for (int r = 0; r < 3; ++r) {
    std::snprintf(line, sizeof line, "  T%c = %9.5f ± %.5f  %9.5f ± %.5f  %9.5f ± %.5f\n", "xyz"[r],
                  p(3 * r), se(3 * r), p(3 * r + 1), se(3 * r + 1), p(3 * r + 2), se(3 * r + 2));
    s += line;
  }
  std::snprintf(line, sizeof line, "  b  = (%.4f ± %.4f, %.4f ± %.4f, %.4f ± %.4f) °/s\n", p(9),
                se(9), p(10), se(10), p(11), se(11));
  s += line;
  if (b.calibration.hasTemperature()) {
    std::snprintf(line, sizeof line, "  Kg = (%.4f, %.4f, %.4f) °/s per °C at θ0 = %.2f °C\n",
                  b.calibration.kg.x(), b.calibration.kg.y(), b.calibration.kg.z(),
                  b.calibration.reference_c);
    s += line;
  }
  if (!b.held.empty()) {
    s += "  not determined by the turns (at the prior, T = I):";
    for (const std::string& h : b.held) s += " " + h;
    s += "\n";
  }
  std::snprintf(line, sizeof line, "  RMS turn error %.3f° → %.3f°\n", b.rms_turn_error_before_deg,
                b.rms_turn_error_after_deg);
  return s + line;
}

Result<GyroBlock> gyroBlockFromJson(const nlohmann::ordered_json& j) {
  try {
    if (!j.is_object()) throw BlockError{"gyro is not an object"};
    GyroBlock b;
    const Json& input = field(j, "input_units");
    if (!input.is_string()) throw BlockError{"gyro.input_units is not a string"};
    b.units.name = input.get<std::string>();
    b.units.per_deg_s = number(field(j, "per_deg_s"), "gyro.per_deg_s");
    if (!(b.units.per_deg_s > 0)) throw BlockError{"gyro.per_deg_s must be positive"};
    b.units.zero = numbers<3>(field(j, "zero"), "gyro.zero");
    const Json& range = field(j, "range_dps");
    b.units.range_dps = range.is_null() ? INFINITY : number(range, "gyro.range_dps");
    GyroParams p;
    p.head<9>() = numbers<9>(field(j, "T"), "gyro.T");
    p.tail<3>() = numbers<3>(field(j, "b"), "gyro.b");
    const Json& se = field(j, "stderr");
    if (!se.is_object()) throw BlockError{"gyro.stderr is not an object"};
    b.standard_errors.head<9>() = numbers<9>(field(se, "T"), "gyro.stderr.T");
    b.standard_errors.tail<3>() = numbers<3>(field(se, "b"), "gyro.stderr.b");
    GyroCalibration rest;
    const Json& kg = field(j, "kg");
    if (!kg.is_null()) {
      rest.kg = numbers<3>(kg, "gyro.kg");
      b.kg_stderr = numbers<3>(field(j, "kg_stderr"), "gyro.kg_stderr");
      rest.reference_c = number(field(j, "reference_temperature_c"), "gyro.reference_temperature_c");
    }
    b.calibration = GyroCalibration::fromParams(p, rest);
    b.determined_by_data = numbers<12>(field(j, "determined_by_data"), "gyro.determined_by_data");
    const Json& held = field(j, "held");
    if (!held.is_array()) throw BlockError{"gyro.held is not an array"};
    for (const Json& h : held) {
      if (!h.is_string()) throw BlockError{"gyro.held has an entry that is not a name"};
      b.held.push_back(h.get<std::string>());
    }
    const Json& stills = field(j, "stills");
    const Json& turns = field(j, "turns");
    if (!stills.is_number_unsigned() || !turns.is_number_unsigned())
      throw BlockError{"gyro.stills and gyro.turns must be counts"};
    b.stills = stills.get<std::size_t>();
    b.turns = turns.get<std::size_t>();
    const Json& rms = field(j, "rms_turn_error_deg");
    if (!rms.is_object()) throw BlockError{"gyro.rms_turn_error_deg is not an object"};
    b.rms_turn_error_before_deg = number(field(rms, "before"), "gyro.rms_turn_error_deg.before");
    b.rms_turn_error_after_deg = number(field(rms, "after"), "gyro.rms_turn_error_deg.after");
    return b;
  } catch (const BlockError& e) {
    return Error{e.message};
  }
}

}  // namespace icocal
