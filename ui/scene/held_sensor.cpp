#include "ui/scene/held_sensor.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "ui/scene/geometry.hpp"

namespace icocal::ui {

namespace {

constexpr double kDeg = M_PI / 180.0;

/// A point on the arcball (camera coordinates) for a view point; outside the ball, the rim.
Vec3 ballPoint(const ViewPoint& p, const ViewPoint& centre, double radius) {
  const double x = (p.x - centre.x) / radius;
  const double y = -(p.y - centre.y) / radius;
  const double r2 = x * x + y * y;
  if (r2 >= 1.0) {
    const double r = std::sqrt(r2);
    return Vec3(x / r, y / r, 0.0);
  }
  return Vec3(x, y, std::sqrt(1.0 - r2));
}

}  // namespace

HeldSensor::HeldSensor(const TremorOptions& tremor) : tremor_(tremor) {
  std::mt19937_64 rng(tremor.seed);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI);
  std::uniform_real_distribution<double> tremor_hz(8.0, 12.0), sway_hz(0.2, 0.5);
  for (std::size_t i = 0; i < phase_.size(); ++i) {
    phase_[i] = phase(rng);
    hz_[i] = (i % 4) < 2 ? tremor_hz(rng) : sway_hz(rng);
  }
}

void HeldSensor::turn(const Eigen::Quaterniond& world_rotation) {
  hand_ = (world_rotation * hand_).normalized();
}

Eigen::Quaterniond HeldSensor::at(double t) const {
  Vec3 angles = Vec3::Zero();  // small rotation about world x, y, z (rad)
  for (int axis = 0; axis < 3; ++axis) {
    for (int k = 0; k < 4; ++k) {
      const std::size_t i = static_cast<std::size_t>(axis * 4 + k);
      const double amplitude = (k < 2 ? tremor_.tremor_deg : tremor_.sway_deg) * kDeg;
      angles[axis] += amplitude * std::sin(2.0 * M_PI * hz_[i] * t + phase_[i]);
    }
  }
  const double angle = angles.norm();
  if (!(angle > 0.0)) return hand_;
  return (Eigen::Quaterniond(Eigen::AngleAxisd(angle, angles / angle)) * hand_).normalized();
}

Eigen::Quaterniond arcballRotation(const ViewPoint& from, const ViewPoint& to,
                                   const ViewPoint& centre, double radius,
                                   const Mat3& world_to_camera) {
  if (!(radius > 0.0)) return Eigen::Quaterniond::Identity();
  const Vec3 a = ballPoint(from, centre, radius), b = ballPoint(to, centre, radius);
  // The rotation by the arc from a to b about a×b: the point grabbed stays under the pointer.
  const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(a, b);
  if (!q.coeffs().allFinite()) return Eigen::Quaterniond::Identity();
  // From camera coordinates to the world: R_wc q R_cw.
  const Eigen::Quaterniond cam(world_to_camera);
  return (cam.inverse() * q * cam).normalized();
}

Mat3 lookAtRotation(const Vec3& eye, const Vec3& target) {
  const Vec3 back = (eye - target).normalized();  // camera +z points to the viewer
  Vec3 right = Vec3::UnitZ().cross(back);
  if (right.norm() < 1e-9) right = Vec3::UnitX();
  right.normalize();
  const Vec3 up = back.cross(right);
  Mat3 r;
  r.row(0) = right.transpose();
  r.row(1) = up.transpose();
  r.row(2) = back.transpose();
  return r;
}

Eigen::Quaterniond keyTurn(TurnKey key, double step_deg, const Mat3& world_to_camera) {
  Vec3 axis_camera = Vec3::UnitY();
  double sign = 1.0;
  switch (key) {
    case TurnKey::kLeft:  // roll in the picture, counter-clockwise
      axis_camera = Vec3::UnitZ(), sign = 1.0;
      break;
    case TurnKey::kRight:
      axis_camera = Vec3::UnitZ(), sign = -1.0;
      break;
    case TurnKey::kUp:  // tilt the near edge up
      axis_camera = Vec3::UnitX(), sign = -1.0;
      break;
    case TurnKey::kDown:
      axis_camera = Vec3::UnitX(), sign = 1.0;
      break;
    case TurnKey::kPageUp:  // turn about the picture's vertical
      axis_camera = Vec3::UnitY(), sign = -1.0;
      break;
    case TurnKey::kPageDown:
      axis_camera = Vec3::UnitY(), sign = 1.0;
      break;
  }
  const Vec3 axis_world = world_to_camera.transpose() * axis_camera;
  return Eigen::Quaterniond(Eigen::AngleAxisd(sign * step_deg * kDeg, axis_world));
}

}  // namespace icocal::ui
