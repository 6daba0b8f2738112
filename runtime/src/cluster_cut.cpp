// The cluster-granular view-dependent cut (ClusterCut): per-cluster prefixes of an
// error-ordered node sequence, moved by the precomputed writes of cluster_tables.cpp.
//
// Method: clustered progressive meshes (Yoon et al. 2004, "Quick-VDR"; Sander & Mitchell
// 2005, "Progressive Buffers"), with the τ test of Instance::select (view_eval.h) made
// conservative per cluster: the error of a bound e over any sphere inside the cluster's
// enclosing sphere Q is at most e · s(Q), s(Q) the projected error of a unit bound over Q
// (depth and tangents are monotone in the sphere), so the coarsest prefix whose effective
// bounds are all ≤ τ / s(Q) leaves every node of the cluster within τ. Hysteresis as in
// select(): a visible cluster coarsens only to τ(1 − h) / s(Q), a cluster culled with Q grown
// by h collapses to its root, one culled only without the growth keeps its prefix or
// coarsens. A step is one collapse (or its split) of the cluster's sequence: its list of index
// writes (the corners whose vertex slot changes, of the faces drawn after it), the vertex
// slots the node's wedges (and retired wedges below them) now show, and the applied flag.
//
// Fold-overs (SelectOptions::prevent_foldovers): the invariant is Instance::select's, every
// drawn face faces the way its original face does. Faces internal to a cluster are kept by
// its good prefixes (floor_good, found at load); cross faces the load proved safe are never
// tested; the others, after the moves, when drawn and with a corner in a moved cluster's
// step ranges (repair_folds). A turned face refines the cluster of its coarsest corner to
// just below that corner's node, whose new steps are tested in turn, until none is turned;
// the cluster then may not coarsen past that prefix for a while (kCapCalls). The choice is
// made for every cluster first (four at a time for culling and scale, cull_lanes), then
// the moves, with their first records prefetched a few moves ahead.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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
  std::vector<float> vertices;     // per vertex slot (leaf wedge chains), stride floats
  std::vector<uint32_t> slot_wedge, slot_node;  // per vertex slot: the wedge it shows, at that node
  std::vector<uint8_t> vblock;  // per 64 vertex slots: written since refresh() (scanned by it)
  std::vector<DrawRange> draws;    // per cluster + top
  // Dirty tracking: 64-entry blocks of index entries (and of vertex slots, vblock) written since refresh().
  static constexpr uint32_t kBlockShift = 6;
  std::vector<uint8_t> iblock;  // per block: written since refresh() (refresh scans them: ~100 KB at 1M faces)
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
  std::vector<HierarchyData::ClusterTables::Step> spans;
  std::vector<uint32_t> cand;  // drawn cross entries gathered for a batch of tests
  static constexpr size_t kBatch = 2048;
  std::vector<uint32_t> cap, cap_until;
  uint32_t serial = 0;
  struct Move {
    uint32_t c, to;
  };
  std::vector<Move> moves;  // this select()'s targets, made after choosing them all
  // Per cluster the root's normal cone widened for the hysteresis (Kp cosines, then Kp sines),
  // for cone_grow; and the four-lane choice's results (see cull_lanes).
  std::vector<float> cone_cs;
  float cone_grow = -1;
  std::vector<float> unit;     // per cluster: s(Q), pixels per unit of bound
  std::vector<uint8_t> cull;   // per cluster: bit 0 culled, bit 1 culled with Q grown by h
  uint32_t faces = 0, front = 0;
  bool all_dirty = true;  // the first refresh() reports both buffers whole
};

