// Structural validation and topology figures of a Mesh (validate_mesh, compute_stats).
// Edges are keyed by their two welded vertices, so a UV seam or a material border is one
// edge with two faces (a seam), not two boundary edges: a seam is an edge with exactly two
// incident faces whose corners at one of its endpoints use different wedges. Edges with one
// face are boundary edges, with three or more non-manifold; edges of a face that repeats a
// vertex are not edges. Components are found with union-find over the vertices of faces,
// so vertices no face uses are not components. Both functions are linear: edge records
// are bucketed by their smaller vertex, and only each vertex's few records are sorted.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "semisimp/authoring.h"

namespace semisimp {

namespace {

[[noreturn]] void invalid(const std::string& what, const std::string& problem) {
  throw Error(ErrorCode::kInvalidData, what + ": " + problem);
}

void check_size(const std::string& what, const char* name, size_t have, size_t want) {
  if (have != want)
    invalid(what, std::string(name) + " has " + std::to_string(have) + " values, expected " + std::to_string(want));
}

void check_finite(const std::string& what, const char* name, const std::vector<float>& values, size_t per) {
  for (size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i])) invalid(what, std::string("non-finite ") + name + " (element " + std::to_string(i / per) + ")");
}

uint32_t find_root(std::vector<uint32_t>& parent, uint32_t v) {
  while (parent[v] != v) {
    parent[v] = parent[parent[v]];  // path halving
    v = parent[v];
  }
  return v;
}

struct EdgeRecord {
  uint64_t key;            // (min vertex << 32) | max vertex
  uint32_t wedge_lo = 0;   // the face's wedge at the smaller vertex
  uint32_t wedge_hi = 0;   // ... and at the larger one
};

}  // namespace

void validate_mesh(const Mesh& m, const std::string& what) {
  if (m.positions.size() % 3 != 0) invalid(what, "positions size " + std::to_string(m.positions.size()) + " is not a multiple of 3");
  check_finite(what, "position", m.positions, 3);
  const uint32_t known = kAttrNormal | kAttrUV0 | kAttrUV1 | kAttrColor | kAttrJoints | kAttrWeights;
  if (m.attributes & ~known) invalid(what, "unknown attribute bits " + std::to_string(m.attributes & ~known));
  size_t w = m.wedge_vertex.size();
  auto want = [&](uint32_t bit, size_t per) { return (m.attributes & bit) ? w * per : 0; };
  check_size(what, "normals", m.normals.size(), want(kAttrNormal, 3));
  check_size(what, "uv0", m.uv0.size(), want(kAttrUV0, 2));
  check_size(what, "uv1", m.uv1.size(), want(kAttrUV1, 2));
  check_size(what, "colors", m.colors.size(), want(kAttrColor, 4));
  check_size(what, "joints", m.joints.size(), want(kAttrJoints, 4));
  check_size(what, "weights", m.weights.size(), want(kAttrWeights, 4));
  check_finite(what, "normal", m.normals, 3);
  check_finite(what, "uv0", m.uv0, 2);
  check_finite(what, "uv1", m.uv1, 2);
  check_finite(what, "colour", m.colors, 4);
  check_finite(what, "weight", m.weights, 4);
  uint32_t vertices = m.vertex_count();
  for (size_t i = 0; i < w; ++i)
    if (m.wedge_vertex[i].value >= vertices)
      invalid(what, "wedge " + std::to_string(i) + " refers to vertex " + std::to_string(m.wedge_vertex[i].value) + " (" +
                        std::to_string(vertices) + " vertices)");
  if (m.corners.size() % 3 != 0) invalid(what, "corners size " + std::to_string(m.corners.size()) + " is not a multiple of 3");
  for (size_t c = 0; c < m.corners.size(); ++c)
    if (m.corners[c].value >= w)
      invalid(what, "face " + std::to_string(c / 3) + " refers to wedge " + std::to_string(m.corners[c].value) + " (" +
                        std::to_string(w) + " wedges)");
  check_size(what, "face_material", m.face_material.size(), m.face_count());
  for (size_t f = 0; f < m.face_material.size(); ++f)
    if (m.face_material[f].value >= m.materials.size())
      invalid(what, "face " + std::to_string(f) + " refers to material " + std::to_string(m.face_material[f].value) + " (" +
                        std::to_string(m.materials.size()) + " materials)");
  for (size_t i = 0; i < m.materials.size(); ++i) {
    const Material& mat = m.materials[i];
    for (float c : mat.base_color)
      if (!std::isfinite(c)) invalid(what, "material " + std::to_string(i) + " has a non-finite base colour");
    if (mat.texture_texcoord > 1) invalid(what, "material " + std::to_string(i) + " uses texture coordinate set " + std::to_string(mat.texture_texcoord));
  }
}

