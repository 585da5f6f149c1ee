#include "core/model/gravity.hpp"

#include <cmath>
#include <numbers>

#include "core/model/number_text.hpp"

namespace icocal {

double normalGravityWgs84(double latitude_deg) {
  const double s = std::sin(latitude_deg * std::numbers::pi / 180.0);
  const double s2 = s * s;
  return 9.7803253359 * (1.0 + 0.00193185265241 * s2) / std::sqrt(1.0 - 0.00669437999013 * s2);
}

Result<double> localGravity(double latitude_deg, double altitude_m) {
  if (!(latitude_deg >= -90.0 && latitude_deg <= 90.0))
    return Error{"The latitude must be between -90 and 90 degrees (north positive)."};
  if (!(altitude_m >= -500.0 && altitude_m <= 9000.0))
    return Error{"The altitude must be between -500 and 9000 m above sea level."};
  return normalGravityWgs84(latitude_deg) - kFreeAirGradient * altitude_m;
}

Status checkGravity(double g_m_s2) {
  if (!(g_m_s2 >= 9.76 && g_m_s2 <= 9.84)) {
    return Error{"Gravity " + generalText(g_m_s2, 6) +
                 " m/s² is not a value found on the Earth's surface (9.78 at the equator to "
                 "9.83 at the poles): give it in m/s², or give the latitude instead."};
  }
  return Ok{};
}

Result<GravitySetting> gravityFromValue(double g_m_s2) {
  if (auto ok = checkGravity(g_m_s2); !ok) return ok.error();
  GravitySetting g;
  g.g_m_s2 = g_m_s2;
  g.source = "given by the user";
  g.set = true;
  return g;
}

Result<GravitySetting> gravityFromLatitude(double latitude_deg, double altitude_m) {
  auto local = localGravity(latitude_deg, altitude_m);
  if (!local) return local.error();
  GravitySetting g;
  g.g_m_s2 = *local;
  g.source = "WGS-84 normal gravity at latitude " + fixedText(latitude_deg, 4) + "°, altitude " +
             fixedText(altitude_m, 0) + " m";
  g.set = true;
  return g;
}

std::string gravitySettingText(const GravitySetting& g) {
  const std::string output =
      g.output_in_standard_g ? "output in standard g" : "output in units of local g";
  if (!g.set)
    return "not set: standard g assumed (" + fixedText(kStandardGravity, 5) + " m/s²); " + output +
           " (give the latitude or the local gravity when calibrating)";
  return fixedText(g.g_m_s2, 5) + " m/s² (" + g.source + "); " + output;
}

}  // namespace icocal