namespace {

using CT = HierarchyData::ClusterTables;

// Makes the index writes [w0, w1).
inline void write_list(ClusterCutData& s, uint32_t w0, uint32_t w1) noexcept {
  const CT::Write* w = s.t->writes.data();
  uint32_t* index = s.indices.data();
  uint8_t* mark = s.iblock.data();
  for (uint32_t i = w0; i < w1; ++i) {
    index[w[i].entry] = w[i].slot;
    mark[w[i].entry >> ClusterCutData::kBlockShift] = 1;
  }
}

// Vertex slot `slot` shows wedge w at node n's position.
void write_slot(ClusterCutData& s, uint32_t slot, uint32_t w, uint32_t n) noexcept {
  const HierarchyData& h = *s.h;
  float* v = &s.vertices[size_t(slot) * h.stride];
  std::memcpy(v, &h.positions[3 * size_t(n)], 3 * sizeof(float));
  if (h.attributes && w != s.slot_wedge[slot]) copy_wedge_attributes(h, w, v);
  s.slot_wedge[slot] = w;
  s.slot_node[slot] = n;
  s.vblock[slot >> ClusterCutData::kBlockShift] = 1;
}

// The lines step i's application reads first: its writes and vertex records (far from the
// previous step's: the misses a move would otherwise wait for).
inline void prefetch_step(const ClusterCutData& s, uint32_t i, bool collapse) noexcept {
  const CT& t = *s.t;
  const CT::Step& st = t.steps[i];
  __builtin_prefetch(&t.writes[collapse ? st.collapse : st.split]);
  __builtin_prefetch(&t.vrecs[st.vrec]);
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
    if (at + 1 < to) prefetch_step(s, i + 1, true);
    const CT::Step& st = t.steps[i];
    write_list(s, st.collapse, st.split);
    for (uint32_t v = st.vrec; v < t.steps[i + 1].vrec; ++v) write_slot(s, t.vrecs[v].slot, t.vrecs[v].wedge, t.vrecs[v].node);
    s.applied[t.seq[i]] = 1;
  }
  for (; at > to; --at) {  // splits
    const uint32_t i = base + at - 1;
    if (at - 1 > to) prefetch_step(s, i - 1, false);
    const CT::Step& st = t.steps[i];
    write_list(s, st.split, t.steps[i + 1].collapse);
    for (uint32_t v = t.steps[i + 1].vrec; v-- > st.vrec;)
      write_slot(s, t.vrecs[v].slot, t.vrecs[v].wedge_before, t.vrecs[v].node_before);
    s.applied[t.seq[i]] = 0;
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

// The drawn face in slot `slot` faces against its original face, whose packed normal is q
// (HierarchyData::face_normal; 0, a degenerate original, has no orientation to keep).
bool turned(const ClusterCutData& s, uint32_t slot, uint32_t q) noexcept {
  if (q == 0) return false;
  const HierarchyData& h = *s.h;
  const uint32_t* ix = &s.indices[3 * size_t(slot)];
  const float* p0 = &s.vertices[size_t(ix[0]) * h.stride];
  const float* p1 = &s.vertices[size_t(ix[1]) * h.stride];
  const float* p2 = &s.vertices[size_t(ix[2]) * h.stride];
  double n[3];
  triangle_normal(p0, p1, p2, n);
  const double o[3] = {double(int8_t(q & 0xff)), double(int8_t((q >> 8) & 0xff)), double(int8_t((q >> 16) & 0xff))};
  return n[0] * o[0] + n[1] * o[1] + n[2] * o[2] <= 0;
}
bool turned(const ClusterCutData& s, uint32_t slot) noexcept {
  return turned(s, slot, s.h->face_normal[s.t->slot_face[slot]]);
}

// The number of entries of the ascending b[0, size) that are <= x, searched from `hint`
// outward (galloping: prefixes move little between frames).
inline uint32_t count_from(const float* b, uint32_t size, float x, uint32_t hint) noexcept {
  if (hint < size && b[hint] <= x) {
    uint32_t lo = hint + 1, step = 1;  // b[lo - 1] <= x
    while (lo + step <= size && b[lo + step - 1] <= x) {
      lo += step;
      step *= 2;
    }
    return uint32_t(std::upper_bound(b + lo, b + std::min(lo + step, size), x) - b);
  }
  uint32_t hi = std::min(hint, size), step = 1;  // b[hi] > x, or hi == size
  while (hi >= step && b[hi - step] > x) {
    hi -= step;
    step *= 2;
  }
  const uint32_t lo = hi >= step ? hi - step : 0;
  return uint32_t(std::upper_bound(b + lo, b + hi, x) - b);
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
    // Vertex slots at prefix 0: slot s shows leaf wedge s.
    d->vertices.assign(size_t(h.LW) * h.stride, 0.0f);
    d->slot_wedge.assign(h.LW, kNone);
    d->slot_node.assign(h.LW, kNone);
    d->vblock.assign((h.LW >> ClusterCutData::kBlockShift) + 1, 0);
    for (uint32_t w = 0; w < h.LW; ++w) {
      d->slot_wedge[w] = kNone;  // write_slot writes the attributes of a new wedge
      write_slot(*d, w, w, h.wedge_node[w]);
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
    d->moves.reserve(K);
    d->unit.assign(t.Kp, 0.0f);
    d->cull.assign(t.Kp, 0);
    d->tasks.reserve(4 * size_t(K) + 64);
    {
      uint32_t longest = 0;
      for (uint32_t c = 0; c < K; ++c) longest = std::max(longest, t.size(c));
      d->spans.reserve(longest + 1);
      uint32_t widest = 0;
      for (uint32_t c = 0; c < K; ++c) widest = std::max(widest, t.cross_offset[c + 1] - t.cross_offset[c]);
      d->cand.reserve(ClusterCutData::kBatch + widest + 1);
    }
    d->cap.assign(K, kNone);
    d->cap_until.assign(K, 0);
    d->cone_cs.assign(2 * size_t(t.Kp), 0);
    d->iranges.reserve(blocks / 2 + 1);
    d->vranges.reserve(h.LW / 2 + 1);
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
// becomes a task, and caps that cluster there (no coarser) for kCapCalls calls; the face is
// tested again.
constexpr uint32_t kCapCalls = 128;

uint32_t repair_folds(ClusterCutData& s, uint32_t* tests) noexcept {
  const CT& t = *s.t;
  const HierarchyData& h = *s.h;
  uint32_t forced = 0;
  s.tasks.clear();
  for (uint32_t c : s.moved_list)
    s.tasks.push_back({c, std::min(s.from[c], s.prefix[c]), std::max(s.from[c], s.prefix[c])});
  // Tests the gathered candidates in order, their index rows and vertices prefetched a few
  // candidates ahead (the misses of different faces overlap); repairs append tasks.
  auto test_batch = [&]() {
    const size_t m = s.cand.size();
    for (size_t k = 0; k < m; ++k) {
      if (k + 16 < m) __builtin_prefetch(&s.indices[3 * size_t(t.cross[s.cand[k + 16]].slot)]);
      if (k + 8 < m) {
        const uint32_t* ix = &s.indices[3 * size_t(t.cross[s.cand[k + 8]].slot)];
        for (int j = 0; j < 3; ++j) __builtin_prefetch(&s.vertices[size_t(ix[j]) * h.stride]);
      }
      const CT::Cross& y = t.cross[s.cand[k]];
      while (y.dc == t.K || y.place >= s.prefix[y.dc]) {  // still drawn (a repair may have changed it)
        ++*tests;
        if (!turned(s, y.slot, y.normal)) break;
        uint32_t best = kNone, best_c = kNone;
        float best_b = -1;
        for (int j = 0; j < 3; ++j) {
          const uint32_t n = s.slot_node[s.indices[3 * size_t(y.slot) + j]];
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
    s.cand.clear();
  };
  s.cand.clear();
  for (size_t ti = 0; ti < s.tasks.size(); ++ti) {
    const ClusterCutData::Task task = s.tasks[ti];
    const uint32_t c = task.c, base = t.seq_offset[c];
    s.spans.clear();
    for (uint32_t i = base + task.lo; i < base + task.hi; ++i) s.spans.push_back(t.steps[i]);
    // By start, the longer first: a subtree sharing its start with its parent's comes after
    // it and is skipped whole.
    std::sort(s.spans.begin(), s.spans.end(),
              [](const CT::Step& a, const CT::Step& b) { return a.side < b.side || (a.side == b.side && a.end > b.end); });
    // The drawn cross corners inside the spans, from each span's first cross entry (subtree
    // ranges nest or are disjoint, so the sorted spans merge by skipping those inside the
    // previous one).
    const CT::Cross* list_end = t.cross.data() + t.cross_offset[c + 1];
    uint32_t done = 0;  // side positions below this are covered
    for (const CT::Step& sp : s.spans) {
      if (sp.end <= done) continue;
      const CT::Cross* x = t.cross.data() + sp.cross;  // (laminar spans: sp.side >= done here)
      done = sp.end;
      for (; x != list_end && x->side < sp.end; ++x)
        if (x->dc == t.K || x->place >= s.prefix[x->dc]) s.cand.push_back(uint32_t(x - t.cross.data()));
    }
    // Batches of a few thousand, and whatever is gathered once the tasks run out.
    if (s.cand.size() >= ClusterCutData::kBatch || ti + 1 == s.tasks.size()) test_batch();
  }
  return forced;
}

}  // namespace

namespace {

// For every cluster, one at a time (no SSE2, or SelectOptions::screen_full_pass off for
// comparisons): its culling with and without the hysteresis growth and s(Q), with Eval's own
// tests.
void cull_scalar(ClusterCutData& s, const Eval& ev, float grow) noexcept {
  const CT& t = *s.t;
  const size_t Kp = t.Kp;
  const float* L = t.lanes.data();
  for (uint32_t c = 0; c < t.K; ++c) {
    const Eval::Sphere q = ev.sphere_of(&t.sphere[4 * size_t(c)]);
    const float* cone = &t.cone[4 * size_t(c)];
    bool out = ev.outside(q, 0), outg = ev.outside(q, grow);
    if (ev.backface) {
      out = out || ev.cone_away(cone, cone[3], L[CT::kSin * Kp + c], q.c, q.r);
      outg = outg || ev.cone_away(cone, s.cone_cs[c], s.cone_cs[Kp + c], q.c, q.r * (1 + grow));
    }
    s.unit[c] = ev.error_of(1.0f, q);
    s.cull[c] = uint8_t(out | (outg << 1));
  }
}

// For every cluster, four at a time: its culling with and without the hysteresis growth and
// s(Q), the projected error of a unit bound over its enclosing sphere Q: Eval::sphere_of,
// the planes of Eval::outside, Eval::cone_away (strict cone and cone widened by the
// hysteresis) and Eval::error_of with the same operations in the same order, lane by lane
// (so the same results but for contraction of the scalar code into FMAs, which the
// conservative bound does not rely on; RuntimeClusterCut.FourLaneChoiceEqualsTheScalarOne).
void cull_lanes(ClusterCutData& s, const Eval& ev, float grow) noexcept {
#if defined(__SSE2__)
  const CT& t = *s.t;
  const size_t Kp = t.Kp;
  const float* L = t.lanes.data();
  const float g1 = 1 + grow;
  const __m128 m0 = _mm_set1_ps(ev.mv[0]), m1 = _mm_set1_ps(ev.mv[1]), m2 = _mm_set1_ps(ev.mv[2]);
  const __m128 m4 = _mm_set1_ps(ev.mv[4]), m5 = _mm_set1_ps(ev.mv[5]), m6 = _mm_set1_ps(ev.mv[6]);
  const __m128 m8 = _mm_set1_ps(ev.mv[8]), m9 = _mm_set1_ps(ev.mv[9]), m10 = _mm_set1_ps(ev.mv[10]);
  const __m128 m12 = _mm_set1_ps(ev.mv[12]), m13 = _mm_set1_ps(ev.mv[13]), m14 = _mm_set1_ps(ev.mv[14]);
  const __m128 scale = _mm_set1_ps(ev.scale), grow1 = _mm_set1_ps(g1), zero = _mm_setzero_ps(), one = _mm_set1_ps(1);
  const __m128 K = _mm_set1_ps(ev.K), tanx = _mm_set1_ps(ev.tan_x), tany = _mm_set1_ps(ev.tan_y);
  const __m128 inf = _mm_set1_ps(kInf), eps = _mm_set1_ps(1e-6f);
  const __m128 absmask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
  for (size_t c = 0; c < Kp; c += 4) {
    const __m128 cx = _mm_loadu_ps(L + CT::kCx * Kp + c), cy = _mm_loadu_ps(L + CT::kCy * Kp + c),
                 cz = _mm_loadu_ps(L + CT::kCz * Kp + c), cr = _mm_loadu_ps(L + CT::kR * Kp + c);
    const __m128 qx = _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(m0, cx), _mm_mul_ps(m4, cy)), _mm_mul_ps(m8, cz)), m12);
    const __m128 qy = _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(m1, cx), _mm_mul_ps(m5, cy)), _mm_mul_ps(m9, cz)), m13);
    const __m128 qz = _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(m2, cx), _mm_mul_ps(m6, cy)), _mm_mul_ps(m10, cz)), m14);
    const __m128 r = _mm_mul_ps(cr, scale), rg = _mm_mul_ps(r, grow1);
    __m128 out = _mm_setzero_ps(), outg = _mm_setzero_ps();
    if (ev.frustum) {
      __m128 dmin = inf;
      for (const auto& pl : ev.planes) {
        const __m128 d = _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_set1_ps(pl[0]), qx), _mm_mul_ps(_mm_set1_ps(pl[1]), qy)),
                                               _mm_mul_ps(_mm_set1_ps(pl[2]), qz)),
                                    _mm_set1_ps(pl[3]));
        dmin = _mm_min_ps(dmin, d);
      }
      const __m128 neg = _mm_sub_ps(zero, r), negg = _mm_sub_ps(zero, rg);
      out = _mm_cmplt_ps(dmin, neg);
      outg = _mm_cmplt_ps(dmin, negg);
    }
    if (ev.backface) {
      const __m128 axx = _mm_loadu_ps(L + CT::kAx * Kp + c), axy = _mm_loadu_ps(L + CT::kAy * Kp + c),
                   axz = _mm_loadu_ps(L + CT::kAz * Kp + c);
      const __m128 ax = _mm_add_ps(_mm_add_ps(_mm_mul_ps(m0, axx), _mm_mul_ps(m4, axy)), _mm_mul_ps(m8, axz));
      const __m128 ay = _mm_add_ps(_mm_add_ps(_mm_mul_ps(m1, axx), _mm_mul_ps(m5, axy)), _mm_mul_ps(m9, axz));
      const __m128 az = _mm_add_ps(_mm_add_ps(_mm_mul_ps(m2, axx), _mm_mul_ps(m6, axy)), _mm_mul_ps(m10, axz));
      const __m128 al = _mm_sqrt_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(ax, ax), _mm_mul_ps(ay, ay)), _mm_mul_ps(az, az)));
      const __m128 dist = _mm_sqrt_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(qx, qx), _mm_mul_ps(qy, qy)), _mm_mul_ps(qz, qz)));
      const __m128 dot = _mm_add_ps(_mm_add_ps(_mm_mul_ps(ax, qx), _mm_mul_ps(ay, qy)), _mm_mul_ps(az, qz));
      const __m128 alive = _mm_cmpgt_ps(al, zero);
      auto away = [&](__m128 cs, __m128 sn, __m128 rr) {
        const __m128 rhs = _mm_mul_ps(al, _mm_add_ps(_mm_mul_ps(sn, dist), _mm_mul_ps(rr, _mm_add_ps(one, sn))));
        return _mm_and_ps(_mm_and_ps(_mm_cmpgt_ps(cs, eps), alive), _mm_cmpge_ps(dot, rhs));
      };
      out = _mm_or_ps(out, away(_mm_loadu_ps(L + CT::kCos * Kp + c), _mm_loadu_ps(L + CT::kSin * Kp + c), r));
      outg = _mm_or_ps(outg, away(_mm_loadu_ps(&s.cone_cs[c]), _mm_loadu_ps(&s.cone_cs[Kp + c]), rg));
    }
    // error_of(1, q): scale · K / zmin · sqrt(1 + tx² + ty²), infinite where zmin <= 0.
    const __m128 zmin = _mm_sub_ps(_mm_sub_ps(zero, qz), r);
    const __m128 inv = _mm_div_ps(one, zmin);
    const __m128 tx = _mm_min_ps(tanx, _mm_mul_ps(_mm_add_ps(_mm_and_ps(qx, absmask), r), inv));
    const __m128 ty = _mm_min_ps(tany, _mm_mul_ps(_mm_add_ps(_mm_and_ps(qy, absmask), r), inv));
    const __m128 e = _mm_mul_ps(_mm_mul_ps(_mm_mul_ps(scale, K), inv),
                                _mm_sqrt_ps(_mm_add_ps(_mm_add_ps(one, _mm_mul_ps(tx, tx)), _mm_mul_ps(ty, ty))));
    const __m128 behind = _mm_cmple_ps(zmin, zero);
    const __m128 unit = _mm_or_ps(_mm_and_ps(behind, inf), _mm_andnot_ps(behind, e));
    _mm_storeu_ps(&s.unit[c], unit);
    const int mo = _mm_movemask_ps(out), mg = _mm_movemask_ps(outg);
    for (int k = 0; k < 4; ++k) s.cull[c + k] = uint8_t(((mo >> k) & 1) | (((mg >> k) & 1) << 1));
  }
