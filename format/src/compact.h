// The "compact" coding's contexts (3.0, 3.1 and 3.2), shared by the packed encoder and decoder
// so that both pick the same model for every value (not installed; docs/format.md "Compact").
//
// What the contexts condition on, and why (measured on the builder's hierarchies):
//  * positions: the child's kind (first or second child, leaf or interior, and whether the
//    first child kept the parent's position, which makes the second the collapsed edge's
//    other end); 3.0: axis x on the size of the parent's subtree (an edge's length grows
//    with its level in the hierarchy), y and z on the residual lengths of the axes before;
//    3.1, for a child with a ring: each axis on the ring's mean distance from the parent
//    along it (the local edge length; bunny, endpoint placement: positions 31.7 -> 31.3
//    bits/V; conditioning on the axis before as well diluted the contexts and cost more);
//  * a position equal to its parent's is one adaptive flag (half-edge collapses make one
//    child per split such a copy; with optimal placement the flag costs almost nothing);
//  * error bounds of interior children: the parent's code minus the child's, on the
//    child's subtree size; leaves and roots apart;
//  * face corners: offsets in a child's leaf range on that range's size, third-corner
//    depth-first deltas on the split node's range size, wedge ranks per corner; 3.1: a
//    corner first as one of its node's leaves already sharing a face with the wing, and a
//    face's symbol on the symbol of the group's previous face (the two faces of a split
//    lie on either side of its edge: bunny, endpoint placement, faces 6.7 -> 4.8 bits/V),
//    and the wing among two candidates as the one on the face's side (4.8 -> 3.8);
//  * tree shape on the split node's depth; the split node as a uniform rank among the
//    splittable nodes (interior, introduced, not yet split), found with a Fenwick tree;
//  * 3.2, positions of a child with a ring, in a local frame (RingFrame): the ring fan's
//    area vector is the normal; of its two minor axes (the "tangential" ones, coded first)
//    each is predicted from the ring (frame_tangent_prediction) on the ring's spread along
//    it, and the major axis last, on the plane through the parent with that normal, on the
//    ring's mean height above that plane: a collapse puts the parent on the surface (the
//    kept end, or the quadric-optimal point) while the ring's mean lies inside a curved
//    surface (bunny, the axis along the normal: 9.5 -> 6.7 bits/V with endpoint placement,
//    18.5 -> 10.6 with the default placement); and the first child's "kept the parent's
//    position" flag on which child's ring has its mean nearer the parent (kept_end_context;
//    bunny, endpoint placement: 0.96 -> 0.31 bits/V).
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <memory>
#include <vector>

#include "range_coder.h"

