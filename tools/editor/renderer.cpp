// OpenGL drawing of a cut (renderer.h). Buffer layout: attribute 0 is the position (the
// first 3 of each vertex's `stride` floats, straight from Instance::vertices()), 1 the cut
// node (uint32 from vertex_nodes()), 2 the highlight byte. Ranges from refresh() are
// uploaded with near neighbours merged into one call.
#include "renderer.h"

#include <algorithm>
#include <string>

#include "semisimp/authoring.h"

namespace semisimp::editor {
namespace {

constexpr const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in uint a_node;
layout(location = 2) in uint a_mark;
uniform mat4 u_mvp;
out vec3 v_pos;
flat out uint v_node;
flat out uint v_mark;
void main() {
  v_pos = a_pos;
  v_node = a_node;
  v_mark = a_mark;
  gl_Position = u_mvp * vec4(a_pos, 1.0);
}
)";

constexpr const char* kGeometryShader = R"(#version 330 core
layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;
in vec3 v_pos[];
flat in uint v_node[];
flat in uint v_mark[];
out vec3 g_pos;
out vec3 g_bary;
flat out uvec3 g_node;
flat out uvec3 g_mark;
void main() {
  for (int k = 0; k < 3; ++k) {
    g_pos = v_pos[k];
    g_bary = vec3(k == 0, k == 1, k == 2);
    g_node = uvec3(v_node[0], v_node[1], v_node[2]);
    g_mark = uvec3(v_mark[0], v_mark[1], v_mark[2]);
    gl_Position = gl_in[k].gl_Position;
    EmitVertex();
  }
  EndPrimitive();
}
)";

constexpr const char* kFragmentShader = R"(#version 330 core
in vec3 g_pos;
in vec3 g_bary;
flat in uvec3 g_node;
flat in uvec3 g_mark;
uniform vec3 u_light;  // unit, towards the eye: a headlight, constant over a face
uniform bool u_wire;
uniform bool u_patches;
uniform vec3 u_base;
out vec4 o_color;
uint hash(uint x) {  // a 32-bit integer mix (degski's)
  x = ((x >> 16) ^ x) * 0x45d9f3bu;
  x = ((x >> 16) ^ x) * 0x45d9f3bu;
  return (x >> 16) ^ x;
}
void main() {
  vec3 n = normalize(cross(dFdx(g_pos), dFdy(g_pos)));
  float lambert = abs(dot(n, u_light));
  int corner = g_bary.x >= g_bary.y ? (g_bary.x >= g_bary.z ? 0 : 2) : (g_bary.y >= g_bary.z ? 1 : 2);
  vec3 color = u_base;
  if (u_patches) {
    uint h = hash(g_node[corner] + 1u);
    color = vec3(float(h & 255u), float((h >> 8) & 255u), float((h >> 16) & 255u)) / 255.0 * 0.6 + 0.3;
  }
  uint mark = g_mark[corner];
  if (mark == 1u) color = mix(color, vec3(1.0, 0.45, 0.05), 0.85);
  else if (mark == 2u) color = mix(color, vec3(1.0, 0.75, 0.35), 0.5);
  color *= 0.15 + 0.85 * lambert;
  if (u_wire) {
    vec3 d = g_bary / max(fwidth(g_bary), vec3(1e-6));
    float edge = clamp(1.5 - min(d.x, min(d.y, d.z)), 0.0, 1.0);
    color = mix(color, vec3(0.02), edge);
  }
  o_color = vec4(color, 1.0);
}
)";

GLuint compile(GLenum type, const char* source, const char* name) {
  GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &source, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {0};
    glGetShaderInfoLog(s, sizeof(log) - 1, nullptr, log);
    throw Error(ErrorCode::kUnsupported, std::string("OpenGL: the ") + name + " shader does not compile: " + log);
  }
  return s;
}

}  // namespace

