// The 3D renderer behind a small interface: the panels describe what to draw (plain data),
// the renderer turns it into an image ImGui shows. GlRenderer draws with OpenGL 3.3 core;
// tests substitute a recording mock, so UI logic runs without a GPU.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "core/model/model.hpp"
#include "core/model/result.hpp"
#include "ui/scene/camera.hpp"
#include "ui/scene/colour_scale.hpp"
#include "ui/scene/heat_map.hpp"

namespace icocal::ui {

class Overlay;

/// What the sphere view's image shows: the 3D pass, then the markers, dots and labels that
/// change only with the captures or the camera (the live direction is drawn over the image
/// every frame).
struct SphereScene {
  HeatMap heat;
  std::uint64_t heat_revision = 0;  ///< changes whenever heat changes (values are cached)
  bool grid = true;                 ///< latitude/longitude lines every 30°
  bool axes = true;                 ///< sensor X (red), Y (green), Z (blue) through the sphere
  Overlay* overlay = nullptr;       ///< 2D drawing baked into the image, or none
  float overlay_scale = 1.0f;       ///< framebuffer pixels per overlay unit
};

/// One drawing of the wearable's body.
struct BodyInstance {
  Mat3 body_to_world = Mat3::Identity();
  Vec3 position = Vec3::Zero();
  Rgb colour{0.85f, 0.87f, 0.90f};
  float alpha = 1.0f;  ///< below 1: drawn as a ghost
};

/// What the device view draws: bodies (live and the ghost of the next target) with axes.
struct DeviceScene {
  std::vector<BodyInstance> bodies;
  glm::vec3 eye{0.0f, -6.2f, 2.6f};
  glm::vec3 look_at{0.0f, 0.0f, 0.0f};
  float fov_y_deg = 30.0f;

  /// Projection × view for an image of the given aspect ratio.
  glm::mat4 viewProjection(float aspect) const;
};

/// Half-lengths of a body axis arrow, in body units (the mesh is about 1.6 × 1.0 × 0.45).
inline constexpr float kBodyAxisLength = 1.25f;

/// An image the renderer drew, as ImGui's texture id (the GL texture name), with its size.
struct RenderedImage {
  std::uintptr_t texture = 0;
  std::uint32_t framebuffer = 0;  ///< GL framebuffer holding the image (for a blit)
  int width = 0;
  int height = 0;
};

/// Draws the 3D parts of the views into offscreen images.
class Renderer {
 public:
  virtual ~Renderer() = default;
  /// Draws the sphere view at width × height pixels.
  virtual RenderedImage renderSphere(const SphereScene& scene, const OrbitCamera& camera, int width,
                                     int height) = 0;
  /// Draws the device view at width × height pixels.
  virtual RenderedImage renderDevice(const DeviceScene& scene, int width, int height) = 0;
};

}  // namespace icocal::ui
