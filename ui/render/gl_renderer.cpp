#include "ui/render/gl_renderer.hpp"

#include <cmath>

#include <imgui_impl_opengl3.h>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "ui/render/overlay.hpp"

namespace icocal::ui {

namespace {

glm::mat4 toGlm(const Mat3& r, const Vec3& t) {
  glm::mat4 m(1.0f);
  for (int c = 0; c < 3; ++c) {
    for (int row = 0; row < 3; ++row) m[c][row] = static_cast<float>(r(row, c));
    m[3][c] = static_cast<float>(t[c]);
  }
  return m;
}

/// An axis-aligned unit box centred at the origin (−0.5…0.5), flat normals.
TriangleMesh unitBox() {
  TriangleMesh m;
  const int faces[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 2, 0}, {1, 0, 2}, {2, 0, 1}, {2, 1, 0}};
  for (int f = 0; f < 6; ++f) {
    const float sign = (f % 2 == 0) ? 1.0f : -1.0f;
    const int n = faces[f][0], u = faces[f][1], v = faces[f][2];
    const auto base = static_cast<std::uint32_t>(m.vertexCount());
    const float corners[4][2] = {{-0.5f, -0.5f}, {0.5f, -0.5f}, {0.5f, 0.5f}, {-0.5f, 0.5f}};
    for (const auto& c : corners) {
      float p[3], nn[3] = {0, 0, 0};
      p[n] = 0.5f * sign;
      p[u] = c[0];
      p[v] = c[1];
      nn[n] = sign;
      m.positions.insert(m.positions.end(), {p[0], p[1], p[2]});
      m.normals.insert(m.normals.end(), {nn[0], nn[1], nn[2]});
    }
    m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  }
  return m;
}

void pushLine(std::vector<float>& out, const Vec3& a, const Vec3& b, const Rgb& c, float alpha) {
  for (const Vec3* p : {&a, &b})
    out.insert(out.end(), {static_cast<float>(p->x()), static_cast<float>(p->y()),
                           static_cast<float>(p->z()), c.r, c.g, c.b, alpha});
}

}  // namespace

OffscreenTarget::~OffscreenTarget() {
  release();
}

void OffscreenTarget::release() {
  if (msaa_fbo_) glDeleteFramebuffers(1, &msaa_fbo_);
  if (resolve_fbo_) glDeleteFramebuffers(1, &resolve_fbo_);
  if (msaa_colour_) glDeleteRenderbuffers(1, &msaa_colour_);
  if (msaa_depth_) glDeleteRenderbuffers(1, &msaa_depth_);
  if (texture_) glDeleteTextures(1, &texture_);
  msaa_fbo_ = resolve_fbo_ = msaa_colour_ = msaa_depth_ = texture_ = 0;
}

void OffscreenTarget::begin(int width, int height, int samples) {
  if (width != width_ || height != height_ || samples != samples_ || msaa_fbo_ == 0) {
    release();
    width_ = width;
    height_ = height;
    samples_ = samples;
    glGenRenderbuffers(1, &msaa_colour_);
    glBindRenderbuffer(GL_RENDERBUFFER, msaa_colour_);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, width, height);
    glGenRenderbuffers(1, &msaa_depth_);
    glBindRenderbuffer(GL_RENDERBUFFER, msaa_depth_);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, width, height);
    glGenFramebuffers(1, &msaa_fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, msaa_fbo_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msaa_colour_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msaa_depth_);
    glGenTextures(1, &texture_);
    glBindTexture(GL_TEXTURE_2D, texture_);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glGenFramebuffers(1, &resolve_fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo_);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, texture_, 0);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, msaa_fbo_);
  glViewport(0, 0, width, height);
  glClearColor(kViewBackground[0], kViewBackground[1], kViewBackground[2], 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
}

RenderedImage OffscreenTarget::end() {
  glBindFramebuffer(GL_READ_FRAMEBUFFER, msaa_fbo_);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo_);
  glBlitFramebuffer(0, 0, width_, height_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  return {static_cast<std::uintptr_t>(texture_), resolve_fbo_, width_, height_};
}

RenderedImage OffscreenTarget::endUnresolved() {
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  return {0, msaa_fbo_, width_, height_};  // no texture: it was not resolved into one
}

GpuMesh::~GpuMesh() {
  if (ibo_) glDeleteBuffers(1, &ibo_);
  if (vbo_) glDeleteBuffers(1, &vbo_);
  if (vao_) glDeleteVertexArrays(1, &vao_);
}

