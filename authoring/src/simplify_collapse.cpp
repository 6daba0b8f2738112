// The hierarchy builder: greedy quadric-error edge collapse run to completion.
//
// Method. Garland & Heckbert 1997 ("Surface Simplification Using Quadric Error Metrics"):
// every vertex carries the sum of the area-weighted squared-distance quadrics of its faces'
// planes; collapsing an edge adds the endpoints' quadrics and places the new node at the
// quadric's minimiser (detail::place: the 3x3 solve when well conditioned, else the best
// point of the segment; an endpoint wins ties). Boundary and non-manifold edges add planes
// through the edge perpendicular to each incident face (GH97 §6.2), seam edges likewise
// with their own weight. Attributes follow Hoppe 1999 ("New Quadric Metric for Simplifying
// Meshes with Appearance Attributes"): each wedge carries, per attribute channel j, the
// accumulated area-weighted linear fits s_j(x) = g_j·x + d_j of its faces; the channel
// values are eliminated in closed form (s_j = (G_j·x + D_j)/area), which leaves an extra
// 3x3 quadric per wedge that is added to the geometric one before the placement solve, and
// gives the new wedge's attribute values at the chosen position. Li & Watson §4–5: the
// history of collapses run to completion is the simplification hierarchy; the order of
// collapses is the automatic order list.
//
// Invariants kept by the loop:
//  * Node and wedge ids grow with creation: parent > child, wedge_parent > wedge.
//  * The cost of an edge depends only on its two endpoint nodes, which are immutable once
//    created (quadrics, wedges, the faces shared by both). So a cost stays exact until an
//    endpoint dies: it is computed once, when the edge appears, and kept in the neighbour
//    lists at both ends. The main queue (NodeHeap) holds each node that owns (is the lower
//    end of) a live, not rejected edge, keyed by its best one; its least node's best edge
//    is the least edge. Legality (flips, link condition, valence) depends on the
//    neighbourhood and is checked when the least edge comes up; a rejected edge leaves the
//    queue (its owner is re-keyed), is marked on both endpoints and re-queued when a
//    collapse next touches either endpoint's one-ring.
//  * Per live node: the live faces around it and its neighbours (edges of the current
//    mesh plus edges left by faces that died, so a component stays connected to the end).
//  * Wedges join only when a removed face had both as corners, so a wedge's leaf wedges
//    are always of one chart (charts connect through shared wedges) and no face of any
//    cut mixes charts or materials (import splits wedges by material). Joining two wedges
//    of one node would glue the two sides of a seam: vetoed while anything else is
//    possible. A group no surviving face uses retires instead of becoming a wedge.
//  * Seam planes go on UV/colour/skinning/material discontinuities only: a crease that
//    differs only in normals is held by the face planes on its two sides.
//  * No allocation in the loop beyond amortised growth of reused buffers: list pools are
//    compacted in place; the queue is sized once (edges only merge).
//
// Speed. A collapse costs about the same on a mesh that fits in L2 as on a million-face
// one (2.5 vs 4 us), so instructions and mispredicted branches weigh as much as cache
// misses: callgrind counted ~16k instructions and ~150 mispredicted branches per collapse
// before the hot loops were rewritten with selects (heap child choice, boundary test,
// neighbour union, survivor faces, list merge, placement; eval at both endpoints in one
// SSE2 register). Independent evaluations run two to an SSE2 register, one per lane with
// the scalar operations, so the bits do not change: the queue's costs (detail::place2,
// about nine in ten placements) and the flip test's faces. Where a collapse touches a few
// dozen nodes scattered over arrays of hundreds of megabytes, the misses come on top: so
// the data is also laid out to touch as few lines as possible: a node's hot fields
// (position, list spans, wedge span, marks, dead flag) share one line (NodeHot), a face's
// corner nodes and wedges share half a line (FaceHot), a neighbour entry keeps the edge's
// cost beside it (Nbr), dead faces are told apart by their corners, not by a flag array,
// and the set-up counts list sizes in 4-byte cursors rather than in the 64-byte nodes.
// Besides: the indexed heap of nodes (no stale entries to sift through; a third as many
// entries as a heap of edges, and a collapse re-keys only the neighbours whose best edge it
// changed), prefetches issued as soon as the addresses are known, and huge pages for the
// big arrays (simplify_memory.h). The working arrays are freed before the output's quadrics and
// bounds are made, which lowers the peak. When TBB allows more than one thread, the work
// outside the loop that splits into independent pieces runs in parallel (the initial costs
// of positions-only meshes, the per-node output, most of compute_bounds); the loop itself
// is sequential, and the hierarchy is bit-identical for every thread count.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <string>


#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "quadric.h"
#include "simplify_memory.h"
#include "semisimp/authoring.h"

namespace semisimp {
namespace {

using detail::assign_huge;
using detail::Quadric;
using detail::reserve_huge;

constexpr uint32_t kNone = ~0u;
constexpr uint32_t kDeferred = 1u << 31;  // mark on a neighbour-list entry: edge was rejected
constexpr uint32_t kIdMask = ~kDeferred;

// Vetoes are lifted in this order when nothing legal is left (see Builder::run). With
// partitions (BuildOptions::partition) a collapse joining two labels is vetoed at every
// level until a pass at kAnything finds nothing else; then partitions merge, from kNoFlip.
enum Level : int {
  kStrict = 0,    // everything checked
  kNoFlip = 1,    // flips and valence allowed
  kNoLink = 2,    // topology changes (link condition, pinches) allowed too
  kAnything = 3,  // seam crossing allowed too: always succeeds
};

// The queue key of an edge's cost: the bits of the float, which order like the costs for
// non-negative floats. -0 is keyed as +0 (its sign bit would sort it after +inf), NaN as +inf.
uint32_t key_bits(double cost) {
  float c = float(cost);
  uint32_t bits;
  std::memcpy(&bits, &c, 4);
  return c > 0 ? bits : c == 0 ? 0u : 0x7f800000u;
}

// The queue of the forced passes (see Builder::run): a 4-ary min-heap of (cost bits << 32 |
// u, v). Non-negative floats order like their bit patterns, so one integer compare orders
// by cost and breaks ties by the lower endpoint id, the second word by the other id:
// deterministic. Entries are never updated in place: an entry whose endpoint died is
// dropped when popped (lazy deletion), which is cheap for these short, rare passes.
class CandidateHeap {
 public:
  void reserve(size_t n) { e_.reserve(n); }
  void release() { std::vector<Entry>().swap(e_); }
  bool empty() const { return e_.empty(); }
  size_t size() const { return e_.size(); }

  void push(double cost, uint32_t u, uint32_t v) {
    Entry x{uint64_t(key_bits(cost)) << 32 | u, v};
    size_t i = e_.size();
    e_.push_back(x);
    while (i > 0) {
      size_t parent = (i - 1) / 4;
      if (!less(x, e_[parent])) break;
      e_[i] = e_[parent];
      i = parent;
    }
    e_[i] = x;
  }

  void pop(uint32_t* u, uint32_t* v) {
    *u = uint32_t(e_[0].key), *v = uint32_t(e_[0].v);
    Entry last = e_.back();
    e_.pop_back();
    if (!e_.empty()) sift_down(0, last);
  }

 private:
  struct Entry {
    uint64_t key;  // cost bits << 32 | u
    uint64_t v;
  };
  static bool less(const Entry& a, const Entry& b) { return a.key != b.key ? a.key < b.key : a.v < b.v; }

  void sift_down(size_t i, Entry x) {
    const size_t n = e_.size();
    for (;;) {
      size_t c = 4 * i + 1;
      if (c >= n) break;
      size_t best = c;
      size_t end = std::min(c + 4, n);
      for (size_t j = c + 1; j < end; ++j)
        if (less(e_[j], e_[best])) best = j;
      if (!less(e_[best], x)) break;
      e_[i] = e_[best];
      i = best;
    }
    e_[i] = x;
  }

  std::vector<Entry> e_;
};

// The main candidate queue: an 8-ary min-heap with one entry per node that owns a live, not
// rejected edge, an edge being owned by its lower endpoint; the node's key is its best owned
// edge, (cost, other end). The least node's best edge is then the least edge in the total
// order (cost, u, v) with u < v (CandidateHeap's order), so the pops are those of a queue of
// edges; and as each node appears once, that order is the entries' integer order, cost bits
// << 32 | node id: no tie-break lookups. Compared with a queue of edges: a third as many
// entries; a new node owns none of its edges (its neighbours are all older), so it is not
// queued; a collapse removes the two nodes (the lower one is the least entry) and re-keys only
// the neighbours whose best owned edge changed. Indexed by node id, so entries are re-keyed
// and removed in place (a lazy heap would leave stale entries to be popped later, each pop a
// full-depth sift through a heap far larger than cache).
//
// Entries are 8 bytes, so the eight children of a node fill one cache line.
class NodeHeap {
 public:
  void init(size_t nodes) {
    assign_huge(rec_, nodes, Rec{kNone, 0});
    // The eight children of entry i are e_[8i+1..8i+8]: offsetting the array by 7 entries
    // from a 64-byte boundary puts them in one cache line, so each level of a sift costs
    // one miss instead of two.
    assign_huge(buf_, nodes + 16, 0);
    uintptr_t line = (reinterpret_cast<uintptr_t>(buf_.data()) + 63) & ~uintptr_t(63);
    e_ = reinterpret_cast<uint64_t*>(line) + 7;
    n_ = 0;
  }
  bool empty() const { return n_ == 0; }
  void release() {
    std::vector<uint64_t>().swap(buf_);
    std::vector<Rec>().swap(rec_);
    e_ = nullptr, n_ = 0;
  }
  // Cache hints for an update of `node` soon: its slot, then (once that has arrived) its entry.
  void prefetch_slot(uint32_t node) const { __builtin_prefetch(&rec_[node]); }
  void prefetch_entry(uint32_t node) const {
    uint32_t i = rec_[node].slot;
    if (i != kNone) __builtin_prefetch(&e_[i]);
  }

  // Initial filling: append() every node, then heapify() once (Floyd: linear time, and
  // sequential memory access instead of a random sift-up per node).
  void append(uint32_t node, uint32_t cost, uint32_t best) {
    rec_[node] = Rec{n_, best};
    e_[n_++] = uint64_t(cost) << 32 | node;
  }
  void heapify() {
    for (uint32_t i = n_ / 8 + 1; i-- > 0;)
      if (i < n_) sift_down(i, e_[i]);
  }

  // Queues `node` keyed by its best owned edge (cost bits, to `best`), or re-keys it.
  void set(uint32_t node, uint32_t cost, uint32_t best) {
    uint64_t x = uint64_t(cost) << 32 | node;
    Rec& r = rec_[node];
    r.best = best;
    uint32_t i = r.slot;
    if (i == kNone) {
      sift_up(n_++, x);
    } else if (e_[i] != x) {
      if (i > 0 && x < e_[(i - 1) / 8])
        sift_up(i, x);
      else
        sift_down(i, x);
    }
  }

