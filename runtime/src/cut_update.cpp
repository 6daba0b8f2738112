// Incremental cut update: split and collapse one node of a per-instance cut and keep the
// render buffers of the cut exact, at a cost proportional to the faces around the change.
//
// Method. A face is in the cut exactly when its death node is not applied (Li & Watson
// §5.1; docs/hierarchy.md). Each corner of an alive face is drawn with its *cut wedge*:
// the highest wedge on the chain from the corner's leaf wedge up the wedge hierarchy whose
// node is applied (a chain can stop early at a retired wedge; its vertex then sits at the
// cut node above it). The instance keeps, per wedge in use, an intrusive list of the
// corners using it and one vertex slot, and per cut node an intrusive list of the wedges
// in use whose vertices sit at it. Then:
//  * collapse (a, b → n): the faces whose death node is n leave the cut; the corners of
//    every wedge listed at a or b move to the wedge's parent (a wedge of n), or, for a
//    retired wedge, the wedge stays and its vertex moves to n. Nothing else changes.
//  * split (n → a, b): the corners of each wedge of n move to the child wedge whose
//    leaf-wedge interval holds the corner's leaf wedge (one comparison per child); retired
//    wedges below n move to a or b by the nodes' leaf intervals; the faces whose death
//    node is n enter, their corners found by walking up from their leaf wedges.
// So the work is O(faces around the changed node) plus, for the (about two) faces a split
// adds, a short walk from the last cut wedge of their leaf wedges. Freed vertex and face slots
// are filled by moving the last slot in, so both buffers stay dense; every written slot is
// marked dirty for refresh(). No allocation: every array is sized at Instance::create.
//
// Fold-overs. Without Hoppe's vsplit neighbourhood records, legality is checked directly
// (an "equal check"): with check_foldover, an operation is refused when a face that
// survives it would turn against its original face (the dot product of its normal with
// the original face's, HierarchyData::face_normal, goes from > 0 to <= 0: reversed or
// flattened). select() checks only its collapses this way; its splits are made and the
// faces they leave turned are repaired by further splits (cut_select.cpp).
// Every operation first stamps (nbr_stamp) the cut nodes of each face with a corner at the
// changed node(s), and of the faces it adds: a node whose stamp has not moved has the same
// faces around it at the same positions, so select() can trust a remembered refusal. The
// checks gather the corners around the node first and then read their faces' slots, index
// rows and vertices in independent loops (chunk_folds), so misses of different faces overlap.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <type_traits>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "internal.h"

