// quadric.h — internal to the authoring library: the error quadrics of Garland & Heckbert
// 1997 ("Surface Simplification Using Quadric Error Metrics", SIGGRAPH 97) and the
// memory-efficient attribute quadrics of Hoppe 1999 ("New Quadric Metric for Simplifying
// Meshes with Appearance Attributes", IEEE Visualization 99), plus the robust placement
// that minimises them over an edge.
//
// A Quadric is Q(x) = xᵀAx + 2bᵀx + c with A symmetric 3x3, stored as the 10 doubles
// (a00 a01 a02 a11 a12 a22 b0 b1 b2 c). Plane quadrics are area weighted, so Q has units of
// area × length²; they are built in coordinates centred on the model (see the builder)
// because c = Σ w d² loses all precision far from the origin.
#pragma once

#include <algorithm>
#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace semisimp::detail {

struct Quadric {
  double a00 = 0, a01 = 0, a02 = 0, a11 = 0, a12 = 0, a22 = 0;
  double b0 = 0, b1 = 0, b2 = 0, c = 0;

  /// The squared distance to the plane n·x + d = 0 (n unit), times `w`.
  static Quadric plane(const double n[3], double d, double w) {
    Quadric q;
    q.a00 = w * n[0] * n[0], q.a01 = w * n[0] * n[1], q.a02 = w * n[0] * n[2];
    q.a11 = w * n[1] * n[1], q.a12 = w * n[1] * n[2], q.a22 = w * n[2] * n[2];
    q.b0 = w * d * n[0], q.b1 = w * d * n[1], q.b2 = w * d * n[2];
    q.c = w * d * d;
    return q;
  }

  Quadric& operator+=(const Quadric& o) {
    a00 += o.a00, a01 += o.a01, a02 += o.a02, a11 += o.a11, a12 += o.a12, a22 += o.a22;
    b0 += o.b0, b1 += o.b1, b2 += o.b2, c += o.c;
    return *this;
  }
  Quadric& operator-=(const Quadric& o) {
    a00 -= o.a00, a01 -= o.a01, a02 -= o.a02, a11 -= o.a11, a12 -= o.a12, a22 -= o.a22;
    b0 -= o.b0, b1 -= o.b1, b2 -= o.b2, c -= o.c;
    return *this;
  }
  friend Quadric operator+(Quadric a, const Quadric& b) { return a += b; }

  double eval(const double x[3]) const {
    double ax0 = a00 * x[0] + a01 * x[1] + a02 * x[2];
    double ax1 = a01 * x[0] + a11 * x[1] + a12 * x[2];
    double ax2 = a02 * x[0] + a12 * x[1] + a22 * x[2];
    double e = x[0] * (ax0 + 2 * b0) + x[1] * (ax1 + 2 * b1) + x[2] * (ax2 + 2 * b2) + c;
    return e > 0 ? e : 0;  // cancellation can dip below zero; an error never does
  }

  double trace() const { return a00 + a11 + a22; }

  /// The same quadric for the coordinates x' = x + t (Q'(x') = Q(x' - t)).
  Quadric translated(const double t[3]) const {
    Quadric q = *this;
    double at0 = a00 * t[0] + a01 * t[1] + a02 * t[2];
    double at1 = a01 * t[0] + a11 * t[1] + a12 * t[2];
    double at2 = a02 * t[0] + a12 * t[1] + a22 * t[2];
    q.b0 = b0 - at0, q.b1 = b1 - at1, q.b2 = b2 - at2;
    q.c = c - 2 * (b0 * t[0] + b1 * t[1] + b2 * t[2]) + (t[0] * at0 + t[1] * at1 + t[2] * at2);
    return q;
  }

  /// Solves A x = -b when A is well conditioned. The test is on the determinant relative
  /// to the cube of the mean eigenvalue (trace/3): that ratio is the product of the
  /// eigenvalues over their mean cubed, so it is small exactly when the smallest eigenvalue
  /// is tiny against the others — a flat or cylindrical neighbourhood, where the minimiser
  /// is a plane or a line and any "solution" is noise.
  bool solve(double x[3], double min_ratio) const {
    double m00 = a11 * a22 - a12 * a12;
    double m01 = a02 * a12 - a01 * a22;
    double m02 = a01 * a12 - a02 * a11;
    double det = a00 * m00 + a01 * m01 + a02 * m02;
    double t = trace() / 3.0;
    if (!(t > 0) || !(std::fabs(det) > min_ratio * t * t * t)) return false;
    double m11 = a00 * a22 - a02 * a02;
    double m12 = a01 * a02 - a00 * a12;
    double m22 = a00 * a11 - a01 * a01;
    double inv = -1.0 / det;
    x[0] = inv * (m00 * b0 + m01 * b1 + m02 * b2);
    x[1] = inv * (m01 * b0 + m11 * b1 + m12 * b2);
    x[2] = inv * (m02 * b0 + m12 * b1 + m22 * b2);
    return std::isfinite(x[0]) && std::isfinite(x[1]) && std::isfinite(x[2]);
  }
};

