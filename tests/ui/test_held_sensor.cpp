// The simulated sensor in the user's hand: the arcball a drag turns it with, key turns, and
// the hand's tremor (small enough to be still, large enough to be there).
#include <algorithm>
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

double turnDeg(const Eigen::Quaterniond& q) {
  return 2 * std::acos(std::clamp(std::abs(q.w()), 0.0, 1.0)) * 180 / M_PI;
}

TEST(Arcball, FromTheCentreToTheRimIsAQuarterTurnAboutTheAxisAcrossTheDrag) {
  const Mat3 camera = Mat3::Identity();  // camera axes = world axes
  const auto q = arcballRotation({100, 100}, {150, 100}, {100, 100}, 50, camera);
  EXPECT_NEAR(turnDeg(q), 90.0, 1e-9);
  EXPECT_NEAR(std::abs(q.vec().normalized().y()), 1.0, 1e-9);  // about the screen's vertical
  // Half way up: asin(0.5) = 30°, about the screen's horizontal, the near side going up.
  const auto r = arcballRotation({100, 100}, {100, 75}, {100, 100}, 50, camera);
  EXPECT_NEAR(turnDeg(r), 30.0, 1e-9);
  EXPECT_NEAR(std::abs(r.vec().normalized().x()), 1.0, 1e-9);  // up the screen: about x
  EXPECT_LT(r.vec().x(), 0.0);  // the near side goes up: about −x (y up, z to the viewer)
}

// Issue 22: a 50 px drag turned the sensor about 104°, 52 px about 129°. Now the point grabbed
// stays under the pointer, so a drag turns by what it moves on the ball, never twice that.
TEST(Arcball, ThePointGrabbedStaysUnderThePointer) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.3, 1.3);
  const Mat3 camera = Mat3::Identity();
  const double radius = 120;
  const ViewPoint centre{400, 300};
  auto onBall = [&](const ViewPoint& p) {
    const double x = (p.x - centre.x) / radius, y = -(p.y - centre.y) / radius;
    const double r2 = x * x + y * y;
    return r2 >= 1 ? Vec3(x, y, 0) / std::sqrt(r2) : Vec3(x, y, std::sqrt(1 - r2));
  };
  for (int i = 0; i < 200; ++i) {
    const ViewPoint a{centre.x + u(rng) * radius, centre.y + u(rng) * radius};
    const ViewPoint b{centre.x + u(rng) * radius, centre.y + u(rng) * radius};
    const auto q = arcballRotation(a, b, centre, radius, camera);
    EXPECT_NEAR((q * onBall(a) - onBall(b)).norm(), 0.0, 1e-9) << i;
    // A drag of d pixels from the centre turns by asin(d / radius), whatever its direction.
    const double d = std::min(std::hypot(b.x - centre.x, b.y - centre.y), radius);
    const auto c = arcballRotation(centre, b, centre, radius, camera);
    EXPECT_NEAR(turnDeg(c), std::asin(d / radius) * 180 / M_PI, 1e-7) << i;
  }
}

// The same drag turns the sensor the same way on screen whatever its pose: ten upward drags of
// 20 px from the centre tilt it by ten times one drag's angle about the same axis (before, the
// picture's pose was rebuilt from gravity after every turn, and an upward drag raised an axis
// one time and lowered it the next).
TEST(HeldSensor, RepeatedDragsAddUpAboutTheSameAxis) {
  const Mat3 camera = lookAtRotation(Vec3(0, -6.2, 2.6), Vec3::Zero());
  HeldSensor h;
  const Eigen::Quaterniond start = h.hand();
  const auto one = arcballRotation({0, 0}, {0, -20}, {0, 0}, 100, camera);
  for (int i = 0; i < 10; ++i) h.turn(one);
  const Eigen::Quaterniond total = h.hand() * start.inverse();
  EXPECT_NEAR(turnDeg(total), 10 * turnDeg(one), 1e-6);
  EXPECT_NEAR(std::abs(total.vec().normalized().dot(one.vec().normalized())), 1.0, 1e-9);
}

TEST(Arcball, InTheWorldFrameOfARotatedCamera) {
  const Mat3 camera = lookAtRotation(Vec3(0, -6.2, 2.6), Vec3::Zero());
  // The camera's right axis is the world's +x: a vertical drag turns about world x.
  const auto q = arcballRotation({0, 0}, {0, -20}, {0, 0}, 100, camera);
  const Vec3 axis = q.vec().normalized();
  EXPECT_NEAR(std::abs(axis.x()), 1.0, 1e-9);
}

TEST(HeldSensor, TurnsThePoseSoTheDragMovesWhatTheUserSees) {
  HeldSensor h;
  EXPECT_NEAR((h.gravityBody() - Vec3::UnitZ()).norm(), 0.0, 1e-12);
  // 30° about world x: gravity in the body tilts by 30°.
  h.turn(Eigen::Quaterniond(Eigen::AngleAxisd(30 * M_PI / 180, Vec3::UnitX())));
  EXPECT_NEAR(angleBetweenDeg(h.gravityBody(), Vec3::UnitZ()), 30.0, 1e-9);
  // A turn about the vertical changes nothing an accelerometer feels.
  const Vec3 before = h.gravityBody();
  h.turn(Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Vec3::UnitZ())));
  EXPECT_NEAR((h.gravityBody() - before).norm(), 0.0, 1e-9);
  // Key turns: kFineKeyStepDeg (1°) a press.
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