namespace semisimp::runtime {
namespace {

// The per-instance arrays are read at random (a few lines per corner moved) and span a few
// hundred MB on a 1M-face model: with 4 KB pages nearly every such read also misses the TLB.
// Arrays of 4 MB or more are therefore reserved first and marked for transparent huge pages
// before their first write (Linux madvise; a hint, ignored where unsupported), then filled.
template <class T>
void reserve_huge(std::vector<T>& v, size_t n) {
  v.reserve(n);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  const size_t bytes = n * sizeof(T);
  if (bytes >= (size_t(4) << 20)) {
    const uintptr_t page = 4096, lo = (reinterpret_cast<uintptr_t>(v.data()) + page - 1) & ~(page - 1),
                    hi = (reinterpret_cast<uintptr_t>(v.data()) + bytes) & ~(page - 1);
    if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
  }
#endif
}
template <class T>
void assign_huge(std::vector<T>& v, size_t n, const std::type_identity_t<T>& value) {
  reserve_huge(v, n);
  v.assign(n, value);
}

inline void mark_vertex(InstanceData& s, uint32_t slot) {
  if (!s.vdirty[slot]) {
    s.vdirty[slot] = 1;
    s.vdirty_list.push_back(slot);
  }
}
inline void mark_face(InstanceData& s, uint32_t slot) {
  if (!s.fdirty[slot]) {
    s.fdirty[slot] = 1;
    s.fdirty_list.push_back(slot);
  }
}

}  // namespace

void write_vertex(InstanceData& s, uint32_t slot) noexcept {
  const HierarchyData& h = *s.h;
  std::memcpy(&s.vertices[size_t(slot) * h.stride], node_position(s, s.slot_node[slot]), 3 * sizeof(float));
  if (h.attributes) write_vertex_attributes(s, slot);
  mark_vertex(s, slot);
}

void write_vertex_attributes(InstanceData& s, uint32_t slot) noexcept {
  copy_wedge_attributes(*s.h, s.slot_wedge[slot], &s.vertices[size_t(slot) * s.h->stride]);
}

namespace {

// Wedges in use, listed at their cut node.
void link_wedge(InstanceData& s, uint32_t w, uint32_t node) {
  s.wedge_cutnode[w] = node;
  s.wedge_wprev[w] = kNone;
  s.wedge_wnext[w] = s.node_whead[node];
  if (s.node_whead[node] != kNone) s.wedge_wprev[s.node_whead[node]] = w;
  s.node_whead[node] = w;
}
void unlink_wedge(InstanceData& s, uint32_t w) {
  uint32_t p = s.wedge_wprev[w], n = s.wedge_wnext[w];
  if (p != kNone) s.wedge_wnext[p] = n;
  else s.node_whead[s.wedge_cutnode[w]] = n;
  if (n != kNone) s.wedge_wprev[n] = p;
  s.wedge_cutnode[w] = kNone;
}

inline void write_index(InstanceData& s, uint32_t c) {
  const uint32_t slot = s.face_slot[c / 3];
  s.indices[3 * size_t(slot) + c % 3] = s.wedge_slot[s.corner[c].wedge];
  mark_face(s, slot);
}

void alloc_vertex(InstanceData& s, uint32_t w, uint32_t cutnode) {
  uint32_t slot;
  if (!s.vholes.empty()) {
    slot = s.vholes.back();
    s.vholes.pop_back();
  } else {
    slot = s.vertex_count++;
  }
  s.wedge_slot[w] = slot;
  s.slot_wedge[slot] = w;
  s.slot_node[slot] = cutnode;
  link_wedge(s, w, cutnode);
  write_vertex(s, slot);
}

// The vertex in slot `from` moves to slot `to` (free): its data, and the indices of the
// corners drawn with it.
void move_vertex(InstanceData& s, uint32_t from, uint32_t to) {
  const uint32_t moved = s.slot_wedge[from], stride = s.h->stride;
  s.slot_wedge[to] = moved;
  s.slot_node[to] = s.slot_node[from];
  s.wedge_slot[moved] = to;
  std::memcpy(&s.vertices[size_t(to) * stride], &s.vertices[size_t(from) * stride], stride * sizeof(float));
  mark_vertex(s, to);
  for (uint32_t c = s.wedge_head[moved]; c != kNone; c = s.corner[c].next) write_index(s, c);
}

// Inside a batch (s.batch_active) a freed slot is left as a hole for the
// next allocation (a split frees its node's vertices and allocates its children's: no
// vertex has to move), and fill_vertex_holes() closes the holes left at the end by moving
// the last slots in; otherwise the last slot fills the freed one at once.
void free_vertex(InstanceData& s, uint32_t w) {
  const uint32_t slot = s.wedge_slot[w];
  unlink_wedge(s, w);
  s.wedge_slot[w] = kNone;
  if (s.batch_active) {
    s.slot_wedge[slot] = kNone;
    s.vholes.push_back(slot);  // within the capacity reserved at create (one per slot)
    return;
  }
  const uint32_t last = --s.vertex_count;
  if (slot != last) move_vertex(s, last, slot);
}

void fill_vertex_holes(InstanceData& s) {
  if (s.vholes.empty()) return;
  std::sort(s.vholes.begin(), s.vholes.end());
  const uint32_t live = s.vertex_count - uint32_t(s.vholes.size());
  uint32_t from = s.vertex_count;
  for (uint32_t hole : s.vholes) {
    if (hole >= live) break;
    do --from;
    while (s.slot_wedge[from] == kNone);
    move_vertex(s, from, hole);
  }
  s.vertex_count = live;
  s.vholes.clear();
}

void attach(InstanceData& s, uint32_t c, uint32_t w, uint32_t cutnode) {
  s.corner[c].wedge = w;
  s.leaf_hint[s.corner[c].leaf] = w;
  s.corner[c].prev = kNone;
  s.corner[c].next = s.wedge_head[w];
  if (s.wedge_head[w] != kNone) s.corner[s.wedge_head[w]].prev = c;
  s.wedge_head[w] = c;
  if (s.wedge_slot[w] == kNone) alloc_vertex(s, w, cutnode);
  write_index(s, c);
}

void detach(InstanceData& s, uint32_t c) {
  const uint32_t w = s.corner[c].wedge, p = s.corner[c].prev, n = s.corner[c].next;
  if (p != kNone) s.corner[p].next = n;
  else s.wedge_head[w] = n;
  if (n != kNone) s.corner[n].prev = p;
  s.corner[c].wedge = kNone;
  if (s.wedge_head[w] == kNone) free_vertex(s, w);
}

// The cut wedge and cut node of a corner. The walk starts at the last cut wedge any corner
// of the same leaf wedge was given (a wedge on the leaf wedge's chain): down to the child
// holding the leaf wedge while its node is not applied, then up while the parent's node
// is. A face a split adds usually shares its corners' leaf wedges with faces in the cut,
// so the walk is a step or two rather than the depth of the tree.
// `from`, when not kNone, is a wedge known to be on the chain (the corner's previous cut
// wedge), used instead of the hint.
void walk_corner(const InstanceData& s, uint32_t c, uint32_t* wedge, uint32_t* node, uint32_t from = kNone) {
  const HierarchyData& h = *s.h;
  const uint32_t leaf = s.corner[c].leaf;
  uint32_t w = from != kNone ? from : s.leaf_hint[leaf] != kNone ? s.leaf_hint[leaf] : leaf;
  while (!s.applied[h.wedge_node[w]]) {
    uint32_t down = leaf;
    for (uint32_t i = h.wchild_offset[w]; i < h.wchild_offset[w + 1]; ++i)
      if (h.wedge_contains(h.wchild[i], leaf)) {
        down = h.wchild[i];
        break;
      }
    w = down;
  }
  while (h.wedge_parent[w] != kNone && s.applied[h.wedge_node[h.wedge_parent[w]]]) w = h.wedge_parent[w];
  *wedge = w;
  if (s.wedge_slot[w] != kNone) {
    *node = s.wedge_cutnode[w];
  } else if (h.wedge_parent[w] != kNone) {
    *node = h.wedge_node[w];  // its parent wedge's node is not applied: its own is a cut node
  } else {                    // retired: the cut node is above it
    uint32_t n = h.wedge_node[w];
    while (h.parent[n] != kNone && s.applied[h.parent[n]]) n = h.parent[n];
    *node = n;
  }
}

void add_face(InstanceData& s, uint32_t f) {
  const uint32_t slot = s.face_count++;
  s.face_slot[f] = slot;
  s.slot_face[slot] = f;
  for (uint32_t k = 0; k < 3; ++k) {
    uint32_t w, n;
    walk_corner(s, 3 * f + k, &w, &n);
    attach(s, 3 * f + k, w, n);
  }
}

void remove_face(InstanceData& s, uint32_t f) {
  for (uint32_t k = 0; k < 3; ++k) detach(s, 3 * f + k);
  const uint32_t slot = s.face_slot[f], last = --s.face_count;
  s.face_slot[f] = kNone;
  if (slot == last) return;
  const uint32_t moved = s.slot_face[last];
  s.slot_face[slot] = moved;
  s.face_slot[moved] = slot;
  for (int k = 0; k < 3; ++k) s.indices[3 * size_t(slot) + k] = s.indices[3 * size_t(last) + k];
  mark_face(s, slot);
}

void front_add(InstanceData& s, uint32_t n) {
  s.front_pos[n] = uint32_t(s.front.size());
  s.front.push_back(n);
  s.finfo.emplace_back();
  fill_front_info(s, s.front_pos[n]);
}
void front_remove(InstanceData& s, uint32_t n) {
  uint32_t i = s.front_pos[n];
  const size_t c = s.pass_cursor;
  if (i < c && c < s.front.size()) {
    // A hole among the slots select()'s pass has visited while unvisited ones remain after
    // the cursor: the last visited node fills it, the last node (unvisited) takes that node's
    // slot below, and the cursor steps back onto it (InstanceData::pass_cursor).
    const uint32_t j = uint32_t(c - 1);
    if (j != i) {
      const uint32_t m = s.front[j];
      s.front[i] = m;
      s.finfo[i] = s.finfo[j];
      s.skip[i] = s.skip[j];
      s.front_pos[m] = i;
      i = j;
    }
    s.pass_cursor = j;
  }
  const uint32_t last = s.front.back();
  s.front[i] = last;
  s.finfo[i] = s.finfo.back();
  s.skip[i] = s.skip.back();
  s.front_pos[last] = i;
  s.front.pop_back();
  s.finfo.pop_back();
  s.skip.pop_back();
  s.front_pos[n] = kNone;
}

// Face f's original normal (HierarchyData::face_normal, snorm8); false for a degenerate face.
// With position overrides, the normal of the face as its leaves are drawn (overridden leaves
// where they are), packed the same way.
inline bool original_normal(const InstanceData& s, uint32_t f, float o[3]) {
  const HierarchyData& h = *s.h;
  uint32_t q = h.face_normal[f];
  if (!s.ovr_nodes.empty()) {
    const float* p[3];
    for (int k = 0; k < 3; ++k) p[k] = node_position(s, h.wedge_node[h.corners[3 * size_t(f) + k]]);
    q = pack_normal(p[0], p[1], p[2]);
  }
  if (q == 0) return false;
  for (int i = 0; i < 3; ++i) o[i] = float(int8_t(uint8_t(q >> (8 * i))));
  return true;
}

// Whether alive face f, as the cut draws it now, faces against its original face.
inline bool turned(const InstanceData& s, uint32_t f) {
  const HierarchyData& h = *s.h;
  float o[3];
  if (!original_normal(s, f, o)) return false;
  const uint32_t* row = &s.indices[3 * size_t(s.face_slot[f])];
  const float* p0 = &s.vertices[size_t(row[0]) * h.stride];
  const float* p1 = &s.vertices[size_t(row[1]) * h.stride];
  const float* p2 = &s.vertices[size_t(row[2]) * h.stride];
  double n[3];
  triangle_normal(p0, p1, p2, n);
  return o[0] * n[0] + o[1] * n[1] + o[2] * n[2] <= 0;
}

// Whether a face that survives an operation would turn against its original face (its
// normal's dot product with the original's goes from positive to <= 0: reversed or flat):
// the vertices at node `from` (or `from2`) drawn at the position chosen by `moved`.
template <class Moved>
bool folds(const InstanceData& s, uint32_t f, Moved&& moved) {
  const HierarchyData& h = *s.h;
  const uint32_t slot = s.face_slot[f];
  float before[3][3], after[3][3];
  for (uint32_t k = 0; k < 3; ++k) {
    const uint32_t v = s.indices[3 * size_t(slot) + k];
    const float* p = &s.vertices[size_t(v) * h.stride];
    const float* q = moved(s.slot_node[v], 3 * f + k);
    for (int i = 0; i < 3; ++i) {
      before[k][i] = p[i];
      after[k][i] = q ? q[i] : p[i];
    }
  }
  double nb[3], na[3];
  triangle_normal(before[0], before[1], before[2], nb);
  triangle_normal(after[0], after[1], after[2], na);
  float o[3];
  if (!original_normal(s, f, o)) return false;
  return o[0] * nb[0] + o[1] * nb[1] + o[2] * nb[2] > 0 && o[0] * na[0] + o[1] * na[1] + o[2] * na[2] <= 0;
}

// The faces a fold-over check reads are gathered first (one walk of the corner lists) and
// checked kFoldChunk at a time: their slots, index rows and vertices are fetched in
// independent loops, so the cache misses of different faces overlap instead of forming one
// dependent chain per face. Same faces, same order, same answer as checking them one by one.
constexpr uint32_t kFoldChunk = 64;

template <class Moved, class Fetch>
bool chunk_folds(const InstanceData& s, const uint32_t* corners, uint32_t count, Moved&& moved, Fetch&& fetch) {
  const HierarchyData& h = *s.h;
  uint32_t slot[kFoldChunk];
  for (uint32_t k = 0; k < count; ++k) slot[k] = s.face_slot[corners[k] / 3];
  for (uint32_t k = 0; k < count; ++k) {
    fetch(corners[k]);
    const uint32_t* row = &s.indices[3 * size_t(slot[k])];
    for (uint32_t j = 0; j < 3; ++j) {
      __builtin_prefetch(&s.vertices[size_t(row[j]) * h.stride]);
      __builtin_prefetch(&s.slot_node[row[j]]);
    }
  }
  for (uint32_t k = 0; k < count; ++k) {
    const uint32_t* row = &s.indices[3 * size_t(slot[k])];
    for (uint32_t j = 0; j < 3; ++j) __builtin_prefetch(&s.nbr_stamp[s.slot_node[row[j]]], 1);
    if (folds(s, corners[k] / 3, moved)) return true;
  }
  return false;
}

bool collapse_folds(const InstanceData& s, uint32_t n, uint32_t a, uint32_t b) {
  const HierarchyData& h = *s.h;
  auto moved = [&](uint32_t node, uint32_t) -> const float* {
    return node == a || node == b ? node_position(s, n) : nullptr;
  };
  // The faces that leave with the collapse (death n) are n's added faces: compared here
  // instead of reading face_death (one more random line per corner).
  const uint32_t* gone = h.added_faces.data() + h.added_offset[n];
  const uint32_t gone_count = h.added_offset[n + 1] - h.added_offset[n];
  // The corner moves that follow a passing check set the leaf's hint and mark the face's slot.
  auto fetch = [&](uint32_t c) {
    __builtin_prefetch(&s.leaf_hint[s.corner[c].leaf], 1);
    __builtin_prefetch(&s.fdirty[s.face_slot[c / 3]], 1);
  };
  uint32_t buf[kFoldChunk], count = 0;
  for (uint32_t x : {a, b})
    for (uint32_t w = s.node_whead[x]; w != kNone; w = s.wedge_wnext[w])
      for (uint32_t c = s.wedge_head[w]; c != kNone; c = s.corner[c].next) {
        const uint32_t f = c / 3;
        bool leaves = false;
        for (uint32_t i = 0; i < gone_count; ++i) leaves |= gone[i] == f;
        if (leaves) continue;
        buf[count++] = c;
        if (count == kFoldChunk) {
          if (chunk_folds(s, buf, count, moved, fetch)) return true;
          count = 0;
        }
      }
  return count && chunk_folds(s, buf, count, moved, fetch);
}

bool split_folds(const InstanceData& s, uint32_t n, uint32_t a, uint32_t b) {
  const HierarchyData& h = *s.h;
  auto moved = [&](uint32_t node, uint32_t corner) -> const float* {
    if (node != n) return nullptr;
    return node_position(s, h.node_contains(a, h.wedge_node[s.corner[corner].leaf]) ? a : b);
  };
  // moved() of a corner at n reads its leaf wedge's node and that node's leaf interval.
  // The corner moves that follow a passing check read the leaf's interval and hint and
  // mark the face's slot.
  auto fetch = [&](uint32_t c) {
    const uint32_t leaf = s.corner[c].leaf;
    __builtin_prefetch(&h.node_lo[h.wedge_node[leaf]]);
    __builtin_prefetch(&h.wedge_lo[leaf]);
    __builtin_prefetch(&s.leaf_hint[leaf], 1);
    __builtin_prefetch(&s.fdirty[s.face_slot[c / 3]], 1);
  };
  uint32_t buf[kFoldChunk], count = 0;
  for (uint32_t w = s.node_whead[n]; w != kNone; w = s.wedge_wnext[w])
    for (uint32_t c = s.wedge_head[w]; c != kNone; c = s.corner[c].next) {
      __builtin_prefetch(&h.wedge_node[s.corner[c].leaf]);
      buf[count++] = c;
      if (count == kFoldChunk) {
        if (chunk_folds(s, buf, count, moved, fetch)) return true;
        count = 0;
      }
    }
  return count && chunk_folds(s, buf, count, moved, fetch);
}

// Stamps the cut nodes of every corner of the face in slot `slot`.
inline void stamp_face(InstanceData& s, uint32_t slot) {
  for (uint32_t k = 0; k < 3; ++k) s.nbr_stamp[s.slot_node[s.indices[3 * size_t(slot) + k]]] = s.op_serial;
}

}  // namespace

void next_serial(InstanceData& s) noexcept {
  if (++s.op_serial == 0) forget_refusals(s);
}
void stamp_faces_at(InstanceData& s, uint32_t node) noexcept {
  for (uint32_t w = s.node_whead[node]; w != kNone; w = s.wedge_wnext[w])
    for (uint32_t c = s.wedge_head[w]; c != kNone; c = s.corner[c].next) stamp_face(s, s.face_slot[c / 3]);
}

void forget_refusals(InstanceData& s) noexcept {
  std::fill(s.nbr_stamp.begin(), s.nbr_stamp.end(), 1u);
  s.op_serial = 2;
}

uint32_t turned_face_at(const InstanceData& s, uint32_t n) noexcept {
  for (uint32_t w = s.node_whead[n]; w != kNone; w = s.wedge_wnext[w])
    for (uint32_t c = s.wedge_head[w]; c != kNone; c = s.corner[c].next)
      if (turned(s, c / 3)) return c / 3;
  return kNone;
}

uint32_t coarsest_corner(const InstanceData& s, uint32_t f) noexcept {
  const HierarchyData& h = *s.h;
  const uint32_t* row = &s.indices[3 * size_t(s.face_slot[f])];
  uint32_t best = kNone;
  for (uint32_t k = 0; k < 3; ++k) {
    const uint32_t m = s.slot_node[row[k]];
    if (m >= h.L && (best == kNone || h.error_bound[m] > h.error_bound[best])) best = m;
  }
  return best;
}

InstanceData::FrontInfo front_info(const InstanceData& s, uint32_t n) noexcept {
  const HierarchyData& h = *s.h;
  const uint32_t p = h.parent[n];
  InstanceData::FrontInfo f{};
  std::memcpy(f.sphere, &h.spheres[4 * size_t(n)], sizeof f.sphere);
  f.error = h.error_bound[n];
  const float* own = &h.cones[4 * size_t(n)];
  std::memcpy(f.axis, own, sizeof f.axis);
  f.cos = own[3];
  f.sin = std::sqrt(std::max(0.0f, 1 - f.cos * f.cos));
  f.parent = p;
  f.sibling = kNone;
  if (p == kNone) return f;
  const uint32_t a = h.children[2 * size_t(p)];
  f.sibling = a == n ? h.children[2 * size_t(p) + 1] : a;
  std::memcpy(f.psphere, &h.spheres[4 * size_t(p)], sizeof f.psphere);
  f.perror = h.error_bound[p];
  const float* cone = &h.cones[4 * size_t(p)];
  std::memcpy(f.paxis, cone, sizeof f.paxis);
  // As Eval::back_facing with grow = finfo_grow: the cone widened by grow · 0.5 rad.
  float cs = cone[3];
  if (s.finfo_grow > 0 && cs > 0) cs = std::cos(std::min(1.5707964f, h.cone_angle[p] + 0.5f * s.finfo_grow));
  f.pcos = cs;
  f.psin = std::sqrt(std::max(0.0f, 1 - cs * cs));
  return f;
}

void fill_front_info(InstanceData& s, uint32_t i) noexcept {
  if (s.skip.size() != s.finfo.size()) s.skip.resize(s.finfo.size());  // within the capacity reserved at create
  InstanceData::FrontInfo& f = s.finfo[i];
  f = front_info(s, s.front[i]);
  auto from_c0 = [&](const float* c) {
    const float x = c[0] - s.motion_c0[0], y = c[1] - s.motion_c0[1], z = c[2] - s.motion_c0[2];
    return std::sqrt(x * x + y * y + z * z);
  };
  constexpr double kNever = -std::numeric_limits<double>::infinity();
  s.skip[i] = InstanceData::Settled{kNever, kNever,
                                    std::max(from_c0(f.sphere), f.parent == kNone ? 0.0f : from_c0(f.psphere)), 0};
}

namespace {
// What an operation reads beyond the faces around it, fetched before its fold-over check
// (independent lines, each a cache and TLB miss otherwise, read only after the check): the
// hierarchy lines fill_front_info reads for the nodes joining the front, and for a split
// the corner records of the faces it adds.
inline void prefetch_node(const HierarchyData& h, uint32_t n) {
  __builtin_prefetch(&h.spheres[4 * size_t(n)]);
  __builtin_prefetch(&h.cones[4 * size_t(n)]);
  __builtin_prefetch(&h.error_bound[n]);
  __builtin_prefetch(&h.cone_angle[n]);
}
void prefetch_split(const InstanceData& s, uint32_t n, uint32_t a, uint32_t b) {
  const HierarchyData& h = *s.h;
  for (uint32_t x : {a, b}) {
    prefetch_node(h, x);
    __builtin_prefetch(&h.parent[x]);
  }
  prefetch_node(h, n);
  for (uint32_t i = h.added_offset[n]; i < h.added_offset[n + 1]; ++i) {
    __builtin_prefetch(&s.corner[3 * size_t(h.added_faces[i])]);
    __builtin_prefetch(&s.corner[3 * size_t(h.added_faces[i]) + 2]);
  }
}
void prefetch_collapse(const InstanceData& s, uint32_t n) {
  const HierarchyData& h = *s.h;
  prefetch_node(h, n);
  const uint32_t p = h.parent[n];
  if (p == kNone) return;
  prefetch_node(h, p);
  __builtin_prefetch(&h.children[2 * size_t(p)]);
}
}  // namespace

bool op_split(InstanceData& s, uint32_t n, bool check_foldover) noexcept {
  const HierarchyData& h = *s.h;
  if (n >= h.N || n < h.L || !in_front(s, n)) return false;
  const uint32_t a = h.children[2 * size_t(n)], b = h.children[2 * size_t(n) + 1];
  prefetch_split(s, n, a, b);
  s.counters.foldover_checks += check_foldover;
  if (check_foldover && split_folds(s, n, a, b)) {
    s.counters.refused_foldovers++;
    return false;
  }
  next_serial(s);
  stamp_faces_at(s, n);
  s.applied[n] = 0;
  front_remove(s, n);
  front_add(s, a);
  front_add(s, b);
  uint32_t w;
  while ((w = s.node_whead[n]) != kNone) {
    if (h.wedge_node[w] == n) {
      uint32_t c;
      while ((c = s.wedge_head[w]) != kNone) {
        const uint32_t leaf = s.corner[c].leaf;
        uint32_t to = kNone;
        for (uint32_t i = h.wchild_offset[w]; i < h.wchild_offset[w + 1]; ++i)
          if (h.wedge_contains(h.wchild[i], leaf)) {
            to = h.wchild[i];
            break;
          }
        uint32_t node;
        if (to != kNone) node = h.wedge_node[to];
        else walk_corner(s, c, &to, &node);  // unreachable for a consistent hierarchy
        detach(s, c);
        attach(s, c, to, node);
      }
    } else {  // a retired wedge below n: its vertex moves to the child holding it
      const uint32_t to = h.node_contains(a, h.wedge_node[w]) ? a : b;
      unlink_wedge(s, w);
      link_wedge(s, w, to);
      s.slot_node[s.wedge_slot[w]] = to;
      write_vertex(s, s.wedge_slot[w]);
    }
  }
  for (uint32_t i = h.added_offset[n]; i < h.added_offset[n + 1]; ++i) {
    add_face(s, h.added_faces[i]);
    stamp_face(s, s.face_slot[h.added_faces[i]]);
  }
  if (s.is_position && s.position > 0 && h.order[s.position - 1] == n) s.position--;
  else s.is_position = false;
  s.counters.splits++;
  return true;
}

bool op_collapse(InstanceData& s, uint32_t n, bool check_foldover) noexcept {
  const HierarchyData& h = *s.h;
  if (n >= h.N || n < h.L || s.applied[n]) return false;
  const uint32_t a = h.children[2 * size_t(n)], b = h.children[2 * size_t(n) + 1];
  if (!in_front(s, a) || !in_front(s, b)) return false;
  prefetch_collapse(s, n);
  s.counters.foldover_checks += check_foldover;
  if (check_foldover && collapse_folds(s, n, a, b)) {
    s.counters.refused_foldovers++;
    return false;
  }
  next_serial(s);
  stamp_faces_at(s, a);
  stamp_faces_at(s, b);
  for (uint32_t i = h.added_offset[n]; i < h.added_offset[n + 1]; ++i) remove_face(s, h.added_faces[i]);
  s.applied[n] = 1;
  front_remove(s, a);
  front_remove(s, b);
  front_add(s, n);
  for (uint32_t x : {a, b}) {
    uint32_t w;
    while ((w = s.node_whead[x]) != kNone) {
      const uint32_t p = h.wedge_parent[w];
      if (p != kNone) {
        uint32_t c;
        while ((c = s.wedge_head[w]) != kNone) {
          detach(s, c);
          attach(s, c, p, n);
        }
      } else {  // retired: stays, drawn at n
        unlink_wedge(s, w);
        link_wedge(s, w, n);
        s.slot_node[s.wedge_slot[w]] = n;
        write_vertex(s, s.wedge_slot[w]);
      }
    }
  }
  if (s.is_position && s.position < h.order.size() && h.order[s.position] == n) s.position++;
  else s.is_position = false;
  s.counters.collapses++;
  return true;
}

// ---------------------------------------------------------------------------------------
// Batches (Instance::apply): the net change of many operations, each corner moved once
// ---------------------------------------------------------------------------------------
//
// A corner's cut wedge and vertex depend only on its cut node, the front node above its
// leaf wedge (the applied nodes of its chain are those up to it). So after any sequence of
// operations the corners that change are exactly those drawn at a front node that left
// the front, plus the corners of the faces the sequence adds; the faces that change are
// those whose death node changed state. A batch therefore (1) plays the operations'
// legality on a shadow of `applied` (marks only; nothing else is written, so a failed
// allocation can still fall back to single operations), then (2) commits: applied, front,
// removed faces; for each front node that left, its corners detached and walked again
// from their previous cut wedge under the final cut (one node at a time, so its corners
// stay in cache between the passes); added faces. Freed vertex slots stay holes for the
// next allocations and are closed at the end. One operation serial stamps every leaving
// node and the cut nodes of every rewritten or added face (so a remembered refusal of a
// node whose faces changed is dropped, as after single operations). Splitting then
// collapsing n in one batch costs nothing; a corner under a chain of d collapses moves
// once instead of d times.

namespace {

constexpr uint8_t kTouched = 1, kWasApplied = 2, kIsApplied = 4, kCandidate = 8;

inline bool was_applied(const InstanceData& s, uint32_t n) {
  const uint8_t m = s.batch_mark[n];
  return m & kTouched ? (m & kWasApplied) != 0 : s.applied[n] != 0;
}
inline bool is_applied(const InstanceData& s, uint32_t n) {
  const uint8_t m = s.batch_mark[n];
  return m & kTouched ? (m & kIsApplied) != 0 : s.applied[n] != 0;
}

uint32_t apply_one_by_one(InstanceData& s, std::span<const uint32_t> splits, std::span<const uint32_t> collapses) {
  uint32_t done = 0;
  for (uint32_t n : splits) done += op_split(s, n, false);
  for (uint32_t n : collapses) done += op_collapse(s, n, false);
  return done;
}

}  // namespace

uint32_t op_apply(InstanceData& s, std::span<const uint32_t> splits, std::span<const uint32_t> collapses) noexcept {
  const HierarchyData& h = *s.h;
  const size_t ops = splits.size() + collapses.size();
  try {
    if (s.batch_mark.size() != h.N) s.batch_mark.assign(h.N, 0);
    s.batch_nodes.reserve(ops);
    s.batch_leave.reserve(3 * ops);
    s.batch_enter.reserve(3 * ops);
    s.batch_corners.reserve(3 * size_t(s.face_count));  // bounds the corners at any one node below
    s.batch_from.reserve(3 * size_t(s.face_count));
  } catch (...) {
    return apply_one_by_one(s, splits, collapses);
  }
  s.batch_nodes.clear();
  s.batch_leave.clear();
  s.batch_enter.clear();
  s.batch_corners.clear();
  uint32_t position = s.position, done = 0, nsplits = 0;
  bool is_position = s.is_position;
  auto set = [&](uint32_t n, bool applied) {
    uint8_t& m = s.batch_mark[n];
    if (!(m & kTouched)) {
      m = uint8_t(kTouched | (s.applied[n] ? kWasApplied : 0));
      s.batch_nodes.push_back(n);  // within the capacity reserved above: one entry per operation
    }
    m = uint8_t((m & ~kIsApplied) | (applied ? kIsApplied : 0));
  };
  // (1) Legality, as op_split / op_collapse test it (front = applied nodes whose parent is not).
  for (uint32_t n : splits) {
    if (n >= h.N || n < h.L || !is_applied(s, n)) continue;
    const uint32_t p = h.parent[n];
    if (p != kNone && is_applied(s, p)) continue;
    set(n, false);
    if (is_position && position > 0 && h.order[position - 1] == n) position--;
    else is_position = false;
    ++done, ++nsplits;
  }
  for (uint32_t n : collapses) {
    if (n >= h.N || n < h.L || is_applied(s, n)) continue;
    if (!is_applied(s, h.children[2 * size_t(n)]) || !is_applied(s, h.children[2 * size_t(n) + 1])) continue;
    set(n, true);
    if (is_position && position < h.order.size() && h.order[position] == n) position++;
    else is_position = false;
    ++done;
  }
  // Front changes: only a changed node and its children can enter or leave.
  auto was_front = [&](uint32_t x) {
    const uint32_t p = h.parent[x];
    return was_applied(s, x) && (p == kNone || !was_applied(s, p));
  };
  auto is_front = [&](uint32_t x) {
    const uint32_t p = h.parent[x];
    return is_applied(s, x) && (p == kNone || !is_applied(s, p));
  };
  for (uint32_t n : s.batch_nodes) {
    if (was_applied(s, n) == is_applied(s, n)) continue;
    for (uint32_t x : {n, h.children[2 * size_t(n)], h.children[2 * size_t(n) + 1]}) {
      if (s.batch_mark[x] & kCandidate) continue;
      s.batch_mark[x] |= kCandidate;
      const bool was = was_front(x), is = is_front(x);
      if (was && !is) s.batch_leave.push_back(x);
      else if (!was && is) s.batch_enter.push_back(x);
    }
  }
  // (2) Commit: the state, the front, the faces that leave; then, one leaving node at a
  // time (its corners stay in cache between their three passes), its corners detached and
  // walked again from their previous cut wedges under the final cut; then the faces that
  // enter.
  // A corner can land on a retired wedge still listed at a leaving node not yet visited
  // (its cut node moves too): that node's visit walks it again. Stamps: every leaving
  // node, and the cut nodes of every rewritten face after its corners were rewritten.
  next_serial(s);
  s.batch_active = true;
  for (uint32_t n : s.batch_nodes) s.applied[n] = is_applied(s, n);
  for (uint32_t x : s.batch_leave) front_remove(s, x);
  for (uint32_t x : s.batch_enter) front_add(s, x);
  for (uint32_t n : s.batch_nodes)
    if (!was_applied(s, n) && s.applied[n])
      for (uint32_t i = h.added_offset[n]; i < h.added_offset[n + 1]; ++i) remove_face(s, h.added_faces[i]);
  const size_t leaving = s.batch_leave.size();
  for (size_t li = 0; li < leaving; ++li) {
    const uint32_t x = s.batch_leave[li];
    // The leaving nodes are known in advance: their list heads, first wedges' heads and
    // first corners are fetched a few nodes ahead (each a dependent miss otherwise).
    if (li + 8 < leaving) __builtin_prefetch(&s.node_whead[s.batch_leave[li + 8]]);
    if (li + 4 < leaving) {
      const uint32_t w4 = s.node_whead[s.batch_leave[li + 4]];
      if (w4 != kNone) __builtin_prefetch(&s.wedge_head[w4]);
    }
    if (li + 3 < leaving) {
      const uint32_t w3 = s.node_whead[s.batch_leave[li + 3]];
      if (w3 != kNone) __builtin_prefetch(&h.wchild_offset[w3]);
    }
    if (li + 2 < leaving) {
      const uint32_t w2 = s.node_whead[s.batch_leave[li + 2]];
      if (w2 != kNone) {
        if (s.wedge_head[w2] != kNone) __builtin_prefetch(&s.corner[s.wedge_head[w2]]);
        __builtin_prefetch(h.wchild.data() + h.wchild_offset[w2]);
      }
    }
    if (li + 1 < leaving) {  // the child wedges the first wedge's corners move to (a split)
      const uint32_t w1 = s.node_whead[s.batch_leave[li + 1]];
      if (w1 != kNone)
        for (uint32_t i = h.wchild_offset[w1]; i < h.wchild_offset[w1 + 1]; ++i) {
          const uint32_t c = h.wchild[i];
          __builtin_prefetch(&h.wedge_lo[c]);
          __builtin_prefetch(&h.wedge_span[c]);
          __builtin_prefetch(&h.wedge_node[c]);
          __builtin_prefetch(&s.wedge_slot[c]);
          __builtin_prefetch(&s.wedge_head[c]);
        }
    }
    s.nbr_stamp[x] = s.op_serial;
    s.batch_corners.clear();
    s.batch_from.clear();
    for (uint32_t w = s.node_whead[x]; w != kNone; w = s.wedge_wnext[w])
      for (uint32_t c = s.wedge_head[w]; c != kNone; c = s.corner[c].next) {
        s.batch_corners.push_back(c);
        s.batch_from.push_back(w);
      }
    for (uint32_t c : s.batch_corners) detach(s, c);
    for (size_t i = 0; i < s.batch_corners.size(); ++i) {
      const uint32_t c = s.batch_corners[i];
      uint32_t w, node;
      walk_corner(s, c, &w, &node, s.batch_from[i]);
      attach(s, c, w, node);
    }
    for (uint32_t c : s.batch_corners) stamp_face(s, s.face_slot[c / 3]);
  }
  // The faces that enter, their corner records and the leaf hints their walks start from
  // are fetched a few split nodes ahead (dependent misses otherwise, as above).
  const size_t touched = s.batch_nodes.size();
  auto split_here = [&](size_t bi) { return was_applied(s, s.batch_nodes[bi]) && !s.applied[s.batch_nodes[bi]]; };
  for (size_t bi = 0; bi < touched; ++bi) {
    if (bi + 4 < touched) __builtin_prefetch(h.added_faces.data() + h.added_offset[s.batch_nodes[bi + 4]]);
    if (bi + 2 < touched && split_here(bi + 2)) {
      const uint32_t n2 = s.batch_nodes[bi + 2];
      for (uint32_t i = h.added_offset[n2]; i < h.added_offset[n2 + 1]; ++i) {
        __builtin_prefetch(&s.corner[3 * size_t(h.added_faces[i])]);
        __builtin_prefetch(&s.corner[3 * size_t(h.added_faces[i]) + 2]);
      }
    }
    if (bi + 1 < touched && split_here(bi + 1)) {
      const uint32_t n1 = s.batch_nodes[bi + 1];
      for (uint32_t i = h.added_offset[n1]; i < h.added_offset[n1 + 1]; ++i)
        for (uint32_t k = 0; k < 3; ++k) __builtin_prefetch(&s.leaf_hint[s.corner[3 * size_t(h.added_faces[i]) + k].leaf]);
    }
    const uint32_t n = s.batch_nodes[bi];
    if (split_here(bi))
      for (uint32_t i = h.added_offset[n]; i < h.added_offset[n + 1]; ++i) {
        add_face(s, h.added_faces[i]);
        stamp_face(s, s.face_slot[h.added_faces[i]]);
      }
  }
  s.batch_active = false;
  fill_vertex_holes(s);
  for (uint32_t n : s.batch_nodes) {
    s.batch_mark[n] = 0;
    s.batch_mark[h.children[2 * size_t(n)]] = 0;
    s.batch_mark[h.children[2 * size_t(n) + 1]] = 0;
  }
  s.position = position;
  s.is_position = is_position;
  s.counters.splits += nsplits;
  s.counters.collapses += done - nsplits;
  return done;
}

void init_roots(InstanceData& s) {
  const HierarchyData& h = *s.h;
  std::fill(s.applied.begin(), s.applied.end(), uint8_t(1));
  s.front.clear();
  s.finfo.clear();
  s.skip.clear();
  for (uint32_t n = 0; n < h.N; ++n)
    if (h.parent[n] == kNone) front_add(s, n);
  for (uint32_t f = 0; f < h.F; ++f)
    if (h.face_death[f] == kNone) add_face(s, f);
  s.position = uint32_t(h.order.size());
  s.is_position = true;
}

// ---------------------------------------------------------------------------------------
// Instance: creation, state and buffers
// ---------------------------------------------------------------------------------------

Status Instance::create(std::shared_ptr<const Hierarchy> hierarchy, std::unique_ptr<Instance>* out) {
  if (!out) return Status(ErrorCode::kInvalidArgument, "Instance::create: null output pointer");
  out->reset();
  if (!hierarchy) return Status(ErrorCode::kInvalidArgument, "Instance::create: null hierarchy");
  try {
    auto d = std::make_unique<InstanceData>();
    const HierarchyData& h = hierarchy->data();
    d->owner = std::move(hierarchy);
    d->h = &h;
    const size_t N = h.N, W = h.W, F = h.F;
    // Vertex slots: one per wedge in use. In a consistent cut every leaf wedge reaches one
    // wedge in use, so at most LW are; while one wedge's corners move to its parent or
    // children, it and its successors coexist for a moment: one slot of headroom.
    const size_t LW = size_t(h.LW) + 1;
    assign_huge(d->applied, N, 1);
    d->fold_log.reserve(1024);  // grows only when one select() logs more nodes than that
    d->front.reserve(std::max<size_t>(h.L, 1));
    reserve_huge(d->finfo, std::max<size_t>(h.L, 1));
    reserve_huge(d->skip, std::max<size_t>(h.L, 1));
    assign_huge(d->nbr_stamp, N, 1);
    assign_huge(d->front_pos, N, kNone);
    assign_huge(d->corner, 3 * F, InstanceData::CornerLink{kNone, kNone, kNone, kNone});
    for (size_t c = 0; c < 3 * F; ++c) d->corner[c] = InstanceData::CornerLink{kNone, kNone, kNone, h.corners[c]};
    assign_huge(d->wedge_head, W, kNone);
    assign_huge(d->leaf_hint, h.LW, kNone);
    assign_huge(d->node_whead, N, kNone);
    assign_huge(d->wedge_wnext, W, kNone);
    assign_huge(d->wedge_wprev, W, kNone);
    assign_huge(d->wedge_cutnode, W, kNone);
    assign_huge(d->wedge_slot, W, kNone);
    assign_huge(d->slot_wedge, LW, kNone);
    assign_huge(d->slot_node, LW, kNone);
    assign_huge(d->vertices, LW * h.stride, 0.0f);
    assign_huge(d->face_slot, F, kNone);
    assign_huge(d->slot_face, F, kNone);
    assign_huge(d->indices, 3 * F, 0);
    assign_huge(d->vdirty, LW, 0);
    assign_huge(d->fdirty, F, 0);
    d->vblock.assign(LW / 64 + 1, 0);
    d->fblock.assign(F / 64 + 1, 0);
    d->vdirty_list.reserve(LW);
    d->vholes.reserve(LW);  // one per vertex slot: free_vertex never reallocates
    d->fdirty_list.reserve(F);
    d->vranges.reserve(LW);
    d->iranges.reserve(F);
    d->heap_a.reserve(2 * N + 16);
    d->heap_b.reserve(2 * N + 16);
    assign_huge(d->morph, 4 * LW, 0.0f);
    {  // the roots' centre: the reference point of select()'s motion bound
      double c[3] = {0, 0, 0};
      uint32_t roots = 0;
      for (uint32_t n = 0; n < h.N; ++n)
        if (h.parent[n] == kNone) {
          for (int k = 0; k < 3; ++k) c[k] += h.spheres[4 * size_t(n) + k];
          ++roots;
        }
      for (int k = 0; k < 3; ++k) d->motion_c0[k] = roots ? float(c[k] / roots) : 0.0f;
    }
    init_roots(*d);
    *out = std::make_unique<Instance>(std::move(d));
    return Status();
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kOutOfMemory, "Instance::create: out of memory");
  } catch (...) {
    return Status(ErrorCode::kInternal, "Instance::create: unexpected exception");
  }
}

