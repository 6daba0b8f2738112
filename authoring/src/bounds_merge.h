// A node's bounds derived from its children's stored ones instead of from its leaves
// (hierarchy_graft.cpp for the nodes a segment adds, edit_geometry.cpp for the ancestors of
// moved nodes): the error bound R(p) <= max over children c of min(R(c) + |p - c|,
// |p - centre(c)| + radius(c)) (docs/hierarchy.md), the smallest sphere holding two spheres
// and the node, and the smallest cone holding two normal cones (Shirman & Abi-Ezzi 1993),
// all rounded up so that they stay conservative. Internal to the authoring library.
#pragma once

#include <algorithm>
#include <cmath>

#include "semisimp/authoring.h"

namespace semisimp::detail {

constexpr double kPi = 3.14159265358979323846;

inline double distance3(const double a[3], const double b[3]) {
  double d0 = a[0] - b[0], d1 = a[1] - b[1], d2 = a[2] - b[2];
  return std::sqrt(d0 * d0 + d1 * d1 + d2 * d2);
}

/// The smallest float >= x.
inline float round_up_float(double x) {
  float f = float(x);
  return double(f) < x ? std::nextafter(f, INFINITY) : f;
}

/// Smallest sphere (centre, radius) holding spheres a and b, rounding-guarded.
inline void merge_spheres(const double a[4], const double b[4], double out[4]) {
  double d = distance3(a, b);
  if (d + b[3] <= a[3]) return void(std::copy_n(a, 4, out));
  if (d + a[3] <= b[3]) return void(std::copy_n(b, 4, out));
  double r = 0.5 * (d + a[3] + b[3]), t = d > 0 ? (r - a[3]) / d : 0.0;
  for (int k = 0; k < 3; ++k) out[k] = a[k] + t * (b[k] - a[k]);
  out[3] = std::max({r, distance3(out, a) + a[3], distance3(out, b) + b[3]});
}

/// Smallest cone (unit axis, half-angle; < 0 empty, >= pi everything) holding cones a and b.
inline void merge_cones(const double a[4], const double b[4], double out[4]) {
  if (a[3] < 0) return void(std::copy_n(b, 4, out));
  if (b[3] < 0) return void(std::copy_n(a, 4, out));
  const double all[4] = {0, 0, 1, kPi};
  if (a[3] >= kPi || b[3] >= kPi) return void(std::copy_n(all, 4, out));
  double phi = std::acos(std::clamp(a[0] * b[0] + a[1] * b[1] + a[2] * b[2], -1.0, 1.0));
  if (phi + b[3] <= a[3]) return void(std::copy_n(a, 4, out));
  if (phi + a[3] <= b[3]) return void(std::copy_n(b, 4, out));
  double theta = 0.5 * (phi + a[3] + b[3]);
  if (theta >= kPi * 0.75 || std::sin(phi) < 1e-9) return void(std::copy_n(all, 4, out));
  double t = theta - a[3], sp = std::sin(phi), wa = std::sin(phi - t) / sp, wb = std::sin(t) / sp, l = 0;
  for (int k = 0; k < 3; ++k) out[k] = wa * a[k] + wb * b[k], l += out[k] * out[k];
  l = std::sqrt(l);
  for (int k = 0; k < 3; ++k) out[k] /= l;
  out[3] = theta + 1e-6;
}

/// Error bound, sphere and cone of interior node n from its children's stored values (the
/// children's are read, n's written). Conservative; possibly looser than compute_bounds.
inline void bound_from_children(Hierarchy& h, uint32_t n) {
  const double p[3] = {h.position[3 * size_t(n)], h.position[3 * size_t(n) + 1], h.position[3 * size_t(n) + 2]};
  double sc[2][4], cc[2][4], R = 0, E = 0;
  for (int k = 0; k < 2; ++k) {
    const uint32_t c = h.children[2 * size_t(n) + k].value;
    for (int j = 0; j < 4; ++j) sc[k][j] = h.sphere[4 * size_t(c) + j];
    const double pc[3] = {h.position[3 * size_t(c)], h.position[3 * size_t(c) + 1], h.position[3 * size_t(c) + 2]};
    R = std::max(R, std::min(double(h.error_bound[c]) + distance3(p, pc), distance3(p, sc[k]) + sc[k][3]));
    E = std::max(E, double(h.error_bound[c]));
    for (int j = 0; j < 3; ++j) cc[k][j] = h.cone[4 * size_t(c) + j];
    const float cs = h.cone[4 * size_t(c) + 3];  // a stored cosine: widen by a margin
    cc[k][3] = cs <= -1.0f ? kPi : std::acos(std::min(1.0, double(cs))) + 1e-6;
  }
  E = std::max(E, R);
  double both[4], sph[4], cone[4];
  const double point[4] = {p[0], p[1], p[2], 0};
  merge_spheres(sc[0], sc[1], both);  // in compute_bounds' order
  merge_spheres(both, point, sph);
  merge_cones(cc[0], cc[1], cone);
  h.error_bound[n] = round_up_float(E * (1 + 1e-6) + 1e-30);
  double cf[3];
  for (int k = 0; k < 3; ++k) cf[k] = h.sphere[4 * size_t(n) + k] = float(sph[k]);
  h.sphere[4 * size_t(n) + 3] = round_up_float((sph[3] + distance3(cf, sph)) * (1 + 1e-6) + 1e-30);
  for (int k = 0; k < 3; ++k) h.cone[4 * size_t(n) + k] = float(cone[k]);
  h.cone[4 * size_t(n) + 3] = cone[3] < 0 ? 1.0f : cone[3] >= kPi ? -1.0f : float(std::cos(cone[3]));
}

}  // namespace semisimp::detail
