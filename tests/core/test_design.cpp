#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "core/model/design.hpp"

namespace icocal {
namespace {

std::vector<Vec3> icosahedron() {
  const auto& t = icosahedronTargets();
  return {t.begin(), t.end()};
}

Mat3 randomRotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

TEST(Icosahedron, TargetsAreTable2) {
  const auto t = icosahedron();
  const double a = 0.52573111211913359, b = 0.85065080835203999;
  EXPECT_TRUE(t[0].isApprox(Vec3(0, -a, -b), 1e-14));
  EXPECT_TRUE(t[3].isApprox(Vec3(0, a, b), 1e-14));
  EXPECT_TRUE(t[4].isApprox(Vec3(-a, -b, 0), 1e-14));
  EXPECT_TRUE(t[9].isApprox(Vec3(b, 0, -a), 1e-14));
  EXPECT_TRUE(t[11].isApprox(Vec3(b, 0, a), 1e-14));
  for (const Vec3& x : t) EXPECT_NEAR(x.norm(), 1.0, 1e-15);
  // Neighbouring vertices are 63.43° apart.
  double closest = 180;
  for (std::size_t i = 0; i < t.size(); ++i)
    for (std::size_t k = i + 1; k < t.size(); ++k)
      closest = std::min(closest, std::acos(t[i].dot(t[k])) * 180 / M_PI);
  EXPECT_NEAR(closest, 63.435, 1e-3);
}

TEST(Icosahedron, TiltAnglesAreArccosOfTheComponents) {
  // The paper's Table 2 prints each angle beside the other component: acos(-a) is 121.7°,
  // not 148.3° (a = 0.5257, b = 0.8507). The tilt of an axis to gravity is acos of its
  // component; this is what the app shows, and Table 2's angles belong to the swapped column.
  const Vec3 first = tiltAnglesDeg(icosahedronTargets()[0]);  // (0, -a, -b)
  EXPECT_NEAR(first(0), 90.0, 1e-9);
  EXPECT_NEAR(first(1), 121.7, 0.05);
  EXPECT_NEAR(first(2), 148.3, 0.05);
  const Vec3 last = tiltAnglesDeg(icosahedronTargets()[11]);  // (b, 0, a)
  EXPECT_NEAR(last(0), 31.7, 0.05);
  EXPECT_NEAR(last(1), 90.0, 1e-9);
  EXPECT_NEAR(last(2), 58.3, 0.05);
}

TEST(Icosahedron, MomentInverseIsThePapers) {
  const DesignMetrics m = evaluateDesign(icosahedron());
  ASSERT_EQ(m.rank, 9);
  Mat9 expected = Mat9::Zero();
  for (int i = 0; i < 3; ++i) expected(i, i) = 3.0;
  for (int i = 3; i < 6; ++i)
    for (int k = 3; k < 6; ++k) expected(i, k) = i == k ? 6.0 : -1.5;
  for (int i = 6; i < 9; ++i) expected(i, i) = 15.0;
  EXPECT_LT((m.moment_inverse - expected).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_NEAR(m.det_moment, 6.50307e-8, 1e-12);
  EXPECT_NEAR(icosahedronDetMoment(), m.det_moment, 1e-20);
}

TEST(Icosahedron, IsGOptimalTheorem1) {
  const DesignMetrics m = evaluateDesign(icosahedron());
  EXPECT_NEAR(m.max_prediction_variance, 9.0, 1e-9);
  EXPECT_NEAR(m.g_efficiency, 1.0, 1e-9);
  // d(x) = 3|x|² + 6|x|⁴ (eq. 26) everywhere, on and off the sphere.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0, 1);
  for (int i = 0; i < 200; ++i) {
    const Vec3 x(n(rng), n(rng), n(rng));
    const double r2 = x.squaredNorm();
    EXPECT_NEAR(predictionVariance(x, m.moment_inverse), 3 * r2 + 6 * r2 * r2,
                1e-9 * (1 + r2 * r2));
  }
}

TEST(Icosahedron, DEfficiencyIsOneUnderAnyRotation) {
  std::mt19937_64 rng(11);
  EXPECT_NEAR(evaluateDesign(icosahedron()).d_efficiency, 1.0, 1e-12);
  for (int trial = 0; trial < 20; ++trial) {
    const Mat3 r = randomRotation(rng);
    std::vector<Vec3> rotated;
    for (const Vec3& x : icosahedron()) rotated.push_back(r * x);
    const DesignMetrics m = evaluateDesign(rotated);
    EXPECT_NEAR(m.d_efficiency, 1.0, 1e-9);
    EXPECT_NEAR(m.g_efficiency, 1.0, 1e-6);
  }
}

TEST(Icosahedron, TheReferenceDeterminantIsTheClosedFormOfAFiveDesign) {
  // The reference det M(ξ*) is a closed form (design.cpp), not the targets' own determinant,
  // so the D-efficiency of 1 above depends on momentMatrix and regressor being right.
  EXPECT_DOUBLE_EQ(icosahedronDetMoment(), 4.0 / 61509375.0);
  const auto& t = icosahedronTargets();
  const Mat9 m = momentMatrix(std::span<const Vec3>(t.data(), t.size()));
  // The moments of the uniform distribution on the sphere, entry by entry.
  Mat9 expected = Mat9::Zero();
  for (int i = 0; i < 3; ++i) expected(i, i) = 1.0 / 3;
  for (int i = 3; i < 6; ++i)
    for (int k = 3; k < 6; ++k) expected(i, k) = i == k ? 1.0 / 5 : 1.0 / 15;
  for (int i = 6; i < 9; ++i) expected(i, i) = 1.0 / 15;
  EXPECT_LT((m - expected).cwiseAbs().maxCoeff(), 1e-15) << m;
}

TEST(Design, TheCuboctahedronHasItsClosedFormDEfficiency) {
  // The 12 midpoints of a cube's edges, (±1, ±1, 0)/√2 and permutations: a 3-design, not a
  // 5-design. E[x²] = 1/3, E[x⁴] = 8/12 · 1/4 = 1/6, E[x²y²] = 4/12 · 1/4 = 1/12, odd moments 0:
  // det M = (1/27) (1/12)² (1/3) (1/12)³ against the icosahedron's (1/27) (4/675) (1/3375).
  std::vector<Vec3> cubo;
  for (int zero = 0; zero < 3; ++zero)
    for (double s1 : {1.0, -1.0})
      for (double s2 : {1.0, -1.0}) {
        Vec3 v = Vec3::Zero();
        v((zero + 1) % 3) = s1;
        v((zero + 2) % 3) = s2;
        cubo.push_back(v);  // not unit: evaluateDesign normalises
      }
  const double ratio = (1.0 / 432 / 1728) / (4.0 / 675 / 3375);
  const DesignMetrics m = evaluateDesign(cubo);
  ASSERT_EQ(m.rank, 9);
  EXPECT_NEAR(m.det_moment, 1.0 / 27 / 432 / 1728, 1e-18);
  EXPECT_NEAR(m.d_efficiency, std::pow(ratio, 1.0 / 9), 1e-12);  // 0.97037
  EXPECT_LT(m.d_efficiency, 0.971);
  // And it is less G-efficient: max d > 9 (Kiefer–Wolfowitz: only a D-optimal design has 9).
  EXPECT_GT(m.max_prediction_variance, 9.0 + 0.1);
}

TEST(Design, DirectionsAreNormalisedBeforeUse) {
  std::vector<Vec3> scaled;
  for (const Vec3& x : icosahedron()) scaled.push_back(x * 1.03);
  EXPECT_NEAR(evaluateDesign(scaled).d_efficiency, 1.0, 1e-12);
}

TEST(Design, PerturbedDesignLosesEfficiency) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0, 0.15);
  std::vector<Vec3> tilted;
  for (const Vec3& x : icosahedron())
    tilted.push_back((x + Vec3(n(rng), n(rng), n(rng))).normalized());
  const DesignMetrics m = evaluateDesign(tilted);
  EXPECT_LT(m.d_efficiency, 1.0);
  EXPECT_GT(m.d_efficiency, 0.5);
  EXPECT_GT(m.max_prediction_variance, 9.0);  // Kiefer–Wolfowitz: max d ≥ p
}

TEST(Design, MaximumIsFoundBetweenGridPointsNotOnlyAtTargets) {
  // Ten icosahedron poses: d peaks in the gap left by the two removed ones. Compare the
  // search with a brute-force scan at 0.25° resolution.
  std::vector<Vec3> ten = icosahedron();
  ten.erase(ten.begin() + 3);
  ten.erase(ten.begin() + 7);
  const DesignMetrics m = evaluateDesign(ten);
  ASSERT_EQ(m.rank, 9);
  double brute = 0;
  for (double th = 0; th <= 180; th += 0.25)
    for (double ph = 0; ph < 360; ph += 0.25) {
      const double t = th * M_PI / 180, p = ph * M_PI / 180;
      const Vec3 x(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t));
      brute = std::max(brute, predictionVariance(x, m.moment_inverse));
    }
  EXPECT_GE(m.max_prediction_variance, brute - 1e-9);
  EXPECT_NEAR(m.max_prediction_variance, brute, 1e-3 * brute);
  EXPECT_NEAR(predictionVariance(m.max_direction, m.moment_inverse), m.max_prediction_variance,
              1e-12);
}

