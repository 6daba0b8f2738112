// Order lists, cuts, extraction and per-node bounds (hierarchy_cut.cpp,
// hierarchy_bounds.cpp), checked against slow references on small meshes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "semisimp/authoring.h"
#include "test_hierarchy_support.h"
#include "test_support.h"

namespace semisimp::test {
namespace {

// Compares an extracted cut with the reference, face by face in original order.
void expect_same_cut(const Hierarchy& h, const Mesh& cut, const CutMapping& map, const ReferenceCut& ref) {
  uint32_t i = 0;
  for (uint32_t f = 0; f < ref.alive.size(); ++f) {
    if (!ref.alive[f]) continue;
    ASSERT_LT(i, cut.face_count()) << "the reference keeps more faces";
    ASSERT_EQ(map.face_source[i].value, f);
    for (int k = 0; k < 3; ++k) {
      uint32_t w = cut.corners[3 * i + k].value;
      uint32_t v = cut.wedge_vertex[w].value;
      ASSERT_EQ(map.vertex_node[v].value, ref.node[3 * f + k]) << "face " << f;
      ASSERT_EQ(map.wedge_source[w].value, ref.wedge[3 * f + k]) << "face " << f;
      for (int c = 0; c < 3; ++c) ASSERT_EQ(cut.positions[3 * v + c], h.position[3 * ref.node[3 * f + k] + c]);
    }
    ++i;
  }
  ASSERT_EQ(i, cut.face_count()) << "the extraction keeps more faces";
}

TEST(Hierarchy, OrderListRespectsThePartialOrder) {
  Mesh m = import_mesh(data_path("suzanne.obj"));
  Hierarchy h = build_hierarchy(m);
  ASSERT_EQ(check_order(h, h.order), "");
  std::vector<uint32_t> at(h.node_count(), ~0u);
  for (uint32_t i = 0; i < h.order.size(); ++i) at[h.order[i].value] = i;
  for (NodeId n : h.order)
    for (int k = 0; k < 2; ++k) {
      NodeId c = h.children[2 * n.value + k];
      if (!h.is_leaf(c)) {
        EXPECT_LT(at[c.value], at[n.value]);
      }
    }
  // Violations are found and named.
  std::vector<NodeId> bad = h.order;
  uint32_t p = h.parent[h.order[0].value].value;  // the first collapse's parent
  std::swap(bad[0], bad[at[p]]);
  EXPECT_NE(check_order(h, bad).find("before its child " + std::to_string(h.order[0].value)), std::string::npos)
      << check_order(h, bad);
  bad = h.order;
  bad[1] = bad[0];
  EXPECT_NE(check_order(h, bad).find("twice"), std::string::npos);
  bad = h.order;
  bad.pop_back();
  EXPECT_NE(check_order(h, bad), "");
}

TEST(Hierarchy, ExtractingAtKEqualsApplyingKCollapses) {
  std::vector<Mesh> meshes = {subdivided_cube(2, true), make_grid(3), import_mesh(data_path("suzanne.obj"))};
  for (const Mesh& m : meshes) {
    Hierarchy h = build_hierarchy(m);
    ASSERT_EQ(check_hierarchy(h), "");
    ReferenceCut ref(h, m);
    std::vector<uint32_t> counts = face_counts(h, h.order);
    uint32_t n = uint32_t(h.order.size());
    uint32_t stride = n > 60 ? n / 30 : 1;
    for (uint32_t k = 0; k <= n; ++k) {
      if (k > 0) ref.apply(h, h.order[k - 1]);
      if (k % stride && k != n) continue;
      SCOPED_TRACE("position " + std::to_string(k));
      CutMapping map;
      Mesh cut = extract_cut_at_position(h, m, k, &map);
      validate_mesh(cut);
      EXPECT_EQ(cut.face_count(), counts[k]);
      expect_same_cut(h, cut, map, ref);
    }
  }
}

// The key fact behind face_death: a cut's faces depend on the applied set only, not on the
// order the collapses were applied in.
TEST(Hierarchy, AnyValidCutMatchesCollapsesInAnyOrder) {
  Mesh m = import_mesh(data_path("suzanne.obj"));
  Hierarchy h = build_hierarchy(m);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 4; ++trial) {
    // A random downward-closed set: each interior node applied with probability q when both
    // children are.
    double q = 0.6 + 0.1 * trial;
    AppliedSet applied(h.node_count(), 0);
    std::fill(applied.begin(), applied.begin() + h.leaf_count, uint8_t(1));
    std::vector<NodeId> chosen;
    for (uint32_t n = h.leaf_count; n < h.node_count(); ++n) {
      bool ok = applied[h.children[2 * n].value] && applied[h.children[2 * n + 1].value];
      if (ok && std::uniform_real_distribution<double>(0, 1)(rng) < q) applied[n] = 1, chosen.push_back(NodeId(n));
    }
    ASSERT_EQ(check_cut(h, applied), "");
    // Apply them in a random order that still respects the partial order: repeatedly
    // pick a random ready node.
    ReferenceCut ref(h, m);
    std::vector<uint8_t> done(h.node_count(), 0);
    std::fill(done.begin(), done.begin() + h.leaf_count, uint8_t(1));
    std::vector<NodeId> ready;
    auto is_ready = [&](NodeId n) {
      return done[h.children[2 * n.value].value] && done[h.children[2 * n.value + 1].value];
    };
    for (NodeId n : chosen)
      if (is_ready(n)) ready.push_back(n);
    while (!ready.empty()) {
      size_t i = std::uniform_int_distribution<size_t>(0, ready.size() - 1)(rng);
      NodeId n = ready[i];
      ready.erase(ready.begin() + long(i));
      ref.apply(h, n);
      done[n.value] = 1;
      NodeId p = h.parent[n.value];
      if (p.valid() && applied[p.value] && is_ready(p)) ready.push_back(p);
    }
    CutMapping map;
    Mesh cut = extract_cut(h, m, applied, &map);
    validate_mesh(cut);
    expect_same_cut(h, cut, map, ref);
  }
  AppliedSet broken(h.node_count(), 0);
  broken[h.order.back().value] = 1;
  EXPECT_NE(check_cut(h, broken), "");
  EXPECT_THROW(extract_cut(h, m, broken), Error);
}

TEST(Hierarchy, PositionsForFaceCountAndError) {
  Mesh m = import_mesh(data_path("cow.obj"));
  Hierarchy h = build_hierarchy(m);
  std::vector<uint32_t> counts = face_counts(h, h.order);
  ASSERT_EQ(counts.size(), h.order.size() + 1);
  EXPECT_EQ(counts[0], m.face_count());
  EXPECT_TRUE(std::is_sorted(counts.rbegin(), counts.rend()));
  for (uint32_t target : {6000u, 5804u, 5803u, 2902u, 588u, 100u, 1u, 0u}) {
    uint32_t k = position_for_face_count(h, target);
    EXPECT_LE(counts[k], target);
    if (k > 0) {
      EXPECT_GT(counts[k - 1], target);
    }
  }
  EXPECT_EQ(extract_cut_at_position(h, m, position_for_face_count(h, 588)).face_count(),
            counts[position_for_face_count(h, 588)]);
  for (float e : {0.0f, 0.01f, 0.1f, 1.0f, 1e9f}) {
    uint32_t k = position_for_error(h, e);
    for (uint32_t i = 0; i < k; ++i) ASSERT_LE(h.error_bound[h.order[i].value], e);
    if (k < h.order.size()) {
      EXPECT_GT(h.error_bound[h.order[k].value], e);
    }
  }
  EXPECT_EQ(position_for_error(h, 1e30f), h.order.size());
}

// Point samples of an original face (corners, edge points, interior points).
std::vector<std::array<double, 3>> barycentric_samples() {
  std::vector<std::array<double, 3>> s;
  const int n = 4;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; i + j <= n; ++j) s.push_back({double(i) / n, double(j) / n, double(n - i - j) / n});
  return s;
}

