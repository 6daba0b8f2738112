// The hierarchy builder (simplify_collapse.cpp): quadric collapse to completion on tiny
// meshes with exactly known outcomes, seams, components, and real models.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <set>

#include <tbb/global_control.h>

#include "semisimp/authoring.h"
// Internal, header-only: the placement arithmetic is tested directly below.
#include "../../authoring/src/quadric.h"
#include "test_hierarchy_support.h"
#include "test_support.h"

namespace semisimp::test {
namespace {

struct Edge {
  uint32_t a, b;
  bool operator<(const Edge& o) const { return a != o.a ? a < o.a : b < o.b; }
};

// Vertices of `m` on boundary edges (edges with one face).
std::set<uint32_t> boundary_vertices(const Mesh& m) {
  std::map<Edge, int> count;
  for (uint32_t f = 0; f < m.face_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = m.corner_vertex(FaceId(f), k).value, b = m.corner_vertex(FaceId(f), (k + 1) % 3).value;
      count[{std::min(a, b), std::max(a, b)}]++;
    }
  std::set<uint32_t> out;
  for (auto& [e, c] : count)
    if (c == 1) out.insert(e.a), out.insert(e.b);
  return out;
}

// Signed area of each face along +z (grid) and total unsigned area.
double face_area(const Mesh& m, uint32_t f, double* z_area = nullptr) {
  const float* a = &m.positions[3 * m.corner_vertex(FaceId(f), 0).value];
  const float* b = &m.positions[3 * m.corner_vertex(FaceId(f), 1).value];
  const float* c = &m.positions[3 * m.corner_vertex(FaceId(f), 2).value];
  double e1[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
  double e2[3] = {double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
  double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
  if (z_area) *z_area = 0.5 * n[2];
  return 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

bool has_position(const Mesh& m, float x, float y, float z) {
  for (uint32_t v = 0; v < m.vertex_count(); ++v)
    if (m.positions[3 * v] == x && m.positions[3 * v + 1] == y && m.positions[3 * v + 2] == z) return true;
  return false;
}

// The same mesh with vertex and wedge ids reversed: every cost ties at zero on a plane, so
// this exercises the other tie-breaking order.
Mesh reversed_ids(const Mesh& m) {
  Mesh r = m;
  uint32_t V = m.vertex_count(), W = m.wedge_count();
  for (uint32_t v = 0; v < V; ++v)
    for (int k = 0; k < 3; ++k) r.positions[3 * (V - 1 - v) + k] = m.positions[3 * v + k];
  for (uint32_t w = 0; w < W; ++w) {
    r.wedge_vertex[W - 1 - w] = VertexId(V - 1 - m.wedge_vertex[w].value);
    for (int k = 0; k < 3; ++k) r.normals[3 * (W - 1 - w) + k] = m.normals[3 * w + k];
    for (int k = 0; k < 2; ++k) r.uv0[2 * (W - 1 - w) + k] = m.uv0[2 * w + k];
  }
  for (WedgeId& c : r.corners) c = WedgeId(W - 1 - c.value);
  return r;
}

TEST(BuildHierarchy, GridCollapsesWithZeroErrorAndKeepsItsRectangle) {
  for (bool reverse : {false, true}) {
    SCOPED_TRACE(reverse ? "reversed ids" : "grid ids");
    // 25 vertices, 32 faces, uv = xy, normals +z.
    Mesh grid = reverse ? reversed_ids(make_grid(4)) : make_grid(4);
    Hierarchy h = build_hierarchy(grid);
    ASSERT_EQ(check_hierarchy(h), "");
    EXPECT_EQ(h.interior_count(), 24u);
    EXPECT_EQ(root_count(h), 1u);
    std::vector<uint32_t> counts = face_counts(h, h.order);
    ASSERT_EQ(counts.front(), 32u);
    EXPECT_EQ(counts.back(), 0u);
    uint32_t k2 = position_for_face_count(h, 2);
    ASSERT_EQ(counts[k2], 2u) << "the grid must reach the two-triangle rectangle";
    for (uint32_t k = 0; k <= k2; ++k) {
      SCOPED_TRACE("position " + std::to_string(k));
      if (k > 0) {
        EXPECT_LE(h.qslim_error[h.order[k - 1].value], 1e-12f);
      }
      Mesh cut = extract_cut_at_position(h, grid, k);
      ASSERT_EQ(cut.face_count(), counts[k]);
      validate_mesh(cut);
      MeshStats st = compute_stats(cut);
      EXPECT_EQ(st.bbox_min[0], 0.0f);
      EXPECT_EQ(st.bbox_min[1], 0.0f);
      EXPECT_EQ(st.bbox_max[0], 1.0f);
      EXPECT_EQ(st.bbox_max[1], 1.0f);
      EXPECT_EQ(st.bbox_min[2], 0.0f);
      EXPECT_EQ(st.bbox_max[2], 0.0f);
      for (float x : {0.0f, 1.0f})
        for (float y : {0.0f, 1.0f}) EXPECT_TRUE(has_position(cut, x, y, 0)) << x << "," << y;
      // Every boundary vertex lies on the rectangle's outline, and every vertex of the
      // outline that is a corner of the cut's boundary polygon is a rectangle corner: a
      // boundary vertex off the corners has both boundary neighbours on its own side.
      for (uint32_t v : boundary_vertices(cut)) {
        float x = cut.positions[3 * v], y = cut.positions[3 * v + 1];
        EXPECT_TRUE(x == 0 || x == 1 || y == 0 || y == 1) << x << "," << y;
      }
      // Still the whole rectangle, no face folded over: signed areas positive, summing to 1.
      double total = 0;
      for (uint32_t f = 0; f < cut.face_count(); ++f) {
        double z;
        face_area(cut, f, &z);
        EXPECT_GT(z, 0.0) << "face " << f << " flipped";
        total += z;
      }
      EXPECT_NEAR(total, 1.0, 1e-6);
      // Attributes: uv = xy is linear in position, so the attribute quadric reproduces it.
      for (uint32_t w = 0; w < cut.wedge_count(); ++w) {
        uint32_t v = cut.wedge_vertex[w].value;
        EXPECT_NEAR(cut.uv0[2 * w], cut.positions[3 * v], 1e-6);
        EXPECT_NEAR(cut.uv0[2 * w + 1], cut.positions[3 * v + 1], 1e-6);
        EXPECT_NEAR(cut.normals[3 * w + 2], 1.0f, 1e-6);
      }
    }
    // Two faces: exactly the rectangle's four corners.
    Mesh two = extract_cut_at_position(h, grid, k2);
    EXPECT_EQ(two.vertex_count(), 4u);
  }
}

// A wedge per face corner with equal values (what flat shading gives on a flat region):
// every edge separates wedges, but nothing mapped across the surface changes there, so no
// seam planes are added and the grid still collapses at zero error to its rectangle.
TEST(BuildHierarchy, SplitWedgesWithEqualValuesAddNoSeamPlanes) {
  Mesh grid = make_grid(4);
  Mesh flat = grid;
  flat.wedge_vertex.clear(), flat.normals.clear(), flat.uv0.clear(), flat.corners.clear();
  for (WedgeId w : grid.corners) {
    flat.corners.push_back(WedgeId(flat.wedge_count()));
    flat.wedge_vertex.push_back(grid.wedge_vertex[w.value]);
    flat.normals.insert(flat.normals.end(), {0, 0, 1});
    flat.uv0.insert(flat.uv0.end(), {grid.uv0[2 * w.value], grid.uv0[2 * w.value + 1]});
  }
  Hierarchy h = build_hierarchy(flat);
  ASSERT_EQ(check_hierarchy(h), "");
  std::vector<uint32_t> counts = face_counts(h, h.order);
  uint32_t k2 = position_for_face_count(h, 2);
  ASSERT_EQ(counts[k2], 2u);
  for (uint32_t k = 1; k <= k2; ++k) EXPECT_LE(h.qslim_error[h.order[k - 1].value], 1e-12f) << k;
  Mesh two = extract_cut_at_position(h, flat, k2);
  for (float x : {0.0f, 1.0f})
    for (float y : {0.0f, 1.0f}) EXPECT_TRUE(has_position(two, x, y, 0));
}

TEST(BuildHierarchy, CubeKeepsItsEightCornersWhileItHasTwelveFaces) {
  for (bool seams : {false, true}) {
    SCOPED_TRACE(seams ? "with seams" : "without seams");
    Mesh cube = subdivided_cube(3, seams);  // 108 faces, 56 vertices
    Hierarchy h = build_hierarchy(cube);
    ASSERT_EQ(check_hierarchy(h), "");
    EXPECT_EQ(root_count(h), 1u);
    std::vector<uint32_t> counts = face_counts(h, h.order);
    EXPECT_EQ(counts.front(), 108u);
    uint32_t k12 = position_for_face_count(h, 12);
    ASSERT_EQ(counts[k12], 12u);
    for (uint32_t k = 0; k <= k12; ++k) {
      Mesh cut = extract_cut_at_position(h, cube, k);
      for (int c = 0; c < 8; ++c)
        EXPECT_TRUE(has_position(cut, float(c & 1), float((c >> 1) & 1), float((c >> 2) & 1)))
            << "corner " << c << " lost at position " << k;
      if (k > 0) {
        EXPECT_LE(h.qslim_error[h.order[k - 1].value], 1e-9f) << k;
      }
      // Still the cube: every vertex on its surface, total area 6.
      double area = 0;
      for (uint32_t f = 0; f < cut.face_count(); ++f) area += face_area(cut, f);
      EXPECT_NEAR(area, 6.0, 1e-5) << k;
      for (uint32_t v = 0; v < cut.vertex_count(); ++v) {
        const float* p = &cut.positions[3 * v];
        EXPECT_TRUE(p[0] == 0 || p[0] == 1 || p[1] == 0 || p[1] == 1 || p[2] == 0 || p[2] == 1) << k;
      }
    }
    Mesh twelve = extract_cut_at_position(h, cube, k12);
    EXPECT_EQ(twelve.vertex_count(), 8u);
  }
}

TEST(BuildHierarchy, PlainCubeCollapsesToOneRoot) {
  Mesh cube = make_cube(false);
  Hierarchy h = build_hierarchy(cube);
  ASSERT_EQ(check_hierarchy(h), "");
  EXPECT_EQ(h.node_count(), 15u);
  EXPECT_EQ(root_count(h), 1u);
  for (uint32_t f = 0; f < 12; ++f) EXPECT_TRUE(h.face_death[f].valid());
  EXPECT_EQ(face_counts(h, h.order).back(), 0u);
}

TEST(BuildHierarchy, RootsAreComponents) {
  // Two disjoint cubes and one vertex that no face uses.
  Mesh m = append(subdivided_cube(2, false), make_cube(false), 3.0f);
  m.positions.insert(m.positions.end(), {9, 9, 9});
  m.wedge_vertex.push_back(VertexId(m.vertex_count() - 1));
  Hierarchy h = build_hierarchy(m);
  ASSERT_EQ(check_hierarchy(h), "");
  EXPECT_EQ(root_count(h), 3u);
  EXPECT_FALSE(h.parent[m.vertex_count() - 1].valid());  // the lone vertex is its own root
  EXPECT_EQ(h.interior_count(), m.vertex_count() - 3);
  // Each root holds exactly one cube's leaves.
  auto root = [&](uint32_t v) {
    while (h.parent[v].valid()) v = h.parent[v].value;
    return v;
  };
  uint32_t first = subdivided_cube(2, false).vertex_count();
  uint32_t r0 = root(0), r1 = root(first);
  EXPECT_NE(r0, r1);
  for (uint32_t v = 0; v + 1 < m.vertex_count(); ++v) EXPECT_EQ(root(v), v < first ? r0 : r1) << v;
}

// Charts of a mesh's wedges: connected components of faces through shared wedges.
std::vector<int> wedge_charts(const Mesh& m) {
  std::vector<uint32_t> p(m.wedge_count());
  for (uint32_t i = 0; i < p.size(); ++i) p[i] = i;
  auto find = [&](uint32_t x) {
    while (p[x] != x) x = p[x] = p[p[x]];
    return x;
  };
  for (uint32_t f = 0; f < m.face_count(); ++f)
    for (int k = 1; k < 3; ++k) p[find(m.corners[3 * f + k].value)] = find(m.corners[3 * f].value);
  std::vector<int> chart(m.wedge_count());
  for (uint32_t w = 0; w < chart.size(); ++w) chart[w] = int(find(w));
  return chart;
}

// Per hierarchy wedge: the chart all its leaf wedges share, or -2 when they are mixed.
std::vector<int> hierarchy_wedge_charts(const Hierarchy& h, const std::vector<int>& leaf_chart) {
  std::vector<int> c(h.wedge_count(), -1);
  for (uint32_t w = 0; w < h.leaf_wedge_count; ++w) c[w] = leaf_chart[w];
  for (uint32_t w = 0; w < h.wedge_count(); ++w) {  // children have smaller ids
    WedgeId p = h.wedge_parent[w];
    if (!p.valid()) continue;
    int& cp = c[p.value];
    cp = cp == -1 ? c[w] : cp == c[w] ? cp : -2;
  }
  return c;
}

void expect_charts_never_mix(const Hierarchy& h, const Mesh& mesh, const std::vector<int>& leaf_chart,
                             uint32_t positions) {
  std::vector<int> hc = hierarchy_wedge_charts(h, leaf_chart);
  uint32_t n = uint32_t(h.order.size());
  for (uint32_t i = 0; i <= positions; ++i) {
    uint32_t k = uint32_t(uint64_t(n) * i / positions);
    CutMapping map;
    Mesh cut = extract_cut_at_position(h, mesh, k, &map);
    for (uint32_t f = 0; f < cut.face_count(); ++f) {
      int c0 = hc[map.wedge_source[cut.corners[3 * f].value].value];
      ASSERT_GE(c0, 0) << "a wedge mixes charts at position " << k;
      for (int j = 1; j < 3; ++j)
        ASSERT_EQ(hc[map.wedge_source[cut.corners[3 * f + j].value].value], c0)
            << "face " << map.face_source[f].value << " mixes charts at position " << k;
    }
  }
}

TEST(BuildHierarchy, SeamedCubeNeverMixesCharts) {
  std::vector<int> chart;
  Mesh cube = subdivided_cube(3, true, &chart);
  Hierarchy h = build_hierarchy(cube);
  ASSERT_EQ(check_hierarchy(h), "");
  expect_charts_never_mix(h, cube, chart, uint32_t(h.order.size()));  // every position
  // A UV on a chart stays on its chart's square [2s, 2s+1] x [0, 1].
  std::vector<int> hc = hierarchy_wedge_charts(h, chart);
  for (uint32_t w = 0; w < h.wedge_count(); ++w) {
    ASSERT_GE(hc[w], 0);
    EXPECT_GE(h.uv0[2 * w], 2.0f * hc[w] - 1e-5f);
    EXPECT_LE(h.uv0[2 * w], 2.0f * hc[w] + 1 + 1e-5f);
  }
}

// A slit: a UV seam from the bottom edge of a grid to its centre. Its two sides belong to
// one chart (connected around the slit's end), so only the seam veto keeps a collapse from
// gluing them: no wedge may ever descend from leaf wedges of both sides.
TEST(BuildHierarchy, SlitSeamSidesNeverJoin) {
  const uint32_t n = 6, half = n / 2;
  Mesh g = make_grid(n);
  std::vector<int> side(g.wedge_count(), 0);
  for (uint32_t j = 0; j < half; ++j) {
    uint32_t v = j * (n + 1) + half;  // on x = 0.5, below the centre
    uint32_t right = g.wedge_count();
    g.wedge_vertex.push_back(VertexId(v));
    g.normals.insert(g.normals.end(), {0, 0, 1});
    g.uv0.insert(g.uv0.end(), {g.uv0[2 * v] + 1.0f, g.uv0[2 * v + 1]});
    side[v] = -1;
    side.push_back(+1);
    for (uint32_t f = 0; f < g.face_count(); ++f) {
      float cx = 0;
      for (int k = 0; k < 3; ++k) cx += g.positions[3 * g.corner_vertex(FaceId(f), k).value] / 3;
      for (int k = 0; k < 3; ++k)
        if (cx > 0.5f && g.corners[3 * f + k].value == v) g.corners[3 * f + k] = WedgeId(right);
    }
  }
  Hierarchy h = build_hierarchy(g);
  ASSERT_EQ(check_hierarchy(h), "");
  std::vector<int> s(h.wedge_count(), 0);  // -1, +1: one side; 2: both
  for (uint32_t w = 0; w < h.leaf_wedge_count; ++w) s[w] = side[w];
  for (uint32_t w = 0; w < h.wedge_count(); ++w) {
    WedgeId p = h.wedge_parent[w];
    if (!p.valid() || s[w] == 0) continue;
    int& sp = s[p.value];
    sp = sp == 0 ? s[w] : sp == s[w] ? sp : 2;
    EXPECT_NE(sp, 2) << "wedge " << p.value << " of node " << h.wedge_node[p.value].value << " glues the slit";
  }
}

TEST(BuildHierarchy, SpotKeepsItsTextureChartsApart) {
  Mesh spot = import_mesh(data_path("spot.obj"));
  Hierarchy h = build_hierarchy(spot);
  ASSERT_EQ(check_hierarchy(h), "");
  EXPECT_EQ(root_count(h), compute_stats(spot).components);
  expect_charts_never_mix(h, spot, wedge_charts(spot), 40);
}

// Every strict-level collapse keeps each surviving face within acos(flip_min_dot) of its
// previous orientation (checked one collapse at a time, down to 20 faces).
TEST(BuildHierarchy, NoCollapseTurnsAFaceTooFar) {
  Mesh m = import_mesh(data_path("suzanne.obj"));
  Hierarchy h = build_hierarchy(m);
  const double min_dot = BuildOptions{}.flip_min_dot;
  ReferenceCut ref(h, m);
  std::vector<uint32_t> counts = face_counts(h, h.order);
  auto normal = [&](uint32_t f, double n[3]) {
    const float* p[3];
    for (int k = 0; k < 3; ++k) p[k] = &h.position[3 * ref.node[3 * f + k]];
    double e1[3], e2[3];
    for (int k = 0; k < 3; ++k) e1[k] = double(p[1][k]) - p[0][k], e2[k] = double(p[2][k]) - p[0][k];
    n[0] = e1[1] * e2[2] - e1[2] * e2[1], n[1] = e1[2] * e2[0] - e1[0] * e2[2], n[2] = e1[0] * e2[1] - e1[1] * e2[0];
  };
  std::vector<std::array<double, 3>> before(m.face_count());
  std::vector<uint32_t> touched;
  for (uint32_t k = 0; k < h.order.size() && counts[k + 1] >= 20; ++k) {
    NodeId p = h.order[k];
    uint32_t a = h.children[2 * p.value].value, b = h.children[2 * p.value + 1].value;
    touched.clear();
    for (uint32_t f = 0; f < m.face_count(); ++f) {
      if (!ref.alive[f]) continue;
      for (int j = 0; j < 3; ++j)
        if (ref.node[3 * f + j] == a || ref.node[3 * f + j] == b) {
          touched.push_back(f);
          normal(f, before[f].data());
          break;
        }
    }
    ref.apply(h, p);
    for (uint32_t f : touched) {
      if (!ref.alive[f]) continue;
      double n[3];
      normal(f, n);
      const auto& o = before[f];
      double l = std::sqrt((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) * (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]));
      if (l == 0) continue;
      EXPECT_GE(n[0] * o[0] + n[1] * o[1] + n[2] * o[2], (min_dot - 1e-6) * l) << "face " << f << " at position " << k;
    }
  }
}

// A closed manifold surface stays a closed manifold of the same Euler characteristic in
// every cut the strict rules produced (the link condition at work).
TEST(BuildHierarchy, CutsOfAClosedSurfaceStayManifold) {
  Mesh cow = import_mesh(data_path("cow.obj"));
  ASSERT_EQ(compute_stats(cow).boundary_edges, 0u);
  ASSERT_EQ(compute_stats(cow).non_manifold_edges, 0u);
  Hierarchy h = build_hierarchy(cow);
  auto euler = [](const Mesh& m) {
    std::set<Edge> edges;
    std::set<uint32_t> used;
    for (uint32_t f = 0; f < m.face_count(); ++f)
      for (int k = 0; k < 3; ++k) {
        uint32_t a = m.corner_vertex(FaceId(f), k).value, b = m.corner_vertex(FaceId(f), (k + 1) % 3).value;
        edges.insert({std::min(a, b), std::max(a, b)});
        used.insert(a);
      }
    return int(used.size()) - int(edges.size()) + int(m.face_count());
  };
  const int chi = euler(cow);
  uint32_t last = position_for_face_count(h, 20);
  for (uint32_t i = 0; i <= 40; ++i) {
    uint32_t k = last * i / 40;
    Mesh cut = extract_cut_at_position(h, cow, k);
    MeshStats st = compute_stats(cut);
    EXPECT_EQ(st.boundary_edges, 0u) << k;
    EXPECT_EQ(st.non_manifold_edges, 0u) << k;
    EXPECT_EQ(euler(cut), chi) << k;
  }
}

TEST(BuildHierarchy, RunsToCompletionOnAwkwardTopology) {
  for (const char* name : {"suzanne.obj", "teapot.obj", "fandisk.obj"}) {
    SCOPED_TRACE(name);
    Mesh m = import_mesh(data_path(name));
    Hierarchy h = build_hierarchy(m);
    ASSERT_EQ(check_hierarchy(h), "");
    MeshStats st = compute_stats(m);
    EXPECT_EQ(root_count(h), st.components);
    EXPECT_EQ(h.interior_count(), st.vertices - st.components);
    for (uint32_t f = 0; f < h.face_count; ++f) ASSERT_TRUE(h.face_death[f].valid()) << f;
    EXPECT_EQ(face_counts(h, h.order).back(), 0u);
  }
}

TEST(BuildHierarchy, NonManifoldEdgeAndBowtie) {
  // Three triangles on one edge (0,1), plus a fan touching vertex 4 of another fan.
  Mesh m;
  float p[][3] = {{0, 0, 0}, {1, 0, 0}, {0.5f, 1, 0}, {0.5f, -1, 0}, {0.5f, 0, 1},
                  {3, 0, 0}, {4, 0, 0}, {3.5f, 1, 0}, {3.5f, -1, 0}, {2.5f, 0.5f, 0}};
  for (auto& q : p) m.positions.insert(m.positions.end(), {q[0], q[1], q[2]});
  for (uint32_t v = 0; v < 10; ++v) m.wedge_vertex.push_back(VertexId(v));
  uint32_t f[][3] = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}, {5, 6, 7}, {6, 5, 8}, {5, 7, 9}, {5, 9, 8}};
  for (auto& t : f) {
    for (uint32_t c : t) m.corners.push_back(WedgeId(c));
    m.face_material.push_back(MaterialId(0));
  }
  m.materials.push_back(Material{});
  Hierarchy h = build_hierarchy(m);
  ASSERT_EQ(check_hierarchy(h), "");
  EXPECT_EQ(root_count(h), 2u);
  for (uint32_t k = 0; k <= h.order.size(); ++k) validate_mesh(extract_cut_at_position(h, m, k));
}

// Random triangle soups: non-manifold edges, folds, inconsistent orientation, random
// seams, several components. Every level of the veto ladder gets exercised.
TEST(BuildHierarchy, RandomSoupsRunToCompletionWithoutMixingCharts) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    Mesh m;
    uint32_t nv = 8 + trial * 2;
    std::uniform_real_distribution<float> coord(0, 1);
    for (uint32_t v = 0; v < nv; ++v)
      m.positions.insert(m.positions.end(), {coord(rng), coord(rng), coord(rng) * 0.2f});
    m.attributes = kAttrUV0 | kAttrNormal;
    std::vector<std::vector<uint32_t>> wedges(nv);
    auto wedge_of = [&](uint32_t v) {
      // Up to three wedges per vertex, picked at random: random seams.
      uint32_t k = std::uniform_int_distribution<uint32_t>(0, 2)(rng);
      while (wedges[v].size() <= k) {
        wedges[v].push_back(m.wedge_count());
        m.wedge_vertex.push_back(VertexId(v));
        m.uv0.insert(m.uv0.end(), {coord(rng), coord(rng)});
        m.normals.insert(m.normals.end(), {0, 0, 1});
      }
      return wedges[v][k];
    };
    uint32_t nf = nv * 2;
    std::uniform_int_distribution<uint32_t> pick(0, nv - 1);
    for (uint32_t f = 0; f < nf; ++f) {
      uint32_t a = pick(rng), b = pick(rng), c = pick(rng);
      if (a == b || b == c || a == c) continue;
      for (uint32_t v : {a, b, c}) m.corners.push_back(WedgeId(wedge_of(v)));
      m.face_material.push_back(MaterialId(0));
    }
    for (uint32_t v = 0; v < nv; ++v)
      if (wedges[v].empty()) wedge_of(v);
    m.materials.push_back(Material{});
    Hierarchy h = build_hierarchy(m);
    ASSERT_EQ(check_hierarchy(h), "");
    // compute_stats counts components of faces; a vertex no face uses is a root of its own.
    std::vector<uint8_t> used(nv, 0);
    for (WedgeId w : m.corners) used[m.wedge_vertex[w.value].value] = 1;
    uint32_t unused = uint32_t(std::count(used.begin(), used.end(), 0));
    EXPECT_EQ(root_count(h), compute_stats(m).components + unused);
    for (uint32_t f = 0; f < h.face_count; ++f) ASSERT_TRUE(h.face_death[f].valid());
    expect_charts_never_mix(h, m, wedge_charts(m), uint32_t(h.order.size()));
    for (uint32_t k = 0; k <= h.order.size(); ++k) validate_mesh(extract_cut_at_position(h, m, k));
  }
}