namespace semisimp::format::detail {

inline uint32_t bit_length(uint64_t v) { return uint32_t(std::bit_width(v)); }
/// A context bucket from a size or magnitude: its bit length, at most `top`.
inline uint32_t bucket(uint64_t v, uint32_t top) { return std::min(bit_length(v), top); }

inline constexpr uint32_t kSizeBuckets = 33;
/// 3.1 position contexts: the bit length (capped) of the ring's mean absolute distance from
/// the parent along the axis.
inline constexpr uint32_t kSpreadBuckets = 20;
/// 3.2: kept_end_context's values.
inline constexpr uint32_t kKeptEndContexts = 7;

struct CompactModels {
  // Node data (STRM chunks).
  BitModel same_as_parent[2][2];            ///< [second child][leaf]
  UintModel root_position;
  UintModel position[12][3][kSizeBuckets];  ///< [kind][axis][bucket]
  /// 3.1: residuals of a child with a ring, [kind - 6][axis][ring spread bucket].
  UintModel position_ring[6][3][kSpreadBuckets];
  /// 3.2: the first child's flag, [leaf][kept_end_context].
  BitModel same_as_parent32[2][kKeptEndContexts];
  /// 3.2: residuals in the ring's frame, [kind - 6][minor axis 1, 2, major axis][bucket]
  /// (minor axes: the ring's spread along them; the major: the ring's height bucket).
  UintModel position_frame[6][3][kSpreadBuckets];
  UintModel error_leaf, error_root, error_child[2][kSizeBuckets];
  // Faces.
  UintModel group[2];                       ///< [removed by a collapse]
  BitModel symbol[2][8];                    ///< 3-bit tree, [removed by a collapse]
  /// 3.1: [removed by a collapse][the group's previous face's symbol, 7 for the first]
  BitModel symbol31[2][8][8];
  UintModel offset[3][kSizeBuckets], third[kSizeBuckets], raw_delta, rank[3];
  BitModel wing_found[3];                   ///< [no, one, several candidates]
  /// 3.1: the face's wing is the candidate on its side of the split's edge (when one is)
  BitModel wing_side;
  /// 3.1: a corner is one of its node's leaves already sharing a face with the wing
  /// (CutTracker::corner_leaves), [a, b, wing][one, two, more candidates].
  BitModel leaf_known[3][3];
  // SKEL: the tree's shape.
  BitModel shape[3][kSizeBuckets];          ///< [0: bit 0; 1, 2: bit 1 after bit 0 = 0, 1][depth]
};

/// Position kind of a child (index into CompactModels::position).
/// `other_end`: the sibling kept the parent's position (a half-edge collapse's moved end).
inline uint32_t position_kind(bool second, bool leaf, bool other_end, bool ring) {
  return (other_end ? 4 : second ? 2 : 0) + (leaf ? 1 : 0) + (ring ? 6 : 0);
}
/// 3.1: the position context of a ring's axis from its summed distances from the parent.
inline uint32_t spread_bucket(uint64_t spread, uint32_t count) { return bucket((spread + count / 2) / count, kSpreadBuckets - 1); }
/// Ring corners needed to predict a child from its ring's mean instead of its parent.
inline constexpr uint32_t kMinRing = 2;

/// A child's predicted position once its ring in the cut is known (count >= kMinRing): the
/// ring's mean for the moved end of a half-edge collapse (`other_end`), else halfway between
/// the parent-based prediction and the ring's mean (each alone is worse on the builder's
/// hierarchies). Encoder and decoder both call this, so they cannot drift apart.
inline void blend_ring_prediction(int64_t pred[3], const int64_t sum[3], uint32_t count, bool other_end) {
  for (int k = 0; k < 3; ++k) {
    const int64_t mean = (sum[k] + count / 2) / count;
    pred[k] = other_end ? mean : (pred[k] + mean) >> 1;
  }
}

/// floor(a / b) and round(a / b) (halves up), b != 0: integer, so that encoder and decoder
/// agree on every platform.
inline int64_t floor_div(int64_t a, int64_t b) {
  if (b < 0) a = -a, b = -b;
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}
inline int64_t round_div(int64_t a, int64_t b) { return b > 0 ? floor_div(2 * a + b, 2 * b) : floor_div(-2 * a - b, -2 * b); }

/// 3.2: a child's local frame from its ring in the cut: `normal` (the fan's area vector about
/// the parent, reduced below 2^20 per component), its major axis d and the two others.
struct RingFrame {
  int64_t normal[3] = {0, 0, 0};
  int d = 2, t1 = 0, t2 = 1;
};
inline constexpr int64_t kFrameNormalLimit = int64_t(1) << 20;
/// 3.2: what one walk of a child's ring gives (CutTracker::ring_sums).
struct RingSums {
  int64_t sum[3] = {0, 0, 0};      ///< of the ring's codes, with multiplicity
  uint64_t spread[3] = {0, 0, 0};  ///< of their distances from the parent per axis
  int64_t normal[3] = {0, 0, 0};   ///< the fan's area vector about the parent
  uint32_t count = 0;              ///< ring corners summed
};
/// 3.2: the frame of a ring's area vector; false when it is 0 (then the 3.1 per-axis
/// coding is used).
inline bool make_frame(const int64_t normal[3], RingFrame* f) {
  int64_t* n = f->normal;
  for (int k = 0; k < 3; ++k) n[k] = normal[k];
  if (n[0] == 0 && n[1] == 0 && n[2] == 0) return false;
  auto mag = [](int64_t v) { return v < 0 ? -v : v; };
  while (std::max({mag(n[0]), mag(n[1]), mag(n[2])}) >= kFrameNormalLimit)
    for (int k = 0; k < 3; ++k) n[k] /= 2;
  f->d = 0;
  for (int k = 1; k < 3; ++k)
    if (mag(n[k]) > mag(n[f->d])) f->d = k;
  f->t1 = (f->d + 1) % 3;
  f->t2 = (f->d + 2) % 3;
  return true;
}

/// 3.2: the prediction of a child's minor axes: the ring's mean for the moved end of a
/// half-edge collapse that is a leaf (and for a second child that is a leaf), 3/4 of it and
/// 1/4 of the parent for an interior moved end, the 3.1 prediction for a first child and its
/// average with the parent for an interior second child (each the best of those tried on
/// the builder's hierarchies). `pred31`: blend_ring_prediction's result.
inline void frame_tangent_prediction(int64_t out[3], const int64_t pred31[3], const int64_t sum[3], uint32_t count, const uint32_t* qp,
                                     bool second, bool leaf, bool other_end) {
  for (int k = 0; k < 3; ++k) {
    const int64_t mean = (sum[k] + count / 2) / count;
    if (other_end) out[k] = leaf ? mean : (6 * mean + 2 * int64_t(qp[k]) + 4) >> 3;
    else if (second) out[k] = leaf ? mean : (pred31[k] + int64_t(qp[k]) + 1) >> 1;
    else out[k] = pred31[k];
  }
}
/// 3.2: the major axis' prediction once the minor ones (q[t1], q[t2]) are known: the point
/// of the plane through the parent qp with the frame's normal.
inline int64_t frame_major_prediction(const RingFrame& f, const uint32_t* qp, const int64_t q[3]) {
  const int64_t num = -(f.normal[f.t1] * (q[f.t1] - int64_t(qp[f.t1])) + f.normal[f.t2] * (q[f.t2] - int64_t(qp[f.t2])));
  return int64_t(qp[f.d]) + round_div(num, f.normal[f.d]);
}

/// Counts of a 0/1 array with prefix sums and k-th-one search, O(log n) each.
class Fenwick {
 public:
  explicit Fenwick(uint32_t n) : t_(size_t(n) + 1, 0), n_(n) {
    top_ = 1;
    while (top_ * 2 <= n_) top_ *= 2;
  }
  void add(uint32_t i, int32_t d) {
    for (uint32_t k = i + 1; k <= n_; k += k & (~k + 1)) t_[k] += d;
  }
  /// Ones in [0, i).
  uint32_t prefix(uint32_t i) const {
    int32_t s = 0;
    for (uint32_t k = i; k > 0; k -= k & (~k + 1)) s += t_[k];
    return uint32_t(s);
  }
  /// The index of the (k+1)-th one; k must be below the count of ones.
  uint32_t find(uint32_t k) const {
    uint32_t pos = 0;
    int32_t rem = int32_t(k);
    for (uint32_t step = top_; step; step >>= 1)
      if (pos + step <= n_ && t_[pos + step] <= rem) {
        pos += step;
        rem -= t_[pos];
      }
    return pos;
  }