  void remove(uint32_t node) {
    uint32_t i = rec_[node].slot;
    if (i == kNone) return;
    rec_[node].slot = kNone;
    uint64_t last = e_[--n_];
    if (i == n_) return;
    if (i == 0)
      sift_hole(last);
    else if (last < e_[(i - 1) / 8])
      sift_up(i, last);
    else
      sift_down(i, last);
  }

  // The least edge (u < v), which stays queued until a collapse or a rejection re-keys u.
  void peek(uint32_t* u, uint32_t* v) const {
    *u = uint32_t(e_[0]);
    *v = rec_[*u].best;
  }
  // The key of `node` (cost bits << 32 | node, ~0 when not queued) and its best edge's other
  // end (stale when not queued).
  uint64_t key(uint32_t node, uint32_t* best) const {
    const Rec& r = rec_[node];
    *best = r.best;
    return r.slot == kNone ? ~uint64_t(0) : e_[r.slot];
  }
  // The edge likely least once `node` has left the queue (the least child's if `node` is at
  // the root): a hint for prefetching, false when there is none.
  bool peek_next(uint32_t node, uint32_t* u, uint32_t* v) const {
    size_t i = 0;
    if (n_ == 0) return false;
    if (uint32_t(e_[0]) == node) {
      if (n_ < 2) return false;
      i = min_child(1, std::min<size_t>(9, n_));
    }
    *u = uint32_t(e_[i]);
    *v = rec_[*u].best;
    return true;
  }

 private:
  struct Rec {
    uint32_t slot;  // index in e_, kNone when not queued
    uint32_t best;  // the other end of the node's best owned edge
  };

  void sift_up(uint32_t i, uint64_t x) {
    while (i > 0) {
      uint32_t parent = (i - 1) / 8;
      if (!(x < e_[parent])) break;
      e_[i] = e_[parent];
      rec_[uint32_t(e_[i])].slot = i;
      i = parent;
    }
    e_[i] = x;
    rec_[uint32_t(x)].slot = i;
  }

  // The least of e_[c..end), without branches on the compares (their outcome is a coin flip
  // that a branch would mispredict half the time): a tournament over a full node.
  size_t min_child(size_t c, size_t end) const {
    const uint64_t* e = e_ + c;
    if (end == c + 8) {
      auto pick = [e](size_t i, size_t j) { return e[j] < e[i] ? j : i; };
      return c + pick(pick(pick(0, 1), pick(2, 3)), pick(pick(4, 5), pick(6, 7)));
    }
    size_t best = 0;
    for (size_t j = 1; j < end - c; ++j) best = e[j] < e[best] ? j : best;
    return c + best;
  }

  // sift_down(0, x) by Floyd's bottom-up method: the hole at the root goes down the path of
  // least children to the bottom without comparing each with x, then x rises from there. The
  // path's entries grow downwards, so x stops where sift_down would have put it (the same
  // arrangement); x, the last entry, nearly always belongs near the bottom, so the rise is a
  // step or two while the compare with x is saved on every level.
  void sift_hole(uint64_t x) {
    const size_t n = n_;
    uint32_t i = 0;
    for (;;) {
      size_t c = 8 * size_t(i) + 1;
      if (c >= n) break;
      size_t best = min_child(c, std::min(c + 8, n));
      e_[i] = e_[best];
      rec_[uint32_t(e_[i])].slot = i;
      i = uint32_t(best);
    }
    sift_up(i, x);
  }

  void sift_down(uint32_t i, uint64_t x) {
    const size_t n = n_;
    for (;;) {
      size_t c = 8 * size_t(i) + 1;
      if (c >= n) break;
      size_t best = min_child(c, std::min(c + 8, n));
      if (!(e_[best] < x)) break;
      e_[i] = e_[best];
      rec_[uint32_t(e_[i])].slot = i;
      i = uint32_t(best);
    }
    e_[i] = x;
    rec_[uint32_t(x)].slot = i;
  }

  std::vector<uint64_t> buf_;  // storage of e_
  uint64_t* e_ = nullptr;
  uint32_t n_ = 0;
  std::vector<Rec> rec_;  // per node id
};

// Where a node's variable-length list lies in its ListPool.
struct Span {
  uint32_t off = 0, cnt = 0;
};

// The fields of a live node that every evaluation and collapse reads for the node and for
// each of its neighbours, in one cache line: position, the spans of its face and neighbour
// lists, its wedge span, the scratch marks and the deferred flag. Kept apart, as parallel
// arrays, they cost a miss each per node touched, and a collapse touches a few dozen nodes
// (the loop is bound by exactly these misses).
struct alignas(64) NodeHot {
  double pos[3] = {0, 0, 0};     // centred coordinates
  Span list[2];                  // face list (faces_.which = 0), neighbour list (nbrs_.which = 1)
  uint32_t woff = 0, wcnt = 0;   // its wedges: wlist_[woff..+wcnt]
  uint32_t mark = 0, count = 0;  // scratch: stamp and counter (next_stamp)
  uint8_t deferred = 0;          // some neighbour entry carries kDeferred
  uint8_t dead = 0;              // collapsed into a parent (h_.parent set): the pop's check reads
                                 // this line, which is fetched anyway, not the parent array
};
static_assert(sizeof(NodeHot) == 64);

// Variable-length per-node lists in one array. A node's list is written once, when the
// node is created, and afterwards only shrinks, so lists lie in the array in node-id order
// and compaction is a single in-place forward sweep over the live nodes. Offsets and counts
// live in the nodes' NodeHot (list[which]).
template <class T>
struct ListPool {
  std::vector<T> data;
  NodeHot* nodes = nullptr;
  uint32_t which = 0;
  size_t used = 0;

  uint32_t& off(uint32_t n) { return nodes[n].list[which].off; }
  uint32_t& cnt(uint32_t n) { return nodes[n].list[which].cnt; }
  uint32_t cnt(uint32_t n) const { return nodes[n].list[which].cnt; }
  T* at(uint32_t n) { return data.data() + nodes[n].list[which].off; }
  const T* at(uint32_t n) const { return data.data() + nodes[n].list[which].off; }

  // Space for `size` entries of the new node `node`; nodes with parent set are dead.
  T* allocate(uint32_t node, uint32_t size, const std::vector<NodeId>& parent) {
    if (used + size > data.size()) {
      size_t w = 0;
      for (uint32_t n = 0; n < node; ++n) {
        if (parent[n].valid()) continue;
        Span& sp = nodes[n].list[which];
        if (sp.cnt) std::memmove(data.data() + w, data.data() + sp.off, sp.cnt * sizeof(T));
        sp.off = uint32_t(w);
        w += sp.cnt;
      }
      used = w;
      if (used + size > data.size() / 2) detail::grow_huge(data, used, std::max(data.size() * 2, used + size + 1024));
    }
    off(node) = uint32_t(used);
    cnt(node) = size;
    used += size;
    return data.data() + off(node);
  }
};

// A neighbour-list entry: the neighbour (| kDeferred when the edge was rejected) and the
// edge's queue key (key_bits of its cost), stored at both ends, side by side so that a node's
// best owned edge is found by walking its list alone (rekey: each entry read as one integer,
// cost bits << 32 | node, whose order among a node's owned edges is the queue's (cost, u, v)).
// During set-up, before the costs are known, `cost` holds the edge's index instead.
struct Nbr {
  uint32_t node;
  uint32_t cost;
};

// Writes a whole entry in one 8-byte store. rekey() reads entries as 8-byte words: after a
// 4-byte store into one, that load cannot take its value from the store buffer and waits
// for the store to reach the cache (a store-forwarding stall on every re-key).
inline void put(Nbr& e, uint32_t node, uint32_t cost) {
  const uint64_t x = uint64_t(cost) << 32 | node;
  std::memcpy(&e, &x, 8);
}

// A face's current corners: node and wedge of each, in one aligned half cache line (an
// evaluation reads both for every face around the edge).
struct alignas(32) FaceHot {
  uint32_t node[3] = {0, 0, 0};
  uint32_t wedge[3] = {0, 0, 0};
};

struct EdgeFace {
  uint32_t face;
  uint8_t ku, kv;  // corner index of u and of v in the face
};

// One attribute array taking part in the attribute quadric.
struct Channel {
  const std::vector<float>* src;  // the Mesh's array
  std::vector<float>* dst;        // the Hierarchy's array
  uint32_t width;                 // floats per wedge
  uint32_t first;                 // index of its first component among all components
  bool normalize, clamp01;
};

// BuildOptions::placement == kEndpoint: a half-edge collapse. The node keeps the endpoint
// with the smaller quadric error (u on a tie, as detail::place prefers endpoints), never a
// new point, so a compact .lodh stores a flag instead of its position.
double place_node(const Quadric& q, const double u[3], const double v[3], double out[3], const detail::Grid& grid,
                  Placement placement) {
  if (placement == Placement::kOptimal) return detail::place(q, u, v, out, grid);
  const double eu = q.eval(u), ev = q.eval(v);
  const double* best = ev < eu ? v : u;
  out[0] = best[0], out[1] = best[1], out[2] = best[2];
  return ev < eu ? ev : eu;
}

class Builder {
 public:
  Builder(const Mesh& mesh, const BuildOptions& options) : m_(mesh), opt_(options) {}
  Hierarchy run();

 private:
  // Setup.
  void setup();
  void setup_channels();
  void add_face_quadrics();
  void add_edge_constraints_and_neighbours();
  bool texture_seam(uint32_t a, uint32_t b) const;
  // The loop.
  void gather_edge_faces(uint32_t u, uint32_t v);
  uint32_t local_wedge(uint32_t node, uint32_t wedge) const;
  void group_wedges(uint32_t u, uint32_t v);
  uint32_t find(uint32_t i);
  double evaluate(uint32_t u, uint32_t v, double p[3], bool* seam_veto);
  double estimate(uint32_t u, uint32_t v);
  void estimate_many(uint32_t a, const uint32_t* b, size_t n, double* cost);
  bool legal(uint32_t u, uint32_t v, const double p[3], bool seam_veto, int level);
  bool on_boundary(uint32_t n);
  bool flips(uint32_t n, uint32_t other, const double p[3]);
  void collapse(uint32_t u, uint32_t v, const double p[3], double cost);
  void push(CandidateHeap& heap, uint32_t u, uint32_t v);
  void rekey(uint32_t n);
  void defer(uint32_t u, uint32_t v);
  void clear_mark(uint32_t n, uint32_t m);
  void retry_deferred(uint32_t n);
  uint32_t next_stamp();
  double* pos(uint32_t n) { return node_[n].pos; }
  Quadric fit_part(const double* block) const;
  Quadric reduce(const double* block) const;
  void finish();

  const Mesh& m_;
  const BuildOptions& opt_;
  Hierarchy h_;

  uint32_t V_ = 0, F_ = 0, nodes_ = 0;
  // Partition label per node (BuildOptions::partition), empty without partitions; merging_
  // is set once no collapse within a partition is left (see run).
  std::vector<uint32_t> label_;
  bool merging_ = false;
  double center_[3] = {0, 0, 0};
  double diag_ = 1;
  detail::Grid grid_;  // placement rounding step (see detail::place)

