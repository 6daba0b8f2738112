// EditSession::partition (edit_hierarchy.cpp): the hierarchy above a cut rebuilt with the
// cut nodes labelled by skinning joint, so each joint's region is one node before the
// regions merge; scripted as op "partition", undoable, replayable.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "semisimp/authoring.h"
#include "test_models.h"

namespace semisimp::test {
namespace {

TEST(SegmentPartition, BySkinTheTwoJointRegionsEachResolveToOneNodeBeforeTheyMerge) {
  const BuiltModel& m = built_model("skinned_cylinder.gltf");
  EditSession s(m.mesh, m.h);
  s.set_position(s.resolve(LodTarget::faces(m.mesh.face_count() / 3)));
  const uint32_t P = s.position();
  // Each cut node's label as partition() gives it: the label most of its leaves have.
  std::vector<uint32_t> vl = partition_vertices(m.mesh, PartitionBy::kSkin);
  const uint32_t L = m.h.leaf_count;
  std::vector<uint32_t> votes(2 * size_t(m.h.node_count()), 0);
  for (uint32_t v = 0; v < L; ++v) ++votes[2 * size_t(s.cut_node_of(VertexId(v)).value) + vl[v]];
  std::vector<uint32_t> leaf_label(L);
  for (uint32_t v = 0; v < L; ++v) {
    uint32_t n = s.cut_node_of(VertexId(v)).value;
    leaf_label[v] = votes[2 * size_t(n) + 1] > votes[2 * size_t(n)] ? 1 : 0;
  }
  const std::string script = R"({"edits": [{"op": "partition", "by": "skin"}]})";
  s.apply_script(script, "partition.json");
  ASSERT_EQ(s.check(), "");
  const Hierarchy& r = s.hierarchy();
  ASSERT_EQ(check_hierarchy(r), "");
  EXPECT_EQ(s.position(), P);
  const uint32_t N = r.node_count();
  std::vector<uint32_t> label(leaf_label);
  label.resize(N, 0);
  uint32_t first_mixed = ~0u;
  for (uint32_t i = 0; i < r.order.size(); ++i) {
    uint32_t n = r.order[i].value, a = label[r.children[2 * size_t(n)].value],
             b = label[r.children[2 * size_t(n) + 1].value];
    label[n] = a == b ? a : 2;
    if (label[n] == 2 && first_mixed == ~0u) first_mixed = i;
  }
  ASSERT_NE(first_mixed, ~0u);
  EXPECT_GE(first_mixed, P);
  s.set_position(first_mixed);
  uint32_t pure[3] = {0, 0, 0};
  for (NodeId n : s.cut_nodes()) ++pure[label[n.value]];
  EXPECT_EQ(pure[0], 1u) << "the lower joint's region is one node";
  EXPECT_EQ(pure[1], 1u) << "the upper joint's region is one node";
  EXPECT_EQ(pure[2], 0u);

  nlohmann::json j = nlohmann::json::parse(s.journal_json());
  ASSERT_EQ(j["edits"].size(), 1u);
  EXPECT_EQ(j["edits"][0]["op"], "partition");
  EXPECT_EQ(j["edits"][0]["by"], "skin");
  EXPECT_EQ(j["edits"][0]["labels"], 2);
  EditSession replay(m.mesh, m.h);
  replay.apply_script(s.journal_json(), "journal");
  EXPECT_EQ(replay.hierarchy().order, r.order);
  EXPECT_EQ(replay.hierarchy().children, r.children);
  ASSERT_TRUE(s.undo());
  EXPECT_EQ(s.hierarchy().order, m.h.order);
  EXPECT_EQ(s.hierarchy().children, m.h.children);
}

TEST(SegmentPartition, BadPartitionsAreRefused) {
  const BuiltModel& m = cow();
  EditSession s(m.mesh, m.h);
  EXPECT_THROW(s.partition(PartitionBy::kSkin), Error);  // the cow has no skinning
  try {
    s.apply_script(R"({"edits": [{"op": "partition", "by": "bones"}]})", "p.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidData);
    EXPECT_NE(std::string(e.what()).find("p.json: edits[0]: by must be"), std::string::npos) << e.what();
  }
  EXPECT_EQ(s.undo_depth(), 0u);
}

}  // namespace
}  // namespace semisimp::test
