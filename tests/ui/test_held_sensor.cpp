// The simulated sensor in the user's hand: the arcball a drag turns it with, key turns, and
// the hand's tremor (small enough to be still, large enough to be there).
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/capture/simulator.hpp"
#include "core/capture/stillness.hpp"
#include "ui/scene/geometry.hpp"
#include "ui/scene/held_sensor.hpp"

namespace icocal::ui {
namespace {

double angleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b) * 180.0 / M_PI;
}

TEST(Arcball, FromTheCentreToTheRimIsAHalfTurnAboutTheAxisAcrossTheDrag) {
  const Mat3 camera = Mat3::Identity();  // camera axes = world axes
  const auto q = arcballRotation({100, 100}, {150, 100}, {100, 100}, 50, camera);
  EXPECT_NEAR(std::abs(q.w()), 0.0, 1e-9);                     // 180°
  EXPECT_NEAR(std::abs(q.vec().normalized().y()), 1.0, 1e-9);  // about the screen's vertical
  // A quarter of the way: sin(θ/2) = 0.25 on the ball, θ = 2·asin… as Shoemake's ball gives.
  const auto r = arcballRotation({100, 100}, {100, 75}, {100, 100}, 50, camera);
  const double angle = 2 * std::acos(std::clamp(r.w(), -1.0, 1.0)) * 180 / M_PI;
  EXPECT_NEAR(angle, 2 * std::asin(0.5) * 180 / M_PI, 1e-9);
  EXPECT_NEAR(std::abs(r.vec().normalized().x()), 1.0, 1e-9);  // up the screen: about x
  EXPECT_LT(r.vec().x(), 0.0);  // the near side goes up: about −x (y up, z to the viewer)
}

TEST(Arcball, InTheWorldFrameOfARotatedCamera) {
  const Mat3 camera = lookAtRotation(Vec3(0, -6.2, 2.6), Vec3::Zero());
  // The camera's right axis is the world's +x: a vertical drag turns about world x.
  const auto q = arcballRotation({0, 0}, {0, -20}, {0, 0}, 100, camera);
  const Vec3 axis = q.vec().normalized();
  EXPECT_NEAR(std::abs(axis.x()), 1.0, 1e-9);
}

TEST(HeldSensor, TurnsTheShownPoseSoTheDragMovesWhatTheUserSees) {
  HeldSensor h;
  EXPECT_NEAR((h.gravityBody() - Vec3::UnitZ()).norm(), 0.0, 1e-12);
  // 30° about world x: gravity in the body tilts by 30°.
  h.turn(Eigen::Quaterniond(Eigen::AngleAxisd(30 * M_PI / 180, Vec3::UnitX())));
  EXPECT_NEAR(angleBetweenDeg(h.gravityBody(), Vec3::UnitZ()), 30.0, 1e-9);
  // A turn about the vertical changes nothing an accelerometer feels.
  const Vec3 before = h.gravityBody();
  h.turn(Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Vec3::UnitZ())));
  EXPECT_NEAR((h.gravityBody() - before).norm(), 0.0, 1e-9);
  // Key turns: 1° a press.
  const Mat3 camera = lookAtRotation(Vec3(0, -6.2, 2.6), Vec3::Zero());
  for (TurnKey k : {TurnKey::kLeft, TurnKey::kRight, TurnKey::kUp, TurnKey::kDown}) {
    HeldSensor g = h;
    g.turn(keyTurn(k, 1.0, camera));
    const double moved = angleBetweenDeg(g.gravityBody(), h.gravityBody());
    EXPECT_GT(moved, 0.3) << static_cast<int>(k);
    EXPECT_LE(moved, 1.0 + 1e-9) << static_cast<int>(k);
  }
}

TEST(HeldSensor, TheTremorIsThereAndTheSensorStillReadsAsStill) {
  HeldSensor h;
  h.turn(Eigen::Quaterniond(Eigen::AngleAxisd(60 * M_PI / 180, Vec3::UnitY())));
  double largest = 0.0, smallest = 1e9;
  for (int i = 0; i < 1000; ++i) {
    const double a = angleDeg(h.at(i * 0.01), h.hand());
    largest = std::max(largest, a);
    smallest = std::min(smallest, a);
  }
  EXPECT_GT(largest, 0.05);  // a hand is never perfectly still…
  EXPECT_LT(largest, 0.6);   // …but a hand resting a sensor on a desk moves it very little
  // The stillness detector, fed the simulated ADXL345's noisy reading of the trembling hand at
  // 100 Hz, finds the hold still within its hold time.
  const SimulatedSensor sensor = SimulatedSensor::adxl345(3);
  std::mt19937_64 rng(5);
  StillnessDetector detector({}, sensor.units);
  bool still = false;
  for (int i = 0; i < 400 && !still; ++i) {
    const double t = i * 0.01;
    detector.push(sensor.read(h.at(t).inverse() * Vec3::UnitZ(), t, rng));
    still = detector.status().state == StillState::kStill;
  }
  EXPECT_TRUE(still);
}

}  // namespace
}  // namespace icocal::ui