  std::vector<NodeHot> node_;                  // per node: its hot fields (position, list spans, marks)
  std::vector<Quadric> qg_, qc_;               // per node: geometric; geometric + wedge attribute terms
  Quadric* qcost_ = nullptr;                   // qc_, or qg_ itself when there are no attribute terms
  std::vector<FaceHot> face_;                  // per face: current corners
  std::vector<uint8_t> falive_;                // per face: has three distinct corners (set-up only)
  ListPool<uint32_t> faces_;                   // per node: live faces
  ListPool<Nbr> nbrs_;                         // per node: neighbours and edge ids
  std::vector<uint32_t> wlist_;                // per node: its wedges, wlist_[woff..+wcnt]

  // Attribute quadrics (Hoppe 1999), one block of K doubles per wedge: area(1), then
  // G_j (3 per component) and D_j (1 per component), unweighted so the values can be
  // recovered even when a weight is 0 — the "fit part", all that joining wedges needs —
  // then A(6) b(3) c(1), the accumulated fits weighted by ω_j².
  std::vector<Channel> channels_;
  uint32_t comps_ = 0, K_ = 0, fit_ = 0;  // block size; size of its fit part
  bool blocks_ = false;                   // any wedge data to keep: attribute channels or skinning
  std::vector<double> w2_;                // per component: ω_j²
  std::vector<double> wq_;                // K per wedge

  NodeHeap heap_;
  CandidateHeap forced_;
  uint64_t live_edges_ = 0;

  // Scratch, reused by every evaluation and collapse.
  std::vector<EdgeFace> ef_;
  std::vector<uint32_t> uf_, cu_, cv_, live_, newid_, tmp_faces_, tmp_corner_, tmp_nbrs_, tmp_ids_;
  std::vector<double> block_, tmp_cost_;
  uint32_t stamp_ = 0;
};

uint32_t Builder::next_stamp() {
  if (++stamp_ == 0) {
    for (NodeHot& n : node_) n.mark = 0;
    stamp_ = 1;
  }
  return stamp_;
}

void Builder::setup_channels() {
  struct Spec {
    uint32_t bit;
    const std::vector<float>* src;
    std::vector<float>* dst;
    uint32_t width;
    float weight;
    bool normalize, clamp01;
  };
  const Spec specs[] = {
      {kAttrNormal, &m_.normals, &h_.normals, 3, opt_.normal_weight, true, false},
      {kAttrUV0, &m_.uv0, &h_.uv0, 2, opt_.uv_weight, false, false},
      {kAttrUV1, &m_.uv1, &h_.uv1, 2, opt_.uv_weight, false, false},
      {kAttrColor, &m_.colors, &h_.colors, 4, opt_.color_weight, false, true},
  };
  for (const Spec& s : specs) {
    if (!(m_.attributes & s.bit)) continue;
    channels_.push_back({s.src, s.dst, s.width, comps_, s.normalize, s.clamp01});
    double w = double(s.weight) * diag_;
    for (uint32_t j = 0; j < s.width; ++j) w2_.push_back(w * w);
    comps_ += s.width;
  }
  blocks_ = comps_ > 0 || (m_.attributes & (kAttrJoints | kAttrWeights));
  fit_ = 1 + 4 * comps_;
  K_ = blocks_ ? fit_ + 10 : 0;
}

// (1/area) Σ_j ω_j² (G_j G_jᵀ, D_j G_j, D_j²): what eliminating the attribute values
// subtracts from a block's quadric (s_j = (G_j·x + D_j)/area at the minimum).
Quadric Builder::fit_part(const double* b) const {
  Quadric q;
  double area = b[0];
  if (!(area > 0)) return q;
  const double* G = b + 1;
  const double* D = b + 1 + 3 * comps_;
  for (uint32_t j = 0; j < comps_; ++j) {
    double s = w2_[j] / area;
    const double* g = G + 3 * j;
    q.a00 += s * g[0] * g[0], q.a01 += s * g[0] * g[1], q.a02 += s * g[0] * g[2];
    q.a11 += s * g[1] * g[1], q.a12 += s * g[1] * g[2], q.a22 += s * g[2] * g[2];
    q.b0 += s * D[j] * g[0], q.b1 += s * D[j] * g[1], q.b2 += s * D[j] * g[2];
    q.c += s * D[j] * D[j];
  }
  return q;
}

// A block's quadric in position alone, its attribute values eliminated.
Quadric Builder::reduce(const double* b) const {
  if (!(b[0] > 0)) return Quadric{};
  const double* a = b + fit_;
  Quadric q;
  q.a00 = a[0], q.a01 = a[1], q.a02 = a[2], q.a11 = a[3], q.a12 = a[4], q.a22 = a[5];
  q.b0 = a[6], q.b1 = a[7], q.b2 = a[8], q.c = a[9];
  q -= fit_part(b);
  return q;
}

void Builder::setup() {
  V_ = m_.vertex_count();
  F_ = m_.face_count();
  const uint32_t W = m_.wedge_count();
  if (V_ >= (1u << 30))
    throw Error(ErrorCode::kInvalidArgument, "mesh: too many vertices for a hierarchy (limit 2^30)");

  // Centre on a float so leaf coordinates convert to double and back exactly.
  float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (uint32_t v = 0; v < V_; ++v)
    for (int k = 0; k < 3; ++k) {
      float x = m_.positions[3 * v + k];
      if (v == 0 || x < lo[k]) lo[k] = x;
      if (v == 0 || x > hi[k]) hi[k] = x;
    }
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    center_[k] = double(float(0.5 * (double(lo[k]) + double(hi[k]))));
    d2 += (double(hi[k]) - lo[k]) * (double(hi[k]) - lo[k]);
  }
  diag_ = d2 > 0 ? std::sqrt(d2) : 1.0;
  grid_ = detail::Grid(std::ldexp(1.0, std::ilogb(diag_) - 36));

  const uint32_t max_nodes = V_ ? 2 * V_ - 1 : 0;
  assign_huge(node_, max_nodes, NodeHot{});
  faces_.nodes = nbrs_.nodes = node_.data();
  faces_.which = 0, nbrs_.which = 1;
  for (uint32_t v = 0; v < V_; ++v)
    for (int k = 0; k < 3; ++k) pos(v)[k] = double(m_.positions[3 * v + k]) - center_[k];
  assign_huge(qg_, max_nodes, Quadric{});

  h_.leaf_count = V_;
  h_.leaf_wedge_count = W;
  h_.face_count = F_;
  h_.attributes = m_.attributes;
  assign_huge(h_.children, 2 * size_t(max_nodes), NodeId());
  assign_huge(h_.parent, max_nodes, NodeId());
  assign_huge(h_.qslim_error, max_nodes, 0.0f);
  assign_huge(h_.faces_removed, max_nodes, 0u);
  assign_huge(h_.face_death, F_, NodeId());

  // Faces: current corners, and which are live (three distinct vertices).
  assign_huge(face_, F_, FaceHot{});
  assign_huge(falive_, F_, 0);
  for (uint32_t f = 0; f < F_; ++f) {
    for (int k = 0; k < 3; ++k) {
      face_[f].wedge[k] = m_.corners[3 * f + k].value;
      face_[f].node[k] = m_.wedge_vertex[face_[f].wedge[k]].value;
    }
    uint32_t a = face_[f].node[0], b = face_[f].node[1], c = face_[f].node[2];
    if (a != b && b != c && a != c) {
      falive_[f] = 1;
    } else {
      // Dead from the start: it dies "at" the repeated leaf, which is always applied.
      h_.face_death[f] = NodeId(a == b || a == c ? a : b);
    }
  }

  // Vertex -> faces (the leaves' face lists), in the pool. Counted and filled through a
  // compact array of 4 bytes per vertex (a cursor: count, then running offset) rather than
  // the 64-byte NodeHot records, so the scattered increments hit a few MB instead of tens:
  // the spans are copied into the nodes in one sequential pass at the end.
  std::vector<uint32_t> cursor(size_t(V_) + 1, 0);
  for (uint32_t f = 0; f < F_; ++f)
    if (falive_[f])
      for (int k = 0; k < 3; ++k) cursor[face_[f].node[k]]++;
  size_t total = 0;
  for (uint32_t v = 0; v < V_; ++v) {
    uint32_t c = cursor[v];
    faces_.off(v) = uint32_t(total), faces_.cnt(v) = c;
    cursor[v] = uint32_t(total);
    total += c;
  }
  assign_huge(faces_.data, 2 * total + 1024, 0);
  faces_.used = total;
  for (uint32_t f = 0; f < F_; ++f)
    if (falive_[f])
      for (int k = 0; k < 3; ++k) faces_.data[cursor[face_[f].node[k]]++] = f;
  std::vector<uint32_t> fill(V_, 0);

  // Vertex -> wedges.
  for (uint32_t w = 0; w < W; ++w) node_[m_.wedge_vertex[w].value].wcnt++;
  total = 0;
  for (uint32_t v = 0; v < V_; ++v) node_[v].woff = uint32_t(total), total += node_[v].wcnt;
  reserve_huge(wlist_, 3 * size_t(W) + 64);
  wlist_.assign(total, 0);
  std::fill(fill.begin(), fill.end(), 0u);
  for (uint32_t w = 0; w < W; ++w) {
    uint32_t v = m_.wedge_vertex[w].value;
    wlist_[node_[v].woff + fill[v]++] = w;
  }

  // Leaf wedges: copies of the Mesh's.
  reserve_huge(h_.wedge_node, 2 * size_t(W) + 64);
  reserve_huge(h_.wedge_parent, 2 * size_t(W) + 64);
  for (uint32_t w = 0; w < W; ++w) {
    h_.wedge_node.push_back(NodeId(m_.wedge_vertex[w].value));
    h_.wedge_parent.push_back(WedgeId());
  }
  auto copy = [&](uint32_t bit, const auto& src, auto& dst) {
    if (m_.attributes & bit) {
      reserve_huge(dst, 2 * src.size() + 64);
      dst.assign(src.begin(), src.end());
    }
  };
  copy(kAttrNormal, m_.normals, h_.normals);
  copy(kAttrUV0, m_.uv0, h_.uv0);
  copy(kAttrUV1, m_.uv1, h_.uv1);
  copy(kAttrColor, m_.colors, h_.colors);
  copy(kAttrJoints, m_.joints, h_.joints);
  copy(kAttrWeights, m_.weights, h_.weights);

  setup_channels();
  reserve_huge(wq_, size_t(K_) * (2 * size_t(W) + 64));
  wq_.assign(size_t(K_) * W, 0.0);
  block_.assign(K_, 0.0);

