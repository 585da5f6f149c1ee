// A session that starts from a recording's free-living calibration: the still bouts join
// every fit, the targets they cover are not asked for, the desk top-up completes the design,
// and an outlier among the bouts is named as a bout. Monte Carlo of a realistic sensor: 2 mg
// per-pose model error on desk poses and bouts alike.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include <Eigen/Dense>

#include "core/capture/session.hpp"
#include "core/model/autocal_fit.hpp"
#include "core/model/design.hpp"

namespace icocal {
namespace {

Calibration truth() {
  Calibration c;
  c.S << 1.03, 0.006, -0.004,  //
      0.006, 0.975, 0.007,     //
      -0.004, 0.007, 1.015;
  c.O << 0.05, -0.04, 0.08;
  return c;
}

/// A still reading (g, uncalibrated) of a sensor whose true acceleration is direction `a`,
/// with white noise of the mean (in its covariance) and a per-pose model error (not in it).
Observation still(const Vec3& a, std::size_t samples, std::mt19937_64& rng, int target) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Calibration c = truth();
  const double se = 0.004 / std::sqrt(static_cast<double>(samples));
  Observation o;
  o.mean = c.S.inverse() * a.normalized() - c.O + se * Vec3(n(rng), n(rng), n(rng)) +
           0.002 * Vec3(n(rng), n(rng), n(rng));
  o.covariance = Mat3::Identity() * se * se;
  o.samples = samples;
  o.target = target;
  return o;
}

/// Free-living bouts: a wrist worn mostly flat and on its sides (directions near +z, ±x, −y,
/// never upside down), as real days of wear give: poor in −z.
std::vector<Observation> wristBouts(std::mt19937_64& rng, int count) {
  std::normal_distribution<double> n(0.0, 1.0);
  const std::vector<Vec3> habits{Vec3(0, 0, 1), Vec3(1, 0, 0.3), Vec3(-1, 0, 0.3),
                                 Vec3(0, -1, 0.4)};
  std::vector<Observation> bouts;
  for (int i = 0; i < count; ++i) {
    const Vec3 a = habits[static_cast<std::size_t>(i) % habits.size()].normalized() +
                   0.25 * Vec3(n(rng), n(rng), n(rng));
    bouts.push_back(still(a, 1000, rng, kFreePose));
  }
  return bouts;
}

RecordingBase baseFrom(std::vector<Observation> bouts) {
  RecordingBase base;
  base.label = "wrist.cwa";
  base.hours = 72.0;
  std::vector<Vec3> directions;
  for (const Observation& o : bouts) directions.push_back(o.mean);
  const DeskTopUp top_up = suggestDeskTopUp(directions);
  base.d_efficiency = top_up.d_free_living;
  const std::size_t n = top_up.to_reach ? static_cast<std::size_t>(*top_up.to_reach) : 12;
  for (std::size_t i = 0; i < n && i < top_up.targets.size(); ++i) {
    const int k = top_up.targets[i] - 1;
    if (std::find(base.top_up_targets.begin(), base.top_up_targets.end(), k) ==
        base.top_up_targets.end())
      base.top_up_targets.push_back(k);
  }
  base.bouts = std::move(bouts);
  return base;
}

SessionOptions options() {
  SessionOptions o;
  o.fit.pose_model_error_g = 0.002;
  return o;
}

TEST(RecordingBase, TheBoutsJoinTheFitAndOnlyTheTopUpTargetsAreAskedFor) {
  std::mt19937_64 rng(41);
  RecordingBase base = baseFrom(wristBouts(rng, 80));
  ASSERT_FALSE(base.top_up_targets.empty()) << "a wrist that is never upside down needs desk poses";
  ASSERT_LT(base.top_up_targets.size(), 12u);
  const std::vector<int> top_up = base.top_up_targets;

  Session session(SensorIdentity{}, options());
  session.startFromRecording(base);
  const SessionSnapshot& before = session.snapshot();
  EXPECT_EQ(before.recording_bouts, 80u);
  EXPECT_EQ(before.recording_directions.size(), 80u);
  for (int k = 0; k < kTargetCount; ++k) {
    const bool wanted = std::find(top_up.begin(), top_up.end(), k) != top_up.end();
    EXPECT_EQ(before.target_from_recording[static_cast<std::size_t>(k)], !wanted) << k;
  }
  ASSERT_TRUE(before.next_target.has_value());
  EXPECT_NE(std::find(top_up.begin(), top_up.end(), *before.next_target), top_up.end())
      << "the next target is one the recording does not cover";
  EXPECT_FALSE(before.verdict.good_enough);

  for (int k : top_up)
    ASSERT_TRUE(session.addObservation(still(icosahedronTargets()[k], 200, rng, k)));
  const SessionSnapshot& s = session.snapshot();
  ASSERT_TRUE(s.fit.has_value()) << s.no_fit_reason;
  EXPECT_EQ(s.fit->residuals_g.size(), 80u + top_up.size()) << "bouts and poses in one fit";
  EXPECT_EQ(s.poses.size(), top_up.size());
  EXPECT_EQ(session.fittedObservations().size(), 80u + top_up.size());
  EXPECT_FALSE(s.next_target.has_value()) << "every target is covered or taken";
  for (const std::string& r : s.verdict.reasons)
    EXPECT_EQ(r.find("not captured yet"), std::string::npos) << r;
  // The combined design is better than the bouts alone, and the fit finds the truth.
  EXPECT_GT(s.fit->design.d_efficiency, base.d_efficiency);
  const Params p = s.fit->calibration.toParams(), t = truth().toParams();
  for (int i = 0; i < kParameterCount; ++i)
    EXPECT_LT(std::abs(p[i] - t[i]), 4.0 * s.fit->standard_errors[i] + 1e-4) << "parameter " << i;

  session.forgetRecording();
  EXPECT_EQ(session.snapshot().recording_bouts, 0u);
  EXPECT_EQ(session.snapshot().poses.size(), top_up.size());
}

TEST(RecordingBase, TheBoutsAloneNeedTheDeskAndSaySo) {
  std::mt19937_64 rng(7);
  // Every bout lies flat: the recording cannot tell the x and y scales apart from offsets.
  std::vector<Observation> flat;
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 40; ++i)
    flat.push_back(still(Vec3(0, 0, 1) + 0.05 * Vec3(n(rng), n(rng), 0), 1000, rng, kFreePose));
  Session session(SensorIdentity{}, options());
  session.startFromRecording(baseFrom(flat));
  const SessionSnapshot& s = session.snapshot();
  EXPECT_FALSE(s.verdict.good_enough);
  EXPECT_GE(std::count(s.target_from_recording.begin(), s.target_from_recording.end(), false), 3)
      << "a flat recording leaves most targets to the desk";
  ASSERT_FALSE(s.verdict.reasons.empty());
}

TEST(RecordingBase, AKnockedBoutIsNamedAsARecordingBoutNotAPose) {
  std::mt19937_64 rng(99);
  std::vector<Observation> bouts = wristBouts(rng, 60);
  bouts[17].mean *= 1.06;  // 60 mg off: the wrist was knocked during the bout
  RecordingBase base = baseFrom(bouts);
  Session session(SensorIdentity{}, options());
  session.startFromRecording(base);
  for (int k : base.top_up_targets)
    ASSERT_TRUE(session.addObservation(still(icosahedronTargets()[k], 200, rng, k)));
  const SessionSnapshot& s = session.snapshot();
  ASSERT_TRUE(s.fit.has_value());
  bool named = false;
  for (const std::string& r : s.verdict.reasons) {
    if (r.find("Recording bout 18") != std::string::npos) named = true;
    EXPECT_EQ(r.find("Pose 18 "), std::string::npos) << r;
  }
  EXPECT_TRUE(named) << "the knocked bout is named as a recording bout";
  for (const PoseReport& p : s.poses) EXPECT_FALSE(p.outlier) << "the desk poses are sound";
}

}  // namespace
}  // namespace icocal
