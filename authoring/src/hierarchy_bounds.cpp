// Per-node bounds of the simplification hierarchy: the conservative geometric error bound,
// the bounding sphere and the normal cone, computed bottom-up in one pass over the nodes
// (ids grow from children to parents, so id order is a valid bottom-up order).
//
// Error bound (Li & Watson §5.1's patches, made quantitative): under any cut, a leaf l is
// drawn at the position of its cut node c, and a point x = Σ βi li of an original face is
// drawn at x' = Σ βi c(li), so |x − x'| ≤ max_i |li − c(li)|. The bound R(p) ≥ max over the
// leaves l below p of |l − p| is propagated as
//     R(p) = max over children c of min(R(c) + |p − c|, |p − centre(c)| + radius(c)),
// both terms being upper bounds of |l − p| for l below c (triangle inequality; the sphere
// of c holds all leaves below c). error_bound(p) = max(R(p), error_bound(children)) makes it
// monotone up the tree without losing conservativeness. Values are rounded up when stored
// as float so the stored bound is never below the exact one.
//
// Sphere: the smallest sphere holding both children's spheres (exact for two spheres), then
// grown to hold p. Cone: leaves take the normals of their non-degenerate incident faces
// (axis = normalised sum, half-angle = widest normal from it); a parent takes the smallest
// cone holding its children's cones (exact for two cones about a great-circle arc), or the
// full sphere of directions (cos = -1) when that exceeds a hemisphere and a half.
#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "semisimp/authoring.h"
#include "simplify_memory.h"

namespace semisimp {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Sphere {
  double c[3];
  double r;
};

double dist(const double a[3], const double b[3]) {
  double d0 = a[0] - b[0], d1 = a[1] - b[1], d2 = a[2] - b[2];
  return std::sqrt(d0 * d0 + d1 * d1 + d2 * d2);
}

Sphere merge(const Sphere& a, const Sphere& b) {
  double d = dist(a.c, b.c);
  if (d + b.r <= a.r) return a;
  if (d + a.r <= b.r) return b;
  Sphere s;
  s.r = 0.5 * (d + a.r + b.r);
  double t = d > 0 ? (s.r - a.r) / d : 0.0;
  for (int k = 0; k < 3; ++k) s.c[k] = a.c[k] + t * (b.c[k] - a.c[k]);
  // Guard the rounding of the centre: the result must hold both inputs.
  s.r = std::max({s.r, dist(s.c, a.c) + a.r, dist(s.c, b.c) + b.r});
  return s;
}

struct Cone {
  double axis[3];
  double angle;  // half-angle in radians; < 0: empty (no faces); >= kPi: everything
};

Cone merge(const Cone& a, const Cone& b) {
  if (a.angle < 0) return b;
  if (b.angle < 0) return a;
  if (a.angle >= kPi || b.angle >= kPi) return Cone{{0, 0, 1}, kPi};
  double dot = std::clamp(a.axis[0] * b.axis[0] + a.axis[1] * b.axis[1] + a.axis[2] * b.axis[2], -1.0, 1.0);
  double phi = std::acos(dot);
  if (phi + b.angle <= a.angle) return a;
  if (phi + a.angle <= b.angle) return b;
  double theta = 0.5 * (phi + a.angle + b.angle);
  if (theta >= kPi * 0.75 || std::sin(phi) < 1e-9) return Cone{{0, 0, 1}, kPi};
  // Rotate a's axis towards b's by theta - a.angle along the great circle.
  double t = theta - a.angle, s = std::sin(phi);
  double wa = std::sin(phi - t) / s, wb = std::sin(t) / s;
  Cone c;
  double l = 0;
  for (int k = 0; k < 3; ++k) c.axis[k] = wa * a.axis[k] + wb * b.axis[k], l += c.axis[k] * c.axis[k];
  l = std::sqrt(l);
  for (int k = 0; k < 3; ++k) c.axis[k] /= l;
  c.angle = theta + 1e-6;  // rounding margin
  return c;
}

struct NodeBounds {
  Sphere sph;
  Cone cone;
  double R, E;  // R(p) and error_bound(p) of the header comment, unrounded
};

float up(double x) {
  float f = float(x);
  return double(f) < x ? std::nextafter(f, INFINITY) : f;
}

// f(i) for i in [lo, hi), in parallel when TBB allows: only for loops whose iterations
// write disjoint elements, so the result is the same with any thread count.
template <class F>
void for_each_index(uint32_t lo, uint32_t hi, F&& f) {
  tbb::parallel_for(tbb::blocked_range<uint32_t>(lo, hi, 16384), [&](const tbb::blocked_range<uint32_t>& r) {
    for (uint32_t i = r.begin(); i < r.end(); ++i) f(i);
  });
}

}  // namespace

