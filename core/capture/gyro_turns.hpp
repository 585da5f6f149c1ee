// The gyroscope's part of a desk tour: its mean rate in each still window (for the bias) and
// its samples over each turn between two consecutive still windows (for T), found live or
// from a recording alongside the accelerometer's still windows (docs/core.md, "Gyroscope from
// the turns"). Memory: the samples since the last still window ended, at most
// TurnOptions::max_buffered_samples.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <vector>

#include "core/capture/sample.hpp"
#include "core/capture/stillness.hpp"
#include "core/model/gyro_fit.hpp"
#include "core/model/observation.hpp"

namespace icocal {

struct TurnOptions {
  /// A turn longer than this (s) is not used: the sensor was put down, carried or worn, not
  /// turned at a desk, and the bias integrates to more than the turn tells.
  double max_turn_s = 30.0;
  /// A step between gyro timestamps longer than this (s), a flagged gap, a saturated or unknown
  /// reading breaks the turn it falls in (it cannot be integrated).
  double max_gap_s = 0.2;
  /// Samples kept at most (since the last still window ended); beyond, the buffer is dropped
  /// and the turn it held is lost. 2²⁰: about 3 hours at 100 Hz, 40 MiB.
  std::size_t max_buffered_samples = std::size_t{1} << 20;
};

/// The gyroscope's still poses and turns, one GyroStill per still window in window order.
struct GyroTrack {
  std::vector<GyroStill> stills;
  std::vector<GyroTurn> turns;
  std::size_t long_turns = 0;    ///< not used: longer than max_turn_s
  std::size_t broken_turns = 0;  ///< not used: a gap, a saturated or unknown reading in it
  std::uint64_t samples = 0;     ///< gyro readings seen
};

/// Collects a GyroTrack from gyro readings and the still windows found on the same stream.
/// Feed the readings in time order, and each still window as the accelerometer's detector
/// reports it (after the window's last sample has been pushed).
class TurnTracker {
 public:
  explicit TurnTracker(const TurnOptions& options = {});

  /// One gyro reading W (°/s) at t; `bad`: a gap before it, saturated or not finite.
  void push(double t, const Vec3& w_dps, float temperature_c, bool bad);
  /// A still window [t_start, t_end] ended: its still pose, and the turn from the one before.
  void windowFound(const Observation& window);

  const GyroTrack& track() const { return track_; }
  GyroTrack take() { return std::move(track_); }

 private:
  struct Entry {
    double t;
    Vec3 w;
    float temperature;
    bool bad;
  };
  GyroStill stillOf(const Observation& window) const;

  TurnOptions options_;
  std::deque<Entry> buffer_;
  GyroTrack track_;
  double previous_mid_ = NAN;  ///< middle of the last still window: where the next turn starts
  bool lost_ = false;          ///< the buffer overflowed since the last still window
};

/// findStillWindows with the gyroscope: `gyro` gives the reading of the sample `next` returned
/// last (nullptr: none), in `gyro_units`; the track comes back in `track`.
StillWindows findStillWindowsAndTurns(const std::function<bool(Sample&)>& next,
                                      const std::function<const std::array<float, 3>*()>& gyro,
                                      const StillnessOptions& options, const InputUnits& units,
                                      const GyroUnits& gyro_units, GyroTrack& track,
                                      const TurnOptions& turn_options = {});

}  // namespace icocal