Instance::Instance(std::unique_ptr<InstanceData> d) : d_(std::move(d)) {}
Instance::~Instance() = default;
const Hierarchy& Instance::hierarchy() const { return *d_->owner; }
void Instance::set_transform(const float m[16]) noexcept {
  if (m) { std::memcpy(d_->model, m, sizeof d_->model); ++d_->transform_serial; }
}
uint32_t Instance::lod_position() const noexcept { return d_->is_position ? d_->position : kNone; }
bool Instance::split(NodeId n, bool check) noexcept {
  ensure_general(*d_);
  return op_split(*d_, n.value, check);
}
bool Instance::collapse(NodeId n, bool check) noexcept {
  ensure_general(*d_);
  return op_collapse(*d_, n.value, check);
}
uint32_t Instance::apply(std::span<const uint32_t> splits, std::span<const uint32_t> collapses) noexcept {
  ensure_general(*d_);
  return op_apply(*d_, splits, collapses);
}
std::span<const uint8_t> Instance::applied() const noexcept { return d_->applied; }
std::span<const uint32_t> Instance::front() const noexcept { return d_->front; }
uint32_t Instance::face_count() const noexcept { return d_->face_count; }
uint32_t Instance::vertex_count() const noexcept { return d_->vertex_count; }
std::span<const float> Instance::vertices() const noexcept {
  return std::span<const float>(d_->vertices.data(), size_t(d_->vertex_count) * d_->h->stride);
}
std::span<const uint32_t> Instance::indices() const noexcept {
  return std::span<const uint32_t>(d_->indices.data(), 3 * size_t(d_->face_count));
}
std::span<const uint32_t> Instance::face_ids() const noexcept {
  return std::span<const uint32_t>(d_->slot_face.data(), d_->face_count);
}
std::span<const uint32_t> Instance::vertex_wedges() const noexcept {
  return std::span<const uint32_t>(d_->slot_wedge.data(), d_->vertex_count);
}
std::span<const uint32_t> Instance::vertex_nodes() const noexcept {
  return std::span<const uint32_t>(d_->slot_node.data(), d_->vertex_count);
}
Counters Instance::counters() const noexcept { return d_->counters; }

