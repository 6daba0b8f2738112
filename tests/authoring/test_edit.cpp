// Edit sessions (edit_*.cpp): Li & Watson §5.2 order manipulation on real models, undo/redo,
// edit scripts and journal replay.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <set>

#include "semisimp/authoring.h"
#include "test_models.h"
#include "test_support.h"

namespace semisimp::test {
namespace {


EditSession cow_session() { return EditSession(cow().mesh, cow().h); }

// Every ancestor of n (parents up to the root).
std::set<uint32_t> ancestors(const Hierarchy& h, NodeId n) {
  std::set<uint32_t> out;
  for (NodeId p = h.parent[n.value]; p.valid(); p = h.parent[p.value]) out.insert(p.value);
  return out;
}
std::set<uint32_t> descendants(const Hierarchy& h, NodeId n, bool with_leaves = false) {
  std::set<uint32_t> out;
  std::vector<uint32_t> stack{n.value};
  while (!stack.empty()) {
    uint32_t x = stack.back();
    stack.pop_back();
    if (x < h.leaf_count) continue;
    for (int k = 0; k < 2; ++k) {
      uint32_t c = h.children[2 * size_t(x) + k].value;
      if (c >= h.leaf_count || with_leaves) out.insert(c);
      if (c >= h.leaf_count) stack.push_back(c);
    }
  }
  return out;
}
std::vector<NodeId> without(const std::vector<NodeId>& order, const std::set<uint32_t>& drop) {
  std::vector<NodeId> out;
  for (NodeId n : order)
    if (!drop.count(n.value)) out.push_back(n);
  return out;
}

// The cow's head: the region around its extreme vertex along +x.
void head_sphere(const Mesh& m, float c[3], float* r) {
  uint32_t best = 0;
  for (uint32_t v = 0; v < m.vertex_count(); ++v)
    if (m.positions[3 * v] > m.positions[3 * best]) best = v;
  MeshStats st = compute_stats(m);
  for (int k = 0; k < 3; ++k) c[k] = m.positions[3 * best + k];
  *r = 0.12f * st.diagonal();
}

TEST(EditSession, StartsAtTheLeavesWithTheHierarchyOrder) {
  EditSession s = cow_session();
  EXPECT_EQ(s.position(), 0u);
  EXPECT_EQ(s.max_position(), cow().h.interior_count());
  EXPECT_EQ(s.face_count(), cow().mesh.face_count());
  EXPECT_EQ(s.hierarchy().order, cow().h.order);
  EXPECT_EQ(automatic_order(cow().h), cow().h.order);
  EXPECT_EQ(s.check(), "");
  std::vector<uint32_t> counts = face_counts(cow().h, cow().h.order);
  for (uint32_t k = 0; k <= s.max_position(); k += 97) EXPECT_EQ(s.face_count_at(k), counts[k]);
  EXPECT_EQ(s.resolve(LodTarget::faces(588)), position_for_face_count(cow().h, 588));
  EXPECT_EQ(s.resolve(LodTarget::position(1u << 30)), s.max_position());
}

TEST(EditSession, RandomReordersKeepThePartialOrderAndFaceCounts) {
  EditSession s = cow_session();
  const Hierarchy& h = s.hierarchy();
  std::mt19937 rng(7);
  uint32_t exact = 0, trials = 300;
  for (uint32_t t = 0; t < trials; ++t) {
    std::vector<NodeId> before = h.order;
    NodeId n = before[rng() % before.size()];
    uint32_t i = s.order_index(n), k = rng() % uint32_t(before.size());
    uint32_t landed = s.reorder(n, k);
    ASSERT_EQ(s.check(), "") << "after reorder " << t;
    ASSERT_EQ(s.order_index(n), landed);
    ASSERT_EQ(check_order(h, h.order), "");
    if (landed == k) ++exact;
    if (k > i) {  // refining: the ancestors end after n, everything else keeps its order
      std::set<uint32_t> moved = ancestors(h, n);
      for (uint32_t a : moved) EXPECT_GT(s.order_index(NodeId(a)), landed);
      moved.insert(n.value);
      EXPECT_EQ(without(before, moved), without(h.order, moved));
      EXPECT_LE(landed, k);
    } else if (k < i) {  // simplifying: the descendants end before n
      std::set<uint32_t> moved = descendants(h, n);
      for (uint32_t d : moved) EXPECT_LT(s.order_index(NodeId(d)), landed);
      moved.insert(n.value);
      EXPECT_EQ(without(before, moved), without(h.order, moved));
      EXPECT_GE(landed, k);
    }
    std::vector<uint32_t> counts = face_counts(h, h.order);
    for (uint32_t q = 0; q <= s.max_position(); q += 61) ASSERT_EQ(s.face_count_at(q), counts[q]);
  }
  EXPECT_GT(exact, trials / 2) << "most reorders reach the requested index";
  // Undo everything: the automatic order comes back exactly.
  while (s.undo()) {
  }
  EXPECT_EQ(h.order, cow().h.order);
  EXPECT_EQ(s.check(), "");
}

TEST(EditSession, RefiningReorderMovesAncestorsAfterIt) {
  EditSession s = cow_session();
  const Hierarchy& h = s.hierarchy();
  // A node with a parent and a grandparent: delaying it past both drags them along.
  NodeId n;
  for (NodeId x : h.order) {
    NodeId p = h.parent[x.value];
    if (p.valid() && h.parent[p.value].valid()) {
      n = x;
      break;
    }
  }
  ASSERT_TRUE(n.valid());
  NodeId p = h.parent[n.value], g = h.parent[p.value];
  uint32_t k = s.order_index(g.value < h.node_count() ? g : p) + 5;
  uint32_t landed = s.reorder(n, k);
  EXPECT_EQ(landed, k);
  EXPECT_EQ(s.order_index(p), k + 1);
  EXPECT_EQ(s.order_index(g), k + 2);
  // And back: a simplifying reorder of the grandparent to the start pulls both down.
  uint32_t back = s.reorder(g, 0);
  EXPECT_LT(s.order_index(p), back);
  EXPECT_LT(s.order_index(n), s.order_index(p));
  EXPECT_EQ(s.check(), "");
}

TEST(EditSession, LocalRefinementReplacesSelectedNodesByTheirChildrenThenUndoRestores) {
  EditSession s = cow_session();
  s.set_position(s.resolve(LodTarget::faces(2000)));
  const uint32_t P = s.position(), faces = s.face_count();
  const std::vector<NodeId> order0 = s.hierarchy().order;
  const std::vector<NodeId> cut0 = s.cut_nodes();
  float c[3], r;
  head_sphere(s.mesh(), c, &r);
  std::vector<NodeId> sel = s.select_sphere(c, r, SelectMode::kVertices);
  ASSERT_GT(sel.size(), 5u);
  s.refine_locally(sel);
  EXPECT_EQ(s.check(), "");
  uint32_t interior = 0;
  std::set<uint32_t> selected;
  for (NodeId n : sel) {
    selected.insert(n.value);
    if (n.value < s.hierarchy().leaf_count) {
      EXPECT_TRUE(s.is_cut_node(n));
      continue;
    }
    ++interior;
    EXPECT_FALSE(s.is_applied(n)) << "node " << n.value;
    for (int k = 0; k < 2; ++k) EXPECT_TRUE(s.is_cut_node(s.hierarchy().children[2 * n.value + k]));
  }
  EXPECT_EQ(s.position(), P - interior);
  EXPECT_GT(s.face_count(), faces);
  for (NodeId n : cut0) {  // the rest of the cut is untouched
    if (!selected.count(n.value)) {
      EXPECT_TRUE(s.is_cut_node(n)) << "node " << n.value;
    }
  }
  std::vector<NodeId> refined = s.hierarchy().order;
  ASSERT_TRUE(s.undo());
  EXPECT_EQ(s.hierarchy().order, order0);
  EXPECT_EQ(s.position(), P);
  EXPECT_EQ(s.face_count(), faces);
  EXPECT_EQ(s.cut_nodes(), cut0);
  ASSERT_TRUE(s.redo());
  EXPECT_EQ(s.hierarchy().order, refined);
  EXPECT_FALSE(s.redo());
  EXPECT_EQ(s.check(), "");
}

TEST(EditSession, LocalSimplificationReplacesSelectedNodesByTheirParents) {
  EditSession s = cow_session();
  s.set_position(s.resolve(LodTarget::faces(3000)));
  const uint32_t faces = s.face_count();
  float c[3], r;
  head_sphere(s.mesh(), c, &r);
  std::vector<NodeId> sel = s.select_sphere(c, r, SelectMode::kVertices);
  ASSERT_GT(sel.size(), 5u);
  std::vector<NodeId> cut0 = s.cut_nodes();
  s.simplify_locally(sel);
  EXPECT_EQ(s.check(), "");
  EXPECT_LT(s.face_count(), faces);
  std::set<uint32_t> touched;
  for (NodeId n : sel) {
    NodeId p = s.hierarchy().parent[n.value];
    if (!p.valid()) continue;
    EXPECT_TRUE(s.is_applied(p)) << "parent of " << n.value;
    for (uint32_t d : descendants(s.hierarchy(), p, true)) touched.insert(d);
  }
  // Cut nodes away from the selected ones' parents stay in the cut.
  for (NodeId n : cut0) {
    if (!touched.count(n.value)) {
      EXPECT_TRUE(s.is_cut_node(n)) << "node " << n.value;
    }
  }
  EXPECT_TRUE(s.undo());
  EXPECT_EQ(s.cut_nodes(), cut0);
}

TEST(EditSession, FeaturePreservationKeepsTheHeadAtTheTargetFaceCount) {
  EditSession s = cow_session();
  const uint32_t at = s.resolve(LodTarget::faces(3000));
  s.set_position(at);
  float c[3], r;
  head_sphere(s.mesh(), c, &r);
  std::vector<NodeId> sel = s.select_sphere(c, r, SelectMode::kPatches);
  ASSERT_GT(sel.size(), 10u);
  const std::vector<NodeId> order0 = s.hierarchy().order;
  s.preserve(sel, at, LodTarget::faces(588));
  EXPECT_EQ(s.check(), "");
  EXPECT_LE(s.face_count(), 588u);
  EXPECT_GT(s.face_count(), 560u) << "the target is met, not overshot";
  for (NodeId n : sel) EXPECT_TRUE(s.is_cut_node(n)) << "node " << n.value;
  // Finer positions are untouched.
  EXPECT_TRUE(std::equal(order0.begin(), order0.begin() + at, s.hierarchy().order.begin()));
  // Automatic order at 588 faces shows far fewer of them.
  EditSession a = cow_session();
  a.set_position(a.resolve(LodTarget::faces(588)));
  uint32_t visible = 0;
  for (NodeId n : sel) visible += a.is_cut_node(n);
  EXPECT_LT(visible, sel.size() / 2);
}

TEST(EditSession, FeatureEliminationSimplifiesARegionAtAFinerPosition) {
  EditSession s = cow_session();
  const uint32_t at = s.resolve(LodTarget::faces(588));
  s.set_position(at);
  float c[3], r;
  head_sphere(s.mesh(), c, &r);
  std::vector<NodeId> sel = s.select_sphere(c, r, SelectMode::kPatches);
  ASSERT_GT(sel.size(), 3u);
  const std::vector<NodeId> order0 = s.hierarchy().order;
  s.eliminate(sel, at, LodTarget::faces(3000));
  EXPECT_EQ(s.check(), "");
  EXPECT_GE(s.face_count(), 3000u);
  EXPECT_LT(s.face_count(), 3100u);
  for (NodeId n : sel) EXPECT_TRUE(s.is_cut_node(n)) << "node " << n.value;
  EXPECT_TRUE(std::equal(order0.begin() + at, order0.end(), s.hierarchy().order.begin() + at));
  // Wrong direction is refused and changes nothing.
  std::vector<NodeId> after = s.hierarchy().order;
  EXPECT_THROW(s.eliminate(s.cut_nodes(), s.position(), LodTarget::faces(10)), Error);
  EXPECT_THROW(s.preserve(s.cut_nodes(), s.position(), LodTarget::faces(1u << 30)), Error);
  EXPECT_EQ(s.hierarchy().order, after);
}

TEST(EditSession, SelectionByRegionEdgesVerticesAndMaterial) {
  EditSession s = cow_session();
  s.set_position(s.resolve(LodTarget::faces(1000)));
  const float lo[3] = {-1e9f, -1e9f, -1e9f}, hi[3] = {1e9f, 1e9f, 1e9f};
  std::vector<NodeId> all = s.select_box(lo, hi, SelectMode::kVertices);
  EXPECT_EQ(all, s.cut_nodes());
  EXPECT_EQ(s.select_box(lo, hi, SelectMode::kPatches), all);
  EXPECT_EQ(s.select_material(MaterialId(0), SelectMode::kPatches), all);
  float c[3], r;
  head_sphere(s.mesh(), c, &r);
  std::vector<NodeId> v = s.select_sphere(c, r, SelectMode::kVertices);
  std::vector<NodeId> e = s.select_sphere(c, r, SelectMode::kEdges);
  std::vector<NodeId> p = s.select_sphere(c, r, SelectMode::kPatches);
  EXPECT_TRUE(std::includes(v.begin(), v.end(), e.begin(), e.end()));
  EXPECT_FALSE(e.empty());
  EXPECT_GE(p.size(), v.size() / 2);
  // Vertices map to their cut nodes.
  std::vector<NodeId> by_vertex = s.select_vertices({VertexId(0), VertexId(1)});
  for (NodeId n : by_vertex) EXPECT_TRUE(s.is_cut_node(n));
  EXPECT_EQ(s.cut_node_of(VertexId(0)), s.select_vertices({VertexId(0)})[0]);
  // A real cut edge selects its two ends; a non-edge is refused.
  ASSERT_GE(e.size(), 2u);
  CutMapping map;
  Mesh cut = extract_cut(s.hierarchy(), s.mesh(), s.applied(), &map);
  NodeId a = map.vertex_node[cut.wedge_vertex[cut.corners[0].value].value];
  NodeId b = map.vertex_node[cut.wedge_vertex[cut.corners[1].value].value];
  EXPECT_EQ(s.select_edges({{a, b}}).size(), 2u);
  EXPECT_THROW(s.select_edges({{a, a}}), Error);
  EXPECT_THROW(s.select_nodes({NodeId(s.hierarchy().node_count() - 1)}), Error);  // the root is not in this cut
  EXPECT_THROW(s.select_material(MaterialId(99), SelectMode::kPatches), Error);
}

std::string script_text() {
  const Mesh& m = cow().mesh;
  float c[3], r;
  head_sphere(m, c, &r);
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                R"({"format": "semisimp-edit-script", "version": 1, "edits": [
  {"op": "preserve", "at": {"faces": 3000}, "select": {"sphere": [%.9g, %.9g, %.9g, %.9g], "mode": "patches"},
   "to": {"faces": 588}, "comment": "keep the head"},
  {"op": "refine", "at": {"faces": 1500}, "select": {"box": [-100, -100, -100, 100, 100, 100], "mode": "vertices"}},
  {"op": "reorder", "node": %u, "index": 10},
  {"op": "simplify", "at": {"position": 800}, "select": {"vertices": [0, 1, 2, 3]}}
]})",
                c[0], c[1], c[2], r, cow().h.leaf_count + 500);
  return buf;
}

