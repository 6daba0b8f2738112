// The builder's queue (simplify_collapse.cpp, NodeHeap: one entry per node owning an edge,
// an edge owned by its lower endpoint) must pop edges in the total order (cost, u, v) with
// u < v, the order a plain queue of edges would give: the hierarchy is then the same as with
// the queue of edges it replaced, and the same for every thread count. On a flat grid with
// no boundary planes every cost is exactly 0, so the order comes from the endpoint ids
// alone: the first collapses must be the least legal edges by (u, v).
#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include "semisimp/authoring.h"
#include "test_support.h"

namespace semisimp::test {
namespace {

// make_grid's positions and faces without attributes, so no attribute term enters a cost.
Mesh flat_grid(uint32_t n) {
  Mesh m = make_grid(n);
  m.attributes = 0;
  m.normals.clear();
  m.uv0.clear();
  return m;
}

TEST(BuildQueue, EqualCostsGoInEndpointOrder) {
  const Mesh mesh = flat_grid(4);  // 5 × 5 vertices, row-major; quads split along (a, d)
  BuildOptions bo;
  bo.boundary_weight = 0;  // only the face planes z = 0: every placement costs 0 exactly
  const Hierarchy h = build_hierarchy(mesh, bo);
  ASSERT_EQ(check_hierarchy(h), "");
  const uint32_t V = h.leaf_count;
  ASSERT_EQ(V, 25u);
  for (uint32_t n = V; n < h.node_count(); ++n) EXPECT_EQ(h.qslim_error[n], 0.0f) << "node " << n;
  // The least edge is (0, 1): corner 0's lowest neighbour, a border edge whose collapse is legal.
  EXPECT_EQ(h.children[2 * size_t(V)].value, 0u);
  EXPECT_EQ(h.children[2 * size_t(V) + 1].value, 1u);
  // Then 0 and 1 are gone; vertex 2's lowest neighbour is 3 (1 became node 25).
  EXPECT_EQ(h.children[2 * size_t(V + 1)].value, 2u);
  EXPECT_EQ(h.children[2 * size_t(V + 1) + 1].value, 3u);
  // Every collapse joins its pair in ascending id order (u < v).
  for (uint32_t n = V; n < h.node_count(); ++n)
    EXPECT_LT(h.children[2 * size_t(n)].value, h.children[2 * size_t(n) + 1].value) << "node " << n;
}

// With more than one thread the initial costs are computed in parallel (from 4096 vertices
// on) and handed to the queue in the single-threaded order: the tree must not change.
TEST(BuildQueue, SameTreeAtOneAndTwoThreads) {
  const Mesh mesh = flat_grid(70);  // 5,041 vertices
  BuildOptions bo;
  bo.boundary_weight = 0;  // all costs tie: the endpoint order alone decides
  Hierarchy h1, h2;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    h1 = build_hierarchy(mesh, bo);
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    h2 = build_hierarchy(mesh, bo);
  }
  ASSERT_EQ(check_hierarchy(h1), "");
  ASSERT_EQ(h1.node_count(), h2.node_count());
  for (size_t i = 0; i < h1.children.size(); ++i) ASSERT_EQ(h1.children[i].value, h2.children[i].value) << i;
  EXPECT_EQ(h1.position, h2.position);
  EXPECT_EQ(h1.qslim_error, h2.qslim_error);
}

}  // namespace
}  // namespace semisimp::test