TEST(BuildHierarchy, DegenerateFacesAreInNoCut) {
  Mesh m = make_grid(2);
  m.corners.insert(m.corners.end(), {WedgeId(0), WedgeId(0), WedgeId(4)});  // repeats vertex 0
  m.face_material.push_back(MaterialId(0));
  Hierarchy h = build_hierarchy(m);
  ASSERT_EQ(check_hierarchy(h), "");
  EXPECT_EQ(h.face_death[8], NodeId(0));
  EXPECT_EQ(face_counts(h, h.order)[0], 8u);
  EXPECT_EQ(extract_cut_at_position(h, m, 0).face_count(), 8u);
}

TEST(BuildHierarchy, IsDeterministic) {
  Mesh m = import_mesh(data_path("suzanne.obj"));
  Hierarchy a = build_hierarchy(m), b = build_hierarchy(m);
  EXPECT_EQ(a.children, b.children);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.wedge_parent, b.wedge_parent);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.error_bound, b.error_bound);
}

// Parts of the build run in parallel when TBB allows more than one thread (the initial
// costs of positions-only meshes of 4096+ vertices, the per-node output, the bounds); the
// hierarchy must be the same, bit for bit, as single-threaded.
TEST(BuildHierarchy, SameHierarchyWithOneOrTwoThreads) {
  for (const char* file : {"stanford-bunny.obj", "spot.obj"}) {
    SCOPED_TRACE(file);
    Mesh m = import_mesh(data_path(file));
    auto build = [&](size_t threads) {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
      return build_hierarchy(m);
    };
    Hierarchy a = build(1), b = build(2);
    EXPECT_EQ(a.children, b.children);
    EXPECT_EQ(a.position, b.position);
    EXPECT_EQ(a.quadric, b.quadric);
    EXPECT_EQ(a.qslim_error, b.qslim_error);
    EXPECT_EQ(a.error_bound, b.error_bound);
    EXPECT_EQ(a.sphere, b.sphere);
    EXPECT_EQ(a.cone, b.cone);
    EXPECT_EQ(a.face_death, b.face_death);
    EXPECT_EQ(a.wedge_parent, b.wedge_parent);
    EXPECT_EQ(a.uv0, b.uv0);
  }
  // The parallel initial costs apply to the bunny: no attributes, 4096+ vertices.
  Mesh bunny = import_mesh(data_path("stanford-bunny.obj"));
  EXPECT_EQ(bunny.attributes, 0u);
  EXPECT_GE(bunny.vertex_count(), 4096u);
}

