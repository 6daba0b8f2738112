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
