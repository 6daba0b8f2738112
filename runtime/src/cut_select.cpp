// View-dependent cut selection (Li & Watson §4's runtime; Hoppe 1997 / Luebke & Erikson
// 1997 style front refinement) over the incremental operations of cut_update.cpp.
//
// Screen error. A node's error_bound e bounds how far any point of its patch is drawn from
// where it belongs (docs/hierarchy.md). A displacement of length e at eye-space point
// (x, y, z) (z the depth) moves its projection by at most
//     e · K / z · sqrt(1 + tx² + ty²),    tx = |x|/z, ty = |y|/z,
// K the pixels per unit at depth 1 (the largest eigenvalue of the projection's Jacobian).
// Over the node's sphere (centre c, radius r) z ≥ c_z − r and the tangents are at most
// (|c_x| + r)/(c_z − r), clamped to the frustum's; a sphere that reaches the eye plane
// gets an infinite error. This is a linearisation: the second-order term (of relative
// size e/z) is the "slack" the tests allow.
//
// Visibility. A node is culled when its sphere is outside a side or the near plane of the
// frustum, or when its normal cone (axis a, half-angle θ < 90°) faces away from every
// point of the sphere: a·(c − eye) ≥ sin θ · |c − eye| + r (1 + sin θ). For coarsening,
// spheres are grown by h and cones widened by h · 0.5 rad (hysteresis).
//
// Front refinement (select). One pass over the front, which grows as it is visited: a
// visible interior node with error > τ is split (its children join the end of the front);
// a node whose parent has error < τ(1 − h), or is culled with its sphere grown by h, and
// whose sibling is in the front, is collapsed into the parent. The split and collapse
// tests of one node exclude each other, so no node is both split and made in one pass and
// the pass ends after at most one operation per node: O(front + changes). The front is
// kept dense by moving its last node into a freed slot; when a collapse frees a slot the
// pass has already visited (the sibling's), the last visited node fills it instead and the
// displaced unvisited node takes that node's slot, where the pass goes on
// (InstanceData::pass_cursor), so every node is visited once. The pass reads
// a per-front-slot copy of the node's and its parent's spheres, errors and cones
// (InstanceData::finfo) in sequence.
//
// Fold-overs (SelectOptions::prevent_foldovers). The invariant kept is that every face of
// the cut faces the way its original face does (their normals' dot product > 0; the
// original normals are derived at load, HierarchyData::face_normal). Splits are never
// refused: until session 8 a split that would turn a face was refused, and the refusal
// left the node's whole patch coarse — on the bunny from scratch 200-300 visible front
// nodes stayed above τ = 1 px, some by thousands of pixels, and on the 1.11M fly-through
// ~1,000 per frame, while more faces ended turned than with no prevention at all (the coarse
// vertex among finer neighbours is what turns them). Refinement moves toward the original
// mesh, which faces its own way everywhere, so instead a split whose children are left with
// a turned face logs them (InstanceData::fold_log), and after the pass each logged node
// still in the front has the turned face's coarsest interior corner split until no face
// around it is turned (SelectStats::forced_splits; at the latest the leaves end it).
// Collapses are checked before they are made and refused when a surviving face would turn
// (cut_update.cpp); a refusal keeps detail, never τ. A refused collapse of p is re-checked
// only once an operation has changed a face around either child (InstanceData::nbr_stamp,
// keyed by the larger stamp of the two: stamps only grow; InstanceData::collapse_key): the
// check would read the same faces at the same positions. That memory is trusted only while
// no position override is set (an override of a node outside the cut moves a vertex the
// check reads without stamping anything). select_budget() splits and repairs the same way.
//
// The full pass four slots at a time. Most front nodes neither split nor collapse in a
// frame, so without skip_settled the pass first screens aligned blocks of four slots with
// SSE2: the same sphere transform, projected error, plane and cone tests as below, lane by
// lane (FrontInfo read as five 16-byte rows per slot and transposed), each comparison
// shifted by a small relative slack toward "might act". A block none of whose slots might
// split or coarsen is passed over; otherwise the scalar code takes over at the first slot
// that might, and runs only the test (split or coarsen) the screen could not rule out. So
// the screen never decides anything: the operations, their order and every counter are
// those of the scalar pass (tested against it), and a slot the screen flags needlessly only
// costs its scalar tests. (Session 6 screened a structure-of-arrays copy of finfo kept in
// step by select()'s operations: the pure pass was faster, but in-process alternated frames
// of the 1.11M fly-through were 11% slower with it than with this screen; see
// bench/RESULTS.md, session 7.)
//
// Settled nodes (SelectOptions::skip_settled). A node whose split test and whose parent's
// collapse test both fail is given margins: how far its eye-space sphere centres q may move
// before the error or plane tests can change their answers, and how far the eye may move
// before the cone tests can (for a similarity view they depend on the eye position only).
// Between calls, q of a model-space centre c moves by at most ‖ΔL‖₂·|c − c0| + |ΔL·c0 + Δt|
// (L, t the linear part and translation of view·model, c0 the roots' centre; the spectral
// norm, a turning view's Frobenius norm over √2) and the eye by |Δeye|; their sums since the
// node's test are kept per instance, so a settled node costs two compares until a margin is
// used up. With the screen, the slots due for a test are gathered four at a time: the lanes
// the screen clears get their margins from the same SIMD code (single precision, a further
// relative 1e-4 of the eye distance less), only flagged lanes run the scalar tests. Skipped
// visits are visits the full pass would have ended without an operation, so the cut, the
// order of operations and every counter are unchanged (tested against the full pass along
// camera paths). A changed projection, viewport, transform or option, or a view that is
// not a similarity, restarts (or disables) the bound. (Session 8 measured a front cache by
// leaf slot, the pass in surface order: the order changes the cut through the fold-over
// refusals, +26% faces on the 1.11M fly-through, and the pass is not cheaper per node; see
// bench/RESULTS.md.)
//
// Budget (select_budget). Greedy best-first with two lazy heaps (splittable front nodes by
// largest error, collapsible parents by smallest): split the largest while its faces fit,
// collapse a smaller parent when that makes room, then fill with smaller splits that fit.
// Since errors are monotone, every node split before the first one that does not fit has
// to be split in any cut of smaller maximal error: the result minimises the largest
// projected error among cuts within the budget (up to fold-over refusals).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "internal.h"
#include "view_eval.h"

