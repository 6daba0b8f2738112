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

TEST(RuntimeSelectCache, AtAFixedPointEveryVisibleNodeAboveTauIsAnUnresolvedRefusal) {
  const Built& b = built("stanford-bunny.obj");
  auto inst = make_instance(b);
  rt::SelectOptions o;
  uint64_t over_total = 0;
  for (int i : {10, 25, 40}) {
    SCOPED_TRACE(i);
    const rt::Camera c = approach_camera(b, i, 48);
    rt::SelectStats st;
    int calls = 0;
    do st = inst->select(c, o);
    while (st.splits + st.collapses > 0 && ++calls < 64);
    ASSERT_LT(calls, 64) << "no fixed point";
    uint32_t over = 0;
    for (uint32_t n : inst->front()) {
      const rt::NodeView v = inst->view_of(c, rt::NodeId(n), o);
      if (n >= b.rh->leaf_count() && !v.outside_frustum && !v.back_facing && v.error_pixels > o.tau_pixels) ++over;
    }
    EXPECT_EQ(over, st.unresolved_splits);
    over_total += over;
  }
  EXPECT_GT(over_total, 0u) << "the bunny's refusals leave nodes above tau";
}

}  // namespace
}  // namespace semisimp::test
