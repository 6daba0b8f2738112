// EditorActions without a window: after every navigation and edit the display instance
// must show exactly the session's cut (the invariant of tools/editor/actions.cpp), whether
// it got there by the runtime's LOD-position tables, by split/collapse along the session's
// order while the worker prepares the new tables, by position overrides after a move (and
// during a move's drag preview), or by a reload after a segment.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <limits>

#include <glm/gtc/matrix_transform.hpp>

#include "actions.h"
#include "test_support.h"

namespace semisimp::editor {
namespace {

constexpr float kHead[4] = {4.7f, 1.5f, 0.0f, 1.7f};  // bench/edits/cow-head-588.json

// "" when the display's applied set equals the session's, else the first difference. A
// display change spread over frames (DisplayBudget) is finished first: this checks where the
// display ends; DisplayChangesSpreadOverFrames* check the way there.
std::string display_mismatch(EditorActions& a) {
  a.finish_display();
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

// "" when every displayed vertex is at the session's position of its cut node, else the
// first that is not.
std::string position_mismatch(EditorActions& a) {
  const std::vector<float>& pos = a.session().hierarchy().position;
  const runtime::Instance& d = a.display();
  const uint32_t stride = d.hierarchy().vertex_stride();
  for (uint32_t v = 0; v < d.vertex_count(); ++v) {
    const uint32_t n = d.vertex_nodes()[v];
    for (int k = 0; k < 3; ++k)
      if (d.vertices()[size_t(v) * stride + k] != pos[3 * size_t(n) + k])
        return "vertex " + std::to_string(v) + " of node " + std::to_string(n) + " is not at the session's position";
  }
  return "";
}

// "" when highlight() is what the selection gives from scratch (1 selected, 2 on ancestors
// and subtrees, 0 elsewhere), else the first node where it is not.
std::string highlight_mismatch(EditorActions& a) {
  const runtime::Hierarchy& h = a.display().hierarchy();
  std::vector<uint8_t> want(h.node_count(), 0);
  for (NodeId n : a.selection()) {
    for (uint32_t p = h.parent()[n.value]; p != runtime::kNone; p = h.parent()[p]) want[p] = 2;
    std::vector<uint32_t> stack{n.value};
    while (!stack.empty()) {
      const uint32_t m = stack.back();
      stack.pop_back();
      want[m] = 2;
      if (m >= h.leaf_count())
        for (int k = 0; k < 2; ++k) stack.push_back(h.children()[2 * m + k]);
    }
  }
  for (NodeId n : a.selection()) want[n.value] = 1;
  if (a.highlight().size() != want.size()) return "sizes differ";
  for (size_t n = 0; n < want.size(); ++n)
    if (a.highlight()[n] != want[n])
      return "node " + std::to_string(n) + ": " + std::to_string(a.highlight()[n]) + ", want " + std::to_string(want[n]);
  return "";
}

// "" when the displayed cut is downward closed and its buffers draw exactly what a fresh
// instance brought to the same applied set in one batch from the roots draws (per face its
// corners' wedges and positions), else the first difference.
std::string scratch_mismatch(EditorActions& a) {
  const runtime::Instance& d = a.display();
  const runtime::Hierarchy& h = d.hierarchy();
  const auto applied = d.applied();
  const auto children = h.children();
  std::vector<uint32_t> splits;
  for (uint32_t n = h.node_count(); n-- > h.leaf_count();) {
    if (applied[n] && (!applied[children[2 * size_t(n)]] || !applied[children[2 * size_t(n) + 1]]))
      return "not downward closed at node " + std::to_string(n);
    if (!applied[n]) splits.push_back(n);  // descending ids: parents first
  }
  RuntimeCut fresh = make_runtime_cut(a.session().mesh(), a.session().hierarchy(), a.session().max_position());
  if (fresh.instance->apply(splits, {}) != splits.size()) return "the from-scratch twin refused a split";
  struct Face {
    uint32_t face, wedge[3];
    float xyz[9];
    bool operator<(const Face& o) const { return face < o.face; }
  };
  auto faces_of = [](const runtime::Instance& inst) {
    const uint32_t stride = inst.hierarchy().vertex_stride();
    std::vector<Face> out(inst.face_count());
    for (uint32_t f = 0; f < inst.face_count(); ++f) {
      out[f].face = inst.face_ids()[f];
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = inst.indices()[3 * size_t(f) + k];
        out[f].wedge[k] = inst.vertex_wedges()[v];
        for (int i = 0; i < 3; ++i) out[f].xyz[3 * k + i] = inst.vertices()[size_t(v) * stride + i];
      }
    }
    std::sort(out.begin(), out.end());
    return out;
  };
  const std::vector<Face> got = faces_of(d), want = faces_of(*fresh.instance);
  if (got.size() != want.size())
    return std::to_string(got.size()) + " faces drawn, " + std::to_string(want.size()) + " from scratch";
  for (size_t i = 0; i < got.size(); ++i)
    if (got[i].face != want[i].face || !std::equal(got[i].wedge, got[i].wedge + 3, want[i].wedge) ||
        !std::equal(got[i].xyz, got[i].xyz + 9, want[i].xyz))
      return "face " + std::to_string(want[i].face) + " is drawn differently from scratch";
  return "";
}

void sweep(EditorActions& a, const char* when) {
  const uint32_t m = a.session().max_position();
  for (uint32_t k : {m / 2, m, 0u, m / 3, 9 * m / 10, m / 5}) {
    a.set_position(k);
    ASSERT_EQ(display_mismatch(a), "") << when;
  }
}

// At the slider position of `faces` faces, the cow's head selected as patches.
void select_head_patches(EditorActions& a, uint32_t faces) {
  a.set_target(LodTarget::faces(faces));
  a.select_mode = SelectMode::kPatches;
  a.select_sphere(kHead, kHead[3], SelectOp::kReplace);
}

TEST(EditorActions, DisplayFollowsTheSessionThroughEveryKindOfEdit) {
  EditorActions a(load_model(test::data_path("cow.obj")));
  sweep(a, "fresh");
  select_head_patches(a, 1800);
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
  ASSERT_EQ(highlight_mismatch(a), "") << "after selecting";
  a.refine_locally();
  ASSERT_EQ(display_mismatch(a), "") << "after refine";
  ASSERT_EQ(highlight_mismatch(a), "") << "after refine (kept marks)";
  a.simplify_locally();
  ASSERT_EQ(display_mismatch(a), "") << "after simplify";
  ASSERT_EQ(highlight_mismatch(a), "") << "after simplify (grown marks)";
  a.simplify_locally();
  ASSERT_EQ(highlight_mismatch(a), "") << "after a second simplify";
  a.select_sphere(kHead, 0.2f * kHead[3], SelectOp::kReplace);
  ASSERT_EQ(highlight_mismatch(a), "") << "after a smaller selection (cleared marks)";

  a.select_nodes({NodeId(a.display().vertex_nodes()[0])}, SelectOp::kReplace);  // one cut vertex
  const float delta[3] = {0, 0.2f, 0};
  MoveOptions mo;
  mo.radius = 3;
  a.move(delta, mo);
  ASSERT_EQ(display_mismatch(a), "") << "after move";
  sweep(a, "after move");

  select_head_patches(a, 1800);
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

// A large display change goes over several frames within the budget: every frame shows a
// valid cut (a prefix of a legal order, equal to a from-scratch extraction of itself), the
// last one exactly the session's cut, as one batch gives it.
TEST(EditorActions, DisplayChangesSpreadOverFramesEndAtTheSessionsCut) {
  EditorActions a(load_model(test::data_path("cow.obj")));
  a.display_budget.frame_ms = 0;  // one batch per frame
  a.display_budget.slice_ops = 16;
  select_head_patches(a, 588);
  ASSERT_GT(a.selection().size(), 5u);
  const uint32_t faces_before = a.display().face_count();
  a.eliminate(LodTarget::faces(1800));
  const uint32_t ops = a.last_timing().ops;
  ASSERT_GT(ops, 3u * 16u) << "the edit should need several frames";
  EXPECT_EQ(a.last_timing().ops_left, ops - 16u);
  ASSERT_TRUE(a.display_pending());
  uint32_t frames = 1, last_faces = faces_before;
  while (a.display_pending()) {
    ASSERT_EQ(scratch_mismatch(a), "") << "frame " << frames;
    EXPECT_GE(a.display().face_count(), last_faces) << "an elimination only splits here";
    last_faces = a.display().face_count();
    a.advance_display();
    ++frames;
    EXPECT_LE(a.last_progress().ops, 16u);
    EXPECT_EQ(a.last_progress().frames, frames);
  }
  EXPECT_EQ(frames, (ops + 15) / 16);
  EXPECT_GT(a.last_progress().latency_ms, 0.0);
  EXPECT_FALSE(a.advance_display()) << "nothing left";
  ASSERT_EQ(scratch_mismatch(a), "");
  ASSERT_EQ(display_mismatch(a), "");
  ASSERT_EQ(position_mismatch(a), "");
  // The same edit with no budget: one frame, the same cut drawn.
  EditorActions b(load_model(test::data_path("cow.obj")));
  b.display_budget.frame_ms = std::numeric_limits<double>::infinity();
  select_head_patches(b, 588);
  b.eliminate(LodTarget::faces(1800));
  EXPECT_FALSE(b.display_pending());
  EXPECT_EQ(b.last_timing().ops, ops);
  EXPECT_EQ(b.last_timing().ops_left, 0u);
  ASSERT_EQ(b.display().face_count(), a.display().face_count());
  std::vector<uint32_t> fa(a.display().face_ids().begin(), a.display().face_ids().end());
  std::vector<uint32_t> fb(b.display().face_ids().begin(), b.display().face_ids().end());
  std::sort(fa.begin(), fa.end());
  std::sort(fb.begin(), fb.end());
  EXPECT_EQ(fa, fb);
}

// What arrives while a display change is pending: an undo, a redo and a slider step start
// from the cut shown (the pending rest is not applied first), a pick finishes it, the sync's
// swap replaces it; the display always ends at the session's cut.
TEST(EditorActions, DisplayChangesSpreadOverFramesYieldToTheNextAction) {
  EditorActions a(load_model(test::data_path("cow.obj")));
  a.display_budget.frame_ms = 0;
  a.display_budget.slice_ops = 16;
  select_head_patches(a, 588);
  a.eliminate(LodTarget::faces(1800));
  const uint32_t ops = a.last_timing().ops;
  a.advance_display();
  ASSERT_TRUE(a.display_pending());
  ASSERT_TRUE(a.undo());
  // Only what was shown is undone: 32 operations were applied, so the undo needs 32.
  EXPECT_EQ(a.last_timing().ops, 32u);
  while (a.display_pending()) {
    ASSERT_EQ(scratch_mismatch(a), "") << "while undoing";
    a.advance_display();
  }
  ASSERT_EQ(display_mismatch(a), "") << "after the undo";
  ASSERT_TRUE(a.redo());
  EXPECT_EQ(a.last_timing().ops, ops);
  ASSERT_TRUE(a.display_pending());
  a.set_target(LodTarget::faces(1000));  // the slider moves during the redo's change
  ASSERT_EQ(scratch_mismatch(a), "") << "after the slider step";
  ASSERT_EQ(display_mismatch(a), "") << "slider step during the redo";
  // A pick needs the session's cut under the pixel: it finishes the change.
  a.set_target(LodTarget::faces(1800));
  ASSERT_TRUE(a.display_pending());
  ScreenView v;
  v.view = glm::lookAt(glm::vec3(kHead[0], kHead[1], 20.0f), glm::vec3(kHead[0], kHead[1], 0.0f), glm::vec3(0, 1, 0));
  v.projection = glm::perspective(glm::radians(45.0f), 1.0f, 0.1f, 100.0f);
  v.width = v.height = 100;
  a.select_mode = SelectMode::kVertices;
  ASSERT_TRUE(a.select_click(v, 50, 50, 5, SelectOp::kReplace));
  EXPECT_FALSE(a.display_pending());
  EXPECT_TRUE(a.session().is_cut_node(a.selection()[0]));
  // The sync's new instance shows the session's cut through its own order: nothing pending.
  a.set_target(LodTarget::faces(588));
  a.wait_sync();
  EXPECT_FALSE(a.display_pending());
  ASSERT_EQ(display_mismatch(a), "") << "after the swap";
  sweep(a, "after the swap");
}

// The spare instance: once the slider rests it waits in the runtime's general layout at the
// displayed cut, and the next order edit is made on it (no layout switch) and shown.
TEST(EditorActions, TheSpareInstanceTakesAnOrderEditAtTheRestingCut) {
  EditorActions a(load_model(test::data_path("cow.obj")));
  select_head_patches(a, 1800);
  a.set_target(LodTarget::faces(588));
  ASSERT_TRUE(a.wait_spare(10000)) << "the spare never settled";
  const uint64_t generation = a.display_generation();
  a.preserve(LodTarget::faces(588));
  EXPECT_TRUE(a.last_timing().spare);
  EXPECT_GT(a.display_generation(), generation) << "the spare is a new instance for the GPU";
  EXPECT_GT(a.last_timing().ops, 0u);
  ASSERT_EQ(display_mismatch(a), "") << "the spare after preserve";
  ASSERT_EQ(position_mismatch(a), "");
  EXPECT_FALSE(a.wait_spare(0)) << "no spare while the display's order is stale";
  sweep(a, "on the spare, before the swap");
  a.wait_sync();
  sweep(a, "after the swap");
  // The next hierarchy gets its spare too; an undo on it is shown the same.
  a.set_target(LodTarget::faces(588));
  ASSERT_TRUE(a.wait_spare(10000));
  ASSERT_TRUE(a.undo());
  EXPECT_TRUE(a.last_timing().spare);
  ASSERT_EQ(display_mismatch(a), "") << "the spare after undo";
  // Without a pause the display itself takes the edit.
  a.wait_sync();
  a.set_target(LodTarget::faces(900));
  ASSERT_TRUE(a.redo());
  ASSERT_EQ(display_mismatch(a), "") << "after redo";
}

// Edits in quick succession: each waits only until the worker has encoded the session, the
// older syncs are superseded, and what is finally swapped in is the newest state's.
TEST(EditorActions, EditsDuringASyncSupersedeItAndTheNewestStateIsShown) {
  EditorActions a(load_model(test::data_path("cow.obj")));
  select_head_patches(a, 1800);
  a.set_target(LodTarget::faces(588));
  a.preserve(LodTarget::faces(588));
  ASSERT_TRUE(a.syncing());
  ASSERT_TRUE(a.undo());
  ASSERT_EQ(display_mismatch(a), "") << "undo during the preserve's sync";
  ASSERT_TRUE(a.redo());
  ASSERT_EQ(display_mismatch(a), "") << "redo during the undo's sync";
  ASSERT_TRUE(a.undo());
  ASSERT_EQ(display_mismatch(a), "") << "undo during the redo's sync";
  a.wait_sync();
  EXPECT_FALSE(a.syncing());
  const auto shown = a.display().hierarchy().order();
  const std::vector<NodeId>& want = a.session().hierarchy().order;
  ASSERT_EQ(shown.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) ASSERT_EQ(shown[i], want[i].value) << "order index " << i;
  sweep(a, "after the newest sync");
}

// A move is shown at once by position overrides (no reload): the displayed cut's positions
// are the session's right after the move, its undo and redo, before the worker's runtime
// hierarchy is swapped in, and after. The drag preview shows the move's positions without
// changing the session.
TEST(EditorActions, MovesShowAtOnceThroughPositionOverrides) {
  EditorActions a(load_model(test::data_path("cow.obj")));
  a.set_target(LodTarget::faces(1800));
  const std::vector<float> before = a.session().hierarchy().position;
  const uint64_t generation = a.display_generation();
  const NodeId node(a.display().vertex_nodes()[0]);
  a.select_nodes({node}, SelectOp::kReplace);
  const float delta[3] = {0.05f, 0.3f, -0.1f};
  MoveOptions mo;
  mo.radius = 3;
  mo.descendants = MoveOptions::Descendants::kDirect;

  // Preview: the display moves, the session does not.
  a.preview_move(delta, mo);
  EXPECT_TRUE(a.previewing());
  EXPECT_EQ(a.session().hierarchy().position, before);
  EXPECT_EQ(a.session().undo_depth(), 0u);
  EXPECT_NE(position_mismatch(a), "") << "the preview shows nothing";
  const std::vector<float> previewed(a.display().vertices().begin(), a.display().vertices().end());
  const float half[3] = {0.5f * delta[0], 0.5f * delta[1], 0.5f * delta[2]};
  a.preview_move(half, mo);  // the next frame of the drag
  a.cancel_move_preview();
  EXPECT_EQ(position_mismatch(a), "") << "after cancelling the preview";

  a.move(delta, mo);
  EXPECT_EQ(a.display_generation(), generation) << "a move must not reload the display";
  EXPECT_GT(a.display().position_override_count(), 3u);
  ASSERT_EQ(display_mismatch(a), "");
  ASSERT_EQ(position_mismatch(a), "") << "right after the move";
  EXPECT_NE(a.session().hierarchy().position, before);
  EXPECT_EQ(std::vector<float>(a.display().vertices().begin(), a.display().vertices().end()), previewed)
      << "the preview showed other positions than the move gave";
  EXPECT_EQ(a.selection(), std::vector<NodeId>{node}) << "a move keeps the selection";
  a.wait_sync();
  EXPECT_GT(a.display_generation(), generation);
  EXPECT_EQ(a.display().position_override_count(), 0u) << "the new runtime hierarchy has the positions itself";
  ASSERT_EQ(position_mismatch(a), "") << "after the swap";
  sweep(a, "after the move's swap");
  for (uint32_t k : {0u, a.session().max_position() / 2}) {
    a.set_position(k);
    ASSERT_EQ(position_mismatch(a), "") << "at position " << k << " after the swap";
  }
  a.set_target(LodTarget::faces(1800));

  ASSERT_TRUE(a.undo());
  EXPECT_EQ(a.session().hierarchy().position, before);
  ASSERT_EQ(position_mismatch(a), "") << "right after undo";
  a.wait_sync();
  ASSERT_EQ(position_mismatch(a), "") << "after undo's swap";
  ASSERT_TRUE(a.redo());
  ASSERT_EQ(position_mismatch(a), "") << "right after redo";
  a.set_position(0);  // the slider over overridden nodes, before the swap
  ASSERT_EQ(position_mismatch(a), "") << "slider after redo, before the swap";
  a.wait_sync();
  ASSERT_EQ(position_mismatch(a), "") << "after redo's swap";
}

// Box selection takes only what is visible: each selected vertex is the first surface on
// the ray from the eye to it (checked with single rays, not the box's pixel packets), and
// most vertices inside the box that are not selected are hidden on that ray.
TEST(EditorActions, BoxSelectionSkipsWhatTheSurfaceHides) {
  EditorActions a(load_model(test::data_path("cow.obj")));
  a.set_target(LodTarget::faces(1800));
  ScreenView v;
  const glm::vec3 eye(0.0f, 1.0f, 20.0f);
  v.view = glm::lookAt(eye, glm::vec3(0.0f, 1.0f, 0.0f), glm::vec3(0, 1, 0));
  v.projection = glm::perspective(glm::radians(45.0f), 1.0f, 0.1f, 100.0f);
  v.width = v.height = 200;
  a.select_mode = SelectMode::kVertices;
  a.select_screen_box(v, 0, 0, 200, 200, SelectOp::kReplace);
  const std::vector<NodeId> sel = a.selection();
  runtime::Instance& d = a.display();
  const std::vector<float>& pos = a.session().hierarchy().position;
  // How far in front of the vertex the eye ray to it meets the surface (0: it is the
  // first surface on that ray).
  auto gap = [&](NodeId n) {
    const glm::vec3 p(pos[3 * size_t(n.value)], pos[3 * size_t(n.value) + 1], pos[3 * size_t(n.value) + 2]);
    const glm::vec3 dir = glm::normalize(p - eye);
    runtime::PickHit hit;
    EXPECT_TRUE(d.pick(&eye.x, &dir.x, 1e30f, &hit).ok());
    return hit.hit ? std::max(0.0f, glm::length(p - eye) - hit.t) : 0.0f;
  };
  std::vector<NodeId> all;
  for (uint32_t x = 0; x < d.vertex_count(); ++x) all.push_back(NodeId(d.vertex_nodes()[x]));
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end()), all.end());
  ASSERT_GT(sel.size(), 0.2 * double(all.size())) << "the front of the cow is selected";
  EXPECT_LT(sel.size(), 0.8 * double(all.size())) << "the back of the cow is not";
  // A pixel here is ~0.08 units across (the cow is ~10 long): a vertex more than 0.5 behind
  // the surface on its ray is hidden whatever the rounding, one less than 0.01 is in view.
  size_t hidden_selected = 0, visible_rejected = 0, rejected = 0;
  for (NodeId n : all) {
    const float g = gap(n);
    if (std::binary_search(sel.begin(), sel.end(), n)) hidden_selected += g > 0.5f;
    else ++rejected, visible_rejected += g < 0.01f;
  }
  std::printf("box: %zu cut nodes, %zu selected (%zu hidden), %zu not (%zu in view)\n", all.size(), sel.size(),
              hidden_selected, rejected, visible_rejected);
  // Within a pixel of an occluding outline the pixel's ray and the exact ray to the vertex
  // can disagree: a few such vertices (not the ~half of the cut behind the surface).
  EXPECT_LE(hidden_selected, sel.size() / 50) << "selected vertices well behind the surface";
  EXPECT_LE(visible_rejected, rejected / 20) << "unselected vertices that are in plain view";
  // Patches: original vertices count by the same visibility, so fewer than without it.
  a.select_mode = SelectMode::kPatches;
  a.select_screen_box(v, 0, 0, 200, 200, SelectOp::kReplace);
  EXPECT_GT(a.selection().size(), 0.2 * double(all.size()));
  EXPECT_LT(a.selection().size(), 0.9 * double(all.size()));
}

}  // namespace
}  // namespace semisimp::editor