  add_face_quadrics();
  add_edge_constraints_and_neighbours();
  if (!opt_.vertex_quadrics.empty()) {  // seeded (rebuild_above_cut): continue an earlier build
    if (opt_.vertex_quadrics.size() != 10 * size_t(V_))
      throw Error(ErrorCode::kInvalidArgument, "build options: vertex_quadrics must hold 10 values per vertex");
    const double to_centered[3] = {-center_[0], -center_[1], -center_[2]};
    for (uint32_t v = 0; v < V_; ++v) {
      const double* d = &opt_.vertex_quadrics[10 * size_t(v)];
      Quadric q;
      q.a00 = d[0], q.a01 = d[1], q.a02 = d[2], q.a11 = d[3], q.a12 = d[4], q.a22 = d[5];
      q.b0 = d[6], q.b1 = d[7], q.b2 = d[8], q.c = d[9];
      qg_[v] = q.translated(to_centered);
    }
  }

  if (comps_ > 0) {
    assign_huge(qc_, max_nodes, Quadric{});
    for (uint32_t v = 0; v < V_; ++v) {
      qc_[v] = qg_[v];
      for (uint32_t i = 0; i < node_[v].wcnt; ++i) qc_[v] += reduce(&wq_[size_t(K_) * wlist_[node_[v].woff + i]]);
    }
    qcost_ = qc_.data();
  } else {
    qcost_ = qg_.data();
  }
  nodes_ = V_;
}

// Face planes into the vertices' quadrics (GH97 §5, area weighted) and the faces' linear
// attribute fits into the corner wedges' blocks (Hoppe 1999 §4).
void Builder::add_face_quadrics() {
  std::vector<double> fb(K_);
  // The corners' positions and quadrics are scattered over the vertex arrays: request those
  // of a face a few ahead (faces are read in order, so its corners are known early).
  constexpr uint32_t kAhead = 8;
  for (uint32_t f = 0; f < F_; ++f) {
    if (f + kAhead < F_)
      for (uint32_t x : face_[f + kAhead].node) {
        __builtin_prefetch(&node_[x]);
        __builtin_prefetch(&qg_[x], 1);
        __builtin_prefetch(reinterpret_cast<const char*>(&qg_[x]) + 72, 1);
      }
    if (!falive_[f]) continue;
    const uint32_t* c = face_[f].node;
    const double* p0 = pos(c[0]);
    const double* p1 = pos(c[1]);
    const double* p2 = pos(c[2]);
    double e1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
    double e2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
    double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(len > 0)) continue;  // zero area: no plane, no weight
    double area = 0.5 * len;
    n[0] /= len, n[1] /= len, n[2] /= len;
    double d = -(n[0] * p0[0] + n[1] * p0[1] + n[2] * p0[2]);
    Quadric q = Quadric::plane(n, d, area);
    for (int k = 0; k < 3; ++k) qg_[c[k]] += q;

    if (!blocks_) continue;
    if (comps_ == 0) {
      for (int k = 0; k < 3; ++k) wq_[size_t(K_) * face_[f].wedge[k]] += area;  // for skinning
      continue;
    }
    // s(x) = g·x + d interpolating the corner values, constant along n: g = a e1 + b e2.
    double g11 = e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2];
    double g12 = e1[0] * e2[0] + e1[1] * e2[1] + e1[2] * e2[2];
    double g22 = e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2];
    double det = g11 * g22 - g12 * g12;
    if (!(det > 0)) continue;
    std::fill(fb.begin(), fb.end(), 0.0);
    double* G = fb.data() + 1;
    double* D = fb.data() + 1 + 3 * comps_;
    double* A = fb.data() + fit_;
    fb[0] = area;
    const uint32_t* w = face_[f].wedge;
    for (const Channel& ch : channels_) {
      for (uint32_t j = 0; j < ch.width; ++j) {
        uint32_t comp = ch.first + j;
        double s0 = (*ch.src)[ch.width * w[0] + j];
        double s1 = (*ch.src)[ch.width * w[1] + j];
        double s2 = (*ch.src)[ch.width * w[2] + j];
        double r1 = s1 - s0, r2 = s2 - s0;
        double a = (g22 * r1 - g12 * r2) / det, b = (g11 * r2 - g12 * r1) / det;
        double g[3] = {a * e1[0] + b * e2[0], a * e1[1] + b * e2[1], a * e1[2] + b * e2[2]};
        double dd = s0 - (g[0] * p0[0] + g[1] * p0[1] + g[2] * p0[2]);
        double wa = area * w2_[comp];
        A[0] += wa * g[0] * g[0], A[1] += wa * g[0] * g[1], A[2] += wa * g[0] * g[2];
        A[3] += wa * g[1] * g[1], A[4] += wa * g[1] * g[2], A[5] += wa * g[2] * g[2];
        A[6] += wa * dd * g[0], A[7] += wa * dd * g[1], A[8] += wa * dd * g[2];
        A[9] += wa * dd * dd;
        G[3 * comp] = area * g[0], G[3 * comp + 1] = area * g[1], G[3 * comp + 2] = area * g[2];
        D[comp] = area * dd;
      }
    }
    for (int k = 0; k < 3; ++k) {
      double* dst = &wq_[size_t(K_) * w[k]];
      for (uint32_t i = 0; i < K_; ++i) dst[i] += fb[i];
    }
  }
}

// Do two wedges of one vertex differ in anything but their normal?
bool Builder::texture_seam(uint32_t a, uint32_t b) const {
  if (a == b) return false;
  auto differ = [&](uint32_t bit, const auto& v, size_t width) {
    if (!(m_.attributes & bit)) return false;
    for (size_t k = 0; k < width; ++k)
      if (v[width * a + k] != v[width * b + k]) return true;
    return false;
  };
  return differ(kAttrUV0, m_.uv0, 2) || differ(kAttrUV1, m_.uv1, 2) || differ(kAttrColor, m_.colors, 4) ||
         differ(kAttrJoints, m_.joints, 4) || differ(kAttrWeights, m_.weights, 4);
}

