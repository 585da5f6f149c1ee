#include "ui/scene/camera.hpp"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace icocal::ui {

void OrbitCamera::orbit(float dx_px, float dy_px) {
  constexpr float kDegPerPixel = 0.4f;
  yaw_deg = std::fmod(yaw_deg - dx_px * kDegPerPixel, 360.0f);
  pitch_deg = std::clamp(pitch_deg + dy_px * kDegPerPixel, -89.0f, 89.0f);
}

void OrbitCamera::zoom(float wheel_steps) {
  distance = std::clamp(distance * std::pow(0.9f, wheel_steps), kMinDistance, kMaxDistance);
}

bool OrbitCamera::moved() const {
  const OrbitCamera d;
  return yaw_deg != d.yaw_deg || pitch_deg != d.pitch_deg || distance != d.distance;
}

glm::vec3 OrbitCamera::eye() const {
  const float yaw = glm::radians(yaw_deg);
  const float pitch = glm::radians(pitch_deg);
  return distance * glm::vec3(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw),
                              std::sin(pitch));
}

glm::mat4 OrbitCamera::view() const {
  return glm::lookAt(eye(), glm::vec3(0.0f), glm::vec3(0.0f, 0.0f, 1.0f));
}

glm::mat4 OrbitCamera::projection(float aspect) const {
  return glm::perspective(glm::radians(fov_y_deg), aspect, 0.05f, 50.0f);
}

ScreenPoint OrbitCamera::project(const Vec3& p, float width, float height) const {
  ScreenPoint s = projectPoint(projection(width / height) * view(), p, width, height);
  s.in_front = facesCamera(p);
  return s;
}

bool OrbitCamera::facesCamera(const Vec3& p) const {
  const glm::vec3 e = eye();
  const double n = p.norm();
  if (n == 0.0) return true;
  return (p.x() * e.x + p.y() * e.y + p.z() * e.z) / n > 1.0;
}

ScreenPoint projectPoint(const glm::mat4& view_projection, const Vec3& p, float width,
                         float height) {
  const glm::vec4 clip =
      view_projection * glm::vec4(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                  static_cast<float>(p.z()), 1.0f);
  ScreenPoint s;
  if (clip.w <= 0.0f) {
    s.in_front = false;
    return s;
  }
  const glm::vec3 ndc = glm::vec3(clip) / clip.w;
  s.x = (ndc.x * 0.5f + 0.5f) * width;
  s.y = (0.5f - ndc.y * 0.5f) * height;
  s.depth = ndc.z;
  return s;
}

}  // namespace icocal::ui
