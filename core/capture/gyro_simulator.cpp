// The virtual gyroscope (see gyro_simulator.hpp).
#include "core/capture/gyro_simulator.hpp"

#include <algorithm>

#include <Eigen/LU>

namespace icocal {

namespace {

SimulatedGyro drawGyro(std::uint64_t seed, double scale_lo, double scale_hi, double misalignment,
                       double bias) {
  std::mt19937_64 rng(seed ^ 0x67797230ull);  // "gyr0": not the accelerometer's draws
  std::uniform_real_distribution<double> scale(scale_lo, scale_hi), sign(-1.0, 1.0);
  std::uniform_real_distribution<double> cross(-misalignment, misalignment), offset(-bias, bias);
  SimulatedGyro g;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      g.truth.T(r, c) = r == c ? 1.0 + std::copysign(scale(rng), sign(rng)) : cross(rng);
  for (int a = 0; a < 3; ++a) g.truth.b[a] = offset(rng);
  return g;
}

}  // namespace

SimulatedGyro SimulatedGyro::mems(std::uint64_t seed) {
  return drawGyro(seed, 0.01, 0.03, 0.05, 3.0);
}

SimulatedGyro SimulatedGyro::factoryCalibrated(std::uint64_t seed) {
  return drawGyro(seed, 0.0, 0.002, 0.001, 0.1);
}

Vec3 SimulatedGyro::read(const Vec3& rate_dps, std::mt19937_64& rng, double temperature_c) const {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 w = truth.T.inverse() * rate_dps - truth.bias(temperature_c);
  if (noise_dps > 0.0) w += noise_dps * Vec3(n(rng), n(rng), n(rng));
  for (int a = 0; a < 3; ++a) w[a] = std::clamp(w[a], -range_dps, range_dps);
  return w;
}

}  // namespace icocal
