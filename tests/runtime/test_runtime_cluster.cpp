// Runtime: the cluster-granular cut (ClusterCut). Along camera paths on the bundled models
// (seams and UVs on spot, sharp edges on fandisk, open boundaries on teapot and suzanne),
// after every select(): the cut is downward closed and its drawn faces equal a from-scratch
// extraction of the same cut (authoring's extract_cut: each face's wedges and vertex data);
// a GPU-side copy kept only through refresh()'s ranges equals the buffers; no drawn face
// faces against its original face; every front node of a cluster that is not culled
// projects to at most τ; draws() add up to face_count().
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "runtime_test_support.h"

namespace semisimp::test {
namespace {

std::unique_ptr<rt::ClusterCut> make_cluster_cut(const Built& b) {
  std::unique_ptr<rt::ClusterCut> cut;
  const rt::Status s = rt::ClusterCut::create(b.rh, &cut);
  EXPECT_TRUE(s.ok()) << s.message();
  return cut;
}

// The drawn faces of a cluster cut, canonical (as faces_of(Instance)).
std::vector<CutFace> faces_of(const rt::ClusterCut& cut) {
  const uint32_t stride = cut.hierarchy().vertex_stride();
  std::vector<CutFace> out(cut.hierarchy().face_count());
  const auto ids = cut.face_ids();
  const auto idx = cut.indices();
  const auto v = cut.vertices();
  for (const rt::DrawRange& r : cut.draws())
    for (uint32_t e = r.first; e < r.first + r.count; e += 3) {
      CutFace& f = out[ids[e / 3]];
      EXPECT_FALSE(f.alive) << "face " << ids[e / 3] << " drawn twice";
      f.alive = true;
      for (int k = 0; k < 3; ++k) {
        const uint32_t slot = idx[e + k];
        f.wedge[k] = cut.vertex_wedges()[slot];
        f.vertex[k].assign(v.begin() + size_t(slot) * stride, v.begin() + size_t(slot + 1) * stride);
      }
    }
  return out;
}

struct Audit {
  int failures = 0;
  uint32_t above_tau = 0;
  float worst = 0;
};

// Everything the head comment lists, for the cut after a select() with `cam` and `o`.
void audit(const Built& b, const rt::ClusterCut& cut, const rt::Instance& probe, const rt::Camera& cam,
           const rt::SelectOptions& o, Audit* a) {
  const auto ap = cut.applied();
  const AppliedSet applied(ap.begin(), ap.end());
  const std::string e = check_cut(b.h, applied);
  if (!e.empty()) {
    ADD_FAILURE() << e;
    ++a->failures;
    return;
  }
  const std::vector<CutFace> got = faces_of(cut), want = faces_of(b, applied);
  for (size_t f = 0; f < got.size(); ++f)
    if (!(got[f] == want[f]) && ++a->failures <= 3)
      ADD_FAILURE() << "face " << f << ": cluster cut " << (got[f].alive ? "drawn" : "not drawn") << " wedges "
                    << got[f].wedge[0] << "," << got[f].wedge[1] << "," << got[f].wedge[2] << " vs scratch "
                    << (want[f].alive ? "alive" : "dead") << " " << want[f].wedge[0] << "," << want[f].wedge[1] << ","
                    << want[f].wedge[2];
  uint32_t drawn = 0;
  for (const rt::DrawRange& r : cut.draws()) drawn += r.count / 3;
  EXPECT_EQ(drawn, cut.face_count());
  uint32_t front = 0;
  const auto clusters = cut.node_clusters();
  const auto culled = cut.culled();
  for (uint32_t n = 0; n < b.h.node_count(); ++n) {
    const uint32_t p = b.h.parent[n].value;
    if (!(n < b.h.leaf_count || applied[n]) || (p != rt::kNone && applied[p])) continue;
    ++front;
    if (n < b.h.leaf_count || culled[clusters[n]]) continue;
    const float err = probe.view_of(cam, rt::NodeId(n), o).error_pixels;
    a->worst = std::max(a->worst, err);
    a->above_tau += err > o.tau_pixels * (1 + 1e-5f);
  }
  EXPECT_EQ(front, cut.front_count());
  if (o.prevent_foldovers) {
    EXPECT_EQ(cut.count_turned_faces(), 0u);
  }
}

TEST(RuntimeClusterCut, EveryCutOnAPathEqualsAFromScratchExtractionMeetsTauAndTurnsNoFace) {
  for (const char* model : {"stanford-bunny.obj", "spot.obj", "fandisk.obj", "teapot.obj", "suzanne.obj", "cow.obj"})
    for (uint32_t S : {16u, 64u}) {
      SCOPED_TRACE(std::string(model) + " S " + std::to_string(S));
      const Built& b = built(model, false, false, S);
      auto cut = make_cluster_cut(b);
      auto probe = make_instance(b);
      ASSERT_TRUE(cut && probe);
      Shadow shadow;
      EXPECT_TRUE(shadow.update(*cut));  // the first refresh reports both buffers whole
      const rt::SelectOptions o;
      Audit a;
      uint64_t steps = 0, forced = 0;
      const int frames = 40;
      for (int i = 0; i < frames && a.failures == 0; ++i) {
        const rt::Camera cam = approach_camera(b, i, frames);
        const rt::ClusterSelectStats st = cut->select(cam, o);
        steps += st.refined_steps + st.coarsened_steps;
        forced += st.forced_steps;
        EXPECT_EQ(st.faces, cut->face_count());
        EXPECT_EQ(st.front_nodes, cut->front_count());
        EXPECT_TRUE(shadow.update(*cut)) << "frame " << i;
        audit(b, *cut, *probe, cam, o, &a);
      }
      EXPECT_EQ(a.failures, 0);
      EXPECT_EQ(a.above_tau, 0u) << "worst " << a.worst << " px";
      EXPECT_GT(steps, 100u);
      if (std::string(model) == "stanford-bunny.obj" || std::string(model) == "cow.obj") {
        EXPECT_GT(a.worst, 0.25f) << "the bound is used, not met by refining everything";
      }
      (void)forced;
    }
}

TEST(RuntimeClusterCut, HysteresisHoldsTheCutForAStandingCamera) {
  // Without fold-over repairs (whose caps expire after a while and let a cluster try a
  // coarser prefix again) a standing camera makes no step after the first call.
  for (const char* model : {"stanford-bunny.obj", "spot.obj"}) {
    SCOPED_TRACE(model);
    const Built& b = built(model, false, false, 16);
    auto cut = make_cluster_cut(b);
    ASSERT_TRUE(cut);
    rt::SelectOptions o;
    o.prevent_foldovers = false;
    for (int i = 0; i < 20; ++i) cut->select(approach_camera(b, i, 20), o);
    const rt::Camera standing = approach_camera(b, 19, 20);
    for (int k = 0; k < 3; ++k) {
      const rt::ClusterSelectStats st = cut->select(standing, o);
      EXPECT_EQ(st.refined_steps + st.coarsened_steps, 0u) << "call " << k;
    }
    // A camera moved a little (within the hysteresis band) keeps it too; a large move does not.
    rt::Camera nudged = standing;
    nudged.view[14] -= 0.002f * b.radius;
    EXPECT_EQ(cut->select(nudged, o).coarsened_steps, 0u);
    rt::Camera far = standing;
    far.view[14] -= 3 * b.radius;
    EXPECT_GT(cut->select(far, o).coarsened_steps, 0u);
  }
}

TEST(RuntimeClusterCut, FourLaneChoiceEqualsTheScalarOne) {
  // The clusters' culling and scale computed four at a time (SSE2) and one at a time with
  // Eval's own tests (SelectOptions::screen_full_pass off) give the same cuts along a path
  // that culls, turns, approaches and changes the transform.
  for (const char* model : {"stanford-bunny.obj", "fandisk.obj"}) {
    SCOPED_TRACE(model);
    const Built& b = built(model, false, false, 16);
    auto lanes = make_cluster_cut(b), scalar = make_cluster_cut(b);
    ASSERT_TRUE(lanes && scalar);
    rt::SelectOptions on, off;
    off.screen_full_pass = false;
    uint64_t steps = 0, culled = 0;
    for (int i = 0; i < 40; ++i) {
      if (i == 30) {
        const float m[16] = {1.5f, 0, 0, 0, 0, 1.5f, 0, 0, 0, 0, 1.5f, 0, 0.1f * b.radius, 0, 0, 1};
        lanes->set_transform(m);
        scalar->set_transform(m);
      }
      const rt::Camera cam = approach_camera(b, i, 40);
      const rt::ClusterSelectStats a = lanes->select(cam, on), c = scalar->select(cam, off);
      ASSERT_TRUE(std::ranges::equal(lanes->prefixes(), scalar->prefixes())) << "frame " << i;
      ASSERT_TRUE(std::ranges::equal(lanes->culled(), scalar->culled())) << "frame " << i;
      EXPECT_EQ(a.refined_steps, c.refined_steps);
      EXPECT_EQ(a.coarsened_steps, c.coarsened_steps);
      EXPECT_EQ(a.clusters_culled, c.clusters_culled);
      steps += a.refined_steps + a.coarsened_steps;
      culled += a.clusters_culled;
    }
    EXPECT_GT(steps, 100u);
    EXPECT_GT(culled, 0u);
  }
}

TEST(RuntimeClusterCut, FoldOverPreventionRepairsFacesThatWouldTurn) {
  // Without prevention some drawn faces turn against their originals on these paths; with
  // it none does, and the repairs are counted.
  uint64_t turned_without = 0, forced_with = 0;
  for (const char* model : {"stanford-bunny.obj", "cow.obj", "fandisk.obj"}) {
    SCOPED_TRACE(model);
    const Built& b = built(model, false, false, 16);
    auto with = make_cluster_cut(b), without = make_cluster_cut(b);
    ASSERT_TRUE(with && without);
    rt::SelectOptions on, off;
    off.prevent_foldovers = false;
    for (int i = 0; i < 30; ++i) {
      const rt::Camera cam = approach_camera(b, i, 30);
      forced_with += with->select(cam, on).forced_steps;
      without->select(cam, off);
      EXPECT_EQ(with->count_turned_faces(), 0u) << "frame " << i;
      turned_without += without->count_turned_faces();
    }
  }
  EXPECT_GT(turned_without, 0u);
  EXPECT_GT(forced_with, 0u);
}

TEST(RuntimeClusterCut, ACameraLookingAwayCullsEveryClusterToItsRoot) {
  const Built& b = built("stanford-bunny.obj", false, false, 64);
  auto cut = make_cluster_cut(b);
  ASSERT_TRUE(cut);
  const rt::Camera near = approach_camera(b, 39, 40);
  cut->select(near, {});
  const uint32_t faces_near = cut->face_count();
  // The same eye turned around: the model is behind it.
  rt::Camera away = near;
  for (int k = 0; k < 3; ++k) {
    away.view[4 * k + 0] = -away.view[4 * k + 0];
    away.view[4 * k + 2] = -away.view[4 * k + 2];
  }
  away.view[12] = -away.view[12];
  away.view[14] = -away.view[14];
  const rt::ClusterSelectStats st = cut->select(away, {});
  uint32_t nonempty = 0;
  const auto ap = cut->applied();
  std::vector<uint8_t> has_interior(cut->cluster_count(), 0);
  const auto clusters = cut->node_clusters();
  for (uint32_t n = b.h.leaf_count; n < b.h.node_count(); ++n)
    if (clusters[n] != rt::kNone) has_interior[clusters[n]] = 1;
  for (uint8_t x : has_interior) nonempty += x;
  EXPECT_EQ(st.clusters_culled, nonempty);
  EXPECT_LT(cut->face_count(), faces_near / 4);
  EXPECT_GT(st.coarsened_steps, 0u);
  (void)ap;
}

TEST(RuntimeClusterCut, NeedsClusterTablesAndCountsTheirBytes) {
  const Built& plain = built("cow.obj");
  std::unique_ptr<rt::ClusterCut> cut;
  const rt::Status s = rt::ClusterCut::create(plain.rh, &cut);
  EXPECT_EQ(s.code(), rt::ErrorCode::kInvalidArgument);
  EXPECT_NE(s.message().find("cluster_max_leaves"), std::string::npos) << s.message();
  EXPECT_FALSE(cut);
  EXPECT_EQ(rt::ClusterCut::create(nullptr, &cut).code(), rt::ErrorCode::kInvalidArgument);
  const Built& clustered = built("cow.obj", false, false, 64);
  EXPECT_GT(clustered.rh->memory_bytes(), plain.rh->memory_bytes());
  auto c = make_cluster_cut(clustered);
  ASSERT_TRUE(c);
  EXPECT_GT(c->cluster_count(), 10u);
}

}  // namespace
}  // namespace semisimp::test