namespace semisimp::runtime {
namespace {

// Every operation, wherever made, counts in counters.splits + collapses (pick.cpp's scene
// version relies on the same): caches of the cut kept by select() are in step while it is
// unchanged since select() last left them.
inline uint64_t cut_version(const InstanceData& s) { return s.counters.splits + s.counters.collapses; }

void clear_collapse_keys(InstanceData& s) noexcept {
  if (!s.collapse_keys_set) return;
  std::fill(s.collapse_key.begin(), s.collapse_key.end(), 0u);
  s.collapse_keys_set = false;
}
// Makes InstanceData::collapse_key usable for this select(): allocated at the first call,
// cleared when the cut changed outside select() or the layout switched (`reset`); false
// when it cannot be allocated (collapse refusals are then not remembered).
bool collapse_memory(InstanceData& s, bool reset) noexcept {
  if (s.collapse_key.size() != s.h->N) {
    try {
      s.collapse_key.assign(s.h->N, 0u);
    } catch (...) {
      s.collapse_key.clear();
      return false;
    }
    s.collapse_keys_set = false;
  } else if (reset || s.collapse_version != cut_version(s)) {
    clear_collapse_keys(s);
  }
  return true;
}

#if defined(__SSE2__)
// The full pass's four-slot screen (see the head comment). Each quantity is computed with
// the scalar code's operations in its order; kSlack then moves every threshold toward
// "might act" by a relative 1e-5 of the compared magnitudes, so the screen stays on the
// safe side even where a compiler contracts the scalar code's products into FMAs.
// Screen::flags reads FrontInfo's 20 floats from `sphere` to `psin` as five rows of four.
constexpr size_t front_info_float(size_t offset) {
  return (offset - offsetof(InstanceData::FrontInfo, sphere)) / sizeof(float);
}
static_assert(front_info_float(offsetof(InstanceData::FrontInfo, error)) == 4 &&
                  front_info_float(offsetof(InstanceData::FrontInfo, axis)) == 5 &&
                  front_info_float(offsetof(InstanceData::FrontInfo, cos)) == 8 &&
                  front_info_float(offsetof(InstanceData::FrontInfo, sin)) == 9 &&
                  front_info_float(offsetof(InstanceData::FrontInfo, psphere)) == 10 &&
                  front_info_float(offsetof(InstanceData::FrontInfo, perror)) == 14 &&
                  front_info_float(offsetof(InstanceData::FrontInfo, paxis)) == 15 &&
                  front_info_float(offsetof(InstanceData::FrontInfo, pcos)) == 18 &&
                  front_info_float(offsetof(InstanceData::FrontInfo, psin)) == 19,
              "Screen::flags reads FrontInfo from `sphere` to `psin` as five rows of four floats");

struct Screen {
  static constexpr float kSlack = 1e-5f;
  __m128 m[15], plane[5][4], pslack[5];
  __m128 K, tanx, tany, scale, tau_hi, low_hi, grow1, one, zero, inf, eps, cmin, sign, tau_in, low_in;
  bool frustum, backface;