void GpuMesh::upload(const TriangleMesh& mesh) {
  std::vector<float> interleaved;
  interleaved.reserve(mesh.positions.size() * 2);
  for (std::size_t v = 0; v < mesh.vertexCount(); ++v) {
    for (int c = 0; c < 3; ++c) interleaved.push_back(mesh.positions[3 * v + c]);
    for (int c = 0; c < 3; ++c)
      interleaved.push_back(mesh.normals.empty() ? 0.0f : mesh.normals[3 * v + c]);
  }
  glGenVertexArrays(1, &vao_);
  glBindVertexArray(vao_);
  glGenBuffers(1, &vbo_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(interleaved.size() * sizeof(float)),
               interleaved.data(), GL_STATIC_DRAW);
  glGenBuffers(1, &ibo_);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo_);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER,
               static_cast<GLsizeiptr>(mesh.indices.size() * sizeof(std::uint32_t)),
               mesh.indices.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                        reinterpret_cast<void*>(3 * sizeof(float)));
  glBindVertexArray(0);
  index_count_ = static_cast<GLsizei>(mesh.indices.size());
}

void GpuMesh::draw() const {
  glBindVertexArray(vao_);
  glDrawElements(GL_TRIANGLES, index_count_, GL_UNSIGNED_INT, nullptr);
  glBindVertexArray(0);
}

// The unit sphere (an icosphere of 5 subdivisions) with one heat-map value per vertex.
void GlRenderer::uploadSphere() {
  sphere_mesh_ = icosphere(5);
  const TriangleMesh& m = sphere_mesh_;
  glGenVertexArrays(1, &sphere_vao_);
  glBindVertexArray(sphere_vao_);
  glGenBuffers(1, &sphere_vbo_);
  glBindBuffer(GL_ARRAY_BUFFER, sphere_vbo_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(m.positions.size() * sizeof(float)),
               m.positions.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float), nullptr);
  glGenBuffers(1, &sphere_values_vbo_);
  glBindBuffer(GL_ARRAY_BUFFER, sphere_values_vbo_);
  sphere_values_.assign(m.vertexCount(), 0.0f);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(sphere_values_.size() * sizeof(float)),
               sphere_values_.data(), GL_DYNAMIC_DRAW);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 1, GL_FLOAT, GL_FALSE, sizeof(float), nullptr);
  glGenBuffers(1, &sphere_ibo_);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, sphere_ibo_);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER,
               static_cast<GLsizeiptr>(m.indices.size() * sizeof(std::uint32_t)), m.indices.data(),
               GL_STATIC_DRAW);
  glBindVertexArray(0);
}

Result<std::unique_ptr<GlRenderer>> GlRenderer::create(const ShaderSources& sources,
                                                       const TriangleMesh& body, int samples) {
  std::unique_ptr<GlRenderer> r(new GlRenderer());
  r->samples_ = samples;
  auto sphere = ShaderProgram::build(sources, "sphere.vert", "sphere.frag");
  if (!sphere) return sphere.error();
  auto line = ShaderProgram::build(sources, "line.vert", "line.frag");
  if (!line) return line.error();
  auto body_program = ShaderProgram::build(sources, "body.vert", "body.frag");
  if (!body_program) return body_program.error();
  r->sphere_program_ = std::move(*sphere);
  r->line_program_ = std::move(*line);
  r->body_program_ = std::move(*body_program);
  r->uploadSphere();
  r->body_.upload(body);
  r->bar_.upload(unitBox());

  glGenVertexArrays(1, &r->line_vao_);
  glBindVertexArray(r->line_vao_);
  glGenBuffers(1, &r->line_vbo_);
  glBindBuffer(GL_ARRAY_BUFFER, r->line_vbo_);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 7 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, 7 * sizeof(float),
                        reinterpret_cast<void*>(3 * sizeof(float)));
  glBindVertexArray(0);

  // Latitude and longitude circles every 30°, just outside the sphere.
  const Rgb grid{1.0f, 1.0f, 1.0f};
  constexpr int kSegments = 96;
  constexpr double kRadius = 1.003;
  for (int lat = -60; lat <= 60; lat += 30) {
    const double phi = lat * M_PI / 180.0;
    for (int s = 0; s < kSegments; ++s) {
      const double a0 = 2 * M_PI * s / kSegments, a1 = 2 * M_PI * (s + 1) / kSegments;
      pushLine(
          r->grid_lines_,
          kRadius * Vec3(std::cos(phi) * std::cos(a0), std::cos(phi) * std::sin(a0), std::sin(phi)),
          kRadius * Vec3(std::cos(phi) * std::cos(a1), std::cos(phi) * std::sin(a1), std::sin(phi)),
          grid, 0.16f);
    }
  }
  for (int lon = 0; lon < 180; lon += 30) {
    const double lambda = lon * M_PI / 180.0;
    for (int s = 0; s < kSegments; ++s) {
      const double a0 = 2 * M_PI * s / kSegments, a1 = 2 * M_PI * (s + 1) / kSegments;
      pushLine(r->grid_lines_,
               kRadius * Vec3(std::cos(a0) * std::cos(lambda), std::cos(a0) * std::sin(lambda),
                              std::sin(a0)),
               kRadius * Vec3(std::cos(a1) * std::cos(lambda), std::cos(a1) * std::sin(lambda),
                              std::sin(a1)),
               grid, 0.16f);
    }
  }
  if (const GLenum e = glGetError(); e != GL_NO_ERROR)
    return Error{"OpenGL error " + std::to_string(e) + " while setting up the renderer"};
  return r;
}

