// The streaming still-epoch finder of free-living autocalibration (docs/autocal.md): cuts a
// recording into fixed epochs (10 s), keeps those where the device lay still, and counts the
// others by why they were left out. Constant memory in the samples: only the still epochs are
// kept (about 100 bytes each, at most one per epoch).
#pragma once

#include <cstdint>
#include <vector>

#include "core/capture/sample.hpp"
#include "core/model/autocal_fit.hpp"

namespace icocal {

/// Thresholds; the defaults and the peers' values are compared in docs/autocal.md.
struct EpochOptions {
  double epoch_s = 10.0;      ///< GGIR and actipy: 10 s
  double max_sd_g = 0.013;    ///< every axis SD below this (GGIR 13 mg; actipy 15 mg)
  double max_abs_mean_g = 2;  ///< every axis |mean| below this (GGIR, actipy)
  /// Every axis SD below this is an idle-sleep epoch (the device repeats one sample), not a
  /// still one (actipy #65, GGIR #523): 0.1 mg is far below any real sensor's noise.
  double min_sd_g = 1e-4;
  /// Consecutive still epochs whose means agree within this on every axis are non-wear (the
  /// device repeats its reading: a stuck or sleeping sensor), all of the run left out (GGIR).
  double identical_mean_g = 1e-6;
  /// A sample with |axis| ≥ this fraction of the range, or flagged saturated, clips its epoch.
  double clip_fraction = 0.98;
  double range_g = INFINITY;  ///< full scale of the device (±g), INFINITY when unknown
  /// An epoch needs at least this fraction of the samples its length and the rate predict
  /// (the rate is measured from the first epochs when not given).
  double min_coverage = 0.9;
  double rate_hz = 0.0;  ///< 0: measured
};

/// Why epochs were left out, and how much was read.
struct EpochCounts {
  std::uint64_t epochs = 0;      ///< complete epochs seen
  std::uint64_t still = 0;       ///< kept
  std::uint64_t moving = 0;      ///< an axis SD ≥ max_sd_g
  std::uint64_t idle = 0;        ///< every axis SD < min_sd_g (idle sleep)
  std::uint64_t non_wear = 0;    ///< in a run of identical means
  std::uint64_t clipped = 0;     ///< a clipped sample, or |mean| ≥ max_abs_mean_g
  std::uint64_t incomplete = 0;  ///< too few samples (a gap or the end of the file)
  std::uint64_t samples = 0;     ///< samples fed
  std::uint64_t non_finite = 0;  ///< samples with NaN/Inf axes or time, skipped
  double t_first = NAN, t_last = NAN;
  /// Hours of recording scanned (GGIR's nhoursused): epochs seen × epoch length.
  double hours(double epoch_s) const { return static_cast<double>(epochs) * epoch_s / 3600.0; }
};

/// Feed samples in time order (in g), then finish(); still epochs accumulate in epochs().
class EpochFinder {
 public:
  explicit EpochFinder(EpochOptions options = {});

  /// Adds one sample, its axes in g. A sample after a gap (kSampleSequenceGap or a time jump
  /// of more than one epoch) makes the epoch it falls in incomplete (counted once: every
  /// 10 s slot is one of epochs or incomplete).
  void add(const Sample& s) {
    if (!(s.t >= epoch_end_) && !(s.t < epoch_start_) && s.finite() && !s.afterGap()) {
      // The hot path: a sample inside the current epoch.
      const double x = s.axes[0], y = s.axes[1], z = s.axes[2];
      sum_[0] += x, sum_[1] += y, sum_[2] += z;
      const double dx = x - pivot_[0], dy = y - pivot_[1], dz = z - pivot_[2];
      sq_[0] += dx * dx, sq_[1] += dy * dy, sq_[2] += dz * dz;
      if (!(std::abs(x) < clip_g_ && std::abs(y) < clip_g_ && std::abs(z) < clip_g_) ||
          s.saturated())
        clipped_ = true;
      if (!std::isnan(s.temperature)) t_sum_ += s.temperature, ++t_n_;
      ++n_;
      ++counts_.samples;
      counts_.t_last = s.t;
      return;
    }
    addSlow(s);
  }
  /// Closes the last epoch (it counts as incomplete if short).
  void finish();

  const std::vector<StillEpoch>& epochs() const { return still_; }
  std::vector<StillEpoch> takeEpochs() { return std::move(still_); }
  const EpochCounts& counts() const { return counts_; }
  /// Extreme still means per axis (the sphere criterion).
  const SphereCoverage& coverage() const { return coverage_; }
  const EpochOptions& options() const { return options_; }
  /// The rate used to judge coverage (given or measured), 0 until known.
  double rateHz() const { return rate_hz_; }

 private:
  void addSlow(const Sample& s);
  void startEpoch(double t0, const Sample& first);
  void closeEpoch();
  void flushRun();

  EpochOptions options_;
  EpochCounts counts_;
  std::vector<StillEpoch> still_;
  SphereCoverage coverage_;
  double clip_g_ = INFINITY;
  double rate_hz_ = 0.0;
  double origin_ = NAN;  ///< time of the grid's epoch 0
  double epoch_start_ = INFINITY, epoch_end_ = -INFINITY;
  bool open_ = false;
  bool clipped_ = false;
  double sum_[3] = {0, 0, 0}, sq_[3] = {0, 0, 0}, pivot_[3] = {0, 0, 0};
  double t_sum_ = 0.0;
  std::uint64_t t_n_ = 0, n_ = 0;
  double ep_t_first_ = 0.0;  ///< time of the open epoch's first sample
  bool tainted_ = false;     ///< a gap fell inside the open epoch
  std::int64_t epoch_index_ = 0, last_still_index_ = 0;
  bool have_last_still_ = false;
  // The current group of consecutive still epochs with identical means, not yet committed.
  std::vector<StillEpoch> run_;
  std::uint32_t run_id_ = 0;
};

}  // namespace icocal