  Screen(const Eval& ev, float tau, float low, float grow) {
    tau_in = _mm_set1_ps(tau * (1 - 1e-4f));  // as select()'s margins
    low_in = _mm_set1_ps(low * (1 + 1e-4f));
    for (int k = 0; k < 15; ++k) m[k] = _mm_set1_ps(ev.mv[k]);
    for (int p = 0; p < 5; ++p) {
      for (int k = 0; k < 4; ++k) plane[p][k] = _mm_set1_ps(ev.planes[p][k]);
      pslack[p] = _mm_set1_ps(kSlack * std::fabs(ev.planes[p][3]));
    }
    K = _mm_set1_ps(ev.K);
    tanx = _mm_set1_ps(ev.tan_x);
    tany = _mm_set1_ps(ev.tan_y);
    scale = _mm_set1_ps(ev.scale);
    tau_hi = _mm_set1_ps(tau - kSlack * std::fabs(tau));  // error > tau_hi: might split
    low_hi = _mm_set1_ps(low + kSlack * std::fabs(low));  // error < low_hi: might coarsen
    grow1 = _mm_set1_ps(1 + grow);
    one = _mm_set1_ps(1.0f);
    zero = _mm_setzero_ps();
    inf = _mm_set1_ps(kInf);
    eps = _mm_set1_ps(kSlack);
    cmin = _mm_set1_ps(1e-6f);
    sign = _mm_set1_ps(-0.0f);
    frustum = ev.frustum;
    backface = ev.backface;
  }
  __m128 abs(__m128 x) const { return _mm_andnot_ps(sign, x); }
  // Eval::sphere_of, four lanes.
  void transform(const __m128 sp[4], __m128 c[3], __m128* r) const {
    for (int k = 0; k < 3; ++k)
      c[k] = _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(m[k], sp[0]), _mm_mul_ps(m[4 + k], sp[1])),
                                   _mm_mul_ps(m[8 + k], sp[2])),
                        m[12 + k]);
    *r = _mm_mul_ps(sp[3], scale);
  }
  // Eval::error_of, four lanes.
  __m128 error(__m128 bound, const __m128 c[3], __m128 r) const {
    const __m128 zmin = _mm_sub_ps(_mm_xor_ps(c[2], sign), r);
    const __m128 e = _mm_mul_ps(bound, scale);
    const __m128 inv = _mm_div_ps(one, zmin);
    const __m128 tx = _mm_min_ps(_mm_mul_ps(_mm_add_ps(abs(c[0]), r), inv), tanx);
    const __m128 ty = _mm_min_ps(_mm_mul_ps(_mm_add_ps(abs(c[1]), r), inv), tany);
    const __m128 err = _mm_mul_ps(_mm_mul_ps(_mm_mul_ps(e, K), inv),
                                  _mm_sqrt_ps(_mm_add_ps(_mm_add_ps(one, _mm_mul_ps(tx, tx)), _mm_mul_ps(ty, ty))));
    const __m128 behind = _mm_cmple_ps(zmin, zero);
    const __m128 special = _mm_and_ps(_mm_cmpgt_ps(e, zero), inf);  // e > 0 ? inf : 0
    return _mm_or_ps(_mm_andnot_ps(behind, err), _mm_and_ps(behind, special));
  }
  // Eval::outside: `sure` lanes certainly outside (some plane distance < -rg - slack),
  // otherwise lanes possibly outside (< -rg + slack).
  __m128 outside(const __m128 c[3], __m128 rg, bool sure) const {
    if (!frustum) return zero;
    const __m128 mag = _mm_mul_ps(eps, _mm_add_ps(_mm_add_ps(_mm_add_ps(abs(c[0]), abs(c[1])), abs(c[2])), rg));
    const __m128 neg_rg = _mm_xor_ps(rg, sign);
    __m128 out = zero;
    for (int p = 0; p < 5; ++p) {
      const __m128 d = _mm_add_ps(
          _mm_add_ps(_mm_add_ps(_mm_mul_ps(plane[p][0], c[0]), _mm_mul_ps(plane[p][1], c[1])), _mm_mul_ps(plane[p][2], c[2])),
          plane[p][3]);
      const __m128 slack = _mm_add_ps(mag, pslack[p]);
      out = _mm_or_ps(out, _mm_cmplt_ps(d, sure ? _mm_sub_ps(neg_rg, slack) : _mm_add_ps(neg_rg, slack)));
    }
    return out;
  }
  // The cone tests' eye-space terms: the axis' length al after the view (its scale), the
  // sphere centre's distance from the eye, and their dot product (axis · centre).
  void cone_terms(const __m128 axis[3], const __m128 c[3], __m128* al, __m128* dist, __m128* dot) const {
    __m128 a[3];
    for (int k = 0; k < 3; ++k)
      a[k] = _mm_add_ps(_mm_add_ps(_mm_mul_ps(m[k], axis[0]), _mm_mul_ps(m[4 + k], axis[1])), _mm_mul_ps(m[8 + k], axis[2]));
    *al = _mm_sqrt_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(a[0], a[0]), _mm_mul_ps(a[1], a[1])), _mm_mul_ps(a[2], a[2])));
    *dist = _mm_sqrt_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(c[0], c[0]), _mm_mul_ps(c[1], c[1])), _mm_mul_ps(c[2], c[2])));
    *dot = _mm_add_ps(_mm_add_ps(_mm_mul_ps(a[0], c[0]), _mm_mul_ps(a[1], c[1])), _mm_mul_ps(a[2], c[2]));
  }
  // Eval::cone_away with the cone's cosine and sine given; `sure` as for outside().
  __m128 away(const __m128 axis[3], __m128 cs, __m128 sn, const __m128 c[3], __m128 rg, bool sure) const {
    if (!backface) return zero;
    __m128 al, dist, dot;
    cone_terms(axis, c, &al, &dist, &dot);
    const __m128 rhs = _mm_mul_ps(al, _mm_add_ps(_mm_mul_ps(sn, dist), _mm_mul_ps(rg, _mm_add_ps(one, sn))));
    const __m128 slack = _mm_mul_ps(eps, _mm_mul_ps(al, _mm_add_ps(dist, _mm_add_ps(rg, rg))));
    const __m128 hit = _mm_cmpge_ps(dot, sure ? _mm_add_ps(rhs, slack) : _mm_sub_ps(rhs, slack));
    return _mm_and_ps(_mm_and_ps(_mm_cmpgt_ps(cs, cmin), _mm_cmpgt_ps(al, zero)), hit);
  }

  // Bit j set when slot j of f[0..3] might split (its error above τ, not surely culled),
  // bit 4 + j when it might coarsen (its parent's error below τ(1 − h), or the grown parent
  // possibly culled).
  int flags(const InstanceData::FrontInfo* f) const {
    const InstanceData::FrontInfo* const four[4] = {f, f + 1, f + 2, f + 3};
    return flags<false>(four, nullptr, nullptr);
  }
  // As above for four slots anywhere; with `margin` and `margin_eye`, also each lane's
  // settled margins (as select()'s scalar code computes them for skip_settled, in single
  // precision), meaningful for the lanes whose flags are both clear.
  template <bool kMargins>
  int flags(const InstanceData::FrontInfo* const* f, __m128* margin, __m128* margin_eye) const {
    using FI = InstanceData::FrontInfo;
    __m128 row[5][4];  // row[k][slot]: floats 4k..4k+3 from `sphere`
    for (int j = 0; j < 4; ++j) {
      const float* base = reinterpret_cast<const float*>(reinterpret_cast<const char*>(f[j]) + offsetof(FI, sphere));
      for (int k = 0; k < 5; ++k) row[k][j] = _mm_loadu_ps(base + 4 * k);
    }
    for (int k = 0; k < 5; ++k) _MM_TRANSPOSE4_PS(row[k][0], row[k][1], row[k][2], row[k][3]);
    // After the transposes row[k][l] holds float 4k + l of the four slots.
    const __m128 sphere[4] = {row[0][0], row[0][1], row[0][2], row[0][3]};
    const __m128 error_b = row[1][0], axis[3] = {row[1][1], row[1][2], row[1][3]};
    const __m128 cs = row[2][0], sn = row[2][1];
    const __m128 psphere[4] = {row[2][2], row[2][3], row[3][0], row[3][1]};
    const __m128 perror_b = row[3][2], paxis[3] = {row[3][3], row[4][0], row[4][1]};
    const __m128 pcs = row[4][2], psn = row[4][3];

    __m128 c[3], r;
    transform(sphere, c, &r);
    __m128 split = _mm_cmpgt_ps(error(error_b, c, r), tau_hi);
    if (_mm_movemask_ps(split)) {
      const __m128 culled = _mm_or_ps(outside(c, r, true), away(axis, cs, sn, c, r, true));
      split = _mm_andnot_ps(culled, split);
    }
    __m128 pc[3], pr;
    transform(psphere, pc, &pr);
    const __m128 prg = _mm_mul_ps(pr, grow1);
    const __m128 coarsen = _mm_or_ps(_mm_or_ps(_mm_cmplt_ps(error(perror_b, pc, pr), low_hi), outside(pc, prg, false)),
                                     away(paxis, pcs, psn, pc, prg, false));
    if constexpr (kMargins) {
      // Not split: small (error ≤ τ's screen threshold), else culled: by a plane (a margin
      // of the centres' motion) if one holds, else by the cone (of the eye's); then the
      // coarsening tests.
      const __m128 small = _mm_cmple_ps(error(error_b, c, r), tau_hi);
      const __m128 out = _mm_sub_ps(zero, plane_distance(c, r));
      const __m128 by_plane = _mm_or_ps(small, _mm_cmpgt_ps(out, zero));
      __m128 m = _mm_or_ps(_mm_and_ps(small, margin_below(error_b, c, r)), _mm_andnot_ps(small, _mm_max_ps(out, zero)));
      m = _mm_and_ps(by_plane, m);
      m = _mm_or_ps(m, _mm_andnot_ps(by_plane, inf));
      __m128 me = inf;
      if (backface) {
        const __m128 cd = cone_distance(axis, cs, sn, c, r);  // NaN lanes: no cone test
        const __m128 cdv = _mm_max_ps(zero, _mm_and_ps(_mm_cmpord_ps(cd, cd), cd));
        me = _mm_or_ps(_mm_and_ps(by_plane, inf), _mm_andnot_ps(by_plane, cdv));
      } else {
        m = _mm_and_ps(m, by_plane);  // (culled only by planes then: by_plane holds)
      }
      m = _mm_min_ps(m, margin_above(perror_b, pc, pr));
      m = _mm_min_ps(m, plane_distance(pc, prg));
      if (backface) {
        const __m128 cd = cone_distance(paxis, pcs, psn, pc, prg);
        me = _mm_min_ps(me, _mm_or_ps(_mm_and_ps(_mm_cmpord_ps(cd, cd), _mm_sub_ps(zero, cd)), _mm_andnot_ps(_mm_cmpord_ps(cd, cd), inf)));
      }
      // Single precision: a relative 1e-4 of the eye distance less (the scalar code's
      // margins are doubles; its 0.99 factor and rounding allowance come on top).
      const __m128 dist = _mm_sqrt_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(c[0], c[0]), _mm_mul_ps(c[1], c[1])), _mm_mul_ps(c[2], c[2])));
      const __m128 slack = _mm_mul_ps(_mm_set1_ps(1e-4f), _mm_add_ps(dist, r));
      *margin = _mm_max_ps(_mm_sub_ps(m, slack), zero);
      *margin_eye = _mm_max_ps(_mm_sub_ps(me, slack), zero);
    }
    return _mm_movemask_ps(split) | _mm_movemask_ps(coarsen) << 4;
  }
  // Eval::margin_below(bound, q, τ_in), four lanes, single precision.
  __m128 margin_below(__m128 bound, const __m128 c[3], __m128 r) const {
    const __m128 e = _mm_mul_ps(bound, scale);
    const __m128 D = _mm_sub_ps(_mm_xor_ps(c[2], sign), r);
    const __m128 X = _mm_add_ps(abs(c[0]), r), Y = _mm_add_ps(abs(c[1]), r);
    const __m128 l = _mm_sqrt_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(D, D), _mm_mul_ps(X, X)), _mm_mul_ps(Y, Y)));
    const __m128 ek = _mm_mul_ps(e, K);
    const __m128 cq = _mm_sub_ps(_mm_mul_ps(tau_in, _mm_mul_ps(D, D)), _mm_mul_ps(ek, l));
    const __m128 p = _mm_add_ps(_mm_mul_ps(_mm_add_ps(tau_in, tau_in), D), ek);
    const __m128 disc = _mm_max_ps(zero, _mm_sub_ps(_mm_mul_ps(p, p), _mm_mul_ps(_mm_set1_ps(4.0f), _mm_mul_ps(tau_in, cq))));
    __m128 m = _mm_div_ps(_mm_add_ps(cq, cq), _mm_add_ps(p, _mm_sqrt_ps(disc)));
    m = _mm_and_ps(m, _mm_and_ps(_mm_cmpgt_ps(cq, zero), _mm_cmpgt_ps(D, zero)));  // else 0
    const __m128 none = _mm_cmple_ps(e, zero);                                      // no error: never splits
    return _mm_or_ps(_mm_andnot_ps(none, m), _mm_and_ps(none, inf));
  }
  // Eval::margin_above(bound, q, τ(1 − h)_in), four lanes, single precision.
  __m128 margin_above(__m128 bound, const __m128 c[3], __m128 r) const {
    const __m128 e = _mm_mul_ps(bound, scale);
    const __m128 D = _mm_sub_ps(_mm_xor_ps(c[2], sign), r);
    const __m128 cap = _mm_mul_ps(_mm_set1_ps(0.5f), D), far = _mm_add_ps(D, cap);
    const __m128 tx = _mm_min_ps(tanx, _mm_div_ps(_mm_max_ps(zero, _mm_sub_ps(_mm_add_ps(abs(c[0]), r), cap)), far));
    const __m128 ty = _mm_min_ps(tany, _mm_div_ps(_mm_max_ps(zero, _mm_sub_ps(_mm_add_ps(abs(c[1]), r), cap)), far));
    const __m128 S = _mm_sqrt_ps(_mm_add_ps(_mm_add_ps(one, _mm_mul_ps(tx, tx)), _mm_mul_ps(ty, ty)));
    __m128 m = _mm_sub_ps(_mm_div_ps(_mm_mul_ps(_mm_mul_ps(e, K), S), low_in), D);
    m = _mm_min_ps(_mm_max_ps(m, zero), cap);
    return _mm_and_ps(m, _mm_and_ps(_mm_cmpgt_ps(e, zero), _mm_cmpgt_ps(D, zero)));  // else 0
  }
  // Eval::plane_distance(q, grow) with rg given, four lanes.
  __m128 plane_distance(const __m128 c[3], __m128 rg) const {
    if (!frustum) return inf;
    __m128 m = inf;
    for (int p = 0; p < 5; ++p) {
      const __m128 d = _mm_add_ps(
          _mm_add_ps(_mm_add_ps(_mm_mul_ps(plane[p][0], c[0]), _mm_mul_ps(plane[p][1], c[1])), _mm_mul_ps(plane[p][2], c[2])),
          plane[p][3]);
      m = _mm_min_ps(m, _mm_add_ps(d, rg));
    }
    return m;
  }
  // Eval::cone_distance, four lanes (NaN where the test cannot be true).
  __m128 cone_distance(const __m128 axis[3], __m128 cs, __m128 sn, const __m128 c[3], __m128 rg) const {
    __m128 al, dist, dot;
    cone_terms(axis, c, &al, &dist, &dot);
    const __m128 opn = _mm_add_ps(one, sn);
    const __m128 d = _mm_div_ps(_mm_sub_ps(_mm_div_ps(dot, al), _mm_add_ps(_mm_mul_ps(sn, dist), _mm_mul_ps(rg, opn))), opn);
    const __m128 valid = _mm_and_ps(_mm_cmpgt_ps(cs, cmin), _mm_cmpgt_ps(al, zero));
    return _mm_or_ps(_mm_and_ps(valid, d), _mm_andnot_ps(valid, _mm_set1_ps(std::numeric_limits<float>::quiet_NaN())));
  }
};
#endif