TEST(EditScript, ReplayingTheJournalGivesTheSameOrderBitForBit) {
  EditSession a = cow_session();
  a.apply_script(script_text(), "edits.json");
  EXPECT_EQ(a.undo_depth(), 4u);
  EXPECT_EQ(a.check(), "");
  EXPECT_NE(a.hierarchy().order, cow().h.order);
  const std::string journal = a.journal_json();

  EditSession b = cow_session();
  b.apply_script(journal, "journal");
  EXPECT_EQ(b.hierarchy().order, a.hierarchy().order);
  EXPECT_EQ(b.journal_json(), journal);

  // Through a .lodh file: the stored order and journal replay to the same cuts.
  std::string dir = temp_dir();
  LodhWriteOptions options;
  options.journal_json = journal;
  write_lodh(dir + "/edited.lodh", a.mesh(), a.hierarchy(), options);
  Mesh mesh;
  Hierarchy h;
  std::string stored;
  read_lodh(dir + "/edited.lodh", mesh, h, &stored);
  EXPECT_EQ(stored, journal);
  EXPECT_EQ(h.order, a.hierarchy().order);
  Hierarchy base = h;
  base.order = automatic_order(h);
  EditSession c(mesh, base);
  c.apply_script(stored, "stored journal");
  EXPECT_EQ(c.hierarchy().order, h.order);
  for (uint32_t k : {0u, 500u, a.resolve(LodTarget::faces(588)), a.max_position()}) {
    Mesh x = extract_cut_at_position(h, mesh, k);  // as stored (positions quantized)
    Mesh y = extract_cut_at_position(c.hierarchy(), mesh, k);
    EXPECT_EQ(extract_cut_at_position(a.hierarchy(), a.mesh(), k).corners, y.corners);
    EXPECT_EQ(x.corners, y.corners) << "position " << k;
    EXPECT_EQ(x.positions, y.positions) << "position " << k;
  }
  // A session opened on the edited file continues its journal.
  EditSession d(mesh, h, stored);
  d.set_position(d.resolve(LodTarget::faces(2000)));
  d.refine_locally(d.select_vertices({VertexId(5)}));
  std::string continued = d.journal_json();
  EXPECT_GT(continued.size(), journal.size());
  EditSession e(mesh, base);
  e.apply_script(continued, "continued");
  EXPECT_EQ(e.hierarchy().order, d.hierarchy().order);
}

