// Stillness detection on a live sample stream: a sliding window of per-axis standard
// deviation decides "still" or "moving"; a still run that lasts the hold time becomes a
// captured pose (an Observation). Defaults and their justification: docs/capture.md.
#pragma once

#include <cstdint>
#include <functional>
#include <string_view>
#include <vector>

#include "core/capture/sample.hpp"
#include "core/model/model.hpp"
#include "core/model/observation.hpp"

namespace icocal {

/// When the stream counts as still.
struct StillnessOptions {
  /// Length of the sliding window whose per-axis standard deviation detects motion (s).
  double window_s = 0.5;
  /// Per-axis standard deviation under which the window (and the run) is still (g).
  double max_sd_g = 0.013;
  /// How long a still run must last to be captured (s).
  double hold_s = 2.0;
  /// A step between timestamps longer than this is a gap that breaks the run (s). Shorter
  /// gaps (a flagged lost report or two) are counted but keep the run.
  double max_gap_s = 0.2;
  /// When a run ends because motion started, the samples of this last stretch are dropped
  /// from it: the window notices motion only after it began (s).
  double onset_trim_s = 0.25;
};

/// The default stillness threshold for a sensor of this white noise (g rms per axis at its
/// rate; 0 or NaN: unknown) read over windows of window_s at rate_hz. The default 13 mg was
/// set for the ADXL345's 4 mg at 100 Hz: it allows √(13² − 4²) = 12.4 mg of motion on top of
/// the noise. A noisier sensor keeps that allowance, added in quadrature to its own noise,
/// and at least 5 standard errors of the window's SD estimate (σ·5/√(2n), n samples) above
/// its noise, so that noise alone never reads as motion: √(0.0124² + σ²) and σ(1 + 5/√(2n)),
/// whichever is larger, and never below 13 mg. An ADXL345 at 3200 Hz (22.6 mg): 26 mg.
double stillThresholdForNoise(double noise_g, double rate_hz, double window_s = 0.5);

/// Default stillness options for a sensor: StillnessOptions{} with max_sd_g from
/// stillThresholdForNoise().
StillnessOptions stillnessFor(double noise_g, double rate_hz);

/// Sums of one axis of a still run, about the run's mean, for the variance of that mean:
/// cₖ = Σᵢ (xᵢ − x̄)(xᵢ₋ₖ − x̄) over the n samples, for lags k = 0, 1, 2.
struct RunAutocovariance {
  double c0 = 0.0, c1 = 0.0, c2 = 0.0;
  double n = 0.0;
};

/// Variance of a run's mean from its autocovariances (docs/core.md, "Noise of a pose mean"):
/// AR(1) noise plus white noise (quantisation, the sensor's own white floor), i.e. an
/// ARMA(1,1) whose autocovariance decays as φᵏ from lag 1, φ = c₂/c₁. Each cₖ/n is low by the
/// variance of the mean itself (the mean is estimated from the same samples); that bias is
/// removed by solving for the variance self-consistently. The lag-2 ratio is used only once
/// the lag-1 autocorrelation stands 2–4 of its white-noise SDs (1/√n) above 0; below that, AR(1)
/// from lag 1. Never below the white-noise value c₀/(n(n−1)).
double runMeanVariance(const RunAutocovariance& a);

/// What the detector sees now.
enum class StillState {
  kNoData,     ///< nothing yet (or not enough for one window)
  kMoving,     ///< the window's standard deviation is over the threshold on some axis
  kSaturated,  ///< a saturated or out-of-range sample within the last window
  kGap,        ///< a gap, a lost report, a NaN/Inf sample or time going backwards
  kHolding,    ///< still, but not yet for the hold time
  kStill,      ///< still for at least the hold time: capturable
};

/// Words for a state, for the GUI: "moving", "saturated", "gap in data", "holding", …
std::string_view toString(StillState s);

/// Samples that were not used, by cause. Counted, never fatal.
struct RejectedSamples {
  std::uint64_t non_finite = 0;      ///< NaN or Inf in t or an axis (dropped)
  std::uint64_t time_backwards = 0;  ///< timestamp earlier than the previous one (dropped)
  std::uint64_t saturated = 0;       ///< saturated flag or |v| at the range (reset the run)
  std::uint64_t gaps = 0;            ///< sequence-gap flags and timestamp jumps (counted)

  /// Samples dropped or that broke a run for a data fault (all four counters).
  std::uint64_t total() const { return non_finite + time_backwards + saturated + gaps; }
};

/// The detector's state after the last sample, for the GUI's gauge.
struct StillnessStatus {
  StillState state = StillState::kNoData;
  double progress = 0.0;              ///< 0–1 toward a capturable run (run length / hold time)
  double run_s = 0.0;                 ///< length of the current still run (s)
  Vec3 window_mean_g = Vec3::Zero();  ///< mean of the sliding window: the live reading (g)
  Vec3 window_sd_g = Vec3::Zero();    ///< per-axis standard deviation of the window (g)
  Vec3 last_g = Vec3::Zero();         ///< the last accepted sample (g)
  bool has_reading = false;           ///< last_g / window_mean_g are meaningful
  double t = 0.0;                     ///< timestamp of the last accepted sample (s)
};

/// What one sample did.
enum class StillEvent {
  kNone,
  kHoldReached,  ///< the current run just reached the hold time (a capture opportunity)
  kRunEnded,     ///< a run of at least the hold time just ended: see lastRun()
};

/// Sliding-window stillness detector. Feed samples in time order; O(1) per sample.
class StillnessDetector {
 public:
  /// `units` converts samples to g (zero, sensitivity) and gives the range for saturation.
  explicit StillnessDetector(const StillnessOptions& options = {}, const InputUnits& units = {});

