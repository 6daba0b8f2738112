// Streaming renumbering (EncodeOptions::renumber): new ids for leaves, interior nodes,
// wedges and faces such that the packed layout can leave them out (docs/format.md, 2.0
// "streaming ids").
//
// The streaming order (packed_shared.cpp) introduces every node once: the roots, then the
// two children of each split, coarse to fine. Numbering leaves, and separately interior
// nodes, in that order makes a child's id the next free id of its kind at its parent's
// split, so the file needs one bit per child (leaf or interior) instead of an id; faces
// numbered in the order the stream lists them (by the collapse that removes them) need no
// id at all. Like Draco and gltfpack reordering a mesh, this gives the same content up to
// a permutation: a vertex keeps its position and wedges, a face its corners (renamed, and
// rotated without changing the orientation) and material, the order list the same
// collapses.
//
// Two numberings, one for the file and one for the caller. The file's ("intro" ids,
// renumber_intro) numbers interior nodes coarse end first, which is what lets SKEL omit
// them. Engines and the authoring library want parents after children (a bottom-up sweep
// is one pass in id order), so what renumber_for_streaming returns and what the decoder of
// a streaming-ids file produces is the intro numbering followed by children_first():
// interior node n gets id L + its place in the order list (a valid order lists children
// first), interior wedges follow their new nodes, leaves, mesh wedges and faces keep their
// ids. The build order (Hierarchy::build_order) is mapped by both, made explicit first when
// it was the id order. Both maps are fixed points (the traversal visits the new ids in
// ascending order, and children_first depends only on the order list), so renumbering a
// renumbered asset changes nothing, which is what lets the decoder's result compare equal
// to this function's.
#include <new>

#include "packed.h"

