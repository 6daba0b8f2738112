// Internal data of the runtime: the shared hierarchy arrays (spans into a decoded Asset or
// a file mapping) with the arrays derived at load, and the per-instance cut state.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "semisimp/format.h"
#include "semisimp/runtime.h"

namespace semisimp::runtime {

struct HierarchyData {
  // Storage: exactly one of `asset` (decoded) or `map_base` (mapped flat file) holds the
  // bytes the spans below point into.
  format::Asset asset;
  void* map_base = nullptr;
  size_t map_size = 0;
  std::vector<float> attr_store[5];  // decoded: mesh + interior wedge attributes, concatenated
  std::vector<uint16_t> joint_store;

  uint32_t L = 0, N = 0, W = 0, LW = 0, F = 0, attributes = 0, stride = 3;
  uint32_t attr_offset[6] = {kNone, kNone, kNone, kNone, kNone, kNone};

  std::span<const float> positions, error_bound, spheres, cones;
  std::span<const uint32_t> children, parent, order, wedge_node, wedge_parent;
  std::span<const float> normals, uv0, uv1, colors, weights;
  std::span<const uint16_t> joints;
  std::span<const uint32_t> corners, face_material, face_death;

  // Derived at load.
  std::vector<uint32_t> added_offset, added_faces;  // CSR per node: faces whose death it is
  std::vector<uint32_t> wchild_offset, wchild;      // CSR per wedge: child wedges
  std::vector<uint32_t> wedge_lo, wedge_span;       // leaf-wedge interval of every wedge
  std::vector<uint32_t> node_lo, node_span;         // leaf interval of every node
  std::vector<float> cone_angle;                    // per node: acos of the cone's cosine
  // Per original face: the unit normal of the face as drawn with its leaves, snorm8 x, y, z in
  // bits 0-7, 8-15, 16-23 (0 for a degenerate face): the orientation the fold-over test keeps.
  std::vector<uint32_t> face_normal;
  uint32_t root_faces = 0;  // faces alive at the roots (death kNone)
  uint32_t leaf_dead_faces = 0;  // faces never alive (death is a leaf)

  // LOD-position tables (LoadOptions::lod_position_tables; lod_tables.cpp). A fixed
  // "slider layout" of the buffers in which the faces, vertices and front nodes alive at
  // position k are the prefixes [0, count(k)) of fixed slot orders, plus per position step
  // the few slot writes it makes; empty when not built.
  struct PositionTables {
    std::vector<uint32_t> face_order;        // face slot → face (faces ever alive, by death position, latest first)
    std::vector<uint32_t> face_count_at;     // per position k: faces alive
    std::vector<uint32_t> vertex_count_at;   // per position k: vertex slots in use
    std::vector<uint32_t> death_indices;     // per face slot, 3: its indices at the last position it is alive
    std::vector<uint32_t> end_wedge, end_node;  // per vertex slot: its wedge and cut node at its last position
    std::vector<float> end_position;         // per vertex slot, 3: that cut node's position
    std::vector<uint32_t> wedge_slot;        // per wedge: its vertex slot (kNone if never in use)
    std::vector<uint32_t> node_front_slot;   // per node: its slot in front()
    std::vector<uint32_t> step_offset, steps;  // per step k → k + 1 (collapse of order[k]): a record
    bool built() const { return !face_count_at.empty(); }
  };
  PositionTables pt;

