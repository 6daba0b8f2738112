// The editor's orbit camera: it turns about a target point (yaw about +y, pitch towards
// it), pans in the view plane and zooms along the view direction; framed on a bounding box.
#pragma once

#include <glm/glm.hpp>

namespace semisimp::editor {

struct OrbitCamera {
  glm::vec3 target{0.0f};
  float distance = 1.0f;
  float yaw_deg = 43.0f;     ///< about +y; 0 looks along -z (from +z)
  float pitch_deg = 24.0f;   ///< above the horizon
  float fovy_deg = 30.0f;
  float scene_radius = 1.0f;  ///< of the framed box, for near/far and pan speed

  /// Looks at the box's centre from a distance that shows its bounding sphere whole.
  void frame(const glm::vec3& lo, const glm::vec3& hi);
  glm::vec3 eye() const;
  glm::mat4 view() const;
  glm::mat4 projection(float aspect) const;
  /// Mouse drag by (dx, dy) pixels: a quarter turn per 300 pixels.
  void orbit(float dx, float dy);
  /// Mouse drag by (dx, dy) pixels in a view `height` pixels high: the target follows the
  /// cursor at the target's depth.
  void pan(float dx, float dy, float height);
  /// Wheel steps: each step moves 12 % of the way to the target (out for negative steps).
  void zoom(float steps);
};

}  // namespace semisimp::editor
