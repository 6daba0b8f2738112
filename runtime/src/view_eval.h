// The screen-space error and visibility tests of view-dependent selection (the formulas are
// in cut_select.cpp's head comment), shared by the per-node selection (cut_select.cpp) and
// the cluster-granular cut (cluster_cut.cpp), so both decide with the same arithmetic.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "internal.h"

namespace semisimp::runtime {
namespace view_eval_detail {

constexpr float kInf = std::numeric_limits<float>::infinity();

inline void mul(const float a[16], const float b[16], float out[16]) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) {
      float s = 0;
      for (int k = 0; k < 4; ++k) s += a[k * 4 + r] * b[c * 4 + k];
      out[c * 4 + r] = s;
    }
}

struct Eval {
  const HierarchyData* h;
  float mv[16];
  float planes[5][4];
  float K, tan_x, tan_y, scale;
  bool frustum, backface;

  Eval(const InstanceData& s, const Camera& cam, const SelectOptions& o) : Eval(s.h, s.model, cam, o) {}
  Eval(const HierarchyData* hd, const float model[16], const Camera& cam, const SelectOptions& o) : h(hd) {
    mul(cam.view, model, mv);
    const float* P = cam.projection;
    for (int i = 0; i < 4; ++i) {
      const float r0 = P[i * 4 + 0], r1 = P[i * 4 + 1], r2 = P[i * 4 + 2], r3 = P[i * 4 + 3];
      planes[0][i] = r3 + r0;
      planes[1][i] = r3 - r0;
      planes[2][i] = r3 + r1;
      planes[3][i] = r3 - r1;
      planes[4][i] = r3 + r2;
    }
    for (auto& p : planes) {
      float l = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
      if (l > 0)
        for (float& x : p) x /= l;
    }
    const float px = std::fabs(P[0]), py = std::fabs(P[5]);
    K = std::max(0.5f * cam.viewport_width * px, 0.5f * cam.viewport_height * py);
    tan_x = px > 0 ? 1.0f / px : kInf;
    tan_y = py > 0 ? 1.0f / py : kInf;
    scale = 0;
    for (int c = 0; c < 3; ++c)
      scale = std::max(scale, std::sqrt(model[c * 4] * model[c * 4] + model[c * 4 + 1] * model[c * 4 + 1] +
                                        model[c * 4 + 2] * model[c * 4 + 2]));
    frustum = o.frustum_cull;
    backface = o.backface_cull;
  }

  // The pieces of node(), separate so that select() can skip the culling tests once the
  // error alone decides (same arithmetic, so the same results bit for bit).
  struct Sphere {
    float c[3], r;
  };
  Sphere sphere(uint32_t n) const { return sphere_of(&h->spheres[4 * size_t(n)]); }
  Sphere sphere_of(const float* sp) const {
    Sphere q;
    for (int r = 0; r < 3; ++r) q.c[r] = mv[r] * sp[0] + mv[4 + r] * sp[1] + mv[8 + r] * sp[2] + mv[12 + r];
    q.r = sp[3] * scale;
    return q;
  }
  float error(uint32_t n, const Sphere& q) const { return error_of(h->error_bound[n], q); }
  float error_of(float bound, const Sphere& q) const {
    const float z = -q.c[2];
    const float zmin = z - q.r;
    const float e = bound * scale;
    if (zmin <= 0) return e > 0 ? kInf : 0;
    const float inv = 1 / zmin;  // one division: select() evaluates this twice per front node
    const float tx = std::min(tan_x, (std::fabs(q.c[0]) + q.r) * inv);
    const float ty = std::min(tan_y, (std::fabs(q.c[1]) + q.r) * inv);
    return e * K * inv * std::sqrt(1 + tx * tx + ty * ty);
  }
  // grow: relative growth of the sphere for the culling tests (hysteresis).
  bool outside(const Sphere& q, float grow) const {
    const float rg = q.r * (1 + grow);
    bool out = false;
    if (frustum)
      for (const auto& p : planes)
        if (p[0] * q.c[0] + p[1] * q.c[1] + p[2] * q.c[2] + p[3] < -rg) out = true;
    return out;
  }
  bool back_facing(uint32_t n, const Sphere& q, float grow) const {
    if (!backface) return false;
    const float* c = q.c;
    const float rg = q.r * (1 + grow);
    const float* cone = &h->cones[4 * size_t(n)];
    float cs = cone[3];
    // Hysteresis in angle too: for coarsening, the cone is widened by h · 0.5 rad, so
    // a patch near its silhouette does not flicker as the view direction wobbles.
    if (grow > 0 && cs > 0) cs = std::cos(std::min(1.5707964f, h->cone_angle[n] + 0.5f * grow));
    return cone_away(cone, cs, std::sqrt(std::max(0.0f, 1 - cs * cs)), c, rg);
  }
  // The cone test with its (widened) cosine and sine given: the same arithmetic.
  bool cone_away(const float* axis, float cs, float sn, const float* c, float rg) const {
    if (cs > 1e-6f) {
      float a[3];
      for (int i = 0; i < 3; ++i) a[i] = mv[i] * axis[0] + mv[4 + i] * axis[1] + mv[8 + i] * axis[2];
      const float al = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
      if (al > 0) {  // (a·c)/|a| ≥ sn·|c| + rg(1 + sn), without the division
        const float dist = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
        if (a[0] * c[0] + a[1] * c[1] + a[2] * c[2] >= al * (sn * dist + rg * (1 + sn))) return true;
      }
    }
    return false;
  }