GlRenderer::~GlRenderer() {
  if (sphere_ibo_) glDeleteBuffers(1, &sphere_ibo_);
  if (sphere_values_vbo_) glDeleteBuffers(1, &sphere_values_vbo_);
  if (sphere_vbo_) glDeleteBuffers(1, &sphere_vbo_);
  if (sphere_vao_) glDeleteVertexArrays(1, &sphere_vao_);
  if (line_vbo_) glDeleteBuffers(1, &line_vbo_);
  if (line_vao_) glDeleteVertexArrays(1, &line_vao_);
}

void GlRenderer::drawLines(const std::vector<float>& vertices, const glm::mat4& view_projection) {
  if (vertices.empty()) return;
  glUseProgram(line_program_.id());
  glUniformMatrix4fv(line_program_.uniform("u_view_projection"), 1, GL_FALSE,
                     glm::value_ptr(view_projection));
  glBindVertexArray(line_vao_);
  glBindBuffer(GL_ARRAY_BUFFER, line_vbo_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(float)),
               vertices.data(), GL_STREAM_DRAW);
  glDrawArrays(GL_LINES, 0, static_cast<GLsizei>(vertices.size() / 7));
  glBindVertexArray(0);
}

RenderedImage GlRenderer::renderSphere(const SphereScene& scene, const OrbitCamera& camera,
                                       int width, int height) {
  const std::uint64_t overlay = scene.overlay ? scene.overlay->fingerprint() : 0;
  const SphereKey key{camera.yaw_deg, camera.pitch_deg, camera.distance,     camera.fov_y_deg,
                      width,          height,           scene.heat_revision, overlay,
                      scene.grid,     scene.axes};
  if (sphere_key_ && *sphere_key_ == key)
    return sphere_image_;  // nothing changed: the last image is still right
  sphere_key_ = key;
  sphere_target_.begin(width, height, samples_);
  const glm::mat4 vp =
      camera.projection(static_cast<float>(width) / static_cast<float>(height)) * camera.view();
  glEnable(GL_DEPTH_TEST);
  glEnable(GL_CULL_FACE);
  glCullFace(GL_BACK);

  const ShaderProgram& p = sphere_program_;
  glUseProgram(p.id());
  glUniformMatrix4fv(p.uniform("u_view_projection"), 1, GL_FALSE, glm::value_ptr(vp));
  const HeatMap& h = scene.heat;
  if (scene.heat_revision != sphere_values_revision_) {
    // d(x, ξ) (or the angle to the nearest pose) at every vertex, on the colour scale.
    const TriangleMesh& m = sphere_mesh_;
    for (std::size_t v = 0; v < m.vertexCount() && h.mode != HeatMap::Mode::kNone; ++v) {
      const Vec3 x(m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]);
      sphere_values_[v] = h.normalised(h.valueAt(x));
    }
    glBindBuffer(GL_ARRAY_BUFFER, sphere_values_vbo_);
    glBufferSubData(GL_ARRAY_BUFFER, 0,
                    static_cast<GLsizeiptr>(sphere_values_.size() * sizeof(float)),
                    sphere_values_.data());
    sphere_values_revision_ = scene.heat_revision;
  }
  glUniform1i(p.uniform("u_mode"), h.mode == HeatMap::Mode::kNone ? 0 : 1);
  const auto& stops = ColourScale::stops();
  std::vector<float> stop_values;
  for (const Rgb& c : stops) stop_values.insert(stop_values.end(), {c.r, c.g, c.b});
  glUniform1i(p.uniform("u_stop_count"), ColourScale::kStopCount);
  glUniform3fv(p.uniform("u_stops"), ColourScale::kStopCount, stop_values.data());
  glUniform3f(p.uniform("u_plain_colour"), 0.23f, 0.25f, 0.30f);
  glBindVertexArray(sphere_vao_);
  glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(sphere_mesh_.indices.size()), GL_UNSIGNED_INT,
                 nullptr);
  glBindVertexArray(0);
  glDisable(GL_CULL_FACE);

  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  if (scene.grid) drawLines(grid_lines_, vp);
  if (scene.axes) {
    std::vector<float> axes;
    const Rgb colours[3] = {{0.95f, 0.33f, 0.33f}, {0.40f, 0.85f, 0.40f}, {0.35f, 0.55f, 1.0f}};
    for (int a = 0; a < 3; ++a) {
      Vec3 tip = Vec3::Zero();
      tip[a] = 1.45;
      pushLine(axes, -tip, tip, colours[a], 0.9f);
    }
    drawLines(axes, vp);
  }
  glDisable(GL_BLEND);
  glDisable(GL_DEPTH_TEST);
  if (scene.overlay && !scene.overlay->empty()) {
    // ImGui's backend draws into the bound framebuffer, saving and restoring the GL state.
    const ImVec2 scale(scene.overlay_scale, scene.overlay_scale);
    ImGui_ImplOpenGL3_RenderDrawData(scene.overlay->drawData(scale));
  }
  sphere_image_ = sphere_target_.end();
  return sphere_image_;
}