inline bool culled(const NodeView& v) { return v.outside_frustum || v.back_facing; }

void finish_stats(const InstanceData& s, SelectStats& st, uint64_t refused_before) {
  st.refused_foldovers = uint32_t(s.counters.refused_foldovers - refused_before);
  st.front_nodes = uint32_t(s.front.size());
  st.faces = s.face_count;
}

// An upper bound of ‖ΔL‖₂, ΔL the change of the 3×3 part of view·model from `p` to `m`
// (column-major 4×4), frob2 its squared Frobenius norm: the square root of the largest
// eigenvalue of ΔLᵀΔL (closed form for symmetric 3×3), raised by a relative 1e-6 for
// rounding, and never above the Frobenius norm. For a rotation step the spectral norm is
// the Frobenius norm over √2, so the motion bound of a turning view grows √2 slower.
double spectral_norm_bound(const float* m, const float* p, double frob2) {
  double d[3][3];  // d[c][r]
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) d[c][r] = double(m[4 * c + r]) - p[4 * c + r];
  double a[3][3];  // ΔLᵀΔL
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a[i][j] = d[i][0] * d[j][0] + d[i][1] * d[j][1] + d[i][2] * d[j][2];
  const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
  double top;
  if (off == 0) {
    top = std::max({a[0][0], a[1][1], a[2][2]});
  } else {
    const double q = (a[0][0] + a[1][1] + a[2][2]) / 3;
    const double p2 = (a[0][0] - q) * (a[0][0] - q) + (a[1][1] - q) * (a[1][1] - q) + (a[2][2] - q) * (a[2][2] - q) + 2 * off;
    const double pp = std::sqrt(p2 / 6);
    double b[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) b[i][j] = (a[i][j] - (i == j ? q : 0)) / pp;
    const double det = b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1]) - b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0]) +
                       b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0]);
    const double phi = std::acos(std::clamp(det / 2, -1.0, 1.0)) / 3;
    top = q + 2 * pp * std::cos(phi);
  }
  const double bound = std::sqrt(std::max(0.0, top) * (1 + 1e-6) + 1e-12 * frob2);
  return std::min(bound, std::sqrt(frob2) * (1 + 1e-12));
}

