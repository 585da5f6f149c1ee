// The session end to end on simulated tours: auto-capture at the 12 targets, recovery of
// the true S and O within 3 standard errors, coverage before rank 9, retake/undo/clear,
// manual capture, outliers, and rejected samples reported.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <Eigen/Geometry>

#include "core/capture/session.hpp"
#include "core/capture/simulator.hpp"

namespace icocal {
namespace {

SensorIdentity identityOf(const SimulatedSensor& sensor) {
  SensorIdentity id;
  id.input = sensor.units;
  return id;
}

// Plays a whole tour into the session; returns the number of captures.
int play(Session& session, SimulatedTour& tour) {
  Sample s;
  int captures = 0;
  while (tour.next(s)) captures += session.feed(s) ? 1 : 0;
  return captures;
}

class SessionTour : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(SessionTour, CapturesTwelvePosesAndRecoversTheTruthWithinThreeStandardErrors) {
  const std::uint64_t seed = GetParam();
  const auto sensor = SimulatedSensor::adxl345(seed);
  TourOptions options;
  options.seed = seed + 100;
  options.tilt_error_deg = 4.0;
  options.order = {3, 8, 0, 11, 5, 6, 1, 10, 4, 9, 2, 7};  // not the table's order
  // As a person aims: the first nine on the uncalibrated direction (the app calibrates it from
  // the fit at nine poses on), so those lie off their targets by the sensor's errors.
  options.aim_uncalibrated_first = 9;
  SimulatedTour tour(sensor, options);
  Session session(identityOf(sensor));
  EXPECT_EQ(play(session, tour), 12);
  const SessionSnapshot snap = session.snapshot();  // a plain copy, as the GUI takes it
  ASSERT_EQ(snap.poses.size(), 12u);
  for (std::size_t k = 0; k < 12; ++k) {
    EXPECT_EQ(snap.poses[k].observation.target, options.order[k]);
    EXPECT_LT(snap.poses[k].target_angle_deg, k < 9 ? 20.0 : 5.0) << k;
    EXPECT_FALSE(snap.poses[k].outlier) << k;
    EXPECT_TRUE(std::isfinite(snap.poses[k].loo_residual_mg));
  }
  for (bool c : snap.target_captured) EXPECT_TRUE(c);
  EXPECT_DOUBLE_EQ(snap.coverage, 1.0);
  EXPECT_EQ(snap.rank, 9);
  ASSERT_TRUE(snap.fit.has_value()) << snap.no_fit_reason;
  EXPECT_EQ(snap.fit->method, FitMethod::kGeometric);
  const Params truth = sensor.truth.toParams();
  const Params estimate = snap.fit->calibration.toParams();
  for (int k = 0; k < kParameterCount; ++k) {
    const double se = snap.fit->standard_errors[k];
    EXPECT_GT(se, 0.0);
    EXPECT_LT(std::abs(estimate[k] - truth[k]), 3.0 * se)
        << kParameterNames[k] << " seed " << seed << ": " << estimate[k] << " vs " << truth[k]
        << " ± " << se;
  }
  EXPECT_GT(snap.fit->design.d_efficiency, 0.95);
  EXPECT_LT(snap.residual_rms_mg, 1.5);
  EXPECT_TRUE(snap.verdict.good_enough);
  ASSERT_FALSE(snap.verdict.reasons.empty());
  EXPECT_FALSE(snap.next_target.has_value());  // all 12 taken
  EXPECT_EQ(snap.samples.rejected.total(), 0u);
  EXPECT_TRUE(snap.live_calibrated);
  EXPECT_LT(snap.nearest_angle_deg, 4.5);
  EXPECT_EQ(snap.nearest_target, options.order.back());
}

INSTANTIATE_TEST_SUITE_P(Seeds, SessionTour, ::testing::Values(1, 2, 3, 4, 5, 6));

TEST(Session, BeforeRankNineOnlyCoverageAndTheTargetsStillNeeded) {
  const auto sensor = SimulatedSensor::adxl345(7);
  TourOptions options;
  options.aim_uncalibrated_first = 9;  // as a person aims before the app knows the offsets
  options.order = {0, 1, 2, 3, 4};
  SimulatedTour tour(sensor, options);
  Session session(identityOf(sensor));
  EXPECT_FALSE(session.snapshot().verdict.good_enough);
  EXPECT_EQ(session.snapshot().rank, 0);
  EXPECT_EQ(play(session, tour), 5);
  const SessionSnapshot& snap = session.snapshot();
  EXPECT_EQ(snap.rank, 5);
  EXPECT_FALSE(snap.fit.has_value());
  EXPECT_FALSE(snap.no_fit_reason.empty());
  EXPECT_NEAR(snap.coverage, 5.0 / 12.0, 1e-12);
  EXPECT_EQ(snap.targets_needed.size(), 4u);  // 9 − 5
  for (int k : snap.targets_needed) EXPECT_FALSE(snap.target_captured[static_cast<std::size_t>(k)]);
  ASSERT_TRUE(snap.next_target.has_value());
  EXPECT_FALSE(snap.target_captured[static_cast<std::size_t>(*snap.next_target)]);
  EXPECT_FALSE(snap.verdict.good_enough);
  EXPECT_GE(snap.verdict.reasons.size(), 2u);
  for (const PoseReport& p : snap.poses) EXPECT_TRUE(std::isnan(p.residual_mg));
  EXPECT_FALSE(snap.live_calibrated);
}

TEST(Session, NinePosesFitExactlyAndAreNotJudgedGoodEnough) {
  // Nine poses for nine parameters: the fit goes through every pose, so its residual checks
  // nothing, and the verdict asks for another pose. Whichever nine, even rank-9 ones.
  const auto sensor = SimulatedSensor::adxl345(3);
  TourOptions options;
  options.aim_uncalibrated_first = 9;  // as a person aims before the fit
  options.order = {0, 1, 2, 3, 4, 5, 6, 7, 8};
  SimulatedTour tour(sensor, options);
  SessionOptions all_nine;
  all_nine.fit.held = kFitAll;
  Session session(identityOf(sensor), all_nine);
  ASSERT_EQ(play(session, tour), 9);
  const SessionSnapshot& snap = session.snapshot();
  ASSERT_TRUE(snap.fit.has_value()) << snap.no_fit_reason;
  EXPECT_EQ(snap.fit->dof, 0);
  EXPECT_LT(snap.residual_rms_mg, 1e-3);
  EXPECT_FALSE(snap.verdict.good_enough);
  EXPECT_FALSE(snap.outlier_test.tested);
  bool asks_for_a_pose = false;
  for (const std::string& r : snap.verdict.reasons)
    asks_for_a_pose =
        asks_for_a_pose || r.find("capture 1 more pose to check for outliers") != std::string::npos;
  EXPECT_TRUE(asks_for_a_pose);
  // Left to choose, the session sees that these nine hardly determine one cross-axis term
  // (the first nine targets of Table 2 are rank 8 when held exactly) and holds it.
  SimulatedTour again(sensor, options);
  Session chosen(identityOf(sensor));
  ASSERT_EQ(play(chosen, again), 9);
  const SessionSnapshot& sub = chosen.snapshot();
  ASSERT_TRUE(sub.fit.has_value()) << sub.no_fit_reason;
  EXPECT_EQ(sub.fit->model, "symmetric-9-held-1");
  EXPECT_FALSE(sub.verdict.good_enough);
  ASSERT_FALSE(sub.verdict.reasons.empty());
  EXPECT_NE(sub.verdict.reasons[0].find("Targets 10, 11, 12 are not captured yet"),
            std::string::npos)
      << sub.verdict.reasons[0];
  bool not_calibrated = false;
  for (const std::string& r : sub.verdict.reasons)
    not_calibrated = not_calibrated || r.find("Cross-axis terms not calibrated") == 0;
  EXPECT_TRUE(not_calibrated);
}

TEST(Session, ATargetIsCapturedOnceUntilRetakenAndUndoAndClearWork) {
  const auto sensor = SimulatedSensor::adxl345(8);
  TourOptions options;
  options.aim_uncalibrated_first = 9;  // as a person aims before the app knows the offsets
  options.order = {3, 5, 3};
  options.seed = 9;
  SimulatedTour tour(sensor, options);
  Session session(identityOf(sensor));
  EXPECT_EQ(play(session, tour), 2);  // the second visit of target 3 is not taken
  EXPECT_EQ(session.snapshot().capture_hint,
            "target 4 is already captured: retake it to replace it.");
  const Observation first = session.observations()[0];
  ASSERT_TRUE(session.retake(3));
  EXPECT_EQ(session.observations().size(), 1u);
  EXPECT_FALSE(session.snapshot().target_captured[3]);
  EXPECT_FALSE(session.retake(3));  // nothing to retake any more
  EXPECT_FALSE(session.retake(12));

  // Hold target 3 again: captured anew (a different hold, a different mean).
  options.order = {3};
  SimulatedTour again(sensor, options);
  EXPECT_EQ(play(session, again), 1);
  ASSERT_EQ(session.observations().size(), 2u);
  EXPECT_EQ(session.observations()[1].target, 3);
  EXPECT_NE(session.observations()[1].mean, first.mean);

  const std::uint64_t revision = session.snapshot().revision;
  ASSERT_TRUE(session.undo());
  EXPECT_GT(session.snapshot().revision, revision);
  EXPECT_EQ(session.observations().size(), 1u);
  EXPECT_EQ(session.observations()[0].target, 5);
  ASSERT_TRUE(session.clear());
  EXPECT_TRUE(session.observations().empty());
  EXPECT_FALSE(session.undo());
}

// Where a person holds the sensor when the app shows its direction at `shown`: before the fit
// and the aim the app can only show the uncalibrated direction, and a person aligns what the
// screen shows, not what is true.
Vec3 heldWhereShown(const Calibration& truth, const Vec3& shown) {
  return specificForceReadingAlong(truth, shown);
}

// Feeds `seconds` of the sensor held still at true direction d; returns the captures.
int hold(Session& session, const SimulatedSensor& sensor, const Vec3& d, double seconds, double& t,
         std::mt19937_64& rng) {
  int captures = 0;
  for (int k = 0; k < static_cast<int>(seconds * 100); ++k, t += 0.01)
    captures += session.feed(sensor.read(d, t, rng)) ? 1 : 0;
  return captures;
}

// Turns the sensor from a to b over `seconds` (true directions); returns the captures.
int turn(Session& session, const SimulatedSensor& sensor, const Vec3& a, const Vec3& b,
         double seconds, double& t, std::mt19937_64& rng) {
  int captures = 0;
  const int n = static_cast<int>(seconds * 100);
  for (int k = 0; k < n; ++k, t += 0.01) {
    const double u = static_cast<double>(k) / n;
    captures += session.feed(sensor.read((a * (1 - u) + b * u).normalized(), t, rng)) ? 1 : 0;
  }
  return captures;
}

// Issue 22: Space captured a free pose wherever the sensor was, so a pose far from a target
// became a free pose by accident. Space now captures at a target only; F (captureFree) takes a
// free pose, by itself.
TEST(Session, ManualCaptureIsAtATargetAndAFreePoseOnlyByItsOwnKey) {
  const auto sensor = SimulatedSensor::adxl345(10);
  SessionOptions so;
  so.mode = CaptureMode::kManual;
  Session session(identityOf(sensor), so);
  std::mt19937_64 rng(1);
  EXPECT_FALSE(session.captureNow());  // not still yet: refused with the reason
  // Hold at a face centre of the icosahedron (37.4° from the nearest target).
  double t = 0.0;
  const Vec3 face = heldWhereShown(sensor.truth, Vec3::Ones().normalized());
  EXPECT_EQ(hold(session, sensor, face, 3.0, t, rng), 0);
  EXPECT_TRUE(session.observations().empty());  // manual: nothing taken by itself
  EXPECT_NE(session.snapshot().capture_hint.find("Not at a target"), std::string::npos);
  auto refused = session.captureNow();
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("Not at a target"), std::string::npos);
  EXPECT_NE(refused.error().message.find("press F"), std::string::npos);
  auto free_pose = session.captureFree();
  ASSERT_TRUE(free_pose) << free_pose.error().message;
  EXPECT_EQ(session.observations()[0].target, kFreePose);
  EXPECT_FALSE(session.captureFree());  // the same hold twice: refused
  EXPECT_FALSE(session.captureNow());
  // Move to target 6 and hold: captured as that target.
  const Vec3 target = heldWhereShown(sensor.truth, icosahedronTargets()[6]);
  turn(session, sensor, face, target, 1.0, t, rng);
  auto moving = session.captureNow();
  ASSERT_FALSE(moving);
  EXPECT_NE(moving.error().message.find("still"), std::string::npos);
  hold(session, sensor, target, 3.0, t, rng);
  ASSERT_TRUE(session.captureNow());
  EXPECT_EQ(session.observations()[1].target, 6);
}

// Issue 22: a pose 15° off its target was captured as that target (the tolerance was 25° until
// the fit), and seconds after Start the sensor lying where it was put down was captured. One
// tolerance (10°) from the first pose on, and nothing captured before the sensor is turned.
TEST(Session, AutoCaptureOnlyWithinTheToleranceAndOnlyOnceTheSensorWasTurned) {
  const auto sensor = SimulatedSensor::adxl345(12);
  Session session(identityOf(sensor));
  std::mt19937_64 rng(5);
  double t = 0.0;
  const Vec3 at2 = heldWhereShown(sensor.truth, icosahedronTargets()[2]);
  // Resting at target 3 from the start: not captured, and the screen says why.
  EXPECT_EQ(hold(session, sensor, at2, 6.0, t, rng), 0);
  EXPECT_TRUE(session.snapshot().awaiting_turn);
  EXPECT_NE(session.snapshot().capture_hint.find("Waiting for a turn"), std::string::npos);
  // 15° off target 3 (a turn of 15°, so auto-capture is armed): not captured.
  const Vec3 axis = icosahedronTargets()[2].unitOrthogonal();
  const auto off = [&](double deg) {
    const Vec3 shown =
        Eigen::AngleAxisd(deg * std::numbers::pi / 180, axis) * icosahedronTargets()[2];
    return heldWhereShown(sensor.truth, shown);
  };
  turn(session, sensor, at2, off(15), 1.0, t, rng);
  EXPECT_EQ(hold(session, sensor, off(15), 4.0, t, rng), 0);
  EXPECT_FALSE(session.snapshot().awaiting_turn);
  EXPECT_NEAR(session.snapshot().nearest_angle_deg, 15.0, 1.0);
  EXPECT_FALSE(session.snapshot().within_tolerance);
  // 8° off: captured as target 3.
  turn(session, sensor, off(15), off(8), 0.5, t, rng);
  EXPECT_EQ(hold(session, sensor, off(8), 4.0, t, rng), 1);
  ASSERT_EQ(session.observations().size(), 1u);
  EXPECT_EQ(session.observations()[0].target, 2);
}

// Issue 22: Undo at the target re-captured the same hold 0.3 s later ("Removed the last pose",
// then 12/12 again). Space after an undo still captures the hold (the user asks for it).
TEST(Session, AHoldWhosePoseWasUndoneIsTakenAgainOnlyAfterATurnOrBySpace) {
  const auto sensor = SimulatedSensor::adxl345(11);
  Session session(identityOf(sensor));
  std::mt19937_64 rng(3);
  double t = 0.0;
  const Vec3 flat = Vec3::UnitZ();
  const Vec3 target = heldWhereShown(sensor.truth, icosahedronTargets()[4]);
  hold(session, sensor, flat, 1.0, t, rng);
  turn(session, sensor, flat, target, 1.0, t, rng);
  EXPECT_EQ(hold(session, sensor, target, 3.0, t, rng), 1);
  ASSERT_TRUE(session.undo());
  EXPECT_EQ(hold(session, sensor, target, 5.0, t, rng), 0);  // not taken again by itself
  EXPECT_TRUE(session.snapshot().awaiting_turn);
  auto again = session.captureNow();  // Space: the hold goes on, its pose is gone
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_EQ(session.observations()[0].target, 4);
  ASSERT_TRUE(session.undo());
  // Turned away by 20° and back: captured by itself again.
  const Vec3 away = heldWhereShown(
      sensor.truth,
      Eigen::AngleAxisd(0.35, icosahedronTargets()[4].unitOrthogonal()) * icosahedronTargets()[4]);
  turn(session, sensor, target, away, 0.5, t, rng);
  turn(session, sensor, away, target, 0.5, t, rng);
  EXPECT_EQ(hold(session, sensor, target, 4.0, t, rng), 1);
  ASSERT_EQ(session.observations().size(), 1u);

  // Manual: retake and clear free the hold for Space.
  session.setMode(CaptureMode::kManual);
  EXPECT_FALSE(session.captureNow());  // the same hold twice: refused
  ASSERT_TRUE(session.retake(4));
  ASSERT_TRUE(session.captureNow());
  ASSERT_TRUE(session.clear());
  ASSERT_TRUE(session.captureNow());
}

TEST(Session, AnOutlierPoseIsFlaggedAndBlocksTheVerdict) {
  const auto sensor = SimulatedSensor::adxl345(11);
  TourOptions options;
  options.aim_uncalibrated_first = 9;  // as a person aims before the app knows the offsets
  options.seed = 12;
  options.order = {3, 8, 0, 11, 5, 6, 1, 10, 4, 9, 2, 7};  // spread out, as the app asks
  SimulatedTour tour(sensor, options);
  Session session(identityOf(sensor));
  ASSERT_EQ(play(session, tour), 12);
  ASSERT_TRUE(session.snapshot().verdict.good_enough) << session.snapshot().verdict.reasons[0];
  // A 13th pose whose reading is 3 % too long (the sensor was knocked during the hold).
  std::mt19937_64 rng(2);
  Observation bad;
  const Vec3 direction = Vec3(0.3, 0.3, 0.9).normalized();
  bad.mean = sensor.idealReading(direction) * 1.03;
  bad.covariance = Mat3::Identity() * 1e-7;
  bad.samples = 200;
  ASSERT_TRUE(session.addObservation(bad));
  const SessionSnapshot& snap = session.snapshot();
  ASSERT_EQ(snap.poses.size(), 13u);
  EXPECT_TRUE(snap.poses.back().outlier);
  EXPECT_GT(std::abs(snap.poses.back().loo_residual_mg), 20.0);
  for (std::size_t k = 0; k < 12; ++k) EXPECT_FALSE(snap.poses[k].outlier) << k;
  EXPECT_FALSE(snap.verdict.good_enough);
  bool named = false;
  for (const std::string& r : snap.verdict.reasons)
    named = named || r.find("Pose 13") != std::string::npos;
  EXPECT_TRUE(named);
}

TEST(Session, MotionASaturatedBurstAndNanRowsAreRejectedWithCounts) {
  const auto sensor = SimulatedSensor::adxl345(13);
  TourOptions options;
  options.aim_uncalibrated_first = 9;  // as a person aims before the app knows the offsets
  options.seed = 14;
  options.dropout_probability = 0.002;
  SimulatedTour tour(sensor, options);
  Session session(identityOf(sensor));
  std::mt19937_64 rng(3);
  Sample s;
  int captures = 0, saturated = 0, nan_rows = 0;
  while (tour.next(s)) {
    // Half-way through the third move: a knock (8 samples beyond ±2 g) and 5 NaN rows.
    if (s.t > 11.0 && s.t < 11.08) {
      s = sensor.read(Vec3(0.0, 3.0, 0.0), s.t, rng);
      ++saturated;
    } else if (s.t > 11.2 && s.t < 11.25) {
      s.axes[0] = std::numeric_limits<double>::quiet_NaN();
      ++nan_rows;
    }
    captures += session.feed(s) ? 1 : 0;
  }
  EXPECT_EQ(captures, 12);
  const SessionSnapshot& snap = session.snapshot();
  EXPECT_EQ(snap.samples.rejected.saturated, static_cast<std::uint64_t>(saturated));
  EXPECT_EQ(snap.samples.rejected.non_finite, static_cast<std::uint64_t>(nan_rows));
  EXPECT_GE(snap.samples.rejected.gaps, 1u);
  EXPECT_EQ(snap.samples.received, snap.samples.accepted + snap.samples.rejected.saturated +
                                       snap.samples.rejected.non_finite);
  EXPECT_TRUE(snap.verdict.good_enough) << snap.verdict.reasons[0];
}

TEST(Session, ObservationsFromElsewhereAreChecked) {
  Session session;
  Observation o;
  o.mean = Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 1);
  EXPECT_FALSE(session.addObservation(o));
  o.mean = Vec3::UnitZ();
  o.target = 14;
  EXPECT_FALSE(session.addObservation(o));
  o.target = 2;
  EXPECT_TRUE(session.addObservation(o));
  EXPECT_FALSE(session.addObservation(o));  // target 2 twice
}

