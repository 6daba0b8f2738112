// Vertex partitions for segmented simplification (partition.cpp).
#include <gtest/gtest.h>

#include <set>

#include "semisimp/authoring.h"
#include "test_support.h"

namespace semisimp::test {
namespace {

TEST(Partition, CubeWithSeamsSplitsIntoChartsAndCornersTakeTheLowest) {
  Mesh cube = make_cube(true);
  std::vector<uint32_t> l = partition_vertices(cube, PartitionBy::kUVChart);
  ASSERT_EQ(l.size(), 8u);
  // Every corner of the cube touches three sides: it takes the lowest of their charts, so
  // fewer than six labels remain, but more than one.
  std::set<uint32_t> labels(l.begin(), l.end());
  EXPECT_GT(labels.size(), 1u);
  EXPECT_LE(labels.size(), 6u);
  // Without seams the cube is one chart.
  std::vector<uint32_t> one = partition_vertices(make_cube(false), PartitionBy::kUVChart);
  EXPECT_EQ(std::set<uint32_t>(one.begin(), one.end()), std::set<uint32_t>{0});
}

TEST(Partition, MaterialsAndSkinningJoints) {
  Mesh grid = make_grid(4);  // 5x5 vertices, 32 faces, x in [0, 1]
  grid.materials.resize(2);
  for (uint32_t f = 0; f < grid.face_count(); ++f) {
    float cx = 0;
    for (int k = 0; k < 3; ++k) cx += grid.positions[3 * grid.corner_vertex(FaceId(f), k).value] / 3;
    grid.face_material[f] = MaterialId(cx > 0.5f ? 1 : 0);
  }
  std::vector<uint32_t> m = partition_vertices(grid, PartitionBy::kMaterial);
  for (uint32_t v = 0; v < grid.vertex_count(); ++v) {
    float x = grid.positions[3 * v];
    EXPECT_EQ(m[v], x > 0.5f + 1e-6f ? 1u : 0u) << "vertex " << v << " at x " << x;  // the border joins 0
  }
  EXPECT_THROW(partition_vertices(grid, PartitionBy::kSkin), Error);
  grid.attributes |= kAttrJoints | kAttrWeights;
  grid.joints.assign(4 * grid.wedge_count(), 0);
  grid.weights.assign(4 * grid.wedge_count(), 0.0f);
  for (uint32_t w = 0; w < grid.wedge_count(); ++w) {
    float x = grid.positions[3 * grid.wedge_vertex[w].value];
    grid.joints[4 * w] = 3, grid.joints[4 * w + 1] = 5;
    grid.weights[4 * w] = 1 - x, grid.weights[4 * w + 1] = x;
  }
  std::vector<uint32_t> j = partition_vertices(grid, PartitionBy::kSkin);
  for (uint32_t v = 0; v < grid.vertex_count(); ++v) {
    float x = grid.positions[3 * v];
    EXPECT_EQ(j[v], x > 0.5f ? 5u : 3u) << "vertex " << v;  // a tie (x = 0.5) goes to the lower joint
  }
}

}  // namespace
}  // namespace semisimp::test

