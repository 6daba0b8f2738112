// Runtime: selection's caches of the cut change no result. (1) The front cache (per front
// slot the node's and its parent's spheres, errors and cones, which the full pass's screen
// reads) must equal a rebuild from the hierarchy after every select() and after operations
// made outside select() (single splits and collapses, apply(), set_lod_position; the slider
// layout reports it stale until the next select()): a twin instance selecting without the
// screen must end every frame with the same front, buffers and statistics. (2) Remembered
// fold-over refusals (splits and collapses) must give the cut of an instance that checks
// every refusal again: a position override that moves nothing turns the memory off. (3) At
// a fixed point every visible front node left above τ is one of the refused splits
// SelectStats::unresolved_splits counts.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <span>
#include <vector>

#include "runtime_test_support.h"

namespace semisimp::test {
namespace {

TEST(RuntimeSelectCache, FrontCacheEqualsARebuildAfterSelectAndOutsideOperations) {
  for (const bool tables : {false, true}) {
    SCOPED_TRACE(tables ? "with LOD-position tables" : "general operations only");
    const Built& b = built("stanford-bunny.obj", false, tables);
    auto fast = make_instance(b), exact = make_instance(b);
    rt::SelectOptions on, off;
    off.screen_full_pass = false;
    std::mt19937 rng(7);
    const int frames = 48;
    uint64_t outside_ops = 0, screened = 0;
    for (int i = 0; i < frames; ++i) {
      SCOPED_TRACE(i);
      // Every third frame, the same operations on both instances outside select().
      if (i % 3 == 2) {
        const std::vector<uint32_t> front(fast->front().begin(), fast->front().end());
        const int kind = (i / 3) % 3;
        switch (kind) {
          case 0:  // single splits and collapses of random cut nodes
            for (int k = 0; k < 40; ++k) {
              const uint32_t n = front[rng() % front.size()];
              const uint32_t p = b.h.parent[n].value;
              const bool split = k % 2 == 0 && n >= b.rh->leaf_count();
              const bool done_fast = split ? fast->split(rt::NodeId(n)) : p != ~0u && fast->collapse(rt::NodeId(p));
              const bool done_exact = split ? exact->split(rt::NodeId(n)) : p != ~0u && exact->collapse(rt::NodeId(p));
              ASSERT_EQ(done_fast, done_exact);
              outside_ops += done_fast;
            }
            break;
          case 1: {  // one batch
            std::vector<uint32_t> splits;
            for (uint32_t n : front)
              if (n >= b.rh->leaf_count() && rng() % 8 == 0) splits.push_back(n);
            const uint32_t made = fast->apply(splits, {});
            ASSERT_EQ(made, exact->apply(splits, {}));
            outside_ops += made;
            break;
          }
          default: {  // a slider position (and back to the general layout at the next select)
            const uint32_t k = uint32_t(rng() % b.rh->interior_count());
            const rt::SelectStats a = fast->set_lod_position(k);
            (void)exact->set_lod_position(k);
            outside_ops += a.splits + a.collapses;
            break;
          }
        }
        ASSERT_TRUE(same_cut(*fast, *exact));
        EXPECT_EQ(fast->check_selection_cache(), tables && kind == 2 ? -1 : 0)
            << "kept in step by every operation; stale only in the slider layout";
      }
      const rt::Camera c = approach_camera(b, i, frames);
      const rt::SelectStats a = fast->select(c, on), e = exact->select(c, off);
      EXPECT_EQ(fast->check_selection_cache(), 0) << "the cache must equal a rebuild after select()";
      EXPECT_EQ(exact->check_selection_cache(), 0);
      EXPECT_EQ(e.screened, 0u);
      screened += a.screened;
      ASSERT_EQ(twin_difference(a, e, *fast, *exact), "") << "frame " << i;
    }
    EXPECT_GT(outside_ops, 100u) << "the outside operations must change the cut";
    EXPECT_GT(screened, 0u);
    EXPECT_EQ(check_instance(b, *fast), 0);
  }
}

TEST(RuntimeSelectCache, RememberedRefusalsGiveTheCutOfCheckingEveryRefusal) {
  for (const char* model : {"stanford-bunny.obj", "fandisk.obj"}) {
    SCOPED_TRACE(model);
    const Built& b = built(model);
    auto memory = make_instance(b), checking = make_instance(b);
    // An override of a leaf to its own position moves nothing but turns the memory off.
    const uint32_t leaf = 0;
    const float own[3] = {b.h.position[0], b.h.position[1], b.h.position[2]};
    ASSERT_TRUE(checking->set_position_overrides(std::span<const uint32_t>(&leaf, 1), own));
    const int frames = 60;
    for (int i = 0; i < frames; ++i) {
      SCOPED_TRACE(i);
      const rt::Camera c = approach_camera(b, i, frames);
      const rt::SelectStats m = memory->select(c, {}), k = checking->select(c, {});
      ASSERT_EQ(twin_difference(m, k, *memory, *checking), "");
    }
    const rt::Counters cm = memory->counters(), ck = checking->counters();
    EXPECT_EQ(ck.remembered_refusals, 0u);
    EXPECT_GT(cm.remembered_refusals, 0u) << "the path must repeat refusals";
    EXPECT_LT(cm.foldover_checks, ck.foldover_checks);
    EXPECT_EQ(cm.refused_foldovers, ck.refused_foldovers);
  }
}

// Faces of the instance's cut (its live buffers) whose normal is not within 90° of the
// normal of their original face (the mesh's own corners): a face turned against the surface
// it stands for. Degenerate original faces are skipped.
uint32_t turned_faces(const Built& b, const rt::Instance& inst, std::span<const float> drawn = {}) {
  const auto idx = inst.indices();
  const auto vtx = drawn.empty() ? inst.vertices() : drawn;
  const auto ids = inst.face_ids();
  const uint32_t stride = drawn.empty() ? b.rh->vertex_stride() : 3;
  auto normal = [](const float* p0, const float* p1, const float* p2, double n[3]) {
    const double e1[3] = {double(p1[0]) - p0[0], double(p1[1]) - p0[1], double(p1[2]) - p0[2]};
    const double e2[3] = {double(p2[0]) - p0[0], double(p2[1]) - p0[1], double(p2[2]) - p0[2]};
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
  };
  uint32_t turned = 0;
  for (uint32_t slot = 0; slot < inst.face_count(); ++slot) {
    const uint32_t f = ids[slot];
    const float* o[3];
    const float* c[3];
    for (int k = 0; k < 3; ++k) {
      o[k] = &b.mesh.positions[3 * size_t(b.mesh.wedge_vertex[b.mesh.corners[3 * size_t(f) + k].value].value)];
      c[k] = &vtx[size_t(idx[3 * size_t(slot) + k]) * stride];
    }
    double no[3], nc[3];
    normal(o[0], o[1], o[2], no);
    normal(c[0], c[1], c[2], nc);
    if (no[0] * no[0] + no[1] * no[1] + no[2] * no[2] > 0 && no[0] * nc[0] + no[1] * nc[1] + no[2] * nc[2] <= 0)
      ++turned;
  }
  return turned;
}

// select() keeps τ everywhere it can see and no face turned against its original face, on
// meshes with scan noise, sharp edges and open boundaries, incrementally along a path (after
// every call: the pass visits every front node, including those a collapse moves into a
// visited slot) and at fixed points. (Before session 9 a split refused for a fold-over left its
// node's whole patch coarse: on the bunny ~200-300 visible front nodes stayed above 1 px,
// up to thousands of pixels, and more faces were turned than without any prevention.)
TEST(RuntimeSelectCache, NoVisibleNodeAboveTauAndNoFaceTurnedAgainstItsOriginal) {
  uint64_t forced = 0;
  for (const char* model : {"stanford-bunny.obj", "fandisk.obj", "teapot.obj", "cow.obj"}) {
    SCOPED_TRACE(model);
    const Built& b = built(model);
    auto inst = make_instance(b);
    rt::SelectOptions o;
    const int frames = 48;
    for (int i = 0; i < frames; ++i) {
      SCOPED_TRACE(i);
      const rt::Camera c = approach_camera(b, i, frames);
      auto over_tau = [&]() {
        uint32_t over = 0;
        for (uint32_t n : inst->front()) {
          const rt::NodeView v = inst->view_of(c, rt::NodeId(n), o);
          if (n >= b.rh->leaf_count() && !v.outside_frustum && !v.back_facing && v.error_pixels > o.tau_pixels) ++over;
        }
        return over;
      };
      const rt::SelectStats st = inst->select(c, o);
      forced += st.forced_splits;
      EXPECT_EQ(st.unresolved_splits, 0u);
      ASSERT_EQ(turned_faces(b, *inst), 0u);
      EXPECT_EQ(over_tau(), 0u) << "after one call";  // one pass visits every node it must
      if (i % 12 != 11) continue;
      rt::SelectStats fx;
      int calls = 0;
      do fx = inst->select(c, o);
      while (fx.splits + fx.collapses > 0 && ++calls < 64);
      ASSERT_LT(calls, 64) << "no fixed point";
      EXPECT_EQ(over_tau(), 0u);
      ASSERT_EQ(turned_faces(b, *inst), 0u);
    }
  }
  EXPECT_GT(forced, 0u) << "the paths must need fold repairs to test them";
}

// Geomorphs keep the invariant too: drawn at mix(coarse, position, t), no face of the cut is
// turned against its original face (drawing every vertex at its coarse position instead
// turns ~16k faces on this path).
TEST(RuntimeSelectCache, GeomorphedCutsHaveNoFaceTurnedAgainstItsOriginal) {
  for (const char* model : {"stanford-bunny.obj", "cow.obj"}) {
    SCOPED_TRACE(model);
    const Built& b = built(model);
    auto inst = make_instance(b);
    rt::SelectOptions o;
    const int frames = 48;
    const uint32_t stride = b.rh->vertex_stride();
    std::vector<float> drawn;
    uint64_t morphing = 0;
    for (int i = 0; i < frames; ++i) {
      SCOPED_TRACE(i);
      const rt::Camera c = approach_camera(b, i, frames);
      (void)inst->select(c, o);
      const auto g = inst->geomorph(c, o);
      const auto v = inst->vertices();
      drawn.resize(3 * size_t(inst->vertex_count()));
      for (uint32_t k = 0; k < inst->vertex_count(); ++k) {
        const float t = g[4 * size_t(k) + 3];
        morphing += t < 1;
        for (int a = 0; a < 3; ++a)
          drawn[3 * size_t(k) + a] = g[4 * size_t(k) + a] + t * (v[size_t(k) * stride + a] - g[4 * size_t(k) + a]);
      }
      ASSERT_EQ(turned_faces(b, *inst, drawn), 0u);
    }
    EXPECT_GT(morphing, 0u) << "the path must morph vertices";
  }
}

// select_budget() with fold-over prevention: within the budget, no face turned, and its
// worst visible node no worse than without prevention (a refused split used to leave a
// 213 px node in the bunny's cut at every budget, against 40 px at 2,000 faces).
TEST(RuntimeSelectCache, BudgetCutsKeepTheirWorstNodeAndNoFaceTurned) {
  for (const char* model : {"stanford-bunny.obj", "cow.obj"}) {
    SCOPED_TRACE(model);
    const Built& b = built(model);
    auto with = make_instance(b), without = make_instance(b);
    rt::SelectOptions on, off;
    off.prevent_foldovers = false;
    for (uint32_t budget : {500u, 2000u, 10000u}) {
      SCOPED_TRACE(budget);
      const rt::Camera c = approach_camera(b, 20, 48);
      const rt::SelectStats sw = with->select_budget(c, budget, on);
      (void)without->select_budget(c, budget, off);
      EXPECT_LE(sw.faces, budget);
      EXPECT_EQ(turned_faces(b, *with), 0u);
      auto worst = [&](const rt::Instance& inst) {
        float w = 0;
        for (uint32_t n : inst.front()) {
          const rt::NodeView v = inst.view_of(c, rt::NodeId(n), on);
          if (n >= b.rh->leaf_count() && !v.outside_frustum && !v.back_facing) w = std::max(w, v.error_pixels);
        }
        return w;
      };
      EXPECT_LE(worst(*with), 1.1f * worst(*without) + 1e-3f);
    }
  }
}

}  // namespace
}  // namespace semisimp::test