// Accumulates the camera motion since the previous select() (InstanceData::motion_*);
// false when skipping cannot be used this call. A changed key (projection, viewport,
// transform, options) restarts the accumulation and forgets every settled node.
bool update_motion(InstanceData& s, const Eval& ev, const Camera& cam, const SelectOptions& o, bool* restarted) {
  *restarted = false;
  float key[40] = {};
  std::memcpy(key, cam.projection, sizeof cam.projection);
  std::memcpy(key + 16, s.model, sizeof s.model);
  key[32] = cam.viewport_width;
  key[33] = cam.viewport_height;
  key[34] = o.tau_pixels;
  key[35] = o.hysteresis;
  key[36] = float(int(o.frustum_cull) | int(o.backface_cull) << 1 | int(o.prevent_foldovers) << 2);
  // The bound needs L (view·model, 3×3) to be a similarity: s·R, R orthogonal.
  const float* m = ev.mv;
  double col[3][3], s2 = 0;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) col[c][r] = m[4 * c + r];
  auto dot = [&](int i, int j) { return col[i][0] * col[j][0] + col[i][1] * col[j][1] + col[i][2] * col[j][2]; };
  s2 = dot(0, 0);
  const double tol = 1e-5 * s2;
  const bool similar = s2 > 0 && std::fabs(dot(1, 1) - s2) <= tol && std::fabs(dot(2, 2) - s2) <= tol &&
                       std::fabs(dot(0, 1)) <= tol && std::fabs(dot(0, 2)) <= tol && std::fabs(dot(1, 2)) <= tol &&
                       m[3] == 0 && m[7] == 0 && m[11] == 0 && m[15] == 1;
  if (!similar) {
    s.motion_valid = false;
    return false;
  }
  if (!s.motion_valid || std::memcmp(key, s.motion_key, sizeof key) != 0) {
    std::memcpy(s.motion_key, key, sizeof key);
    std::memcpy(s.motion_mv, m, sizeof s.motion_mv);
    s.motion_a = s.motion_b = s.motion_e = 0;
    for (auto& k : s.skip) k.until = k.until_eye = -std::numeric_limits<double>::infinity();
    s.motion_valid = true;
    *restarted = true;
    return true;
  }
  const float* p = s.motion_mv;
  const float* c0 = s.motion_c0;
  double dl2 = 0, db[3], eye_now[3], eye_then[3];
  for (int r = 0; r < 3; ++r) {
    db[r] = double(m[12 + r]) - p[12 + r];
    for (int c = 0; c < 3; ++c) {
      const double d = double(m[4 * c + r]) - p[4 * c + r];
      dl2 += d * d;
      db[r] += d * c0[c];
    }
  }
  // Eye in model space: −L⁻¹t = −Lᵀt / s².
  for (int c = 0; c < 3; ++c) {
    eye_now[c] = -(double(m[4 * c]) * m[12] + double(m[4 * c + 1]) * m[13] + double(m[4 * c + 2]) * m[14]) / s2;
    eye_then[c] = -(double(p[4 * c]) * p[12] + double(p[4 * c + 1]) * p[13] + double(p[4 * c + 2]) * p[14]) /
                  (double(p[0]) * p[0] + double(p[1]) * p[1] + double(p[2]) * p[2]);
  }
  const double de[3] = {eye_now[0] - eye_then[0], eye_now[1] - eye_then[1], eye_now[2] - eye_then[2]};
  s.motion_a += spectral_norm_bound(m, p, dl2);
  s.motion_b += std::sqrt(db[0] * db[0] + db[1] * db[1] + db[2] * db[2]);
  s.motion_e += std::sqrt(s2) * std::sqrt(de[0] * de[0] + de[1] * de[1] + de[2] * de[2]);
  std::memcpy(s.motion_mv, m, sizeof s.motion_mv);
  return true;
}

}  // namespace

namespace {

// A split of select() or select_budget(), or of a fold repair: made whatever it does to the
// faces around (a refused split would leave the node's whole patch coarse); with
// `prevent`, a child left with a face turned against its original is logged for
// repair_folds.
bool split_logged(InstanceData& s, uint32_t n, bool prevent) noexcept {
  if (!op_split(s, n, false)) return false;
  if (prevent) {
    s.counters.foldover_checks++;
    for (int k = 0; k < 2; ++k) {
      const uint32_t c = s.h->children[2 * size_t(n) + k];
      if (turned_face_at(s, c) != kNone) s.fold_log.push_back(c);
    }
  }
  return true;
}

// Fold repairs after a selection's splits: a logged node still in the front with a turned
// face has the face's coarsest interior corner split (unconditionally, its children logged
// in turn) until no face around it is turned. Each such split refines toward the original
// mesh, whose faces face their own way, so this ends (at the latest at the leaves).
// Returns the splits made; empties the log.
uint32_t repair_folds(InstanceData& s, bool prevent) noexcept {
  uint32_t forced = 0;
  for (size_t li = 0; li < s.fold_log.size(); ++li) {
    const uint32_t y = s.fold_log[li];
    uint32_t f;
    while (in_front(s, y) && (f = turned_face_at(s, y)) != kNone) {
      const uint32_t m = coarsest_corner(s, f);
      if (m == kNone || !split_logged(s, m, prevent)) break;
      ++forced;
    }
  }
  s.fold_log.clear();
  return forced;
}

}  // namespace

int Instance::check_selection_cache() const noexcept {
  const InstanceData& s = *d_;
  if (s.slider) return -1;  // the slider layout leaves finfo to ensure_general()
  int bad = 0;
  for (uint32_t i = 0; i < s.front.size(); ++i) {
    const InstanceData::FrontInfo want = front_info(s, s.front[i]);
    if (std::memcmp(&want, &s.finfo[i], sizeof want) != 0) ++bad;
  }
  return bad;
}

NodeView Instance::view_of(const Camera& camera, NodeId n, const SelectOptions& options) const noexcept {
  if (n.value >= d_->h->N) return NodeView{};
  return Eval(*d_, camera, options).node(n.value, 0);
}