TEST(Design, SixAxisPosesAreRefusedNamingCrossAxisTerms) {
  const std::vector<Vec3> six = {Vec3::UnitX(),  -Vec3::UnitX(), Vec3::UnitY(),
                                 -Vec3::UnitY(), Vec3::UnitZ(),  -Vec3::UnitZ()};
  std::vector<Vec3> twelve = six;  // repeated: still no cross terms
  twelve.insert(twelve.end(), six.begin(), six.end());
  EXPECT_EQ(designRank(twelve), 6);
  const DesignMetrics m = evaluateDesign(twelve);
  EXPECT_EQ(m.d_efficiency, 0.0);
  EXPECT_EQ(m.g_efficiency, 0.0);
  const std::string why = describeRankDeficiency(twelve);
  EXPECT_NE(why.find("6 of the 9"), std::string::npos) << why;
  for (const char* name : {"Sxy", "Sxz", "Syz"})
    EXPECT_NE(why.find(name), std::string::npos) << why;
  EXPECT_EQ(why.find("Sxx"), std::string::npos) << why;
  EXPECT_NE(why.find("tilted"), std::string::npos) << why;
}

TEST(Design, TooFewPosesSayHowManyMore) {
  std::vector<Vec3> five = icosahedron();
  five.resize(5);
  EXPECT_NE(describeRankDeficiency(five).find("at least 4 more"), std::string::npos);
  EXPECT_TRUE(describeRankDeficiency(icosahedron()).empty());
}

