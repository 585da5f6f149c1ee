// The simulated sensor as a thing the user holds: its pose in the hand, turned by an arcball
// drag on the device view or by keys, and the small tremor of a hand that holds it "still".
// No GL, no ImGui: the app and the end-to-end test (which predicts where a drag leaves the
// sensor) use the same arithmetic.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Geometry>

#include "core/model/model.hpp"

namespace icocal::ui {

/// Physiological tremor of a hand resting a sensor on a desk: a few hundredths of a degree
/// at 8–12 Hz (postural tremor) over a slow sway of about a tenth of a degree, so the
/// stillness detector sees what it sees with a real hand.
struct TremorOptions {
  double tremor_deg = 0.04;  ///< amplitude of each 8–12 Hz component
  double sway_deg = 0.10;    ///< amplitude of each 0.2–0.5 Hz component
  std::uint64_t seed = 1;
};

class HeldSensor {
 public:
  explicit HeldSensor(const TremorOptions& tremor = {});

  /// The pose in the hand (body→world, world z up), without tremor.
  const Eigen::Quaterniond& hand() const { return hand_; }
  void setHand(const Eigen::Quaterniond& body_to_world) { hand_ = body_to_world.normalized(); }
  /// The specific force the sensor feels in the hand's pose (body frame, unit).
  Vec3 gravityBody() const { return hand_.inverse() * Vec3::UnitZ(); }
  /// Turns the sensor by `world_rotation` (a rotation in the world frame). The device view
  /// draws this pose, so a drag turns what the user sees (a turn about the vertical too, which
  /// changes nothing an accelerometer feels but keeps the picture where the hand left it).
  void turn(const Eigen::Quaterniond& world_rotation);
  /// The pose at stream time t (s), with tremor.
  Eigen::Quaterniond at(double t) const;

 private:
  Eigen::Quaterniond hand_ = Eigen::Quaterniond::Identity();
  TremorOptions tremor_;
  std::array<double, 12> phase_{};  ///< 3 axes × (2 tremor + 2 sway) components
  std::array<double, 12> hz_{};
};

/// A point of a view in window pixels (y down).
struct ViewPoint {
  double x = 0.0, y = 0.0;
};

/// An arcball that follows the pointer: the rotation, in the world frame, that a drag from
/// `from` to `to` gives on a ball of `radius` pixels centred at `centre`, for a camera whose
/// rotation takes world vectors into camera coordinates (x right, y up, z towards the viewer).
/// The point of the ball under the pointer at the press stays under it: a drag from the
/// centre by d pixels turns by asin(d / radius) about the screen axis across the drag, so a
/// drag from the centre to the rim is a quarter turn. Points outside the ball lie on its rim,
/// where a drag around the centre rolls about the viewing axis by the angle swept.
Eigen::Quaterniond arcballRotation(const ViewPoint& from, const ViewPoint& to,
                                   const ViewPoint& centre, double radius,
                                   const Mat3& world_to_camera);

/// The camera rotation of a look-at camera (eye, target, world z up).
Mat3 lookAtRotation(const Vec3& eye, const Vec3& target);

/// Which way a key turns the sensor (fine turns).
enum class TurnKey { kLeft, kRight, kUp, kDown, kPageUp, kPageDown };
/// Degrees of one key press, and of one with Shift held (fine): the Device view shows both.
inline constexpr double kKeyStepDeg = 5.0;
inline constexpr double kFineKeyStepDeg = 1.0;
/// The world rotation of one key press: Left/Right roll in the picture (about the viewing
/// axis), Up/Down tilt about its horizontal, PgUp/PgDn turn about its vertical; `step_deg`
/// per press.
Eigen::Quaterniond keyTurn(TurnKey key, double step_deg, const Mat3& world_to_camera);

}  // namespace icocal::ui
