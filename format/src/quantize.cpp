// Quantizers of the packed layout, each chosen so that its error bound is simple to state
// and, for bounds, conservative (docs/format.md, "Quantization"):
//  * uniform grids (positions, sphere centres, UVs): round to nearest on a box whose step
//    is rounded up, so the top of the box is representable; error <= step/2 + half an ulp;
//  * scalars (error bounds, radii, quadric errors): the float's magnitude rounded *up* to M
//    mantissa bits in its bit pattern (monotone, so order and bounds are kept); relative
//    error < 2^-M;
//  * octahedral unit vectors (normals, cone axes): the best of the four neighbouring codes,
//    judged by the decoder's own arithmetic;
//  * cones: the half-angle widened by the axis's quantization error and the cosine rounded
//    down, so a decoded cone contains the original one.
// Decoders use only IEEE arithmetic on the stored codes, never libm.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "internal.h"

namespace semisimp::format::detail {

Grid make_grid(float lo, float hi, uint32_t bits) {
  Grid g;
  g.min = lo;
  g.max_q = (1u << bits) - 1;
  const double extent = double(hi) - double(lo);
  if (!(extent > 0)) return g;  // a flat axis: every value is `lo`, exactly
  float step = float(extent / g.max_q);
  while (double(step) * g.max_q < extent) step = std::nextafter(step, INFINITY);
  g.step = step;
  return g;
}

Grid fit_grid(float lo, float hi, uint32_t bits, std::span<const StridedValues> values) {
  const Grid base = make_grid(lo, hi, bits);
  if (base.step == 0) return base;
  auto holds_all = [&](const Grid& g) {
    for (const StridedValues& v : values)
      for (size_t i = 0; i < v.count; ++i) {
        const float x = v.data[i * v.stride];
        if (g.dequantize(g.quantize(x)) != x) return false;
      }
    return true;
  };
  // The decoded box top is min + max_q·step rounded to float, so the step recomputed from
  // it lands within a few ulps of the one that produced the values (more when the box is
  // far from the origin relative to its size): try those, nearest first.
  float down = base.step, up = base.step;
  if (holds_all(base)) return base;
  for (int k = 1; k <= 8; ++k) {
    down = std::nextafter(down, 0.0f);
    up = std::nextafter(up, INFINITY);
    for (float step : {down, up}) {
      Grid g = base;
      g.step = step;
      if (step > 0 && holds_all(g)) return g;
    }
  }
  return base;
}

uint32_t Grid::quantize(float v) const {
  if (step == 0) return 0;
  const double t = std::floor((double(v) - double(min)) / double(step) + 0.5);
  if (!(t > 0)) return 0;
  if (t >= max_q) return max_q;
  return uint32_t(t);
}

bool encode_scalar(float v, uint32_t mantissa_bits, uint32_t* code) {
  const uint32_t bits = std::bit_cast<uint32_t>(v);
  const uint32_t sign = bits >> 31, mag = bits & 0x7FFFFFFFu;
  const uint32_t shift = 23 - mantissa_bits;
  const uint64_t r = (uint64_t(mag) + ((uint64_t(1) << shift) - 1)) >> shift;
  if ((r << shift) >= 0x7F800000u) return false;  // would round to infinity (or was NaN/Inf)
  *code = uint32_t(r << 1) | sign;                 // sign last: small varints for positives
  return true;
}

void oct_decode(uint32_t u, uint32_t v, uint32_t bits, float n[3]) {
  const float max = float((1u << bits) - 1);
  float x = float(u) / max * 2.0f - 1.0f, y = float(v) / max * 2.0f - 1.0f;
  const float z = 1.0f - std::fabs(x) - std::fabs(y);
  if (z < 0) {
    const float t = x;
    x = (1.0f - std::fabs(y)) * (t >= 0 ? 1.0f : -1.0f);
    y = (1.0f - std::fabs(t)) * (y >= 0 ? 1.0f : -1.0f);
  }
  const float inv = 1.0f / std::sqrt(x * x + y * y + z * z);  // length >= 1/sqrt(3): never zero
  n[0] = x * inv;
  n[1] = y * inv;
  n[2] = z * inv;
}

namespace {

void oct_encode_nearest(const float n[3], uint32_t bits, uint32_t* u, uint32_t* v);

}  // namespace

void oct_encode(const float n[3], uint32_t bits, uint32_t* u, uint32_t* v) {
  oct_encode_nearest(n, bits, u, v);
  // A vector that is exactly some code's decode (from a quantized file) must get that code
  // back, so that writing a decoded file again changes nothing.
  auto same_bits = [&](const float d[3]) { return std::memcmp(d, n, 3 * sizeof(float)) == 0; };
  float d[3];
  oct_decode(*u, *v, bits, d);
  if (same_bits(d)) return;
  // On the fold edges (a zero component, z < 0) a point has two codes, mirror images
  // across the middle of the code square, which decode to vectors an ulp apart: the search
  // above may land on the one that is not this vector's code.
  const uint32_t max = (1u << bits) - 1;
  const uint32_t mirrors[3][2] = {{*u, max - *v}, {max - *u, *v}, {max - *u, max - *v}};
  for (const auto& m : mirrors) {
    oct_decode(m[0], m[1], bits, d);
    if (same_bits(d)) {
      *u = m[0];
      *v = m[1];
      return;
    }
  }
}

namespace {

void oct_encode_nearest(const float n[3], uint32_t bits, uint32_t* u, uint32_t* v) {
  const double s = std::fabs(double(n[0])) + std::fabs(double(n[1])) + std::fabs(double(n[2]));
  double px = 0, py = 0;
  if (s > 0) {
    px = n[0] / s;
    py = n[1] / s;
    if (n[2] < 0) {
      const double t = px;
      px = (1 - std::fabs(py)) * (t >= 0 ? 1 : -1);
      py = (1 - std::fabs(t)) * (py >= 0 ? 1 : -1);
    }
  }
  const double max = double((1u << bits) - 1);
  const double fu = (px * 0.5 + 0.5) * max, fv = (py * 0.5 + 0.5) * max;
  const double len = std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]);
  const double a[3] = {len > 0 ? n[0] / len : 0, len > 0 ? n[1] / len : 0, len > 0 ? n[2] / len : 1};
  double best = -2;
  for (int du = 0; du < 2; ++du)
    for (int dv = 0; dv < 2; ++dv) {
      const uint32_t cu = uint32_t(std::min(max, std::max(0.0, std::floor(fu) + du)));
      const uint32_t cv = uint32_t(std::min(max, std::max(0.0, std::floor(fv) + dv)));
      float d[3];
      oct_decode(cu, cv, bits, d);
      // Normalize the decoded vector in double: its float length error (~1e-7) would
      // otherwise swamp the differences between candidates at high bit depths.
      const double dl = std::sqrt(double(d[0]) * d[0] + double(d[1]) * d[1] + double(d[2]) * d[2]);
      const double dot = (a[0] * d[0] + a[1] * d[1] + a[2] * d[2]) / dl;
      if (dot > best) {
        best = dot;
        *u = cu;
        *v = cv;
      }
    }
}

}  // namespace

