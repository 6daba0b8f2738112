// Helpers shared by the hierarchy test suites (test_simplify.cpp, test_hierarchy.cpp):
// hand-built meshes with known features, a slow reference that applies collapses one by
// one, and brute-force point-to-surface distance.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <vector>

#include "semisimp/authoring.h"

namespace semisimp::test {

/// The unit cube [0,1]³ with every side an n×n grid of quads (12n² faces, 6n²+2 vertices),
/// outward and counter-clockwise. With `seams` each side is its own UV chart (its wedges
/// have uv = side-local coordinates + (2·side, 0)); `chart` (if given) receives the side of
/// every wedge. Without seams one wedge per vertex and no attributes.
inline Mesh subdivided_cube(uint32_t n, bool seams, std::vector<int>* chart = nullptr) {
  Mesh m;
  std::map<std::array<uint32_t, 3>, uint32_t> ids;
  auto vertex = [&](std::array<uint32_t, 3> g) {
    auto it = ids.find(g);
    if (it != ids.end()) return it->second;
    uint32_t id = m.vertex_count();
    for (int k = 0; k < 3; ++k) m.positions.push_back(float(g[k]) / float(n));
    ids[g] = id;
    return id;
  };
  // side s: fixed axis, its value (0 or n), and the two in-plane axes ordered so that
  // (u, v, outward) is right-handed.
  struct Side {
    int axis, u, v;
    uint32_t value;
  };
  const Side sides[6] = {{0, 2, 1, 0}, {0, 1, 2, 1}, {1, 0, 2, 0}, {1, 2, 0, 1}, {2, 1, 0, 0}, {2, 0, 1, 1}};
  if (seams) m.attributes = kAttrUV0;
  std::vector<uint32_t> own;  // wedge per vertex without seams
  for (int s = 0; s < 6; ++s) {
    const Side& sd = sides[s];
    std::vector<uint32_t> w((n + 1) * (n + 1));
    for (uint32_t j = 0; j <= n; ++j)
      for (uint32_t i = 0; i <= n; ++i) {
        std::array<uint32_t, 3> g{};
        g[sd.axis] = sd.value * n;
        g[sd.u] = i;
        g[sd.v] = j;
        uint32_t v = vertex(g);
        if (seams) {
          w[j * (n + 1) + i] = m.wedge_count();
          m.wedge_vertex.push_back(VertexId(v));
          m.uv0.push_back(float(i) / float(n) + 2.0f * float(s));
          m.uv0.push_back(float(j) / float(n));
          if (chart) chart->push_back(s);
        } else {
          if (own.size() <= v) own.resize(v + 1, ~0u);
          if (own[v] == ~0u) {
            own[v] = m.wedge_count();
            m.wedge_vertex.push_back(VertexId(v));
            if (chart) chart->push_back(0);
          }
          w[j * (n + 1) + i] = own[v];
        }
      }
    for (uint32_t j = 0; j < n; ++j)
      for (uint32_t i = 0; i < n; ++i) {
        uint32_t a = w[j * (n + 1) + i], b = w[j * (n + 1) + i + 1];
        uint32_t c = w[(j + 1) * (n + 1) + i], d = w[(j + 1) * (n + 1) + i + 1];
        for (uint32_t x : {a, b, d, a, d, c}) m.corners.push_back(WedgeId(x));
        m.face_material.push_back(MaterialId(0));
        m.face_material.push_back(MaterialId(0));
      }
  }
  m.materials.push_back(Material{});
  return m;
}

/// `b` appended to `a` (a second component), translated by (dx, 0, 0).
inline Mesh append(Mesh a, const Mesh& b, float dx) {
  uint32_t v0 = a.vertex_count(), w0 = a.wedge_count();
  for (uint32_t v = 0; v < b.vertex_count(); ++v)
    a.positions.insert(a.positions.end(), {b.positions[3 * v] + dx, b.positions[3 * v + 1], b.positions[3 * v + 2]});
  for (VertexId v : b.wedge_vertex) a.wedge_vertex.push_back(VertexId(v.value + v0));
  a.uv0.insert(a.uv0.end(), b.uv0.begin(), b.uv0.end());
  a.normals.insert(a.normals.end(), b.normals.begin(), b.normals.end());
  for (WedgeId w : b.corners) a.corners.push_back(WedgeId(w.value + w0));
  a.face_material.insert(a.face_material.end(), b.face_material.begin(), b.face_material.end());
  return a;
}

/// The slow reference of a cut: applies the collapses of `nodes` one at a time to the
/// original faces (each corner's node and wedge move to the parent's; a face whose corners
/// meet is gone). Results per face, in original order: alive, and the 3 nodes / wedges.
struct ReferenceCut {
  std::vector<uint8_t> alive;
  std::vector<uint32_t> node, wedge;  // 3 per face