#else
  cull_scalar(s, ev, grow);
#endif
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
      s.cone_cs[c] = cs;
      s.cone_cs[t.Kp + c] = std::sqrt(std::max(0.0f, 1 - cs * cs));
    }
  }
  ClusterSelectStats st;
  if (o.screen_full_pass) cull_lanes(s, ev, grow);
  else cull_scalar(s, ev, grow);
  for (uint32_t c = 0; c < t.K; ++c) {
    if (c + 8 < t.K) {  // the lines of a cluster's sequence its search reads: far apart, so prefetched
      const uint32_t f = c + 8, pf = s.prefix[f];
      __builtin_prefetch(&t.bound[t.seq_offset[f] + std::min(pf, t.size(f) - (t.size(f) > 0))]);
      __builtin_prefetch(&t.floor_good[t.alive_offset[f] + pf]);
    }
    const uint32_t size = t.size(c);
    if (!size) continue;
    const uint32_t p = s.prefix[c];
    // Culled with growth implies culled without it (a grown sphere and a widened cone are
    // harder to cull).
    const bool out_grown = s.cull[c] & 2, out = s.cull[c] != 0;
    s.culled[c] = out;
    st.clusters_culled += out;
    uint32_t target;
    if (out_grown) {
      target = size;
    } else {
      const float unit = s.unit[c];  // s(Q): pixels per unit of bound
      const float* b = &t.bound[t.seq_offset[c]];
      // The number of sequence entries whose bound projects to at most `limit`.
      auto count = [&](float limit) -> uint32_t { return count_from(b, size, unit < kInf ? limit / unit : 0.0f, p); };
      const float xt = unit < kInf ? tau / unit : 0.0f, xl = unit < kInf ? low / unit : 0.0f;
      if ((p == size || b[p] > xl) && (out || p == 0 || b[p - 1] <= xt)) {
        target = p;  // the usual case: neither finer (τ) nor coarser (τ(1 − h)) is due
      } else {
        const uint32_t coarse = std::max(p, count(low));
        if (out) target = coarse;
        else {
          const uint32_t fine = count(tau);
          target = p > fine ? fine : coarse;
        }
      }
    }
    if (s.cap[c] != kNone) {  // a repair's cap: no coarser than it until it expires
      if (int32_t(call - s.cap_until[c]) >= 0) s.cap[c] = kNone;
      else target = std::min(target, s.cap[c]);
    }
    target = t.floor_good[t.alive_offset[c] + target];
    if (target != p) {
      ++st.clusters_changed;
      if (target < p) st.refined_steps += p - target;
      else st.coarsened_steps += target - p;
      s.moves.push_back({c, target});
    }
  }
  // The moves, the first step of a move a few ahead prefetched: its Step record (and the
  // cluster's new face count) eight ahead, then (once that is in) its writes and vertex
  // records four ahead.
  auto first_step = [&](const ClusterCutData::Move& m) {
    const uint32_t p = s.prefix[m.c];
    return t.seq_offset[m.c] + (m.to > p ? p : p - 1);
  };
  for (size_t k = 0; k < s.moves.size(); ++k) {
    if (k + 8 < s.moves.size()) {
      const ClusterCutData::Move& m = s.moves[k + 8];
      __builtin_prefetch(&t.steps[first_step(m)]);
      __builtin_prefetch(&t.alive[t.alive_offset[m.c] + m.to]);
    }
    if (k + 4 < s.moves.size()) prefetch_step(s, first_step(s.moves[k + 4]), s.moves[k + 4].to > s.prefix[s.moves[k + 4].c]);
    move_cluster(s, s.moves[k].c, s.moves[k].to);
  }
  s.moves.clear();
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
std::span<const uint32_t> ClusterCut::vertex_wedges() const noexcept { return d_->slot_wedge; }
std::span<const uint32_t> ClusterCut::vertex_nodes() const noexcept { return d_->slot_node; }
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
  // The marks, eight at a time (most words are all clear or all set).
  const uint32_t B = uint32_t(s.iblock.size());
  uint32_t b = 0;
  for (; b + 8 <= B; b += 8) {
    uint64_t word;
    std::memcpy(&word, &s.iblock[b], 8);
    if (!word) continue;
    for (uint32_t k = 0; k < 8; ++k)
      if (s.iblock[b + k]) add(b + k);
    std::memset(&s.iblock[b], 0, 8);
  }
  for (; b < B; ++b)
    if (s.iblock[b]) {
      s.iblock[b] = 0;
      add(b);
    }
  // The same for the vertex slots.
  const uint32_t V = s.h->LW;
  auto vadd = [&](uint32_t b) {
    const uint32_t first = b << ClusterCutData::kBlockShift;
    const uint32_t count = std::min<uint32_t>(1u << ClusterCutData::kBlockShift, V - first);
    if (!count) return;
    if (!s.vranges.empty() && s.vranges.back().first + s.vranges.back().count == first) s.vranges.back().count += count;
    else s.vranges.push_back({first, count});
  };
  for (uint32_t vb = 0; vb < s.vblock.size(); ++vb)
    if (s.vblock[vb]) {
      s.vblock[vb] = 0;
      vadd(vb);
    }
  if (s.all_dirty) {
    s.all_dirty = false;
    s.iranges.assign(1, Range{0, E});
    s.vranges.assign(1, Range{0, s.h->LW});
  }
  BufferUpdate u;
  u.index_ranges = s.iranges;
  u.vertex_ranges = s.vranges;
  u.index_count = E;
  u.vertex_count = s.h->LW;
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
