// Hierarchy::build_order: the automatic order list survives every renumbering (depth-first
// ids, streaming ids of compact files), .lodh files of every layout, and segment edits, so
// that automatic_order() — what journals replay from, what `semisimp info` and the editor
// call "automatic" — names the builder's collapses whatever the ids.
#include <gtest/gtest.h>

#include <algorithm>

#include "semisimp/authoring.h"
#include "test_models.h"

namespace semisimp::test {
namespace {

std::vector<NodeId> id_order(const Hierarchy& h) {
  Hierarchy bare = h;
  bare.build_order.clear();
  return automatic_order(bare);
}

// The automatic order as order-list places: the same in every numbering of the hierarchy.
std::vector<uint32_t> automatic_places(const Hierarchy& h) {
  std::vector<uint32_t> place(h.node_count(), ~0u), out;
  for (uint32_t i = 0; i < h.order.size(); ++i) place[h.order[i].value] = i;
  for (NodeId n : automatic_order(h)) out.push_back(place[n.value]);
  return out;
}

// The cow with an edited order list (a few order edits, as an author makes them).
EditSession edited_cow(Mesh mesh, Hierarchy h) {
  EditSession s(std::move(mesh), std::move(h));
  s.set_position(s.resolve(LodTarget::faces(1500)));
  s.refine_locally(s.select_vertices({VertexId(5), VertexId(900)}));
  s.set_position(s.resolve(LodTarget::faces(400)));
  s.simplify_locally(s.select_vertices({VertexId(77)}));
  s.reorder(s.hierarchy().order[300], 20);
  return s;
}

TEST(BuildOrder, DepthFirstIdsKeepTheAutomaticOrderList) {
  Mesh mesh = cow().mesh;
  Hierarchy h = cow().h;
  ASSERT_TRUE(h.build_order.empty()) << "the builder's ids are its build order";
  IdRenumbering map;
  renumber_depth_first(mesh, h, {}, &map);
  EXPECT_NE(h.order, id_order(h)) << "post-order moved the interior ids";
  EXPECT_EQ(automatic_order(h), h.order) << "an unedited order list is still automatic";
  EXPECT_EQ(check_build_order(h), "");
  // The same collapses as the builder's, in its order.
  const std::vector<NodeId> before = automatic_order(cow().h);
  ASSERT_EQ(before.size(), h.build_order.size());
  for (size_t i = 0; i < before.size(); ++i) ASSERT_EQ(h.build_order[i].value, map.node[before[i].value]);
  // The editor's "automatic" reference (tools/editor set_reference) is automatic_order.
  EditSession s(mesh, h);
  EXPECT_EQ(s.check(), "");
  EXPECT_EQ(automatic_order(s.hierarchy()), s.hierarchy().order);
}

TEST(BuildOrder, RenumberingAnEditedHierarchyMapsItsBuildOrder) {
  EditSession s = edited_cow(cow().mesh, cow().h);
  Mesh mesh = s.mesh();
  Hierarchy h = s.hierarchy();
  ASSERT_NE(h.order, automatic_order(h));
  IdRenumbering map;
  renumber_depth_first(mesh, h, {}, &map);
  const std::vector<NodeId> before = automatic_order(s.hierarchy());
  const std::vector<NodeId> after = automatic_order(h);
  ASSERT_EQ(before.size(), after.size());
  for (size_t i = 0; i < before.size(); ++i) ASSERT_EQ(after[i].value, map.node[before[i].value]);
  EXPECT_NE(h.order, after) << "still edited";
  EXPECT_EQ(automatic_places(h), automatic_places(s.hierarchy()));
}

TEST(BuildOrder, AJournalReplaysFromTheBuildOrderOfADepthFirstFile) {
  Mesh mesh = cow().mesh;
  Hierarchy h = cow().h;
  renumber_depth_first(mesh, h);
  EditSession a = edited_cow(mesh, h);
  const std::string journal = a.journal_json();
  const std::string dir = temp_dir();
  for (int flat = 0; flat < 2; ++flat) {
    SCOPED_TRACE(flat ? "flat" : "packed");
    LodhWriteOptions o;
    o.flat = flat;
    o.journal_json = journal;
    write_lodh(dir + "/edited.lodh", a.mesh(), a.hierarchy(), o);
    Mesh m2;
    Hierarchy h2;
    std::string stored;
    read_lodh(dir + "/edited.lodh", m2, h2, &stored);
    EXPECT_EQ(h2.order, a.hierarchy().order);
    EXPECT_EQ(automatic_order(h2), h.order) << "the file kept the build order";
    Hierarchy base = h2;
    base.order = automatic_order(base);  // what `edit --verify` and the editor start from
    EditSession replay(m2, base);
    replay.apply_script(stored, "stored journal");
    EXPECT_EQ(replay.hierarchy().order, h2.order);
    // Starting from the id order instead (what automatic_order gave before) is a different
    // order list, so the replay could not have matched.
    EXPECT_NE(id_order(h2), automatic_order(h2));
  }
}

TEST(BuildOrder, EveryLayoutKeepsTheBuildOrderOfAnEditedHierarchy) {
  // Streaming ids and compact number interior nodes by order-list place: before the build
  // order was stored, an edited hierarchy written so lost its automatic order.
  for (int dfs = 0; dfs < 2; ++dfs) {
    Mesh mesh = cow().mesh;
    Hierarchy h = cow().h;
    if (dfs) renumber_depth_first(mesh, h);
    EditSession s = edited_cow(mesh, h);
    const std::vector<uint32_t> want = automatic_places(s.hierarchy());
    const std::string dir = temp_dir();
    struct Layout {
      const char* name;
      LodhWriteOptions o;
    };
    std::vector<Layout> layouts(6);
    layouts[0].name = "packed";
    layouts[1].name = "flat", layouts[1].o.flat = true;
    layouts[2].name = "exact", layouts[2].o.exact = true;
    layouts[3].name = "streaming ids", layouts[3].o.renumber = true;
    layouts[4].name = "streaming ids exact", layouts[4].o.renumber = true, layouts[4].o.exact = true;
    layouts[5].name = "compact", layouts[5].o.compact = true;
    for (const Layout& l : layouts) {
      SCOPED_TRACE(std::string(l.name) + (dfs ? ", depth-first ids" : ", build-order ids"));
      write_lodh(dir + "/x.lodh", s.mesh(), s.hierarchy(), l.o);
      Mesh m2;
      Hierarchy h2;
      read_lodh(dir + "/x.lodh", m2, h2);
      ASSERT_EQ(check_build_order(h2), "");
      EXPECT_EQ(automatic_places(h2), want);
      EXPECT_NE(automatic_order(h2), h2.order);
      // The automatic order replays as an order list: the same face counts as the original's.
      EXPECT_EQ(face_counts(h2, automatic_order(h2)), face_counts(s.hierarchy(), automatic_order(s.hierarchy())));
    }
  }
}

TEST(BuildOrder, SegmentKeepsTheKeptNodesInBuildOrderThenTheRebuild) {
  Mesh mesh = cow().mesh;
  Hierarchy h = cow().h;
  renumber_depth_first(mesh, h);
  const uint32_t P = position_for_face_count(h, 2000);
  std::vector<NodeId> node_map;
  const Hierarchy r = rebuild_above_cut(h, mesh, P, {}, &node_map);
  ASSERT_EQ(check_hierarchy(r), "");
  ASSERT_EQ(check_build_order(r), "");
  // Kept nodes (applied at P): h's build order restricted to them, mapped; then the rest.
  std::vector<NodeId> kept;
  for (NodeId n : automatic_order(h))
    if (node_map[n.value].valid()) kept.push_back(node_map[n.value]);
  ASSERT_EQ(kept.size(), P);
  const std::vector<NodeId> got = automatic_order(r);
  ASSERT_EQ(got.size(), r.interior_count());
  EXPECT_TRUE(std::equal(kept.begin(), kept.end(), got.begin()));
  for (size_t i = kept.size(); i < got.size(); ++i) ASSERT_EQ(got[i].value, r.leaf_count + i) << "creation order";
  // A hierarchy whose build order is its id order keeps none after a rebuild either.
  const Hierarchy plain = rebuild_above_cut(cow().h, cow().mesh, P);
  EXPECT_TRUE(plain.build_order.empty());

  // Through an edit session (undoable), on a patch around a vertex.
  EditSession s(mesh, h);
  s.set_position(P);
  const float* c = &mesh.positions[0];
  s.segment(s.select_sphere(c, 0.2f * compute_stats(mesh).diagonal(), SelectMode::kPatches));
  EXPECT_EQ(s.check(), "");
  EXPECT_EQ(check_build_order(s.hierarchy()), "");
  ASSERT_TRUE(s.undo());
  EXPECT_EQ(s.hierarchy().build_order, h.build_order);
}

TEST(BuildOrder, AnInvalidBuildOrderIsRefusedByName) {
  Mesh mesh = cow().mesh;
  Hierarchy h = cow().h;
  h.build_order = automatic_order(h);
  std::reverse(h.build_order.begin(), h.build_order.end());  // parents before children
  EXPECT_NE(check_build_order(h).find("build_order"), std::string::npos) << check_build_order(h);
  try {
    EditSession s(mesh, h);
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("build_order"), std::string::npos) << e.what();
  }
  EXPECT_THROW(renumber_depth_first(mesh, h), Error);
  const std::string dir = temp_dir();
  try {
    write_lodh(dir + "/bad.lodh", mesh, h);
    FAIL() << "written";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("build order"), std::string::npos) << e.what();
  }
  h.build_order.pop_back();
  EXPECT_NE(check_build_order(h), "");
}

}  // namespace
}  // namespace semisimp::test
