// A free-living wrist recording with a known calibration (docs/autocal.md): days of sleep,
// sitting, walking and non-wear on a table, the device's temperature following the wearer
// (about 32 °C worn, the room's 18–22 °C off the wrist: cycles of 10–15 °C), and a sensor
// A = S (V + O + K (T − T0)) with white and correlated noise, a per-bout model error (the
// 1–3 mg of nonlinearity and hysteresis of real MEMS parts), 12-bit counts, clipping at its
// range, and a few still-looking epochs hiding slow motion. Seeded: same options, same data.
// Two renderings of one schedule: sample by sample (the files and the benchmark) and, for Monte
// Carlo tests, the still epochs' statistics drawn directly (thousands of times faster).
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "core/capture/sample.hpp"
#include "core/model/autocal_fit.hpp"

namespace icocal {

struct FreeLivingOptions {
  double days = 7.0;
  double rate_hz = 100.0;
  double range_g = 8.0;         ///< clipping (AX3: ±8 g)
  double counts_per_g = 256.0;  ///< quantisation (AX3 at ±8 g: 256 LSB/g); 0: none
  double noise_g = 0.0025;      ///< white noise per axis (g rms)
  double ar_noise_g = 0.0015;   ///< AR(1) noise per axis (g rms), correlation ar_rho/sample
  double ar_rho = 0.95;
  double bout_error_g = 0.0015;         ///< per-bout model error per axis (g rms)
  double tremor_g = 0.002;              ///< wrist micro-motion during still bouts (g rms)
  double contaminated_fraction = 0.02;  ///< still bouts hiding slow motion (10–40 mg bias)
  double room_c = 20.0;                 ///< off-wrist temperature (°C), ±2 °C over the day
  double skin_c = 32.0;                 ///< worn temperature (°C)
  double thermal_tau_s = 900.0;         ///< the device's thermal time constant
  double non_wear_hours = 3.0;          ///< per day, on a table
  /// Per day, minutes in which the device repeats its last sample (an idle-sleep mode, as
  /// ActiGraph's): still epochs with SD 0 and identical means, to be left out.
  double idle_sleep_minutes = 0.0;
  double start_unix_s = 1767225600.0;  ///< 2026-01-01T00:00:00Z, midnight
  std::uint64_t seed = 1;
};

/// What the wearer is doing.
enum class Activity : std::uint8_t { kSleep, kSit, kWalk, kTable, kIdleSleep };

/// One bout of the schedule.
struct Bout {
  Activity activity = Activity::kSit;
  double t_start = 0.0;  ///< s from the start
  double duration = 0.0;
  Vec3 direction = Vec3::UnitZ();     ///< gravity in the body frame while still (unit)
  Vec3 model_error = Vec3::Zero();    ///< added to V (g)
  Vec3 hidden_motion = Vec3::Zero();  ///< slow linear acceleration (g), zero for clean bouts
};

/// The truth the simulator uses and the schedule it plays.
class FreeLivingSimulator {
 public:
  FreeLivingSimulator(TemperatureCalibration truth, FreeLivingOptions options);

  /// A plausible AX3-like truth: S within ±1.5 % of 1 with ±0.5 % cross-axis terms, O within
  /// ±40 mg, K within ±1.5 mg/°C, T0 = 26 °C. Same seed, same truth.
  static TemperatureCalibration randomTruth(std::uint64_t seed);

  const TemperatureCalibration& truth() const { return truth_; }
  const FreeLivingOptions& options() const { return options_; }
  const std::vector<Bout>& schedule() const { return bouts_; }
  double duration() const { return duration_; }
  std::uint64_t totalSamples() const;
  /// Device temperature (°C) at time t (s from the start).
  double temperatureAt(double t) const;

  /// Next sample (axes in g, t in Unix seconds); false at the end.
  bool next(Sample& s);
  /// Restarts the sample stream (same data).
  void rewind();

  /// The still epochs the finder would keep (aligned epochs wholly inside still bouts; not
  /// idle-sleep or table bouts' identical repeats), their statistics drawn directly.
  std::vector<StillEpoch> stillEpochs(double epoch_s = 10.0) const;

 private:
  void buildSchedule();
  Vec3 reading(const Vec3& a_true, double temperature) const;

  TemperatureCalibration truth_;
  FreeLivingOptions options_;
  Mat3 s_inv_;
  std::vector<Bout> bouts_;
  std::vector<float> temperature_;  ///< per minute
  double duration_ = 0.0;
  // Sample stream state.
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uint64_t index_ = 0;
  std::size_t bout_ = 0;
  Vec3 ar_ = Vec3::Zero();
  Vec3 held_raw_ = Vec3::Zero();
  bool held_valid_ = false;
  double walk_phase_ = 0.0;
};

}  // namespace icocal