SelectStats Instance::select(const Camera& camera, const SelectOptions& o) noexcept {
  InstanceData& s = *d_;
  // Leaving the slider layout refills finfo in a new slot order and resets the stamps.
  const bool layout_switch = s.slider;
  ensure_general(s);
  // Refusals are remembered only while no position override is set: an override of a node
  // outside the cut moves where a split or collapse would draw it without stamping.
  const bool remember = o.prevent_foldovers && s.ovr_nodes.empty();
  const bool remember_collapses = collapse_memory(s, layout_switch) && remember;
  uint32_t serial_seen = s.op_serial;
  // After an operation: the stamps were reset if the serial wrapped (forget_refusals).
  auto after_op = [&]() {
    if (s.op_serial < serial_seen) clear_collapse_keys(s);
    serial_seen = s.op_serial;
  };
  s.fold_log.clear();
  const HierarchyData& h = *s.h;
  const Eval ev(s, camera, o);
  const float tau = o.tau_pixels, low = o.tau_pixels * (1 - o.hysteresis), grow = o.hysteresis;
  SelectStats st;
  const uint64_t refused = s.counters.refused_foldovers;
  uint64_t budget = 4 * uint64_t(h.N) + 16;  // safety: one pass makes at most ~N operations
  if (s.finfo_grow != grow) {  // the cached widened cones are for another hysteresis
    s.finfo_grow = grow;
    for (uint32_t i = 0; i < s.front.size(); ++i) fill_front_info(s, i);
  }
  const bool backface = o.backface_cull;
  // Skipping settled nodes: a node is settled when its split test and its parent's
  // collapse test both fail with margins; it is tested again once the motion bound
  // accumulated since then reaches the smaller margin (less a relative allowance for
  // rounding), so every test it skips would have failed too and the pass is unchanged.
  // Amortized (SelectOptions::visit_fraction < 1): this call visits the slots from the
  // instance's cursor on, about that fraction of the front, and the next call goes on from
  // where it stopped (Hoppe 1997 §5); settled-node skipping is not used then.
  const bool amortized = o.visit_fraction > 0 && o.visit_fraction < 1;
  size_t stop = std::numeric_limits<size_t>::max();
  if (amortized) {
    const size_t n = s.front.size();
    const size_t from = s.visit_cursor < n ? s.visit_cursor : 0;
    stop = from + std::max<size_t>(1, size_t(std::ceil(double(o.visit_fraction) * double(n))));
    s.visit_cursor = uint32_t(from);
  }
  // SelectOptions::auto_skip: skip while it pays (≥ 80% of the front skipped by a skipping
  // call that followed another), else full passes with a probe after kAutoProbe calls, each
  // failed probe doubling the wait up to 8 × kAutoProbe (a probe costs about one call's worth
  // on a fast camera): two skipping calls, the first of which (its records stale or just
  // restarted) is not judged.
  // Settled records stay sound through full passes: the motion bound of the next skipping
  // call spans the whole step since the last one it accumulated, and the answers depend on
  // where the camera is, not on the path.
  constexpr uint32_t kAutoProbe = InstanceData::kAutoProbe;
  const bool auto_mode = !o.skip_settled && o.auto_skip && !amortized;
  const bool want_skip =
      o.skip_settled || (auto_mode && (s.auto_skipping || s.auto_full_calls + 1 >= s.auto_probe_every));
  bool restarted = false;
  const bool track = !amortized && want_skip && update_motion(s, ev, camera, o, &restarted);
  const double ma = s.motion_a, mb = s.motion_b, me = s.motion_e;
  const float tau_in = tau * (1 - 1e-4f), low_in = low * (1 + 1e-4f);
  const float rounding = 2e-5f * (std::fabs(ev.mv[12]) + std::fabs(ev.mv[13]) + std::fabs(ev.mv[14]) +
                                  ev.scale * (std::fabs(s.motion_c0[0]) + std::fabs(s.motion_c0[1]) +
                                              std::fabs(s.motion_c0[2])));
  constexpr double kNever = -std::numeric_limits<double>::infinity();
  // A settled node's margins (of its centres' motion, of the eye's) made into the motion
  // totals at which it is tested again, less a relative allowance for rounding.
  auto settle = [&](InstanceData::Settled& k, float margin, float margin_eye) {
    const float allowance = rounding + 2e-5f * ev.scale * k.rho;
    const float m = 0.99f * margin - allowance, m_eye = 0.99f * margin_eye - allowance;
    const bool ok = m > 0 && m_eye > 0;
    k.until = ok ? ma * k.rho + mb + double(m) : kNever;
    k.until_eye = ok ? (m_eye < kInf ? me + double(m_eye) : std::numeric_limits<double>::infinity()) : kNever;
  };
#if defined(__SSE2__)
  const bool screen = !track && o.screen_full_pass;
  const bool screen_track = track && o.screen_full_pass;
  const Screen sc(ev, tau, low, grow);
  // Skipping with the screen: the last group of up to four slots due for a test, its
  // flags, the next lane to look at and the slot after it (valid until an operation).
  // Slots before g_counted were gathered before (a group an operation cut short is gathered
  // again from its slot): their skips are counted once.
  size_t g_slot[4] = {0, 0, 0, 0}, g_end = 0, g_counted = 0;
  unsigned g_bits = 0, g_count = 0, g_next = 0;
#else
  constexpr bool screen = false;
#endif
  // After an operation of the pass: its counter, the budget, and the screen's gathered group
  // (the operation moved front slots).
  auto acted = [&](uint32_t& count) {
    after_op();
    ++count;
    --budget;
#if defined(__SSE2__)
    g_count = g_next = 0;
#endif
  };
  size_t i = amortized ? s.visit_cursor : 0;
  while (i < std::min(stop, s.front.size()) && budget > 0) {
    // Which exact tests the slot needs: both, unless the screen showed one cannot pass.
    bool test_split = true, test_coarsen = true;
#if defined(__SSE2__)
    if (screen) {  // pass over quiet slots by blocks of four; the scalar tests start at the first flagged one
      const size_t end = std::min(stop, s.front.size());
      const size_t from = i;
      unsigned bits = 0;
      while (i < end) {
        const size_t b = i & ~size_t(3);
        unsigned lanes = (0xFu << (i - b)) & 0xFu;  // slots i.. of the block
        if (end - b < 4) lanes &= (1u << (end - b)) - 1;
        // A last block reaching past the front is not screened: its slots run the exact tests.
        bits = (b + 4 <= s.front.size() ? unsigned(sc.flags(&s.finfo[b])) : 0xFFu) & (lanes | lanes << 4);
        if (bits) {
          const unsigned lane = unsigned(__builtin_ctz(bits | bits >> 4));
          test_split = (bits >> lane & 1) != 0;
          test_coarsen = (bits >> (4 + lane) & 1) != 0;
          i = b + lane;
          break;
        }
        i = std::min(end, b + 4);
      }
      st.screened += uint32_t(i - from);
      if (i >= end) break;
    }
#endif
#if defined(__SSE2__)
    if (screen_track) {
      // The slots due for a test, four at a time: the screen's flags and margins settle the
      // lanes it clears; the scalar tests (both) run at the flagged ones, in slot order.
      bool found = false;
      for (;;) {
        if (g_count) {
          unsigned lane = g_next;
          while (lane < g_count && !(g_bits >> lane & 0x11u)) ++lane;
          if (lane < g_count) {
            i = g_slot[lane];
            g_next = lane + 1;
            found = true;
            break;
          }
          g_count = g_next = 0;
          i = g_end;
        }
        const size_t end = s.front.size();
        if (i >= end) break;
        const InstanceData::FrontInfo* f4[4];
        unsigned k = 0;
        size_t q = i;
        for (; k < 4 && q < end; ++q) {
          const InstanceData::Settled& sk = s.skip[q];
          if (sk.until > ma * sk.rho + mb && sk.until_eye > me) {
            st.skipped += q >= g_counted;
            continue;
          }
          g_slot[k] = q;
          f4[k++] = &s.finfo[q];
        }
        g_end = q;
        g_counted = std::max(g_counted, q);
        if (!k) {
          i = q;
          continue;
        }
        for (unsigned j = k; j < 4; ++j) f4[j] = f4[0];  // repeated lanes, masked off
        const unsigned lanes = (1u << k) - 1;
        __m128 margins, margins_eye;
        g_bits = unsigned(sc.flags<true>(f4, &margins, &margins_eye)) & (lanes | lanes << 4);
        alignas(16) float mg[4], mge[4];
        _mm_store_ps(mg, margins);
        _mm_store_ps(mge, margins_eye);
        for (unsigned j = 0; j < k; ++j) {
          if (g_bits >> j & 0x11u) continue;  // flagged: the scalar tests set its margins
          settle(s.skip[g_slot[j]], mg[j], mge[j]);
        }
        g_count = k;
        g_next = 0;
      }
      if (!found) break;
    } else
#endif
    if (track) {
      const InstanceData::Settled& k = s.skip[i];
      if (k.until > ma * k.rho + mb && k.until_eye > me) {
        st.skipped++;
        ++i;
        continue;
      }
    }
    // Everything but the operations reads s.finfo[i] (the node's and its parent's sphere,
    // error and cone) in sequence; the hierarchy is read only to operate.
    const uint32_t n = s.front[i];
    const InstanceData::FrontInfo& f = s.finfo[i];
    // The node's sphere, error bound, cone axis, cosine and sine (FrontInfo's order).
    const float* own = f.sphere;
    bool settled = true;
    float margin = kInf, margin_eye = kInf;  // of the centres' motion, of the eye's
    if (n >= h.L && test_split) {
      const Eval::Sphere q = ev.sphere_of(own);
      const bool big = ev.error_of(own[4], q) > tau;
      if (big && !ev.outside(q, 0) && !(backface && ev.cone_away(own + 5, own[8], own[9], q.c, q.r))) {
        settled = false;
        // Never refused (see "Fold-overs" above): a turned face it leaves is logged.
        if (split_logged(s, n, o.prevent_foldovers)) {
          acted(st.splits);
          continue;
        }
      } else if (track) {
        // Not split: small enough, or culled (then any one culling test that holds).
        if (!big) {
          margin = ev.margin_below(own[4], q, tau_in);
        } else {  // culled by a plane if one holds, else by the cone
          margin = std::max(0.0f, -ev.plane_distance(q, 0));
          if (!(margin > 0) && backface) {
            const float c = ev.cone_distance(own + 5, own[8], own[9], q.c, q.r);
            margin = kInf;
            margin_eye = c > 0 ? c : 0.0f;
          }
        }
      }
    }
    if (f.parent != kNone && test_coarsen) {
      const Eval::Sphere q = ev.sphere_of(f.psphere);
      const bool coarsen = ev.error_of(f.perror, q) < low || ev.outside(q, grow) ||
                           (backface && ev.cone_away(f.paxis, f.pcos, f.psin, q.c, q.r * (1 + grow)));
      if (coarsen) {
        settled = false;
        const uint32_t parent = f.parent, sibling = f.sibling;
        if (in_front(s, sibling)) {
          const uint32_t key = remember_collapses ? std::max(s.nbr_stamp[n], s.nbr_stamp[sibling]) : 0;
          if (remember_collapses && s.collapse_key[parent] == key) {
            s.counters.refused_foldovers++;  // refused before, and nothing around either child changed since
            s.counters.remembered_refusals++;
          } else {
            const uint64_t refused_before = s.counters.refused_foldovers;
            s.pass_cursor = i;  // the sibling's slot may be a visited one (front_remove)
            const bool made = op_collapse(s, parent, o.prevent_foldovers);
            i = s.pass_cursor;
            s.pass_cursor = SIZE_MAX;
            if (made) {
              acted(st.collapses);
              continue;
            }
            if (remember_collapses && s.counters.refused_foldovers != refused_before) {
              s.collapse_key[parent] = key;
              s.collapse_keys_set = true;
            }
          }
        }
      } else if (track && settled && margin > 0 && margin_eye > 0) {
        // Not collapsed: every coarsening test fails, each with its margin.
        margin = std::min(margin, ev.margin_above(f.perror, q, low_in));
        margin = std::min(margin, ev.plane_distance(q, grow));
        if (backface) {
          const float c = ev.cone_distance(f.paxis, f.pcos, f.psin, q.c, q.r * (1 + grow));
          if (c == c) margin_eye = std::min(margin_eye, -c);
        }
      }
    }
    if (track) {
      InstanceData::Settled& k = s.skip[i];
      if (settled) settle(k, margin, margin_eye);
      else k.until = k.until_eye = kNever;
    }
    ++i;
  }
  if (amortized) s.visit_cursor = uint32_t(i < s.front.size() ? i : 0);
  if (const uint32_t forced = repair_folds(s, o.prevent_foldovers)) {
    after_op();
    st.splits += forced;
    st.forced_splits += forced;
  }
  s.collapse_version = cut_version(s);  // the keys stay valid through this pass's own operations
  finish_stats(s, st, refused);
  if (auto_mode) {
    if (track) {
      const bool judged = s.auto_prev_skipped && !restarted;
      s.auto_skipping = !judged || uint64_t(st.skipped) * 5 >= uint64_t(st.front_nodes) * 4;
      if (judged) s.auto_probe_every = s.auto_skipping ? kAutoProbe : std::min(2 * s.auto_probe_every, 8 * kAutoProbe);
      s.auto_full_calls = 0;
    } else {
      s.auto_skipping = false;
      ++s.auto_full_calls;
    }
    s.auto_prev_skipped = track;
  }
  return st;
}