uint32_t encode_cone_cos(double c) {
  // cos θ = 1 − 2 sin²(θ/2): code sin(θ/2) linearly, rounded up (a wider cone), so small
  // cones keep fine angular resolution (a linear cosine code would not: near cos = 1 its
  // first step is already 0.45°).
  if (c <= -1) return kConeCodeMax;
  const double s = std::sqrt(std::max(0.0, (1 - std::min(1.0, c)) / 2));
  uint32_t q = uint32_t(std::min(double(kConeCodeMax), std::ceil(s * kConeCodeMax)));
  while (q < kConeCodeMax && double(decode_cone_cos(q)) > c) ++q;
  return q;
}

uint32_t exact_cone_cos_code(float cos_half) {
  if (!(cos_half >= -1 && cos_half <= 1)) return kConeCodeMax + 1;
  const uint32_t q = encode_cone_cos(double(cos_half));
  for (uint32_t c : {q, q > 0 ? q - 1 : q, q < kConeCodeMax ? q + 1 : q})
    if (decode_cone_cos(c) == cos_half) return c;
  return kConeCodeMax + 1;
}

float decode_cone_cos(uint32_t q) {
  const double s = double(q) / kConeCodeMax;
  return float(1 - 2 * s * s);
}

double widen_cone(const float axis[3], float cos_half, const float decoded_axis[3]) {
  if (cos_half <= -1) return -1;
  const double len = std::sqrt(double(axis[0]) * axis[0] + double(axis[1]) * axis[1] + double(axis[2]) * axis[2]);
  const double dlen = std::sqrt(double(decoded_axis[0]) * decoded_axis[0] + double(decoded_axis[1]) * decoded_axis[1] +
                                double(decoded_axis[2]) * decoded_axis[2]);
  if (!(len > 0) || !(dlen > 0)) return -1;
  double dot = (axis[0] * double(decoded_axis[0]) + axis[1] * double(decoded_axis[1]) + axis[2] * double(decoded_axis[2])) /
               (len * dlen);
  dot = std::min(1.0, std::max(-1.0, dot));
  // 1e-6 rad of slack covers the float arithmetic a runtime uses to test against the cone.
  const double theta = std::acos(std::min(1.0, std::max(-1.0, double(cos_half)))) + std::acos(dot) + 1e-6;
  return theta >= std::numbers::pi ? -1.0 : std::cos(theta);
}

}  // namespace semisimp::format::detail