  ReferenceCut(const Hierarchy& h, const Mesh& mesh) {
    uint32_t F = mesh.face_count();
    alive.assign(F, 1);
    node.resize(3 * F);
    wedge.resize(3 * F);
    for (uint32_t f = 0; f < F; ++f) {
      for (int k = 0; k < 3; ++k) {
        wedge[3 * f + k] = mesh.corners[3 * f + k].value;
        node[3 * f + k] = mesh.wedge_vertex[wedge[3 * f + k]].value;
      }
      kill_if_degenerate(f);
    }
    (void)h;
  }
  void kill_if_degenerate(uint32_t f) {
    const uint32_t* c = &node[3 * f];
    if (c[0] == c[1] || c[1] == c[2] || c[0] == c[2]) alive[f] = 0;
  }
  void apply(const Hierarchy& h, NodeId p) {
    uint32_t a = h.children[2 * p.value].value, b = h.children[2 * p.value + 1].value;
    for (uint32_t f = 0; f < alive.size(); ++f) {
      if (!alive[f]) continue;
      for (int k = 0; k < 3; ++k) {
        uint32_t& n = node[3 * f + k];
        if (n != a && n != b) continue;
        n = p.value;
        WedgeId up = h.wedge_parent[wedge[3 * f + k]];
        if (up.valid()) wedge[3 * f + k] = up.value;  // else retired: keeps its attributes
      }
      kill_if_degenerate(f);
    }
  }
};

inline double point_triangle_distance(const double p[3], const float* a, const float* b, const float* c) {
  // Ericson, Real-Time Collision Detection §5.1.5.
  double A[3] = {a[0], a[1], a[2]}, B[3] = {b[0], b[1], b[2]}, C[3] = {c[0], c[1], c[2]};
  auto sub = [](const double* x, const double* y, double* o) {
    o[0] = x[0] - y[0], o[1] = x[1] - y[1], o[2] = x[2] - y[2];
  };
  auto dot = [](const double* x, const double* y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; };
  double ab[3], ac[3], ap[3], bp[3], cp[3], q[3];
  sub(B, A, ab), sub(C, A, ac), sub(p, A, ap);
  auto at = [&](double v, double w) {
    for (int k = 0; k < 3; ++k) q[k] = A[k] + v * ab[k] + w * ac[k];
    double d[3];
    sub(p, q, d);
    return std::sqrt(dot(d, d));
  };
  double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return at(0, 0);
  sub(p, B, bp);
  double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return at(1, 0);
  double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return at(d1 / (d1 - d3), 0);
  sub(p, C, cp);
  double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return at(0, 1);
  double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return at(0, d2 / (d2 - d6));
  double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return at(1 - w, w);
  }
  double denom = 1.0 / (va + vb + vc);
  return at(vb * denom, vc * denom);
}

/// Distance from p to the closest face of `m` (brute force).
inline double distance_to_mesh(const double p[3], const Mesh& m) {
  double best = INFINITY;
  for (uint32_t f = 0; f < m.face_count(); ++f) {
    const float* a = &m.positions[3 * m.corner_vertex(FaceId(f), 0).value];
    const float* b = &m.positions[3 * m.corner_vertex(FaceId(f), 1).value];
    const float* c = &m.positions[3 * m.corner_vertex(FaceId(f), 2).value];
    best = std::min(best, point_triangle_distance(p, a, b, c));
  }
  return best;
}

/// Number of roots (nodes without parent).
inline uint32_t root_count(const Hierarchy& h) {
  uint32_t r = 0;
  for (NodeId p : h.parent) r += !p.valid();
  return r;
}

}  // namespace semisimp::test