  // Cluster-granular cut tables (LoadOptions::cluster_max_leaves; cluster_tables.cpp). The
  // clusters are the maximal subtrees of at most `max_leaves` leaves; nodes above them are
  // always split. Within cluster c the cut is a prefix of seq (its interior nodes by
  // effective error bound, ascending: a prefix is downward closed) and a step of that prefix
  // is a list of index writes (within the entries of the corners whose leaf is in the node's
  // subtree: a contiguous range [side, end) of the side order) and of vertex-slot records.
  // Empty when not built.
  struct ClusterTables {
    struct Write {
      uint32_t entry, slot;  // index-buffer entry, the vertex slot it gets
    };
    uint32_t max_leaves = 0, K = 0;  // the S the tables were built for (kept for inspection), clusters
    std::vector<uint32_t> cluster_of;   // per node: its cluster, kNone above the clusters
    std::vector<uint32_t> place;        // per node in a cluster: its index in the cluster's seq
    std::vector<uint32_t> root;         // per cluster
    std::vector<uint32_t> leaves;       // per cluster: leaves of its subtree
    std::vector<float> sphere;          // per cluster, 4: encloses every node sphere of the cluster
    std::vector<uint32_t> seq_offset;   // per cluster + 1, into seq / bound / steps
    std::vector<uint32_t> seq;          // interior nodes, per cluster by effective bound (ascending)
    std::vector<float> bound;           // per seq entry: its effective bound (max over its subtree)
    // Per seq entry (+ 1 sentinel): its node's subtree range [side, end) of `side`, the first
    // entry of its cluster's cross list at or after `side`, its index writes (the collapse's
    // [collapse, split), the split's [split, next step's collapse)) and its vertex records
    // [vrec, next step's vrec).
    struct Step {
      uint32_t side, end, cross, collapse, split, vrec;
    };
    // A vertex slot a step rewrites: after the collapse it shows `wedge` at `node`'s position,
    // after the split `wedge_before` at `node_before`'s.
    struct VRec {
      uint32_t slot, wedge, node, wedge_before, node_before;
    };
    std::vector<VRec> vrecs;
    std::vector<Step> steps;
    std::vector<Write> writes;          // every step's index writes: the collapse's, then the split's
    std::vector<uint32_t> side;         // the side order: index-buffer entries (3 · face slot + k); build only
    std::vector<uint32_t> face_lo;      // per cluster + 1: face slots of the faces dying in it; top after
    std::vector<uint32_t> alive_offset; // per cluster (+1): into alive (size + 1 entries each)
    std::vector<uint32_t> alive;        // faces of the cluster's range alive at prefix p
    std::vector<uint32_t> slot_face;    // per face slot: original face (slots = faces ever alive)
    std::vector<uint32_t> leaf_index;   // per index entry: the wedge at prefix 0 (the corner's leaf wedge)
    // Vertex slots are chains (as the slider layout's, lod_tables.cpp): slot s starts at leaf
    // wedge s; at a collapse each wedge of the node takes the slot of its child wedge with the
    // most corners, so only the other children's corners are rewritten.
    std::vector<uint32_t> wedge_slot;   // per wedge in a cluster: its vertex slot (kNone otherwise)
    std::vector<uint32_t> retired_offset, retired;  // per cluster: wedges without a parent below its root
    // Fold-overs. A face whose three corners and death lie in one cluster ("internal") is
    // drawn and shaped by that cluster's prefix alone: the prefixes at which one is turned
    // against its original face are found at build time, and floor_good[alive_offset[c] + p]
    // is the largest prefix <= p at which none is. The corners of the other faces ("cross"
    // faces) are listed with the cluster that owns them, by side position, so a move of the
    // cluster tests the cross faces with a corner in the subtree ranges of the steps it made.
    struct Cross {
      uint32_t side;        // the corner's position in the side order (the array itself is freed after the build)
      uint32_t slot;        // the face's slot
      uint32_t dc, place;   // death cluster (K: always drawn) and the death's place in it
      uint32_t normal;      // the original face's normal (HierarchyData::face_normal)
    };
    std::vector<uint32_t> floor_good;   // parallel to alive
    std::vector<uint32_t> cross_offset; // per cluster + 1
    std::vector<Cross> cross;           // by cluster, then side position
    std::vector<float> cone;            // per cluster, 4: the root's normal cone (axis, cos)
    // The same, structure of arrays for the four-lane choice: kLanes fields of Kp floats (K
    // rounded up to 4; padding lanes zero): sphere x, y, z, r, cone axis x, y, z, cos, sin.
    enum LaneField { kCx, kCy, kCz, kR, kAx, kAy, kAz, kCos, kSin, kLanes };
    std::vector<float> lanes;
    uint32_t Kp = 0;
    uint32_t slots = 0;                 // face slots
    bool built() const { return K != 0; }
    uint32_t size(uint32_t c) const { return seq_offset[c + 1] - seq_offset[c]; }
  };
  ClusterTables ct;

  ~HierarchyData();

