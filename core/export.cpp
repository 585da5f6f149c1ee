#include "core/export.hpp"

#include <cassert>
#include <cmath>
#include <cstdio>

namespace icocal {
namespace {

std::string format(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

// A float literal: the nearest float, 9 significant digits, always with a '.' or exponent.
std::string floatLiteral(double v) {
  std::string s = format("%.9g", double(static_cast<float>(v)));
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s + "f";
}

// Device strings are untrusted: keep printable ASCII, and never close the comment.
std::string commentSafe(const std::string& s) {
  std::string out;
  for (char c : s) out += (c >= 0x20 && c < 0x7f) ? c : '?';
  for (std::size_t at; (at = out.find("*/")) != std::string::npos;) out.replace(at, 2, "*_/");
  return out;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
  return out;
}

std::string hex4(unsigned v) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04x", v & 0xffffu);
  return buf;
}

// A device string on one line, for a CSV comment.
std::string oneLine(const std::string& s) {
  std::string out;
  for (char c : s) out += (c == '\n' || c == '\r') ? ' ' : c;
  return out;
}

}  // namespace

bool isValidCPrefix(std::string_view p) {
  if (p.empty() || p.size() > 32 || (p[0] >= '0' && p[0] <= '9')) return false;
  for (char c : p)
    if (!((c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

std::string calibrationCHeader(const CalibrationFile& f, std::string_view prefix_view) {
  assert(isValidCPrefix(prefix_view));
  const std::string P(prefix_view);
  const std::string fn = lower(prefix_view) + "_apply";
  const SensorIdentity& id = f.sensor;
  const FitResult& fit = f.fit;
  std::string h;
  h += "/* Accelerometer calibration written by icocal " + commentSafe(f.software_version) +
       ". Do not edit: regenerate with `icocal export`.\n";
  h += " *\n";
  h += " * Device:        " + commentSafe(id.name) + "\n";
  h += " * Transport:     " + commentSafe(id.transport) + ", VID:PID " + hex4(id.vid) + ":" +
       hex4(id.pid) + ", serial " + (id.serial.empty() ? "(none)" : commentSafe(id.serial)) +
       ", profile " + (id.profile.empty() ? "(none)" : commentSafe(id.profile)) + "\n";
  h += " * Calibrated:    " + commentSafe(f.created) + " (UTC), " +
       std::to_string(f.observations.size()) + " poses, " + std::string(toString(fit.method)) +
       " fit\n";
  h += " * D-efficiency:  " + format("%.4f", fit.design.d_efficiency) +
       "   G-efficiency: " + format("%.4f", fit.design.g_efficiency) + "\n";
  h += " * Error of |a| - 1 g: " + format("%.2f", fit.error_before_mg) + " mg before, " +
       format("%.2f", fit.error_after_mg) + " mg after (mean absolute)\n";
  h += " *\n";
  h += " * Model (Ye & Su 2015, eq. 8): a = S (v + O), v = (raw - ZERO) / SENSITIVITY_PER_G,\n";
  h += " * raw in " + commentSafe(id.units) + ", v and a in g, S symmetric and dimensionless.\n";
  h += " */\n";
  const std::string guard = P + "_CALIBRATION_H";
  h += "#ifndef " + guard + "\n#define " + guard + "\n\n";
  h += "#define " + P + "_SENSITIVITY_PER_G " + floatLiteral(id.input.sensitivity) + "\n\n";
  h += "static const float " + P + "_ZERO[3] = {" + floatLiteral(id.input.zero(0)) + ", " +
       floatLiteral(id.input.zero(1)) + ", " + floatLiteral(id.input.zero(2)) + "};\n";
  h += "static const float " + P + "_S[3][3] = {\n";
  for (int r = 0; r < 3; ++r) {
    h += "    {" + floatLiteral(fit.calibration.S(r, 0)) + ", " +
         floatLiteral(fit.calibration.S(r, 1)) + ", " + floatLiteral(fit.calibration.S(r, 2)) +
         (r < 2 ? "},\n" : "}};\n");
  }
  h += "static const float " + P + "_O[3] = {" + floatLiteral(fit.calibration.O(0)) + ", " +
       floatLiteral(fit.calibration.O(1)) + ", " + floatLiteral(fit.calibration.O(2)) +
       "}; /* g */\n\n";
  h += "/* a_g = S ((raw - ZERO) / SENSITIVITY_PER_G + O) */\n";
  h += "static inline void " + fn + "(const float raw[3], float a_g[3]) {\n";
  h += "  float v[3];\n";
  h += "  int i;\n";
  h += "  for (i = 0; i < 3; ++i) v[i] = (raw[i] - " + P + "_ZERO[i]) / " + P +
       "_SENSITIVITY_PER_G + " + P + "_O[i];\n";
  h += "  for (i = 0; i < 3; ++i) a_g[i] = " + P + "_S[i][0] * v[0] + " + P + "_S[i][1] * v[1] + " +
       P + "_S[i][2] * v[2];\n";
  h += "}\n\n";
  h += "#endif /* " + guard + " */\n";
  return h;
}

std::string observationsCsv(const CalibrationFile& f) {
  std::string out;
  out += "# icocal observations of " + oneLine(f.sensor.name) + " (serial " +
         oneLine(f.sensor.serial) + "), calibrated " + oneLine(f.created) + "\n";
  out +=
      "# x,y,z: mean uncalibrated acceleration V (g); cov_*: covariance of the mean (g^2); "
      "t in s; temperature in degC (empty: unknown); residual_mg: |S(V+O)| - 1 g in mg\n";
  out +=
      "target,x,y,z,cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz,samples,t_start,t_end,"
      "temperature,residual_mg\n";
  char buf[1024];
  for (const Observation& o : f.observations) {
    const Mat3& c = o.covariance;
    const double residual_mg = (f.fit.calibration.apply(o.mean).norm() - 1.0) * 1000.0;
    std::string temperature = std::isnan(o.temperature) ? "" : format("%.17g", o.temperature);
    std::snprintf(buf, sizeof buf,
                  "%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%zu,%.17g,%.17g,%s,"
                  "%.17g\n",
                  o.target, o.mean(0), o.mean(1), o.mean(2), c(0, 0), c(0, 1), c(0, 2), c(1, 1),
                  c(1, 2), c(2, 2), o.samples, o.t_start, o.t_end, temperature.c_str(),
                  residual_mg);
    out += buf;
  }
  return out;
}

}  // namespace icocal