// Classifies the edges of the input (boundary, non-manifold, seam), adds their constraint
// planes, and lays out the leaves' neighbour lists.
void Builder::add_edge_constraints_and_neighbours() {
  struct E {
    uint32_t lo, hi, face;
    uint8_t klo, khi;
  };
  auto constraint = [&](const E& e, double weight) {
    if (!(weight > 0)) return;
    const uint32_t* c = face_[e.face].node;
    const double* p0 = pos(c[0]);
    const double* p1 = pos(c[1]);
    const double* p2 = pos(c[2]);
    double e1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
    double e2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
    double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    const double* a = pos(e.lo);
    const double* b = pos(e.hi);
    double t[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double m[3] = {t[1] * n[2] - t[2] * n[1], t[2] * n[0] - t[0] * n[2], t[0] * n[1] - t[1] * n[0]};
    double ml = std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
    if (!(ml > 0)) return;
    m[0] /= ml, m[1] /= ml, m[2] /= ml;
    double len2 = t[0] * t[0] + t[1] * t[1] + t[2] * t[2];
    double d = -(m[0] * a[0] + m[1] * a[1] + m[2] * a[2]);
    Quadric q = Quadric::plane(m, d, weight * len2);
    qg_[e.lo] += q;
    qg_[e.hi] += q;
  };

  // The half-edges in order of (lo, hi, face), the order the planes are summed in: those
  // with lower endpoint lo come from lo's face list (built in face order by setup), sorted
  // in a small buffer. This reads each vertex's faces where they already lie instead of
  // scattering every half-edge into one large array and sorting that.
  std::vector<uint32_t> pairs;  // unique (lo, hi), flattened
  reserve_huge(pairs, 3 * size_t(F_) + 16);
  std::vector<E> edges;
  edges.reserve(64);
  // Seams need a second material or a mapped attribute: without either, skip their test.
  const bool seams = m_.materials.size() > 1 ||
                     (m_.attributes & (kAttrUV0 | kAttrUV1 | kAttrColor | kAttrJoints | kAttrWeights));
  // Neighbour counts, then cursors, in a compact array (as for the face lists in setup).
  std::vector<uint32_t> cursor(size_t(V_) + 1, 0);
  constexpr uint32_t kAhead = 8;  // the faces of a vertex this far ahead are requested early
  for (uint32_t lo = 0; lo < V_; ++lo) {
    if (lo + kAhead < V_) {
      const uint32_t* al = faces_.at(lo + kAhead);
      for (uint32_t i = 0, n = faces_.cnt(lo + kAhead); i < n; ++i) __builtin_prefetch(&face_[al[i]]);
    }
    edges.clear();
    const uint32_t* fl = faces_.at(lo);
    for (uint32_t i = 0, nf = faces_.cnt(lo); i < nf; ++i) {
      uint32_t f = fl[i];
      const uint32_t* c = face_[f].node;
      uint8_t k = c[0] == lo ? 0 : c[1] == lo ? 1 : 2;
      for (int step = 1; step <= 2; ++step) {
        uint8_t k2 = uint8_t((k + step) % 3);
        if (c[k2] > lo) edges.push_back(E{lo, c[k2], f, k, k2});
      }
    }
    // Insertion sort: the buffer holds a vertex's edges, about twice its valence.
    for (size_t i = 1; i < edges.size(); ++i) {
      E x = edges[i];
      size_t j = i;
      for (; j > 0 && (edges[j - 1].hi != x.hi ? edges[j - 1].hi > x.hi : edges[j - 1].face > x.face); --j)
        edges[j] = edges[j - 1];
      edges[j] = x;
    }
    for (size_t i = 0; i < edges.size();) {
      size_t j = i;
      while (j < edges.size() && edges[j].hi == edges[i].hi) ++j;
      size_t n = j - i;
      double weight = 0;
      if (n != 2) {
        weight = opt_.boundary_weight;  // boundary or non-manifold
      } else {
        const E& x = edges[i];
        const E& y = edges[i + 1];
        // Manifold edges are traversed in opposite directions by their two faces.
        bool x_fwd = (x.klo + 1) % 3 == x.khi, y_fwd = (y.klo + 1) % 3 == y.khi;
        if (x_fwd == y_fwd) {
          weight = opt_.boundary_weight;  // inconsistent orientation: a fold, held like a border
        } else if (seams && (m_.face_material[x.face] != m_.face_material[y.face] ||
                   texture_seam(face_[x.face].wedge[x.klo], face_[y.face].wedge[y.klo]) ||
                   texture_seam(face_[x.face].wedge[x.khi], face_[y.face].wedge[y.khi]))) {
          // Only discontinuities of what is mapped across the surface (UVs, colours,
          // materials) get planes: a crease that differs only in normals is held by the face
          // planes on both sides already, and planes there would stiffen every edge of a
          // flat-shaded mesh.
          weight = opt_.seam_weight;
        }
      }
      if (weight > 0)
        for (size_t k = i; k < j; ++k) constraint(edges[k], weight);
      pairs.push_back(edges[i].lo);
      pairs.push_back(edges[i].hi);
      cursor[edges[i].lo]++;
      cursor[edges[i].hi]++;
      i = j;
    }
  }
  live_edges_ = pairs.size() / 2;
  size_t total = 0;
  for (uint32_t v = 0; v < V_; ++v) {
    uint32_t c = cursor[v];
    nbrs_.off(v) = uint32_t(total), nbrs_.cnt(v) = c;
    cursor[v] = uint32_t(total);
    total += c;
  }
  assign_huge(nbrs_.data, 2 * total + 1024, Nbr{0, 0});
  nbrs_.used = total;
  for (size_t i = 0; i < pairs.size(); i += 2) {
    uint32_t a = pairs[i], b = pairs[i + 1], id = uint32_t(i / 2);
    nbrs_.data[cursor[a]++] = Nbr{b, id};
    nbrs_.data[cursor[b]++] = Nbr{a, id};
  }
}

// The faces containing both u and v (scan the shorter face list).
void Builder::gather_edge_faces(uint32_t u, uint32_t v) {
  ef_.clear();
  bool swap = faces_.cnt(v) < faces_.cnt(u);
  uint32_t a = swap ? v : u, b = swap ? u : v;
  const uint32_t* fl = faces_.at(a);
  for (uint32_t i = 0, n = faces_.cnt(a); i < n; ++i) {
    uint32_t f = fl[i];
    const uint32_t* c = face_[f].node;
    int ka = c[0] == a ? 0 : c[1] == a ? 1 : 2;
    int kb = c[0] == b ? 0 : c[1] == b ? 1 : c[2] == b ? 2 : -1;
    if (kb < 0) continue;
    EdgeFace e{f, uint8_t(swap ? kb : ka), uint8_t(swap ? ka : kb)};
    ef_.push_back(e);
  }
}

uint32_t Builder::local_wedge(uint32_t node, uint32_t wedge) const {
  if (node_[node].wcnt == 1) return 0;  // the common case, without touching wlist_
  const uint32_t* wl = &wlist_[node_[node].woff];
  for (uint32_t i = 0, n = node_[node].wcnt; i < n; ++i)
    if (wl[i] == wedge) return i;
  return 0;  // unreachable: a face's corner wedge is always one of its node's wedges
}

uint32_t Builder::find(uint32_t i) {
  while (uf_[i] != i) i = uf_[i] = uf_[uf_[i]];
  return i;
}

// Union-find over the wedges of u (local 0..nu) and v (nu..nu+nv): wedges meeting in a
// face of the edge join. Fills uf_, cu_/cv_ (per root: members from u / from v).
void Builder::group_wedges(uint32_t u, uint32_t v) {
  uint32_t nu = node_[u].wcnt, n = nu + node_[v].wcnt;
  if (n == 2) {  // one wedge each (most nodes): they join exactly when the edge has a face
    const uint32_t root = ef_.empty() ? 1 : 0;
    uf_.resize(2), cu_.resize(2), cv_.resize(2);
    uf_[0] = 0, uf_[1] = root;
    cu_[0] = 1, cu_[1] = 0;
    cv_[0] = 0, cv_[1] = 0;
    cv_[root] = 1;
    return;
  }
  uf_.resize(n);
  std::iota(uf_.begin(), uf_.end(), 0u);
  for (const EdgeFace& e : ef_) {
    uint32_t a = find(local_wedge(u, face_[e.face].wedge[e.ku]));
    uint32_t b = find(nu + local_wedge(v, face_[e.face].wedge[e.kv]));
    if (a != b) uf_[std::max(a, b)] = std::min(a, b);  // root = lowest member: deterministic
  }
  cu_.assign(n, 0);
  cv_.assign(n, 0);
  for (uint32_t i = 0; i < n; ++i) (i < nu ? cu_ : cv_)[find(i)]++;
}

// Cost and position of collapsing (u, v); *seam_veto when two wedges of one node would join.
double Builder::evaluate(uint32_t u, uint32_t v, double p[3], bool* seam_veto) {
  gather_edge_faces(u, v);
  group_wedges(u, v);
  uint32_t n = node_[u].wcnt + node_[v].wcnt;
  bool veto = false;
  Quadric q = qcost_[u] + qcost_[v];
  for (uint32_t r = 0; r < n; ++r) {
    if (uf_[r] != r) continue;
    if (cu_[r] > 1 || cv_[r] > 1) veto = true;
    if (comps_ == 0 || cu_[r] + cv_[r] < 2) continue;
    // A joined group: its attribute quadric is that of the summed block, not the sum of
    // the members' reduced quadrics (the members now share one attribute value). The
    // difference, reduce(Σ) − Σ reduce(member) = Σ fit_part(member) − fit_part(Σ), needs
    // only the fit parts.
    std::fill(block_.begin(), block_.begin() + fit_, 0.0);
    for (uint32_t i = r; i < n; ++i) {
      if (find(i) != r) continue;
      uint32_t w = i < node_[u].wcnt ? wlist_[node_[u].woff + i] : wlist_[node_[v].woff + i - node_[u].wcnt];
      const double* b = &wq_[size_t(K_) * w];
      for (uint32_t k = 0; k < fit_; ++k) block_[k] += b[k];
      q += fit_part(b);
    }
    q -= fit_part(block_.data());
  }
  *seam_veto = veto;
  return place_node(q, pos(u), pos(v), p, grid_, opt_.placement);
}

// The cost alone, for queueing. Most nodes have one wedge: then no group can hold two
// wedges of one node, and without attributes there is nothing to correct, so the edge's
// faces need not even be looked at. Otherwise the full evaluation.
double Builder::estimate(uint32_t u, uint32_t v) {
  double p[3];
  if (node_[u].wcnt == 1 && node_[v].wcnt == 1) {
    Quadric q = qcost_[u] + qcost_[v];
    if (comps_ > 0) {
      gather_edge_faces(u, v);
      if (!ef_.empty()) {  // the two wedges join
        const double* a = &wq_[size_t(K_) * wlist_[node_[u].woff]];
        const double* b = &wq_[size_t(K_) * wlist_[node_[v].woff]];
        for (uint32_t k = 0; k < fit_; ++k) block_[k] = a[k] + b[k];
        q += fit_part(a);
        q += fit_part(b);
        q -= fit_part(block_.data());
      }
    }
    return place_node(q, pos(u), pos(v), p, grid_, opt_.placement);
  }
  bool veto;
  return evaluate(u, v, p, &veto);
}

// cost[i] = estimate(a, b[i]) for i < n. The edges that take estimate()'s shortest path (one
// wedge at each end, no attribute channels, optimal placement) are placed two at a time, one
// per SSE2 lane (detail::place2: the same bits as one at a time).
void Builder::estimate_many(uint32_t a, const uint32_t* b, size_t n, double* cost) {
  const bool pairs = comps_ == 0 && opt_.placement == Placement::kOptimal && node_[a].wcnt == 1;
  size_t held = n;  // an edge of the short path waiting for a partner
  for (size_t i = 0; i < n; ++i) {
    if (!pairs || node_[b[i]].wcnt != 1) {
      cost[i] = estimate(a, b[i]);
      continue;
    }
    if (held == n) {
      held = i;
      continue;
    }
    double p0[3], p1[3];
    detail::place2(qcost_[a] + qcost_[b[held]], pos(a), pos(b[held]), qcost_[a] + qcost_[b[i]], pos(a), pos(b[i]), p0,
                   p1, &cost[held], &cost[i], grid_);
    held = n;
  }
  if (held != n) cost[held] = estimate(a, b[held]);
}

// An edge of a live face with a face count other than 2 makes the node a boundary node.
// The nf faces name each neighbour x in them count(x) times, 2 nf in all; so every count is
// 2 exactly when none exceeds 2 and there are nf distinct neighbours. That needs one pass,
// without branches on the counts (first or second sighting is a coin flip).
bool Builder::on_boundary(uint32_t n) {
  uint32_t s = next_stamp();
  const uint32_t* fl = faces_.at(n);
  uint32_t nf = faces_.cnt(n), distinct = 0;
  bool over = false;
  for (uint32_t i = 0; i < nf; ++i) {
    const uint32_t* c = face_[fl[i]].node;
    uint32_t k = c[0] == n ? 0 : c[1] == n ? 1 : 2;
    for (uint32_t x : {c[k == 2 ? 0 : k + 1], c[k == 0 ? 2 : k - 1]}) {
      NodeHot& h = node_[x];
      bool fresh = h.mark != s;
      h.count = fresh ? 1 : h.count + 1;
      h.mark = s;
      distinct += fresh;
      over |= h.count > 2;
    }
  }
  return over || distinct != nf;
}

// Would moving node n (collapsing with `other`) to p turn a surviving face too far? A face
// flips when its normal after the move is degenerate or within flip_min_dot of reversing.
// With SSE2 the faces are tested two at a time, one per lane, each lane with the scalar
// test's operations: the answer (some face flips) is the same, only found with fewer
// instructions; the odd face left over takes the scalar test.
bool Builder::flips(uint32_t n, uint32_t other, const double p[3]) {
  const uint32_t* fl = faces_.at(n);
  const double min_dot = opt_.flip_min_dot;
  const double* o = pos(n);
  auto flips_one = [&](const double* a, const double* b) {
    double ea[3] = {a[0] - o[0], a[1] - o[1], a[2] - o[2]};
    double eb[3] = {b[0] - o[0], b[1] - o[1], b[2] - o[2]};
    double n0[3] = {ea[1] * eb[2] - ea[2] * eb[1], ea[2] * eb[0] - ea[0] * eb[2], ea[0] * eb[1] - ea[1] * eb[0]};
    double fa[3] = {a[0] - p[0], a[1] - p[1], a[2] - p[2]};
    double fb[3] = {b[0] - p[0], b[1] - p[1], b[2] - p[2]};
    double n1[3] = {fa[1] * fb[2] - fa[2] * fb[1], fa[2] * fb[0] - fa[0] * fb[2], fa[0] * fb[1] - fa[1] * fb[0]};
    double l0 = n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2];
    if (!(l0 > 0)) return false;  // already degenerate: it has no orientation to lose
    double l1 = n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2];
    double dot = n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2];
    return !(l1 > 0) || dot <= min_dot * std::sqrt(l0 * l1);
  };
