// Edits a segment makes obsolete (edit_hierarchy.cpp): edits whose every change lies above
// the rebuilt cut leave the journal's edits for its "obsolete" list, with the reason, and the
// journal still replays to the same hierarchy.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "semisimp/authoring.h"
#include "test_models.h"

namespace semisimp::test {
namespace {

// An interior node at order index >= P whose refining reordering to a later index stays
// above P (its window starts at its own index).
NodeId node_above(const EditSession& s, uint32_t P) {
  const Hierarchy& h = s.hierarchy();
  return h.order[P + (uint32_t(h.order.size()) - P) / 4];
}

void expect_same(const Hierarchy& a, const Hierarchy& b) {
  EXPECT_EQ(a.order, b.order);
  EXPECT_EQ(a.children, b.children);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.face_death, b.face_death);
}

TEST(SegmentObsolete, AnOrderEditAboveTheCutBecomesObsoleteAndReplayStaysExact) {
  const BuiltModel& m = cow();
  EditSession s(m.mesh, m.h);
  const uint32_t P = s.resolve(LodTarget::faces(2000));
  // Kept: a simplifying reordering wholly below the cut (a node at index P/2 moved earlier).
  const NodeId below = s.hierarchy().order[P / 2];
  s.reorder(below, P / 4);
  // Obsolete: a refining reordering wholly above the cut.
  const NodeId above = node_above(s, P);
  const uint32_t idx = s.order_index(above);
  ASSERT_GE(idx, P);
  const uint32_t landed = s.reorder(above, idx + 50);
  ASSERT_EQ(s.undo_depth(), 2u);

  s.set_position(P);
  const float c[3] = {m.mesh.positions[0], m.mesh.positions[1], m.mesh.positions[2]};
  const float radius = 0.15f * compute_stats(m.mesh).diagonal();
  std::vector<NodeId> patch = s.select_sphere(c, radius, SelectMode::kPatches);
  ASSERT_GT(patch.size(), 20u);
  std::vector<ObsoleteEdit> obsolete = s.segment(patch);
  ASSERT_EQ(obsolete.size(), 1u);
  nlohmann::json rec = nlohmann::json::parse(obsolete[0].edit_json);
  EXPECT_EQ(rec["op"], "reorder");
  EXPECT_EQ(rec["node"], above.value);
  EXPECT_NE(obsolete[0].reason.find("above the cut at position " + std::to_string(P)), std::string::npos)
      << obsolete[0].reason;
  EXPECT_EQ(s.obsolete_edits().size(), 1u);
  EXPECT_EQ(s.check(), "");

  nlohmann::json j = nlohmann::json::parse(s.journal_json());
  ASSERT_EQ(j["edits"].size(), 2u);  // the kept reorder and the segment
  EXPECT_EQ(j["edits"][0]["node"], below.value);
  EXPECT_EQ(j["edits"][1]["op"], "segment");
  ASSERT_EQ(j["obsolete"].size(), 1u);
  EXPECT_EQ(j["obsolete"][0]["edit"]["node"], above.value);
  EXPECT_EQ(j["obsolete"][0]["by"], 1);
  EXPECT_EQ(j["obsolete"][0]["reason"], obsolete[0].reason);

  // Without the obsolete edit the journal replays to the same hierarchy.
  EditSession replay(m.mesh, m.h);
  replay.apply_script(s.journal_json(), "journal");
  expect_same(replay.hierarchy(), s.hierarchy());
  // A session continuing the journal (as from a .lodh) keeps the record of why.
  EditSession next(m.mesh, s.hierarchy(), s.journal_json());
  ASSERT_EQ(next.obsolete_edits().size(), 1u);
  EXPECT_EQ(next.obsolete_edits()[0].reason, obsolete[0].reason);
  EXPECT_EQ(nlohmann::json::parse(next.journal_json()), j);

  // Undoing the segment puts the edit back; redoing takes it out again.
  ASSERT_TRUE(s.undo());
  EXPECT_TRUE(s.obsolete_edits().empty());
  EXPECT_EQ(nlohmann::json::parse(s.journal_json())["edits"].size(), 2u);
  EXPECT_EQ(s.order_index(above), landed);
  ASSERT_TRUE(s.redo());
  EXPECT_EQ(s.obsolete_edits().size(), 1u);
  expect_same(replay.hierarchy(), s.hierarchy());
}

TEST(SegmentObsolete, AKeptEditReadingAboveTheCutKeepsEarlierOnes) {
  const BuiltModel& m = cow();
  EditSession s(m.mesh, m.h);
  const uint32_t P = s.resolve(LodTarget::faces(2000));
  const NodeId above = node_above(s, P);
  s.reorder(above, s.order_index(above) + 50);  // above the cut ...
  // ... but a later edit straddling the cut read the order there: a simplifying reordering
  // of a node above the cut to an index below it.
  const NodeId straddle = s.hierarchy().order[P + 10];
  s.reorder(straddle, P - 10);
  s.set_position(P);
  const float c[3] = {m.mesh.positions[0], m.mesh.positions[1], m.mesh.positions[2]};
  const float radius = 0.15f * compute_stats(m.mesh).diagonal();
  EXPECT_TRUE(s.segment(s.select_sphere(c, radius, SelectMode::kPatches)).empty());
  EXPECT_EQ(nlohmann::json::parse(s.journal_json())["edits"].size(), 3u);
  EditSession replay(m.mesh, m.h);
  replay.apply_script(s.journal_json(), "journal");
  expect_same(replay.hierarchy(), s.hierarchy());
}

TEST(SegmentObsolete, AMoveOfANodeAboveTheCutBecomesObsolete) {
  const BuiltModel& m = cow();
  EditSession s(m.mesh, m.h);
  const uint32_t coarse = s.resolve(LodTarget::faces(300));
  const uint32_t P = s.resolve(LodTarget::faces(2000));
  // A move at 300 faces of a cut node there that is above the cut at P, alone.
  s.set_position(coarse);
  NodeId moved;
  for (NodeId n : s.cut_nodes())
    if (!s.hierarchy().is_leaf(n) && s.order_index(n) >= P) moved = n;
  ASSERT_TRUE(moved.valid());
  const float d[3] = {0.01f, 0.0f, 0.0f};
  MoveOptions mo;
  s.move(moved, d, mo);  // ancestors follow; they are above the cut too
  // A move at P itself changes nodes at the cut: kept.
  s.set_position(P);
  const NodeId at_cut = s.cut_nodes()[s.cut_nodes().size() / 2];
  s.move(at_cut, d, mo);
  const float c[3] = {m.mesh.positions[0], m.mesh.positions[1], m.mesh.positions[2]};
  const float radius = 0.15f * compute_stats(m.mesh).diagonal();
  std::vector<ObsoleteEdit> obsolete = s.segment(s.select_sphere(c, radius, SelectMode::kPatches));
  ASSERT_EQ(obsolete.size(), 1u);
  EXPECT_EQ(nlohmann::json::parse(obsolete[0].edit_json)["node"], moved.value);
  EditSession replay(m.mesh, m.h);
  replay.apply_script(s.journal_json(), "journal");
  expect_same(replay.hierarchy(), s.hierarchy());
}

}  // namespace
}  // namespace semisimp::test