/// q.eval(u) and q.eval(v). With SSE2 both at once, one point per lane: each lane does the
/// same IEEE operations in the same order as eval(), so the results are the same bits.
inline void eval_pair(const Quadric& q, const double u[3], const double v[3], double* eu, double* ev) {
#if defined(__SSE2__)
  const __m128d x0 = _mm_set_pd(v[0], u[0]), x1 = _mm_set_pd(v[1], u[1]), x2 = _mm_set_pd(v[2], u[2]);
  auto row = [&](double r0, double r1, double r2) {
    return _mm_add_pd(_mm_add_pd(_mm_mul_pd(_mm_set1_pd(r0), x0), _mm_mul_pd(_mm_set1_pd(r1), x1)),
                      _mm_mul_pd(_mm_set1_pd(r2), x2));
  };
  const __m128d ax0 = row(q.a00, q.a01, q.a02), ax1 = row(q.a01, q.a11, q.a12), ax2 = row(q.a02, q.a12, q.a22);
  __m128d e = _mm_add_pd(_mm_mul_pd(x0, _mm_add_pd(ax0, _mm_set1_pd(2 * q.b0))),
                         _mm_mul_pd(x1, _mm_add_pd(ax1, _mm_set1_pd(2 * q.b1))));
  e = _mm_add_pd(_mm_add_pd(e, _mm_mul_pd(x2, _mm_add_pd(ax2, _mm_set1_pd(2 * q.b2)))), _mm_set1_pd(q.c));
  e = _mm_and_pd(_mm_cmpgt_pd(e, _mm_setzero_pd()), e);  // e > 0 ? e : 0, as eval()
  _mm_storel_pd(eu, e);
  _mm_storeh_pd(ev, e);
#else
  *eu = q.eval(u), *ev = q.eval(v);
#endif
}

/// x[k] = nearbyint(x[k] / grid) * grid for k < 3, bit for bit, without the three divisions
/// and library calls: grid is a power of two, so dividing by it is exactly multiplying by
/// its reciprocal (when that is a normal number), and adding and subtracting 2^52 rounds a
/// magnitude below 2^52 to an integer in the current rounding mode, as nearbyint does
/// (larger magnitudes are integers already; copysign keeps the sign of -0 results).
///
/// Grid holds the step with its reciprocal and the normality test, made once per build: the
/// division and the two tests cost more than the rest of the rounding, and place() rounds
/// several million times per large build.
struct Grid {
  double step = 0, inv = 0;
  bool fast = false;  // step and inv both normal: multiplying by inv divides exactly
  Grid() = default;
  explicit Grid(double s) : step(s), inv(1.0 / s), fast(std::isnormal(s) && std::isnormal(1.0 / s)) {}
};

inline void round_to_grid(double x[3], const Grid& g) {
  const double grid = g.step, inv = g.inv;
  if (!g.fast) {
    for (int k = 0; k < 3; ++k) x[k] = std::nearbyint(x[k] / grid) * grid;
    return;
  }
  constexpr double kTwo52 = 4503599627370496.0;
#if defined(__SSE2__)
  // The same operations two coordinates at a time: fabs and copysign are bit masks, the
  // test a < 2^52 a lane mask (false for NaN, which passes through as in the scalar code).
  const __m128d vinv = _mm_set1_pd(inv), vgrid = _mm_set1_pd(grid), two52 = _mm_set1_pd(kTwo52);
  const __m128d sign = _mm_set1_pd(-0.0);
  auto round2 = [&](__m128d xv) {
    __m128d y = _mm_mul_pd(xv, vinv);
    __m128d a = _mm_andnot_pd(sign, y);
    __m128d small = _mm_cmplt_pd(a, two52);
    __m128d r = _mm_or_pd(_mm_sub_pd(_mm_add_pd(a, two52), two52), _mm_and_pd(sign, y));
    y = _mm_or_pd(_mm_and_pd(small, r), _mm_andnot_pd(small, y));
    return _mm_mul_pd(y, vgrid);
  };
  _mm_storeu_pd(x, round2(_mm_loadu_pd(x)));
  _mm_store_sd(x + 2, round2(_mm_load_sd(x + 2)));
#else
  for (int k = 0; k < 3; ++k) {
    double y = x[k] * inv;
    double a = std::fabs(y);
    if (a < kTwo52) y = std::copysign((a + kTwo52) - kTwo52, y);
    x[k] = y * grid;
  }
#endif
}