  /// Feeds one raw sample. NaN/Inf samples and timestamps going backwards are dropped and
  /// counted; saturated samples and gaps longer than max_gap_s end the current run (counted).
  StillEvent push(const Sample& sample);

  /// Ends the stream: a run of at least the hold time still open becomes lastRun().
  /// Returns true when it did.
  bool finish();

  /// The current run as an observation (mean, covariance of the mean, n, span, temperature;
  /// target kFreePose). Meaningful when status().state is kHolding or kStill.
  Observation currentRun() const;
  /// The run that ended at the last kRunEnded event (or finish()).
  const Observation& lastRun() const { return last_run_; }

  /// The state after the last sample.
  const StillnessStatus& status() const { return status_; }
  /// Rejected samples so far.
  const RejectedSamples& rejected() const { return rejected_; }
  /// Samples accepted (finite, in time order) so far.
  std::uint64_t accepted() const { return accepted_; }

  /// Whether the current run has already been used for a capture (set by markCaptured()).
  bool runCaptured() const { return run_captured_; }
  /// Marks the current run as used so the same hold is not captured twice.
  void markCaptured() { run_captured_ = true; }
  /// The capture taken from the current run was removed (undo, retake, clear): the same hold
  /// may be captured again.
  void releaseCapture() { run_captured_ = false; }

  /// Forgets the window and the run (not the counters).
  void reset();

  const StillnessOptions& options() const { return options_; }
  const InputUnits& units() const { return units_; }

 private:
  struct Entry {
    double t;
    Vec3 v;             // g, minus the window's reference
    float temperature;  // °C or NaN
  };
  bool disturb(StillState why, double t);
  bool endRun(double t_break, bool trim);
  void addToRun(double t, const Vec3& v, float temperature);
  /// Removes the run's last sample v; `new_last` and `new_before_last` are the samples that
  /// become the last two.
  void removeFromRun(const Vec3& v, float temperature, const Vec3& new_last,
                     const Vec3& new_before_last);
  void windowPush(double t, const Vec3& v, float temperature);
  void windowPopOlderThan(double t_min);
  Observation runObservation() const;

  StillnessOptions options_;
  InputUnits units_;
  double inverse_sensitivity_ = 1.0;
  StillnessStatus status_;
  RejectedSamples rejected_;
  std::uint64_t accepted_ = 0;
  bool have_previous_ = false;
  double previous_t_ = 0.0;
  double disturbed_until_ = -INFINITY;  // the fault reason shows until this time
  StillState fault_ = StillState::kNoData;

  // Sliding window: ring buffer of samples and running sums relative to window_ref_.
  std::vector<Entry> ring_;
  std::size_t head_ = 0, size_ = 0;
  Vec3 window_ref_ = Vec3::Zero();
  Vec3 window_sum_ = Vec3::Zero();
  Vec3 window_sum2_ = Vec3::Zero();
  double window_first_t_ = 0.0;  // first sample since the window was (re)started
  bool window_started_ = false;

  // Current still run: sums relative to run_ref_ (full 3×3 for the covariance).
  bool in_run_ = false;
  bool hold_reported_ = false;
  bool run_captured_ = false;
  std::size_t run_n_ = 0;
  Vec3 run_ref_ = Vec3::Zero();
  Vec3 run_sum_ = Vec3::Zero();
  Mat3 run_sum2_ = Mat3::Zero();
  // For the lag-1 and lag-2 autocovariances of each axis: Σ d_t ∘ d_{t−k}, the first two and
  // the last three d (the third last for removing the last sample).
  Vec3 run_lag1_ = Vec3::Zero();
  Vec3 run_lag2_ = Vec3::Zero();
  Vec3 run_first_ = Vec3::Zero();
  Vec3 run_second_ = Vec3::Zero();
  Vec3 run_last_ = Vec3::Zero();
  Vec3 run_before_last_ = Vec3::Zero();
  Vec3 run_third_last_ = Vec3::Zero();
  double run_t_start_ = 0.0, run_t_end_ = 0.0;
  double run_temp_sum_ = 0.0;
  std::size_t run_temp_n_ = 0;
  Observation last_run_;
};

/// The still windows of a whole stream, each a free pose (target kFreePose).
struct StillWindows {
  std::vector<Observation> windows;  ///< in time order
  RejectedSamples rejected;
  std::uint64_t accepted = 0;  ///< samples accepted by the detector
  double t_first = NAN;        ///< first and last accepted timestamps (s)
  double t_last = NAN;
};

/// Runs a detector over every sample `next` yields (until it returns false) and collects
/// every run of at least the hold time: `icocal calibrate`'s free poses over a recording.
StillWindows findStillWindows(const std::function<bool(Sample&)>& next,
                              const StillnessOptions& options, const InputUnits& units);

}  // namespace icocal
