// Runtime: skipping settled front nodes (SelectOptions::skip_settled) must not change what
// select() does. Two instances follow the same scripted camera path, one skipping and one
// making the full pass; after every frame their statistics, fronts (in slot order) and
// buffers must be identical, and the skipping one must actually have skipped.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "runtime_test_support.h"

namespace semisimp::test {
namespace {

std::unique_ptr<rt::Instance> make(const Built& b) { return make_instance(b); }

/// Frame i of n: an approach from 4 to 1.2 radii, then an orbit with bobbing elevation
/// and distance (as the benchmark's fly-through, shorter).
rt::Camera path_camera(const Built& b, int i, int n) {
  const float t = float(i) / float(n);
  float dist, az = 0, el = 0.2f;
  if (t < 1.0f / 3) {
    dist = 4.0f - 2.8f * 3 * t;
  } else {
    const float u = (t - 1.0f / 3) * 1.5f;
    az = 6.2831853f * u;
    dist = 1.2f + 1.0f - std::cos(2 * az);
    el = 0.2f + 0.3f * std::sin(az);
  }
  float eye[3] = {std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el)};
  for (int k = 0; k < 3; ++k) eye[k] = b.center[k] + dist * b.radius * eye[k];
  return camera(eye, b.center, 0.01f * b.radius, 100 * b.radius);  // one projection for the path
}

struct Totals {
  uint64_t skipped = 0, visits = 0, ops = 0, refused = 0;
  std::vector<uint32_t> skipped_per_frame;
};

/// Runs `frames` frames on both instances and compares them after each; `tweak` may change
/// the camera, the options (both instances get them, skipping on for one and off for the
/// other) or the instances per frame.
template <class Tweak>
Totals run_pair(const Built& b, rt::Instance& skip, rt::Instance& full, int frames, const rt::SelectOptions& o,
                Tweak&& tweak) {
  Totals t;
  rt::SelectOptions opt = o;
  for (int i = 0; i < frames; ++i) {
    rt::Camera c = path_camera(b, i, frames);
    tweak(i, c, opt);
    rt::SelectOptions on = opt, off = opt;
    on.skip_settled = true;
    off.skip_settled = false;
  off.auto_skip = false;
    off.auto_skip = false;
    const rt::SelectStats a = skip.select(c, on), f = full.select(c, off);
    EXPECT_EQ(f.skipped, 0u);
    const std::string diff = twin_difference(a, f, skip, full);
    EXPECT_EQ(diff, "") << "frame " << i;
    if (!diff.empty()) break;
    t.skipped += a.skipped;
    t.skipped_per_frame.push_back(a.skipped);
    t.visits += f.front_nodes;
    t.ops += f.splits + f.collapses;
    t.refused += f.refused_foldovers;
  }
  return t;
}

TEST(RuntimeSkip, SameCutAsTheFullPassAlongAPath) {
  for (const char* model : {"stanford-bunny.obj", "spot.obj", "cow.obj"}) {
    SCOPED_TRACE(model);
    const Built& b = built(model);
    auto skip = make(b), full = make(b);
    const Totals t = run_pair(b, *skip, *full, 90, rt::SelectOptions{}, [](int, rt::Camera&, rt::SelectOptions&) {});
    EXPECT_GT(t.ops, 100u);      // the path changes the cut
    EXPECT_GT(t.refused, 0u);    // with fold-over refusals in play
    EXPECT_GT(t.skipped, t.visits / 4);  // and skipping does happen
    EXPECT_EQ(check_instance(b, *skip), 0);
  }
}

// A standing camera settles everything that is not waiting for an operation: a second
// select() with the same camera skips all but those nodes and changes nothing.
TEST(RuntimeSkip, StandingCameraSkipsSettledNodes) {
  const Built& b = built("spot.obj");
  auto inst = make(b);
  rt::SelectOptions o;
  o.prevent_foldovers = false;
  o.skip_settled = true;  // off by default since the full pass is screened
  const rt::Camera c = camera_at(b, 2.0f);
  for (int k = 0; k < 3; ++k) inst->select(c, o);
  const rt::SelectStats st = inst->select(c, o);
  EXPECT_EQ(st.splits + st.collapses, 0u);
  EXPECT_GT(st.skipped, st.front_nodes / 2);
}

// Changes the bound does not cover restart it: a new projection (field of view), a new
// viewport, a new transform, other options, and a view that is not a similarity (skipping
// is then off). Each must give the full pass's cut.
TEST(RuntimeSkip, RestartsOnProjectionTransformAndOptionChanges) {
  const Built& b = built("stanford-bunny.obj");
  auto skip = make(b), full = make(b);
  rt::SelectOptions o;
  const int frames = 60;
  const float moved[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0.05f * b.radius, 0, 0, 1};
  const float squash[16] = {1, 0, 0, 0, 0, 0.5f, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  const float identity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  auto tweak = [&](int i, rt::Camera& c, rt::SelectOptions& opt) {
    if (i >= 10 && i < 20) {  // narrower field of view: a zoom
      c.projection[0] *= 1.6f;
      c.projection[5] *= 1.6f;
    }
    if (i >= 20 && i < 25) c.viewport_width = 1280, c.viewport_height = 720;
    if (i == 30 || i == 40 || i == 50) {
      const float* m = i == 30 ? moved : i == 40 ? squash : identity;
      skip->set_transform(m);
      full->set_transform(m);
    }
    if (i == 35) opt.hysteresis = 0.4f;
  };
  const Totals t = run_pair(b, *skip, *full, frames, o, tweak);
  ASSERT_EQ(t.skipped_per_frame.size(), size_t(frames)) << "the instances differed";
  // Frames 40-49 have a non-uniform scale: the view is not a similarity, nothing is skipped.
  for (int i = 40; i < 50; ++i) EXPECT_EQ(t.skipped_per_frame[i], 0u) << "frame " << i;
  EXPECT_GT(t.skipped, 0u);
  EXPECT_GT(t.ops, 50u);
  rt::SelectOptions on = o, off = o;
  on.hysteresis = off.hysteresis = 0.4f;
  on.skip_settled = true;
  off.skip_settled = false;
  off.auto_skip = false;
  // Operations made outside select() (split, collapse, the slider) are seen too.
  const rt::Camera c = path_camera(b, 7, 60);
  for (rt::Instance* x : {skip.get(), full.get()}) {
    x->set_transform(identity);
    x->select(c, on);
    x->set_lod_position(b.rh->interior_count() / 2);
  }
  const rt::SelectStats a = skip->select(c, on), f = full->select(c, off);
  EXPECT_EQ(a.splits, f.splits);
  EXPECT_EQ(a.collapses, f.collapses);
  EXPECT_TRUE(std::equal(skip->front().begin(), skip->front().end(), full->front().begin(), full->front().end()));
  EXPECT_EQ(check_instance(b, *skip), 0);
}

}  // namespace
}  // namespace semisimp::test
