// The gyroscope's still poses and turns (see gyro_turns.hpp).
#include "core/capture/gyro_turns.hpp"

#include <algorithm>
#include <cmath>

namespace icocal {

namespace {
constexpr double kMaxKeptWindowS = 60.0;  // GyroStill::window
}  // namespace

TurnTracker::TurnTracker(const TurnOptions& options) : options_(options) {}

void TurnTracker::push(double t, const Vec3& w_dps, float temperature_c, bool bad) {
  ++track_.samples;
  if (!buffer_.empty() && !(t > buffer_.back().t)) return;  // time backwards: dropped
  if (!std::isfinite(t)) return;
  const bool unknown = !w_dps.allFinite();
  buffer_.push_back(Entry{t, unknown ? Vec3::Zero() : w_dps, temperature_c, bad || unknown});
  if (buffer_.size() > options_.max_buffered_samples) {
    buffer_.clear();
    lost_ = true;
  }
}

GyroStill TurnTracker::stillOf(const Observation& window) const {
  GyroStill s;
  Vec3 sum = Vec3::Zero();
  double temperature_sum = 0.0;
  std::size_t temperatures = 0;
  for (const Entry& e : buffer_) {
    if (e.t < window.t_start || e.t > window.t_end || e.bad) continue;
    sum += e.w;
    ++s.samples;
    if (std::isfinite(e.temperature)) temperature_sum += e.temperature, ++temperatures;
  }
  if (s.samples == 0) return s;
  const double n = double(s.samples);
  s.mean = sum / n;
  // The variance of each axis's mean from its autocovariances at lags 0-2 (correlated noise
  // averages away more slowly), as the accelerometer's still windows.
  RunAutocovariance ac[3];
  Vec3 last = Vec3::Zero(), before_last = Vec3::Zero();
  std::size_t k = 0;
  for (const Entry& e : buffer_) {
    if (e.t < window.t_start || e.t > window.t_end || e.bad) continue;
    const Vec3 d = e.w - s.mean;
    for (int a = 0; a < 3; ++a) {
      ac[a].c0 += d[a] * d[a];
      if (k >= 1) ac[a].c1 += d[a] * last[a];
      if (k >= 2) ac[a].c2 += d[a] * before_last[a];
    }
    before_last = last;
    last = d;
    ++k;
  }
  double noise2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    ac[a].n = n;
    s.covariance(a, a) = s.samples >= 3 && ac[a].c0 > 0 ? runMeanVariance(ac[a]) : 0.0;
    noise2 += s.samples >= 2 ? ac[a].c0 / (n - 1.0) : 0.0;
  }
  s.noise_dps = s.samples >= 2 ? std::sqrt(noise2 / 3.0) : NAN;
  s.temperature = temperatures ? temperature_sum / double(temperatures) : window.temperature;
  if (window.t_end - window.t_start <= kMaxKeptWindowS)
    for (const Entry& e : buffer_)
      if (e.t >= window.t_start && e.t <= window.t_end && !e.bad)
        s.window.push_back(RateSample{e.t, e.w});
  return s;
}

void TurnTracker::windowFound(const Observation& window) {
  const bool have_previous = !track_.stills.empty();
  track_.stills.push_back(stillOf(window));
  if (have_previous && !lost_) {
    GyroTurn turn;
    turn.from = int(track_.stills.size()) - 2;
    turn.to = int(track_.stills.size()) - 1;
    bool broken = false;
    double temperature_sum = 0.0;
    std::size_t temperatures = 0;
    double t_prev = NAN;
    const double to = 0.5 * (window.t_start + window.t_end);
    for (const Entry& e : buffer_) {
      if (e.t < previous_mid_) continue;
      if (e.t > to) break;
      if (e.bad || (std::isfinite(t_prev) && e.t - t_prev > options_.max_gap_s)) broken = true;
      turn.samples.push_back(RateSample{e.t, e.w});
      if (std::isfinite(e.temperature)) temperature_sum += e.temperature, ++temperatures;
      t_prev = e.t;
    }
    if (temperatures) turn.temperature = temperature_sum / double(temperatures);
    if (broken || turn.samples.size() < 2) {
      ++track_.broken_turns;
    } else if (turn.duration() > options_.max_turn_s) {
      ++track_.long_turns;
    } else {
      track_.turns.push_back(std::move(turn));
    }
  } else if (have_previous) {
    ++track_.broken_turns;
  }
  lost_ = false;
  // The next turn starts at the middle of this window: a window's mean direction is that of its
  // middle, not of its edges, where the end of a turn still trails into it.
  previous_mid_ = 0.5 * (window.t_start + window.t_end);
  while (!buffer_.empty() && buffer_.front().t < previous_mid_) buffer_.pop_front();
}

StillWindows findStillWindowsAndTurns(const std::function<bool(Sample&)>& next,
                                      const std::function<const std::array<float, 3>*()>& gyro,
                                      const StillnessOptions& options, const InputUnits& units,
                                      const GyroUnits& gyro_units, GyroTrack& track,
                                      const TurnOptions& turn_options) {
  StillnessDetector detector(options, units);
  TurnTracker turns(turn_options);
  StillWindows result;
  Sample s;
  bool first = true;
  const double saturated_at = 0.999 * gyro_units.range_dps;
  while (next(s)) {
    if (const std::array<float, 3>* g = gyro()) {
      const Vec3 w = gyro_units.toDegS(*g);
      const bool saturated = w.cwiseAbs().maxCoeff() >= saturated_at;
      turns.push(s.t, w, s.temperature, s.afterGap() || saturated || !s.finite());
    }
    if (detector.push(s) == StillEvent::kRunEnded) {
      result.windows.push_back(detector.lastRun());
      turns.windowFound(result.windows.back());
    }
    if (first && detector.status().has_reading) {
      result.t_first = detector.status().t;
      first = false;
    }
  }
  if (detector.finish()) {
    result.windows.push_back(detector.lastRun());
    turns.windowFound(result.windows.back());
  }
  result.rejected = detector.rejected();
  result.accepted = detector.accepted();
  if (!first) result.t_last = detector.status().t;
  track = turns.take();
  return result;
}

}  // namespace icocal