SelectStats Instance::select_budget(const Camera& camera, uint32_t max_faces, const SelectOptions& o) noexcept {
  InstanceData& s = *d_;
  ensure_general(s);
  const HierarchyData& h = *s.h;
  const Eval ev(s, camera, o);
  SelectStats st;
  const uint64_t refused = s.counters.refused_foldovers;
  auto priority = [&](uint32_t n) {
    const NodeView v = ev.node(n, 0);
    return culled(v) ? 0.0f : v.error_pixels;
  };
  auto& split_heap = s.heap_a;    // max-heap on error
  auto& merge_heap = s.heap_b;    // min-heap on error (stored negated)
  split_heap.clear();
  merge_heap.clear();
  auto push_split = [&](uint32_t n) {
    if (n < h.L || split_heap.size() == split_heap.capacity()) return;
    split_heap.emplace_back(priority(n), n);
    std::push_heap(split_heap.begin(), split_heap.end());
  };
  auto mergeable = [&](uint32_t p) {
    return p != kNone && !s.applied[p] && in_front(s, h.children[2 * size_t(p)]) &&
           in_front(s, h.children[2 * size_t(p) + 1]);
  };
  auto push_merge = [&](uint32_t p) {
    if (!mergeable(p) || merge_heap.size() == merge_heap.capacity()) return;
    merge_heap.emplace_back(-priority(p), p);
    std::push_heap(merge_heap.begin(), merge_heap.end());
  };
  for (uint32_t n : s.front) {
    push_split(n);
    const uint32_t p = h.parent[n];
    if (p != kNone && h.children[2 * size_t(p)] == n) push_merge(p);
  }
  auto clean = [&]() {
    while (!split_heap.empty() && !in_front(s, split_heap.front().second)) {
      std::pop_heap(split_heap.begin(), split_heap.end());
      split_heap.pop_back();
    }
    while (!merge_heap.empty() && !mergeable(merge_heap.front().second)) {
      std::pop_heap(merge_heap.begin(), merge_heap.end());
      merge_heap.pop_back();
    }
  };
  auto pop = [](auto& heap) {
    std::pop_heap(heap.begin(), heap.end());
    auto top = heap.back();
    heap.pop_back();
    return top;
  };
  auto do_merge = [&]() {
    const uint32_t p = pop(merge_heap).second;
    if (op_collapse(s, p, o.prevent_foldovers)) {
      st.collapses++;
      push_split(p);
      push_merge(h.parent[p]);
    }
  };
  s.fold_log.clear();
  auto do_split = [&](uint32_t n) {
    if (split_logged(s, n, o.prevent_foldovers)) {
      st.splits++;
      push_split(h.children[2 * size_t(n)]);
      push_split(h.children[2 * size_t(n) + 1]);
      push_merge(n);
    }
  };
  uint64_t guard = 4 * uint64_t(h.N) + 16;
  while (guard-- > 0) {
    clean();
    if (s.face_count > max_faces) {
      if (merge_heap.empty()) break;
      do_merge();
      continue;
    }
    if (split_heap.empty()) break;
    const auto top = split_heap.front();
    if (top.first <= 0) break;  // nothing visible with error left
    if (uint64_t(s.face_count) + h.added_count(top.second) <= max_faces) {
      pop(split_heap);
      do_split(top.second);
      continue;
    }
    if (!merge_heap.empty() && -merge_heap.front().first < top.first) {
      do_merge();
      continue;
    }
    break;
  }
  // Fill: smaller splits that still fit.
  while (guard-- > 0) {
    clean();
    if (split_heap.empty()) break;
    const auto top = pop(split_heap);
    if (top.first <= 0) break;
    if (uint64_t(s.face_count) + h.added_count(top.second) <= max_faces) do_split(top.second);
  }
  // Fold repairs may pass the budget: merges (checked) bring the cut back under it.
  const uint32_t forced = repair_folds(s, o.prevent_foldovers);
  st.splits += forced;
  st.forced_splits += forced;
  while (s.face_count > max_faces && guard-- > 0) {
    clean();
    if (merge_heap.empty()) break;
    do_merge();
  }
  finish_stats(s, st, refused);
  return st;
}

