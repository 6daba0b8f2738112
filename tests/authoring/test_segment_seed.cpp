// Seeding the rebuild above a cut with the cut nodes' own quadrics (hierarchy_graft.cpp,
// BuildOptions::vertex_quadrics): the rebuilt upper hierarchy continues the original build
// (Li & Watson §5.4's "one entry per cut edge, at its current error") instead of restarting
// from the cut's faces.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <tuple>

#include "semisimp/authoring.h"
#include "test_models.h"

namespace semisimp::test {
namespace {

// Sum of qslim_error over the collapses at order indices [from, end).
double cost_above(const Hierarchy& h, uint32_t from) {
  double sum = 0;
  for (size_t i = from; i < h.order.size(); ++i) sum += h.qslim_error[h.order[i].value];
  return sum;
}

// Fraction of the nodes created at order indices >= from in `r` whose position is, bit for
// bit, that of a node of `h` created at index >= from.
double same_placement(const Hierarchy& h, const Hierarchy& r, uint32_t from) {
  std::set<std::tuple<float, float, float>> ph;
  for (size_t i = from; i < h.order.size(); ++i) {
    const float* p = &h.position[3 * size_t(h.order[i].value)];
    ph.emplace(p[0], p[1], p[2]);
  }
  size_t same = 0;
  for (size_t i = from; i < r.order.size(); ++i) {
    const float* p = &r.position[3 * size_t(r.order[i].value)];
    same += ph.count({p[0], p[1], p[2]});
  }
  return double(same) / double(r.order.size() - from);
}

TEST(SegmentSeed, RebuildWithoutPartitionContinuesTheOriginalBuild) {
  const BuiltModel& m = built_model("stanford-bunny.obj");
  const uint32_t P = position_for_face_count(m.h, 8000);
  ASSERT_FALSE(m.h.quadric.empty());
  Hierarchy seeded = rebuild_above_cut(m.h, m.mesh, P);
  Hierarchy faceless = m.h;  // as read from a file stored without quadrics
  faceless.quadric.clear();
  Hierarchy restarted = rebuild_above_cut(faceless, m.mesh, P);
  ASSERT_EQ(check_hierarchy(seeded), "");
  ASSERT_EQ(check_hierarchy(restarted), "");
  const double c0 = cost_above(m.h, P), cs = cost_above(seeded, P), cr = cost_above(restarted, P);
  const double ps = same_placement(m.h, seeded, P), pr = same_placement(m.h, restarted, P);
  std::printf("cost above the cut: original %.6g, seeded %.6g, restarted %.6g\n", c0, cs, cr);
  std::printf("same placement: seeded %.3f, restarted %.3f\n", ps, pr);
  // Seeded: the collapse costs (which include everything collapsed below the cut) and the
  // placements are those of the original build, up to the rounding of the cut's positions.
  EXPECT_NEAR(cs / c0, 1.0, 0.01);
  EXPECT_GT(ps, 0.95);
  // Restarted from the cut's faces it is another build: its costs forget what the cut
  // already lost, and its collapses and vetoes differ.
  EXPECT_GT(std::abs(cr / c0 - 1.0), 0.05);
  EXPECT_LT(pr, 0.5);
  // The seeded quadrics of the new nodes are the sums of the cut nodes' ones: the root's
  // equals the original root's (quadrics are additive), up to rounding.
  const uint32_t r0 = m.h.order.back().value, r1 = seeded.order.back().value;
  for (int k = 0; k < 10; ++k)
    EXPECT_NEAR(seeded.quadric[10 * size_t(r1) + k], m.h.quadric[10 * size_t(r0) + k],
                1e-9 * (1 + std::fabs(m.h.quadric[10 * size_t(r0) + k])));
}

TEST(SegmentSeed, SeedsOfTheWrongSizeAreRefused) {
  Mesh grid = make_grid(4);
  BuildOptions o;
  o.vertex_quadrics.assign(7, 0.0);
  EXPECT_THROW(build_hierarchy(grid, o), Error);
}

}  // namespace
}  // namespace semisimp::test