TEST(Design, HorizontalPosesLeaveZTermsUndetermined) {
  std::vector<Vec3> ring;
  for (int i = 0; i < 12; ++i) ring.emplace_back(std::cos(i * 0.5), std::sin(i * 0.5), 0.0);
  const std::string why = describeRankDeficiency(ring);
  for (const char* name : {"Oz", "Szz", "Sxz", "Syz"})
    EXPECT_NE(why.find(name), std::string::npos) << why;
  EXPECT_EQ(why.find("Sxy"), std::string::npos) << why;
}

TEST(Design, PosesAllPointingOneWayPointToTheZeroAndScale) {
  // A 16-bit ADC read without --zero: 32768 counts of offset swamp the 256 counts of gravity.
  std::vector<Vec3> swamped;
  for (const Vec3& t : icosahedronTargets()) swamped.push_back(Vec3(128, 128, 128) + t);
  const std::string why = describeRankDeficiency(swamped);
  EXPECT_NE(why.find("one direction"), std::string::npos) << why;
  EXPECT_NE(why.find("--zero"), std::string::npos) << why;
}

TEST(NextPose, BeforeRankNineFarthestUncapturedTarget) {
  std::array<bool, kTargetCount> captured{};
  const auto& t = icosahedronTargets();
  EXPECT_EQ(nextPose({}, captured).target, 0);
  captured[0] = true;
  const std::vector<Vec3> one = {t[0]};
  // The farthest from target 1 is its antipode, target 4 (index 3).
  EXPECT_EQ(nextPose(one, captured).target, 3);
}

TEST(NextPose, AfterRankNineLargestPredictionVariance) {
  const auto& t = icosahedronTargets();
  std::array<bool, kTargetCount> captured{};
  std::vector<Vec3> taken;
  for (int k : {0, 1, 2, 3, 4, 5, 6, 8, 9, 10}) captured[k] = true, taken.push_back(t[k]);
  const NextPose next = nextPose(taken, captured);
  ASSERT_TRUE(next.target);
  EXPECT_TRUE(*next.target == 7 || *next.target == 11);
  const DesignMetrics m = evaluateDesign(taken);
  const double d7 = predictionVariance(t[7], m.moment_inverse);
  const double d11 = predictionVariance(t[11], m.moment_inverse);
  EXPECT_NEAR(next.prediction_variance, std::max(d7, d11), 1e-12);
  // Adding it raises det M more than adding the other one (Wynn–Fedorov).
  std::vector<Vec3> with_best = taken, with_other = taken;
  with_best.push_back(t[*next.target]);
  with_other.push_back(t[*next.target == 7 ? 11 : 7]);
  EXPECT_GE(evaluateDesign(with_best).det_moment,
            evaluateDesign(with_other).det_moment * (1 - 1e-12));
}

TEST(NextPose, AllCapturedGivesNoTargetButAFreeDirection) {
  std::array<bool, kTargetCount> captured;
  captured.fill(true);
  const NextPose next = nextPose(icosahedron(), captured);
  EXPECT_FALSE(next.target);
  EXPECT_NEAR(next.prediction_variance, 9.0, 1e-9);
}

}  // namespace
}  // namespace icocal