 private:
  std::vector<int32_t> t_;
  uint32_t n_ = 0, top_ = 1;
};

/// The faces loaded so far, each corner filed under the cut node that holds its leaf
/// (Hoppe 1996 §5: a vertex split knows its neighbourhood in the current mesh). Both
/// sides keep it identically, coarse to fine: the roots, then after each split x -> (a, b)
/// x's corners move to a or b by their leaf's depth-first index, and the faces the split
/// brings back are filed under a, b and their third corner's node. From it come the wing
/// candidates of a split (nodes adjacent to both children) and the ring of a child, whose
/// mean position predicts the child's. A corner whose node is not known cheaply (a walk
/// of more than kMaxWalk parents) is left out: prediction gets worse, decoding stays the
/// same on both sides. The work is bounded: every corner moved or scanned is charged to a
/// budget of kWorkPerElement × (3F + N) (a corner moves once per level it descends, so real
/// hierarchies use a fraction of it); past it the tracker stops on both sides (no more
/// candidates or rings), so a hostile file cannot make decoding quadratic. Flat arrays,
/// allocated once; nothing allocates per split.
class CutTracker {
 public:
  static constexpr uint32_t kMaxWalk = 64;
  static constexpr uint64_t kWorkPerElement = 256;

  void init(uint32_t node_count, uint32_t face_count) {
    head_.assign(node_count, kNoneId);
    in_cut_.assign(node_count, 0);
    stamp_.assign(node_count, 0);
    next_.assign(3 * size_t(face_count), kNoneId);
    node_.assign(3 * size_t(face_count), kNoneId);
    dfs_.assign(3 * size_t(face_count), 0);
    budget_ = kWorkPerElement * (3 * uint64_t(face_count) + node_count) + (uint64_t(1) << 20);
    stopped_ = false;
  }
  /// Whether the work budget ran out (then the tracker knows no faces any more).
  bool stopped() const { return stopped_; }
  void add_root(uint32_t r) { in_cut_[r] = 1; }
  bool in_cut(uint32_t n) const { return in_cut_[n] != 0; }
  /// The cut node holding a leaf, walking up at most kMaxWalk parents; kNoneId if none.
  uint32_t find(uint32_t leaf, const uint32_t* parent) const {
    uint32_t n = leaf;
    for (uint32_t i = 0; i <= kMaxWalk && n != kNoneId; ++i, n = parent[n])
      if (in_cut_[n]) return n;
    return kNoneId;
  }
  /// Files face f's corners: leaf depth-first indices dfs[3], cut nodes node[3] (kNoneId: untracked).
  void add_face(uint32_t f, const uint32_t* dfs, const uint32_t* node) {
    if (stopped_) return;
    for (uint32_t k = 0; k < 3; ++k) {
      const size_t c = 3 * size_t(f) + k;
      dfs_[c] = dfs[k];
      node_[c] = node[k];
      if (node[k] == kNoneId) continue;
      next_[c] = head_[node[k]];
      head_[node[k]] = uint32_t(c);
    }
  }
  /// x leaves the cut for a (leaves [lo, a_hi)) and b; its corners follow their leaves.
  void split(uint32_t x, uint32_t a, uint32_t b, uint32_t a_hi) {
    in_cut_[x] = 0;
    in_cut_[a] = in_cut_[b] = 1;
    uint32_t c = head_[x];
    head_[x] = kNoneId;
    while (c != kNoneId && charge()) {
      const uint32_t nx = next_[c], to = dfs_[c] < a_hi ? a : b;
      node_[c] = to;
      next_[c] = head_[to];
      head_[to] = c;
      c = nx;
    }
  }
  /// Nodes adjacent to both a and b (in a's list order), into *out.
  void common_neighbours(uint32_t a, uint32_t b, std::vector<uint32_t>* out) {
    out->clear();
    const uint32_t mark_a = ++epoch_, mark_both = ++epoch_;
    for (uint32_t c = head_[a]; c != kNoneId && charge(); c = next_[c])
      for (uint32_t o : others(c))
        if (o != kNoneId && o != a && o != b && stamp_[o] != mark_a) stamp_[o] = mark_a;
    for (uint32_t c = head_[b]; c != kNoneId && charge(); c = next_[c])
      for (uint32_t o : others(c))
        if (o != kNoneId && o != a && o != b && stamp_[o] == mark_a) {
          stamp_[o] = mark_both;
          out->push_back(o);
        }
    if (stopped_) out->clear();
  }
  /// 3.1: the distinct depth-first indices (ascending) of n's corners in faces that also
  /// have a corner filed under o1 or o2 (kNoneId: none), into *out — the leaves of n that
  /// already share a face with o1 or o2, where a face the split of n's parent brings back
  /// between n and a wing o1 usually has its corner.
  void corner_leaves(uint32_t n, uint32_t o1, uint32_t o2, std::vector<uint32_t>* out) {
    out->clear();
    for (uint32_t c = head_[n]; c != kNoneId && charge(); c = next_[c])
      for (uint32_t o : others(c))
        if (o != kNoneId && (o == o1 || o == o2)) {
          out->push_back(dfs_[c]);
          break;
        }
    if (stopped_) out->clear();
    std::sort(out->begin(), out->end());
    out->erase(std::unique(out->begin(), out->end()), out->end());
  }
  /// 3.1: whether a loaded face has a corner filed under n followed (corner k + 1) by one
  /// filed under w — the face on that side of the edge n-w, which tells on which side of a
  /// split's edge a wing candidate lies.
  bool follows(uint32_t n, uint32_t w) {
    bool found = false;
    for (uint32_t c = head_[n]; c != kNoneId && !found && charge(); c = next_[c]) found = others(c)[0] == w;
    return found && !stopped_;
  }
  /// 3.2: ring_sum's sums and spread about `centre` (the parent's codes), and the ring
  /// fan's area vector about it: the sum over n's faces (n, o1, o2) with both others known
  /// and not `skip` of (o1 - centre) x (o2 - centre), at most kMaxFrameFaces of them (so it
  /// stays far below 2^63 whatever the file says), all in one walk of n's corners.
  static constexpr uint32_t kMaxFrameFaces = 64;
  template <class Codes>
  void ring_sums(uint32_t n, uint32_t skip, const Codes& codes, const uint32_t* centre, RingSums* r) {
    *r = RingSums{};
    uint32_t faces = 0;
    for (uint32_t c = head_[n]; c != kNoneId && charge(); c = next_[c]) {
      const auto o = others(c);
      const bool known[2] = {o[0] != kNoneId && o[0] != n && o[0] != skip, o[1] != kNoneId && o[1] != n && o[1] != skip};
      int64_t d[2][3] = {};
      for (int i = 0; i < 2; ++i) {
        if (!known[i]) continue;
        const auto* q = codes(o[i]);
        for (int k = 0; k < 3; ++k) {
          r->sum[k] += q[k];
          d[i][k] = int64_t(q[k]) - int64_t(centre[k]);
          r->spread[k] += uint64_t(d[i][k] < 0 ? -d[i][k] : d[i][k]);
        }
        ++r->count;
      }
      if (known[0] && known[1] && faces < kMaxFrameFaces) {
        r->normal[0] += d[0][1] * d[1][2] - d[0][2] * d[1][1];
        r->normal[1] += d[0][2] * d[1][0] - d[0][0] * d[1][2];
        r->normal[2] += d[0][0] * d[1][1] - d[0][1] * d[1][0];
        ++faces;
      }
    }
    if (stopped_) r->count = 0;
  }
  /// 3.2: the bucket of the mean height of n's ring (at most kMaxFrameCorners corners, not
  /// `skip`) above the plane through qp with the frame's normal, measured along its major axis.
  static constexpr uint32_t kMaxFrameCorners = 2 * kMaxFrameFaces;
  template <class Codes>
  uint32_t height_bucket(uint32_t n, uint32_t skip, const Codes& codes, const uint32_t* qp, const RingFrame& f) {
    uint64_t sum = 0;
    uint32_t count = 0;
    for (uint32_t c = head_[n]; c != kNoneId && count < kMaxFrameCorners && charge(); c = next_[c])
      for (uint32_t o : others(c)) {
        if (o == kNoneId || o == n || o == skip) continue;
        const auto* q = codes(o);
        int64_t h = 0;
        for (int k = 0; k < 3; ++k) h += f.normal[k] * (int64_t(q[k]) - int64_t(qp[k]));
        sum += uint64_t(h < 0 ? -h : h);
        ++count;
      }
    const int64_t nd = f.normal[f.d];
    const uint64_t den = uint64_t(nd < 0 ? -nd : nd) * count;
    return stopped_ || den == 0 ? 0 : bucket((sum + den / 2) / den, kSpreadBuckets - 1);
  }
  /// 3.2: the context of the first child's "kept the parent's position" flag: how the mean
  /// of a's ring (without b) and of b's (without a) compare in distance from the parent qp
  /// (the kept end's ring is centred on it, the moved end's is not): 0-2 a's much nearer
  /// (4x, 2x, nearer), 3 equal or unknown, 4-6 b's nearer.
  /// Also a's ring_sums without b into *a_sums (what a's position needs unless b kept the
  /// parent's position).
  template <class Codes>
  uint32_t kept_end_context(uint32_t a, uint32_t b, const Codes& codes, const uint32_t* qp, RingSums* a_sums) {
    auto distance = [&](const int64_t* sum, uint32_t count) -> int64_t {
      if (count == 0) return -1;
      int64_t d = 0;
      for (int k = 0; k < 3; ++k) {
        const int64_t e = sum[k] - int64_t(count) * int64_t(qp[k]);
        d += e < 0 ? -e : e;
      }
      return d / count;
    };
    ring_sums(a, b, codes, qp, a_sums);
    int64_t sum_b[3];
    const uint32_t count_b = ring_sum(b, a, codes, sum_b);
    const int64_t da = distance(a_sums->sum, a_sums->count), db = distance(sum_b, count_b);
    if (da < 0 || db < 0 || da == db) return 3;
    if (da < db) return 4 * da < db ? 0 : 2 * da < db ? 1 : 2;
    return 4 * db < da ? 6 : 2 * db < da ? 5 : 4;
  }
  /// Sum of the codes of n's ring (the other corners of its faces, with multiplicity) and
  /// their count.
  /// `skip` (not decoded yet) is left out. With `centre`, also the sums of the ring's
  /// absolute distances from it per axis into `spread` (3.1: the ring's scale).
  template <class Codes>
  uint32_t ring_sum(uint32_t n, uint32_t skip, const Codes& codes, int64_t sum[3], const uint32_t* centre = nullptr,
                    uint64_t* spread = nullptr) {
    uint32_t count = 0;
    sum[0] = sum[1] = sum[2] = 0;
    if (spread) spread[0] = spread[1] = spread[2] = 0;
    for (uint32_t c = head_[n]; c != kNoneId && charge(); c = next_[c])
      for (uint32_t o : others(c)) {
        if (o == kNoneId || o == n || o == skip) continue;
        const auto* q = codes(o);
        for (int k = 0; k < 3; ++k) sum[k] += q[k];
        if (spread)
          for (int k = 0; k < 3; ++k) spread[k] += uint64_t(q[k] > centre[k] ? q[k] - centre[k] : centre[k] - q[k]);
        ++count;
      }
    return stopped_ ? 0 : count;
  }

 private:
  static constexpr uint32_t kNoneId = ~0u;
  /// One unit of work; false (and stopped for good) once the budget is spent.
  bool charge() {
    if (stopped_) return false;
    if (budget_ == 0) {
      stopped_ = true;
      head_.assign(head_.size(), kNoneId);  // once: every list is dropped
      return false;
    }
    --budget_;
    return true;
  }
  std::array<uint32_t, 2> others(uint32_t c) const {
    const uint32_t base = c - c % 3;
    return {node_[base + (c - base + 1) % 3], node_[base + (c - base + 2) % 3]};
  }
  std::vector<uint32_t> head_, next_, node_, dfs_, stamp_;
  std::vector<uint8_t> in_cut_;
  uint32_t epoch_ = 0;
  uint64_t budget_ = 0;
  bool stopped_ = false;
};

}  // namespace semisimp::format::detail