inline void round_to_grid(double x[3], double grid) { round_to_grid(x, Grid(grid)); }

/// Where to put the node of a collapse of the edge (u, v) with quadric q, and its error.
/// Candidates: the minimiser of q when it is well conditioned and not absurdly far from
/// the edge, else the minimiser along the segment uv; and both endpoints. An endpoint wins
/// any near tie: keeping an original position exactly is what holds corners, and in flat
/// regions (where everything ties at zero) it keeps vertices on the input's lattice.
/// A computed point is rounded to a multiple of `grid` (a power of two far below the
/// model's size): where planes meet at an original vertex, the solve's last-bit noise
/// would otherwise leave 1e-17 where the input had exactly 0, and the exact copy made
/// later by another collapse would lose the tie against it.
inline double place(const Quadric& q, const double u[3], const double v[3], double out[3], const Grid& grid) {
  double eu, ev;
  eval_pair(q, u, v, &eu, &ev);
  double d[3] = {v[0] - u[0], v[1] - u[1], v[2] - u[2]};
  double len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  // Two errors closer than this are a tie: 1e-9 of the error of displacing the full
  // quadric weight by the edge length, i.e. a displacement of ~3e-5 edge lengths.
  double tol = 1e-9 * q.trace() * len2;

  // The choices are selects, not branches: which candidate wins is data, and a branch on
  // it mispredicts often in a function called several million times per large build.
  const bool take_v = ev < eu - tol;
  const double* end = take_v ? v : u;
  const double e_end = take_v ? ev : eu;

  double x[3];
  bool ok = q.solve(x, 1e-7);
  if (ok) {
    double m[3] = {x[0] - 0.5 * (u[0] + v[0]), x[1] - 0.5 * (u[1] + v[1]), x[2] - 0.5 * (u[2] + v[2])};
    // Beyond a few edge lengths the optimum is an artefact of near-degeneracy that the
    // conditioning test let through; the segment is the safer choice there.
    ok = m[0] * m[0] + m[1] * m[1] + m[2] * m[2] <= 16.0 * len2;
  }
  if (!ok) {
    // E(u + t d) = t² dᵀAd + 2t (Au + b)·d + Q(u), minimised over t in [0, 1].
    double ad0 = q.a00 * d[0] + q.a01 * d[1] + q.a02 * d[2];
    double ad1 = q.a01 * d[0] + q.a11 * d[1] + q.a12 * d[2];
    double ad2 = q.a02 * d[0] + q.a12 * d[1] + q.a22 * d[2];
    double dad = d[0] * ad0 + d[1] * ad1 + d[2] * ad2;
    double lin = (u[0] * ad0 + u[1] * ad1 + u[2] * ad2) + (q.b0 * d[0] + q.b1 * d[1] + q.b2 * d[2]);
    double t = dad > 0 ? std::clamp(-lin / dad, 0.0, 1.0) : 0.5;
    x[0] = u[0] + t * d[0], x[1] = u[1] + t * d[1], x[2] = u[2] + t * d[2];
  }
  round_to_grid(x, grid);
  const double ex = q.eval(x);
  const bool take_x = ex < e_end - tol;
  const double* best = take_x ? x : end;
  out[0] = best[0], out[1] = best[1], out[2] = best[2];
  return take_x ? ex : e_end;
}

