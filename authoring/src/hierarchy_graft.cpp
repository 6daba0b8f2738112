// Rebuilding the simplification hierarchy above a cut (toward Li & Watson §5.4, hierarchy
// manipulation): the paper restarts simplification from the state it had at the cut, "one
// primitive simplification entry for each edge in the current cut, sorted by the current
// simplification error measure". Here that state is the cut's mesh (extract_cut: one vertex
// per cut node, one wedge per cut wedge, the live faces) with each vertex seeded with its
// cut node's geometric quadric (BuildOptions::vertex_quadrics), so the builder's queue holds
// one entry per cut edge at the cost the original build would give it and placements
// continue that build; it is simplified to completion and the new forest is grafted onto
// the applied part of the old one. (Attribute quadrics restart from the cut's faces.)
//
// Grafting renumbers so that every parent keeps an id greater than its children's: leaves
// keep their ids, the applied interior nodes are compacted in id order, the new nodes
// follow in creation order; wedges likewise. The build order (Hierarchy::build_order) keeps
// the kept nodes in their build order, followed by the new nodes in creation order. Faces
// dead below the cut keep their death node; live faces take the death the builder gave
// their copy in the cut mesh. Geometric quadrics of the new nodes are the sums of their
// children's (quadrics are additive). Kept nodes keep their bounds (their subtrees are
// unchanged); the new nodes' are computed bottom-up from their children's stored ones by the
// recurrences of hierarchy_bounds.cpp (see there), with a child's stored error_bound
// standing in for its R: conservative and monotone like compute_bounds', at most slightly
// looser, and O(new nodes) instead of O(model). O(nodes + wedges + faces) copying plus the
// build of the cut.
#include <algorithm>
#include <cassert>
#include <cmath>

#include "bounds_merge.h"
#include "edit_internal.h"
#include "hierarchy_renumber.h"