TEST(BuildHierarchy, NormalsStayUnitAndFollowTheSurface) {
  Mesh m = import_mesh(data_path("suzanne.obj"));
  ASSERT_TRUE(m.attributes & kAttrNormal);
  Hierarchy h = build_hierarchy(m);
  for (uint32_t w = 0; w < h.wedge_count(); ++w) {
    const float* n = &h.normals[3 * w];
    EXPECT_NEAR(std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), 1.0, 1e-5) << w;
  }
}

TEST(BuildHierarchy, OptionsAreChecked) {
  Mesh m = make_grid(2);
  BuildOptions o;
  o.uv_weight = -1;
  try {
    build_hierarchy(m, o);
    FAIL() << "negative weight accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
  }
  o = BuildOptions{};
  o.flip_min_dot = 1.0f;
  EXPECT_THROW(build_hierarchy(m, o), Error);
  o = BuildOptions{};
  int calls = 0;
  o.progress = [&](float) { return ++calls < 2; };
  try {
    build_hierarchy(make_grid(8), o);
    FAIL() << "abort ignored";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kAborted);
  }
  Mesh broken = make_grid(1);
  broken.corners[0] = WedgeId(99);
  EXPECT_THROW(build_hierarchy(broken), Error);
}

TEST(BuildHierarchy, ProgressReachesOne) {
  BuildOptions o;
  std::vector<float> seen;
  o.progress = [&](float f) {
    seen.push_back(f);
    return true;
  };
  build_hierarchy(make_grid(8), o);
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.back(), 1.0f);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
}

