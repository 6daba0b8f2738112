// Order lists, LOD positions and cuts of the simplification hierarchy (Li & Watson §5.1),
// and extraction of the mesh of a cut.
//
// A cut is given by its applied set (downward closed). Because parents have greater ids
// than their children, one sweep from the highest id down gives every node its cut node
// (itself, or its parent's cut node when the parent is applied), and likewise for wedges;
// extraction is therefore O(nodes + wedges + faces) whatever the depth of the trees.
// A face is in the cut exactly when its death node is not applied (its death node is the
// lowest common ancestor at which two of its corners meet; see docs/hierarchy.md), so face
// counts at every LOD position are prefix sums of faces_removed along the order list.
#include <algorithm>
#include <string>

#include "semisimp/authoring.h"

namespace semisimp {
namespace {

std::string num(uint64_t x) { return std::to_string(x); }

// Applied with the convention that leaves always are.
inline bool applied_node(const Hierarchy& h, const AppliedSet& a, uint32_t n) { return n < h.leaf_count || a[n] != 0; }

}  // namespace

std::string check_order(const Hierarchy& h, const std::vector<NodeId>& order) {
  const uint32_t N = h.node_count(), L = h.leaf_count;
  if (order.size() != h.interior_count())
    return "order: " + num(order.size()) + " entries, expected " + num(h.interior_count());
  std::vector<uint8_t> seen(N, 0);
  for (size_t i = 0; i < order.size(); ++i) {
    uint32_t n = order[i].value;
    // The prefix is built only when a check fails (this runs once per node on every load).
    auto at = [&] { return "order[" + num(i) + "]: "; };
    if (n >= N) return at() + "node " + num(n) + " out of range";
    if (n < L) return at() + "node " + num(n) + " is a leaf";
    if (seen[n]) return at() + "node " + num(n) + " listed twice";
    for (int k = 0; k < 2; ++k) {
      uint32_t c = h.children[2 * size_t(n) + k].value;
      if (c >= L && c < N && !seen[c]) return at() + "node " + num(n) + " before its child " + num(c);
    }
    seen[n] = 1;
  }
  return "";
}

std::string check_hierarchy(const Hierarchy& h) {
  const uint32_t N = h.node_count(), L = h.leaf_count, W = h.wedge_count();
  auto sized = [&](const char* name, size_t got, size_t want) -> std::string {
    if (got == want) return "";
    return std::string("hierarchy: ") + name + " has " + num(got) + " elements, expected " + num(want);
  };
  if (L > N) return "hierarchy: leaf_count " + num(L) + " exceeds node_count " + num(N);
  if (h.leaf_wedge_count > W) return "hierarchy: leaf_wedge_count exceeds wedge count";
  std::string e;
  if (!(e = sized("children", h.children.size(), 2 * size_t(N))).empty()) return e;
  if (!(e = sized("position", h.position.size(), 3 * size_t(N))).empty()) return e;
  // Quadrics may be absent (a .lodh written without them); when present, 10 per node.
  if (!h.quadric.empty() && !(e = sized("quadric", h.quadric.size(), 10 * size_t(N))).empty()) return e;
  if (!(e = sized("qslim_error", h.qslim_error.size(), N)).empty()) return e;
  if (!(e = sized("error_bound", h.error_bound.size(), N)).empty()) return e;
  if (!(e = sized("sphere", h.sphere.size(), 4 * size_t(N))).empty()) return e;
  if (!(e = sized("cone", h.cone.size(), 4 * size_t(N))).empty()) return e;
  if (!(e = sized("faces_removed", h.faces_removed.size(), N)).empty()) return e;
  if (!(e = sized("face_death", h.face_death.size(), h.face_count)).empty()) return e;
  if (!(e = sized("wedge_parent", h.wedge_parent.size(), W)).empty()) return e;
  struct A {
    uint32_t bit;
    const char* name;
    size_t size, width;
  } attrs[] = {{kAttrNormal, "normals", h.normals.size(), 3},
               {kAttrUV0, "uv0", h.uv0.size(), 2},
               {kAttrUV1, "uv1", h.uv1.size(), 2},
               {kAttrColor, "colors", h.colors.size(), 4},
               {kAttrJoints, "joints", h.joints.size(), 4},
               {kAttrWeights, "weights", h.weights.size(), 4}};
  for (const A& a : attrs)
    if (!(e = sized(a.name, a.size, (h.attributes & a.bit) ? a.width * W : 0)).empty()) return e;

  for (uint32_t n = 0; n < N; ++n) {
    auto at = [n] { return "hierarchy: node " + num(n) + ": "; };
    NodeId c0 = h.children[2 * size_t(n)], c1 = h.children[2 * size_t(n) + 1];
    if (n < L) {
      if (c0.valid() || c1.valid()) return at() + "a leaf with children";
      if (h.faces_removed[n] != 0) return at() + "a leaf with faces_removed";
    } else {
      if (!c0.valid() || !c1.valid() || c0 == c1) return at() + "needs two distinct children";
      for (NodeId c : {c0, c1}) {
        if (c.value >= n) return at() + "child " + num(c.value) + " is not older than its parent";
        if (h.parent[c.value].value != n) return at() + "child " + num(c.value) + " names another parent";
      }
    }
    NodeId p = h.parent[n];
    if (p.valid()) {
      if (p.value <= n || p.value >= N) return at() + "parent " + num(p.value) + " out of range";
      if (h.children[2 * size_t(p.value)].value != n && h.children[2 * size_t(p.value) + 1].value != n)
        return at() + "parent " + num(p.value) + " does not list it as a child";
    }
    if (h.error_bound[n] < 0) return at() + "negative error_bound";
    if (p.valid() && h.error_bound[p.value] < h.error_bound[n]) return at() + "error_bound not monotone";
  }
  std::vector<uint32_t> removed(N, 0);
  for (uint32_t f = 0; f < h.face_count; ++f) {
    NodeId d = h.face_death[f];
    if (!d.valid()) continue;
    if (d.value >= N) return "hierarchy: face " + num(f) + ": death node out of range";
    if (d.value >= L) removed[d.value]++;
  }
  for (uint32_t n = L; n < N; ++n)
    if (removed[n] != h.faces_removed[n])
      return "hierarchy: node " + num(n) + ": faces_removed " + num(h.faces_removed[n]) + " but " + num(removed[n]) +
             " faces die there";
  for (uint32_t w = 0; w < W; ++w) {
    auto at = [w] { return "hierarchy: wedge " + num(w) + ": "; };
    NodeId n = h.wedge_node[w];
    if (n.value >= N) return at() + "node out of range";
    if ((w < h.leaf_wedge_count) != (n.value < L)) return at() + "leaf wedges must belong to leaves and only they";
    WedgeId p = h.wedge_parent[w];
    if (!p.valid()) continue;
    if (p.value <= w || p.value >= W) return at() + "parent wedge out of range";
    if (h.wedge_node[p.value] != h.parent[n.value]) return at() + "parent wedge is not on the parent node";
  }
  if (!(e = check_build_order(h)).empty()) return e;
  return check_order(h, h.order);
}

std::vector<uint32_t> face_counts(const Hierarchy& h, const std::vector<NodeId>& order) {
  uint32_t f = 0;
  for (uint32_t i = 0; i < h.face_count; ++i)
    if (!h.face_death[i].valid() || h.face_death[i].value >= h.leaf_count) ++f;
  std::vector<uint32_t> counts(order.size() + 1);
  counts[0] = f;
  for (size_t k = 0; k < order.size(); ++k) {
    f -= h.faces_removed[order[k].value];
    counts[k + 1] = f;
  }
  return counts;
}

uint32_t position_for_face_count(const Hierarchy& h, uint32_t target_faces) {
  std::vector<uint32_t> counts = face_counts(h, h.order);
  // Non-increasing: the first position at or below the target.
  auto it = std::lower_bound(counts.begin(), counts.end(), target_faces,
                             [](uint32_t count, uint32_t target) { return count > target; });
  return uint32_t(std::min<size_t>(it - counts.begin(), h.order.size()));
}

uint32_t position_for_error(const Hierarchy& h, float max_error) {
  uint32_t k = 0;
  while (k < h.order.size() && h.error_bound[h.order[k].value] <= max_error) ++k;
  return k;
}

AppliedSet applied_at_position(const Hierarchy& h, const std::vector<NodeId>& order, uint32_t k) {
  if (k > order.size())
    throw Error(ErrorCode::kInvalidArgument,
                "applied_at_position: position " + num(k) + " beyond the order's " + num(order.size()) + " collapses");
  AppliedSet a(h.node_count(), 0);
  std::fill(a.begin(), a.begin() + h.leaf_count, uint8_t(1));
  for (uint32_t i = 0; i < k; ++i) a[order[i].value] = 1;
  return a;
}

std::string check_cut(const Hierarchy& h, const AppliedSet& applied) {
  if (applied.size() != h.node_count())
    return "cut: " + num(applied.size()) + " entries, expected one per node (" + num(h.node_count()) + ")";
  for (uint32_t n = h.leaf_count; n < h.node_count(); ++n) {
    if (!applied[n]) continue;
    for (int k = 0; k < 2; ++k) {
      uint32_t c = h.children[2 * size_t(n) + k].value;
      if (!applied_node(h, applied, c)) return "cut: node " + num(n) + " applied but its child " + num(c) + " is not";
    }
  }
  return "";
}

Mesh extract_cut(const Hierarchy& h, const Mesh& source, const AppliedSet& applied, CutMapping* mapping) {
  if (std::string e = check_cut(h, applied); !e.empty()) throw Error(ErrorCode::kInvalidArgument, e);
  if (source.vertex_count() != h.leaf_count || source.wedge_count() != h.leaf_wedge_count ||
      source.face_count() != h.face_count)
    throw Error(ErrorCode::kInvalidArgument,
                "extract_cut: the source mesh is not the one the hierarchy was built from");
  const uint32_t N = h.node_count(), W = h.wedge_count(), F = h.face_count;

  // Cut node of every node, top-down (parents have greater ids).
  std::vector<uint32_t> cut(N);
  for (uint32_t n = N; n-- > 0;) {
    NodeId p = h.parent[n];
    cut[n] = p.valid() && applied[p.value] ? cut[p.value] : n;
  }
  std::vector<uint32_t> cutw(W);
  for (uint32_t w = W; w-- > 0;) {
    WedgeId p = h.wedge_parent[w];
    cutw[w] = p.valid() && applied[h.wedge_node[p.value].value] ? cutw[p.value] : w;
  }

  Mesh out;
  out.attributes = h.attributes;
  out.materials = source.materials;
  out.source_path = source.source_path;
  std::vector<uint32_t> vmap(N, ~0u), wmap(W, ~0u);
  if (mapping) *mapping = CutMapping{};
  for (uint32_t f = 0; f < F; ++f) {
    NodeId d = h.face_death[f];
    if (d.valid() && applied_node(h, applied, d.value)) continue;
    for (int k = 0; k < 3; ++k) {
      uint32_t w = cutw[source.corners[3 * size_t(f) + k].value];
      if (wmap[w] == ~0u) {
        uint32_t n = cut[h.wedge_node[w].value];
        if (vmap[n] == ~0u) {
          vmap[n] = out.vertex_count();
          out.positions.insert(out.positions.end(), &h.position[3 * size_t(n)], &h.position[3 * size_t(n)] + 3);
          if (mapping) mapping->vertex_node.push_back(NodeId(n));
        }
        wmap[w] = out.wedge_count();
        out.wedge_vertex.push_back(VertexId(vmap[n]));
        auto copy = [&](uint32_t bit, const auto& src, auto& dst, size_t width) {
          if (h.attributes & bit) dst.insert(dst.end(), &src[width * w], &src[width * w] + width);
        };
        copy(kAttrNormal, h.normals, out.normals, 3);
        copy(kAttrUV0, h.uv0, out.uv0, 2);
        copy(kAttrUV1, h.uv1, out.uv1, 2);
        copy(kAttrColor, h.colors, out.colors, 4);
        copy(kAttrJoints, h.joints, out.joints, 4);
        copy(kAttrWeights, h.weights, out.weights, 4);
        if (mapping) mapping->wedge_source.push_back(WedgeId(w));
      }
      out.corners.push_back(WedgeId(wmap[w]));
    }
    out.face_material.push_back(source.face_material[f]);
    if (mapping) mapping->face_source.push_back(FaceId(f));
  }
  return out;
}

Mesh extract_cut_at_position(const Hierarchy& h, const Mesh& source, uint32_t k, CutMapping* mapping) {
  k = std::min<uint32_t>(k, uint32_t(h.order.size()));
  return extract_cut(h, source, applied_at_position(h, h.order, k), mapping);
}

}  // namespace semisimp
