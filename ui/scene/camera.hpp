// Orbit camera of the sphere view and the fixed camera of the device view, with the
// projection the overlays (markers, labels) and the GUI test both use.
#pragma once

#include <glm/glm.hpp>

#include "core/model/model.hpp"

namespace icocal::ui {

/// Where a world point lands on an image: pixels from the top-left corner.
struct ScreenPoint {
  float x = 0.0f;
  float y = 0.0f;
  float depth = 0.0f;    ///< normalised device depth, −1 (near) … 1 (far)
  bool in_front = true;  ///< not hidden behind the unit sphere (see OrbitCamera::facesCamera)
};

/// A camera that orbits the origin: yaw about world Z (up), pitch above the XY plane.
struct OrbitCamera {
  static constexpr float kDefaultYawDeg = 35.0f;
  static constexpr float kDefaultPitchDeg = 22.0f;
  static constexpr float kDefaultDistance = 3.75f;
  static constexpr float kMinDistance = 1.8f;
  static constexpr float kMaxDistance = 9.0f;

  float yaw_deg = kDefaultYawDeg;
  float pitch_deg = kDefaultPitchDeg;
  float distance = kDefaultDistance;
  float fov_y_deg = 38.0f;

  /// Rotates by a mouse drag of (dx, dy) pixels (0.4° per pixel); pitch is kept within ±89°.
  void orbit(float dx_px, float dy_px);
  /// Zooms by mouse-wheel steps (positive = closer), keeping distance in its limits.
  void zoom(float wheel_steps);
  /// Back to the default view.
  void reset() { *this = OrbitCamera{}; }
  /// True when the view is not the default one.
  bool moved() const;

  /// Eye position in world coordinates.
  glm::vec3 eye() const;
  /// World → eye matrix (right-handed, Z up).
  glm::mat4 view() const;
  /// Perspective projection for an image of the given aspect ratio (width / height).
  glm::mat4 projection(float aspect) const;
  /// Projects a world point onto a width × height image.
  ScreenPoint project(const Vec3& p, float width, float height) const;
  /// True when a point on the unit sphere is on the hemisphere the eye sees: p·e > 1 (|p| = 1).
  bool facesCamera(const Vec3& p) const;
};

/// Projects p with a view-projection matrix onto a width × height image (top-left origin).
ScreenPoint projectPoint(const glm::mat4& view_projection, const Vec3& p, float width,
                         float height);

}  // namespace icocal::ui