GpuMesh::GpuMesh() {
  glGenVertexArrays(1, &vao_);
  glGenBuffers(1, &vbo_);
  glGenBuffers(1, &nodes_);
  glGenBuffers(1, &marks_);
  glGenBuffers(1, &ebo_);
}

GpuMesh::~GpuMesh() {
  GLuint buffers[4] = {vbo_, nodes_, marks_, ebo_};
  glDeleteBuffers(4, buffers);
  glDeleteVertexArrays(1, &vao_);
}

void GpuMesh::ensure_capacity(uint32_t vertices, uint32_t indices, uint32_t stride) {
  if (vertices <= vertex_capacity_ && indices <= index_capacity_ && stride == stride_) return;
  // Room for growth, so a slider drag does not reallocate every frame.
  vertex_capacity_ = std::max(vertex_capacity_, vertices + vertices / 4 + 64);
  index_capacity_ = std::max(index_capacity_, indices + indices / 4 + 192);
  stride_ = stride;
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertex_capacity_) * stride * sizeof(float), nullptr, GL_DYNAMIC_DRAW);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, GLsizei(stride * sizeof(float)), nullptr);
  glEnableVertexAttribArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, nodes_);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertex_capacity_) * sizeof(uint32_t), nullptr, GL_DYNAMIC_DRAW);
  glVertexAttribIPointer(1, 1, GL_UNSIGNED_INT, 0, nullptr);
  glEnableVertexAttribArray(1);
  glBindBuffer(GL_ARRAY_BUFFER, marks_);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertex_capacity_), nullptr, GL_DYNAMIC_DRAW);
  glVertexAttribIPointer(2, 1, GL_UNSIGNED_BYTE, 0, nullptr);
  glEnableVertexAttribArray(2);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo_);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(index_capacity_) * sizeof(uint32_t), nullptr, GL_DYNAMIC_DRAW);
  glBindVertexArray(0);
  mark_bytes_.resize(vertex_capacity_);
}

void GpuMesh::upload_vertices(const runtime::Instance& inst, const std::vector<uint8_t>& highlight, uint32_t first,
                              uint32_t count) {
  if (count == 0) return;
  const auto verts = inst.vertices();
  const auto nodes = inst.vertex_nodes();
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glBufferSubData(GL_ARRAY_BUFFER, GLintptr(first) * stride_ * sizeof(float), GLsizeiptr(count) * stride_ * sizeof(float),
                  verts.data() + size_t(first) * stride_);
  glBindBuffer(GL_ARRAY_BUFFER, nodes_);
  glBufferSubData(GL_ARRAY_BUFFER, GLintptr(first) * sizeof(uint32_t), GLsizeiptr(count) * sizeof(uint32_t),
                  nodes.data() + first);
  for (uint32_t v = first; v < first + count; ++v)
    mark_bytes_[v] = nodes[v] < highlight.size() ? highlight[nodes[v]] : 0;
  glBindBuffer(GL_ARRAY_BUFFER, marks_);
  glBufferSubData(GL_ARRAY_BUFFER, GLintptr(first), GLsizeiptr(count), mark_bytes_.data() + first);
}

void GpuMesh::upload_indices(const runtime::Instance& inst, uint32_t first, uint32_t count) {
  if (count == 0) return;
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo_);
  glBufferSubData(GL_ELEMENT_ARRAY_BUFFER, GLintptr(first) * sizeof(uint32_t), GLsizeiptr(count) * sizeof(uint32_t),
                  inst.indices().data() + first);
}

