#include "core/capture/free_living.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace icocal {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDay = 86400.0;

Vec3 uniformDirection(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v(n(rng), n(rng), n(rng));
  while (v.norm() < 1e-9) v = Vec3(n(rng), n(rng), n(rng));
  return v.normalized();
}

/// A direction within `spread_deg` (about) of `centre`.
Vec3 near(const Vec3& centre, double spread_deg, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, spread_deg * kPi / 180.0);
  return (centre + Vec3(n(rng), n(rng), n(rng))).normalized();
}

/// A wrist at rest while sitting: mostly palm down or on its side on a desk or a lap
/// (over-populated regions, as GGIR #863 reports), sometimes anywhere.
Vec3 sittingDirection(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double r = u(rng);
  if (r < 0.35) return near(Vec3(0.1, 0.2, -0.97).normalized(), 15.0, rng);
  if (r < 0.55) return near(Vec3(-0.3, 0.9, -0.3).normalized(), 20.0, rng);
  if (r < 0.65) return near(Vec3(0.2, -0.9, 0.3).normalized(), 20.0, rng);
  return uniformDirection(rng);
}

}  // namespace

FreeLivingSimulator::FreeLivingSimulator(TemperatureCalibration truth, FreeLivingOptions options)
    : truth_(std::move(truth)), options_(options), rng_(options.seed * 0x9E3779B97F4A7C15ull + 7) {
  s_inv_ = truth_.base.S.inverse();
  buildSchedule();
}

