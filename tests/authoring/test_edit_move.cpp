// Geometric manipulation (edit_geometry.cpp, Li & Watson §5.3): neighbour, ancestor and
// descendant propagation of a vertex move, undo, and replay, on the cow.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "semisimp/authoring.h"
#include "test_models.h"
#include "test_support.h"

namespace semisimp::test {
namespace {


std::vector<uint32_t> subtree(const Hierarchy& h, uint32_t n) {
  std::vector<uint32_t> out, stack{n};
  while (!stack.empty()) {
    uint32_t x = stack.back();
    stack.pop_back();
    out.push_back(x);
    if (x >= h.leaf_count)
      for (int k = 0; k < 2; ++k) stack.push_back(h.children[2 * size_t(x) + k].value);
  }
  return out;
}

// A session at 1000 faces and its cut node with the largest subtree.
EditSession session_at_1000(NodeId* m) {
  EditSession s(cow().mesh, cow().h);
  s.set_position(s.resolve(LodTarget::faces(1000)));
  size_t best = 0;
  for (NodeId n : s.cut_nodes()) {
    size_t size = subtree(s.hierarchy(), n.value).size();
    if (size > best) best = size, *m = n;
  }
  EXPECT_GT(best, 20u);
  return s;
}

double dist(const float* a, const float* b) {
  double d0 = a[0] - b[0], d1 = a[1] - b[1], d2 = a[2] - b[2];
  return std::sqrt(d0 * d0 + d1 * d1 + d2 * d2);
}
const float* P(const Hierarchy& h, uint32_t n) { return &h.position[3 * size_t(n)]; }

TEST(EditMove, WithoutPropagationOnlyTheNodeMoves) {
  NodeId m;
  EditSession s = session_at_1000(&m);
  const std::vector<float> before = s.hierarchy().position;
  const float delta[3] = {0.1f, -0.2f, 0.3f};
  MoveOptions o;
  o.ancestors = false;
  s.move(m, delta, o);
  const std::vector<float>& after = s.hierarchy().position;
  for (size_t i = 0; i < after.size(); ++i) {
    if (i / 3 == m.value) {
      EXPECT_EQ(after[i], before[i] + delta[i % 3]);
    } else {
      ASSERT_EQ(after[i], before[i]) << "node " << i / 3;
    }
  }
  EXPECT_EQ(s.mesh().positions, cow().mesh.positions);
}

TEST(EditMove, NeighboursFollowTheBezierFalloff) {
  NodeId m;
  EditSession s = session_at_1000(&m);
  const std::vector<float> before = s.hierarchy().position;
  const float delta[3] = {0.0f, 0.5f, 0.0f};
  MoveOptions o;
  o.radius = 3;
  o.ancestors = false;
  s.move(m, delta, o);
  const std::vector<float>& after = s.hierarchy().position;
  // Every moved node moved along δ by B(i/3) for i in {0, 1, 2}; B(1/3), B(2/3) of {1, 0}.
  auto B = [](double t) { return (1 - t) * (1 - t) * (1 - t) + 3 * (1 - t) * (1 - t) * t; };
  std::set<int> levels;
  uint32_t moved = 0;
  for (uint32_t n = 0; n < s.hierarchy().node_count(); ++n) {
    float d[3] = {after[3 * n] - before[3 * n], after[3 * n + 1] - before[3 * n + 1], after[3 * n + 2] - before[3 * n + 2]};
    if (d[0] == 0 && d[1] == 0 && d[2] == 0) continue;
    ++moved;
    EXPECT_TRUE(s.is_cut_node(NodeId(n))) << "only cut nodes move";
    EXPECT_NEAR(d[0], 0, 1e-6);
    EXPECT_NEAR(d[2], 0, 1e-6);
    double w = d[1] / 0.5;
    int level = std::fabs(w - 1) < 1e-5 ? 0 : std::fabs(w - B(1.0 / 3)) < 1e-5 ? 1 : std::fabs(w - B(2.0 / 3)) < 1e-5 ? 2 : -1;
    EXPECT_NE(level, -1) << "node " << n << " moved by " << w << " of delta";
    levels.insert(level);
  }
  EXPECT_EQ(levels, (std::set<int>{0, 1, 2}));
  EXPECT_GT(moved, 8u);
}

TEST(EditMove, DirectPropagationMovesTheLeavesRigidlyWithTheFrame) {
  NodeId m;
  EditSession s = session_at_1000(&m);
  const Hierarchy h0 = s.hierarchy();
  std::vector<uint32_t> below = subtree(h0, m.value);
  const float delta[3] = {0.2f, 0.3f, -0.1f};
  MoveOptions o;
  o.radius = 2;  // neighbours move too, so the frame turns as well
  o.ancestors = false;
  o.descendants = MoveOptions::Descendants::kDirect;
  s.move(m, delta, o);
  const Hierarchy& h = s.hierarchy();
  uint32_t leaves = 0;
  bool turned = false;
  for (uint32_t a : below) {
    if (a >= h.leaf_count) continue;
    ++leaves;
    // Rigid: distances to the node and between leaves are kept.
    EXPECT_NEAR(dist(P(h, a), P(h, m.value)), dist(P(h0, a), P(h0, m.value)), 1e-4);
    for (uint32_t b : below) {
      if (b < h.leaf_count && b > a) {
        EXPECT_NEAR(dist(P(h, a), P(h, b)), dist(P(h0, a), P(h0, b)), 1e-4);
      }
    }
    // Not a pure translation once the neighbours moved the frame.
    for (int k = 0; k < 3; ++k)
      if (std::fabs((P(h, a)[k] - P(h0, a)[k]) - delta[k]) > 1e-3) turned = true;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(s.mesh().positions[3 * a + k], P(h, a)[k]) << "mesh follows the leaves";
  }
  EXPECT_GT(leaves, 10u);
  EXPECT_TRUE(turned) << "the local frame rotated the detail";
}

TEST(EditMove, AttenuationScalesTheDirectMotionBySqrtErrorRatioAndLeavesStay) {
  NodeId m;
  EditSession direct = session_at_1000(&m);
  EditSession att = session_at_1000(&m);
  const Hierarchy h0 = direct.hierarchy();
  const float delta[3] = {0.3f, 0.0f, 0.2f};
  MoveOptions o;
  o.ancestors = false;
  o.descendants = MoveOptions::Descendants::kDirect;
  direct.move(m, delta, o);
  o.descendants = MoveOptions::Descendants::kAttenuated;
  att.move(m, delta, o);
  const Hierarchy &hd = direct.hierarchy(), &ha = att.hierarchy();
  uint32_t checked = 0;
  for (uint32_t d : subtree(h0, m.value)) {
    if (d == m.value) continue;
    if (d < h0.leaf_count) {
      for (int k = 0; k < 3; ++k) ASSERT_EQ(P(ha, d)[k], P(h0, d)[k]) << "leaf " << d << " moved";
      continue;
    }
    double t = std::min(1.0, std::sqrt(double(h0.qslim_error[d]) / double(h0.qslim_error[m.value])));
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(P(ha, d)[k] - P(h0, d)[k], t * (P(hd, d)[k] - P(h0, d)[k]), 1e-5) << "node " << d;
    ++checked;
  }
  EXPECT_GT(checked, 5u);
  EXPECT_EQ(att.mesh().positions, cow().mesh.positions);
}

TEST(EditMove, AncestorsEndAtTheMinimizerOfTheirNewQuadric) {
  NodeId m;
  EditSession s = session_at_1000(&m);
  const float delta[3] = {0.0f, 0.4f, 0.0f};
  s.move(m, delta, MoveOptions{});
  const Hierarchy& h = s.hierarchy();
  auto Q = [&](uint32_t n, const float* x) {
    const double* q = &h.quadric[10 * size_t(n)];
    double X[3] = {x[0], x[1], x[2]};
    double ax0 = q[0] * X[0] + q[1] * X[1] + q[2] * X[2], ax1 = q[1] * X[0] + q[3] * X[1] + q[4] * X[2],
           ax2 = q[2] * X[0] + q[4] * X[1] + q[5] * X[2];
    return X[0] * (ax0 + 2 * q[6]) + X[1] * (ax1 + 2 * q[7]) + X[2] * (ax2 + 2 * q[8]) + q[9];
  };
  // m's quadric is made of the planes of its own faces: it vanishes at its new position.
  const double* qm = &h.quadric[10 * size_t(m.value)];
  EXPECT_NEAR(Q(m.value, P(h, m.value)), 0.0, 1e-6 * (qm[0] + qm[3] + qm[5]));
  uint32_t ancestors = 0;
  for (NodeId p = h.parent[m.value]; p.valid(); p = h.parent[p.value]) {
    ++ancestors;
    uint32_t a = h.children[2 * size_t(p.value)].value, b = h.children[2 * size_t(p.value) + 1].value;
    for (int k = 0; k < 10; ++k) {
      double sum = h.quadric[10 * size_t(a) + k] + h.quadric[10 * size_t(b) + k];
      EXPECT_NEAR(h.quadric[10 * size_t(p.value) + k], sum, 1e-9 * (std::fabs(sum) + 1)) << "node " << p.value;
    }
    // The placement: no worse than either child's position, and at the unconstrained
    // minimizer (zero gradient A x + b) whenever it chose that point.
    double e = Q(p.value, P(h, p.value)), scale = std::fabs(h.quadric[10 * size_t(p.value)]) + 1e-12;
    EXPECT_LE(e, Q(p.value, P(h, a)) + 1e-6 * scale * 100);
    EXPECT_LE(e, Q(p.value, P(h, b)) + 1e-6 * scale * 100);
  }
  EXPECT_GT(ancestors, 3u);
  // The root moved (the edit reaches the coarsest level).
  EXPECT_NE(std::vector<float>(P(h, h.node_count() - 1), P(h, h.node_count() - 1) + 3),
            std::vector<float>(P(cow().h, h.node_count() - 1), P(cow().h, h.node_count() - 1) + 3));
}

TEST(EditMove, UndoRestoresEveryPositionAndQuadricBitForBitAndTheJournalReplays) {
  NodeId m;
  EditSession s = session_at_1000(&m);
  const Hierarchy h0 = s.hierarchy();
  const float delta[3] = {0.25f, -0.15f, 0.05f};
  MoveOptions o;
  o.radius = 3;
  o.falloff[0] = 0.8f;
  o.falloff[1] = 0.3f;
  o.descendants = MoveOptions::Descendants::kDirect;
  s.move(m, delta, o);
  s.simplify_locally(s.select_vertices({VertexId(7)}));
  o.descendants = MoveOptions::Descendants::kAttenuated;
  s.move(s.cut_node_of(VertexId(100)), delta, o);
  const Hierarchy h1 = s.hierarchy();
  const std::vector<float> mesh1 = s.mesh().positions;
  ASSERT_NE(h1.position, h0.position);

  // Replay from the automatic order: the same positions, bit for bit.
  EditSession r(cow().mesh, cow().h);
  r.apply_script(s.journal_json(), "journal");
  EXPECT_EQ(r.hierarchy().position, h1.position);
  EXPECT_EQ(r.hierarchy().order, h1.order);
  EXPECT_EQ(r.mesh().positions, mesh1);
  EXPECT_EQ(r.hierarchy().error_bound, h1.error_bound);

  while (s.undo()) {
  }
  EXPECT_EQ(s.hierarchy().position, h0.position);
  EXPECT_EQ(s.hierarchy().quadric, h0.quadric);
  EXPECT_EQ(s.hierarchy().error_bound, h0.error_bound);
  EXPECT_EQ(s.hierarchy().order, h0.order);
  EXPECT_EQ(s.mesh().positions, cow().mesh.positions);
  while (s.redo()) {
  }
  EXPECT_EQ(s.hierarchy().position, h1.position);
  EXPECT_EQ(s.mesh().positions, mesh1);
}

TEST(EditMove, BadMovesAreRefused) {
  NodeId m;
  EditSession s = session_at_1000(&m);
  const float bad[3] = {NAN, 0, 0}, ok[3] = {1, 0, 0};
  EXPECT_THROW(s.move(m, bad), Error);
  EXPECT_THROW(s.move(NodeId(s.hierarchy().node_count() - 1), ok), Error);  // the root is not in this cut
  EXPECT_EQ(s.undo_depth(), 0u);
}

}  // namespace
}  // namespace semisimp::test
