// What keeps a move interactive on a big model (edit_geometry.cpp): the bounds a move
// changes are updated at once over the moved set (no O(model) compute_bounds afterwards),
// preview_move computes a move without leaving a trace, and last_moved_nodes names what a
// move, its undo and its redo changed. On the cow, exact expectations.
#include <gtest/gtest.h>

#include <cmath>

#include "semisimp/authoring.h"
#include "test_models.h"
#include "test_support.h"

namespace semisimp::test {
namespace {

// The cut node with the largest subtree at 1000 faces: its moves reach many nodes.
NodeId big_cut_node(const EditSession& s) {
  NodeId best;
  size_t most = 0;
  for (NodeId n : s.cut_nodes()) {
    size_t size = 0;
    std::vector<uint32_t> stack{n.value};
    while (!stack.empty()) {
      const uint32_t x = stack.back();
      stack.pop_back();
      ++size;
      if (x >= s.hierarchy().leaf_count)
        for (int k = 0; k < 2; ++k) stack.push_back(s.hierarchy().children[2 * size_t(x) + k].value);
    }
    if (size > most) most = size, best = n;
  }
  return best;
}

// "" when every node's error bound and sphere hold all leaves below it and the bound does
// not shrink up the tree; else the first node where they do not.
std::string bounds_problem(const Hierarchy& h) {
  const uint32_t N = h.node_count();
  std::vector<uint32_t> leaves;
  for (uint32_t n = h.leaf_count; n < N; ++n) {
    leaves.clear();
    std::vector<uint32_t> stack{n};
    while (!stack.empty()) {
      const uint32_t x = stack.back();
      stack.pop_back();
      if (x < h.leaf_count) {
        leaves.push_back(x);
      } else {
        for (int k = 0; k < 2; ++k) stack.push_back(h.children[2 * size_t(x) + k].value);
      }
    }
    const float* p = &h.position[3 * size_t(n)];
    const float* s = &h.sphere[4 * size_t(n)];
    for (uint32_t l : leaves) {
      const float* q = &h.position[3 * size_t(l)];
      const double dp = std::sqrt(double(q[0] - p[0]) * (q[0] - p[0]) + double(q[1] - p[1]) * (q[1] - p[1]) +
                                  double(q[2] - p[2]) * (q[2] - p[2]));
      const double ds = std::sqrt(double(q[0] - s[0]) * (q[0] - s[0]) + double(q[1] - s[1]) * (q[1] - s[1]) +
                                  double(q[2] - s[2]) * (q[2] - s[2]));
      if (dp > h.error_bound[n]) return "node " + std::to_string(n) + ": leaf " + std::to_string(l) + " beyond its error bound";
      if (ds > s[3]) return "node " + std::to_string(n) + ": leaf " + std::to_string(l) + " outside its sphere";
    }
    for (int k = 0; k < 2; ++k)
      if (h.error_bound[h.children[2 * size_t(n) + k].value] > h.error_bound[n])
        return "node " + std::to_string(n) + ": bound below a child's";
  }
  return "";
}

TEST(EditSpeed, AMoveUpdatesTheBoundsItChangesConservativelyAndExactlyAtTheLeaves) {
  EditSession s(cow().mesh, cow().h);
  s.set_position(s.resolve(LodTarget::faces(1000)));
  const Hierarchy h0 = s.hierarchy();
  MoveOptions o;
  o.radius = 3;
  o.descendants = MoveOptions::Descendants::kDirect;
  const float delta[3] = {0.3f, -0.2f, 0.4f};
  s.move(big_cut_node(s), delta, o);
  const Hierarchy& h = s.hierarchy();
  ASSERT_NE(h.position, h0.position);
  EXPECT_EQ(bounds_problem(h), "");
  // Leaves: the same cones as a full compute_bounds of the moved model; interior bounds
  // differ only where the move reached (the moved nodes and their ancestors).
  Hierarchy full = h;
  compute_bounds(full, s.mesh());
  const std::vector<NodeId>& moved = s.last_moved_nodes();
  // What a move reaches: the moved nodes, the leaves sharing a face with a moved leaf (their
  // cones), and the ancestors of both.
  std::vector<uint8_t> reach(h.node_count(), 0), moved_leaf(h.leaf_count, 0);
  auto up = [&](uint32_t x) {
    for (; x != ~0u && !reach[x]; x = h.parent[x].value) reach[x] = 1;
  };
  for (NodeId n : moved) {
    up(n.value);
    if (n.value < h.leaf_count) moved_leaf[n.value] = 1;
  }
  const Mesh& mesh = s.mesh();
  for (uint32_t f = 0; f < mesh.face_count(); ++f) {
    bool touched = false;
    for (int k = 0; k < 3; ++k) touched |= moved_leaf[mesh.corner_vertex(FaceId(f), k).value] != 0;
    if (touched)
      for (int k = 0; k < 3; ++k) up(mesh.corner_vertex(FaceId(f), k).value);
  }
  size_t changed = 0;
  for (uint32_t n = 0; n < h.node_count(); ++n) {
    if (n < h.leaf_count) {
      for (int k = 0; k < 4; ++k) ASSERT_EQ(h.cone[4 * size_t(n) + k], full.cone[4 * size_t(n) + k]) << "leaf " << n;
      ASSERT_EQ(h.sphere[4 * size_t(n) + 3], 0.0f);
      continue;
    }
    const bool same = h.error_bound[n] == h0.error_bound[n] && h.sphere[4 * size_t(n) + 3] == h0.sphere[4 * size_t(n) + 3];
    if (!reach[n]) {
      ASSERT_TRUE(same) << "node " << n << " was not reached by the move but its bounds changed";
    }
    changed += !same;
  }
  EXPECT_GT(changed, 10u);
  // Undo and redo put the bounds back bit for bit.
  const Hierarchy h1 = h;
  ASSERT_TRUE(s.undo());
  EXPECT_EQ(s.hierarchy().error_bound, h0.error_bound);
  EXPECT_EQ(s.hierarchy().sphere, h0.sphere);
  EXPECT_EQ(s.hierarchy().cone, h0.cone);
  EXPECT_EQ(s.last_moved_nodes(), moved);
  ASSERT_TRUE(s.redo());
  EXPECT_EQ(s.hierarchy().error_bound, h1.error_bound);
  EXPECT_EQ(s.hierarchy().sphere, h1.sphere);
  EXPECT_EQ(s.hierarchy().cone, h1.cone);
  s.simplify_locally({s.cut_node_of(VertexId(3))});
  EXPECT_TRUE(s.last_moved_nodes().empty()) << "an order edit moves nothing";
}

TEST(EditSpeed, PreviewMoveGivesTheMovesPositionsAndLeavesTheSessionAsItWas) {
  EditSession s(cow().mesh, cow().h);
  s.prepare_moves();
  s.set_position(s.resolve(LodTarget::faces(1000)));
  const NodeId node = big_cut_node(s);
  const Hierarchy h0 = s.hierarchy();
  const std::vector<float> mesh0 = s.mesh().positions;
  const std::string journal0 = s.journal_json();
  MoveOptions o;
  o.radius = 4;
  o.descendants = MoveOptions::Descendants::kAttenuated;
  const float delta[3] = {-0.1f, 0.25f, 0.05f};
  std::vector<NodeId> nodes;
  std::vector<float> xyz;
  s.preview_move(node, delta, o, &nodes, &xyz);
  ASSERT_GT(nodes.size(), 5u);
  ASSERT_EQ(xyz.size(), 3 * nodes.size());
  for (size_t i = 1; i < nodes.size(); ++i) ASSERT_LT(nodes[i - 1], nodes[i]);
  EXPECT_EQ(s.hierarchy().position, h0.position);
  EXPECT_EQ(s.hierarchy().quadric, h0.quadric);
  EXPECT_EQ(s.hierarchy().error_bound, h0.error_bound);
  EXPECT_EQ(s.mesh().positions, mesh0);
  EXPECT_EQ(s.undo_depth(), 0u);
  EXPECT_EQ(s.journal_json(), journal0);
  // The move itself: exactly the previewed nodes change, to the previewed positions.
  s.move(node, delta, o);
  EXPECT_EQ(s.last_moved_nodes(), nodes);
  const Hierarchy& h = s.hierarchy();
  for (size_t i = 0; i < nodes.size(); ++i)
    for (int k = 0; k < 3; ++k) ASSERT_EQ(h.position[3 * size_t(nodes[i].value) + k], xyz[3 * i + k]);
  size_t differing = 0;
  for (uint32_t n = 0; n < h.node_count(); ++n)
    differing += h.position[3 * size_t(n)] != h0.position[3 * size_t(n)] ||
                 h.position[3 * size_t(n) + 1] != h0.position[3 * size_t(n) + 1] ||
                 h.position[3 * size_t(n) + 2] != h0.position[3 * size_t(n) + 2];
  EXPECT_LE(differing, nodes.size());
  EXPECT_GT(differing, 0u);
  // A refused preview changes nothing either.
  const float bad[3] = {NAN, 0, 0};
  EXPECT_THROW(s.preview_move(node, bad, o, &nodes, &xyz), Error);
}

}  // namespace
}  // namespace semisimp::test