#if defined(__SSE2__)
/// The body of place2: the two quadrics and the edges' endpoints already in lanes (lane 0
/// the first edge), the grid's fast rounding applicable. Always inlined: as a call, its
/// sixteen register arguments go through the stack (callgrind: +2% instructions per build).
[[gnu::always_inline]] inline void place2_lanes(__m128d a00, __m128d a01, __m128d a02, __m128d a11, __m128d a12,
                                                __m128d a22, __m128d b0, __m128d b1, __m128d b2, __m128d c, __m128d ux,
                                                __m128d uy, __m128d uz, __m128d vx, __m128d vy, __m128d vz,
                                                double out0[3], double out1[3], double* e0, double* e1,
                                                const Grid& grid) {
  using V = __m128d;
  auto sel = [](V mask, V a, V b) { return _mm_or_pd(_mm_and_pd(mask, a), _mm_andnot_pd(mask, b)); };
  auto add = [](V a, V b) { return _mm_add_pd(a, b); };
  auto sub = [](V a, V b) { return _mm_sub_pd(a, b); };
  auto mul = [](V a, V b) { return _mm_mul_pd(a, b); };
  const V zero = _mm_setzero_pd();
  const V two = _mm_set1_pd(2.0);
  const V b0x2 = mul(two, b0), b1x2 = mul(two, b1), b2x2 = mul(two, b2);
  // Quadric::eval, per lane.
  auto eval = [&](V x0, V x1, V x2) {
    V ax0 = add(add(mul(a00, x0), mul(a01, x1)), mul(a02, x2));
    V ax1 = add(add(mul(a01, x0), mul(a11, x1)), mul(a12, x2));
    V ax2 = add(add(mul(a02, x0), mul(a12, x1)), mul(a22, x2));
    V e = add(add(add(mul(x0, add(ax0, b0x2)), mul(x1, add(ax1, b1x2))), mul(x2, add(ax2, b2x2))), c);
    return _mm_and_pd(_mm_cmpgt_pd(e, zero), e);
  };
  const V eu = eval(ux, uy, uz), ev = eval(vx, vy, vz);
  const V dx = sub(vx, ux), dy = sub(vy, uy), dz = sub(vz, uz);
  const V len2 = add(add(mul(dx, dx), mul(dy, dy)), mul(dz, dz));
  const V trace = add(add(a00, a11), a22);
  const V tol = mul(mul(_mm_set1_pd(1e-9), trace), len2);
  const V take_v = _mm_cmplt_pd(ev, sub(eu, tol));
  const V endx = sel(take_v, vx, ux), endy = sel(take_v, vy, uy), endz = sel(take_v, vz, uz);
  const V e_end = sel(take_v, ev, eu);

  // Quadric::solve(x, 1e-7).
  const V m00 = sub(mul(a11, a22), mul(a12, a12));
  const V m01 = sub(mul(a02, a12), mul(a01, a22));
  const V m02 = sub(mul(a01, a12), mul(a02, a11));
  const V det = add(add(mul(a00, m00), mul(a01, m01)), mul(a02, m02));
  const V t = _mm_div_pd(trace, _mm_set1_pd(3.0));
  const V absdet = _mm_andnot_pd(_mm_set1_pd(-0.0), det);
  V ok = _mm_and_pd(_mm_cmpgt_pd(t, zero), _mm_cmpgt_pd(absdet, mul(mul(mul(_mm_set1_pd(1e-7), t), t), t)));
  const V m11 = sub(mul(a00, a22), mul(a02, a02));
  const V m12 = sub(mul(a01, a02), mul(a00, a12));
  const V m22 = sub(mul(a00, a11), mul(a01, a01));
  const V inv = _mm_div_pd(_mm_set1_pd(-1.0), det);
  V x0 = mul(inv, add(add(mul(m00, b0), mul(m01, b1)), mul(m02, b2)));
  V x1 = mul(inv, add(add(mul(m01, b0), mul(m11, b1)), mul(m12, b2)));
  V x2 = mul(inv, add(add(mul(m02, b0), mul(m12, b1)), mul(m22, b2)));
  // isfinite: |x| <= DBL_MAX (false for inf and NaN).
  const V big = _mm_set1_pd(1.7976931348623157e308), sign = _mm_set1_pd(-0.0);
  auto finite = [&](V x) { return _mm_cmple_pd(_mm_andnot_pd(sign, x), big); };
  ok = _mm_and_pd(ok, _mm_and_pd(finite(x0), _mm_and_pd(finite(x1), finite(x2))));
  const V half = _mm_set1_pd(0.5);
  const V mx = sub(x0, mul(half, add(ux, vx))), my = sub(x1, mul(half, add(uy, vy)));
  const V mz = sub(x2, mul(half, add(uz, vz)));
  ok = _mm_and_pd(ok, _mm_cmple_pd(add(add(mul(mx, mx), mul(my, my)), mul(mz, mz)), mul(_mm_set1_pd(16.0), len2)));
  if (_mm_movemask_pd(ok) != 3) {
    // The segment's best point, E(u + t d) minimised over t in [0, 1].
    const V ad0 = add(add(mul(a00, dx), mul(a01, dy)), mul(a02, dz));
    const V ad1 = add(add(mul(a01, dx), mul(a11, dy)), mul(a12, dz));
    const V ad2 = add(add(mul(a02, dx), mul(a12, dy)), mul(a22, dz));
    const V dad = add(add(mul(dx, ad0), mul(dy, ad1)), mul(dz, ad2));
    const V lin =
        add(add(add(mul(ux, ad0), mul(uy, ad1)), mul(uz, ad2)), add(add(mul(b0, dx), mul(b1, dy)), mul(b2, dz)));
    V r = _mm_div_pd(_mm_xor_pd(lin, sign), dad);  // -lin / dad
    const V one = _mm_set1_pd(1.0);
    r = sel(_mm_cmplt_pd(r, zero), zero, r);  // std::clamp(r, 0, 1) = min(max(r, 0), 1)
    r = sel(_mm_cmplt_pd(one, r), one, r);
    r = sel(_mm_cmpgt_pd(dad, zero), r, half);
    x0 = sel(ok, x0, add(ux, mul(r, dx)));
    x1 = sel(ok, x1, add(uy, mul(r, dy)));
    x2 = sel(ok, x2, add(uz, mul(r, dz)));
  }
  // round_to_grid, per lane.
  const V vinv = _mm_set1_pd(grid.inv), vgrid = _mm_set1_pd(grid.step), two52 = _mm_set1_pd(4503599627370496.0);
  auto round = [&](V xv) {
    V y = mul(xv, vinv);
    V a = _mm_andnot_pd(sign, y);
    V small = _mm_cmplt_pd(a, two52);
    V rr = _mm_or_pd(sub(add(a, two52), two52), _mm_and_pd(sign, y));
    return mul(sel(small, rr, y), vgrid);
  };
  x0 = round(x0), x1 = round(x1), x2 = round(x2);
  const V ex = eval(x0, x1, x2);
  const V take_x = _mm_cmplt_pd(ex, sub(e_end, tol));
  const V ox = sel(take_x, x0, endx), oy = sel(take_x, x1, endy), oz = sel(take_x, x2, endz);
  const V e = sel(take_x, ex, e_end);
  _mm_storel_pd(&out0[0], ox), _mm_storeh_pd(&out1[0], ox);
  _mm_storel_pd(&out0[1], oy), _mm_storeh_pd(&out1[1], oy);
  _mm_storel_pd(&out0[2], oz), _mm_storeh_pd(&out1[2], oz);
  _mm_storel_pd(e0, e), _mm_storeh_pd(e1, e);
}
#endif

