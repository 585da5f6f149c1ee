// A virtual gyroscope with its own true errors, read alongside a SimulatedTour (its rateBody),
// for the gyro fit's Monte Carlo tests, the `sim` source and the AX6 files icocal writes.
// It follows the model inverted: W = T⁻¹ Ω − b(θ) + noise (°/s).
#pragma once

#include <cstdint>
#include <random>

#include "core/capture/sample.hpp"
#include "core/model/gyro_model.hpp"
#include "core/model/model.hpp"

namespace icocal {

struct SimulatedGyro {
  GyroCalibration truth;    ///< the T, b (and Kg at θ0) a perfect calibration recovers
  double noise_dps = 0.05;  ///< white rate noise per axis (°/s rms) at the output rate
  /// Full scale (±°/s); a reading beyond it is clamped (and said saturated by the caller).
  double range_dps = 2000.0;

  /// A MEMS gyroscope of a 6-axis part at 100 Hz: scales 1–3 % off (either sign), the six
  /// misalignment terms up to ±0.05, bias up to ±3 °/s per axis, 0.05 °/s rms noise (BMI160:
  /// 0.007 °/s/√Hz over its 50 Hz bandwidth). Same seed, same gyroscope.
  static SimulatedGyro mems(std::uint64_t seed);
  /// A factory-calibrated part (its output already in calibrated units): scales within
  /// ±0.2 %, misalignments within ±0.001, bias within ±0.1 °/s, the same noise.
  static SimulatedGyro factoryCalibrated(std::uint64_t seed);

  /// The reading W (°/s) of a true body rate Ω (°/s) at a temperature (NaN: θ0), with noise.
  Vec3 read(const Vec3& rate_dps, std::mt19937_64& rng, double temperature_c = NAN) const;
};

}  // namespace icocal