  uint32_t added_count(uint32_t n) const { return added_offset[n + 1] - added_offset[n]; }
  bool node_contains(uint32_t ancestor, uint32_t node) const {
    return node_lo[node] - node_lo[ancestor] < node_span[ancestor];
  }
  bool wedge_contains(uint32_t ancestor, uint32_t leaf_wedge) const {
    return wedge_lo[leaf_wedge] - wedge_lo[ancestor] < wedge_span[ancestor];
  }
};

/// The (unnormalised) normal (p1 − p0) × (p2 − p0) of a triangle, in double.
inline void triangle_normal(const float* p0, const float* p1, const float* p2, double n[3]) noexcept {
  double e1[3], e2[3];
  for (int i = 0; i < 3; ++i) {
    e1[i] = double(p1[i]) - p0[i];
    e2[i] = double(p2[i]) - p0[i];
  }
  n[0] = e1[1] * e2[2] - e1[2] * e2[1];
  n[1] = e1[2] * e2[0] - e1[0] * e2[2];
  n[2] = e1[0] * e2[1] - e1[1] * e2[0];
}

/// The unit normal of triangle (p0, p1, p2) as HierarchyData::face_normal stores it: snorm8
/// x, y, z in bits 0-7, 8-15, 16-23; 0 for a degenerate triangle.
inline uint32_t pack_normal(const float* p0, const float* p1, const float* p2) noexcept {
  double n[3];
  triangle_normal(p0, p1, p2, n);
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (!(len > 0) || !std::isfinite(len)) return 0;
  uint32_t q = 0;
  for (int i = 0; i < 3; ++i) q |= uint32_t(uint8_t(int8_t(std::lround(127 * n[i] / len)))) << (8 * i);
  return q;
}

/// Writes wedge w's attributes (all but the position) into vertex v (stride floats, the
/// layout of vertex_stride()).
inline void copy_wedge_attributes(const HierarchyData& h, uint32_t w, float* v) noexcept {
  if (h.attr_offset[0] != kNone) std::memcpy(v + h.attr_offset[0], &h.normals[3 * size_t(w)], 3 * sizeof(float));
  if (h.attr_offset[1] != kNone) std::memcpy(v + h.attr_offset[1], &h.uv0[2 * size_t(w)], 2 * sizeof(float));
  if (h.attr_offset[2] != kNone) std::memcpy(v + h.attr_offset[2], &h.uv1[2 * size_t(w)], 2 * sizeof(float));
  if (h.attr_offset[3] != kNone) std::memcpy(v + h.attr_offset[3], &h.colors[4 * size_t(w)], 4 * sizeof(float));
  if (h.attr_offset[4] != kNone)
    for (int i = 0; i < 4; ++i) v[h.attr_offset[4] + i] = float(h.joints[4 * size_t(w) + i]);
  if (h.attr_offset[5] != kNone) std::memcpy(v + h.attr_offset[5], &h.weights[4 * size_t(w)], 4 * sizeof(float));
}

/// Fills the derived arrays; returns "" or a message (out of memory is thrown).
std::string derive(HierarchyData& d);
/// Fills d.pt (after derive); leaves it empty when the hierarchy does not fit the slider
/// layout's assumptions (then set_lod_position uses the general operations).
void build_position_tables(HierarchyData& d);
size_t position_tables_bytes(const HierarchyData& d);
/// Fills d.ct for clusters of at most max_leaves leaves (after derive).
void build_cluster_tables(HierarchyData& d, uint32_t max_leaves);
size_t cluster_tables_bytes(const HierarchyData& d);

struct InstanceData {
  std::shared_ptr<const Hierarchy> owner;
  const HierarchyData* h = nullptr;
  float model[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  uint64_t transform_serial = 0;  // bumped by set_transform: picking's cached inverse follows it (pick.cpp)

  std::vector<uint8_t> applied;      // per node
  std::vector<uint32_t> front;       // cut nodes
  std::vector<uint32_t> front_pos;   // per node: index in front or kNone
  // Per front slot (parallel to `front`), what select() reads of the node and its parent,
  // copied from the hierarchy when the node joins the front, so that the per-frame pass
  // over the front reads one sequential array instead of a few random lines per node.
  struct FrontInfo {
    uint32_t parent, sibling;  // kNone for a root
    float sphere[4], error;    // the node's
    float axis[3], cos, sin;   // the node's cone (not widened: the split test)
    float psphere[4], perror;  // the parent's
    float paxis[3], pcos, psin;  // the parent's cone, widened by `finfo_grow` · 0.5 rad
  };
  std::vector<FrontInfo> finfo;
  // Per front slot (parallel to `front`; cut_select.cpp, SelectOptions::skip_settled): the
  // node is settled while the motion of its eye-space sphere centres accumulated since its
  // last test, bounded by motion_a · rho + motion_b, stays below `until`, and the eye's
  // (for the normal-cone tests), motion_e, below `until_eye`. -inf: test it.
  struct Settled {
    double until, until_eye;
    float rho;  // model-space distance of its (and its parent's) sphere centre from motion_c0
    float pad;
  };
  std::vector<Settled> skip;
  // Camera motion accumulated over select() calls while the key (projection, viewport,
  // transform, options) stays the same: a = Σ‖ΔL‖₂ (L the 3×3 of view·model; spectral norm),
  // b = Σ|ΔL c0 + Δt|, e = Σ s·|Δeye| (s the view's scale, eye in model space).
  double motion_a = 0, motion_b = 0, motion_e = 0;
  float motion_c0[3] = {0, 0, 0};
  float motion_mv[16] = {};
  float motion_key[40] = {};
  bool motion_valid = false;
  // SelectOptions::auto_skip (cut_select.cpp): skip in the next call; the previous call
  // skipped; full-pass calls since the last skipping one; full-pass calls before a probe.
  static constexpr uint32_t kAutoProbe = 16;  // full passes before the first probe
  bool auto_skipping = false, auto_prev_skipped = false;
  uint32_t auto_full_calls = 0, auto_probe_every = kAutoProbe;
  float finfo_grow = 0.25f;  // hysteresis the cached widened cones were computed for
  uint32_t visit_cursor = 0;  // front slot where the next amortized select() starts (SelectOptions::visit_fraction)
  // While select()'s pass collapses: the front slot it visits (slots before it are visited).
  // front_remove then fills a hole among the visited slots with a visited node and steps the
  // cursor back over the unvisited one it displaces, so no node is passed over; SIZE_MAX
  // otherwise.
  size_t pass_cursor = SIZE_MAX;
  uint32_t position = 0;             // LOD position when `is_position`
  bool is_position = true;
  // The buffers, applied and front are in the slider layout of HierarchyData::pt at
  // `position`; the general arrays (corner and wedge lists, face_slot, wedge_slot, front_pos,
  // leaf_hint) are stale until ensure_general().
  bool slider = false;

  // Corners (3 per original face): the cut wedge of every corner of an alive face, and an
  // intrusive doubly-linked list of the corners using each wedge. One 16-byte record per
  // corner (its links, its wedge and a copy of its leaf wedge, h.corners[c]): walking a
  // wedge's list and moving a corner then touch one line per corner instead of four.
  struct CornerLink {
    uint32_t wedge, next, prev, leaf;
  };
  std::vector<CornerLink> corner;
  std::vector<uint32_t> wedge_head;  // per wedge: first corner using it
  std::vector<uint32_t> leaf_hint;   // per leaf wedge: the last cut wedge given to one of its corners
  // Wedges with a vertex slot, listed per cut node (intrusive list).
  std::vector<uint32_t> node_whead, wedge_wnext, wedge_wprev, wedge_cutnode;
  // Vertex slots.
  std::vector<uint32_t> wedge_slot, slot_wedge, slot_node;
  std::vector<float> vertices;
  uint32_t vertex_count = 0;
  // Face slots.
  std::vector<uint32_t> face_slot, slot_face, indices;
  uint32_t face_count = 0;
  // Dirty tracking.
  std::vector<uint8_t> vdirty, fdirty;
  std::vector<uint32_t> vdirty_list, fdirty_list;
  // Face slots [fgrow_from, face_count) all changed (the slider re-adds suffixes of the
  // index buffer without marking them one by one); kNone if none.
  uint32_t fgrow_from = kNone;
  // Marks set without a list entry (the slider): refresh() scans all marks. A long slider
  // move marks 64-slot blocks instead of slots (vblock, fblock: one byte per block, small
  // enough to stay in L1 where the per-slot marks would be one more scattered line per
  // write); refresh() expands them into slot marks before the scan, so the reported ranges
  // cover whole blocks.
  bool vscan = false, fscan = false;
  std::vector<uint8_t> vblock, fblock;
  std::vector<Range> vranges, iranges;

  // Scratch for selection (reserved at create).
  std::vector<std::pair<float, uint32_t>> heap_a, heap_b;
  std::vector<float> morph;       // geomorph: 4 floats per vertex slot

  // Per node the serial of the last operation that changed a face around it (its vertices
  // or the faces themselves): select()'s memory of refused collapses compares it.
  std::vector<uint32_t> nbr_stamp;
  uint32_t op_serial = 1;
  // Collapse refusals remembered (cut_select.cpp): per interior node p, when select()'s
  // collapse of p was refused, max(nbr_stamp[a], nbr_stamp[b]) of its children (0: none).
  // A stamp only grows (to the newest serial), so while that maximum is unchanged neither
  // child had a face around it changed and the refusal still holds. Allocated at the first
  // select(); cleared (if any key is set) when the cut changed outside select()
  // (collapse_version is counters.splits + collapses at the end of the last select()) or
  // the stamps were reset (forget_refusals).
  std::vector<uint32_t> collapse_key;
  // select() with prevent_foldovers: the nodes one of its splits made that had a face
  // turned against its original (checked again, and split further, after the pass).
  std::vector<uint32_t> fold_log;
  uint64_t collapse_version = ~uint64_t(0);
  bool collapse_keys_set = false;

  Counters counters;

  // Scratch of apply() (cut_update.cpp), allocated at its first call and reused: per node
  // the batch's marks (touched, applied before, applied now, front candidate), the nodes
  // it touched, the front nodes leaving and entering, the corners it walks again and their
  // previous cut wedges.
  std::vector<uint8_t> batch_mark;
  std::vector<uint32_t> batch_nodes, batch_leave, batch_enter, batch_corners, batch_from;
  // While a batch runs (batch_active), freed vertex slots are kept as holes (vholes,
  // reserved at create) for its allocations.
  std::vector<uint32_t> vholes;
  bool batch_active = false;

  // Position overrides (Instance::set_position_overrides; position_overrides.cpp): per node
  // the index of its override in ovr_xyz, or kNone; empty until the first override. Every
  // vertex written for a cut node reads node_position(), which checks them only while
  // ovr_nodes is not empty.
  std::vector<uint32_t> ovr_index;  // per node (allocated at the first override)
  std::vector<float> ovr_xyz;       // 3 per overridden node
  std::vector<uint32_t> ovr_nodes;  // the overridden nodes, in ovr_xyz order
  std::vector<uint32_t> ovr_touch;  // per node: serial of the last set/clear that listed it
  uint32_t ovr_serial = 0;
  uint64_t geometry_serial = 0;     // bumped when overrides rewrite vertices (picking's version)

  // Picking (pick.cpp): the Embree device and scene, and the cut version they show.
  std::shared_ptr<void> picker;
  uint64_t picker_version = ~uint64_t(0);
};

/// The drawn position of node n: its override, else the hierarchy's (model units).
inline const float* node_position(const InstanceData& s, uint32_t n) noexcept {
  if (!s.ovr_nodes.empty()) {
    const uint32_t i = s.ovr_index[n];
    if (i != kNone) return &s.ovr_xyz[3 * size_t(i)];
  }
  return &s.h->positions[3 * size_t(n)];
}

/// Operations of cut_update.cpp used by selection (cut_select.cpp).
bool op_split(InstanceData& s, uint32_t n, bool check_foldover) noexcept;
bool op_collapse(InstanceData& s, uint32_t n, bool check_foldover) noexcept;
/// An alive face with a corner at cut node n that faces against its original face
/// (HierarchyData::face_normal: their normals' dot product <= 0), or kNone.
uint32_t turned_face_at(const InstanceData& s, uint32_t n) noexcept;
/// The cut node to split to undo face f's turn: the interior one of its three corners' cut
/// nodes with the largest error bound, or kNone (all leaves).
uint32_t coarsest_corner(const InstanceData& s, uint32_t f) noexcept;
/// Instance::apply: the splits, then the collapses, as one net change (cut_update.cpp).
uint32_t op_apply(InstanceData& s, std::span<const uint32_t> splits, std::span<const uint32_t> collapses) noexcept;
inline bool in_front(const InstanceData& s, uint32_t n) noexcept { return s.front_pos[n] != kNone; }
/// Forgets every remembered refusal (after the arrays were changed without stamping).
void forget_refusals(InstanceData& s) noexcept;
/// Fills s.finfo[i] for the node front[i] (hysteresis s.finfo_grow).
void fill_front_info(InstanceData& s, uint32_t i) noexcept;
/// What fill_front_info stores for front node n (Instance::check_selection_cache compares).
InstanceData::FrontInfo front_info(const InstanceData& s, uint32_t n) noexcept;
void init_roots(InstanceData& s);
/// A new operation serial and the stamps of the faces around a cut node (see nbr_stamp).
void next_serial(InstanceData& s) noexcept;
void stamp_faces_at(InstanceData& s, uint32_t node) noexcept;
void write_vertex(InstanceData& s, uint32_t slot) noexcept;             // and marks it
void write_vertex_attributes(InstanceData& s, uint32_t slot) noexcept;  // all but the position
/// Slider mode (lod_tables.cpp): move to position k; rebuild the general arrays.
void slider_set_position(InstanceData& s, uint32_t k, SelectStats& st) noexcept;
void ensure_general(InstanceData& s) noexcept;

/// General 4×4 inverse by cofactors, any layout (render.cpp); false when singular.
bool invert4x4(const double m[16], double inv[16]);

}  // namespace semisimp::runtime