/// place() for two edges at once, (q0, u0, v0) in one SSE2 lane and (q1, u1, v1) in the
/// other: out0/out1 and the returned costs *e0/*e1 are bit for bit place()'s. Each lane does
/// place()'s IEEE operations in place()'s order, and its choices (endpoint, optimum or
/// segment point) become lane masks; the solve and the segment fallback are both computed
/// and one is kept per lane. This halves the arithmetic of the queue's cost evaluations,
/// which come several to a collapse (every neighbour of the new node) and are independent.
inline void place2(const Quadric& q0, const double u0[3], const double v0[3], const Quadric& q1, const double u1[3],
                   const double v1[3], double out0[3], double out1[3], double* e0, double* e1, const Grid& grid) {
#if defined(__SSE2__)
  if (grid.fast) {
    auto set = [](double lane0, double lane1) { return _mm_set_pd(lane1, lane0); };
    place2_lanes(set(q0.a00, q1.a00), set(q0.a01, q1.a01), set(q0.a02, q1.a02), set(q0.a11, q1.a11),
                 set(q0.a12, q1.a12), set(q0.a22, q1.a22), set(q0.b0, q1.b0), set(q0.b1, q1.b1), set(q0.b2, q1.b2),
                 set(q0.c, q1.c), set(u0[0], u1[0]), set(u0[1], u1[1]), set(u0[2], u1[2]), set(v0[0], v1[0]),
                 set(v0[1], v1[1]), set(v0[2], v1[2]), out0, out1, e0, e1, grid);
    return;
  }
#endif
  *e0 = place(q0, u0, v0, out0, grid);
  *e1 = place(q1, u1, v1, out1, grid);
}

inline double place(const Quadric& q, const double u[3], const double v[3], double out[3], double grid) {
  return place(q, u, v, out, Grid(grid));
}

}  // namespace semisimp::detail
