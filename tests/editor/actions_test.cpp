// EditorActions without a window: after every navigation and edit the display instance
// must show exactly the session's cut (the invariant of tools/editor/actions.cpp), whether
// it got there by the runtime's LOD-position tables, by split/collapse along the session's
// order while the worker prepares the new tables, or by a reload after a move or a segment.
#include <gtest/gtest.h>

#include <algorithm>

#include <glm/gtc/matrix_transform.hpp>

#include "actions.h"
#include "test_support.h"

namespace semisimp::editor {
namespace {

constexpr float kHead[4] = {4.7f, 1.5f, 0.0f, 1.7f};  // bench/edits/cow-head-588.json

// "" when the display's applied set equals the session's, else the first difference.
std::string display_mismatch(EditorActions& a) {
  const AppliedSet want = a.session().applied();
  const auto got = a.display().applied();
  if (got.size() != want.size()) return "node counts differ";
  for (size_t n = 0; n < want.size(); ++n)
    if (bool(got[n]) != bool(want[n]))
      return "node " + std::to_string(n) + ": display " + std::to_string(got[n]) + ", session " +
             std::to_string(want[n]) + " at position " + std::to_string(a.session().position());
  if (a.display().face_count() != a.session().face_count()) return "face counts differ";
  return "";
}

void sweep(EditorActions& a, const char* when) {
  const uint32_t m = a.session().max_position();
  for (uint32_t k : {m / 2, m, 0u, m / 3, 9 * m / 10, m / 5}) {
    a.set_position(k);
    ASSERT_EQ(display_mismatch(a), "") << when;
  }
}

TEST(EditorActions, DisplayFollowsTheSessionThroughEveryKindOfEdit) {
  EditorActions a(load_model(test::data_path("cow.obj")));
  sweep(a, "fresh");
  a.set_target(LodTarget::faces(1800));
  a.select_mode = SelectMode::kPatches;
  a.select_sphere(kHead, kHead[3], SelectOp::kReplace);
  ASSERT_GT(a.selection().size(), 20u);
  const uint32_t at = a.session().position();
  a.set_target(LodTarget::faces(588));
  a.preserve(LodTarget::faces(588));
  ASSERT_EQ(display_mismatch(a), "") << "right after preserve";
  EXPECT_EQ(a.selection_position(), at);
  if (a.syncing()) sweep(a, "before the new tables arrive");  // the stale-order path
  a.wait_sync();
  EXPECT_FALSE(a.syncing());
  sweep(a, "after the swap");
  ASSERT_EQ(a.journal().size(), 1u);

  ASSERT_TRUE(a.undo());
  ASSERT_EQ(display_mismatch(a), "") << "after undo";
  sweep(a, "after undo");
  ASSERT_TRUE(a.redo());
  ASSERT_EQ(display_mismatch(a), "") << "after redo";

  a.set_target(LodTarget::faces(1800));
  a.select_sphere(kHead, 0.5f * kHead[3], SelectOp::kReplace);
  ASSERT_FALSE(a.selection().empty());
  a.refine_locally();
  ASSERT_EQ(display_mismatch(a), "") << "after refine";
  a.simplify_locally();
  ASSERT_EQ(display_mismatch(a), "") << "after simplify";

  a.select_nodes({NodeId(a.display().vertex_nodes()[0])}, SelectOp::kReplace);  // one cut vertex
  const float delta[3] = {0, 0.2f, 0};
  MoveOptions mo;
  mo.radius = 3;
  a.move(delta, mo);
  ASSERT_EQ(display_mismatch(a), "") << "after move";
  sweep(a, "after move");

  a.set_target(LodTarget::faces(1800));
  a.select_mode = SelectMode::kPatches;
  a.select_sphere(kHead, kHead[3], SelectOp::kReplace);
  a.segment();
  ASSERT_EQ(display_mismatch(a), "") << "after segment";
  sweep(a, "after segment");
  ASSERT_TRUE(a.undo());  // the segment
  ASSERT_EQ(display_mismatch(a), "") << "after undoing segment";
  sweep(a, "after undoing segment");
  EXPECT_EQ(a.session().check(), "");
}

TEST(EditorActions, EditsNeedASelectionAtTheSlidersPosition) {
  EditorActions a(load_model(test::data_path("cow.obj")));
  EXPECT_THROW(a.refine_locally(), Error);
  a.set_target(LodTarget::faces(1800));
  a.select_sphere(kHead, kHead[3], SelectOp::kReplace);
  a.set_target(LodTarget::faces(900));
  try {
    a.refine_locally();
    FAIL() << "refine at another position than the selection's";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the selection was made at position"), std::string::npos) << e.what();
  }
  const float d[3] = {0, 1, 0};
  EXPECT_THROW(a.move(d, {}), Error);  // many nodes selected
  EXPECT_EQ(a.session().undo_depth(), 0u);
  EXPECT_EQ(display_mismatch(a), "");
}

TEST(EditorActions, ClickAndBrushPickTheCutUnderThePixel) {
  EditorActions a(load_model(test::data_path("cow.obj")));
  a.set_target(LodTarget::faces(1800));
  // Looking at the head from +z, 100 × 100 pixels; the head fills the middle of the view.
  ScreenView v;
  v.view = glm::lookAt(glm::vec3(kHead[0], kHead[1], 20.0f), glm::vec3(kHead[0], kHead[1], 0.0f), glm::vec3(0, 1, 0));
  v.projection = glm::perspective(glm::radians(45.0f), 1.0f, 0.1f, 100.0f);
  v.width = v.height = 100;
  auto in_head = [&](NodeId n) {
    const float* p = &a.session().hierarchy().position[3 * size_t(n.value)];
    const float dx = p[0] - kHead[0], dy = p[1] - kHead[1], dz = p[2] - kHead[2];
    return dx * dx + dy * dy + dz * dz < kHead[3] * kHead[3];
  };
  a.select_mode = SelectMode::kVertices;
  ASSERT_TRUE(a.select_click(v, 50, 50, 5, SelectOp::kReplace));
  ASSERT_EQ(a.selection().size(), 1u);
  EXPECT_TRUE(a.session().is_cut_node(a.selection()[0]));
  EXPECT_TRUE(in_head(a.selection()[0]));
  a.select_mode = SelectMode::kEdges;
  ASSERT_TRUE(a.select_click(v, 50, 50, 5, SelectOp::kReplace));
  ASSERT_EQ(a.selection().size(), 2u);  // the two ends of the nearest cut edge
  for (NodeId n : a.selection()) EXPECT_TRUE(a.session().is_cut_node(n) && in_head(n));
  // The brush takes every cut node within its radius of the hit point.
  a.select_mode = SelectMode::kVertices;
  ASSERT_TRUE(a.select_brush(v, 50, 50, 0.6f, SelectOp::kReplace));
  EXPECT_GT(a.selection().size(), 2u);
  for (NodeId n : a.selection()) EXPECT_TRUE(in_head(n));
  // Above the cow: no hit, the selection is kept.
  const std::vector<NodeId> kept = a.selection();
  EXPECT_FALSE(a.select_click(v, 50, 1, 5, SelectOp::kReplace));
  EXPECT_EQ(a.selection(), kept);
}

TEST(EditorActions, SelectionCombines) {
  EditorActions a(load_model(test::data_path("cow.obj")));
  a.set_target(LodTarget::faces(1800));
  a.select_mode = SelectMode::kVertices;
  a.select_sphere(kHead, kHead[3], SelectOp::kReplace);
  const std::vector<NodeId> head = a.selection();
  const float tail[3] = {-4.5f, 1.5f, 0.0f};
  a.select_sphere(tail, 1.0f, SelectOp::kAdd);
  const size_t both = a.selection().size();
  EXPECT_GT(both, head.size());
  a.select_sphere(tail, 1.0f, SelectOp::kRemove);
  EXPECT_EQ(a.selection(), head);
  // Highlight: the selected nodes 1, their ancestors 2.
  for (NodeId n : head) EXPECT_EQ(a.highlight()[n.value], 1);
  const uint32_t p = a.display().hierarchy().parent()[head[0].value];
  if (p != runtime::kNone && !std::binary_search(head.begin(), head.end(), NodeId(p))) {
    EXPECT_EQ(a.highlight()[p], 2);
  }
}

}  // namespace
}  // namespace semisimp::editor
