// The virtual ADXL345 and the simulated tour: datasheet ranges, the inverted model, integer
// counts, noise level, saturation, dropouts, holds at the targets.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "core/capture/simulator.hpp"
#include "core/model/design.hpp"

namespace icocal {
namespace {

double angleDeg(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 /
         std::numbers::pi;
}

TEST(SimulatedSensor, SameSeedSameSensorOtherSeedOther) {
  const auto a = SimulatedSensor::adxl345(7);
  const auto b = SimulatedSensor::adxl345(7);
  const auto c = SimulatedSensor::adxl345(8);
  EXPECT_EQ(a.truth.S, b.truth.S);
  EXPECT_EQ(a.truth.O, b.truth.O);
  EXPECT_NE(a.truth.S, c.truth.S);
  EXPECT_NE(a.truth.O, c.truth.O);
}

TEST(SimulatedSensor, TrueParametersLieInTheDatasheetRanges) {
  double min_k = 1e9, max_k = 0, max_cross = 0;
  Vec3 max_offset = Vec3::Zero();
  for (std::uint64_t seed = 0; seed < 500; ++seed) {
    const auto s = SimulatedSensor::adxl345(seed);
    EXPECT_EQ(s.truth.S, s.truth.S.transpose());
    EXPECT_DOUBLE_EQ(s.units.sensitivity, 256.0);
    for (int i = 0; i < 3; ++i) {
      const double k = 256.0 / s.truth.S(i, i);  // true sensitivity, LSB/g
      min_k = std::min(min_k, k);
      max_k = std::max(max_k, k);
      max_offset[i] = std::max(max_offset[i], std::abs(s.truth.O[i]));
      for (int j = i + 1; j < 3; ++j) max_cross = std::max(max_cross, std::abs(s.truth.S(i, j)));
    }
  }
  EXPECT_GE(min_k, 230.0);
  EXPECT_LE(max_k, 282.0);
  EXPECT_LT(min_k, 235.0);  // the whole range is used, not a corner of it
  EXPECT_GT(max_k, 277.0);
  EXPECT_LE(max_cross, 0.01);
  EXPECT_GT(max_cross, 0.009);
  EXPECT_LE(max_offset.x(), 0.150);
  EXPECT_LE(max_offset.y(), 0.150);
  EXPECT_LE(max_offset.z(), 0.250);
  EXPECT_GT(max_offset.z(), 0.200);
}

TEST(SimulatedSensor, NoiseFreeReadingIsTheInvertedModelInIntegerCounts) {
  auto s = SimulatedSensor::adxl345(3);
  s.noise_g = 0.0;
  std::mt19937_64 rng(1);
  const Vec3 a = Vec3(0.3, -0.5, 0.8).normalized();
  const Sample x = s.read(a, 1.25, rng);
  const Vec3 v = s.truth.S.inverse() * a - s.truth.O;
  EXPECT_DOUBLE_EQ(x.t, 1.25);
  EXPECT_EQ(x.flags, 0u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(x.axes[i], std::round(x.axes[i]));
    EXPECT_NEAR(x.axes[i], v[i] * 256.0, 0.5);
  }
  // And calibrating the reading with the truth gives back the input to within a count.
  EXPECT_LT((s.truth.apply(s.units.toG(x)) - a).norm(), 2.0 / 256.0);
}

TEST(SimulatedSensor, NoiseIsAboutFourMilliGRms) {
  const auto s = SimulatedSensor::adxl345(4);
  std::mt19937_64 rng(2);
  const Vec3 a = Vec3(0.1, 0.2, -0.97).normalized();
  const int n = 20000;
  Vec3 sum = Vec3::Zero(), sum2 = Vec3::Zero();
  for (int k = 0; k < n; ++k) {
    const Vec3 v = s.units.toG(s.read(a, k * 0.01, rng));
    sum += v;
    sum2 += v.cwiseProduct(v);
  }
  const Vec3 mean = sum / n;
  const Vec3 sd = (sum2 / n - mean.cwiseProduct(mean)).cwiseSqrt();
  // 4 mg white noise plus the rounding to 3.9 mg counts (1.1 mg rms): about 4.2 mg.
  const double expected = std::sqrt(0.004 * 0.004 + std::pow(1.0 / 256.0, 2) / 12.0);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(sd[i], expected, 0.0003);
  EXPECT_LT((mean - s.idealReading(a)).norm(), 0.0005);
}

TEST(SimulatedSensor, SaturatesAtTheRangeWithTheFlag) {
  const auto s = SimulatedSensor::adxl345(5);
  std::mt19937_64 rng(3);
  const Sample x = s.read(Vec3(3.5, 0.0, 1.0), 0.0, rng);
  EXPECT_TRUE(x.saturated());
  EXPECT_DOUBLE_EQ(x.axes[0], 512.0);  // ±2 g at 256 LSB/g
  const Sample y = s.read(Vec3(0.0, -9.0, 0.0), 0.0, rng);
  EXPECT_TRUE(y.saturated());
  EXPECT_DOUBLE_EQ(y.axes[1], -512.0);
  EXPECT_FALSE(s.read(Vec3(0.0, 0.0, 1.0), 0.0, rng).saturated());
}

TEST(SimulatedSensor, ZeroOffsetOfASixteenBitAdc) {
  auto s = SimulatedSensor::adxl345(6);
  s.units.zero = Vec3::Constant(32768.0);
  s.units.sensitivity = 4096.0;
  s.units.range_g = 8.0;
  s.noise_g = 0.0;
  std::mt19937_64 rng(4);
  const Vec3 a(0.0, 0.0, 1.0);
  const Sample x = s.read(a, 0.0, rng);
  EXPECT_GT(x.axes[2], 32768.0 + 3000.0);
  EXPECT_LT((s.units.toG(x) - s.idealReading(a)).norm(), 1.0 / 4096.0);
}

TEST(SimulatedTour, HoldsAtEachTargetWithinTheTiltErrorAndMovesBetween) {
  TourOptions options;
  options.seed = 11;
  options.tilt_error_deg = 3.0;
  SimulatedTour tour(SimulatedSensor::adxl345(9), options);
  const auto& targets = icosahedronTargets();
  ASSERT_EQ(tour.order().size(), 12u);
  ASSERT_EQ(tour.heldDirections().size(), 12u);
  double max_error = 0.0;
  for (std::size_t k = 0; k < 12; ++k) {
    const double e =
        angleDeg(tour.heldDirections()[k], targets[static_cast<std::size_t>(tour.order()[k])]);
    max_error = std::max(max_error, e);
    EXPECT_LE(e, 3.0 + 1e-9);
  }
  EXPECT_GT(max_error, 0.5);  // the errors are really there

  Sample s;
  std::size_t count = 0, held = 0;
  std::array<int, kTargetCount> seen{};
  double previous_t = -1.0;
  while (tour.next(s)) {
    ++count;
    EXPECT_GT(s.t, previous_t);
    previous_t = s.t;
    EXPECT_FALSE(s.afterGap());
    EXPECT_FALSE(s.saturated());
    // The true orientation the GUI shows is the one that produced the specific force.
    if (tour.holding()) {
      ++held;
      ++seen[static_cast<std::size_t>(tour.currentTarget())];
      EXPECT_LT((tour.orientation().inverse() * Vec3::UnitZ() - tour.gravityBody()).norm(), 1e-9);
      EXPECT_NEAR(tour.gravityBody().norm(), 1.0, 1e-12);
      EXPECT_LT(
          angleDeg(tour.gravityBody(), targets[static_cast<std::size_t>(tour.currentTarget())]),
          3.0 + 1e-6);
    }
  }
  EXPECT_NEAR(static_cast<double>(count), tour.duration() * 100.0, 2.0);
  EXPECT_NEAR(static_cast<double>(held), 12 * 3.0 * 100.0, 13.0);
  for (int n : seen) EXPECT_NEAR(n, 300, 2);
  EXPECT_DOUBLE_EQ(tour.duration(), 60.0);
}

TEST(SimulatedTour, MotionBetweenHoldsIsSmooth) {
  TourOptions options;
  options.seed = 12;
  options.motion_jitter_g = 0.0;
  SimulatedTour tour(SimulatedSensor::adxl345(10), options);
  Sample s;
  Vec3 previous = tour.gravityBody();
  double max_step_deg = 0.0;
  while (tour.next(s)) {
    max_step_deg = std::max(max_step_deg, angleDeg(previous, tour.gravityBody()));
    previous = tour.gravityBody();
  }
  // Along great circles with cosine easing the peak rate is π/2 · angle / 2 s, so the
  // largest step per sample is set by the largest turn between consecutive holds.
  double largest_turn = angleDeg(Vec3::UnitZ(), tour.heldDirections()[0]);
  for (std::size_t k = 1; k < tour.heldDirections().size(); ++k) {
    largest_turn =
        std::max(largest_turn, angleDeg(tour.heldDirections()[k - 1], tour.heldDirections()[k]));
  }
  EXPECT_LT(max_step_deg, std::numbers::pi / 2.0 * largest_turn / 200.0 * 1.001);
  EXPECT_GT(max_step_deg, 0.2);
}

TEST(SimulatedTour, OrderTimeScaleAndEndless) {
  TourOptions options;
  options.order = {5, 2, 7};
  options.time_scale = 0.5;
  options.endless = true;
  SimulatedTour tour(SimulatedSensor::adxl345(1), options);
  EXPECT_DOUBLE_EQ(tour.duration(), 3 * 2.5);
  Sample s;
  std::vector<int> visited;
  while (tour.next(s) && s.t < 20.0) {
    if (tour.holding() && (visited.empty() || visited.back() != tour.currentTarget())) {
      visited.push_back(tour.currentTarget());
    }
  }
  EXPECT_EQ(visited, (std::vector<int>{5, 2, 7}));
  EXPECT_GE(s.t, 20.0);  // endless: still producing after the tour
  EXPECT_EQ(tour.currentTarget(), 7);
}

TEST(SimulatedTour, DropoutsFlagTheNextSample) {
  TourOptions options;
  options.dropout_probability = 0.02;
  options.seed = 5;
  SimulatedTour tour(SimulatedSensor::adxl345(2), options);
  Sample s;
  std::size_t gaps = 0, count = 0;
  double previous_t = -1.0;
  while (tour.next(s)) {
    ++count;
    if (s.afterGap()) {
      ++gaps;
      EXPECT_GT(s.t - previous_t, 0.015);
    } else if (previous_t >= 0.0) {
      EXPECT_NEAR(s.t - previous_t, 0.01, 1e-9);
    }
    previous_t = s.t;
  }
  EXPECT_GT(tour.droppedSamples(), 60u);
  EXPECT_LT(tour.droppedSamples(), 180u);
  EXPECT_LE(gaps, tour.droppedSamples());
  EXPECT_GT(gaps, tour.droppedSamples() * 9 / 10);
  EXPECT_NEAR(static_cast<double>(count + tour.droppedSamples()), 6001.0, 1.0);
}

// --- Imperfections: per-pose model error and AR(1) noise ------------------------------------

TEST(SensorNoise, Ar1HasItsCorrelationAndItsRmsFromTheFirstSample) {
  SimulatedSensor s = SimulatedSensor::adxl345(3);
  s.noise_correlation_s = 0.1;
  const double rho = std::exp(-1.0 / (0.1 * 100.0));  // 0.905 at 100 Hz
  std::mt19937_64 rng(9);
  // Many short streams: the first sample is already stationary (rms noise_g), and the lag-1
  // correlation is ρ (for white noise, 0; for ρ of the wrong rate, off by > 0.02).
  double first2 = 0, prod = 0, sq = 0;
  const int streams = 4000, length = 50;
  for (int k = 0; k < streams; ++k) {
    SensorNoise noise(s, 100.0);
    EXPECT_DOUBLE_EQ(noise.rho(), rho);
    Vec3 prev = noise.next(rng);
    first2 += prev.squaredNorm() / 3;
    for (int i = 1; i < length; ++i) {
      const Vec3 e = noise.next(rng);
      prod += e.dot(prev) / 3;
      sq += prev.squaredNorm() / 3;
      prev = e;
    }
  }
  EXPECT_NEAR(std::sqrt(first2 / streams), s.noise_g, 0.02 * s.noise_g);
  EXPECT_NEAR(prod / sq, rho, 0.005);
  SimulatedSensor white = s;
  white.noise_correlation_s = 0.0;
  EXPECT_EQ(SensorNoise(white, 100.0).rho(), 0.0);
}

TEST(SensorNoise, TheMeanOfAnAr1HoldHasTheVarianceOfItsFormula) {
  // The spread of 200-sample means of the noise stream against ar1MeanVarianceFactor (19.0 at
  // ρ = 0.905, n = 200: a hold's mean is 4.4× noisier than white noise would make it), and
  // simulatedPose states that variance.
  SimulatedSensor s = SimulatedSensor::adxl345(4);
  s.noise_correlation_s = 0.1;
  const double rho = std::exp(-1.0 / (0.1 * 100.0));
  std::mt19937_64 rng(10);
  const int holds = 3000, n = 200;
  double sum2 = 0;
  for (int h = 0; h < holds; ++h) {
    SensorNoise noise(s, 100.0);
    Vec3 mean = Vec3::Zero();
    for (int i = 0; i < n; ++i) mean += noise.next(rng);
    mean /= n;
    sum2 += mean.squaredNorm() / 3;
  }
  const double factor = ar1MeanVarianceFactor(rho, n);
  EXPECT_NEAR(factor, 19.0, 0.1);
  const double expected = s.noise_g * s.noise_g * factor / n;
  EXPECT_NEAR(sum2 / holds / expected, 1.0, 0.05);  // 9000 axis-means: SD 1.5 %
  const Observation o = simulatedPose(s, Vec3::UnitZ(), n, 100.0, rng);
  EXPECT_NEAR(o.covariance(2, 2), expected, 1e-15);
  EXPECT_EQ(ar1MeanVarianceFactor(0.0, n), 1.0);
}

TEST(SimulatedPose, DrawsTheModelErrorAndTheBiasAroundTheIdealReading) {
  SimulatedSensor s = SimulatedSensor::adxl345(5).withMemsImperfections();
  EXPECT_EQ(s.pose_error_g, 0.002);
  std::mt19937_64 rng(11);
  const Vec3 a = icosahedronTargets()[3];
  const int poses = 4000;
  Vec3 sum = Vec3::Zero();
  double sum2 = 0;
  double along = 0;
  for (int k = 0; k < poses; ++k) {
    const Observation o = simulatedPose(s, a, 200, 100.0, rng, 0.030);
    // Back through the truth: A = S (V + O); its excess over a is the bias plus the errors.
    const Vec3 d = s.truth.apply(o.mean) - a;
    sum += d;
    along += d.dot(a);
    const Vec3 e = o.mean - s.idealReading(a * 1.030);
    sum2 += e.squaredNorm() / 3;
  }
  // The 30 mg bias along gravity; the error's rms the model error and the mean's noise.
  EXPECT_NEAR(along / poses, 0.030, 0.0002);
  const double se2 =
      s.noise_g * s.noise_g * ar1MeanVarianceFactor(std::exp(-1.0 / (0.1 * 100.0)), 200) / 200;
  EXPECT_NEAR(std::sqrt(sum2 / poses), std::sqrt(0.002 * 0.002 + se2), 0.03 * 0.0022);
}

TEST(SimulatedTour, EachHoldCarriesItsOwnFixedModelError) {
  SimulatedSensor s = SimulatedSensor::adxl345(6);
  s.noise_g = 0.0005;
  s.units.sensitivity = 1e6;  // fine counts: the test sees the model error, not the rounding
  s.units.range_g = 4.0;
  s.pose_error_g = 0.003;
  TourOptions o;
  o.tilt_error_deg = 0.0;
  o.seed = 12;
  o.order = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
  SimulatedTour tour(s, o);
  ASSERT_EQ(tour.poseErrors().size(), 24u);
  std::vector<Vec3> sum(24, Vec3::Zero());
  std::vector<int> count(24, 0);
  Sample smp;
  int hold = -1;
  bool was_holding = false;
  while (tour.next(smp)) {
    if (tour.holding() && !was_holding) ++hold;
    was_holding = tour.holding();
    if (!tour.holding()) continue;
    const Vec3 v = Vec3(smp.axes[0], smp.axes[1], smp.axes[2]) / s.units.sensitivity;
    sum[static_cast<std::size_t>(hold)] += v - s.idealReading(tour.gravityBody());
    ++count[static_cast<std::size_t>(hold)];
  }
  ASSERT_EQ(hold, 23);
  double rms = 0;
  for (std::size_t k = 0; k < 24; ++k) {
    const Vec3 mean = sum[k] / count[k];
    // Each hold's mean error is its own model error (to the mean's 0.03 mg of noise).
    EXPECT_LT((mean - tour.poseErrors()[k]).cwiseAbs().maxCoeff(), 0.0002) << k;
    rms += tour.poseErrors()[k].squaredNorm() / 3;
  }
  EXPECT_NEAR(std::sqrt(rms / 24), 0.003, 0.0008);  // 72 draws of N(0, 3 mg): SD 0.25 mg
  // The same target twice gets two different errors (a fixed bias per pose, not per target).
  EXPECT_GT((tour.poseErrors()[0] - tour.poseErrors()[12]).norm(), 1e-4);
  // Without the option nothing is drawn.
  EXPECT_EQ(SimulatedTour(SimulatedSensor::adxl345(6), o).poseErrors()[5], Vec3::Zero());
}

}  // namespace
}  // namespace icocal
