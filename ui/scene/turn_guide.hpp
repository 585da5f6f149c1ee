// The practice aid of the device view: which way to turn the sensor towards the next target,
// as a drag along an arrow from the sensor's centre (the arcball of held_sensor.hpp), and how
// far that drag leaves it. The same arithmetic serves the arrow on screen and the end-to-end
// test's scripted user, who follows the arrow as a person would, imprecisely, and corrects.
#pragma once

#include <Eigen/Geometry>

#include "core/model/model.hpp"
#include "ui/scene/held_sensor.hpp"

namespace icocal::ui {

/// The turn to a target.
struct TurnGuide {
  double angle_deg = 0.0;  ///< how far gravity, as measured, is from the target's direction (°)
  ViewPoint from, to;      ///< the drag along the arrow, in window pixels
  double after_deg = 0.0;  ///< where that drag would leave it from the target (°)
};

/// The drag from the arcball's centre that brings the body shown at `pose` (body→world, world z
/// up) nearest to having gravity along `target` (body frame, unit): a search over the ball.
TurnGuide turnGuide(const Eigen::Quaterniond& pose, const Vec3& target, const ViewPoint& centre,
                    double radius, const Mat3& world_to_camera);

/// The ghost of the target's pose: the body at `pose` turned by the smallest turn that brings
/// gravity to `target` (body frame), so that the ghost differs from the body by that turn only.
Eigen::Quaterniond ghostPose(const Eigen::Quaterniond& pose, const Vec3& target);

}  // namespace icocal::ui