TEST(Session, PosesFarFromTheirTargetsLowerTheDesignAndAreNamed) {
  // Every pose 20° off its target (added from elsewhere, as a recording's poses are): the design
  // is worse and the verdict says which targets to retake.
  const auto sensor = SimulatedSensor::adxl345(15);
  Session session(identityOf(sensor));
  const auto& targets = icosahedronTargets();
  double t = 0.0;
  for (int k = 0; k < kTargetCount; ++k) {
    const Vec3 x = targets[static_cast<std::size_t>(k)];
    const Vec3 axis = x.cross(k % 2 ? Vec3::UnitX() : Vec3::UnitY()).normalized();
    const Vec3 off = Eigen::AngleAxisd(20.0 * std::numbers::pi / 180.0, axis) * x;
    Observation o;
    o.mean = sensor.idealReading(off);
    o.covariance = Mat3::Identity() * 1e-7;
    o.samples = 200;
    o.t_start = t;
    o.t_end = t + 2.0;
    o.target = k;
    t += 5.0;
    ASSERT_TRUE(session.addObservation(o));
  }
  const SessionSnapshot& snap = session.snapshot();
  ASSERT_TRUE(snap.fit.has_value());
  EXPECT_LT(snap.fit->design.d_efficiency, session.options().verdict.min_d_efficiency)
      << snap.fit->design.d_efficiency;
  for (const PoseReport& p : snap.poses) EXPECT_NEAR(p.target_angle_deg, 20.0, 0.5);
  EXPECT_FALSE(snap.verdict.good_enough);
  ASSERT_FALSE(snap.verdict.reasons.empty());
  EXPECT_NE(snap.verdict.reasons[0].find("retake the poses far from their target"),
            std::string::npos)
      << snap.verdict.reasons[0];
  // Named by target number (issue 22: pose indices shifted when a pose was removed, while the
  // pose list shows target numbers).
  EXPECT_NE(snap.verdict.reasons[0].find("target 5 (20° off)"), std::string::npos)
      << snap.verdict.reasons[0];
  ASSERT_TRUE(session.retake(1));  // the second pose: the ones after it move up a place
  const SessionSnapshot& after = session.snapshot();
  std::string all;
  for (const std::string& r : after.verdict.reasons) all += r + "\n";
  EXPECT_NE(all.find("target 5 (20° off)"), std::string::npos) << all;
  EXPECT_EQ(all.find("target 2 (20° off)"), std::string::npos) << all;
}

}  // namespace
}  // namespace icocal