TemperatureCalibration FreeLivingSimulator::randomTruth(std::uint64_t seed) {
  std::mt19937_64 rng(seed * 0x2545F4914F6CDD1Dull + 11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  TemperatureCalibration c;
  c.uses_temperature = true;
  c.reference_c = 26.0;
  for (int i = 0; i < 3; ++i) {
    c.base.S(i, i) = 1.0 + 0.015 * u(rng);
    c.base.O(i) = 0.040 * u(rng);
    c.K(i) = 0.0015 * u(rng);
  }
  for (auto [i, j] : {std::pair{0, 1}, std::pair{0, 2}, std::pair{1, 2}})
    c.base.S(i, j) = c.base.S(j, i) = 0.005 * u(rng);
  return c;
}

void FreeLivingSimulator::buildSchedule() {
  std::mt19937_64 rng(options_.seed * 0xD1B54A32D192ED03ull + 3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  duration_ = options_.days * kDay;
  const auto add = [&](Activity a, double start, double length, const Vec3& d) {
    if (length <= 0) return;
    Bout b;
    b.activity = a;
    b.t_start = start;
    b.duration = length;
    b.direction = d;
    b.model_error = options_.bout_error_g * Vec3(n(rng), n(rng), n(rng));
    bouts_.push_back(b);
  };
  const double table_each = options_.non_wear_hours * 3600.0 / 2.0;
  // Each day: asleep 00:00–07:00, off on a table (a shower, dressing) after waking, awake
  // until 19:00, off again for the evening, awake until midnight.
  const auto table = [&](double start) {
    const Vec3 flat = u(rng) < 0.5 ? Vec3(Vec3::UnitZ()) : Vec3(-Vec3::UnitZ());
    add(Activity::kTable, start, table_each, near(flat, 2.0, rng));
    if (options_.idle_sleep_minutes > 0) {
      Bout& tb = bouts_.back();
      const double idle = std::min(options_.idle_sleep_minutes * 60.0, tb.duration * 0.8);
      tb.duration -= idle;
      add(Activity::kIdleSleep, tb.t_start + tb.duration, idle, tb.direction);
    }
    return start + table_each;
  };
  const auto awake = [&](double t, double end) {
    while (t < end) {
      const double before = t;
      if (u(rng) < 0.3) {  // a walk
        add(Activity::kWalk, t, std::min((2 + 18 * u(rng)) * 60.0, end - t),
            near(Vec3(-1, 0, 0), 20.0, rng));
      } else {  // sitting still, then a fidget
        const bool hidden = u(rng) < options_.contaminated_fraction;
        add(Activity::kSit, t,
            std::min(hidden ? 20 + 20 * u(rng) : (2 + 13 * u(rng)) * 60.0, end - t),
            sittingDirection(rng));
        if (hidden) bouts_.back().hidden_motion = (0.010 + 0.030 * u(rng)) * uniformDirection(rng);
        t = bouts_.back().t_start + bouts_.back().duration;
        if (t < end)
          add(Activity::kWalk, t, std::min(10 + 50 * u(rng), end - t),
              near(Vec3(-1, 0, 0), 30.0, rng));
      }
      t = bouts_.back().t_start + bouts_.back().duration;
      if (!(t > before)) break;
    }
    return end;
  };
  for (double day0 = 0.0; day0 < duration_; day0 += kDay) {
    double t = day0;
    const double wake = day0 + 7 * 3600.0;
    while (t < wake) {  // asleep: still for 20–90 min, then turn over
      add(Activity::kSleep, t, std::min((20 + 70 * u(rng)) * 60.0, wake - t),
          uniformDirection(rng));
      t = bouts_.back().t_start + bouts_.back().duration;
      if (t < wake) add(Activity::kWalk, t, std::min(30 + 90 * u(rng), wake - t), Vec3(-1, 0, 0));
      t = bouts_.back().t_start + bouts_.back().duration;
    }
    if (table_each > 0) t = table(t);
    t = awake(t, day0 + 19 * 3600.0);
    if (table_each > 0) t = table(t);
    awake(t, day0 + kDay);
  }
  while (bouts_.size() > 1 && bouts_.back().t_start >= duration_) bouts_.pop_back();
  bouts_.back().duration = std::max(0.0, duration_ - bouts_.back().t_start);

  // The device's temperature per minute: first-order lag toward the wrist or the room.
  const std::size_t minutes = static_cast<std::size_t>(std::ceil(duration_ / 60.0)) + 2;
  temperature_.resize(minutes);
  const double alpha = 1.0 - std::exp(-60.0 / options_.thermal_tau_s);
  double temp = options_.skin_c;
  std::size_t b = 0;
  for (std::size_t m = 0; m < minutes; ++m) {
    const double tm = static_cast<double>(m) * 60.0;
    while (b + 1 < bouts_.size() && tm >= bouts_[b].t_start + bouts_[b].duration) ++b;
    const bool off =
        bouts_[b].activity == Activity::kTable || bouts_[b].activity == Activity::kIdleSleep;
    const double tod = std::fmod(tm, kDay);
    const double env = off ? options_.room_c + 2.0 * std::sin(2 * kPi * (tod - 9 * 3600.0) / kDay)
                           : options_.skin_c + 0.8 * std::sin(2 * kPi * tod / kDay);
    temp += alpha * (env - temp);
    temperature_[m] = static_cast<float>(temp);
  }
}

double FreeLivingSimulator::temperatureAt(double t) const {
  const double m = std::clamp(t / 60.0, 0.0, static_cast<double>(temperature_.size() - 2));
  const auto i = static_cast<std::size_t>(m);
  const double f = m - static_cast<double>(i);
  return (1 - f) * temperature_[i] + f * temperature_[i + 1];
}

std::uint64_t FreeLivingSimulator::totalSamples() const {
  return static_cast<std::uint64_t>(std::floor(duration_ * options_.rate_hz));
}

Vec3 FreeLivingSimulator::reading(const Vec3& a_true, double temperature) const {
  // The model inverted: V = S⁻¹ A − O − K (T − T0).
  return s_inv_ * a_true - truth_.base.O - truth_.K * (temperature - truth_.reference_c);
}

void FreeLivingSimulator::rewind() {
  rng_.seed(options_.seed * 0x9E3779B97F4A7C15ull + 7);
  normal_.reset();
  index_ = 0;
  bout_ = 0;
  ar_ = Vec3::Zero();
  held_valid_ = false;
  walk_phase_ = 0.0;
}

bool FreeLivingSimulator::next(Sample& s) {
  if (index_ >= totalSamples()) return false;
  const double t = static_cast<double>(index_) / options_.rate_hz;
  ++index_;
  while (bout_ + 1 < bouts_.size() && t >= bouts_[bout_].t_start + bouts_[bout_].duration) ++bout_;
  const Bout& b = bouts_[bout_];
  s = Sample{};
  s.t = options_.start_unix_s + t;
  const double temp = temperatureAt(t);
  s.temperature = static_cast<float>(temp);
  if (b.activity == Activity::kIdleSleep && held_valid_) {
    for (int k = 0; k < 3; ++k) s.axes[static_cast<std::size_t>(k)] = held_raw_(k);
    return true;
  }
  Vec3 a;
  const double tremor = options_.tremor_g;
  if (b.activity == Activity::kWalk) {
    // Arm swing: gravity swings ±25° at 0.9 Hz; steps add 0.3 g at 1.8 Hz.
    const double tb = t - b.t_start;
    const Vec3 axis = b.direction.unitOrthogonal();
    const double angle = 25.0 * kPi / 180.0 * std::sin(2 * kPi * 0.9 * tb);
    a = Eigen::AngleAxisd(angle, axis) * b.direction;
    a += 0.3 * std::sin(2 * kPi * 1.8 * tb) * b.direction.cross(axis);
    a += 0.05 * Vec3(normal_(rng_), normal_(rng_), normal_(rng_));
  } else {
    a = b.direction + b.hidden_motion;
    if (b.activity != Activity::kTable)
      a += tremor * Vec3(normal_(rng_), normal_(rng_), normal_(rng_));
  }
  const double rho = options_.ar_rho;
  const double innovation = options_.ar_noise_g * std::sqrt(1 - rho * rho);
  ar_ = rho * ar_ + innovation * Vec3(normal_(rng_), normal_(rng_), normal_(rng_));
  Vec3 v = reading(a, temp) + b.model_error + ar_ +
           options_.noise_g * Vec3(normal_(rng_), normal_(rng_), normal_(rng_));
  for (int k = 0; k < 3; ++k) {
    double x = v(k);
    if (options_.counts_per_g > 0)
      x = std::round(x * options_.counts_per_g) / options_.counts_per_g;
    if (std::abs(x) >= options_.range_g) {
      x = std::copysign(options_.range_g, x);
      s.flags |= kSampleSaturated;
    }
    s.axes[static_cast<std::size_t>(k)] = x;
    held_raw_(k) = x;
  }
  held_valid_ = true;
  return true;
}

std::vector<StillEpoch> FreeLivingSimulator::stillEpochs(double epoch_s) const {
  std::mt19937_64 rng(options_.seed * 0xA24BAED4963EE407ull + 5);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<StillEpoch> out;
  const double per_epoch = epoch_s * options_.rate_hz;
  const double rho = options_.ar_rho;
  const double lsb2 =
      options_.counts_per_g > 0 ? 1.0 / (12.0 * options_.counts_per_g * options_.counts_per_g) : 0;
  std::uint32_t run = 0;
  for (const Bout& b : bouts_) {
    if (b.activity == Activity::kWalk || b.activity == Activity::kIdleSleep) continue;
    ++run;
    const double tremor = b.activity == Activity::kTable ? 0.0 : options_.tremor_g;
    const double white2 = options_.noise_g * options_.noise_g + tremor * tremor + lsb2;
    const double ar2 = options_.ar_noise_g * options_.ar_noise_g;
    // Variance of the mean of n samples: white σ²/n; AR(1) σ²/n (1+ρ)/(1−ρ) for large n.
    const double mean_sd = std::sqrt((white2 + ar2 * (1 + rho) / (1 - rho)) / per_epoch);
    const double sample_sd = std::sqrt(white2 + ar2);
    const auto first = static_cast<std::int64_t>(std::ceil(b.t_start / epoch_s - 1e-9));
    const auto last =
        static_cast<std::int64_t>(std::floor((b.t_start + b.duration) / epoch_s + 1e-9));
    for (std::int64_t k = first; k < last; ++k) {
      const double t0 = static_cast<double>(k) * epoch_s;
      StillEpoch e;
      e.t_start = options_.start_unix_s + t0;
      e.temperature = temperatureAt(t0 + epoch_s / 2);
      e.mean = reading(b.direction + b.hidden_motion, e.temperature) + b.model_error +
               mean_sd * Vec3(n(rng), n(rng), n(rng));
      e.sd = Vec3::Constant(sample_sd);
      e.samples = static_cast<std::uint32_t>(per_epoch);
      e.run = run;
      out.push_back(e);
    }
  }
  return out;
}

}  // namespace icocal
