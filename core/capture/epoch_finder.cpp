#include "core/capture/epoch_finder.hpp"

#include <algorithm>
#include <cmath>

namespace icocal {

EpochFinder::EpochFinder(EpochOptions options) : options_(options) {
  clip_g_ = std::isfinite(options_.range_g) ? options_.clip_fraction * options_.range_g : INFINITY;
  rate_hz_ = options_.rate_hz > 0 ? options_.rate_hz : 0.0;
}

void EpochFinder::startEpoch(double t0, const Sample& first) {
  epoch_start_ = t0;
  epoch_end_ = t0 + options_.epoch_s;
  open_ = true;
  clipped_ = false;
  n_ = 0;
  t_n_ = 0;
  t_sum_ = 0.0;
  for (int k = 0; k < 3; ++k) {
    sum_[k] = 0.0;
    sq_[k] = 0.0;
    pivot_[k] = first.axes[static_cast<std::size_t>(k)];
  }
  ep_t_first_ = first.t;
}

void EpochFinder::addSlow(const Sample& s) {
  if (!s.finite()) {
    ++counts_.non_finite;
    return;
  }
  if (std::isnan(origin_)) {
    origin_ = s.t;
    counts_.t_first = s.t;
  }
  const bool gap = s.afterGap();
  // A gap inside the open epoch taints it, and its slot stays one epoch: closing it here and
  // reopening the same slot counted one 10 s slot as incomplete twice.
  const bool inside = open_ && s.t < epoch_end_ && !(s.t < epoch_start_);
  if (gap && inside) tainted_ = true;
  if (open_ && !inside) closeEpoch();
  if (!open_) {
    const double k = std::floor((s.t - origin_) / options_.epoch_s);
    startEpoch(origin_ + k * options_.epoch_s, s);
    epoch_index_ = static_cast<std::int64_t>(k);
    tainted_ = false;
  }
  if (gap && n_ == 0 && s.t > epoch_start_ + 1e-9 && rate_hz_ > 0 &&
      s.t - epoch_start_ > 1.5 / rate_hz_)
    tainted_ = true;  // the gap ate the start of this epoch
  // Now inside the open epoch: the hot path's work.
  const double x = s.axes[0], y = s.axes[1], z = s.axes[2];
  sum_[0] += x, sum_[1] += y, sum_[2] += z;
  const double dx = x - pivot_[0], dy = y - pivot_[1], dz = z - pivot_[2];
  sq_[0] += dx * dx, sq_[1] += dy * dy, sq_[2] += dz * dz;
  if (!(std::abs(x) < clip_g_ && std::abs(y) < clip_g_ && std::abs(z) < clip_g_) || s.saturated())
    clipped_ = true;
  if (!std::isnan(s.temperature)) t_sum_ += s.temperature, ++t_n_;
  ++n_;
  ++counts_.samples;
  counts_.t_last = s.t;
}

void EpochFinder::closeEpoch() {
  if (!open_) return;
  open_ = false;
  const std::uint64_t n = n_;
  const double span = counts_.t_last - ep_t_first_;
  const double start = epoch_start_;
  epoch_start_ = INFINITY;
  epoch_end_ = -INFINITY;
  // Rate from the first epoch with enough samples to measure it.
  if (!(rate_hz_ > 0) && n >= 10 && span > 0 && !tainted_)
    rate_hz_ = static_cast<double>(n - 1) / span;
  const double expected = rate_hz_ > 0 ? rate_hz_ * options_.epoch_s : 0.0;
  if (tainted_ || n < 2 ||
      (expected > 0 && static_cast<double>(n) < options_.min_coverage * expected)) {
    ++counts_.incomplete;
    flushRun();
    return;
  }
  ++counts_.epochs;
  const double nn = static_cast<double>(n);
  StillEpoch e;
  bool moving = false, idle = true, out_of_range = false;
  for (int k = 0; k < 3; ++k) {
    const double mean = sum_[k] / nn;
    const double d = mean - pivot_[k];
    const double var = std::max(0.0, (sq_[k] / nn - d * d) * nn / (nn - 1.0));
    const double sd = std::sqrt(var);
    e.mean(k) = mean;
    e.sd(k) = sd;
    if (!(sd < options_.max_sd_g)) moving = true;
    if (!(sd < options_.min_sd_g)) idle = false;
    if (!(std::abs(mean) < options_.max_abs_mean_g)) out_of_range = true;
  }
  e.samples = static_cast<std::uint32_t>(std::min<std::uint64_t>(n, UINT32_MAX));
  e.temperature = t_n_ ? t_sum_ / static_cast<double>(t_n_) : NAN;
  e.t_start = start;
  if (clipped_ || out_of_range) {
    ++counts_.clipped;
    flushRun();
    return;
  }
  if (moving) {
    ++counts_.moving;
    flushRun();
    return;
  }
  if (idle) {
    ++counts_.idle;
    flushRun();
    return;
  }
  // A still epoch: consecutive with the previous still one (same run, same cluster)?
  const bool consecutive = have_last_still_ && epoch_index_ == last_still_index_ + 1;
  if (!consecutive) ++run_id_;
  e.run = run_id_;
  last_still_index_ = epoch_index_;
  have_last_still_ = true;
  if (!run_.empty() && consecutive &&
      (e.mean - run_.back().mean).cwiseAbs().maxCoeff() <= options_.identical_mean_g) {
    run_.push_back(e);
    return;
  }
  flushRun();
  run_.push_back(e);
}

void EpochFinder::flushRun() {
  if (run_.size() >= 2) {
    counts_.non_wear += run_.size();
  } else {
    for (const StillEpoch& e : run_) {
      still_.push_back(e);
      coverage_.add(e.mean);
      ++counts_.still;
    }
  }
  run_.clear();
}

void EpochFinder::finish() {
  closeEpoch();
  flushRun();
}

}  // namespace icocal
