// Selection of cut nodes for order manipulation (Li & Watson §5.2: "a single vertex, a
// series of edges, or a patch"): by node, by original vertex, by edge of the cut, by a
// sphere or box in model space, by material.
//
// The cut at a position is found by one sweep from the highest node id down (parents have
// greater ids than their children), giving every applied node its cut node; a face of the
// original mesh is in the cut when its death node is not applied, with the cut nodes of
// its corners' leaves as corners. Every selection is O(nodes + faces) and returns cut nodes
// in ascending id order without repeats.
#include <algorithm>
#include <cmath>

#include "edit_internal.h"

namespace semisimp {
namespace {

std::string num(uint64_t x) { return std::to_string(x); }

std::vector<NodeId> finish(std::vector<NodeId> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

// A point-in-region test over the positions of nodes.
template <class Inside>
std::vector<NodeId> select_region(const EditSession::Impl& s, SelectMode mode, Inside inside) {
  const uint32_t P = s.position;
  std::vector<uint32_t> map = s.cut_map(P);
  std::vector<NodeId> out;
  auto pos = [&](uint32_t n) { return &s.h.position[3 * size_t(n)]; };
  switch (mode) {
    case SelectMode::kVertices:
      for (uint32_t n = 0; n < s.h.node_count(); ++n)
        if (map[n] == n && inside(pos(n))) out.push_back(NodeId(n));
      break;
    case SelectMode::kPatches:
      for (uint32_t v = 0; v < s.L(); ++v)
        if (inside(pos(v))) out.push_back(NodeId(map[v]));
      break;
    case SelectMode::kEdges: {
      const Mesh& m = s.mesh;
      for (uint32_t f = 0; f < m.face_count(); ++f) {
        uint32_t d = s.h.face_death[f].value;
        if (d == ~0u || s.applied(d, P)) continue;
        uint32_t c[3];
        bool in[3];
        for (int k = 0; k < 3; ++k) {
          c[k] = map[m.corner_vertex(FaceId(f), k).value];
          in[k] = inside(pos(c[k]));
        }
        for (int k = 0; k < 3; ++k)
          if (in[k] && in[(k + 1) % 3]) {
            out.push_back(NodeId(c[k]));
            out.push_back(NodeId(c[(k + 1) % 3]));
          }
      }
      break;
    }
  }
  return finish(std::move(out));
}

}  // namespace

std::vector<NodeId> EditSession::select_nodes(const std::vector<NodeId>& nodes) const {
  impl_->require_cut_nodes(nodes, impl_->position, "select");
  return finish(nodes);
}

std::vector<NodeId> EditSession::select_vertices(const std::vector<VertexId>& leaves) const {
  std::vector<NodeId> out;
  out.reserve(leaves.size());
  for (VertexId v : leaves) {
    if (v.value >= impl_->L())
      throw Error(ErrorCode::kInvalidArgument,
                  "select: vertex " + num(v.value) + " out of range (" + num(impl_->L()) + " vertices)");
    out.push_back(cut_node_of(v));
  }
  return finish(std::move(out));
}

std::vector<NodeId> EditSession::select_edges(const std::vector<std::pair<NodeId, NodeId>>& edges) const {
  const Impl& s = *impl_;
  std::vector<NodeId> ends;
  for (auto [a, b] : edges) {
    ends.push_back(a);
    ends.push_back(b);
  }
  s.require_cut_nodes(ends, s.position, "select");
  if (edges.empty()) return {};
  // The edges of the cut, as sorted pairs of cut nodes.
  std::vector<uint32_t> map = s.cut_map(s.position);
  std::vector<uint64_t> cut_edges;
  const Mesh& m = s.mesh;
  for (uint32_t f = 0; f < m.face_count(); ++f) {
    uint32_t d = s.h.face_death[f].value;
    if (d == ~0u || s.applied(d, s.position)) continue;
    for (int k = 0; k < 3; ++k) {
      uint32_t u = map[m.corner_vertex(FaceId(f), k).value], w = map[m.corner_vertex(FaceId(f), (k + 1) % 3).value];
      cut_edges.push_back(uint64_t(std::min(u, w)) << 32 | std::max(u, w));
    }
  }
  std::sort(cut_edges.begin(), cut_edges.end());
  for (auto [a, b] : edges) {
    uint64_t key = uint64_t(std::min(a.value, b.value)) << 32 | std::max(a.value, b.value);
    if (!std::binary_search(cut_edges.begin(), cut_edges.end(), key))
      throw Error(ErrorCode::kInvalidArgument, "select: nodes " + num(a.value) + " and " + num(b.value) +
                                                   " are not joined by an edge of the cut at position " +
                                                   num(s.position));
  }
  return finish(std::move(ends));
}

std::vector<NodeId> EditSession::select_sphere(const float center[3], float radius, SelectMode mode) const {
  if (!(radius >= 0) || !std::isfinite(radius) || !std::isfinite(center[0]) || !std::isfinite(center[1]) ||
      !std::isfinite(center[2]))
    throw Error(ErrorCode::kInvalidArgument, "select: the sphere needs a finite centre and radius >= 0");
  const float r2 = radius * radius;
  return select_region(*impl_, mode, [&](const float* p) {
    float dx = p[0] - center[0], dy = p[1] - center[1], dz = p[2] - center[2];
    return dx * dx + dy * dy + dz * dz <= r2;
  });
}

std::vector<NodeId> EditSession::select_box(const float lo[3], const float hi[3], SelectMode mode) const {
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(lo[k]) || !std::isfinite(hi[k]) || lo[k] > hi[k])
      throw Error(ErrorCode::kInvalidArgument, "select: the box needs finite corners with min <= max");
  return select_region(*impl_, mode, [&](const float* p) {
    return p[0] >= lo[0] && p[0] <= hi[0] && p[1] >= lo[1] && p[1] <= hi[1] && p[2] >= lo[2] && p[2] <= hi[2];
  });
}

std::vector<NodeId> EditSession::select_material(MaterialId mat, SelectMode mode) const {
  const Impl& s = *impl_;
  const Mesh& m = s.mesh;
  if (mat.value >= m.materials.size())
    throw Error(ErrorCode::kInvalidArgument,
                "select: material " + num(mat.value) + " out of range (" + num(m.materials.size()) + " materials)");
  std::vector<uint32_t> map = s.cut_map(s.position);
  std::vector<NodeId> out;
  for (uint32_t f = 0; f < m.face_count(); ++f) {
    if (m.face_material[f] != mat) continue;
    uint32_t d = s.h.face_death[f].value;
    if (mode != SelectMode::kPatches && (d == ~0u || s.applied(d, s.position))) continue;
    for (int k = 0; k < 3; ++k) out.push_back(NodeId(map[m.corner_vertex(FaceId(f), k).value]));
  }
  return finish(std::move(out));
}

}  // namespace semisimp
