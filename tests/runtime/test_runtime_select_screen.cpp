// Runtime: the full pass's four-node SIMD screen (SelectOptions::screen_full_pass) must not
// change what select() does. Two instances follow the same camera path with the full pass,
// one screening and one running the exact tests on every node; after every frame their
// statistics, fronts (in slot order) and buffers must be identical, and the screen must
// actually have passed over most of the front once the cut has settled.
#include <gtest/gtest.h>

#include <cmath>

#include "runtime_test_support.h"

namespace semisimp::test {
namespace {

std::unique_ptr<rt::Instance> make(const Built& b) { return make_instance(b); }

// Frame i of n: an approach from 3.5 to 1.2 radii, then half an orbit with bobbing
// elevation; `near_scale` moves the near plane (large values cut the model).

struct Totals {
  uint64_t screened = 0, visits = 0, ops = 0, refused = 0;
};

template <class Tweak>
Totals run_pair(const Built& b, int frames, const rt::SelectOptions& o, Tweak&& tweak) {
  auto fast = make(b), exact = make(b);
  Totals t;
  for (int i = 0; i < frames; ++i) {
    rt::Camera c = approach_camera(b, i, frames);
    rt::SelectOptions opt = o;
    tweak(i, c, opt, *fast, *exact);
    rt::SelectOptions on = opt, off = opt;
    on.skip_settled = off.skip_settled = false;
    on.auto_skip = off.auto_skip = false;
    on.screen_full_pass = true;
    off.screen_full_pass = false;
    const rt::SelectStats a = fast->select(c, on), f = exact->select(c, off);
    EXPECT_EQ(f.screened, 0u);
    const std::string diff = twin_difference(a, f, *fast, *exact);
    EXPECT_EQ(diff, "") << "frame " << i;
    if (!diff.empty()) break;
    t.screened += a.screened;
    t.visits += f.front_nodes;
    t.ops += f.splits + f.collapses;
    t.refused += f.refused_foldovers;
  }
  const rt::Counters ca = fast->counters(), cf = exact->counters();
  EXPECT_EQ(ca.splits, cf.splits);
  EXPECT_EQ(ca.collapses, cf.collapses);
  EXPECT_EQ(ca.foldover_checks, cf.foldover_checks);
  EXPECT_EQ(ca.remembered_refusals, cf.remembered_refusals);
  return t;
}

TEST(RuntimeSelectScreen, SameCutAsTheExactFullPassAlongAPath) {
  for (const char* model : {"stanford-bunny.obj", "spot.obj", "fandisk.obj"}) {
    SCOPED_TRACE(model);
    const Built& b = built(model);
    const Totals t = run_pair(b, 60, rt::SelectOptions{}, [](int, rt::Camera&, rt::SelectOptions&, rt::Instance&,
                                                             rt::Instance&) {});
    EXPECT_GT(t.ops, 100u) << "the path must change the cut";
    EXPECT_GT(t.refused, 0u) << "and meet fold-over refusals";
    // Most visits need no exact test: the screen passes over more than half of them.
    EXPECT_GT(t.screened, t.visits / 2) << t.screened << " of " << t.visits;
  }
}

TEST(RuntimeSelectScreen, SameCutUnderEveryOptionAndATransform) {
  const Built& b = built("cow.obj");
  // Per phase of 12 frames: the defaults, no hysteresis, no culling, frustum culling only
  // with a near plane inside the model, a smaller and a larger τ, and a scaled, rotated,
  // translated model transform.
  auto tweak = [&](int i, rt::Camera& c, rt::SelectOptions& o, rt::Instance& x, rt::Instance& y) {
    switch (i / 12) {
      case 1: o.hysteresis = 0; break;
      case 2: o.frustum_cull = o.backface_cull = false; break;
      case 3:
        o.backface_cull = false;
        c = approach_camera(b, i, 84, 1.5f);
        break;
      case 4: o.tau_pixels = 0.3f; break;
      case 5: o.tau_pixels = 6.0f; break;
      case 6: {
        const float s = 0.5f, cs = std::cos(0.7f), sn = std::sin(0.7f);
        const float m[16] = {s * cs, 0, -s * sn, 0, 0, s, 0, 0, s * sn, 0, s * cs, 0, 0.1f, -0.2f, 0.3f, 1};
        x.set_transform(m);
        y.set_transform(m);
        break;
      }
      default: break;
    }
  };
  const Totals t = run_pair(b, 84, rt::SelectOptions{}, tweak);
  EXPECT_GT(t.ops, 100u);
  EXPECT_GT(t.screened, 0u);
}

}  // namespace
}  // namespace semisimp::test

namespace semisimp::test {
namespace {

// Amortized selection (SelectOptions::visit_fraction): one call does part of the work, and
// repeated calls at a standing camera reach a cut that a full pass leaves unchanged.
TEST(RuntimeSelectAmortized, PartOfTheFrontPerCallThenTheFullPassFixedPoint) {
  const Built& b = built("stanford-bunny.obj");
  const rt::Camera c = approach_camera(b, 10, 60);
  rt::SelectOptions part;
  part.visit_fraction = 0.25f;
  auto full = make(b), amortized = make(b);
  rt::SelectOptions whole;
  whole.skip_settled = false;
  whole.auto_skip = false;
  (void)full->select(c, whole);
  const rt::SelectStats first = amortized->select(c, part);
  EXPECT_GT(first.splits, 0u);
  EXPECT_LT(first.splits, full->counters().splits) << "a quarter of the front per call does less in one call";
  // Rounds of four calls until one changes nothing.
  int rounds = 0;
  for (; rounds < 200; ++rounds) {
    uint64_t ops = 0;
    for (int k = 0; k < 4; ++k) {
      const rt::SelectStats st = amortized->select(c, part);
      ops += st.splits + st.collapses;
    }
    if (ops == 0) break;
  }
  ASSERT_LT(rounds, 200) << "amortized selection did not settle";
  EXPECT_EQ(check_instance(b, *amortized), 0);
  const rt::SelectStats after = amortized->select(c, whole);
  EXPECT_EQ(after.splits + after.collapses, 0u) << "a full pass still had work";
  // And the settled cut honours τ like the full pass's: the same face count within 2%.
  for (int k = 0; k < 8; ++k) (void)full->select(c, whole);
  EXPECT_NEAR(double(amortized->face_count()), double(full->face_count()), 0.02 * full->face_count());
}

}  // namespace
}  // namespace semisimp::test