glm::mat4 DeviceScene::viewProjection(float aspect) const {
  return glm::perspective(glm::radians(fov_y_deg), aspect, 0.1f, 50.0f) *
         glm::lookAt(eye, look_at, glm::vec3(0.0f, 0.0f, 1.0f));
}

RenderedImage GlRenderer::renderDevice(const DeviceScene& scene, int width, int height) {
  std::vector<long> key = {width, height, static_cast<long>(scene.bodies.size())};
  for (const BodyInstance& b : scene.bodies) {
    for (int i = 0; i < 9; ++i) key.push_back(std::lround(b.body_to_world(i % 3, i / 3) * 1000.0));
    for (int i = 0; i < 3; ++i) key.push_back(std::lround(b.position[i] * 1000.0));
    key.push_back(std::lround(b.alpha * 1000.0f));
  }
  if (key == device_key_ && device_image_.framebuffer != 0) return device_image_;
  device_key_ = std::move(key);
  device_target_.begin(width, height, samples_);
  const glm::mat4 vp = scene.viewProjection(static_cast<float>(width) / static_cast<float>(height));
  glEnable(GL_DEPTH_TEST);
  const ShaderProgram& p = body_program_;
  glUseProgram(p.id());
  glUniformMatrix4fv(p.uniform("u_view_projection"), 1, GL_FALSE, glm::value_ptr(vp));
  glUniform3fv(p.uniform("u_eye"), 1, glm::value_ptr(scene.eye));
  const Rgb axis_colours[3] = {{0.92f, 0.30f, 0.30f}, {0.35f, 0.82f, 0.38f}, {0.30f, 0.50f, 0.98f}};

  auto drawBody = [&](const BodyInstance& b) {
    const glm::mat4 model = toGlm(b.body_to_world, b.position);
    glUniformMatrix4fv(p.uniform("u_model"), 1, GL_FALSE, glm::value_ptr(model));
    glUniform3f(p.uniform("u_colour"), b.colour.r, b.colour.g, b.colour.b);
    glUniform1f(p.uniform("u_alpha"), b.alpha);
    body_.draw();
    for (int a = 0; a < 3; ++a) {  // axis bars from the body centre along +X, +Y, +Z
      glm::vec3 scale(0.05f), offset(0.0f);
      scale[a] = kBodyAxisLength;
      offset[a] = kBodyAxisLength * 0.5f;
      const glm::mat4 bar = glm::scale(glm::translate(model, offset), scale);
      glUniformMatrix4fv(p.uniform("u_model"), 1, GL_FALSE, glm::value_ptr(bar));
      glUniform3f(p.uniform("u_colour"), axis_colours[a].r, axis_colours[a].g, axis_colours[a].b);
      bar_.draw();
    }
  };
  for (const BodyInstance& b : scene.bodies)
    if (b.alpha >= 1.0f) drawBody(b);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glDepthMask(GL_FALSE);
  for (const BodyInstance& b : scene.bodies)
    if (b.alpha < 1.0f) drawBody(b);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glDisable(GL_DEPTH_TEST);
  // The device moves in a trembling hand: drawn anew nearly every frame, so the window's blit
  // resolves it (docs/gui.md, Performance).
  device_image_ = device_target_.endUnresolved();
  return device_image_;
}

}  // namespace icocal::ui
