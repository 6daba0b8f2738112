// Runtime: skip_settled with the screen (select()'s default screen_full_pass). The slots due
// for a test are screened four at a time and the lanes the screen clears get their settled
// margins from single-precision SIMD code, not from the scalar margins of the unscreened
// skipping pass. Both must give exactly the full pass's cut: three instances follow one
// camera path (screened skipping, unscreened skipping, full pass) and are compared after
// every frame, across the changes the motion bound must survive or restart on.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "runtime_test_support.h"

namespace semisimp::test {
namespace {

// Frame i: approach_camera's path, with a jump to the far side of the model for frames
// 30..39 (one large step of the bound, then steady motion again), a zoom (a new projection)
// for 50..54 and a non-uniform scale of the view (not a similarity: skipping off) for 60..64.
rt::Camera jumping_camera(const Built& b, int i, int n) {
  rt::Camera c = approach_camera(b, i >= 30 && i < 40 ? i + n / 2 : i, n);
  if (i >= 50 && i < 55) {
    c.projection[0] *= 1.5f;
    c.projection[5] *= 1.5f;
  }
  if (i >= 60 && i < 65)
    for (int k = 0; k < 4; ++k) c.view[4 * k + 1] *= 0.7f;  // rows: y of eye space squashed
  return c;
}

struct PathRun {
  uint64_t ops = 0, skipped_screened = 0, skipped_scalar = 0, skipped_auto = 0, refused = 0;
  int auto_skipping_calls = 0, auto_full_calls = 0;
  int frames_equal = 0;
};

PathRun run_triple(const Built& b, int frames, rt::SelectOptions o) {
  auto screened = make_instance(b), scalar = make_instance(b), full = make_instance(b), automatic = make_instance(b);
  rt::SelectOptions on = o, plain = o, off = o, au = o;
  on.skip_settled = true;
  on.screen_full_pass = true;
  plain.skip_settled = true;
  plain.screen_full_pass = false;
  off.skip_settled = false;
  off.auto_skip = false;  // the reference: a full pass every call
  au.skip_settled = false;
  au.auto_skip = true;
  PathRun r;
  for (int i = 0; i < frames; ++i) {
    const rt::Camera c = jumping_camera(b, i, frames);
    const rt::SelectStats a = screened->select(c, on), p = scalar->select(c, plain), f = full->select(c, off),
                          u = automatic->select(c, au);
    const std::string d1 = twin_difference(a, f, *screened, *full), d2 = twin_difference(p, f, *scalar, *full),
                      d3 = twin_difference(u, f, *automatic, *full);
    EXPECT_EQ(d1, "") << "screened skipping, frame " << i;
    EXPECT_EQ(d2, "") << "scalar skipping, frame " << i;
    EXPECT_EQ(d3, "") << "automatic skipping, frame " << i;
    if (!d1.empty() || !d2.empty() || !d3.empty()) break;
    EXPECT_EQ(f.skipped, 0u) << "frame " << i;
    r.skipped_auto += u.skipped;
    (u.skipped > 0 ? r.auto_skipping_calls : r.auto_full_calls)++;
    if (i >= 60 && i < 65) {  // not a similarity: no skipping
      EXPECT_EQ(a.skipped, 0u) << "frame " << i;
      EXPECT_EQ(p.skipped, 0u) << "frame " << i;
    }
    r.ops += f.splits + f.collapses;
    r.refused += f.refused_foldovers;
    r.skipped_screened += a.skipped;
    r.skipped_scalar += p.skipped;
    ++r.frames_equal;
  }
  EXPECT_EQ(check_instance(b, *screened), 0);
  return r;
}

TEST(RuntimeSelectSkip, ScreenedSkippingIsTheFullPassAcrossJumpsZoomsAndNonSimilarViews) {
  for (const char* model : {"stanford-bunny.obj", "cow.obj"}) {
    SCOPED_TRACE(model);
    const PathRun r = run_triple(built(model), 80, rt::SelectOptions{});
    EXPECT_EQ(r.frames_equal, 80);
    EXPECT_GT(r.ops, 100u);     // the path changes the cut
    EXPECT_GT(r.refused, 0u);   // with fold-over refusals in play
    // Both skipping passes do skip, and the screened one about as much as the scalar one
    // (its single-precision margins are a little smaller).
    EXPECT_GT(r.skipped_screened, 0u);
    EXPECT_GT(r.skipped_screened, r.skipped_scalar / 2);
    // auto_skip (the default) both skipped in some calls and made full passes in others.
    EXPECT_GT(r.auto_skipping_calls, 0);
    EXPECT_GT(r.auto_full_calls, 0);
    EXPECT_GT(r.skipped_auto, 0u);
  }
}

// Without culling (the margins are then the error margins alone) and with a wider
// hysteresis band: the same.
TEST(RuntimeSelectSkip, ScreenedSkippingWithoutCullingAndWideHysteresis) {
  rt::SelectOptions o;
  o.frustum_cull = false;
  o.backface_cull = false;
  o.hysteresis = 0.5f;
  const PathRun r = run_triple(built("spot.obj"), 80, o);
  EXPECT_EQ(r.frames_equal, 80);
  EXPECT_GT(r.ops, 50u);
  EXPECT_GT(r.skipped_screened, 0u);
}

// A standing camera: once settled, a screened skipping call skips nearly the whole front
// and changes nothing.
TEST(RuntimeSelectSkip, StandingCameraSkipsWithTheScreen) {
  const Built& b = built("cow.obj");
  auto inst = make_instance(b);
  rt::SelectOptions o;
  o.prevent_foldovers = false;
  o.skip_settled = true;
  const rt::Camera c = camera_at(b, 2.0f);
  for (int k = 0; k < 3; ++k) (void)inst->select(c, o);
  const rt::SelectStats st = inst->select(c, o);
  EXPECT_EQ(st.splits + st.collapses, 0u);
  EXPECT_GT(st.skipped, st.front_nodes * 9 / 10);
}

// auto_skip (skip_settled false): a standing camera is probed within 17 calls (two skipping
// calls, the first of which sets the records) and skips every call after; with auto_skip
// false nothing is skipped.
TEST(RuntimeSelectSkip, AutoSkipSkipsAStandingCameraAndFalseNever) {
  const Built& b = built("cow.obj");
  auto inst = make_instance(b), never = make_instance(b);
  rt::SelectOptions o, off;
  off.auto_skip = false;
  ASSERT_FALSE(o.skip_settled);
  ASSERT_TRUE(o.auto_skip);
  const rt::Camera c = camera_at(b, 2.0f);
  int first_skip = -1;
  for (int k = 0; k < 40; ++k) {
    const rt::SelectStats st = inst->select(c, o), nv = never->select(c, off);
    EXPECT_EQ(nv.skipped, 0u) << k;
    if (st.skipped > 0 && first_skip < 0) first_skip = k;
    if (first_skip >= 0 && k > first_skip) {
      EXPECT_GT(st.skipped, st.front_nodes * 9 / 10) << k;
    }
  }
  EXPECT_GE(first_skip, 1);   // the first calls make full passes
  EXPECT_LE(first_skip, 17);  // the probe comes within 17 calls
}

}  // namespace
}  // namespace semisimp::test
