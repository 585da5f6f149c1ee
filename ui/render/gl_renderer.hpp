// OpenGL 3.3 core implementation of Renderer: the heat-mapped sphere and the device bodies,
// each drawn into its own multisampled offscreen image.
#pragma once

#include <memory>
#include <optional>

#include "ui/render/shader.hpp"
#include "ui/scene/geometry.hpp"
#include "ui/scene/renderer.hpp"

namespace icocal::ui {

/// A multisampled framebuffer resolved into a texture ImGui can show.
class OffscreenTarget {
 public:
  OffscreenTarget() = default;
  OffscreenTarget(const OffscreenTarget&) = delete;
  OffscreenTarget& operator=(const OffscreenTarget&) = delete;
  ~OffscreenTarget();

  /// Binds for drawing at width × height, (re)allocating when the size changed.
  void begin(int width, int height, int samples);
  /// Resolves the multisampled image into the texture and unbinds.
  RenderedImage end();
  /// Unbinds and gives the multisampled image itself as the framebuffer to blit from: the
  /// window's blit then resolves it, one pass instead of two for an image drawn anew each
  /// frame (the image has no texture: 0).
  RenderedImage endUnresolved();

 private:
  void release();
  int width_ = 0, height_ = 0, samples_ = 0;
  GLuint msaa_fbo_ = 0, msaa_colour_ = 0, msaa_depth_ = 0;
  GLuint resolve_fbo_ = 0, texture_ = 0;
};

/// A mesh uploaded to the GPU: positions at location 0, normals at 1.
class GpuMesh {
 public:
  GpuMesh() = default;
  GpuMesh(const GpuMesh&) = delete;
  GpuMesh& operator=(const GpuMesh&) = delete;
  ~GpuMesh();
  void upload(const TriangleMesh& mesh);
  void draw() const;

 private:
  GLuint vao_ = 0, vbo_ = 0, ibo_ = 0;
  GLsizei index_count_ = 0;
};

/// Renderer drawing with OpenGL 3.3 core. Needs a current GL context.
class GlRenderer final : public Renderer {
 public:
  /// Compiles the shaders and uploads the meshes; errors carry the shader log.
  static Result<std::unique_ptr<GlRenderer>> create(const ShaderSources& sources,
                                                    const TriangleMesh& body, int samples);
  ~GlRenderer() override;

  RenderedImage renderSphere(const SphereScene& scene, const OrbitCamera& camera, int width,
                             int height) override;
  RenderedImage renderDevice(const DeviceScene& scene, int width, int height) override;

 private:
  GlRenderer() = default;
  void uploadSphere();
  void drawLines(const std::vector<float>& vertices, const glm::mat4& view_projection);

  int samples_ = 4;
  ShaderProgram sphere_program_, line_program_, body_program_;
  GpuMesh body_, bar_;
  // The sphere: positions fixed, heat values refreshed when the heat map changes.
  TriangleMesh sphere_mesh_;
  GLuint sphere_vao_ = 0, sphere_vbo_ = 0, sphere_values_vbo_ = 0, sphere_ibo_ = 0;
  std::uint64_t sphere_values_revision_ = ~std::uint64_t{0};
  std::vector<float> sphere_values_;
  // The last sphere image and what it showed: redrawn only when one of these changes.
  struct SphereKey {
    float yaw = 0, pitch = 0, distance = 0, fov = 0;
    int width = 0, height = 0;
    std::uint64_t heat_revision = 0, overlay = 0;
    bool grid = false, axes = false;
    bool operator==(const SphereKey&) const = default;
  };
  std::optional<SphereKey> sphere_key_;
  RenderedImage sphere_image_;
  // The same for the device view: the bodies' poses rounded to ~0.06°, so sensor noise
  // while the device is held still does not redraw it every frame.
  std::vector<long> device_key_;
  RenderedImage device_image_;
  GLuint line_vao_ = 0, line_vbo_ = 0;
  std::vector<float> grid_lines_;
  OffscreenTarget sphere_target_, device_target_;
};

/// Background colour of the 3D views (matches the panel theme).
inline constexpr float kViewBackground[3] = {0.075f, 0.082f, 0.098f};

}  // namespace icocal::ui
