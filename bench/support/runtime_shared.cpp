// What the runtime benchmarks share: the scripted camera (issue 5 item 6(b)), so their
// per-frame figures are for the same views, its framing, and the temporary .lodh file they
// map their model from.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>

#include <unistd.h>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "bench_support.h"

namespace semisimp::bench {

runtime::Camera fly_camera(const float center[3], float radius, uint32_t i, uint32_t frames, float eye_out[3]) {
  const float t = float(i) / float(frames);
  const float R = radius;
  float dist, azimuth = 0, elevation = 0.2f;
  if (t < 1.0f / 3) {
    dist = R * (4.0f - 2.8f * (3 * t));
  } else {
    const float u = (t - 1.0f / 3) * 1.5f;  // 0 → 1 over the orbit
    azimuth = 6.2831853f * u;
    dist = R * (1.2f + 2.0f * 0.5f * (1 - std::cos(2 * azimuth)));
    elevation = 0.2f + 0.3f * std::sin(azimuth);
  }
  const glm::vec3 c(center[0], center[1], center[2]);
  const glm::vec3 eye = c + dist * glm::vec3(std::sin(azimuth) * std::cos(elevation), std::sin(elevation),
                                             std::cos(azimuth) * std::cos(elevation));
  if (eye_out) eye_out[0] = eye.x, eye_out[1] = eye.y, eye_out[2] = eye.z;
  const glm::mat4 view = glm::lookAt(eye, c, glm::vec3(0, 1, 0));
  const glm::mat4 proj = glm::perspective(glm::radians(60.0f), 1920.0f / 1080.0f, 0.01f * R, 100.0f * R);
  runtime::Camera cam;
  std::memcpy(cam.view, glm::value_ptr(view), sizeof cam.view);
  std::memcpy(cam.projection, glm::value_ptr(proj), sizeof cam.projection);
  cam.viewport_width = 1920;
  cam.viewport_height = 1080;
  return cam;
}

void fly_bounds(const Mesh& mesh, float center[3], float* radius) {
  float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    lo[i % 3] = std::min(lo[i % 3], mesh.positions[i]);
    hi[i % 3] = std::max(hi[i % 3], mesh.positions[i]);
  }
  float r2 = 0;
  for (int k = 0; k < 3; ++k) {
    center[k] = 0.5f * (lo[k] + hi[k]);
    r2 += 0.25f * (hi[k] - lo[k]) * (hi[k] - lo[k]);
  }
  *radius = std::sqrt(r2);
}

TempLodh::TempLodh(const Mesh& mesh, const Hierarchy& hierarchy, const std::string& tag,
                   const LodhWriteOptions& options)
    : path((std::filesystem::temp_directory_path() /
            ("semisimp_bench_" + tag + "_" + std::to_string(getpid()) + ".lodh"))
               .string()) {
  write_lodh(path, mesh, hierarchy, options);
}

TempLodh::~TempLodh() {
  std::error_code ec;
  std::filesystem::remove(path, ec);
}

}  // namespace semisimp::bench
