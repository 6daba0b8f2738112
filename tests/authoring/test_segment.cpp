// Segmented resimplification (edit_hierarchy.cpp, Li & Watson §5.4) of the bunny's head.
#include <gtest/gtest.h>

#include <set>

#include "semisimp/authoring.h"
#include "test_support.h"

namespace semisimp::test {
namespace {

TEST(Segment, TheBunnysHeadSimplifiesOnItsOwnThenMerges) {
  Mesh mesh = import_mesh(data_path("stanford-bunny.obj"));
  Hierarchy h = build_hierarchy(mesh);
  EditSession s(mesh, h);
  s.set_position(s.resolve(LodTarget::faces(20000)));
  const uint32_t P = s.position();
  const float c[3] = {-0.066f, 0.125f, 0.01f};
  std::vector<NodeId> patch = s.select_sphere(c, 0.036f, SelectMode::kPatches);
  ASSERT_GT(patch.size(), 100u);
  const std::vector<NodeId> order0 = s.hierarchy().order;
  Mesh cut0 = extract_cut_at_position(s.hierarchy(), s.mesh(), P);
  s.segment(patch);
  ASSERT_EQ(s.check(), "");
  const Hierarchy& r = s.hierarchy();
  ASSERT_EQ(check_hierarchy(r), "");
  EXPECT_EQ(s.position(), P);
  // The cut where the edit was made is unchanged.
  Mesh cut1 = extract_cut_at_position(r, s.mesh(), P);
  EXPECT_EQ(cut0.corners, cut1.corners);
  EXPECT_EQ(cut0.positions, cut1.positions);
  // Leaves of the patch: those under a selected node (the border ring goes to the surround,
  // so count the leaves whose new ancestors stay pure).
  const uint32_t L = r.leaf_count, N = r.node_count();
  std::vector<uint32_t> label(N, 0);  // 1 patch, 0 surround, 2 mixed
  {
    // The patch as the session defines it: the selected cut nodes minus the border ring
    // (those sharing a cut face with an unselected node); a leaf is in it when its cut node
    // at P is.
    std::set<uint32_t> selected;
    for (NodeId n : patch) selected.insert(n.value);
    CutMapping map;
    Mesh cut = extract_cut_at_position(h, mesh, P, &map);
    std::set<uint32_t> border;
    for (uint32_t f = 0; f < cut.face_count(); ++f) {
      uint32_t nodes[3], in = 0;
      for (int k = 0; k < 3; ++k) {
        nodes[k] = map.vertex_node[cut.wedge_vertex[cut.corners[3 * f + k].value].value].value;
        in += selected.count(nodes[k]);
      }
      if (in > 0 && in < 3)
        for (uint32_t x : nodes)
          if (selected.count(x)) border.insert(x);
    }
    EXPECT_GT(border.size(), 0u);
    EXPECT_LT(border.size(), selected.size());
    EditSession before(mesh, h);
    before.set_position(P);
    for (uint32_t v = 0; v < L; ++v) {
      uint32_t n = before.cut_node_of(VertexId(v)).value;
      label[v] = selected.count(n) && !border.count(n) ? 1 : 0;
    }
  }
  uint32_t first_mixed = ~0u;
  for (uint32_t i = 0; i < r.order.size(); ++i) {
    uint32_t n = r.order[i].value, a = r.children[2 * n].value, b = r.children[2 * n + 1].value;
    label[n] = label[a] == label[b] ? label[a] : 2;
    if (label[n] == 2 && first_mixed == ~0u) first_mixed = i;
  }
  ASSERT_NE(first_mixed, ~0u);
  EXPECT_GE(first_mixed, P) << "nothing below the cut changed";
  // At the first collapse that joins patch and surround, the patch interior is one node
  s.set_position(first_mixed);
  uint32_t patch_nodes = 0;
  for (NodeId n : s.cut_nodes()) patch_nodes += label[n.value] == 1;
  EXPECT_EQ(patch_nodes, 1u) << "the patch resolves to one node";
  uint32_t roots = 0;
  for (NodeId p : r.parent) roots += !p.valid();
  uint32_t roots0 = 0;
  for (NodeId p : h.parent) roots0 += !p.valid();
  EXPECT_EQ(roots, roots0) << "the rest of the hierarchy is complete";
  // Undo restores the old hierarchy exactly; the journal replays the segment.
  std::string journal = s.journal_json();
  ASSERT_TRUE(s.undo());
  EXPECT_EQ(s.hierarchy().order, order0);
  EXPECT_EQ(s.hierarchy().position, h.position);
  ASSERT_TRUE(s.redo());
  EXPECT_EQ(s.hierarchy().order, r.order);
  EditSession replay(mesh, h);
  replay.apply_script(journal, "journal");
  EXPECT_EQ(replay.hierarchy().order, s.hierarchy().order);
  EXPECT_EQ(replay.hierarchy().children, s.hierarchy().children);
  // A patch that is all border is refused.
  s.set_position(P);
  EXPECT_THROW(s.segment({s.cut_nodes()[0]}), Error);
}

}  // namespace
}  // namespace semisimp::test
