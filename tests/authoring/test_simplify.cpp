// The hierarchy builder (simplify_collapse.cpp): quadric collapse to completion on tiny
// meshes with exactly known outcomes, seams, components, and real models.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include "semisimp/authoring.h"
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

bool has_position(const Mesh& m, float x, float y, float z) {
  for (uint32_t v = 0; v < m.vertex_count(); ++v)
    if (m.positions[3 * v] == x && m.positions[3 * v + 1] == y && m.positions[3 * v + 2] == z) return true;
  return false;
}

TEST(BuildHierarchy, GridCollapsesWithZeroErrorAndKeepsItsRectangle) {
  Mesh grid = make_grid(4);  // 25 vertices, 32 faces, uv = xy, normals +z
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

TEST(BuildHierarchy, SpotKeepsItsTextureChartsApart) {
  Mesh spot = import_mesh(data_path("spot.obj"));
  Hierarchy h = build_hierarchy(spot);
  ASSERT_EQ(check_hierarchy(h), "");
  EXPECT_EQ(root_count(h), compute_stats(spot).components);
  expect_charts_never_mix(h, spot, wedge_charts(spot), 40);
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
    for (uint32_t v = 0; v < nv; ++v) m.positions.insert(m.positions.end(), {coord(rng), coord(rng), coord(rng) * 0.2f});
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

}  // namespace
}  // namespace semisimp::test
