// The cluster-granular view-dependent cut (ClusterCut): per-cluster prefixes of an
// error-ordered node sequence, moved by the precomputed runs of cluster_tables.cpp.
//
// Method: clustered progressive meshes (Yoon et al. 2004, "Quick-VDR"; Sander & Mitchell
// 2005, "Progressive Buffers"), with the τ test of Instance::select (view_eval.h) made
// conservative per cluster: the error of a bound e over any sphere inside the cluster's
// enclosing sphere Q is at most e · s(Q), s(Q) the projected error of a unit bound over Q
// (depth and tangents are monotone in the sphere), so the coarsest prefix whose effective
// bounds are all ≤ τ / s(Q) leaves every node of the cluster within τ. Hysteresis as in
// select(): a visible cluster coarsens only to τ(1 − h) / s(Q), a cluster culled with Q grown
// by h collapses to its root, one culled only without the growth keeps its prefix or
// coarsens. A step is one collapse (or its split) of the cluster's sequence: a sequential run
// of index writes through the side array, plus the applied flag and, for the few retired
// wedges of the cluster, a vertex rewrite.
//
// Fold-overs (SelectOptions::prevent_foldovers): the invariant is Instance::select's, every
// drawn face faces the way its original face does. After the moves, the drawn faces with a
// corner written in this call are tested (their slots are gathered by 64-entry block); a
// turned face refines the cluster owning its coarsest corner to just below that corner's
// node, and the faces that wrote are tested again, until none is turned.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>

#include "internal.h"
#include "view_eval.h"

