#include <random>

#include <gtest/gtest.h>

#include "core/model/design.hpp"
#include "ui/scene/heat_map.hpp"

namespace icocal::ui {
namespace {

std::vector<Vec3> randomDirections(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  std::vector<Vec3> d;
  for (int i = 0; i < n; ++i) d.push_back(Vec3(g(rng), g(rng), g(rng)).normalized());
  return d;
}

TEST(HeatMap, NoPosesNoMap) {
  EXPECT_EQ(heatMapFor({}).mode, HeatMap::Mode::kNone);
}

TEST(HeatMap, TheIcosahedronIsUniformAtNine) {
  const auto& t = icosahedronTargets();
  const HeatMap h = heatMapFor(std::vector<Vec3>(t.begin(), t.end()));
  ASSERT_EQ(h.mode, HeatMap::Mode::kPredictionVariance);
  for (const Vec3& x : randomDirections(200, 1)) {
    EXPECT_NEAR(h.valueAt(x), 9.0, 1e-6);
    EXPECT_NEAR(h.normalised(h.valueAt(x)), 0.0f, 1e-6);
  }
}

TEST(HeatMap, ElevenTargetsLeaveAGapWhereTheTwelfthWas) {
  const auto& t = icosahedronTargets();
  const HeatMap h = heatMapFor(std::vector<Vec3>(t.begin(), t.end() - 1));
  ASSERT_EQ(h.mode, HeatMap::Mode::kPredictionVariance);
  EXPECT_GT(h.valueAt(t[11]), 20.0);
  EXPECT_GT(h.normalised(h.valueAt(t[11])), 0.3f);
  EXPECT_LT(h.valueAt(-t[11]), h.valueAt(t[11]));
}

TEST(HeatMap, BeforeRankNineItShowsTheAngleToTheNearestPose) {
  const std::vector<Vec3> axes = {Vec3::UnitX(),  -Vec3::UnitX(), Vec3::UnitY(),
                                  -Vec3::UnitY(), Vec3::UnitZ(),  -Vec3::UnitZ()};
  const HeatMap h = heatMapFor(axes);  // the 6-position calibration: rank 6
  ASSERT_EQ(h.mode, HeatMap::Mode::kCoverage);
  EXPECT_NEAR(h.valueAt(Vec3::UnitX() * 3), 0.0, 1e-9);
  EXPECT_NEAR(h.valueAt(Vec3(1, 1, 1)), 54.7356, 1e-3);
  EXPECT_FLOAT_EQ(h.normalised(90.0), 1.0f);
  EXPECT_FALSE(h.title().empty());
}

TEST(HeatMap, IgnoresNonFiniteDirections) {
  const HeatMap h = heatMapFor(std::vector<Vec3>{Vec3(NAN, 0, 1), Vec3::Zero()});
  EXPECT_EQ(h.mode, HeatMap::Mode::kNone);
}

}  // namespace
}  // namespace icocal::ui
