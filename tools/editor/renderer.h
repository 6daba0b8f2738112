// Drawing a runtime Instance's cut with OpenGL 3.3 core. The instance's render buffers are
// mirrored in GL buffers: a full upload when the instance is new, then only the ranges its
// refresh() reports (glBufferSubData), so a slider step costs what it changed. One program
// draws every style: a geometry shader hands each fragment its triangle's barycentrics and
// three corners, so flat shading (screen-space derivatives), the wireframe (distance to the
// nearest edge) and per-patch colours (a hash of the nearest corner's cut node, as
// runtime::render does) need no extra vertex data. The selection's highlight is one byte
// per vertex, from EditorActions::highlight() by the vertex's cut node.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "gl.h"
#include "semisimp/runtime.h"

namespace semisimp::editor {

struct DrawStyle {
  bool wireframe = false;
  bool patches = false;
  glm::vec3 base_color{0.62f, 0.66f, 0.72f};
};

/// GL buffers mirroring one Instance.
class GpuMesh {
 public:
  GpuMesh();
  ~GpuMesh();
  GpuMesh(const GpuMesh&) = delete;
  GpuMesh& operator=(const GpuMesh&) = delete;

  /// Brings the GL buffers up to date with `inst`: everything when `full` (a new instance
  /// or a new selection), else the ranges of inst.refresh(). `highlight` is per node.
  void update(runtime::Instance& inst, const std::vector<uint8_t>& highlight, bool full);
  /// Recomputes the per-vertex highlight bytes only (the selection changed).
  void update_highlight(const runtime::Instance& inst, const std::vector<uint8_t>& highlight);
  void draw() const;
  uint32_t index_count() const { return index_count_; }

 private:
  void ensure_capacity(uint32_t vertices, uint32_t indices, uint32_t stride);
  void upload_vertices(const runtime::Instance& inst, const std::vector<uint8_t>& highlight, uint32_t first,
                       uint32_t count);
  void upload_indices(const runtime::Instance& inst, uint32_t first, uint32_t count);

  GLuint vao_ = 0, vbo_ = 0, nodes_ = 0, marks_ = 0, ebo_ = 0;
  uint32_t vertex_capacity_ = 0, index_capacity_ = 0, stride_ = 0;
  uint32_t index_count_ = 0;
  std::vector<uint8_t> mark_bytes_;  ///< per vertex slot, the highlight uploaded
};

/// The shader program and the per-view state.
class Renderer {
 public:
  Renderer();  ///< needs a current GL 3.3 context; throws Error on a shader failure
  ~Renderer();
  /// Draws `mesh` into the window rectangle (x, y, w, h) (GL's origin: bottom left), lit by
  /// a directional headlight from `light` (unit, pointing towards the eye): flat, so every
  /// face has one shade.
  void draw(const GpuMesh& mesh, const glm::mat4& view, const glm::mat4& projection, const glm::vec3& light,
            const DrawStyle& style, int x, int y, int w, int h) const;

 private:
  GLuint program_ = 0;
  GLint u_mvp_ = -1, u_light_ = -1, u_wire_ = -1, u_patches_ = -1, u_base_ = -1;
};

}  // namespace semisimp::editor