void compute_bounds(Hierarchy& h, const Mesh& mesh) {
  const uint32_t N = h.node_count(), L = h.leaf_count;
  if (mesh.vertex_count() != L || mesh.face_count() != h.face_count)
    throw Error(ErrorCode::kInvalidArgument, "compute_bounds: the mesh is not the one the hierarchy was built from");
  // Children are read at random: huge pages spare the TLB on big hierarchies.
  // A node's sphere, cone, R and bound side by side: a parent reads all four of each child,
  // so one record costs two cache misses where four arrays cost four or more.
  std::vector<NodeBounds> nb;
  detail::assign_huge(nb, N, NodeBounds{});
  auto P = [&](uint32_t n, double out[3]) {
    for (int k = 0; k < 3; ++k) out[k] = h.position[3 * size_t(n) + k];
  };

  // Leaf cones from their faces' unit normals.
  std::vector<double> fn(3 * size_t(h.face_count), 0.0);
  std::vector<double> sum(3 * size_t(L), 0.0);
  std::vector<uint8_t> has(L, 0);
  // The corners' positions and sums are scattered: request those of a face a few ahead.
  constexpr uint32_t kFaceAhead = 16;
  for (uint32_t f = 0; f < h.face_count; ++f) {
    if (f + kFaceAhead < h.face_count)
      for (int k = 0; k < 3; ++k) {
        uint32_t x = mesh.corner_vertex(FaceId(f + kFaceAhead), k).value;
        __builtin_prefetch(&mesh.positions[3 * size_t(x)]);
        __builtin_prefetch(&sum[3 * size_t(x)], 1);
      }
    uint32_t c[3];
    for (int k = 0; k < 3; ++k) c[k] = mesh.corner_vertex(FaceId(f), k).value;
    if (c[0] == c[1] || c[1] == c[2] || c[0] == c[2]) continue;
    const float* p0 = &mesh.positions[3 * c[0]];
    const float* p1 = &mesh.positions[3 * c[1]];
    const float* p2 = &mesh.positions[3 * c[2]];
    double e1[3] = {double(p1[0]) - p0[0], double(p1[1]) - p0[1], double(p1[2]) - p0[2]};
    double e2[3] = {double(p2[0]) - p0[0], double(p2[1]) - p0[1], double(p2[2]) - p0[2]};
    double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(l > 0)) continue;
    for (int k = 0; k < 3; ++k) fn[3 * f + k] = n[k] / l;
    for (int j = 0; j < 3; ++j) {
      has[c[j]] = 1;
      for (int k = 0; k < 3; ++k) sum[3 * c[j] + k] += fn[3 * f + k];
    }
  }
  for_each_index(0, L, [&](uint32_t v) {
    Cone& c = nb[v].cone;
    double l = std::sqrt(sum[3 * v] * sum[3 * v] + sum[3 * v + 1] * sum[3 * v + 1] + sum[3 * v + 2] * sum[3 * v + 2]);
    c.axis[0] = 0, c.axis[1] = 0, c.axis[2] = 1;
    c.angle = has[v] ? 0.0 : -1.0;
    if (has[v] && l > 1e-9)
      for (int k = 0; k < 3; ++k) c.axis[k] = sum[3 * v + k] / l;
    else if (has[v])
      c.angle = kPi;
    // The axis again in the compact array, for the pass below (24 bytes a leaf, not 80).
    for (int k = 0; k < 3; ++k) sum[3 * v + k] = c.axis[k];
  });
  // Widest normal from each leaf's axis, as the smallest cosine (one acos per leaf after).
  std::vector<double> min_dot(L, 1.0);
  for (uint32_t f = 0; f < h.face_count; ++f) {
    if (f + kFaceAhead < h.face_count)
      for (int k = 0; k < 3; ++k) {
        uint32_t x = mesh.corner_vertex(FaceId(f + kFaceAhead), k).value;
        __builtin_prefetch(&sum[3 * size_t(x)]);
        __builtin_prefetch(&min_dot[x], 1);
      }
    const double* n = &fn[3 * f];
    if (n[0] == 0 && n[1] == 0 && n[2] == 0) continue;
    for (int j = 0; j < 3; ++j) {
      uint32_t v = mesh.corner_vertex(FaceId(f), j).value;
      const double* axis = &sum[3 * size_t(v)];
      min_dot[v] = std::min(min_dot[v], axis[0] * n[0] + axis[1] * n[1] + axis[2] * n[2]);
    }
  }
  for_each_index(0, L, [&](uint32_t v) {
    Cone& c = nb[v].cone;
    if (c.angle >= 0 && c.angle < kPi) c.angle = std::acos(std::clamp(min_dot[v], -1.0, 1.0)) + 1e-6;
  });

  for (uint32_t n = 0; n < N; ++n) {
    double p[3];
    P(n, p);
    if (n < L) {
      nb[n].sph = Sphere{{p[0], p[1], p[2]}, 0.0};
      continue;
    }
    // The children lie anywhere below: request those of a node a few ahead.
    constexpr uint32_t kAhead = 8;
    if (n + kAhead < N)
      for (int k = 0; k < 2; ++k) {
        uint32_t c = h.children[2 * size_t(n + kAhead) + k].value;
        if (c >= N) continue;  // not built (an edit in progress): nothing to fetch
        __builtin_prefetch(&nb[c]);
        __builtin_prefetch(reinterpret_cast<const char*>(&nb[c]) + 72);
        __builtin_prefetch(&h.position[3 * size_t(c)]);
      }
    uint32_t a = h.children[2 * size_t(n)].value, b = h.children[2 * size_t(n) + 1].value;
    Sphere s = merge(merge(nb[a].sph, nb[b].sph), Sphere{{p[0], p[1], p[2]}, 0.0});
    nb[n].sph = s;
    double r = 0;
    for (uint32_t c : {a, b}) {
      double pc[3];
      P(c, pc);
      r = std::max(r, std::min(nb[c].R + dist(p, pc), dist(p, nb[c].sph.c) + nb[c].sph.r));
    }
    nb[n].R = r;
    nb[n].E = std::max({r, nb[a].E, nb[b].E});
    nb[n].cone = merge(nb[a].cone, nb[b].cone);
  }

  h.error_bound.resize(N);
  h.sphere.resize(4 * size_t(N));
  h.cone.resize(4 * size_t(N));
  for_each_index(0, N, [&](uint32_t n) {
    // Leaves have bound 0 exactly; interior bounds get a relative margin for the float
    // rounding of the positions they were computed from.
    h.error_bound[n] = n < L ? 0.0f : up(nb[n].E * (1 + 1e-6) + 1e-30);
    // The stored centre is rounded to float: grow the radius by the rounding's length.
    double cf[3];
    for (int k = 0; k < 3; ++k) cf[k] = h.sphere[4 * size_t(n) + k] = float(nb[n].sph.c[k]);
    h.sphere[4 * size_t(n) + 3] = n < L ? 0.0f : up((nb[n].sph.r + dist(cf, nb[n].sph.c)) * (1 + 1e-6) + 1e-30);
    const Cone& c = nb[n].cone;
    for (int k = 0; k < 3; ++k) h.cone[4 * size_t(n) + k] = float(c.axis[k]);
    h.cone[4 * size_t(n) + 3] = c.angle < 0 ? 1.0f : c.angle >= kPi ? -1.0f : float(std::cos(std::min(c.angle, kPi)));
  });
}

}  // namespace semisimp
