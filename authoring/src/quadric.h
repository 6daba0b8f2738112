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
inline void round_to_grid(double x[3], double grid) {
  const double inv = 1.0 / grid;
  if (!(std::isnormal(grid) && std::isnormal(inv))) {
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

/// Where to put the node of a collapse of the edge (u, v) with quadric q, and its error.
/// Candidates: the minimiser of q when it is well conditioned and not absurdly far from
/// the edge, else the minimiser along the segment uv; and both endpoints. An endpoint wins
/// any near tie: keeping an original position exactly is what holds corners, and in flat
/// regions (where everything ties at zero) it keeps vertices on the input's lattice.
/// A computed point is rounded to a multiple of `grid` (a power of two far below the
/// model's size): where planes meet at an original vertex, the solve's last-bit noise
/// would otherwise leave 1e-17 where the input had exactly 0, and the exact copy made
/// later by another collapse would lose the tie against it.
inline double place(const Quadric& q, const double u[3], const double v[3], double out[3], double grid) {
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

}  // namespace semisimp::detail