void expect_error_bound_holds(const Mesh& m, const std::vector<double>& fractions) {
  Hierarchy h = build_hierarchy(m);
  ASSERT_EQ(check_hierarchy(h), "");
  std::vector<uint32_t> counts = face_counts(h, h.order);
  auto samples = barycentric_samples();
  for (double fr : fractions) {
    uint32_t k = position_for_face_count(h, uint32_t(fr * m.face_count()));
    SCOPED_TRACE("position " + std::to_string(k) + ", " + std::to_string(counts[k]) + " faces");
    AppliedSet applied = applied_at_position(h, h.order, k);
    Mesh cut = extract_cut(h, m, applied);
    ASSERT_GT(cut.face_count(), 0u);
    std::vector<uint32_t> cutnode(h.node_count());
    for (uint32_t n = h.node_count(); n-- > 0;) {
      NodeId p = h.parent[n];
      cutnode[n] = p.valid() && applied[p.value] ? cutnode[p.value] : n;
    }
    double worst_ratio = 0;
    for (uint32_t f = 0; f < m.face_count(); ++f) {
      const float* c[3];
      float bound = 0;
      for (int j = 0; j < 3; ++j) {
        uint32_t v = m.corner_vertex(FaceId(f), j).value;
        c[j] = &m.positions[3 * v];
        bound = std::max(bound, h.error_bound[cutnode[v]]);
      }
      for (auto& b : samples) {
        double p[3];
        for (int a = 0; a < 3; ++a) p[a] = b[0] * c[0][a] + b[1] * c[1][a] + b[2] * c[2][a];
        double d = distance_to_mesh(p, cut);
        ASSERT_LE(d, double(bound) * (1 + 1e-5) + 1e-7) << "face " << f;
        if (bound > 0) worst_ratio = std::max(worst_ratio, d / bound);
      }
    }
    ::testing::Test::RecordProperty("worst_distance_over_bound_" + std::to_string(k), std::to_string(worst_ratio));
  }
}

