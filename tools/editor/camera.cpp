// Orbit camera (camera.h): spherical coordinates about a target, OpenGL conventions.
#include "camera.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace semisimp::editor {

void OrbitCamera::frame(const glm::vec3& lo, const glm::vec3& hi) {
  target = 0.5f * (lo + hi);
  scene_radius = std::max(0.5f * glm::length(hi - lo), 1e-6f);
  distance = scene_radius / std::sin(glm::radians(0.5f * fovy_deg)) * 0.95f;
}

glm::vec3 OrbitCamera::eye() const {
  const float y = glm::radians(yaw_deg), p = glm::radians(pitch_deg);
  const glm::vec3 dir(std::sin(y) * std::cos(p), std::sin(p), std::cos(y) * std::cos(p));
  return target + distance * dir;
}

glm::mat4 OrbitCamera::view() const { return glm::lookAt(eye(), target, glm::vec3(0, 1, 0)); }

glm::mat4 OrbitCamera::projection(float aspect) const {
  const float near_plane = std::max(distance - 2.0f * scene_radius, 1e-3f * distance);
  // A view narrower than high (side by side) keeps fovy_deg horizontally instead, so the
  // framed model still fits.
  float fovy = glm::radians(fovy_deg);
  if (aspect < 1.0f) fovy = 2.0f * std::atan(std::tan(0.5f * fovy) / aspect);
  return glm::perspective(fovy, aspect, near_plane, distance + 2.0f * scene_radius);
}

void OrbitCamera::orbit(float dx, float dy) {
  yaw_deg -= dx * 0.3f;
  pitch_deg = std::clamp(pitch_deg + dy * 0.3f, -89.0f, 89.0f);
}

void OrbitCamera::pan(float dx, float dy, float height) {
  const glm::mat4 v = view();
  const glm::vec3 right(v[0][0], v[1][0], v[2][0]), up(v[0][1], v[1][1], v[2][1]);
  const float units_per_pixel = 2.0f * distance * std::tan(glm::radians(0.5f * fovy_deg)) / std::max(height, 1.0f);
  target += (-dx * right + dy * up) * units_per_pixel;
}

void OrbitCamera::zoom(float steps) {
  distance = std::clamp(distance * std::pow(0.88f, steps), 1e-3f * scene_radius, 100.0f * scene_radius);
}

}  // namespace semisimp::editor
