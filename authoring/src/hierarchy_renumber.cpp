// Depth-first memory order of a mesh and its hierarchy (renumber_depth_first).
//
// A view-dependent cut changes where the camera looks: the nodes split or collapsed in one
// frame are neighbours on the surface, so a numbering in which each subtree is one
// contiguous range of ids puts what one frame touches on few cache lines: the locality
// argument of cache-aware mesh and hierarchy layouts (e.g. Yoon, Lindstrom, Pascucci &
// Manocha 2005, "Cache-Oblivious Mesh Layouts"), here with the simplest such layout, the
// depth-first order of Li & Watson's hierarchy (§5.1):
//  * leaves (mesh vertices) in the order a depth-first walk from the roots meets them,
//    child 0 first; trees in the order of their smallest old leaf id;
//  * interior nodes in that walk's post-order (interior_post_order: a subtree's interior
//    nodes are the range ending at its root) or in their old relative order; the build
//    order (Hierarchy::build_order) is recorded first and mapped, so automatic_order(h)
//    names the same collapses in the same order either way;
//  * wedges by their new node (leaf wedges among leaf wedges, interior among interior),
//    ties by old id; faces by their new death node, ties by old id, faces that never die last.
// Invariants kept: a parent's id is above its children's and a wedge's parent's above its
// own (check_hierarchy), leaves are still the mesh's vertices and leaf wedges its wedges,
// and the order list and build order name the same collapses; every cut is the same cut
// up to the map.
// Every sort is a stable counting sort by the new node id: O(nodes + wedges + faces).
// Renumbering an already renumbered pair changes nothing (the walk meets the trees and
// children in id order again).
#include <algorithm>

#include "semisimp/authoring.h"
#include "hierarchy_renumber.h"