namespace semisimp::test {
namespace {

// The builder's partition constraint with `labels` on `mesh`: every collapse before the
// first merge stays within one label, at that point label `one` is one node (its region is
// connected), and no cut face before it mixes labels unless its original face did.
void expect_partitions_respected(const Mesh& mesh, const std::vector<uint32_t>& labels, uint32_t one) {
  BuildOptions o;
  o.partition = labels;
  Hierarchy h = build_hierarchy(mesh, o);
  ASSERT_EQ(check_hierarchy(h), "");
  const uint32_t L = h.leaf_count, N = h.node_count();
  std::vector<uint32_t> label(N);  // its leaves' label, or ~0u when they differ
  for (uint32_t n = 0; n < L; ++n) label[n] = labels[n];
  uint32_t first_mixed = ~0u;
  for (uint32_t i = 0; i < h.order.size(); ++i) {
    uint32_t n = h.order[i].value, a = h.children[2 * n].value, b = h.children[2 * n + 1].value;
    label[n] = label[a] == label[b] ? label[a] : ~0u;
    if (label[n] == ~0u && first_mixed == ~0u) first_mixed = i;
  }
  ASSERT_NE(first_mixed, ~0u) << "the partitions merge in the end";
  AppliedSet applied = applied_at_position(h, h.order, first_mixed);
  uint32_t pure_nodes = 0;
  for (uint32_t n = 0; n < N; ++n) {
    bool is_applied = n < L || applied[n];
    bool cut = is_applied && (!h.parent[n].valid() || !applied[h.parent[n].value]);
    if (cut && label[n] == one) ++pure_nodes;
  }
  EXPECT_EQ(pure_nodes, 1u) << "partition " << one << " is one node when the partitions start to merge";
  // A border face dies once two of its corners on one side meet, so look at several cuts.
  uint32_t mixed_faces = 0;
  for (uint32_t k : {first_mixed / 4, first_mixed / 2, 3 * first_mixed / 4, first_mixed}) {
    CutMapping map;
    Mesh cut = extract_cut_at_position(h, mesh, k, &map);
    for (uint32_t f = 0; f < cut.face_count(); ++f) {
      std::set<uint32_t> ls;
      for (int j = 0; j < 3; ++j)
        ls.insert(label[map.vertex_node[cut.wedge_vertex[cut.corners[3 * f + j].value].value].value]);
      if (ls.size() > 1) {
        ++mixed_faces;
        std::set<uint32_t> orig;
        for (int j = 0; j < 3; ++j) orig.insert(labels[mesh.corner_vertex(map.face_source[f], j).value]);
        EXPECT_GT(orig.size(), 1u) << "position " << k << ": cut face " << f << " mixes labels its original did not";
      }
    }
  }
  EXPECT_GT(mixed_faces, 0u);
}

TEST(Partition, TheBuilderSimplifiesEachPartitionToOneNodeBeforeMerging) {
  Mesh mesh = import_mesh(data_path("cow.obj"));
  const float c[3] = {4.7f, 1.5f, 0.0f}, r = 1.7f;
  std::vector<uint32_t> labels(mesh.vertex_count(), 0);
  for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
    const float* p = &mesh.positions[3 * v];
    float d2 = (p[0] - c[0]) * (p[0] - c[0]) + (p[1] - c[1]) * (p[1] - c[1]) + (p[2] - c[2]) * (p[2] - c[2]);
    labels[v] = d2 <= r * r ? 1 : 0;
  }
  expect_partitions_respected(mesh, labels, 1);  // the head (the horn tips are outside the sphere)
  BuildOptions o;
  o.partition.assign(5, 0);  // a wrong-sized partition is refused
  EXPECT_THROW(build_hierarchy(mesh, o), Error);
}

// The animation case (§1): a tube skinned to two joints keeps its joint border.
TEST(Partition, ASkinnedModelKeepsItsJointBorder) {
  Mesh mesh = import_mesh(data_path("skinned_cylinder.gltf"));
  ASSERT_EQ(mesh.attributes & (kAttrJoints | kAttrWeights), kAttrJoints | kAttrWeights);
  std::vector<uint32_t> labels = partition_vertices(mesh, PartitionBy::kSkin);
  uint32_t upper = 0;
  for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
    EXPECT_EQ(labels[v], mesh.positions[3 * v + 1] > 1.0f + 1e-5f ? 1u : 0u) << "vertex " << v;
    upper += labels[v];
  }
  EXPECT_GT(upper, 300u);
  expect_partitions_respected(mesh, labels, 0);
  expect_partitions_respected(mesh, labels, 1);
}

}  // namespace
}  // namespace semisimp::test
