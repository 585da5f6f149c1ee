#include "ui/scene/turn_guide.hpp"

#include <cmath>

#include "ui/scene/geometry.hpp"

namespace icocal::ui {

namespace {

// Gravity in the body after the world rotation `turn` of the body at `pose`.
Vec3 gravityAfter(const Eigen::Quaterniond& turn, const Eigen::Quaterniond& pose) {
  return (turn * pose).inverse() * Vec3::UnitZ();
}

}  // namespace

TurnGuide turnGuide(const Eigen::Quaterniond& pose, const Vec3& target, const ViewPoint& centre,
                    double radius, const Mat3& world_to_camera) {
  TurnGuide g;
  g.angle_deg = angleBetweenDeg(pose.inverse() * Vec3::UnitZ(), target);
  g.from = centre;
  g.to = centre;
  g.after_deg = g.angle_deg;
  if (!(radius > 0.0)) return g;
  const auto tryDrop = [&](double x, double y) {
    const ViewPoint to{x, y};
    const Eigen::Quaterniond turn = arcballRotation(centre, to, centre, radius, world_to_camera);
    const double after = angleBetweenDeg(gravityAfter(turn, pose), target);
    if (after < g.after_deg) g.after_deg = after, g.to = to;
  };
  // A coarse grid over the ball (and a little beyond: the rim rolls about the viewing axis),
  // then finer ones around the best point.
  const int n = 24;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      tryDrop(centre.x + 1.2 * radius * i / n, centre.y + 1.2 * radius * j / n);
  for (double step = 1.2 * radius / n; step > 0.25; step *= 0.5) {
    const ViewPoint best = g.to;
    for (int i = -2; i <= 2; ++i)
      for (int j = -2; j <= 2; ++j) tryDrop(best.x + step * i * 0.5, best.y + step * j * 0.5);
  }
  return g;
}

Eigen::Quaterniond ghostPose(const Eigen::Quaterniond& pose, const Vec3& target) {
  const Vec3 gravity = pose.inverse() * Vec3::UnitZ();
  // Body-frame turn R with R⁻¹ gravity = target: the ghost's gravity is the target.
  const Eigen::Quaterniond r = Eigen::Quaterniond::FromTwoVectors(target, gravity);
  return (pose * r).normalized();
}

}  // namespace icocal::ui