#if defined(__SSE2__)
  const double* held_a = nullptr;
  const double* held_b = nullptr;
  for (uint32_t i = 0, nf = faces_.cnt(n); i < nf; ++i) {
    const uint32_t* c = face_[fl[i]].node;
    if (c[0] == other || c[1] == other || c[2] == other) continue;  // dies
    int k = c[0] == n ? 0 : c[1] == n ? 1 : 2;
    const double* a = pos(c[(k + 1) % 3]);
    const double* b = pos(c[(k + 2) % 3]);
    if (!held_a) {
      held_a = a, held_b = b;
      continue;
    }
    auto mul = [](__m128d x, __m128d y) { return _mm_mul_pd(x, y); };
    auto sub = [](__m128d x, __m128d y) { return _mm_sub_pd(x, y); };
    auto add = [](__m128d x, __m128d y) { return _mm_add_pd(x, y); };
    const __m128d ax = _mm_set_pd(a[0], held_a[0]), ay = _mm_set_pd(a[1], held_a[1]), az = _mm_set_pd(a[2], held_a[2]);
    const __m128d bx = _mm_set_pd(b[0], held_b[0]), by = _mm_set_pd(b[1], held_b[1]), bz = _mm_set_pd(b[2], held_b[2]);
    held_a = nullptr;
    const __m128d ox = _mm_set1_pd(o[0]), oy = _mm_set1_pd(o[1]), oz = _mm_set1_pd(o[2]);
    const __m128d px = _mm_set1_pd(p[0]), py = _mm_set1_pd(p[1]), pz = _mm_set1_pd(p[2]);
    const __m128d eax = sub(ax, ox), eay = sub(ay, oy), eaz = sub(az, oz);
    const __m128d ebx = sub(bx, ox), eby = sub(by, oy), ebz = sub(bz, oz);
    const __m128d n0x = sub(mul(eay, ebz), mul(eaz, eby)), n0y = sub(mul(eaz, ebx), mul(eax, ebz)),
                  n0z = sub(mul(eax, eby), mul(eay, ebx));
    const __m128d fax = sub(ax, px), fay = sub(ay, py), faz = sub(az, pz);
    const __m128d fbx = sub(bx, px), fby = sub(by, py), fbz = sub(bz, pz);
    const __m128d n1x = sub(mul(fay, fbz), mul(faz, fby)), n1y = sub(mul(faz, fbx), mul(fax, fbz)),
                  n1z = sub(mul(fax, fby), mul(fay, fbx));
    const __m128d l0 = add(add(mul(n0x, n0x), mul(n0y, n0y)), mul(n0z, n0z));
    const __m128d l1 = add(add(mul(n1x, n1x), mul(n1y, n1y)), mul(n1z, n1z));
    const __m128d dot = add(add(mul(n0x, n1x), mul(n0y, n1y)), mul(n0z, n1z));
    const __m128d zero = _mm_setzero_pd();
    const __m128d limit = mul(_mm_set1_pd(min_dot), _mm_sqrt_pd(mul(l0, l1)));
    const __m128d bad = _mm_or_pd(_mm_cmpngt_pd(l1, zero), _mm_cmple_pd(dot, limit));
    if (_mm_movemask_pd(_mm_and_pd(_mm_cmpgt_pd(l0, zero), bad))) return true;
  }
  return held_a && flips_one(held_a, held_b);
#else
  for (uint32_t i = 0, nf = faces_.cnt(n); i < nf; ++i) {
    const uint32_t* c = face_[fl[i]].node;
    if (c[0] == other || c[1] == other || c[2] == other) continue;  // dies
    int k = c[0] == n ? 0 : c[1] == n ? 1 : 2;
    if (flips_one(pos(c[(k + 1) % 3]), pos(c[(k + 2) % 3]))) return true;
  }
  return false;
#endif
}

// Collapse legality, by level (what each level still checks):
//
//   rule                                   | kStrict | kNoFlip | kNoLink | kAnything
//   two wedges of one node join (seam)     |  veto   |  veto   |  veto   |    -
//   link condition (common neighbours are  |  veto   |  veto   |    -    |    -
//     exactly the edge's opposite corners) |         |         |         |
//   boundary pinch (both ends on boundary, |  veto   |  veto   |    -    |    -
//     edge interior or dangling)           |         |         |         |
//   face flip / degenerate face            |  veto   |    -    |    -    |    -
//   valence above max_valence              |  veto   |    -    |    -    |    -
//
// Edges along a boundary, along a seam (each side's wedges pair up) and interior edges are
// all legal; their constraint planes, not rules, keep features in place.
bool Builder::legal(uint32_t u, uint32_t v, const double p[3], bool seam_veto, int level) {
  if (!merging_ && !label_.empty() && label_[u] != label_[v]) return false;  // partitions first
  if (level >= kAnything) return true;
  if (seam_veto) return false;
  if (level >= kNoLink) return true;
  // ef_ holds the edge's faces (from evaluate).
  uint32_t s = next_stamp();
  const Nbr* nu = nbrs_.at(u);
  const Nbr* nv = nbrs_.at(v);
  for (uint32_t i = 0; i < nbrs_.cnt(u); ++i) node_[nu[i].node & kIdMask].mark = s;
  uint32_t common = 0;
  for (uint32_t i = 0; i < nbrs_.cnt(v); ++i) common += node_[nv[i].node & kIdMask].mark == s;
  uint32_t s2 = next_stamp(), opposite = 0;
  for (const EdgeFace& e : ef_) {
    uint32_t x = face_[e.face].node[3 - e.ku - e.kv];
    if (node_[x].mark != s2) node_[x].mark = s2, ++opposite;
  }
  if (common != opposite) return false;
  if (ef_.size() != 1 && ef_.size() < 3 && on_boundary(u) && on_boundary(v)) return false;
  if (level >= kNoFlip) return true;
  if (opt_.max_valence && nbrs_.cnt(u) + nbrs_.cnt(v) - 2 - common > opt_.max_valence) return false;
  if (opt_.prevent_flips && (flips(u, v, p) || flips(v, u, p))) return false;
  return true;
}

void Builder::push(CandidateHeap& heap, uint32_t u, uint32_t v) {
  heap.push(estimate(u, v), std::min(u, v), std::max(u, v));
}

// n's best owned, not rejected edge (the least entry of its list naming a higher node
// without kDeferred) becomes its key in the queue; without one it leaves the queue.
void Builder::rekey(uint32_t n) {
  const Nbr* l = nbrs_.at(n);
  uint64_t k = ~uint64_t(0);
  for (uint32_t i = 0, cnt = nbrs_.cnt(n); i < cnt; ++i) {
    uint64_t e = uint64_t(l[i].cost) << 32 | l[i].node;
    // Owned and not rejected: n < node < kDeferred, one unsigned compare.
    e |= uint64_t(0) - uint64_t(l[i].node - n - 1 >= kDeferred - n - 1);
    k = e < k ? e : k;
  }
  if (k == ~uint64_t(0))
    heap_.remove(n);
  else
    heap_.set(n, uint32_t(k >> 32), uint32_t(k));
}

void Builder::defer(uint32_t u, uint32_t v) {
  for (int side = 0; side < 2; ++side) {
    uint32_t n = side ? v : u, m = side ? u : v;
    Nbr* l = nbrs_.at(n);
    for (uint32_t i = 0; i < nbrs_.cnt(n); ++i)
      if ((l[i].node & kIdMask) == m) put(l[i], l[i].node | kDeferred, l[i].cost);
    node_[n].deferred = 1;
    rekey(n);
  }
}

void Builder::clear_mark(uint32_t n, uint32_t m) {
  Nbr* l = nbrs_.at(n);
  for (uint32_t i = 0; i < nbrs_.cnt(n); ++i)
    if ((l[i].node & kIdMask) == m) put(l[i], m, l[i].cost);
}

// n's neighbourhood changed: its rejected edges may be legal now. Their costs are still
// those in the lists (an edge's cost depends only on its endpoints); the far ends' keys are
// refreshed here, n's own by the caller.
void Builder::retry_deferred(uint32_t n) {
  node_[n].deferred = 0;
  Nbr* l = nbrs_.at(n);
  for (uint32_t i = 0; i < nbrs_.cnt(n); ++i) {
    if (!(l[i].node & kDeferred)) continue;
    uint32_t m = l[i].node & kIdMask;
    put(l[i], m, l[i].cost);
    clear_mark(m, n);
    rekey(m);
  }
}