namespace semisimp {
namespace {

// Bounds of nodes [first, node_count) from their children's stored bounds.
void bound_new_nodes(Hierarchy& r, uint32_t first) {
  const uint32_t N = r.node_count();
  r.error_bound.resize(N);
  r.sphere.resize(4 * size_t(N));
  r.cone.resize(4 * size_t(N));
  for (uint32_t n = first; n < N; ++n) detail::bound_from_children(r, n);
}

}  // namespace

Hierarchy rebuild_above_cut(const Hierarchy& h, const Mesh& mesh, uint32_t position, const BuildOptions& options,
                            std::vector<NodeId>* node_map) {
  std::string problem = check_hierarchy(h);
  if (problem.empty()) problem = check_build_order(h);
  if (!problem.empty()) throw Error(ErrorCode::kInvalidArgument, "rebuild: " + problem);
  Hierarchy r = detail::rebuild_above_valid_cut(h, mesh, position, options, node_map);
  if (std::string e = check_hierarchy(r); !e.empty() || !(e = check_build_order(r)).empty())
    throw Error(ErrorCode::kInvalidData, "rebuild: the grafted hierarchy is broken: " + e);
  return r;
}

Hierarchy detail::rebuild_above_valid_cut(const Hierarchy& h, const Mesh& mesh, uint32_t position,
                                          const BuildOptions& options, std::vector<NodeId>* node_map) {
  position = std::min<uint32_t>(position, uint32_t(h.order.size()));
  const uint32_t L = h.leaf_count, N = h.node_count(), W = h.wedge_count(), F = h.face_count;
  AppliedSet applied = applied_at_position(h, h.order, position);
  for (uint32_t n = 0; n < L; ++n) applied[n] = 1;
  CutMapping map;
  Mesh cut = extract_cut(h, mesh, applied, &map);
  Hierarchy hs;
  if (!options.partition.empty() && options.partition.size() != N)
    throw Error(ErrorCode::kInvalidArgument, "rebuild: the partition needs one label per node of the hierarchy");
  if (cut.face_count() > 0) {
    BuildOptions o = options;
    if (!options.partition.empty()) {  // per node of h -> per vertex of the cut mesh
      o.partition.resize(map.vertex_node.size());
      for (size_t i = 0; i < map.vertex_node.size(); ++i) o.partition[i] = options.partition[map.vertex_node[i].value];
    }
    o.vertex_quadrics.clear();
    if (!h.quadric.empty()) {  // continue the build from the cut's state
      o.vertex_quadrics.resize(10 * map.vertex_node.size());
      for (size_t i = 0; i < map.vertex_node.size(); ++i)
        std::copy_n(&h.quadric[10 * size_t(map.vertex_node[i].value)], 10, &o.vertex_quadrics[10 * i]);
    }
    hs = build_hierarchy(cut, o);
  }
  const uint32_t SL = hs.leaf_count, SW = hs.leaf_wedge_count;

  // Ids: kept nodes and wedges first (in id order), then the new ones.
  std::vector<uint32_t> nid(N, ~0u), wid(W, ~0u);
  uint32_t K = 0, KW = 0;
  for (uint32_t n = 0; n < N; ++n)
    if (applied[n]) nid[n] = K++;
  for (uint32_t w = 0; w < W; ++w)
    if (applied[h.wedge_node[w].value]) wid[w] = KW++;
  const uint32_t NN = K + hs.interior_count(), NW = KW + (hs.wedge_count() - SW);
  auto snode = [&](NodeId s) -> NodeId {  // a node of hs in the result
    if (!s.valid()) return NodeId();
    return s.value < SL ? NodeId(nid[map.vertex_node[s.value].value]) : NodeId(K + s.value - SL);
  };
  auto swedge = [&](WedgeId s) -> WedgeId {
    if (!s.valid()) return WedgeId();
    return s.value < SW ? WedgeId(wid[map.wedge_source[s.value].value]) : WedgeId(KW + s.value - SW);
  };
  std::vector<uint32_t> cut_vertex(N, ~0u), cut_wedge(W, ~0u);  // base id -> index in `cut`
  for (uint32_t i = 0; i < map.vertex_node.size(); ++i) cut_vertex[map.vertex_node[i].value] = i;
  for (uint32_t i = 0; i < map.wedge_source.size(); ++i) cut_wedge[map.wedge_source[i].value] = i;

  Hierarchy r;
  r.leaf_count = L;
  r.leaf_wedge_count = h.leaf_wedge_count;
  r.face_count = F;
  r.attributes = h.attributes;
  r.children.assign(2 * size_t(NN), NodeId());
  r.parent.assign(NN, NodeId());
  r.position.resize(3 * size_t(NN));
  r.qslim_error.resize(NN);
  const bool quadrics = !h.quadric.empty();
  if (quadrics) r.quadric.assign(10 * size_t(NN), 0.0);
  for (uint32_t n = 0; n < N; ++n) {
    if (nid[n] == ~0u) continue;
    const uint32_t m = nid[n];
    for (int k = 0; k < 2; ++k) {
      NodeId c = h.children[2 * size_t(n) + k];
      r.children[2 * size_t(m) + k] = c.valid() ? NodeId(nid[c.value]) : NodeId();
    }
    NodeId p = h.parent[n];
    if (p.valid() && applied[p.value])
      r.parent[m] = NodeId(nid[p.value]);
    else if (cut_vertex[n] != ~0u)
      r.parent[m] = snode(hs.parent[cut_vertex[n]]);
    std::copy_n(&h.position[3 * size_t(n)], 3, &r.position[3 * size_t(m)]);
    r.qslim_error[m] = h.qslim_error[n];
    if (quadrics) std::copy_n(&h.quadric[10 * size_t(n)], 10, &r.quadric[10 * size_t(m)]);
  }
  for (uint32_t s = SL; s < hs.node_count(); ++s) {
    const uint32_t m = K + s - SL;
    for (int k = 0; k < 2; ++k) r.children[2 * size_t(m) + k] = snode(hs.children[2 * size_t(s) + k]);
    r.parent[m] = snode(hs.parent[s]);
    std::copy_n(&hs.position[3 * size_t(s)], 3, &r.position[3 * size_t(m)]);
    r.qslim_error[m] = hs.qslim_error[s];
    if (quadrics)  // children come first, so their sums are ready
      for (int k = 0; k < 10; ++k)
        r.quadric[10 * size_t(m) + k] = r.quadric[10 * size_t(r.children[2 * size_t(m)].value) + k] +
                                        r.quadric[10 * size_t(r.children[2 * size_t(m) + 1].value) + k];
  }

  // Faces: dead below the cut keep their node; live ones take their copy's death.
  std::vector<uint32_t> cut_face(F, ~0u);
  for (uint32_t i = 0; i < map.face_source.size(); ++i) cut_face[map.face_source[i].value] = i;
  r.face_death.assign(F, NodeId());
  for (uint32_t f = 0; f < F; ++f) {
    NodeId d = h.face_death[f];
    if (cut_face[f] == ~0u)
      r.face_death[f] = d.valid() ? NodeId(nid[d.value]) : NodeId();
    else
      r.face_death[f] = snode(hs.face_death[cut_face[f]]);
  }
  r.faces_removed.assign(NN, 0);
  for (NodeId d : r.face_death)
    if (d.valid()) ++r.faces_removed[d.value];

  // Wedges and their attributes.
  r.wedge_node.resize(NW);
  r.wedge_parent.assign(NW, WedgeId());
  auto attr = [&](uint32_t bit, const auto& base, const auto& sub, auto& dst, size_t width) {
    if (!(h.attributes & bit)) return;
    dst.resize(width * NW);
    for (uint32_t w = 0; w < W; ++w)
      if (wid[w] != ~0u) std::copy_n(&base[width * w], width, &dst[width * wid[w]]);
    for (uint32_t s = SW; s < hs.wedge_count(); ++s) std::copy_n(&sub[width * s], width, &dst[width * (KW + s - SW)]);
  };
  for (uint32_t w = 0; w < W; ++w) {
    if (wid[w] == ~0u) continue;
    r.wedge_node[wid[w]] = NodeId(nid[h.wedge_node[w].value]);
    WedgeId p = h.wedge_parent[w];
    if (p.valid() && applied[h.wedge_node[p.value].value])
      r.wedge_parent[wid[w]] = WedgeId(wid[p.value]);
    else if (cut_wedge[w] != ~0u)
      r.wedge_parent[wid[w]] = swedge(hs.wedge_parent[cut_wedge[w]]);
  }
  for (uint32_t s = SW; s < hs.wedge_count(); ++s) {
    r.wedge_node[KW + s - SW] = snode(hs.wedge_node[s]);
    r.wedge_parent[KW + s - SW] = swedge(hs.wedge_parent[s]);
  }
  attr(kAttrNormal, h.normals, hs.normals, r.normals, 3);
  attr(kAttrUV0, h.uv0, hs.uv0, r.uv0, 2);
  attr(kAttrUV1, h.uv1, hs.uv1, r.uv1, 2);
  attr(kAttrColor, h.colors, hs.colors, r.colors, 4);
  attr(kAttrJoints, h.joints, hs.joints, r.joints, 4);
  attr(kAttrWeights, h.weights, hs.weights, r.weights, 4);

  r.order.reserve(NN - L);
  for (uint32_t k = 0; k < position; ++k) r.order.push_back(NodeId(nid[h.order[k].value]));
  for (NodeId s : hs.order) r.order.push_back(snode(s));
  // The build order: h's kept nodes in h's build order, then the rebuild's collapses (new
  // ids K, K + 1, ... are its creation order). Kept nodes are compacted in id order, so an
  // h whose build order is its id order gives the id order again: left empty.
  if (!h.build_order.empty()) {
    r.build_order.reserve(NN - L);
    for (NodeId n : h.build_order)
      if (applied[n.value]) r.build_order.push_back(NodeId(nid[n.value]));
    for (uint32_t m = K; m < NN; ++m) r.build_order.push_back(NodeId(m));
    detail::clear_build_order_if_id_order(r);
  }

  // Kept nodes keep their bounds; the new ones follow from them.
  r.error_bound.assign(NN, 0.0f);
  r.sphere.assign(4 * size_t(NN), 0.0f);
  r.cone.assign(4 * size_t(NN), 0.0f);
  for (uint32_t n = 0; n < N; ++n) {
    if (nid[n] == ~0u) continue;
    const uint32_t m = nid[n];
    r.error_bound[m] = h.error_bound[n];
    std::copy_n(&h.sphere[4 * size_t(n)], 4, &r.sphere[4 * size_t(m)]);
    std::copy_n(&h.cone[4 * size_t(n)], 4, &r.cone[4 * size_t(m)]);
  }
  bound_new_nodes(r, K);
  assert(check_hierarchy(r).empty() && check_build_order(r).empty());
  if (node_map) {
    node_map->assign(N, NodeId());
    for (uint32_t n = 0; n < N; ++n)
      if (nid[n] != ~0u) (*node_map)[n] = NodeId(nid[n]);
  }
  return r;
}

}  // namespace semisimp
