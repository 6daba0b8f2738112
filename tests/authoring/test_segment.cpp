// Segmented resimplification (edit_hierarchy.cpp, Li & Watson §5.4) of the bunny's head.
#include <gtest/gtest.h>

#include <set>

#include "semisimp/authoring.h"
#include "test_models.h"
#include "test_support.h"

namespace semisimp::test {
namespace {

TEST(Segment, TheBunnysHeadSimplifiesOnItsOwnThenMerges) {
  const BuiltModel& m = built_model("stanford-bunny.obj");
  const Mesh& mesh = m.mesh;
  const Hierarchy& h = m.h;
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
  const Hierarchy r = s.hierarchy();  // a copy: undo and redo below swap the session's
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

// The test, explicitly: after segmenting the bunny's head, at every sampled LOD
// position from the segment's to the last, no face has a corner whose cut node lies wholly
// inside the patch and another wholly outside unless it is a border-ring face (its original
// corners are already on both sides); the patch resolves to one node before any node mixes
// the two; every component ends as one root.
TEST(Segment, NoCutCoarserThanTheSegmentMixesThePatchAndItsSurroundOffTheBorderRing) {
  const BuiltModel& m = built_model("stanford-bunny.obj");
  EditSession s(m.mesh, m.h);
  s.set_position(s.resolve(LodTarget::faces(20000)));
  const uint32_t P = s.position();
  const float c[3] = {-0.066f, 0.125f, 0.01f};
  std::vector<NodeId> patch = s.select_sphere(c, 0.036f, SelectMode::kPatches);
  ASSERT_GT(patch.size(), 100u);
  // Leaves inside: under a selected node that shares no cut face with an unselected one.
  std::vector<uint8_t> selected(s.hierarchy().node_count(), 0);
  for (NodeId n : patch) selected[n.value] = 1;
  std::vector<uint8_t> on_border(selected.size(), 0);
  for (uint32_t f = 0; f < m.mesh.face_count(); ++f) {
    if (s.is_applied(m.h.face_death[f])) continue;
    NodeId k[3];
    uint32_t in = 0;
    for (int j = 0; j < 3; ++j) in += selected[(k[j] = s.cut_node_of(m.mesh.corner_vertex(FaceId(f), j))).value];
    if (in > 0 && in < 3)
      for (NodeId x : k) on_border[x.value] = selected[x.value];
  }
  const uint32_t L = m.h.leaf_count;
  std::vector<uint32_t> label(L);  // 1 inside, 0 outside (the border ring included)
  uint32_t inside_leaves = 0;
  for (uint32_t v = 0; v < L; ++v) {
    uint32_t n = s.cut_node_of(VertexId(v)).value;
    inside_leaves += label[v] = selected[n] && !on_border[n];
  }
  ASSERT_GT(inside_leaves, 1000u);
  std::vector<uint8_t> ring(m.mesh.face_count(), 0);  // original faces with corners on both sides
  uint32_t ring_faces = 0;
  for (uint32_t f = 0; f < m.mesh.face_count(); ++f) {
    uint32_t in = 0;
    for (int j = 0; j < 3; ++j) in += label[m.mesh.corner_vertex(FaceId(f), j).value];
    ring_faces += ring[f] = in > 0 && in < 3;
  }
  ASSERT_GT(ring_faces, 0u);

  s.segment(patch);
  ASSERT_EQ(s.check(), "");
  const Hierarchy& r = s.hierarchy();
  ASSERT_EQ(check_hierarchy(r), "");
  const uint32_t N = r.node_count(), end = uint32_t(r.order.size());
  label.resize(N);  // 2: mixed
  for (NodeId n : r.order) {
    uint32_t a = label[r.children[2 * size_t(n.value)].value], b = label[r.children[2 * size_t(n.value) + 1].value];
    label[n.value] = a == b ? a : 2;
  }
  // The patch root: the first node holding every inside leaf.
  uint32_t patch_root = ~0u, first_mixed = ~0u;
  std::vector<uint32_t> count(N, 0);
  for (uint32_t v = 0; v < L; ++v) count[v] = label[v] == 1;
  for (uint32_t i = 0; i < end; ++i) {
    uint32_t n = r.order[i].value;
    count[n] = count[r.children[2 * size_t(n)].value] + count[r.children[2 * size_t(n) + 1].value];
    if (count[n] == inside_leaves && label[n] == 1 && patch_root == ~0u) patch_root = i;
    if (label[n] == 2 && first_mixed == ~0u) first_mixed = i;
  }
  ASSERT_NE(patch_root, ~0u) << "the patch resolves to one node";
  ASSERT_NE(first_mixed, ~0u);
  EXPECT_LT(patch_root, first_mixed) << "the patch is one node before it merges with the surround";

  // Every 64th position from P to the end, and every position around the patch root.
  std::vector<uint32_t> positions;
  for (uint32_t k = P; k <= end; k += 64) positions.push_back(k);
  for (uint32_t k = patch_root; k <= std::min(end, patch_root + 3); ++k) positions.push_back(k);
  positions.push_back(end);
  std::vector<uint32_t> cut(N);
  uint32_t checked_faces = 0, ring_seen = 0;
  for (uint32_t k : positions) {
    AppliedSet applied = applied_at_position(r, r.order, k);
    for (uint32_t n = N; n-- > 0;) {
      uint32_t p = r.parent[n].value;
      cut[n] = (p != ~0u && (p < L || applied[p])) ? cut[p] : n;
    }
    for (uint32_t f = 0; f < m.mesh.face_count(); ++f) {
      uint32_t d = r.face_death[f].value;
      if (d == ~0u || d < L || applied[d]) continue;
      bool in = false, out = false;
      for (int j = 0; j < 3; ++j) {
        uint32_t x = label[cut[m.mesh.corner_vertex(FaceId(f), j).value]];
        in |= x == 1, out |= x == 0;
      }
      ++checked_faces;
      if (in && out) {
        ASSERT_TRUE(ring[f]) << "position " << k << ": face " << f << " joins the patch and its surround";
        ++ring_seen;
      }
    }
  }
  EXPECT_GT(checked_faces, 100000u);
  EXPECT_GT(ring_seen, 0u);
  // The rest is complete: one root per component, as before.
  uint32_t roots = 0, roots0 = 0;
  for (NodeId p : r.parent) roots += !p.valid();
  for (NodeId p : m.h.parent) roots0 += !p.valid();
  EXPECT_EQ(roots, roots0);
}

}  // namespace
}  // namespace semisimp::test