namespace {
// Sorted dirty slots → ranges (gaps of up to 4 slots are merged: one upload beats many),
// clipped to `limit` slots, scaled by `scale` elements per slot.
void append_range(std::vector<Range>& out, uint32_t slot, uint32_t scale) {
  if (!out.empty() && slot * scale <= out.back().first + out.back().count + 4 * scale)
    out.back().count = (slot + 1) * scale - out.back().first;
  else
    out.push_back(Range{slot * scale, scale});
}
void to_ranges(std::vector<uint32_t>& list, std::vector<uint8_t>& marks, std::vector<uint8_t>& blocks, bool& scan,
               uint32_t limit, uint32_t scale, std::vector<Range>& out) {
  out.clear();
  if (scan) {  // block marks of a slider move become slot marks (sequential writes)
    for (size_t b = 0; b < blocks.size(); ++b) {
      if (!blocks[b]) continue;
      blocks[b] = 0;
      const size_t first = 64 * b, end = std::min(marks.size(), first + 64);
      if (first < end) std::memset(marks.data() + first, 1, end - first);
    }
  }
  if (scan || list.size() >= marks.size() / 32) {
    scan = false;
    // Many dirty slots (a slider sweep dirties most of the buffer): one pass over the
    // marks, in slot order, is linear and sequential where sorting the list is not.
    // Eight marks at a time: clean words are skipped, fully dirty ones extend a range.
    const size_t end = marks.size(), words = std::min<size_t>(end, limit) / 8;
    uint8_t* m = marks.data();
    for (size_t i = 0; i < words; ++i) {
      uint64_t word;
      std::memcpy(&word, m + 8 * i, 8);
      if (word == 0) continue;
      std::memset(m + 8 * i, 0, 8);
      const uint32_t slot = uint32_t(8 * i);
      if (word == 0x0101010101010101ull) {
        append_range(out, slot, scale);
        out.back().count = (slot + 8) * scale - out.back().first;
      } else {
        for (uint32_t j = 0; j < 8; ++j)
          if ((word >> (8 * j)) & 0xff) append_range(out, slot + j, scale);
      }
    }
    const size_t tail = std::min<size_t>(end, limit);
    for (size_t slot = 8 * words; slot < tail; ++slot) {
      if (!marks[slot]) continue;
      marks[slot] = 0;
      append_range(out, uint32_t(slot), scale);
    }
    if (tail < end) std::memset(m + tail, 0, end - tail);  // beyond the count: dropped
  } else {
    std::sort(list.begin(), list.end());
    for (uint32_t slot : list) {
      marks[slot] = 0;
      if (slot < limit) append_range(out, slot, scale);
    }
  }
  list.clear();
}
}  // namespace

BufferUpdate Instance::refresh() noexcept {
  InstanceData& s = *d_;
  to_ranges(s.vdirty_list, s.vdirty, s.vblock, s.vscan, s.vertex_count, 1, s.vranges);
  // Re-added face suffix (slider): one range from fgrow_from, marks below it.
  const uint32_t grown = std::min(s.fgrow_from, s.face_count);
  to_ranges(s.fdirty_list, s.fdirty, s.fblock, s.fscan, grown, 3, s.iranges);
  if (grown < s.face_count) {
    const Range r{3 * grown, 3 * (s.face_count - grown)};
    if (!s.iranges.empty() && r.first <= s.iranges.back().first + s.iranges.back().count + 12)
      s.iranges.back().count = r.first + r.count - s.iranges.back().first;
    else
      s.iranges.push_back(r);
  }
  s.fgrow_from = kNone;
  BufferUpdate u;
  u.vertex_ranges = s.vranges;
  u.index_ranges = s.iranges;
  u.vertex_count = s.vertex_count;
  u.index_count = 3 * s.face_count;
  return u;
}

}  // namespace semisimp::runtime
