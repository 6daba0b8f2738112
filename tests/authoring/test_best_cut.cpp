// cut_for_face_budget and cut_for_error (hierarchy_best_cut.cpp) on bundled models: valid
// cuts, within their budget or bound, and stopped only where nothing more fits.
#include <gtest/gtest.h>

#include "semisimp/authoring.h"
#include "test_models.h"

namespace semisimp::test {
namespace {

uint32_t faces_of(const Hierarchy& h, const AppliedSet& a) {
  uint32_t f = 0;
  for (uint32_t n = h.leaf_count; n < h.node_count(); ++n)
    if (!a[n]) f += h.faces_removed[n];
  return f;
}

// An applied interior node whose parent is not applied (or a root): its split is the next the
// budget cut could have made.
bool splittable(const Hierarchy& h, const AppliedSet& a, uint32_t n) {
  if (n < h.leaf_count || !a[n]) return false;
  uint32_t p = h.parent[n].value;
  return !h.parent[n].valid() || !a[p];
}

TEST(BestCut, FaceBudgetIsAValidCutAtOrUnderTheBudgetWithNoSplitLeftThatFits) {
  for (const char* file : {"suzanne.obj", "cow.obj", "teapot.obj", "spot.obj"}) {
    const BuiltModel& m = built_model(file);
    const Hierarchy& h = m.h;
    const uint32_t F = m.mesh.face_count();
    for (uint32_t budget : {0u, 1u, 9u, 10u, 58u, 59u, 100u, F / 10, F / 2, F - 1, F, F + 7}) {
      SCOPED_TRACE(std::string(file) + " budget " + std::to_string(budget));
      AppliedSet a = cut_for_face_budget(h, budget);
      ASSERT_EQ(check_cut(h, a), "");
      uint32_t faces = faces_of(h, a);
      EXPECT_LE(faces, budget);
      EXPECT_EQ(extract_cut(h, m.mesh, a).face_count(), faces);
      for (uint32_t n = h.leaf_count; n < h.node_count(); ++n)
        if (splittable(h, a, n)) {
          ASSERT_GT(faces + h.faces_removed[n], budget) << "node " << n << " still fits";
        }
      if (budget >= F) {
        EXPECT_EQ(faces, faces_of(h, AppliedSet(h.node_count(), 0)));  // every split fits: the leaves
      }
    }
  }
}

TEST(BestCut, FaceBudgetLandsWhereTheOrderListJumpsPast) {
  // Suzanne's order list goes from 11 faces to 9 in one collapse; some cut has 10.
  const BuiltModel& m = built_model("suzanne.obj");
  uint32_t k = position_for_face_count(m.h, 10);
  uint32_t prefix = faces_of(m.h, applied_at_position(m.h, m.h.order, k));
  ASSERT_LT(prefix, 10u) << "the bundled model no longer shows the jump this test is about";
  EXPECT_EQ(faces_of(m.h, cut_for_face_budget(m.h, 10)), 10u);
}

TEST(BestCut, ErrorCutIsTheCoarsestCutWithinTheBound) {
  for (const char* file : {"cow.obj", "fandisk.obj", "teapot.obj"}) {
    const BuiltModel& m = built_model(file);
    const Hierarchy& h = m.h;
    const float diag = compute_stats(m.mesh).diagonal();
    for (float rel : {0.0f, 0.001f, 0.01f, 0.05f, 1.0f}) {
      SCOPED_TRACE(std::string(file) + " error " + std::to_string(rel));
      const float bound = rel * diag;
      AppliedSet a = cut_for_error(h, bound);
      ASSERT_EQ(check_cut(h, a), "");
      for (uint32_t n = h.leaf_count; n < h.node_count(); ++n) {
        if (a[n]) {
          EXPECT_LE(h.error_bound[n], bound) << "applied node " << n;
        } else {
          EXPECT_GT(h.error_bound[n], bound) << "node " << n << " could be applied";
        }
      }
      AppliedSet prefix = applied_at_position(h, h.order, position_for_error(h, bound));
      EXPECT_LE(faces_of(h, a), faces_of(h, prefix));
    }
  }
}

}  // namespace
}  // namespace semisimp::test