TEST(EditScript, BadScriptsNameTheEditAndTheProblem) {
  auto message = [](const std::string& text) {
    EditSession s = cow_session();
    try {
      s.apply_script(text, "EDITS.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("{").find("EDITS.json: not valid JSON"), std::string::npos);
  EXPECT_NE(message("[]").find("\"edits\" array"), std::string::npos);
  EXPECT_NE(message(R"({"version": 7, "edits": []})").find("newer"), std::string::npos);
  EXPECT_NE(message(R"({"edits": [{"op": "fly"}]})").find("edits[0]: unknown op \"fly\""), std::string::npos);
  EXPECT_NE(message(R"({"edits": [{"op": "refine", "at": {"position": 0}, "nodes": [999999]}]})").find("edits[0]"),
            std::string::npos);
  std::string root = std::to_string(cow().h.node_count() - 1);
  EXPECT_NE(message(R"({"edits": [{"op": "refine", "nodes": [)" + root + "]}]}").find("not in the cut at position 0"),
            std::string::npos);
  EXPECT_NE(message(R"({"edits": [{"op": "reorder", "node": -3, "index": 1}]})").find("non-negative"),
            std::string::npos);
  EXPECT_NE(message(R"({"edits": [{"op": "preserve", "at": {"faces": 100}, "select": {"sphere": [0,0,0,1]}, "to": {"faces": 5000}}]})")
                .find("not coarser"),
            std::string::npos);
  EXPECT_NE(message(R"({"edits": [{"op": "simplify", "select": {"material": "nope"}}]})").find("no material named"),
            std::string::npos);
}

}  // namespace
}  // namespace semisimp::test

namespace semisimp::test {
namespace {

// Every op, at random positions and selections, on models with open boundaries and several
// components: the invariants hold after each edit, and undoing everything restores the
// automatic order and the original geometry exactly.
TEST(EditSession, RandomEditsOnOpenMultiComponentModelsKeepInvariantsAndUndoFully) {
  for (const char* name : {"teapot.obj", "suzanne.obj"}) {
    Mesh mesh = import_mesh(data_path(name));
    Hierarchy h = build_hierarchy(mesh);
    EditSession s(mesh, h);
    std::mt19937 rng(11);
    const float diag = compute_stats(mesh).diagonal();
    uint32_t applied = 0;
    for (int t = 0; t < 120; ++t) {
      s.set_position(rng() % (s.max_position() + 1));
      float c[3];
      uint32_t v = rng() % mesh.vertex_count();
      for (int k = 0; k < 3; ++k) c[k] = mesh.positions[3 * v + k];
      std::vector<NodeId> sel = s.select_sphere(c, 0.1f * diag, SelectMode(rng() % 3));
      const size_t depth = s.undo_depth();
      try {
        switch (rng() % 6) {
          case 0: s.reorder(s.hierarchy().order[rng() % s.max_position()], rng() % s.max_position()); break;
          case 1: s.refine_locally(sel); break;
          case 2: s.simplify_locally(sel); break;
          case 3: s.preserve(sel, s.position(), LodTarget::position(rng() % (s.max_position() + 1))); break;
          case 4: s.eliminate(sel, s.position(), LodTarget::position(rng() % (s.max_position() + 1))); break;
          case 5: {
            if (sel.empty()) break;
            MoveOptions o;
            o.radius = rng() % 4;
            o.descendants = MoveOptions::Descendants(rng() % 3);
            const float d[3] = {0.01f * diag, -0.02f * diag, 0.005f * diag};
            s.move(sel[rng() % sel.size()], d, o);
            break;
          }
        }
      } catch (const Error& e) {
        // Only a target on the wrong side of the position may be refused.
        const std::string what = e.what();
        EXPECT_TRUE(what.find("is not coarser") != std::string::npos || what.find("is not finer") != std::string::npos)
            << what;
        EXPECT_EQ(s.undo_depth(), depth) << "a refused edit changed nothing";
      }
      applied += s.undo_depth() > depth;
      ASSERT_EQ(s.check(), "") << name << " after edit " << t;
      ASSERT_EQ(check_hierarchy(s.hierarchy()), "") << name << " after edit " << t;
    }
    EXPECT_GT(applied, 60u) << name;
    while (s.undo()) {
    }
    EXPECT_EQ(s.hierarchy().order, h.order) << name;
    EXPECT_EQ(s.hierarchy().position, h.position) << name;
    EXPECT_EQ(s.mesh().positions, mesh.positions) << name;
  }
}

}  // namespace
}  // namespace semisimp::test
