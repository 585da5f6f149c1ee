// Local gravity: the model's unit is the local |g| (docs/method.md, "Local gravity"). WGS-84
// normal gravity on the ellipsoid (Somigliana's closed form) and the free-air correction.
#pragma once

#include <string>

#include "core/model/result.hpp"

namespace icocal {

/// Standard gravity (m/s²), the conventional 1 g of datasheets.
inline constexpr double kStandardGravity = 9.80665;

/// WGS-84 normal gravity at geodetic latitude φ (degrees, −90..90), on the ellipsoid (m/s²):
/// γ = 9.7803253359 (1 + 0.00193185265241 sin²φ) / sqrt(1 − 0.00669437999013 sin²φ).
double normalGravityWgs84(double latitude_deg);

/// Free-air correction: gravity falls by about 3.086e-6 m/s² per metre above the ellipsoid.
inline constexpr double kFreeAirGradient = 3.086e-6;

/// Normal gravity at a latitude and an altitude above the ellipsoid (m), free-air corrected.
/// Refuses a latitude outside −90..90 or an altitude outside −500..9000 m.
Result<double> localGravity(double latitude_deg, double altitude_m = 0.0);

/// Refuses a gravity value (m/s²) outside 9.76–9.84, where no place on the Earth's surface
/// lies (9.780 at the equator, 9.832 at the poles; mountains and mines a few mm/s² more).
Status checkGravity(double g_m_s2);

/// Where a gravity value came from, for files and reports: "standard (9.80665 m/s²)",
/// "given by the user", "WGS-84 normal gravity at latitude 60.0000°, altitude 0 m".
struct GravitySetting {
  double g_m_s2 = kStandardGravity;
  std::string source = "standard gravity (not set: calibrated output is in units of local g)";
  bool set = false;  ///< false: nobody said where the sensor was calibrated
  /// The unit of the calibrated output: false (desk calibrate, the default) local g, |A| = 1 at
  /// rest; true (autocal --gravity) standard g, |A| = g_m_s2 / 9.80665 at rest.
  bool output_in_standard_g = false;
};

/// Local gravity given as a value (m/s²): checked by checkGravity, source "given by the user".
/// The one conversion the CLI's --gravity and the app's Local gravity setting share.
Result<GravitySetting> gravityFromValue(double g_m_s2);

/// Local gravity from a latitude (degrees, north positive) and an altitude (m above sea level):
/// localGravity, source "WGS-84 normal gravity at latitude 60.0000°, altitude 0 m" (locale-free).
/// The one conversion the CLI's --latitude/--altitude and the app's setting share.
Result<GravitySetting> gravityFromLatitude(double latitude_deg, double altitude_m = 0.0);

/// The gravity a fit used, in one line for people: "9.81910 m/s² (WGS-84 …); output in units
/// of local g", or "not set: standard g assumed (…)". Locale-free numbers.
std::string gravitySettingText(const GravitySetting& gravity);

}  // namespace icocal