std::span<const float> Instance::geomorph(const Camera& camera, const SelectOptions& o) noexcept {
  InstanceData& s = *d_;
  const HierarchyData& h = *s.h;
  const Eval ev(s, camera, o);
  const float tau = o.tau_pixels, band = std::max(o.hysteresis, 1e-3f) * o.tau_pixels;
  uint32_t last_parent = kNone;
  float last_t = 1;
  for (uint32_t v = 0; v < s.vertex_count; ++v) {
    const uint32_t n = s.slot_node[v], p = h.parent[n];
    float* m = &s.morph[4 * size_t(v)];
    const float* pos = node_position(s, p == kNone ? n : p);
    m[0] = pos[0], m[1] = pos[1], m[2] = pos[2];
    if (p == kNone) {
      m[3] = 1;
      continue;
    }
    if (p != last_parent) {  // vertices of one node are often adjacent slots
      last_parent = p;
      last_t = std::clamp((ev.node(p, 0).error_pixels - tau) / band, 0.0f, 1.0f);
    }
    m[3] = last_t;
  }
  return std::span<const float>(s.morph.data(), 4 * size_t(s.vertex_count));
}

SelectStats Instance::set_lod_position(uint32_t k) noexcept {
  InstanceData& s = *d_;
  const HierarchyData& h = *s.h;
  const uint32_t I = uint32_t(h.order.size());
  k = std::min(k, I);
  SelectStats st;
  const uint64_t refused = s.counters.refused_foldovers;
  if (h.pt.built()) {
    slider_set_position(s, k, st);
    finish_stats(s, st, refused);
    return st;
  }
  const uint64_t splits0 = s.counters.splits, collapses0 = s.counters.collapses;
  if (!s.is_position) {
    // Back to a position cut: undo applied nodes late in the order (latest first, so each
    // is in the front when split), then apply the early ones (earliest first).
    for (uint32_t i = I; i-- > k;)
      if (s.applied[h.order[i]]) op_split(s, h.order[i], false);
    for (uint32_t i = 0; i < k; ++i)
      if (!s.applied[h.order[i]]) op_collapse(s, h.order[i], false);
    s.is_position = true;
    s.position = k;
  } else {
    while (s.position < k)
      if (!op_collapse(s, h.order[s.position], false)) break;
    while (s.position > k)
      if (!op_split(s, h.order[s.position - 1], false)) break;
  }
  st.splits = uint32_t(s.counters.splits - splits0);
  st.collapses = uint32_t(s.counters.collapses - collapses0);
  finish_stats(s, st, refused);
  return st;
}

}  // namespace semisimp::runtime