// Performs the collapse (u, v) -> p at pp; requires that evaluate(u, v) ran last.
void Builder::collapse(uint32_t u, uint32_t v, const double pp[3], double cost) {
  const uint32_t p = nodes_++;
  NodeId P(p);
  h_.parent[u] = P;
  h_.parent[v] = P;
  node_[u].dead = node_[v].dead = 1;
  h_.children[2 * p] = NodeId(u);
  h_.children[2 * p + 1] = NodeId(v);
  h_.qslim_error[p] = float(cost);
  pos(p)[0] = pp[0], pos(p)[1] = pp[1], pos(p)[2] = pp[2];
  qg_[p] = qg_[u] + qg_[v];
  if (!label_.empty()) label_[p] = label_[u];

  // ef_, uf_ still hold the edge's faces and wedge groups from the evaluation that chose
  // this collapse (legal() leaves them alone).
  const uint32_t nu = node_[u].wcnt, nw = nu + node_[v].wcnt;
  auto wedge_at = [&](uint32_t i) { return i < nu ? wlist_[node_[u].woff + i] : wlist_[node_[v].woff + i - nu]; };

  // Neighbours: N(u) ∪ N(v) minus u, v; each of them now sees p instead of u and v.
  uint32_t s = next_stamp();
  node_[u].mark = node_[v].mark = s;
  // Written unconditionally and kept by advancing the count (no branch on the mark).
  tmp_nbrs_.resize(nbrs_.cnt(u) + nbrs_.cnt(v));
  uint32_t nn = 0;
  for (int side = 0; side < 2; ++side) {
    uint32_t n = side ? v : u;
    const Nbr* l = nbrs_.at(n);
    for (uint32_t i = 0, cnt = nbrs_.cnt(n); i < cnt; ++i) {
      uint32_t x = l[i].node & kIdMask;
      uint32_t fresh = node_[x].mark != s;
      node_[x].mark = s;
      tmp_nbrs_[nn] = x;
      nn += fresh;
    }
  }
  tmp_nbrs_.resize(nn);
  live_edges_ -= nbrs_.cnt(u) + nbrs_.cnt(v) - 1;
  live_edges_ += tmp_nbrs_.size();
  // The rest of the collapse touches, per neighbour, its lists, position, quadric and flags
  // and, per edge of u and v, its heap entry: all at addresses far apart, mostly known now.
  // Requesting them here, and the lists once their offsets have arrived, overlaps the cache
  // misses with the work on faces and wedges instead of taking them one after another.
  // The neighbours' hot fields are in cache already (the union above read their marks), so
  // their lists, which the merge below walks, can be requested at once, first and last entry.
  for (uint32_t x : tmp_nbrs_) {
    __builtin_prefetch(&qcost_[x]);
    __builtin_prefetch(reinterpret_cast<const char*>(&qcost_[x]) + 72);
    const Nbr* l = nbrs_.at(x);
    __builtin_prefetch(l);
    __builtin_prefetch(l + nbrs_.cnt(x) - 1);
    heap_.prefetch_slot(x);
  }
  heap_.prefetch_slot(u);
  heap_.prefetch_slot(v);
  // Likewise for the edge most likely to be popped next, whose evaluation starts with
  // these same arrays.
  uint32_t next_u = kNone, next_v = kNone;
  if (heap_.peek_next(u, &next_u, &next_v)) {
    for (uint32_t x : {next_u, next_v}) {
      __builtin_prefetch(&node_[x]);
      __builtin_prefetch(&qcost_[x]);
      __builtin_prefetch(reinterpret_cast<const char*>(&qcost_[x]) + 72);
    }
  }
  // The edge's faces die here; their third corners lose them.
  for (const EdgeFace& e : ef_) {
    h_.face_death[e.face] = P;
    h_.faces_removed[p]++;
    uint32_t x = face_[e.face].node[3 - e.ku - e.kv];
    uint32_t* l = faces_.at(x);
    for (uint32_t i = 0; i < faces_.cnt(x); ++i)
      if (l[i] == e.face) {
        l[i] = l[--faces_.cnt(x)];
        break;
      }
  }

  // Survivors (the faces of u or v without the other), and which wedge groups they keep
  // alive. The dead faces are told apart by their corners rather than by a per-face flag:
  // the corners are in cache already, a flag array would cost a miss per face.
  live_.assign(nw, 0);
  tmp_faces_.resize(faces_.cnt(u) + faces_.cnt(v));
  tmp_corner_.resize(tmp_faces_.size());
  uint32_t ns = 0;
  for (int side = 0; side < 2; ++side) {
    uint32_t n = side ? v : u, other = side ? u : v;
    const uint32_t* fl = faces_.at(n);
    for (uint32_t i = 0, cnt = faces_.cnt(n); i < cnt; ++i) {
      uint32_t f = fl[i];
      const uint32_t* c = face_[f].node;
      uint32_t keep = (c[0] != other) & (c[1] != other) & (c[2] != other);
      uint32_t k = c[0] == n ? 0 : c[1] == n ? 1 : 2;
      uint32_t li = local_wedge(n, face_[f].wedge[k]) + (side ? nu : 0);
      live_[find(li)] |= uint8_t(keep);
      tmp_faces_[ns] = f;
      tmp_corner_[ns] = k | li << 2;  // corner at n and its local wedge, for the rewrite below
      ns += keep;
    }
  }
  tmp_faces_.resize(ns);
  tmp_corner_.resize(ns);

  // Stage two of the prefetch: the next edge's lists, whose offsets have arrived by now.
  if (next_u != kNone)
    for (uint32_t x : {next_u, next_v}) {
      __builtin_prefetch(faces_.at(x));
      __builtin_prefetch(nbrs_.at(x));
    }

  // p's wedges: one per live group, in order of the group's lowest member.
  newid_.assign(nw, kNone);
  node_[p].woff = uint32_t(wlist_.size());
  node_[p].wcnt = 0;
  Quadric qc = qg_[p];
  for (uint32_t r = 0; r < nw; ++r) {
    if (uf_[r] != r || !live_[r]) continue;
    uint32_t w = uint32_t(h_.wedge_node.size());
    newid_[r] = w;
    h_.wedge_node.push_back(P);
    h_.wedge_parent.push_back(WedgeId());
    wlist_.push_back(w);
    node_[p].wcnt++;
    if (!blocks_) continue;
    std::fill(block_.begin(), block_.end(), 0.0);
    uint32_t heaviest = kNone;
    double heaviest_area = -1;
    for (uint32_t i = r; i < nw; ++i) {
      if (find(i) != r) continue;
      uint32_t c = wedge_at(i);
      const double* b = &wq_[size_t(K_) * c];
      for (uint32_t k = 0; k < K_; ++k) block_[k] += b[k];
      if (b[0] > heaviest_area) heaviest_area = b[0], heaviest = c;
    }
    wq_.insert(wq_.end(), block_.begin(), block_.end());
    if (comps_ > 0) qc += reduce(block_.data());
    // Attribute values at p: s_j = (G_j·p + D_j) / area, from the group's own fits.
    double area = block_[0];
    const double* G = block_.data() + 1;
    const double* D = block_.data() + 1 + 3 * comps_;
    for (const Channel& ch : channels_) {
      float val[4];
      for (uint32_t j = 0; j < ch.width; ++j) {
        uint32_t comp = ch.first + j;
        val[j] = area > 0
                     ? float((G[3 * comp] * pp[0] + G[3 * comp + 1] * pp[1] + G[3 * comp + 2] * pp[2] + D[comp]) / area)
                     : (*ch.dst)[ch.width * heaviest + j];
        if (!std::isfinite(val[j])) val[j] = (*ch.dst)[ch.width * heaviest + j];
        if (ch.clamp01) val[j] = std::clamp(val[j], 0.0f, 1.0f);
      }
      if (ch.normalize) {
        double l = std::sqrt(double(val[0]) * val[0] + double(val[1]) * val[1] + double(val[2]) * val[2]);
        if (l > 1e-12) {
          for (int j = 0; j < 3; ++j) val[j] = float(val[j] / l);
        } else {
          for (int j = 0; j < 3; ++j) val[j] = (*ch.dst)[3 * heaviest + j];
        }
      }
      for (uint32_t j = 0; j < ch.width; ++j) ch.dst->push_back(val[j]);
    }
    // Skinning is not interpolable: take the heaviest member's joints and weights together.
    if (m_.attributes & kAttrJoints) {
      uint16_t j4[4];
      std::copy_n(&h_.joints[4 * size_t(heaviest)], 4, j4);
      h_.joints.insert(h_.joints.end(), j4, j4 + 4);
    }
    if (m_.attributes & kAttrWeights) {
      float w4[4];
      std::copy_n(&h_.weights[4 * size_t(heaviest)], 4, w4);
      h_.weights.insert(h_.weights.end(), w4, w4 + 4);
    }
  }
  if (comps_ > 0) qc_[p] = qc;
  for (uint32_t i = 0; i < nw; ++i) {
    uint32_t id = newid_[find(i)];
    h_.wedge_parent[wedge_at(i)] = id == kNone ? WedgeId() : WedgeId(id);
  }

  // Survivors now have a corner at p, with the wedge its group became (a survivor keeps
  // its group alive, so newid_ is set).
  for (size_t i = 0; i < tmp_faces_.size(); ++i) {
    uint32_t f = tmp_faces_[i], k = tmp_corner_[i] & 3;
    face_[f].node[k] = p;
    face_[f].wedge[k] = newid_[find(tmp_corner_[i] >> 2)];
  }

  for (uint32_t x : tmp_nbrs_) heap_.prefetch_entry(x);
  heap_.remove(u);
  heap_.remove(v);
  // (x, u) and (x, v) become the one edge (x, p), in the first one's place; tmp_ids_ keeps
  // that place for the new cost.
  tmp_ids_.clear();
  for (uint32_t x : tmp_nbrs_) {
    Nbr* l = nbrs_.at(x);
    uint32_t kept = kNone, n = nbrs_.cnt(x);  // a local count: the stores below could alias it
    // x names u and v at most once each (edges are unique): find both by selects, not
    // branches. The entry first in the list keeps its id (becomes (x, p)), the other one
    // goes; the loop below handles any list that names them more often.
    uint32_t iu = n, iv = n, hits = 0;
    for (uint32_t i = 0; i < n; ++i) {
      uint32_t y = l[i].node & kIdMask;
      iu = y == u ? i : iu;
      iv = y == v ? i : iv;
      hits += (y == u) | (y == v);
    }
    if (hits == uint32_t(iu < n) + uint32_t(iv < n)) {  // each named at most once
      uint32_t first = std::min(iu, iv), second = std::max(iu, iv);
      if (first < n) {
        l[first].node = p;
        kept = first;
      }
      if (second < n) l[second] = l[--n];
      nbrs_.cnt(x) = n;
      tmp_ids_.push_back(kept);
      continue;
    }
    for (uint32_t i = 0; i < n;) {
      uint32_t y = l[i].node & kIdMask;
      if (y == u || y == v) {
        if (kept != kNone) {
          l[i] = l[--n];
          continue;
        }
        l[i].node = p;
        kept = i;
      }
      ++i;
    }
    nbrs_.cnt(x) = n;
    tmp_ids_.push_back(kept);
  }

  uint32_t* fl = faces_.allocate(p, uint32_t(tmp_faces_.size()), h_.parent);
  std::copy(tmp_faces_.begin(), tmp_faces_.end(), fl);
  Nbr* nl = nbrs_.allocate(p, uint32_t(tmp_nbrs_.size()), h_.parent);

  // The new edges (p, x), costed together (estimate_many), their costs written at both ends
  // (all of them before any re-key reads a list).
  tmp_cost_.resize(tmp_nbrs_.size());
  estimate_many(p, tmp_nbrs_.data(), tmp_nbrs_.size(), tmp_cost_.data());
  for (size_t i = 0; i < tmp_nbrs_.size(); ++i) {
    uint32_t x = tmp_nbrs_[i], bits = key_bits(tmp_cost_[i]);
    put(nl[i], x, bits);
    if (tmp_ids_[i] != kNone) put(nbrs_.at(x)[tmp_ids_[i]], p, bits);
  }
  // Rejected edges around the neighbours may be legal now: back into the queue (tmp_ids_
  // now flags the neighbours that had any).
  for (size_t i = 0; i < tmp_nbrs_.size(); ++i) {
    uint32_t x = tmp_nbrs_[i];
    tmp_ids_[i] = node_[x].deferred;
    if (node_[x].deferred) retry_deferred(x);
  }
  // Re-key the neighbours. p owns none of its edges (all its neighbours are older), so each
  // neighbour x owns (x, p). If x's best edge is still there (it did not lead to u or v) and
  // no rejected edge came back, its new best is the better of that and (x, p), which loses a
  // tie (p is the higher end): no need to scan the list; most keep their key.
  for (size_t i = 0; i < tmp_nbrs_.size(); ++i) {
    uint32_t x = tmp_nbrs_[i], best;
    uint64_t k = heap_.key(x, &best);
    if (tmp_ids_[i] || best == u || best == v)
      rekey(x);
    else if (key_bits(tmp_cost_[i]) < uint32_t(k >> 32))
      heap_.set(x, key_bits(tmp_cost_[i]), p);
  }
}