  // Margins for SelectOptions::skip_settled: how far the eye-space centre may move
  // (|Δq| ≤ δ) before a test can change its answer, each by bounding the test's quantity
  // at the worst q + Δq.
  //
  // error_of(bound, q') ≤ limit for all |q' − q| ≤ δ. Without the tangent clamps (which
  // only lower it) the error is eK·|(D', X', Y')|/D'², D' = −q'_z − r, X' = |q'_x| + r,
  // Y' = |q'_y| + r; D' ≥ D − δ and |(D', X', Y')| ≤ ℓ + δ, ℓ = |(D, X, Y)|, so it holds
  // while limit·(D − δ)² ≥ eK(ℓ + δ): up to the smaller root of that quadratic.
  float margin_below(float bound, const Sphere& q, float limit) const {
    const double e = double(bound) * scale;
    if (!(e > 0)) return kInf;
    const double D = -double(q.c[2]) - q.r;
    if (D <= 0) return 0;
    const double X = std::fabs(q.c[0]) + q.r, Y = std::fabs(q.c[1]) + q.r;
    const double l = std::sqrt(D * D + X * X + Y * Y), ek = e * K, a = limit;
    const double c = a * D * D - ek * l;
    if (c <= 0) return 0;
    const double p = 2 * a * D + ek;
    return float(2 * c / (p + std::sqrt(p * p - 4 * a * c)));
  }
  // error_of(bound, q') ≥ limit for all |q' − q| ≤ δ ≤ D/2: D' ≤ D + δ and the tangents
  // are at least those of X − D/2 over D + D/2, so eK·S/(D + δ) ≥ limit suffices.
  float margin_above(float bound, const Sphere& q, float limit) const {
    const double e = double(bound) * scale;
    const double D = -double(q.c[2]) - q.r;
    if (!(e > 0) || D <= 0) return 0;
    const double cap = 0.5 * D;
    const double tx = std::min<double>(tan_x, std::max(0.0, std::fabs(q.c[0]) + q.r - cap) / (D + cap));
    const double ty = std::min<double>(tan_y, std::max(0.0, std::fabs(q.c[1]) + q.r - cap) / (D + cap));
    const double S = std::sqrt(1 + tx * tx + ty * ty);
    return float(std::clamp(e * K * S / limit - D, 0.0, cap));
  }
  // The smallest signed distance of the grown sphere inside the frustum planes: outside()
  // is true exactly when it is negative, and a plane's distance moves by at most |Δq|.
  float plane_distance(const Sphere& q, float grow) const {
    if (!frustum) return kInf;
    const float rg = q.r * (1 + grow);
    float m = kInf;
    for (const auto& p : planes) m = std::min(m, p[0] * q.c[0] + p[1] * q.c[1] + p[2] * q.c[2] + p[3] + rg);
    return m;
  }
  // cone_away's (a·c)/|a| − sn·|c| − rg(1 + sn), over (1 + sn): ≥ 0 exactly when the cone
  // faces away. For a similarity view it depends only on u = c − eye (scaled), and moves
  // by at most |Δu| (the motion_e part of the bound). NaN when the test cannot be true.
  float cone_distance(const float* axis, float cs, float sn, const float* c, float rg) const {
    if (!(cs > 1e-6f)) return std::numeric_limits<float>::quiet_NaN();
    float a[3];
    for (int i = 0; i < 3; ++i) a[i] = mv[i] * axis[0] + mv[4 + i] * axis[1] + mv[8 + i] * axis[2];
    const float al = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    if (!(al > 0)) return std::numeric_limits<float>::quiet_NaN();
    const float dist = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    return ((a[0] * c[0] + a[1] * c[1] + a[2] * c[2]) / al - (sn * dist + rg * (1 + sn))) / (1 + sn);
  }

  NodeView node(uint32_t n, float grow) const {
    NodeView v;
    const Sphere q = sphere(n);
    v.error_pixels = error(n, q);
    v.outside_frustum = outside(q, grow);
    v.back_facing = back_facing(n, q, grow);
    return v;
  }
};


}  // namespace view_eval_detail
using view_eval_detail::Eval;
using view_eval_detail::kInf;
using view_eval_detail::mul;
}  // namespace semisimp::runtime