namespace semisimp {
namespace {

// new id → old id of [0, count) sorted stably by key(old) ∈ [0, keys).
template <class Key>
std::vector<uint32_t> stable_by_key(uint32_t count, uint32_t keys, Key key) {
  std::vector<uint32_t> start(size_t(keys) + 2, 0), out(count);
  for (uint32_t i = 0; i < count; ++i) start[size_t(key(i)) + 1]++;
  for (size_t k = 1; k < start.size(); ++k) start[k] += start[k - 1];
  for (uint32_t i = 0; i < count; ++i) out[start[key(i)]++] = i;
  return out;
}

// Old → new from new → old, offset by `first` on both sides.
void invert_into(const std::vector<uint32_t>& new_to_old, uint32_t first, std::vector<uint32_t>& old_to_new) {
  for (uint32_t i = 0; i < new_to_old.size(); ++i) old_to_new[first + new_to_old[i]] = first + i;
}

// Moves the `width`-wide records of `a` so that record i lands at to[i].
template <class T>
void permute(std::vector<T>& a, size_t width, const std::vector<uint32_t>& to, size_t count) {
  if (a.empty()) return;
  std::vector<T> b(a.size());
  for (size_t i = 0; i < count; ++i) std::copy_n(&a[width * i], width, &b[width * to[i]]);
  a.swap(b);
}

}  // namespace

namespace detail {

void clear_build_order_if_id_order(Hierarchy& h) {
  for (size_t i = 0; i < h.build_order.size(); ++i)
    if (h.build_order[i].value != h.leaf_count + i) return;
  h.build_order.clear();
}

// Moves every per-node, per-wedge and per-face array of h to the new ids (old → new maps;
// an empty fid keeps the faces' ids) and maps the ids stored in them. One list of the
// Hierarchy's arrays for every renumbering (depth-first here, children-first in lodh_io.cpp).
// An id out of range is left as it is, for check_hierarchy to name.
void permute_hierarchy(Hierarchy& h, const std::vector<uint32_t>& nid, const std::vector<uint32_t>& wid,
                       const std::vector<uint32_t>& fid) {
  const uint32_t N = h.node_count(), W = h.wedge_count(), F = h.face_count, L = h.leaf_count;
  auto map_node = [&](NodeId x) { return x.valid() && x.value < N ? NodeId(nid[x.value]) : x; };
  // An empty build order is the id order: made explicit when interior ids move, so it
  // names the same collapses afterwards, and cleared when it is the id order again.
  bool interior_moves = false;
  for (uint32_t n = L; n < N && !interior_moves; ++n) interior_moves = nid[n] != n;
  if (h.build_order.empty() && interior_moves) h.build_order = automatic_order(h);
  for (auto& n : h.build_order) n = map_node(n);
  clear_build_order_if_id_order(h);
  auto map_wedge = [&](WedgeId x) { return x.valid() && x.value < W ? WedgeId(wid[x.value]) : x; };
  for (auto& c : h.children) c = map_node(c);
  for (auto& p : h.parent) p = map_node(p);
  permute(h.children, 2, nid, N);
  permute(h.parent, 1, nid, N);
  permute(h.position, 3, nid, N);
  permute(h.quadric, 10, nid, N);
  permute(h.qslim_error, 1, nid, N);
  permute(h.error_bound, 1, nid, N);
  permute(h.sphere, 4, nid, N);
  permute(h.cone, 4, nid, N);
  permute(h.faces_removed, 1, nid, N);
  for (auto& d : h.face_death) d = map_node(d);
  if (!fid.empty()) permute(h.face_death, 1, fid, F);
  for (auto& n : h.wedge_node) n = map_node(n);
  permute(h.wedge_node, 1, wid, W);
  for (auto& w : h.wedge_parent) w = map_wedge(w);
  permute(h.wedge_parent, 1, wid, W);
  permute(h.normals, 3, wid, W);
  permute(h.uv0, 2, wid, W);
  permute(h.uv1, 2, wid, W);
  permute(h.colors, 4, wid, W);
  permute(h.joints, 4, wid, W);
  permute(h.weights, 4, wid, W);
  for (auto& n : h.order) n = map_node(n);
}

}  // namespace detail

void renumber_depth_first(Mesh& mesh, Hierarchy& h, const DepthFirstOptions& options, IdRenumbering* map) {
  std::string e = check_hierarchy(h);
  if (e.empty()) e = check_build_order(h);
  if (!e.empty()) throw Error(ErrorCode::kInvalidData, "renumber_depth_first: hierarchy: " + e);
  if (mesh.vertex_count() != h.leaf_count || mesh.wedge_count() != h.leaf_wedge_count ||
      mesh.face_count() != h.face_count || mesh.attributes != h.attributes)
    throw Error(ErrorCode::kInvalidData,
                "renumber_depth_first: the mesh (" + std::to_string(mesh.vertex_count()) + " vertices, " +
                    std::to_string(mesh.wedge_count()) + " wedges, " + std::to_string(mesh.face_count()) +
                    " faces) is not the hierarchy's source (" + std::to_string(h.leaf_count) + " leaves, " +
                    std::to_string(h.leaf_wedge_count) + " leaf wedges, " + std::to_string(h.face_count) + " faces)");
  validate_mesh(mesh, "renumber_depth_first: mesh");
  const uint32_t L = h.leaf_count, N = h.node_count(), W = h.wedge_count(), LW = h.leaf_wedge_count,
                 F = h.face_count;

  // Trees by their smallest leaf (children have smaller ids than parents: one pass).
  std::vector<uint32_t> low(N);
  for (uint32_t n = 0; n < N; ++n)
    low[n] = n < L ? n
                   : std::min(low[h.children[2 * size_t(n)].value], low[h.children[2 * size_t(n) + 1].value]);
  std::vector<uint32_t> roots;
  for (uint32_t n = 0; n < N; ++n)
    if (!h.parent[n].valid()) roots.push_back(n);
  std::sort(roots.begin(), roots.end(), [&](uint32_t a, uint32_t b) { return low[a] < low[b]; });

  // The walk: post-order with an explicit stack (a node is numbered once both children are).
  std::vector<uint32_t> nid(N, ~0u), stack, post;  // post: interior nodes in post-order
  post.reserve(N - L);
  uint32_t next_leaf = 0;
  for (uint32_t r : roots) {
    stack.push_back(r);
    while (!stack.empty()) {
      const uint32_t n = stack.back();
      if (n < L) {
        nid[n] = next_leaf++;
        stack.pop_back();
        continue;
      }
      const uint32_t a = h.children[2 * size_t(n)].value, b = h.children[2 * size_t(n) + 1].value;
      if (nid[a] == ~0u) {
        stack.push_back(a);
      } else if (nid[b] == ~0u) {
        stack.push_back(b);
      } else {
        nid[n] = 0;  // visited; its final id below
        post.push_back(n);
        stack.pop_back();
      }
    }
  }
  if (options.interior_post_order)
    for (uint32_t i = 0; i < post.size(); ++i) nid[post[i]] = L + i;
  else
    for (uint32_t n = L; n < N; ++n) nid[n] = n;

  std::vector<uint32_t> wid(W), fid(F);
  invert_into(stable_by_key(LW, L, [&](uint32_t w) { return nid[h.wedge_node[w].value]; }), 0, wid);
  invert_into(stable_by_key(W - LW, N - L, [&](uint32_t i) { return nid[h.wedge_node[LW + i].value] - L; }), LW, wid);
  invert_into(stable_by_key(F, N, [&](uint32_t f) {
                const NodeId d = h.face_death[f];
                return d.valid() ? nid[d.value] : N;
              }),
              0, fid);

  auto map_wedge = [&](WedgeId x) { return x.valid() ? WedgeId(wid[x.value]) : x; };
  // Mesh: vertices are the leaves, wedges the leaf wedges.
  permute(mesh.positions, 3, nid, L);
  for (auto& v : mesh.wedge_vertex) v = VertexId(nid[v.value]);
  permute(mesh.wedge_vertex, 1, wid, LW);
  permute(mesh.normals, 3, wid, LW);
  permute(mesh.uv0, 2, wid, LW);
  permute(mesh.uv1, 2, wid, LW);
  permute(mesh.colors, 4, wid, LW);
  permute(mesh.joints, 4, wid, LW);
  permute(mesh.weights, 4, wid, LW);
  for (auto& c : mesh.corners) c = map_wedge(c);
  permute(mesh.corners, 3, fid, F);
  permute(mesh.face_material, 1, fid, F);
  detail::permute_hierarchy(h, nid, wid, fid);
  if (map) {
    map->node = std::move(nid);
    map->wedge = std::move(wid);
    map->face = std::move(fid);
  }
}

}  // namespace semisimp