Hierarchy Builder::run() {
  validate_mesh(m_, m_.source_path.empty() ? "mesh" : m_.source_path);
  auto bad = [](const char* what) { throw Error(ErrorCode::kInvalidArgument, std::string("build options: ") + what); };
  for (float w : {opt_.normal_weight, opt_.uv_weight, opt_.color_weight, opt_.boundary_weight, opt_.seam_weight})
    if (!(w >= 0) || !std::isfinite(w)) bad("weights must be finite and >= 0");
  if (!(opt_.flip_min_dot >= -1.0f && opt_.flip_min_dot < 1.0f)) bad("flip_min_dot must be in [-1, 1)");

  if (!opt_.partition.empty() && opt_.partition.size() != m_.vertex_count())
    bad("partition must have one label per vertex");
  setup();
  if (!opt_.partition.empty()) {
    label_.assign(2 * size_t(V_), 0u);
    std::copy(opt_.partition.begin(), opt_.partition.end(), label_.begin());
  }

  // Expected collapses = vertices - components, for progress only: without a callback the
  // union-find over every face (a random access per corner) is skipped.
  uint64_t expected = 0;
  if (opt_.progress) {
    std::vector<uint32_t> dsu(V_);
    std::iota(dsu.begin(), dsu.end(), 0u);
    auto root = [&](uint32_t x) {
      while (dsu[x] != x) x = dsu[x] = dsu[dsu[x]];
      return x;
    };
    for (uint32_t f = 0; f < F_; ++f)
      if (falive_[f])
        for (int k = 1; k < 3; ++k) {
          uint32_t a = root(face_[f].node[0]), b = root(face_[f].node[k]);
          if (a != b) dsu[std::max(a, b)] = std::min(a, b), ++expected;
        }
  }
  const uint64_t step = std::max<uint64_t>(1, expected / 200);

  heap_.init(V_ ? 2 * size_t(V_) - 1 : 0);
  forced_.reserve(live_edges_ + 1024);
  tmp_faces_.reserve(64);
  tmp_corner_.reserve(64);
  tmp_nbrs_.reserve(64);
  tmp_ids_.reserve(64);
  tmp_cost_.reserve(64);
  ef_.reserve(8);
  // Initial costs, vertex by vertex. Each reads the far endpoint's quadric and hot fields,
  // scattered over the mesh: request those of a vertex a few ahead while costing this one.
  //
  // With more than one thread allowed (TBB's max_allowed_parallelism), the costs of the
  // edges that take estimate()'s scratch-free path (one wedge at each end, no attribute
  // channels) are computed in parallel first, as the float the heap keys on; the loop then
  // takes them instead of computing them, in the same order, so the heap and the hierarchy
  // are the same as single-threaded. kPending marks the edges left to the loop (place()
  // never returns a negative cost).
  constexpr float kPending = -1.0f;
  // The costs go to a per-edge array first (cost[edge], as key_bits), then into both ends'
  // list entries in one sequential pass over the lists, which also keys each node.
  std::vector<uint32_t> cost;
  reserve_huge(cost, live_edges_);
  cost.resize(live_edges_);
  const bool prefill = comps_ == 0 && V_ >= 4096 &&
                       tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism) > 1;
  if (prefill) {
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, V_, 2048), [&](const tbb::blocked_range<uint32_t>& r) {
      for (uint32_t v = r.begin(); v < r.end(); ++v) {
        const Nbr* l = nbrs_.at(v);
        for (uint32_t i = 0, n = nbrs_.cnt(v); i < n; ++i) {
          uint32_t x = l[i].node;
          if (x <= v) continue;
          float c = kPending;
          if (node_[v].wcnt == 1 && node_[x].wcnt == 1) {
            double p[3];
            c = float(place_node(qcost_[v] + qcost_[x], pos(v), pos(x), p, grid_, opt_.placement));
          }
          std::memcpy(&cost[l[i].cost], &c, 4);
        }
      }
    });
    for (uint32_t v = 0; v < V_; ++v) {
      const Nbr* l = nbrs_.at(v);
      for (uint32_t i = 0; i < nbrs_.cnt(v); ++i) {
        uint32_t x = l[i].node;
        if (x <= v) continue;
        uint32_t& c = cost[l[i].cost];
        float f;
        std::memcpy(&f, &c, 4);
        c = key_bits(f == kPending ? estimate(v, x) : double(f));
      }
    }
  }
  constexpr uint32_t kAhead = 4;
  for (uint32_t v = 0; v < V_ && !prefill; ++v) {
    if (v + kAhead < V_) {
      const Nbr* ahead = nbrs_.at(v + kAhead);
      for (uint32_t i = 0, n = nbrs_.cnt(v + kAhead); i < n; ++i) {
        uint32_t x = ahead[i].node;
        if (x <= v + kAhead) continue;
        __builtin_prefetch(&node_[x]);
        __builtin_prefetch(&qcost_[x]);
        __builtin_prefetch(reinterpret_cast<const char*>(&qcost_[x]) + 72);
      }
    }
    const Nbr* l = nbrs_.at(v);
    tmp_nbrs_.clear();
    tmp_ids_.clear();
    for (uint32_t i = 0; i < nbrs_.cnt(v); ++i)
      if (l[i].node > v) tmp_nbrs_.push_back(l[i].node), tmp_ids_.push_back(l[i].cost);
    tmp_cost_.resize(tmp_nbrs_.size());
    estimate_many(v, tmp_nbrs_.data(), tmp_nbrs_.size(), tmp_cost_.data());
    for (size_t i = 0; i < tmp_nbrs_.size(); ++i) cost[tmp_ids_[i]] = key_bits(tmp_cost_[i]);
  }
  for (uint32_t v = 0; v < V_; ++v) {
    Nbr* l = nbrs_.at(v);
    uint64_t k = ~uint64_t(0);
    for (uint32_t i = 0, n = nbrs_.cnt(v); i < n; ++i) {
      l[i].cost = cost[l[i].cost];
      uint64_t e = uint64_t(l[i].cost) << 32 | l[i].node;
      k = e < k && l[i].node > v ? e : k;
    }
    if (k != ~uint64_t(0)) heap_.append(v, uint32_t(k >> 32), uint32_t(k));
  }
  std::vector<uint32_t>().swap(cost);
  heap_.heapify();

  // The loop. The main heap holds candidates checked at kStrict. When it runs dry while
  // edges remain, every remaining edge is illegal at kStrict: they all go into `forced_`,
  // tried at `level`; after a pass over `forced_` with no collapse the level rises, after
  // one with collapses it returns to kNoFlip, so vetoes are lifted only as far as needed.
  int level = kNoFlip;
  bool forced_progress = true, forced_filled = false;
  uint64_t done = 0;
  auto dead = [&](uint32_t u, uint32_t v) { return (node_[u].dead | node_[v].dead) != 0; };
  while (live_edges_ > 0) {
    uint32_t u, v;
    bool from_forced = false;
    if (!heap_.empty()) {
      // The least edge stays queued: the collapse removes its nodes from the queue, a
      // rejection re-keys them (defer).
      heap_.peek(&u, &v);
    } else if (!forced_.empty()) {
      forced_.pop(&u, &v);
      from_forced = true;
    } else {
      if (forced_filled) {
        if (!forced_progress && level == kAnything && !label_.empty() && !merging_) {
          merging_ = true;  // every partition is as far collapsed as it goes: let them merge
          level = kNoFlip;
        } else {
          level = forced_progress ? int(kNoFlip) : std::min(level + 1, int(kAnything));
        }
      }
      forced_filled = true;
      forced_progress = false;
      for (uint32_t n = 0; n < nodes_; ++n) {
        if (h_.parent[n].valid()) continue;
        const Nbr* l = nbrs_.at(n);
        for (uint32_t i = 0; i < nbrs_.cnt(n); ++i) {
          uint32_t m = l[i].node & kIdMask;
          if (m > n) push(forced_, n, m);
        }
      }
      continue;
    }
    if (dead(u, v)) continue;
    // Evaluation, legality and collapse read the faces' corners and the neighbours' marks
    // and positions, far apart in memory: request them all before the first is needed.
    for (uint32_t n : {u, v}) {
      __builtin_prefetch(&node_[n]);
      const uint32_t* fl = faces_.at(n);
      for (uint32_t i = 0; i < faces_.cnt(n); ++i) {
        __builtin_prefetch(&face_[fl[i]]);
      }
      const Nbr* nl = nbrs_.at(n);
      for (uint32_t i = 0; i < nbrs_.cnt(n); ++i) {
        uint32_t x = nl[i].node & kIdMask;
        __builtin_prefetch(&node_[x]);
      }
    }
    for (uint32_t n : {u, v}) __builtin_prefetch(&wlist_[node_[n].woff]);
    double p[3];
    bool veto;
    double cost = evaluate(u, v, p, &veto);
    if (legal(u, v, p, veto, kStrict) || (from_forced && legal(u, v, p, veto, level))) {
      collapse(u, v, p, cost);
      if (from_forced) forced_progress = true;
      if (++done % step == 0 && opt_.progress && !opt_.progress(float(double(done) / double(expected))))
        throw Error(ErrorCode::kAborted, "build_hierarchy: aborted by the progress callback");
    } else if (!from_forced) {
      defer(u, v);
    }
  }
  finish();
  if (opt_.progress && !opt_.progress(1.0f))
    throw Error(ErrorCode::kAborted, "build_hierarchy: aborted by the progress callback");
  return std::move(h_);
}

void Builder::finish() {
  const uint32_t N = nodes_;
  h_.children.resize(2 * size_t(N));
  h_.parent.resize(N);
  h_.qslim_error.resize(N);
  h_.faces_removed.resize(N);
  reserve_huge(h_.position, 3 * size_t(N));
  h_.position.resize(3 * size_t(N));
  for (uint32_t v = 0; v < V_; ++v)
    for (int k = 0; k < 3; ++k) h_.position[3 * v + k] = m_.positions[3 * v + k];
  // Per node and independent: in parallel when TBB allows (the same values either way).
  const auto nodes = [&](uint32_t lo, auto&& f) {
    tbb::parallel_for(tbb::blocked_range<uint32_t>(lo, N, 16384), [&](const tbb::blocked_range<uint32_t>& r) {
      for (uint32_t n = r.begin(); n < r.end(); ++n) f(n);
    });
  };
  nodes(V_, [&](uint32_t n) {
    for (int k = 0; k < 3; ++k) h_.position[3 * n + k] = float(pos(n)[k] + center_[k]);
  });
  // The working state is done with: free it before the output's largest arrays (quadrics,
  // bounds) are made, so the peak is the larger of the loop's and the output's, not both.
  auto release = [](auto& v) { std::remove_reference_t<decltype(v)>().swap(v); };
  heap_.release();
  forced_.release();
  release(node_), release(face_), release(falive_), release(faces_.data), release(nbrs_.data);
  release(wlist_), release(wq_), release(qc_);
  faces_.nodes = nbrs_.nodes = nullptr;
  qcost_ = nullptr;
  reserve_huge(h_.quadric, 10 * size_t(N));
  h_.quadric.resize(10 * size_t(N));
  nodes(0, [&](uint32_t n) {
    Quadric q = qg_[n].translated(center_);
    double* d = &h_.quadric[10 * size_t(n)];
    d[0] = q.a00, d[1] = q.a01, d[2] = q.a02, d[3] = q.a11, d[4] = q.a12, d[5] = q.a22;
    d[6] = q.b0, d[7] = q.b1, d[8] = q.b2, d[9] = q.c;
  });
  release(qg_);
  h_.order.resize(N - V_);
  for (uint32_t i = 0; i < N - V_; ++i) h_.order[i] = NodeId(V_ + i);
  for (auto* a : {&h_.normals, &h_.uv0, &h_.uv1, &h_.colors, &h_.weights}) a->shrink_to_fit();
  h_.joints.shrink_to_fit();
  h_.wedge_node.shrink_to_fit();
  h_.wedge_parent.shrink_to_fit();
  compute_bounds(h_, m_);
}

}  // namespace

Hierarchy build_hierarchy(const Mesh& mesh, const BuildOptions& options) {
  Builder b(mesh, options);
  return b.run();
}

}  // namespace semisimp