namespace semisimp::format {

namespace detail {

namespace {

/// Moves row `from` of `src` (comps values per row) to row `to` of `dst`.
template <class T>
void move_row(const std::vector<T>& src, size_t from, std::vector<T>* dst, size_t to, size_t comps) {
  for (size_t k = 0; k < comps; ++k) (*dst)[to * comps + k] = src[from * comps + k];
}

/// Permutes the rows of wedge attribute blocks: mesh wedges stay mesh wedges, interior
/// wedges interior wedges (a renumbering keeps leaves leaves).
void permute_attributes(const WedgeAttributes& mesh_in, const WedgeAttributes& int_in, uint32_t Wm,
                        const std::vector<uint32_t>& wedge_new, WedgeAttributes* mesh_out, WedgeAttributes* int_out) {
  auto one = [&](std::vector<float> WedgeAttributes::*field, size_t comps) {
    const std::vector<float>& mi = mesh_in.*field;
    const std::vector<float>& ii = int_in.*field;
    std::vector<float>& mo = mesh_out->*field;
    std::vector<float>& io = int_out->*field;
    mo.assign(mi.size(), 0.0f);
    io.assign(ii.size(), 0.0f);
    if (mi.empty() && ii.empty()) return;
    for (uint32_t w = 0; w < wedge_new.size(); ++w) {
      const uint32_t n = wedge_new[w];
      if (w < Wm) move_row(mi, w, &mo, n, comps);
      else move_row(ii, w - Wm, &io, n - Wm, comps);
    }
  };
  one(&WedgeAttributes::normals, 3);
  one(&WedgeAttributes::uv0, 2);
  one(&WedgeAttributes::uv1, 2);
  one(&WedgeAttributes::colors, 4);
  one(&WedgeAttributes::weights, 4);
  mesh_out->joints.assign(mesh_in.joints.size(), 0);
  int_out->joints.assign(int_in.joints.size(), 0);
  if (!mesh_in.joints.empty() || !int_in.joints.empty())
    for (uint32_t w = 0; w < wedge_new.size(); ++w) {
      const uint32_t n = wedge_new[w];
      if (w < Wm) move_row(mesh_in.joints, w, &mesh_out->joints, n, 4);
      else move_row(int_in.joints, w - Wm, &int_out->joints, n - Wm, 4);
    }
}

/// Moves rows first + r of `v` (comps values each) to rows first + to[r], r < count, through
/// a scratch copy. Other rows stay.
template <class T>
void permute_rows(std::vector<T>* v, size_t comps, uint32_t first, const uint32_t* to, size_t count) {
  if (v->empty() || count == 0) return;
  const std::vector<T> old(v->begin() + ptrdiff_t(first * comps), v->begin() + ptrdiff_t((first + count) * comps));
  for (size_t r = 0; r < count; ++r)
    for (size_t k = 0; k < comps; ++k) (*v)[(first + to[r]) * comps + k] = old[r * comps + k];
}

}  // namespace

void children_first(Asset* a, Renumbering* map) {
  Hierarchy& h = a->hierarchy;
  const uint32_t L = h.leaf_count, N = h.node_count, I = N - L, Wm = a->mesh.wedge_count(), W = h.wedge_count();
  // Old id -> new id, for every node (leaves keep theirs).
  std::vector<uint32_t> nid(N);
  bool same = true;
  for (uint32_t n = 0; n < L; ++n) nid[n] = n;
  for (uint32_t i = 0; i < I; ++i) {
    nid[h.order[i]] = L + i;
    same = same && h.order[i] == L + i;
  }
  // Interior wedges by new node, ties by old id (counting sort); mesh wedges keep theirs.
  std::vector<uint32_t> wid(W);
  for (uint32_t w = 0; w < Wm; ++w) wid[w] = w;
  {
    std::vector<uint32_t> first(size_t(I) + 1, 0);
    for (uint32_t w = Wm; w < W; ++w) ++first[nid[h.wedge_node[w]] - L + 1];
    for (uint32_t i = 0; i < I; ++i) first[i + 1] += first[i];
    for (uint32_t w = Wm; w < W; ++w) {
      wid[w] = Wm + first[nid[h.wedge_node[w]] - L]++;
      same = same && wid[w] == w;
    }
  }
  if (map) {
    const uint32_t F = a->mesh.face_count();
    map->face.resize(F);
    for (uint32_t f = 0; f < F; ++f) map->face[f] = f;
    map->face_rotation.assign(F, 0);
  }
  if (same) {
    normalize_build_order(&h);
    if (map) {
      map->node = std::move(nid);
      map->wedge = std::move(wid);
    }
    return;
  }
  const uint32_t* to = nid.data() + L;  // new ids of the interior nodes L, L + 1, ...
  std::vector<uint32_t> rows(I);       // the same, as rows from L
  for (uint32_t i = 0; i < I; ++i) rows[i] = to[i] - L;
  permute_rows(&h.positions, 3, L, rows.data(), I);
  permute_rows(&h.error_bound, 1, L, rows.data(), I);
  permute_rows(&h.qslim_error, 1, L, rows.data(), I);
  permute_rows(&h.spheres, 4, L, rows.data(), I);
  permute_rows(&h.cones, 4, L, rows.data(), I);
  permute_rows(&h.quadrics, 10, L, rows.data(), I);
  auto id = [&](uint32_t n) { return n == kNone ? kNone : nid[n]; };
  {
    std::vector<uint32_t> old(h.children.begin() + ptrdiff_t(2 * size_t(L)), h.children.end());
    for (uint32_t i = 0; i < I; ++i) {
      h.children[2 * size_t(to[i])] = id(old[2 * size_t(i)]);
      h.children[2 * size_t(to[i]) + 1] = id(old[2 * size_t(i) + 1]);
    }
  }
  {
    std::vector<uint32_t> old(h.parent.begin() + ptrdiff_t(L), h.parent.end());
    for (uint32_t n = 0; n < L; ++n) h.parent[n] = id(h.parent[n]);
    for (uint32_t i = 0; i < I; ++i) h.parent[to[i]] = id(old[i]);
  }
  for (uint32_t i = 0; i < I; ++i) h.order[i] = L + i;
  if (h.build_order.empty())  // the old id order, made explicit before the ids change
    for (uint32_t i = 0; i < I; ++i) h.build_order.push_back(L + i);
  for (uint32_t& n : h.build_order) n = nid[n];
  normalize_build_order(&h);
  for (uint32_t& d : h.face_death) d = id(d);
  {
    std::vector<uint32_t> node(h.wedge_node.begin() + ptrdiff_t(Wm), h.wedge_node.end());
    std::vector<uint32_t> parent(h.wedge_parent.begin() + ptrdiff_t(Wm), h.wedge_parent.end());
    auto wp = [&](uint32_t p) { return p == kNone ? kNone : wid[p]; };
    for (uint32_t w = 0; w < Wm; ++w) h.wedge_parent[w] = wp(h.wedge_parent[w]);
    for (uint32_t w = Wm; w < W; ++w) {
      h.wedge_node[wid[w]] = nid[node[w - Wm]];
      h.wedge_parent[wid[w]] = wp(parent[w - Wm]);
    }
  }
  {
    std::vector<uint32_t> wrows(W - Wm);
    for (uint32_t w = Wm; w < W; ++w) wrows[w - Wm] = wid[w] - Wm;
    WedgeAttributes& iw = h.interior_wedges;
    permute_rows(&iw.normals, 3, 0, wrows.data(), wrows.size());
    permute_rows(&iw.uv0, 2, 0, wrows.data(), wrows.size());
    permute_rows(&iw.uv1, 2, 0, wrows.data(), wrows.size());
    permute_rows(&iw.colors, 4, 0, wrows.data(), wrows.size());
    permute_rows(&iw.joints, 4, 0, wrows.data(), wrows.size());
    permute_rows(&iw.weights, 4, 0, wrows.data(), wrows.size());
  }
  for (Partition& p : a->partitions)
    if (p.kind == kPartitionNodes)
      for (uint32_t& n : p.ids)
        if (n < N) n = nid[n];
  if (map) {
    map->node = std::move(nid);
    map->wedge = std::move(wid);
  }
}

Status renumber_intro(const Asset& in, Asset* out, Renumbering* map) {
  Status valid = validate(in);
  if (!valid.ok()) return Status(StatusCode::kInvalidArgument, "renumber_for_streaming: invalid asset: " + valid.message());
  if (!in.journal.empty())
    return make_error(StatusCode::kInvalidArgument,
                      "renumber_for_streaming: the asset has an edit journal, whose entries name node ids; "
                      "renumbering would break them (encode it without EncodeOptions::renumber)");
  const Mesh& m = in.mesh;
  const Hierarchy& h = in.hierarchy;
  const uint32_t L = h.leaf_count, N = h.node_count, I = N - L, Wm = m.wedge_count(), W = h.wedge_count();
  const uint32_t F = m.face_count();
  detail::Skeleton sk;
  detail::build_skeleton(L, N, Wm, h.children, h.order, h.wedge_node, &sk);

  Renumbering r;
  r.node.assign(N, kNone);
  uint32_t next_leaf = 0, next_interior = L;
  for (uint32_t x : sk.intro) r.node[x] = x < L ? next_leaf++ : next_interior++;
  // Wedges by new node, ties by old id (counting sort): wedge_node becomes non-decreasing.
  std::vector<uint32_t> first(size_t(N) + 1, 0);
  for (uint32_t w = 0; w < W; ++w) ++first[r.node[h.wedge_node[w]] + 1];
  for (uint32_t n = 0; n < N; ++n) first[n + 1] += first[n];
  r.wedge.assign(W, kNone);
  for (uint32_t w = 0; w < W; ++w) r.wedge[w] = first[r.node[h.wedge_node[w]]]++;
  // Corners rotated (orientation kept) so that a face removed by a collapse starts at its
  // corner in child0's subtree: the stream's corner symbol is then 0 or 1 (one bit, the
  // orientation: does child1's corner follow child0's?) instead of one of 6. Faces that do
  // not fit that pattern keep their order (symbol 6).
  r.face_rotation.assign(F, 0);
  std::vector<uint8_t> odd(F, 0);
  for (uint32_t f = 0; f < F; ++f) {
    const uint32_t d = h.face_death[f];
    if (d == kNone) continue;
    const uint32_t c0 = h.children[2 * size_t(d)], c1 = h.children[2 * size_t(d) + 1];
    int ia = -1, ib = -1, na = 0, nb = 0;
    for (int k = 0; k < 3; ++k) {
      const uint32_t leaf_dfs = sk.lo[h.wedge_node[m.corners[3 * size_t(f) + size_t(k)]]];
      if (leaf_dfs >= sk.lo[c0] && leaf_dfs < sk.hi[c0]) { ia = k; ++na; }
      if (leaf_dfs >= sk.lo[c1] && leaf_dfs < sk.hi[c1]) { ib = k; ++nb; }
    }
    if (na != 1 || nb != 1) continue;
    r.face_rotation[f] = uint8_t(ia);
    odd[f] = (ib - ia + 3) % 3 == 2 ? 1 : 0;
  }
  // Faces by streaming group (0: removed by no collapse; s + 1: by streaming step s), within
  // a group the even symbols first (a collapse's two faces then read "0 1"), ties by old id.
  std::vector<uint32_t> key_first(2 * (size_t(I) + 1) + 1, 0);
  auto key_of = [&](uint32_t f) {
    const uint32_t d = h.face_death[f];
    return 2 * (d == kNone ? 0u : I - sk.order_pos[d - L]) + odd[f];
  };
  for (uint32_t f = 0; f < F; ++f) ++key_first[key_of(f) + 1];
  for (size_t g = 0; g + 1 < key_first.size(); ++g) key_first[g + 1] += key_first[g];
  r.face.assign(F, kNone);
  for (uint32_t f = 0; f < F; ++f) r.face[f] = key_first[key_of(f)]++;

  auto node_id = [&](uint32_t n) { return n == kNone ? kNone : r.node[n]; };
  Asset a;
  a.mesh.attributes = m.attributes;
  a.mesh.materials = m.materials;
  a.mesh.positions.assign(m.positions.size(), 0.0f);
  for (uint32_t v = 0; v < L; ++v) move_row(m.positions, v, &a.mesh.positions, r.node[v], 3);
  a.mesh.wedge_vertex.assign(Wm, 0);
  for (uint32_t w = 0; w < Wm; ++w) a.mesh.wedge_vertex[r.wedge[w]] = r.node[m.wedge_vertex[w]];
  a.mesh.corners.assign(m.corners.size(), 0);
  a.mesh.face_material.assign(F, 0);
  for (uint32_t f = 0; f < F; ++f) {
    for (int k = 0; k < 3; ++k)
      a.mesh.corners[3 * size_t(r.face[f]) + size_t(k)] = r.wedge[m.corners[3 * size_t(f) + size_t((k + r.face_rotation[f]) % 3)]];
    a.mesh.face_material[r.face[f]] = m.face_material[f];
  }
  permute_attributes(m.wedges, h.interior_wedges, Wm, r.wedge, &a.mesh.wedges, &a.hierarchy.interior_wedges);

  Hierarchy& o = a.hierarchy;
  o.leaf_count = L;
  o.node_count = N;
  o.children.assign(h.children.size(), kNone);
  o.parent.assign(h.parent.size(), kNone);
  o.positions.assign(h.positions.size(), 0.0f);
  o.error_bound.assign(h.error_bound.size(), 0.0f);
  o.qslim_error.assign(h.qslim_error.size(), 0.0f);
  o.spheres.assign(h.spheres.size(), 0.0f);
  o.cones.assign(h.cones.size(), 0.0f);
  o.quadrics.assign(h.quadrics.size(), 0.0);
  for (uint32_t n = 0; n < N; ++n) {
    const size_t t = r.node[n];
    o.children[2 * t] = node_id(h.children[2 * size_t(n)]);
    o.children[2 * t + 1] = node_id(h.children[2 * size_t(n) + 1]);
    o.parent[t] = node_id(h.parent[n]);
    move_row(h.positions, n, &o.positions, t, 3);
    o.error_bound[t] = h.error_bound[n];
    o.qslim_error[t] = h.qslim_error[n];
    move_row(h.spheres, n, &o.spheres, t, 4);
    move_row(h.cones, n, &o.cones, t, 4);
    if (!h.quadrics.empty()) move_row(h.quadrics, n, &o.quadrics, t, 10);
  }
  o.wedge_node.assign(W, 0);
  o.wedge_parent.assign(W, kNone);
  for (uint32_t w = 0; w < W; ++w) {
    o.wedge_node[r.wedge[w]] = r.node[h.wedge_node[w]];
    const uint32_t p = h.wedge_parent[w];
    o.wedge_parent[r.wedge[w]] = p == kNone ? kNone : r.wedge[p];
  }
  o.face_death.assign(F, kNone);
  for (uint32_t f = 0; f < F; ++f) o.face_death[r.face[f]] = node_id(h.face_death[f]);
  o.order.resize(I);
  for (uint32_t i = 0; i < I; ++i) o.order[i] = r.node[h.order[i]];
  // Kept explicit in the file's numbering (whose id order is no order list); children_first
  // maps it on and normalizes it.
  o.build_order.resize(I);
  for (uint32_t i = 0; i < I; ++i) o.build_order[i] = r.node[h.build_order.empty() ? L + i : h.build_order[i]];

  a.partitions = in.partitions;
  for (Partition& p : a.partitions) {
    if (p.kind == kPartitionFaces)
      for (uint32_t& id : p.ids) id = r.face[id];
    else if (p.kind == kPartitionNodes)
      for (uint32_t& id : p.ids) id = r.node[id];
  }
  a.metadata = in.metadata;
  *out = std::move(a);
  if (map) *map = std::move(r);
  return Status::Ok();
}

}  // namespace detail

Status renumber_for_streaming(const Asset& in, Asset* out, Renumbering* map) {
  if (!out) return detail::make_error(StatusCode::kInvalidArgument, "renumber_for_streaming: out is null");
  try {
    Renumbering intro, second;
    SEMISIMP_RETURN_IF_ERROR(detail::renumber_intro(in, out, map ? &intro : nullptr));
    detail::children_first(out, map ? &second : nullptr);
    if (map) {
      for (uint32_t& n : intro.node) n = second.node[n];
      for (uint32_t& w : intro.wedge) w = second.wedge[w];
      *map = std::move(intro);
    }
    return Status::Ok();
  } catch (const std::bad_alloc&) {
    return detail::make_error(StatusCode::kLimitExceeded, "renumber_for_streaming: out of memory");
  }
}

}  // namespace semisimp::format