TEST(Hierarchy, ErrorBoundHoldsOnSubdividedCube) {
  expect_error_bound_holds(subdivided_cube(4, false), {0.5, 0.2, 0.12, 0.05});
}

TEST(Hierarchy, ErrorBoundHoldsOnSuzanne) {
  expect_error_bound_holds(import_mesh(data_path("suzanne.obj")), {0.7, 0.3, 0.1, 0.03});
}

TEST(Hierarchy, ErrorBoundHoldsOnCow) {
  Mesh cow = import_mesh(data_path("cow.obj"));
  expect_error_bound_holds(cow, {0.1, 0.02});
}

TEST(Hierarchy, BoundsAreMonotoneAndEnclose) {
  Mesh m = import_mesh(data_path("suzanne.obj"));
  Hierarchy h = build_hierarchy(m);
  // Leaves of every node, by walking down (small model: quadratic is fine).
  std::vector<std::vector<uint32_t>> leaves(h.node_count());
  for (uint32_t n = 0; n < h.node_count(); ++n) {
    if (n < h.leaf_count) {
      leaves[n] = {n};
      continue;
    }
    for (int k = 0; k < 2; ++k) {
      auto& c = leaves[h.children[2 * n + k].value];
      leaves[n].insert(leaves[n].end(), c.begin(), c.end());
    }
  }
  // Face normals around each leaf.
  std::vector<std::vector<std::array<double, 3>>> normals(h.leaf_count);
  for (uint32_t f = 0; f < m.face_count(); ++f) {
    uint32_t v[3];
    for (int k = 0; k < 3; ++k) v[k] = m.corner_vertex(FaceId(f), k).value;
    const float* a = &m.positions[3 * v[0]];
    const float* b = &m.positions[3 * v[1]];
    const float* c = &m.positions[3 * v[2]];
    double e1[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
    double e2[3] = {double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
    std::array<double, 3> n = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                               e1[0] * e2[1] - e1[1] * e2[0]};
    double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (l == 0) continue;
    for (double& x : n) x /= l;
    for (uint32_t x : v) normals[x].push_back(n);
  }
  for (uint32_t n = 0; n < h.node_count(); ++n) {
    const float* s = &h.sphere[4 * n];
    const float* p = &h.position[3 * n];
    const float* cone = &h.cone[4 * n];
    NodeId par = h.parent[n];
    if (par.valid()) {
      ASSERT_GE(h.error_bound[par.value], h.error_bound[n]);
    }
    auto d = [](const float* a, const float* b) {
      return std::sqrt(double(a[0] - b[0]) * (a[0] - b[0]) + double(a[1] - b[1]) * (a[1] - b[1]) +
                       double(a[2] - b[2]) * (a[2] - b[2]));
    };
    ASSERT_LE(d(s, p), s[3] * (1 + 1e-6)) << n;
    for (uint32_t l : leaves[n]) {
      const float* q = &h.position[3 * l];
      ASSERT_LE(d(s, q), s[3] * (1 + 1e-6) + 1e-7) << n;
      ASSERT_LE(d(p, q), h.error_bound[n] * (1 + 1e-6) + 1e-7) << n;
      for (auto& nn : normals[l]) ASSERT_GE(cone[0] * nn[0] + cone[1] * nn[1] + cone[2] * nn[2], cone[3] - 1e-5) << n;
    }
  }
  for (uint32_t v = 0; v < h.leaf_count; ++v) EXPECT_EQ(h.error_bound[v], 0.0f);
}

TEST(Hierarchy, CheckHierarchyFindsCorruption) {
  Hierarchy h = build_hierarchy(make_grid(3));
  ASSERT_EQ(check_hierarchy(h), "");
  Hierarchy bad = h;
  bad.parent[0] = NodeId(h.leaf_count + 100000);
  EXPECT_NE(check_hierarchy(bad), "");
  bad = h;
  bad.faces_removed[h.leaf_count] += 1;
  EXPECT_NE(check_hierarchy(bad).find("faces_removed"), std::string::npos);
  bad = h;
  bad.error_bound[h.order.back().value] = -1;
  EXPECT_NE(check_hierarchy(bad), "");
  bad = h;
  bad.wedge_parent.pop_back();
  EXPECT_NE(check_hierarchy(bad).find("wedge_parent"), std::string::npos);
  bad = h;
  std::swap(bad.order.front(), bad.order.back());
  EXPECT_NE(check_hierarchy(bad), "");
  bad = h;
  bad.quadric.clear();  // stored without quadrics: still valid
  EXPECT_EQ(check_hierarchy(bad), "");
  bad.quadric.resize(7);
  EXPECT_NE(check_hierarchy(bad).find("quadric"), std::string::npos);
}

TEST(Hierarchy, ExtractionKeepsMaterialsAndChecksItsSource) {
  Mesh m = subdivided_cube(2, true);
  for (uint32_t f = 0; f < m.face_count(); ++f) m.face_material[f] = MaterialId(f / 8 % 2);
  m.materials.resize(2);
  m.materials[1].name = "second";
  m.source_path = "/some/where/model.obj";
  Hierarchy h = build_hierarchy(m);
  CutMapping map;
  Mesh cut = extract_cut_at_position(h, m, uint32_t(h.order.size() / 2), &map);
  EXPECT_EQ(cut.materials.size(), 2u);
  EXPECT_EQ(cut.source_path, m.source_path);
  for (uint32_t f = 0; f < cut.face_count(); ++f)
    EXPECT_EQ(cut.face_material[f], m.face_material[map.face_source[f].value]);
  EXPECT_THROW(extract_cut_at_position(h, make_grid(2), 0), Error);
  Mesh all = extract_cut_at_position(h, m, 0);
  EXPECT_EQ(all.face_count(), m.face_count());
  for (uint32_t f = 0; f < m.face_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = all.corners[3 * f + k].value, b = m.corners[3 * f + k].value;
      for (int c = 0; c < 3; ++c)
        EXPECT_EQ(all.positions[3 * all.wedge_vertex[a].value + c], m.positions[3 * m.wedge_vertex[b].value + c]);
      EXPECT_EQ(all.uv0[2 * a], m.uv0[2 * b]);
      EXPECT_EQ(all.uv0[2 * a + 1], m.uv0[2 * b + 1]);
    }
  EXPECT_EQ(extract_cut_at_position(h, m, uint32_t(h.order.size())).face_count(), 0u);
}

}  // namespace
}  // namespace semisimp::test