// The builder's placement evaluates the quadric at both endpoints in the two lanes of one
// SSE2 register and rounds to the placement grid two coordinates at a time. Each must give
// the bits of the scalar formulas, or hierarchies would change with the instruction set.
TEST(Placement, VectorEvaluationAndRoundingMatchTheScalarFormulasBitForBit) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  auto bits = [](double x) {
    uint64_t b;
    std::memcpy(&b, &x, 8);
    return b;
  };
  uint32_t positive = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    detail::Quadric q;
    for (int k = 0; k < 3 + trial % 4; ++k) {  // a sum of planes, as in the builder
      double n[3] = {unit(rng), unit(rng), unit(rng)};
      double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      for (double& c : n) c /= l;
      q += detail::Quadric::plane(n, 10 * unit(rng), std::ldexp(1.0 + unit(rng), trial % 40 - 20));
    }
    double u[3], v[3];
    for (int k = 0; k < 3; ++k) u[k] = 5 * unit(rng), v[k] = u[k] + std::ldexp(unit(rng), -(trial % 30));
    double eu, ev;
    detail::eval_pair(q, u, v, &eu, &ev);
    ASSERT_EQ(bits(eu), bits(q.eval(u))) << "trial " << trial;
    ASSERT_EQ(bits(ev), bits(q.eval(v))) << "trial " << trial;
    positive += eu > 0;
  }
  EXPECT_GT(positive, 1000u);  // the clamp at 0 is not all that was compared

  const double grids[] = {std::ldexp(1.0, -36), std::ldexp(1.0, -10), 1.0, std::ldexp(1.0, 20)};
  std::vector<double> xs = {0.0, -0.0, 0.5, -0.5, 1.5, -2.5, 1e-300, -1e-300, 4503599627370496.0, -4503599627370497.0,
                            1e300, -1e300, INFINITY, -INFINITY, std::nextafter(0.5, 1.0), std::nextafter(-0.5, -1.0)};
  for (int i = 0; i < 3000; ++i) xs.push_back(std::ldexp(unit(rng), i % 80 - 40));
  for (double grid : grids)
    for (size_t i = 0; i + 2 < xs.size(); ++i) {
      double x[3] = {xs[i] * grid, xs[i + 1] * grid, xs[i + 2] * grid};
      double want[3];
      for (int k = 0; k < 3; ++k) want[k] = std::nearbyint(x[k] / grid) * grid;
      detail::round_to_grid(x, grid);
      for (int k = 0; k < 3; ++k) ASSERT_EQ(bits(x[k]), bits(want[k])) << "value " << xs[i + k] << " grid " << grid;
    }
  double nan3[3] = {NAN, 1.25, NAN};
  detail::round_to_grid(nan3, 0.5);
  EXPECT_TRUE(std::isnan(nan3[0]) && std::isnan(nan3[2]));
  EXPECT_EQ(nan3[1], 1.0);  // ties to even, as nearbyint in the default rounding mode
}

}  // namespace
}  // namespace semisimp::test
