// Sliding-window stillness detector (see stillness.hpp and docs/capture.md).
#include "core/capture/stillness.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "core/capture/saturation.hpp"

namespace icocal {

double stillThresholdForNoise(double noise_g, double rate_hz, double window_s) {
  const StillnessOptions defaults;
  constexpr double kReferenceNoise = 0.004;  // g: the ADXL345 at 100 Hz, for which 13 mg was set
  const double floor = defaults.max_sd_g;
  if (!(noise_g > kReferenceNoise) || !std::isfinite(noise_g)) return floor;
  const double allowance2 = floor * floor - kReferenceNoise * kReferenceNoise;
  const double quadrature = std::sqrt(allowance2 + noise_g * noise_g);
  const double n = std::max(2.0, window_s * (rate_hz > 0.0 ? rate_hz : 100.0));
  const double scatter = noise_g * (1.0 + 5.0 / std::sqrt(2.0 * n));
  return std::max({floor, quadrature, scatter});
}

StillnessOptions stillnessFor(double noise_g, double rate_hz) {
  StillnessOptions o;
  o.max_sd_g = stillThresholdForNoise(noise_g, rate_hz, o.window_s);
  return o;
}

namespace {
constexpr double kTimeSlack = 1e-9;  // s: timestamps on a 100 Hz grid are not exact sums
}

std::string_view toString(StillState s) {
  switch (s) {
    case StillState::kNoData:
      return "no data";
    case StillState::kMoving:
      return "moving";
    case StillState::kSaturated:
      return "saturated";
    case StillState::kGap:
      return "gap in data";
    case StillState::kHolding:
      return "holding";
    case StillState::kStill:
      return "still";
  }
  return "?";
}

StillnessDetector::StillnessDetector(const StillnessOptions& options, const InputUnits& units)
    : options_(options), units_(units) {
  assert(options_.window_s > 0.0 && options_.hold_s > 0.0 && options_.max_sd_g > 0.0);
  assert(units_.sensitivity != 0.0);
  options_.onset_trim_s = std::clamp(options_.onset_trim_s, 0.0, options_.window_s);
  inverse_sensitivity_ = 1.0 / units_.sensitivity;
  ring_.resize(256);
}

void StillnessDetector::reset() {
  size_ = 0;
  head_ = 0;
  window_started_ = false;
  in_run_ = false;
  hold_reported_ = false;
  run_captured_ = false;
  run_n_ = 0;
  status_.state = StillState::kNoData;
  status_.progress = 0.0;
  status_.run_s = 0.0;
}

void StillnessDetector::windowPush(double t, const Vec3& v, float temperature) {
  if (!window_started_) {
    window_started_ = true;
    window_first_t_ = t;
    window_ref_ = v;
    window_sum_.setZero();
    window_sum2_.setZero();
    head_ = 0;
    size_ = 0;
  }
  if (size_ == ring_.size()) {  // grow, keeping the order oldest → newest
    std::vector<Entry> bigger(ring_.size() * 2);
    for (std::size_t k = 0; k < size_; ++k) bigger[k] = ring_[(head_ + k) & (ring_.size() - 1)];
    ring_.swap(bigger);
    head_ = 0;
  }
  const Vec3 d = v - window_ref_;
  ring_[(head_ + size_) & (ring_.size() - 1)] = Entry{t, d, temperature};
  ++size_;
  window_sum_ += d;
  window_sum2_ += d.cwiseProduct(d);
}

void StillnessDetector::windowPopOlderThan(double t_min) {
  const std::size_t mask = ring_.size() - 1;
  while (size_ > 1 && ring_[head_].t <= t_min + kTimeSlack) {
    const Vec3& d = ring_[head_].v;
    window_sum_ -= d;
    window_sum2_ -= d.cwiseProduct(d);
    head_ = (head_ + 1) & mask;
    --size_;
  }
}

void StillnessDetector::addToRun(double t, const Vec3& v, float temperature) {
  if (run_n_ == 0) {
    run_ref_ = v;
    run_sum_.setZero();
    run_sum2_.setZero();
    run_lag1_.setZero();
    run_lag2_.setZero();
    run_first_.setZero();
    run_second_.setZero();
    run_last_.setZero();
    run_before_last_.setZero();
    run_third_last_.setZero();
    run_t_start_ = t;
    run_temp_sum_ = 0.0;
    run_temp_n_ = 0;
  }
  const Vec3 d = v - run_ref_;
  run_sum_ += d;
  run_sum2_.noalias() += d * d.transpose();
  if (run_n_ >= 1) run_lag1_ += d.cwiseProduct(run_last_);
  if (run_n_ >= 2) run_lag2_ += d.cwiseProduct(run_before_last_);
  if (run_n_ == 0) run_first_ = d;
  if (run_n_ == 1) run_second_ = d;
  run_third_last_ = run_before_last_;
  run_before_last_ = run_last_;
  run_last_ = d;
  ++run_n_;
  run_t_end_ = t;
  if (!std::isnan(temperature)) {
    run_temp_sum_ += temperature;
    ++run_temp_n_;
  }
}

void StillnessDetector::removeFromRun(const Vec3& v, float temperature, const Vec3& new_last,
                                      const Vec3& new_before_last) {
  const Vec3 d = v - run_ref_;
  const Vec3 last = new_last - run_ref_;
  const Vec3 before_last = new_before_last - run_ref_;
  run_sum_ -= d;
  run_sum2_.noalias() -= d * d.transpose();
  if (run_n_ >= 2) run_lag1_ -= d.cwiseProduct(last);
  if (run_n_ >= 3) run_lag2_ -= d.cwiseProduct(before_last);
  run_last_ = last;
  run_before_last_ = before_last;
  --run_n_;
  if (!std::isnan(temperature)) {
    run_temp_sum_ -= temperature;
    --run_temp_n_;
  }
}

double runMeanVariance(const RunAutocovariance& a) {
  const double n = a.n;
  if (!(n >= 2.0) || !(a.c0 > 0.0)) return 0.0;
  const double white = a.c0 / (n * (n - 1.0));
  if (n < 8.0) return white;
  // Σₖ₌₁ⁿ⁻¹ (1 − k/n) φᵏ⁻¹: the weights of the lags in n·Var(mean) when γₖ = γ₁ φᵏ⁻¹.
  const auto lagWeights = [n](double phi) {
    return 1.0 / (1.0 - phi) - (1.0 - std::pow(phi, n)) / (n * (1.0 - phi) * (1.0 - phi));
  };
  const double g0 = a.c0 / n, g1 = a.c1 / n, g2 = a.c2 / n;
  const double white_sd = 1.0 / std::sqrt(n);  // of the lag-1 autocorrelation of white noise
  double v = white;
  for (int iteration = 0; iteration < 50; ++iteration) {
    // E[cₖ/n] ≈ γₖ − Var(mean): add the current estimate back.
    const double G0 = g0 + v, G1 = std::max(g1 + v, 0.0), G2 = g2 + v;
    const double r1 = std::clamp(G1 / G0, 0.0, 0.99);
    // AR(1) plus white noise: φ ≥ r₁ (the white part lowers lag 1 only), at most 0.99.
    const double ratio = G1 > 0.0 ? std::clamp(G2 / G1, r1, 0.99) : r1;
    const double trust = std::clamp((r1 / white_sd - 2.0) / 2.0, 0.0, 1.0);
    const double phi = r1 + trust * (ratio - r1);
    const double n_var = phi > 0.0 ? G0 + 2.0 * G1 * lagWeights(phi) : G0;
    const double next = std::max(n_var, G0) / n;
    const bool converged = std::abs(next - v) <= 1e-9 * next;
    v = next;
    if (converged) break;
  }
  return std::max(v, white);
}

Observation StillnessDetector::runObservation() const {
  Observation o;
  o.samples = run_n_;
  o.target = kFreePose;
  if (run_n_ == 0) return o;
  const double n = static_cast<double>(run_n_);
  o.mean = run_ref_ + run_sum_ / n;
  if (run_n_ >= 2) {
    // Sample covariance from shifted sums. The samples of a hold are correlated (tremor, the
    // sensor's own low-pass filter, 1/f noise), so the covariance of the mean is not that over
    // n: each axis's row and column are scaled to the variance of its mean from the axis's
    // autocovariances (runMeanVariance, docs/core.md).
    const Mat3 sample_cov = (run_sum2_ - run_sum_ * run_sum_.transpose() / n) / (n - 1.0);
    const Vec3 m = run_sum_ / n;
    Vec3 factor = Vec3::Ones();
    for (int a = 0; a < 3; ++a) {
      RunAutocovariance ac;
      ac.n = n;
      ac.c0 = sample_cov(a, a) * (n - 1.0);
      if (!(ac.c0 > 0.0)) continue;
      // cₖ = Σ dᵢdᵢ₋ₖ − m (Σᵢ₌ₖ dᵢ + Σᵢ₌₀ⁿ⁻¹⁻ᵏ dᵢ) + (n − k) m².
      ac.c1 = run_lag1_(a) - m(a) * (2.0 * run_sum_(a) - run_first_(a) - run_last_(a)) +
              (n - 1.0) * m(a) * m(a);
      if (run_n_ >= 3)
        ac.c2 = run_lag2_(a) -
                m(a) * (2.0 * run_sum_(a) - run_first_(a) - run_second_(a) - run_last_(a) -
                        run_before_last_(a)) +
                (n - 2.0) * m(a) * m(a);
      factor(a) = runMeanVariance(ac) * n / sample_cov(a, a);
    }
    const Vec3 root = factor.cwiseSqrt();
    o.covariance = (root.asDiagonal() * sample_cov * root.asDiagonal()) / n;
  }
  o.t_start = run_t_start_;
  o.t_end = run_t_end_;
  o.temperature = run_temp_n_ > 0 ? run_temp_sum_ / static_cast<double>(run_temp_n_) : NAN;
  return o;
}

Observation StillnessDetector::currentRun() const {
  if (!in_run_) {
    Observation empty;
    empty.samples = 0;
    return empty;
  }
  return runObservation();
}

bool StillnessDetector::endRun(double t_break, bool trim) {
  if (!in_run_) return false;
  if (trim && options_.onset_trim_s > 0.0) {
    // The window noticed motion only after it began: drop the run's last stretch. Those
    // samples are still in the ring (the trim is never longer than the window).
    const double cutoff = t_break - options_.onset_trim_s;
    const std::size_t mask = ring_.size() - 1;
    std::size_t k = size_;
    double new_end = run_t_start_;
    bool found_end = false;
    while (k > 0) {
      const Entry& e = ring_[(head_ + k - 1) & mask];
      --k;
      if (e.t > run_t_end_ + kTimeSlack) continue;  // not part of the run (the breaking one)
      if (e.t < run_t_start_ - kTimeSlack) break;
      if (e.t > cutoff && run_n_ > 0) {
        const Vec3 before = k > 0 ? ring_[(head_ + k - 1) & mask].v : e.v;
        const Vec3 before2 = k > 1 ? ring_[(head_ + k - 2) & mask].v : before;
        removeFromRun(e.v + window_ref_, e.temperature, before + window_ref_,
                      before2 + window_ref_);
      } else {
        new_end = e.t;
        found_end = true;
        break;
      }
    }
    if (!found_end) run_n_ = 0;
    run_t_end_ = new_end;
  }
  in_run_ = false;
  const bool long_enough = run_n_ > 0 && run_t_end_ - run_t_start_ >= options_.hold_s - kTimeSlack;
  if (long_enough) {
    last_run_ = runObservation();
  }
  run_n_ = 0;
  hold_reported_ = false;
  run_captured_ = false;
  return long_enough;
}

bool StillnessDetector::disturb(StillState why, double t) {
  const bool ended = endRun(t, true);
  window_started_ = false;
  size_ = 0;
  head_ = 0;
  fault_ = why;
  disturbed_until_ = t + options_.window_s;
  status_.state = why;
  status_.progress = 0.0;
  status_.run_s = 0.0;
  return ended;
}

StillEvent StillnessDetector::push(const Sample& sample) {
  if (!sample.finite()) {
    ++rejected_.non_finite;
    const double t = have_previous_ ? previous_t_ : 0.0;
    return disturb(StillState::kGap, t) ? StillEvent::kRunEnded : StillEvent::kNone;
  }
  const double t = sample.t;
  if (have_previous_ && t < previous_t_) {
    // Dropped, and its clock taken as the new time base so a device whose clock restarted
    // is not rejected forever.
    ++rejected_.time_backwards;
    const bool ended = disturb(StillState::kGap, previous_t_);
    previous_t_ = t;
    disturbed_until_ = t + options_.window_s;
    return ended ? StillEvent::kRunEnded : StillEvent::kNone;
  }
  bool ended = false;
  // A gap is counted; it breaks the run only when longer than max_gap_s (a report or two
  // lost in a still hold leave the still samples on both sides valid).
  const bool long_gap = have_previous_ && t - previous_t_ > options_.max_gap_s;
  if (sample.afterGap() || long_gap) {
    ++rejected_.gaps;
    if (long_gap) ended = disturb(StillState::kGap, t);
  }
  have_previous_ = true;
  previous_t_ = t;

  const Vec3 v =
      (Vec3(sample.axes[0], sample.axes[1], sample.axes[2]) - units_.zero) * inverse_sensitivity_;
  if (sample.saturated() || readingSaturated(sample, units_)) {
    ++rejected_.saturated;
    ended = disturb(StillState::kSaturated, t) || ended;
    status_.last_g = v;
    status_.has_reading = true;
    status_.t = t;
    return ended ? StillEvent::kRunEnded : StillEvent::kNone;
  }
  ++accepted_;

  windowPush(t, v, sample.temperature);
  windowPopOlderThan(t - options_.window_s);
  const double n = static_cast<double>(size_);
  const Vec3 mean_offset = window_sum_ / n;
  const Vec3 var = size_ >= 2
                       ? ((window_sum2_ - window_sum_.cwiseProduct(mean_offset)) / (n - 1.0)).eval()
                       : Vec3::Zero().eval();
  const double max_var = options_.max_sd_g * options_.max_sd_g;
  const bool full = t - window_first_t_ >= options_.window_s - kTimeSlack;
  const bool quiet = full && var.maxCoeff() < max_var;

  StillEvent event = ended ? StillEvent::kRunEnded : StillEvent::kNone;
  if (quiet) {
    if (!in_run_) {
      in_run_ = true;
      hold_reported_ = false;
      run_captured_ = false;
      run_n_ = 0;
    }
    addToRun(t, v, sample.temperature);
    // A slow drift keeps each window quiet but not the run: end it and start over here.
    if (run_n_ >= 2) {
      const double rn = static_cast<double>(run_n_);
      const Vec3 run_var =
          (run_sum2_.diagonal() - run_sum_.cwiseProduct(run_sum_) / rn) / (rn - 1.0);
      if (run_var.maxCoeff() >= max_var) {
        removeFromRun(v, sample.temperature, run_ref_ + run_before_last_,
                      run_ref_ + run_third_last_);
        if (endRun(t, false)) event = StillEvent::kRunEnded;
        in_run_ = true;
        addToRun(t, v, sample.temperature);
      }
    }
  } else if (in_run_) {
    if (endRun(t, true)) event = StillEvent::kRunEnded;
  }

  status_.t = t;
  status_.last_g = v;
  status_.has_reading = true;
  status_.window_mean_g = window_ref_ + mean_offset;
  status_.window_sd_g = var.cwiseMax(0.0).cwiseSqrt();
  status_.run_s = in_run_ ? run_t_end_ - run_t_start_ : 0.0;
  if (t < disturbed_until_ - kTimeSlack && !quiet) {
    status_.state = fault_;
    status_.progress = 0.0;
  } else if (!full) {
    status_.state = StillState::kNoData;
    status_.progress = 0.0;
  } else if (!quiet) {
    status_.state = StillState::kMoving;
    status_.progress = 0.0;
  } else {
    const bool held = status_.run_s >= options_.hold_s - kTimeSlack;
    status_.state = held ? StillState::kStill : StillState::kHolding;
    status_.progress = std::min(1.0, status_.run_s / options_.hold_s);
    if (held && !hold_reported_) {
      hold_reported_ = true;
      if (event == StillEvent::kNone) event = StillEvent::kHoldReached;
    }
  }
  return event;
}

bool StillnessDetector::finish() {
  if (!in_run_) return false;
  return endRun(status_.t, false);
}

StillWindows findStillWindows(const std::function<bool(Sample&)>& next,
                              const StillnessOptions& options, const InputUnits& units) {
  StillnessDetector detector(options, units);
  StillWindows result;
  Sample s;
  bool first = true;
  while (next(s)) {
    if (detector.push(s) == StillEvent::kRunEnded) result.windows.push_back(detector.lastRun());
    if (first && detector.status().has_reading) {
      result.t_first = detector.status().t;
      first = false;
    }
  }
  if (detector.finish()) result.windows.push_back(detector.lastRun());
  result.rejected = detector.rejected();
  result.accepted = detector.accepted();
  if (!first) result.t_last = detector.status().t;
  return result;
}

}  // namespace icocal