float MeshStats::diagonal() const {
  double s = 0;
  for (int k = 0; k < 3; ++k) {
    double d = double(bbox_max[k]) - bbox_min[k];
    s += d * d;
  }
  return float(std::sqrt(s));
}

MeshStats compute_stats(const Mesh& m) {
  MeshStats s;
  s.vertices = m.vertex_count();
  s.faces = m.face_count();
  s.wedges = m.wedge_count();
  s.materials = uint32_t(m.materials.size());
  s.attributes = m.attributes;
  for (uint32_t v = 0; v < s.vertices; ++v)
    for (int k = 0; k < 3; ++k) {
      float x = m.positions[3 * size_t(v) + k];
      if (v == 0 || x < s.bbox_min[k]) s.bbox_min[k] = x;
      if (v == 0 || x > s.bbox_max[k]) s.bbox_max[k] = x;
    }

  std::vector<EdgeRecord> edges;
  edges.reserve(size_t(s.faces) * 3);
  std::vector<uint32_t> parent(s.vertices);
  std::iota(parent.begin(), parent.end(), 0u);
  std::vector<uint8_t> used(s.vertices, 0);
  for (uint32_t f = 0; f < s.faces; ++f) {
    for (uint32_t k = 0; k < 3; ++k) {
      uint32_t wa = m.corners[3 * size_t(f) + k].value, wb = m.corners[3 * size_t(f) + (k + 1) % 3].value;
      uint32_t a = m.wedge_vertex[wa].value, b = m.wedge_vertex[wb].value;
      used[a] = 1;
      uint32_t ra = find_root(parent, a), rb = find_root(parent, b);
      if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
      if (a == b) continue;
      if (a > b) {
        std::swap(a, b);
        std::swap(wa, wb);
      }
      edges.push_back({(uint64_t(a) << 32) | b, wa, wb});
    }
  }
  for (uint32_t v = 0; v < s.vertices; ++v)
    if (used[v] && find_root(parent, v) == v) ++s.components;

  // Bucket the records by their smaller vertex (counting sort), then sort each short
  // bucket: linear in practice, where one std::sort of 3F records was not.
  std::vector<uint32_t> start(size_t(s.vertices) + 1, 0);
  for (const EdgeRecord& e : edges) ++start[(e.key >> 32) + 1];
  for (uint32_t v = 0; v < s.vertices; ++v) start[v + 1] += start[v];
  std::vector<EdgeRecord> sorted(edges.size());
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (const EdgeRecord& e : edges) sorted[fill[e.key >> 32]++] = e;
  }
  edges.swap(sorted);
  for (uint32_t v = 0; v < s.vertices; ++v)
    std::sort(edges.begin() + start[v], edges.begin() + start[v + 1],
              [](const EdgeRecord& x, const EdgeRecord& y) { return x.key < y.key; });
  for (size_t i = 0; i < edges.size();) {
    size_t j = i + 1;
    while (j < edges.size() && edges[j].key == edges[i].key) ++j;
    size_t n = j - i;
    if (n == 1) ++s.boundary_edges;
    else if (n >= 3) ++s.non_manifold_edges;
    else if (edges[i].wedge_lo != edges[i + 1].wedge_lo || edges[i].wedge_hi != edges[i + 1].wedge_hi) ++s.seam_edges;
    i = j;
  }
  return s;
}

}  // namespace semisimp
