// One reading of a triaxial accelerometer as it comes off a device, in the device's units.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <string>

#include "core/model/model.hpp"

namespace icocal {

/// Flags carried by a Sample.
enum SampleFlags : std::uint32_t {
  kSampleSaturated = 1u << 0,    ///< an axis reached the device's range
  kSampleSequenceGap = 1u << 1,  ///< one or more reports were lost just before this one
};

/// A raw sample: timestamp (s), three axes in input units (counts), optional temperature (°C).
struct Sample {
  double t = 0.0;
  std::array<double, 3> axes{0.0, 0.0, 0.0};
  float temperature = NAN;  ///< NaN when the device does not report it
  std::uint32_t flags = 0;  ///< SampleFlags

  bool saturated() const { return (flags & kSampleSaturated) != 0; }
  bool afterGap() const { return (flags & kSampleSequenceGap) != 0; }
  bool hasTemperature() const { return !std::isnan(temperature); }
  bool finite() const {
    return std::isfinite(t) && std::isfinite(axes[0]) && std::isfinite(axes[1]) &&
           std::isfinite(axes[2]);
  }
};

/// How input units map to g: v = (counts - zero) / sensitivity, per axis.
struct InputUnits {
  double sensitivity = 1.0;   ///< units per g (ADXL345: 256 LSB/g)
  Vec3 zero = Vec3::Zero();   ///< nominal zero-g reading, in units (16-bit ADC: 32768)
  double range_g = INFINITY;  ///< full-scale range in g; |v| at or beyond it is saturated

  /// Uncalibrated acceleration V in g of a sample.
  Vec3 toG(const Sample& s) const {
    return (Vec3(s.axes[0], s.axes[1], s.axes[2]) - zero) / sensitivity;
  }
};

/// How a gyroscope's readings map to °/s: w = (reading − zero) / per_deg_s, per axis. A reading
/// in °/s has per_deg_s 1; one in rad/s has π/180 (1 rad/s = 57.3 °/s); counts have the part's
/// sensitivity (LSB per °/s). `name` says what the readings are in, for every output.
struct GyroUnits {
  double per_deg_s = 1.0;
  Vec3 zero = Vec3::Zero();
  double range_dps = INFINITY;  ///< full scale (±°/s); INFINITY when unknown
  std::string name = "°/s";     ///< "°/s", "rad/s" or "counts"

  /// The rate in °/s of a reading.
  Vec3 toDegS(const std::array<float, 3>& r) const {
    return (Vec3(double(r[0]), double(r[1]), double(r[2])) - zero) / per_deg_s;
  }
  /// Readings in rad/s: per_deg_s = π/180.
  static GyroUnits radPerS() {
    GyroUnits u;
    u.per_deg_s = 3.14159265358979323846 / 180.0;
    u.name = "rad/s";
    return u;
  }
};

}  // namespace icocal
