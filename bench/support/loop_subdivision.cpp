// Loop subdivision (C. Loop, "Smooth subdivision surfaces based on triangles", MS thesis,
// University of Utah, 1987), used to grow the bunny into a mesh of over a million
// triangles at run time instead of committing one.
//
// Every edge gets a new vertex (3/8 of its ends + 1/8 of the two opposite vertices; the
// midpoint on a crease), every old vertex is smoothed with Loop's weight
// β(n) = (5/8 − (3/8 + 1/4·cos(2π/n))²)/n (crease vertices: 3/4 itself + 1/8 of each crease
// neighbour), and each triangle splits into four with the original winding. Edges are
// found by sorting the half-edge keys, so there is no hash map and the result does not
// depend on the standard library.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "bench_support.h"

namespace semisimp::bench {
namespace {

struct Level {
  std::vector<float> positions;
  std::vector<uint32_t> indices;
};

Level subdivide_once(const Level& in) {
  const uint32_t nv = uint32_t(in.positions.size() / 3), nf = uint32_t(in.indices.size() / 3);
  const uint32_t nh = 3 * nf;

  // Half-edge h = 3f+k runs from corner k to corner k+1 of face f.
  std::vector<uint64_t> key(nh);
  std::vector<uint32_t> order(nh);
  for (uint32_t h = 0; h < nh; ++h) {
    uint32_t f = h / 3, k = h % 3;
    uint32_t a = in.indices[3 * f + k], b = in.indices[3 * f + (k + 1) % 3];
    key[h] = (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
    order[h] = h;
  }
  std::sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) { return key[x] < key[y] || (key[x] == key[y] && x < y); });

  std::vector<uint32_t> edge_of(nh);
  std::vector<uint32_t> edge_faces;     // incident half-edges per edge
  std::vector<uint64_t> edge_key;
  for (uint32_t i = 0; i < nh; ++i) {
    if (i == 0 || key[order[i]] != key[order[i - 1]]) {
      edge_key.push_back(key[order[i]]);
      edge_faces.push_back(0);
    }
    edge_of[order[i]] = uint32_t(edge_key.size() - 1);
    ++edge_faces.back();
  }
  const uint32_t ne = uint32_t(edge_key.size());

  Level out;
  out.positions.assign(3 * size_t(nv + ne), 0.0f);
  auto pos = [&](uint32_t v, int c) { return double(in.positions[3 * size_t(v) + c]); };

  // Edge points: ends first, then the opposite vertices of a two-sided edge.
  std::vector<double> edge_point(3 * size_t(ne), 0.0);
  for (uint32_t e = 0; e < ne; ++e) {
    uint32_t a = uint32_t(edge_key[e] >> 32), b = uint32_t(edge_key[e]);
    double w = edge_faces[e] == 2 ? 3.0 / 8.0 : 0.5;
    for (int c = 0; c < 3; ++c) edge_point[3 * size_t(e) + c] = w * (pos(a, c) + pos(b, c));
  }
  for (uint32_t h = 0; h < nh; ++h) {
    uint32_t e = edge_of[h];
    if (edge_faces[e] != 2) continue;
    uint32_t f = h / 3, k = h % 3, opposite = in.indices[3 * f + (k + 2) % 3];
    for (int c = 0; c < 3; ++c) edge_point[3 * size_t(e) + c] += pos(opposite, c) / 8.0;
  }

  // Vertex points from the one-ring (every neighbour once, through the unique edges).
  std::vector<double> ring(3 * size_t(nv), 0.0), crease(3 * size_t(nv), 0.0);
  std::vector<uint32_t> valence(nv, 0), crease_count(nv, 0);
  for (uint32_t e = 0; e < ne; ++e) {
    uint32_t ends[2] = {uint32_t(edge_key[e] >> 32), uint32_t(edge_key[e])};
    for (int s = 0; s < 2; ++s) {
      uint32_t v = ends[s], other = ends[1 - s];
      ++valence[v];
      for (int c = 0; c < 3; ++c) ring[3 * size_t(v) + c] += pos(other, c);
      if (edge_faces[e] != 2) {
        ++crease_count[v];
        for (int c = 0; c < 3; ++c) crease[3 * size_t(v) + c] += pos(other, c);
      }
    }
  }
  for (uint32_t v = 0; v < nv; ++v) {
    for (int c = 0; c < 3; ++c) {
      double p = pos(v, c), r;
      if (crease_count[v] == 0 && valence[v] > 0) {
        double n = valence[v], t = 3.0 / 8.0 + 0.25 * std::cos(2.0 * std::numbers::pi / n);
        double beta = (5.0 / 8.0 - t * t) / n;
        r = (1.0 - n * beta) * p + beta * ring[3 * size_t(v) + c];
      } else if (crease_count[v] == 2) {
        r = 0.75 * p + 0.125 * crease[3 * size_t(v) + c];
      } else {
        r = p;  // a corner of creases, or an isolated vertex
      }
      out.positions[3 * size_t(v) + c] = float(r);
    }
  }
  for (uint32_t e = 0; e < ne; ++e)
    for (int c = 0; c < 3; ++c) out.positions[3 * size_t(nv + e) + c] = float(edge_point[3 * size_t(e) + c]);

  out.indices.reserve(12 * size_t(nf));
  for (uint32_t f = 0; f < nf; ++f) {
    uint32_t a = in.indices[3 * f], b = in.indices[3 * f + 1], c = in.indices[3 * f + 2];
    uint32_t ab = nv + edge_of[3 * f], bc = nv + edge_of[3 * f + 1], ca = nv + edge_of[3 * f + 2];
    for (uint32_t v : {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca}) out.indices.push_back(v);
  }
  return out;
}

}  // namespace

Mesh loop_subdivide(const Mesh& mesh, uint32_t levels) {
  Level level;
  level.positions = mesh.positions;
  level.indices.resize(3 * size_t(mesh.face_count()));
  for (uint32_t f = 0; f < mesh.face_count(); ++f)
    for (uint32_t k = 0; k < 3; ++k) level.indices[3 * f + k] = mesh.corner_vertex(FaceId(f), k).value;
  for (uint32_t i = 0; i < levels; ++i) level = subdivide_once(level);
  return indexed_mesh(level.positions, level.indices);
}

}  // namespace semisimp::bench