void GpuMesh::update(runtime::Instance& inst, const std::vector<uint8_t>& highlight, bool full) {
  const runtime::BufferUpdate u = inst.refresh();
  const uint32_t stride = inst.hierarchy().vertex_stride();
  const bool grow = u.vertex_count > vertex_capacity_ || u.index_count > index_capacity_ || stride != stride_;
  glBindVertexArray(vao_);
  if (full || grow) {
    ensure_capacity(u.vertex_count, u.index_count, stride);
    glBindVertexArray(vao_);
    upload_vertices(inst, highlight, 0, u.vertex_count);
    upload_indices(inst, 0, u.index_count);
  } else {
    // Ranges closer than kGap elements go up as one call: a few unchanged elements cost
    // less than another call (the ranges are sorted and disjoint).
    constexpr uint32_t kGap = 256;
    auto upload = [&](std::span<const runtime::Range> ranges, bool vertices) {
      size_t i = 0;
      while (i < ranges.size()) {
        const uint32_t first = ranges[i].first;
        uint32_t end = first + ranges[i].count;
        for (++i; i < ranges.size() && ranges[i].first <= end + kGap; ++i) end = ranges[i].first + ranges[i].count;
        vertices ? upload_vertices(inst, highlight, first, end - first) : upload_indices(inst, first, end - first);
      }
    };
    upload(u.vertex_ranges, true);
    upload(u.index_ranges, false);
  }
  glBindVertexArray(0);
  index_count_ = u.index_count;
}

void GpuMesh::update_highlight(const runtime::Instance& inst, const std::vector<uint8_t>& highlight) {
  const uint32_t n = std::min(inst.vertex_count(), vertex_capacity_);
  const auto nodes = inst.vertex_nodes();
  for (uint32_t v = 0; v < n; ++v) mark_bytes_[v] = nodes[v] < highlight.size() ? highlight[nodes[v]] : 0;
  glBindBuffer(GL_ARRAY_BUFFER, marks_);
  glBufferSubData(GL_ARRAY_BUFFER, 0, GLsizeiptr(n), mark_bytes_.data());
}

void GpuMesh::draw() const {
  if (index_count_ == 0) return;
  glBindVertexArray(vao_);
  glDrawElements(GL_TRIANGLES, GLsizei(index_count_), GL_UNSIGNED_INT, nullptr);
  glBindVertexArray(0);
}

Renderer::Renderer() {
  GLuint vs = compile(GL_VERTEX_SHADER, kVertexShader, "vertex");
  GLuint gs = compile(GL_GEOMETRY_SHADER, kGeometryShader, "geometry");
  GLuint fs = compile(GL_FRAGMENT_SHADER, kFragmentShader, "fragment");
  program_ = glCreateProgram();
  glAttachShader(program_, vs);
  glAttachShader(program_, gs);
  glAttachShader(program_, fs);
  glLinkProgram(program_);
  glDeleteShader(vs);
  glDeleteShader(gs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(program_, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {0};
    glGetProgramInfoLog(program_, sizeof(log) - 1, nullptr, log);
    throw Error(ErrorCode::kUnsupported, std::string("OpenGL: the shader program does not link: ") + log);
  }
  u_mvp_ = glGetUniformLocation(program_, "u_mvp");
  u_light_ = glGetUniformLocation(program_, "u_light");
  u_wire_ = glGetUniformLocation(program_, "u_wire");
  u_patches_ = glGetUniformLocation(program_, "u_patches");
  u_base_ = glGetUniformLocation(program_, "u_base");
}

Renderer::~Renderer() { glDeleteProgram(program_); }

void Renderer::draw(const GpuMesh& mesh, const glm::mat4& view, const glm::mat4& projection, const glm::vec3& light,
                    const DrawStyle& style, int x, int y, int w, int h) const {
  glViewport(x, y, w, h);
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glDisable(GL_BLEND);
  glUseProgram(program_);
  const glm::mat4 mvp = projection * view;
  glUniformMatrix4fv(u_mvp_, 1, GL_FALSE, &mvp[0][0]);
  glUniform3f(u_light_, light.x, light.y, light.z);
  glUniform1i(u_wire_, style.wireframe ? 1 : 0);
  glUniform1i(u_patches_, style.patches ? 1 : 0);
  glUniform3f(u_base_, style.base_color.x, style.base_color.y, style.base_color.z);
  mesh.draw();
  glUseProgram(0);
}

}  // namespace semisimp::editor