namespace semisimp::runtime {

struct ClusterCutData {
  std::shared_ptr<const Hierarchy> owner;
  const HierarchyData* h = nullptr;
  const HierarchyData::ClusterTables* t = nullptr;
  float model[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  std::vector<uint32_t> prefix;    // per cluster
  std::vector<uint8_t> applied;    // per node
  std::vector<uint8_t> culled;     // per cluster: culled by the last select()
  std::vector<uint32_t> indices;   // 3 per face slot
  std::vector<float> vertices;     // per wedge, stride floats
  std::vector<DrawRange> draws;    // per cluster + top
  // Dirty tracking: 64-entry index blocks and single vertices written since refresh().
  static constexpr uint32_t kBlockShift = 6;
  std::vector<uint8_t> iblock;
  std::vector<uint32_t> iblock_list;  // blocks marked since refresh()
  std::vector<uint8_t> vmark;
  std::vector<uint32_t> vlist;
  std::vector<Range> iranges, vranges;
  // Fold checks: per cluster its prefix before this select() (kNone: not moved yet) and the
  // moved ones; the tasks (cluster, prefix range whose steps' cross faces to test) and the
  // merged side intervals of one task; per cluster the prefix a repair capped it at (kNone:
  // none) and the call until which the cap holds.
  struct Task {
    uint32_t c, lo, hi;
  };
  std::vector<uint32_t> from;
  std::vector<uint32_t> moved_list;
  std::vector<Task> tasks;
  std::vector<std::pair<uint32_t, uint32_t>> spans;
  std::vector<uint32_t> cap, cap_until;
  uint32_t serial = 0;
  // Per cluster the root's normal cone widened for the hysteresis (cos, sin), for cone_grow.
  std::vector<float> cone_cs;
  float cone_grow = -1;
  uint32_t faces = 0, front = 0;
  bool all_dirty = true;  // the first refresh() reports both buffers whole
};

namespace {

using CT = HierarchyData::ClusterTables;

inline void mark_block(ClusterCutData& s, uint32_t entry) noexcept {
  const uint32_t b = entry >> ClusterCutData::kBlockShift;
  if (!s.iblock[b]) {
    s.iblock[b] = 1;
    s.iblock_list.push_back(b);
  }
}

// Writes the runs [r0, r1) over side[lo ...].
inline void write_runs(ClusterCutData& s, uint32_t lo, uint32_t r0, uint32_t r1) noexcept {
  const CT& t = *s.t;
  const uint32_t* side = &t.side[lo];
  uint32_t* index = s.indices.data();
  for (uint32_t r = r0; r < r1; ++r) {
    const CT::Run run = t.runs[r];
    for (uint32_t j = 0; j < run.count; ++j) {
      const uint32_t e = side[j];
      index[e] = run.wedge;
      mark_block(s, e);
    }
    side += run.count;
  }
}

// The cut node a retired wedge of cluster c is drawn at: its node's highest applied ancestor
// in the cluster.
uint32_t retired_cut_node(const ClusterCutData& s, uint32_t w) noexcept {
  const HierarchyData& h = *s.h;
  uint32_t y = h.wedge_node[w];
  const uint32_t c = s.t->cluster_of[y];
  for (uint32_t p; (p = h.parent[y]) != kNone && s.t->cluster_of[p] == c && s.applied[p];) y = p;
  return y;
}

void write_vertex_at(ClusterCutData& s, uint32_t w, uint32_t node) noexcept {
  const HierarchyData& h = *s.h;
  float* v = &s.vertices[size_t(w) * h.stride];
  std::memcpy(v, &h.positions[3 * size_t(node)], 3 * sizeof(float));
  if (!s.vmark[w]) {
    s.vmark[w] = 1;
    s.vlist.push_back(w);
  }
}

// Moves cluster c to prefix `to`; returns the steps made.
uint32_t move_cluster(ClusterCutData& s, uint32_t c, uint32_t to) noexcept {
  const CT& t = *s.t;
  uint32_t& at = s.prefix[c];
  if (at == to) return 0;
  const uint32_t made_from = at;
  const uint32_t base = t.seq_offset[c], made = at < to ? to - at : at - to;
  for (; at < to; ++at) {  // collapses
    const uint32_t i = base + at;
    write_runs(s, t.step_side[i], t.run_offset[2 * size_t(i)], t.run_offset[2 * size_t(i) + 1]);
    s.applied[t.seq[i]] = 1;
  }
  for (; at > to; --at) {  // splits
    const uint32_t i = base + at - 1;
    write_runs(s, t.step_side[i], t.run_offset[2 * size_t(i) + 1], t.run_offset[2 * size_t(i) + 2]);
    s.applied[t.seq[i]] = 0;
  }
  for (uint32_t r = t.retired_offset[c]; r < t.retired_offset[c + 1]; ++r) {
    const uint32_t w = t.retired[r];
    const uint32_t y = retired_cut_node(s, w);
    if (std::memcmp(&s.vertices[size_t(w) * s.h->stride], &s.h->positions[3 * size_t(y)], 3 * sizeof(float)) != 0)
      write_vertex_at(s, w, y);
  }
  const uint32_t alive = t.alive[t.alive_offset[c] + to], was = s.draws[c].count / 3;
  if (s.from[c] == kNone) {
    s.from[c] = made_from;
    s.moved_list.push_back(c);
  }
  s.faces += alive - was;
  s.draws[c].count = 3 * alive;
  return made;
}

// The drawn face in slot `slot` faces against its original face.
bool turned(const ClusterCutData& s, uint32_t slot) noexcept {
  const HierarchyData& h = *s.h;
  const uint32_t* ix = &s.indices[3 * size_t(slot)];
  const float* p0 = &s.vertices[size_t(ix[0]) * h.stride];
  const float* p1 = &s.vertices[size_t(ix[1]) * h.stride];
  const float* p2 = &s.vertices[size_t(ix[2]) * h.stride];
  double n[3];
  triangle_normal(p0, p1, p2, n);
  const uint32_t q = h.face_normal[s.t->slot_face[slot]];
  if (q == 0) return false;  // a degenerate original has no orientation to keep
  const double o[3] = {double(int8_t(q & 0xff)), double(int8_t((q >> 8) & 0xff)), double(int8_t((q >> 16) & 0xff))};
  return n[0] * o[0] + n[1] * o[1] + n[2] * o[2] <= 0;
}

// Slot s is drawn: below its cluster's alive count (the top range always is).
inline bool drawn(const ClusterCutData& s, uint32_t slot, uint32_t c) noexcept {
  return slot - s.t->face_lo[c] < s.draws[c].count / 3 || c == s.t->K;
}

}  // namespace

ClusterCut::ClusterCut(std::unique_ptr<ClusterCutData> d) : d_(std::move(d)) {}
ClusterCut::~ClusterCut() = default;

Status ClusterCut::create(std::shared_ptr<const Hierarchy> hierarchy, std::unique_ptr<ClusterCut>* out) {
  if (!out) return Status(ErrorCode::kInvalidArgument, "ClusterCut::create: null output pointer");
  out->reset();
  if (!hierarchy) return Status(ErrorCode::kInvalidArgument, "ClusterCut::create: null hierarchy");
  const HierarchyData& h = hierarchy->data();
  if (!h.ct.built())
    return Status(ErrorCode::kInvalidArgument,
                  "ClusterCut::create: the hierarchy has no cluster tables (load it with "
                  "LoadOptions::cluster_max_leaves > 0; a hierarchy whose wedge parents are not at their nodes' "
                  "parents gets none)");
  try {
    auto d = std::make_unique<ClusterCutData>();
    d->owner = std::move(hierarchy);
    d->h = &h;
    d->t = &h.ct;
    const CT& t = h.ct;
    const uint32_t K = t.K;
    d->prefix.assign(K, 0);
    d->applied.assign(h.N, 0);
    d->culled.assign(K, 0);
    for (uint32_t n = 0; n < h.L; ++n) d->applied[n] = 1;
    d->indices = t.leaf_index;
    d->vertices.resize(size_t(h.W) * h.stride);
    for (uint32_t w = 0; w < h.W; ++w) {
      float* v = &d->vertices[size_t(w) * h.stride];
      std::memcpy(v, &h.positions[3 * size_t(h.wedge_node[w])], 3 * sizeof(float));
    }
    {  // attributes, as Instance's vertices carry them
      for (uint32_t w = 0; w < h.W; ++w) {
        float* v = &d->vertices[size_t(w) * h.stride];
        if (h.attr_offset[0] != kNone) std::memcpy(v + h.attr_offset[0], &h.normals[3 * size_t(w)], 3 * sizeof(float));
        if (h.attr_offset[1] != kNone) std::memcpy(v + h.attr_offset[1], &h.uv0[2 * size_t(w)], 2 * sizeof(float));
        if (h.attr_offset[2] != kNone) std::memcpy(v + h.attr_offset[2], &h.uv1[2 * size_t(w)], 2 * sizeof(float));
        if (h.attr_offset[3] != kNone) std::memcpy(v + h.attr_offset[3], &h.colors[4 * size_t(w)], 4 * sizeof(float));
        if (h.attr_offset[4] != kNone)
          for (int i = 0; i < 4; ++i) v[h.attr_offset[4] + i] = float(h.joints[4 * size_t(w) + i]);
        if (h.attr_offset[5] != kNone) std::memcpy(v + h.attr_offset[5], &h.weights[4 * size_t(w)], 4 * sizeof(float));
      }
    }
    d->draws.resize(size_t(K) + 1);
    for (uint32_t c = 0; c <= K; ++c) {
      d->draws[c].first = 3 * t.face_lo[c];
      d->draws[c].count = 3 * (c < K ? t.alive[t.alive_offset[c]] : t.face_lo[K + 1] - t.face_lo[K]);
    }
    const size_t blocks = (t.leaf_index.size() >> ClusterCutData::kBlockShift) + 1;
    d->iblock.assign(blocks, 0);
    d->from.assign(K, kNone);
    d->moved_list.reserve(K);
    d->tasks.reserve(4 * size_t(K) + 64);
    {
      uint32_t longest = 0;
      for (uint32_t c = 0; c < K; ++c) longest = std::max(longest, t.size(c));
      d->spans.reserve(longest + 1);
    }
    d->cap.assign(K, kNone);
    d->cap_until.assign(K, 0);
    d->cone_cs.assign(2 * size_t(K), 0);
    d->iblock_list.reserve(blocks);
    d->vmark.assign(h.W, 0);
    d->vlist.reserve(t.retired.size() + 1);
    d->iranges.reserve(blocks / 2 + 1);
    d->vranges.reserve(t.retired.size() + 1);
    // Start at the cluster roots.
    ClusterCutData& s = *d;
    s.faces = 0;
    for (uint32_t c = 0; c <= K; ++c) s.faces += s.draws[c].count / 3;
    for (uint32_t c = 0; c < K; ++c) move_cluster(s, c, t.floor_good[t.alive_offset[c] + t.size(c)]);
    s.front = 0;
    for (uint32_t c = 0; c < K; ++c) s.front += t.leaves[c] - s.prefix[c];
    // The initial buffers are all new: report everything at the first refresh.
    for (uint32_t c : s.moved_list) s.from[c] = kNone;
    s.moved_list.clear();
    *out = std::make_unique<ClusterCut>(std::move(d));
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kOutOfMemory, "ClusterCut::create: out of memory");
  }
  return Status();
}

const Hierarchy& ClusterCut::hierarchy() const { return *d_->owner; }

void ClusterCut::set_transform(const float m[16]) noexcept { std::memcpy(d_->model, m, sizeof d_->model); }

namespace {

// Lowers cluster c's prefix until its cut node `node` is split, onto a prefix at which no
// internal face is turned; returns the steps.
uint32_t refine_below(ClusterCutData& s, uint32_t c, uint32_t node) noexcept {
  const CT& t = *s.t;
  const uint32_t to = t.floor_good[t.alive_offset[c] + t.place[node]];
  const uint32_t steps = s.prefix[c] - to;
  move_cluster(s, c, to);
  return steps;
}

// The fold test of a select(): for each task (a cluster and the range of its sequence whose
// steps it made) the drawn cross faces with a corner in those steps' subtree ranges (their
// corners were rewritten; internal faces are kept by floor_good). A turned one refines the
// cluster of its coarsest corner (the interior cut node of largest effective bound), which
// becomes a task, and caps that cluster there for kCapCalls calls; the face is tested again.
constexpr uint32_t kCapCalls = 32;

uint32_t repair_folds(ClusterCutData& s, uint32_t* tests) noexcept {
  const CT& t = *s.t;
  const HierarchyData& h = *s.h;
  uint32_t forced = 0;
  s.tasks.clear();
  for (uint32_t c : s.moved_list)
    s.tasks.push_back({c, std::min(s.from[c], s.prefix[c]), std::max(s.from[c], s.prefix[c])});
  for (size_t ti = 0; ti < s.tasks.size(); ++ti) {
    const ClusterCutData::Task task = s.tasks[ti];
    const uint32_t c = task.c, base = t.seq_offset[c];
    s.spans.clear();
    for (uint32_t i = base + task.lo; i < base + task.hi; ++i) s.spans.push_back({t.step_side[i], t.step_end[i]});
    std::sort(s.spans.begin(), s.spans.end());
    const CT::Cross* list = t.cross.data() + t.cross_offset[c];
    const CT::Cross* list_end = t.cross.data() + t.cross_offset[c + 1];
    uint32_t done = 0;  // side positions below this are tested
    for (const auto& sp : s.spans) {
      const uint32_t a = std::max(sp.first, done), b = sp.second;
      if (a >= b) continue;
      done = b;
      const CT::Cross* x = std::lower_bound(list, list_end, a, [](const CT::Cross& y, uint32_t v) { return y.side < v; });
      for (; x != list_end && x->side < b; ++x) {
        while (x->dc == t.K || x->place >= s.prefix[x->dc]) {  // drawn
          ++*tests;
          if (!turned(s, x->slot)) break;
          uint32_t best = kNone, best_c = kNone;
          float best_b = -1;
          for (int k = 0; k < 3; ++k) {
            const uint32_t n = h.wedge_node[s.indices[3 * size_t(x->slot) + k]];
            const uint32_t cc = t.cluster_of[n];
            if (n < h.L || cc == kNone) continue;
            const float bb = t.bound[t.seq_offset[cc] + t.place[n]];
            if (bb > best_b) best_b = bb, best = n, best_c = cc;
          }
          if (best == kNone) break;  // all leaves: the original face
          const uint32_t before = s.prefix[best_c];
          forced += refine_below(s, best_c, best);
          s.tasks.push_back({best_c, s.prefix[best_c], before});
          s.cap[best_c] = s.prefix[best_c];
          s.cap_until[best_c] = s.serial + kCapCalls;
        }
      }
    }
  }
  return forced;
}

}  // namespace

ClusterSelectStats ClusterCut::select(const Camera& camera, const SelectOptions& o) noexcept {
  ClusterCutData& s = *d_;
  const CT& t = *s.t;
  const Eval ev(s.h, s.model, camera, o);
  const float tau = o.tau_pixels, low = o.tau_pixels * (1 - o.hysteresis), grow = o.hysteresis;
  const uint32_t call = ++s.serial;
  if (s.cone_grow != grow) {  // the widened cones (as Eval::back_facing widens them)
    s.cone_grow = grow;
    for (uint32_t c = 0; c < t.K; ++c) {
      float cs = t.cone[4 * size_t(c) + 3];
      if (grow > 0 && cs > 0) cs = std::cos(std::min(1.5707964f, s.h->cone_angle[t.root[c]] + 0.5f * grow));
      s.cone_cs[2 * size_t(c)] = cs;
      s.cone_cs[2 * size_t(c) + 1] = std::sqrt(std::max(0.0f, 1 - cs * cs));
    }
  }
  ClusterSelectStats st;
  for (uint32_t c = 0; c < t.K; ++c) {
    const uint32_t size = t.size(c);
    if (!size) continue;
    const Eval::Sphere q = ev.sphere_of(&t.sphere[4 * size_t(c)]);
    const float* cone = &t.cone[4 * size_t(c)];
    const uint32_t p = s.prefix[c];
    // Plane distances once for both culling tests (Eval::outside with and without growth).
    float dmin = kInf;
    if (ev.frustum)
      for (const auto& pl : ev.planes) dmin = std::min(dmin, pl[0] * q.c[0] + pl[1] * q.c[1] + pl[2] * q.c[2] + pl[3]);
    bool out_grown = dmin < -q.r * (1 + grow), out = dmin < -q.r;
    // Culled with growth implies culled without it (a grown sphere and a widened cone are
    // harder to cull).
    if (ev.backface) {
      if (!out_grown)
        out_grown = ev.cone_away(cone, s.cone_cs[2 * size_t(c)], s.cone_cs[2 * size_t(c) + 1], q.c, q.r * (1 + grow));
      if (out_grown) out = true;
      else if (!out) out = ev.cone_away(cone, cone[3], std::sqrt(std::max(0.0f, 1 - cone[3] * cone[3])), q.c, q.r);
    }
    s.culled[c] = out;
    st.clusters_culled += out;
    uint32_t target;
    if (out_grown) {
      target = size;
    } else {
      const float unit = ev.error_of(1.0f, q);  // s(Q): pixels per unit of bound
      const float* b = &t.bound[t.seq_offset[c]];
      // The number of sequence entries whose bound projects to at most `limit`.
      auto count = [&](float limit) -> uint32_t {
        const float x = unit < kInf ? limit / unit : 0.0f;
        return uint32_t(std::upper_bound(b, b + size, x) - b);
      };
      const uint32_t coarse = std::max(p, count(low));
      if (out) target = coarse;
      else {
        const uint32_t fine = count(tau);
        target = p > fine ? fine : coarse;
      }
    }
    if (s.cap[c] != kNone) {  // a repair's cap: until it expires or the cut goes finer anyway
      if (target <= s.cap[c] || int32_t(call - s.cap_until[c]) >= 0) s.cap[c] = kNone;
      else target = s.cap[c];
    }
    target = t.floor_good[t.alive_offset[c] + target];
    if (target != p) {
      ++st.clusters_changed;
      if (target < p) st.refined_steps += p - target;
      else st.coarsened_steps += target - p;
      move_cluster(s, c, target);
    }
  }
  if (o.prevent_foldovers) {
    st.forced_steps = repair_folds(s, &st.fold_tests);
    st.refined_steps += st.forced_steps;
  }
  for (uint32_t c : s.moved_list) s.from[c] = kNone;
  s.moved_list.clear();
  s.front = 0;
  for (uint32_t c = 0; c < t.K; ++c) s.front += t.leaves[c] - s.prefix[c];
  st.front_nodes = s.front;
  st.faces = s.faces;
  return st;
}

uint32_t ClusterCut::cluster_count() const noexcept { return d_->t->K; }
std::span<const uint32_t> ClusterCut::prefixes() const noexcept { return d_->prefix; }
std::span<const uint8_t> ClusterCut::applied() const noexcept { return d_->applied; }
std::span<const uint32_t> ClusterCut::node_clusters() const noexcept { return d_->t->cluster_of; }
std::span<const uint8_t> ClusterCut::culled() const noexcept { return d_->culled; }
uint32_t ClusterCut::face_count() const noexcept { return d_->faces; }
uint32_t ClusterCut::front_count() const noexcept { return d_->front; }
std::span<const float> ClusterCut::vertices() const noexcept { return d_->vertices; }
std::span<const uint32_t> ClusterCut::indices() const noexcept { return d_->indices; }
std::span<const uint32_t> ClusterCut::face_ids() const noexcept { return d_->t->slot_face; }
std::span<const DrawRange> ClusterCut::draws() const noexcept { return d_->draws; }

BufferUpdate ClusterCut::refresh() noexcept {
  ClusterCutData& s = *d_;
  s.iranges.clear();
  s.vranges.clear();
  const uint32_t E = uint32_t(s.indices.size());
  auto add = [&](uint32_t b) {
    const uint32_t first = b << ClusterCutData::kBlockShift;
    const uint32_t count = std::min<uint32_t>(1u << ClusterCutData::kBlockShift, E - first);
    if (!s.iranges.empty() && s.iranges.back().first + s.iranges.back().count == first) s.iranges.back().count += count;
    else s.iranges.push_back({first, count});
  };
  // Few blocks: sort the list; many: scan the marks (a byte per block, sequential).
  if (s.iblock_list.size() * 16 < s.iblock.size()) {
    std::sort(s.iblock_list.begin(), s.iblock_list.end());
    for (uint32_t b : s.iblock_list) {
      s.iblock[b] = 0;
      add(b);
    }
  } else {
    for (uint32_t b = 0; b < s.iblock.size(); ++b)
      if (s.iblock[b]) {
        s.iblock[b] = 0;
        add(b);
      }
  }
  s.iblock_list.clear();
  std::sort(s.vlist.begin(), s.vlist.end());
  for (uint32_t w : s.vlist) {
    s.vmark[w] = 0;
    if (!s.vranges.empty() && s.vranges.back().first + s.vranges.back().count == w) ++s.vranges.back().count;
    else s.vranges.push_back({w, 1});
  }
  s.vlist.clear();
  if (s.all_dirty) {
    s.all_dirty = false;
    s.iranges.assign(1, Range{0, E});
    s.vranges.assign(1, Range{0, s.h->W});
  }
  BufferUpdate u;
  u.index_ranges = s.iranges;
  u.vertex_ranges = s.vranges;
  u.index_count = E;
  u.vertex_count = s.h->W;
  return u;
}

uint32_t ClusterCut::count_turned_faces() const noexcept {
  const ClusterCutData& s = *d_;
  uint32_t n = 0;
  for (uint32_t c = 0; c <= s.t->K; ++c)
    for (uint32_t i = 0; i < s.draws[c].count / 3; ++i) n += turned(s, s.t->face_lo[c] + i);
  return n;
}

void ClusterCut::drawn_indices(std::vector<uint32_t>* out) const {
  out->clear();
  for (const DrawRange& r : d_->draws) out->insert(out->end(), d_->indices.begin() + r.first, d_->indices.begin() + r.first + r.count);
}

}  // namespace semisimp::runtime
