// renumber_depth_first (hierarchy_renumber.cpp): subtrees contiguous, the hierarchy valid,
// the same cuts and surfaces up to the id map, stable through .lodh, idempotent.
#include <gtest/gtest.h>

#include <algorithm>

#include "semisimp/authoring.h"
#include "test_models.h"

namespace semisimp::test {
namespace {

struct Renumbered {
  Mesh mesh;
  Hierarchy h;
  IdRenumbering map;
};

Renumbered renumbered(const Mesh& mesh, const Hierarchy& h, const DepthFirstOptions& o = {}) {
  Renumbered r{mesh, h, {}};
  renumber_depth_first(r.mesh, r.h, o, &r.map);
  return r;
}

// A seamed cube beside a grid: two trees, several wedges per vertex.
const BuiltModel& two_components() {
  static BuiltModel m = [] {
    BuiltModel b;
    Mesh cube = make_cube(true), grid = make_grid(3);
    b.mesh = cube;
    const uint32_t V = cube.vertex_count(), W = cube.wedge_count();
    for (size_t i = 0; i < grid.positions.size(); ++i) b.mesh.positions.push_back(grid.positions[i] + (i % 3 == 0 ? 3 : 0));
    for (VertexId v : grid.wedge_vertex) b.mesh.wedge_vertex.push_back(VertexId(v.value + V));
    b.mesh.uv0.insert(b.mesh.uv0.end(), grid.uv0.begin(), grid.uv0.end());
    if (!cube.normals.empty()) b.mesh.normals.insert(b.mesh.normals.end(), grid.normals.begin(), grid.normals.end());
    for (WedgeId w : grid.corners) b.mesh.corners.push_back(WedgeId(w.value + W));
    b.mesh.face_material.insert(b.mesh.face_material.end(), grid.face_material.begin(), grid.face_material.end());
    b.h = build_hierarchy(b.mesh);
    return b;
  }();
  return m;
}

std::vector<const BuiltModel*> models() {
  return {&built_model("cow.obj"), &built_model("spot.obj"), &built_model("teapot.obj"), &two_components()};
}

TEST(RenumberDepthFirst, SubtreesAreContiguousRangesAndTheHierarchyStaysValid) {
  for (const BuiltModel* m : models()) {
    const Renumbered r = renumbered(m->mesh, m->h);
    const Hierarchy& h = r.h;
    ASSERT_EQ(check_hierarchy(h), "");
    validate_mesh(r.mesh);
    const uint32_t L = h.leaf_count, N = h.node_count();
    ASSERT_EQ(L, m->h.leaf_count);
    // Leaf range [lo, lo + leaves) and interior count of every subtree, children first.
    std::vector<uint32_t> lo(N), leaves(N), interior(N);
    for (uint32_t n = 0; n < N; ++n) {
      if (n < L) {
        lo[n] = n, leaves[n] = 1, interior[n] = 0;
        continue;
      }
      const uint32_t a = h.children[2 * size_t(n)].value, b = h.children[2 * size_t(n) + 1].value;
      ASSERT_EQ(lo[a] + leaves[a], lo[b]) << "node " << n << ": child 1's leaves do not follow child 0's";
      lo[n] = lo[a];
      leaves[n] = leaves[a] + leaves[b];
      interior[n] = interior[a] + interior[b] + 1;
      // Post-order: the subtree's interior nodes are the range ending at n.
      if (b >= L) {
        ASSERT_EQ(b, n - 1) << "node " << n;
      }
      if (a >= L) {
        ASSERT_EQ(a, n - 1 - interior[b]) << "node " << n;
      }
    }
    // Trees one after another in leaf order, and the walk numbered every leaf.
    uint32_t next = 0;
    std::vector<std::pair<uint32_t, uint32_t>> trees;
    for (uint32_t n = 0; n < N; ++n)
      if (!h.parent[n].valid()) trees.push_back({lo[n], leaves[n]});
    std::sort(trees.begin(), trees.end());
    for (auto [first, count] : trees) {
      ASSERT_EQ(first, next);
      next += count;
    }
    EXPECT_EQ(next, L);
    // Wedges by node, faces by death node (never-dying faces last).
    for (uint32_t w = 1; w < h.wedge_count(); ++w)
      if (w != h.leaf_wedge_count) {
        ASSERT_LE(h.wedge_node[w - 1].value, h.wedge_node[w].value) << "wedge " << w;
      }
    auto death = [&](uint32_t f) { return h.face_death[f].valid() ? h.face_death[f].value : N; };
    for (uint32_t f = 1; f < h.face_count; ++f) ASSERT_LE(death(f - 1), death(f)) << "face " << f;
  }
}

TEST(RenumberDepthFirst, GivesTheSameCutsAndSurfacesUpToTheMap) {
  for (const BuiltModel* m : models()) {
    const Renumbered r = renumbered(m->mesh, m->h);
    const Hierarchy& a = m->h;
    const Hierarchy& b = r.h;
    const uint32_t I = a.interior_count();
    // Per node and per face, the values travel with the id.
    for (uint32_t n = 0; n < a.node_count(); ++n) {
      const uint32_t k = r.map.node[n];
      ASSERT_EQ(a.error_bound[n], b.error_bound[k]);
      for (int i = 0; i < 3; ++i) ASSERT_EQ(a.position[3 * size_t(n) + i], b.position[3 * size_t(k) + i]);
      ASSERT_EQ(a.faces_removed[n], b.faces_removed[k]);
    }
    for (uint32_t i = 0; i < I; ++i) ASSERT_EQ(r.map.node[a.order[i].value], b.order[i].value);
    EXPECT_EQ(face_counts(a, a.order), face_counts(b, b.order));
    // The same cuts: order-list positions and an error cut.
    std::vector<AppliedSet> cuts_a, cuts_b;
    for (uint32_t k : {0u, I / 3, I / 2, I - 5, I}) {
      cuts_a.push_back(applied_at_position(a, a.order, k));
      cuts_b.push_back(applied_at_position(b, b.order, k));
    }
    const float e = a.error_bound[a.order[I / 2].value];
    cuts_a.push_back(cut_for_error(a, e));
    cuts_b.push_back(cut_for_error(b, e));
    for (size_t c = 0; c < cuts_a.size(); ++c) {
      for (uint32_t n = a.leaf_count; n < a.node_count(); ++n)
        ASSERT_EQ(cuts_a[c][n], cuts_b[c][r.map.node[n]]) << "cut " << c << " node " << n;
      // The same surface: each face of cut a is the mapped face of cut b, corner positions
      // and UVs bit for bit.
      CutMapping ma, mb;
      const Mesh sa = extract_cut(a, m->mesh, cuts_a[c], &ma), sb = extract_cut(b, r.mesh, cuts_b[c], &mb);
      ASSERT_EQ(sa.face_count(), sb.face_count());
      std::vector<uint32_t> out_b(b.face_count, ~0u);
      for (uint32_t f = 0; f < sb.face_count(); ++f) out_b[mb.face_source[f].value] = f;
      for (uint32_t f = 0; f < sa.face_count(); ++f) {
        const uint32_t g = out_b[r.map.face[ma.face_source[f].value]];
        ASSERT_NE(g, ~0u) << "cut " << c << ": face " << ma.face_source[f].value << " missing";
        for (uint32_t k = 0; k < 3; ++k) {
          const WedgeId wa = sa.corners[3 * size_t(f) + k], wb = sb.corners[3 * size_t(g) + k];
          ASSERT_EQ(r.map.wedge[ma.wedge_source[wa.value].value], mb.wedge_source[wb.value].value);
          const uint32_t va = sa.wedge_vertex[wa.value].value, vb = sb.wedge_vertex[wb.value].value;
          for (int i = 0; i < 3; ++i) ASSERT_EQ(sa.positions[3 * size_t(va) + i], sb.positions[3 * size_t(vb) + i]);
          for (size_t i = 0; i < 2 && !sa.uv0.empty(); ++i)
            ASSERT_EQ(sa.uv0[2 * size_t(wa.value) + i], sb.uv0[2 * size_t(wb.value) + i]);
        }
      }
    }
  }
}

TEST(RenumberDepthFirst, IsTheIdentityTheSecondTimeAndCanKeepTheBuildOrder) {
  for (const BuiltModel* m : models()) {
    const Renumbered once = renumbered(m->mesh, m->h);
    const Renumbered twice = renumbered(once.mesh, once.h);
    for (uint32_t n = 0; n < once.h.node_count(); ++n) ASSERT_EQ(twice.map.node[n], n);
    for (uint32_t w = 0; w < once.h.wedge_count(); ++w) ASSERT_EQ(twice.map.wedge[w], w);
    for (uint32_t f = 0; f < once.h.face_count; ++f) ASSERT_EQ(twice.map.face[f], f);
    EXPECT_EQ(twice.h.children, once.h.children);
    EXPECT_EQ(twice.mesh.corners, once.mesh.corners);
    // Post-order moves interior nodes (the order list is no longer the id order), and the
    // build order is recorded, so the automatic order list is still the order list...
    Hierarchy ids_only = once.h;
    ids_only.build_order.clear();
    EXPECT_NE(once.h.order, automatic_order(ids_only));
    EXPECT_FALSE(once.h.build_order.empty());
    EXPECT_EQ(once.h.order, automatic_order(once.h));
    // ...build order keeps them (nothing to record), and with them the automatic order list.
    DepthFirstOptions keep;
    keep.interior_post_order = false;
    const Renumbered kept = renumbered(m->mesh, m->h, keep);
    ASSERT_EQ(check_hierarchy(kept.h), "");
    for (uint32_t n = m->h.leaf_count; n < m->h.node_count(); ++n) ASSERT_EQ(kept.map.node[n], n);
    EXPECT_EQ(kept.h.order, automatic_order(kept.h));
    EXPECT_TRUE(kept.h.build_order.empty());
    for (uint32_t n = 0; n < m->h.leaf_count; ++n) ASSERT_EQ(kept.map.node[n], once.map.node[n]);
  }
}

TEST(RenumberDepthFirst, RoundTripsThroughLodhFilesWithItsIds) {
  const BuiltModel& m = built_model("spot.obj");
  const Renumbered r = renumbered(m.mesh, m.h);
  const std::string dir = temp_dir();
  for (int flat = 0; flat < 2; ++flat) {
    LodhWriteOptions o;
    o.flat = flat;
    o.exact = !flat;
    write_lodh(dir + "/dfs.lodh", r.mesh, r.h, o);
    Mesh mesh;
    Hierarchy h;
    read_lodh(dir + "/dfs.lodh", mesh, h);
    SCOPED_TRACE(flat ? "flat" : "packed exact");
    ASSERT_EQ(check_hierarchy(h), "");
    EXPECT_EQ(h.children, r.h.children);
    EXPECT_EQ(h.order, r.h.order);
    EXPECT_EQ(h.build_order, r.h.build_order);
    EXPECT_EQ(automatic_order(h), h.order) << "a fresh depth-first file's order list is automatic";
    EXPECT_EQ(h.face_death, r.h.face_death);
    EXPECT_EQ(h.wedge_node, r.h.wedge_node);
    EXPECT_EQ(h.wedge_parent, r.h.wedge_parent);
    EXPECT_EQ(h.position, r.h.position);
    EXPECT_EQ(h.uv0, r.h.uv0);
    EXPECT_EQ(mesh.corners, r.mesh.corners);
    EXPECT_EQ(mesh.positions, r.mesh.positions);
  }
}

TEST(RenumberDepthFirst, RefusesAMeshThatIsNotTheHierarchysSource) {
  const BuiltModel& spot = built_model("spot.obj");
  Mesh cow = built_model("cow.obj").mesh;
  Hierarchy h = spot.h;
  try {
    renumber_depth_first(cow, h);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidData);
    EXPECT_NE(std::string(e.what()).find("renumber_depth_first: the mesh"), std::string::npos) << e.what();
  }
  EXPECT_EQ(h.children, spot.h.children) << "nothing changed";
  Mesh mesh = spot.mesh;
  h.children[2 * size_t(h.leaf_count)] = NodeId(h.node_count() + 5);
  EXPECT_THROW(renumber_depth_first(mesh, h), Error);
}

}  // namespace
}  // namespace semisimp::test
