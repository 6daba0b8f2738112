// The C API's entry points beyond load/select/buffers (those are in test_runtime_cut.cpp):
// each C call must give what its C++ twin gives on a second instance driven the same way
// (single and batch operations, view_of, counters, front, geomorph, the three picks, the
// newer select options, ClusterCut), and refuse bad arguments with a message instead of
// crashing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <span>
#include <string>

#include "runtime_test_support.h"
#include "semisimp/runtime_c.h"

namespace semisimp::test {
namespace {

struct CHandles {
  ssr_hierarchy* h = nullptr;
  ssr_instance* inst = nullptr;
  ~CHandles() {
    ssr_instance_release(inst);
    ssr_hierarchy_release(h);
  }
};

void open(const Built& b, CHandles* c) {
  ASSERT_EQ(ssr_hierarchy_load_file(b.path.c_str(), &c->h), SSR_OK) << ssr_last_error_message();
  ASSERT_EQ(ssr_instance_create(c->h, &c->inst), SSR_OK) << ssr_last_error_message();
}

ssr_camera to_c(const rt::Camera& c) {
  ssr_camera out{};
  std::copy(c.view, c.view + 16, out.view);
  std::copy(c.projection, c.projection + 16, out.projection);
  out.viewport_width = c.viewport_width;
  out.viewport_height = c.viewport_height;
  return out;
}

/// The faces of index buffer `idx` as wedge triples, each rotated to start at its least
/// wedge (orientation kept), sorted: equal for two instances showing the same cut.
std::vector<std::array<uint32_t, 3>> face_wedges(const uint32_t* idx, const uint32_t* wedges, uint32_t index_count) {
  std::vector<std::array<uint32_t, 3>> f;
  for (uint32_t i = 0; i + 2 < index_count; i += 3) {
    std::array<uint32_t, 3> w = {wedges[idx[i]], wedges[idx[i + 1]], wedges[idx[i + 2]]};
    std::rotate(w.begin(), std::min_element(w.begin(), w.end()), w.end());
    f.push_back(w);
  }
  std::sort(f.begin(), f.end());
  return f;
}

/// The C instance's cut and buffers equal the C++ instance's.
void expect_same(const ssr_instance* ci, const rt::Instance& ref, const char* where) {
  uint32_t nf = 0, nv = 0, na = 0;
  const uint32_t* front = ssr_instance_front(ci, &nf);
  std::vector<uint32_t> a(front, front + nf), b(ref.front().begin(), ref.front().end());
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  EXPECT_EQ(a, b) << where;
  const uint8_t* applied = ssr_instance_applied(ci, &na);
  ASSERT_EQ(na, ref.applied().size()) << where;
  EXPECT_TRUE(std::equal(applied, applied + na, ref.applied().begin())) << where;
  EXPECT_EQ(face_wedges(ssr_instance_indices(ci, nullptr), ssr_instance_vertex_wedges(ci, nullptr),
                        3 * ref.face_count()),
            face_wedges(ref.indices().data(), ref.vertex_wedges().data(), 3 * ref.face_count()))
      << where;
  const uint32_t* vn = ssr_instance_vertex_nodes(ci, &nv);
  ASSERT_EQ(nv, ref.vertex_count()) << where;
  const uint32_t* vw = ssr_instance_vertex_wedges(ci, &nv);
  // Slot orders may differ between two instances only through apply(); compare as multisets.
  std::vector<std::pair<uint32_t, uint32_t>> cs, rs;
  for (uint32_t i = 0; i < nv; ++i) cs.emplace_back(vw[i], vn[i]);
  for (uint32_t i = 0; i < nv; ++i) rs.emplace_back(ref.vertex_wedges()[i], ref.vertex_nodes()[i]);
  std::sort(cs.begin(), cs.end());
  std::sort(rs.begin(), rs.end());
  EXPECT_EQ(cs, rs) << where;
  EXPECT_EQ(ssr_instance_lod_position(ci), ref.lod_position()) << where;
}

TEST(RuntimeCApi, OperationsMatchCpp) {
  const Built& b = built("cow.obj");
  CHandles c;
  open(b, &c);
  auto ref = make_instance(b);
  uint32_t order_count = 0;
  const uint32_t* order = ssr_hierarchy_order(c.h, &order_count);
  ASSERT_EQ(order_count, b.rh->interior_count());
  ASSERT_TRUE(std::equal(order, order + order_count, b.rh->order().begin()));
  EXPECT_EQ(ssr_hierarchy_leaf_count(c.h), b.rh->leaf_count());
  EXPECT_EQ(ssr_hierarchy_faces_at_position(c.h, order_count / 2), b.rh->faces_at_position(order_count / 2));

  // Single splits from the roots down, with and without the fold check, as in C++.
  std::mt19937 rng(7);
  for (int step = 0; step < 400; ++step) {
    uint32_t nf = 0;
    const uint32_t* front = ssr_instance_front(c.inst, &nf);
    ASSERT_GT(nf, 0u);
    const uint32_t n = front[rng() % nf];
    const int check = int(rng() % 2);
    int made = -1;
    if (rng() % 4 == 0 && b.rh->parent()[n] != rt::kNone) {
      const uint32_t p = b.rh->parent()[n];
      ASSERT_EQ(ssr_instance_collapse(c.inst, p, check, &made), SSR_OK);
      EXPECT_EQ(made != 0, ref->collapse(rt::NodeId(p), check != 0)) << step;
    } else {
      ASSERT_EQ(ssr_instance_split(c.inst, n, check, &made), SSR_OK);
      EXPECT_EQ(made != 0, ref->split(rt::NodeId(n), check != 0)) << step;
    }
  }
  expect_same(c.inst, *ref, "after single operations");
  ssr_counters cc{};
  ASSERT_EQ(ssr_instance_counters(c.inst, &cc), SSR_OK);
  const rt::Counters rc = ref->counters();
  EXPECT_EQ(cc.splits, rc.splits);
  EXPECT_EQ(cc.collapses, rc.collapses);
  EXPECT_EQ(cc.refused_foldovers, rc.refused_foldovers);
  EXPECT_EQ(cc.foldover_checks, rc.foldover_checks);
  EXPECT_GT(cc.splits, 100u);

  // A batch: split every front node that can be, then collapse some parents back.
  uint32_t nf = 0;
  const uint32_t* front = ssr_instance_front(c.inst, &nf);
  std::vector<uint32_t> splits(front, front + nf), collapses;
  for (uint32_t k = 0; k < nf; k += 3)
    if (b.rh->parent()[front[k]] != rt::kNone) collapses.push_back(b.rh->parent()[front[k]]);
  uint32_t made = 0;
  ASSERT_EQ(ssr_instance_apply(c.inst, splits.data(), splits.size(), collapses.data(), collapses.size(), &made),
            SSR_OK);
  EXPECT_EQ(made, ref->apply(splits, collapses));
  EXPECT_GT(made, 0u);
  expect_same(c.inst, *ref, "after apply");
  ASSERT_EQ(ssr_instance_apply(c.inst, nullptr, 0, nullptr, 0, &made), SSR_OK);
  EXPECT_EQ(made, 0u);

  // Bad arguments: a message naming the call, nothing changed.
  int m = 0;
  EXPECT_EQ(ssr_instance_split(c.inst, b.rh->node_count(), 0, &m), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(ssr_last_error_message()).find("ssr_instance_split"), std::string::npos);
  EXPECT_NE(std::string(ssr_last_error_message()).find("out of range"), std::string::npos);
  EXPECT_EQ(ssr_instance_collapse(nullptr, 0, 0, &m), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(ssr_instance_apply(c.inst, nullptr, 3, nullptr, 0, &made), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(ssr_instance_counters(c.inst, nullptr), SSR_ERROR_INVALID_ARGUMENT);
  expect_same(c.inst, *ref, "after refused calls");
}

TEST(RuntimeCApi, SelectOptionsViewAndGeomorphMatchCpp) {
  const Built& b = built("spot.obj");
  ssr_select_options o;
  ssr_select_options_default(&o);
  const rt::SelectOptions d;
  EXPECT_EQ(o.screen_full_pass != 0, d.screen_full_pass);
  EXPECT_EQ(o.visit_fraction, d.visit_fraction);
  EXPECT_EQ(o.skip_settled != 0, d.skip_settled);
  EXPECT_EQ(o.auto_skip != 0, d.auto_skip);
  for (int variant = 0; variant < 4; ++variant) {
    CHandles c;
    open(b, &c);
    auto ref = make_instance(b);
    rt::SelectOptions ro;
    ssr_select_options_default(&o);
    if (variant == 1) o.screen_full_pass = 0, ro.screen_full_pass = false;
    if (variant == 2) o.visit_fraction = 0.25f, ro.visit_fraction = 0.25f;
    if (variant == 3) o.auto_skip = 0, ro.auto_skip = false;
    uint64_t screened = 0, skipped = 0;
    for (int frame = 0; frame < 20; ++frame) {  // auto_skip probes from the 16th call on
      const float dir[3] = {std::sin(0.3f * frame), 0.2f, std::cos(0.3f * frame)};
      const rt::Camera cam = camera_at(b, 2.0f + 0.1f * frame, dir);
      const ssr_camera cc = to_c(cam);
      ssr_select_stats st{};
      ASSERT_EQ(ssr_instance_select(c.inst, &cc, &o, &st), SSR_OK) << ssr_last_error_message();
      const rt::SelectStats rs = ref->select(cam, ro);
      EXPECT_EQ(st.splits, rs.splits) << variant << "/" << frame;
      EXPECT_EQ(st.collapses, rs.collapses) << variant << "/" << frame;
      EXPECT_EQ(st.screened, rs.screened) << variant << "/" << frame;
      EXPECT_EQ(st.skipped, rs.skipped) << variant << "/" << frame;
      skipped += st.skipped;
      EXPECT_EQ(st.unresolved_splits, rs.unresolved_splits) << variant << "/" << frame;
      EXPECT_EQ(st.forced_splits, rs.forced_splits) << variant << "/" << frame;
      EXPECT_EQ(st.refused_foldovers, rs.refused_foldovers) << variant << "/" << frame;
      EXPECT_EQ(st.faces, rs.faces) << variant << "/" << frame;
      screened += st.screened;
      // view_of and geomorph on the same camera.
      uint32_t nf = 0;
      const uint32_t* front = ssr_instance_front(c.inst, &nf);
      ASSERT_GT(nf, 0u);
      ssr_node_view v{};
      ASSERT_EQ(ssr_instance_view_of(c.inst, &cc, front[frame % nf], &o, &v), SSR_OK);
      const rt::NodeView rv = ref->view_of(cam, rt::NodeId(front[frame % nf]), ro);
      EXPECT_EQ(v.error_pixels, rv.error_pixels);
      EXPECT_EQ(v.outside_frustum != 0, rv.outside_frustum);
      EXPECT_EQ(v.back_facing != 0, rv.back_facing);
    }
    expect_same(c.inst, *ref, "after selection");
    if (variant == 0) {
      EXPECT_GT(screened, 0u);  // the screen passed over some visits
    } else if (variant == 1) {
      EXPECT_EQ(screened, 0u);
    }
    if (variant == 3) {
      EXPECT_EQ(skipped, 0u);  // auto_skip off: full passes only
    }
    const rt::Camera cam = camera_at(b, 2.5f);
    const ssr_camera cc = to_c(cam);
    const float* g = nullptr;
    uint32_t gv = 0;
    ASSERT_EQ(ssr_instance_geomorph(c.inst, &cc, &o, &g, &gv), SSR_OK);
    ASSERT_EQ(gv, ref->vertex_count());
    const std::span<const float> rg = ref->geomorph(cam, ro);
    ASSERT_EQ(rg.size(), 4 * size_t(gv));
    // Same cut, possibly other slot orders: compare per (wedge, node) key.
    uint32_t nv = 0;
    const uint32_t* vw = ssr_instance_vertex_wedges(c.inst, &nv);
    std::vector<std::array<float, 5>> cs, rs;
    for (uint32_t i = 0; i < nv; ++i) cs.push_back({float(vw[i]), g[4 * i], g[4 * i + 1], g[4 * i + 2], g[4 * i + 3]});
    for (uint32_t i = 0; i < nv; ++i)
      rs.push_back({float(ref->vertex_wedges()[i]), rg[4 * i], rg[4 * i + 1], rg[4 * i + 2], rg[4 * i + 3]});
    std::sort(cs.begin(), cs.end());
    std::sort(rs.begin(), rs.end());
    EXPECT_EQ(cs, rs) << variant;
  }
  CHandles c;
  open(b, &c);
  const ssr_camera cc = to_c(camera_at(b, 2));
  ssr_select_options_default(&o);
  o.hysteresis = 1.5f;
  ssr_node_view v{};
  EXPECT_EQ(ssr_instance_view_of(c.inst, &cc, 0, &o, &v), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(ssr_last_error_message()).find("hysteresis"), std::string::npos);
  const float* g = nullptr;
  EXPECT_EQ(ssr_instance_geomorph(c.inst, &cc, &o, &g, nullptr), SSR_ERROR_INVALID_ARGUMENT);
  ssr_select_options_default(&o);
  EXPECT_EQ(ssr_instance_view_of(c.inst, &cc, b.rh->node_count(), &o, &v), SSR_ERROR_INVALID_ARGUMENT);
}

TEST(RuntimeCApi, PicksMatchCpp) {
  const Built& b = built("cow.obj");
  CHandles c;
  open(b, &c);
  auto ref = make_instance(b);
  const uint32_t k = b.rh->interior_count() / 4;
  ASSERT_EQ(ssr_instance_set_lod_position(c.inst, k, nullptr), SSR_OK);
  ref->set_lod_position(k);
  rt::Camera cam = camera_at(b, 2.5f);
  cam.viewport_width = 64;
  cam.viewport_height = 47;  // not a multiple of the C API's 4-row bands
  const ssr_camera cc = to_c(cam);
  std::vector<ssr_pick_hit> hits(64 * 47);
  std::vector<rt::PickHit> rhits(64 * 47);
  ASSERT_EQ(ssr_instance_pick_pixels(c.inst, &cc, 0, 0, 64, 47, hits.data()), SSR_OK) << ssr_last_error_message();
  ASSERT_TRUE(ref->pick_pixels(cam, 0, 0, 64, 47, rhits.data()).ok());
  uint32_t hit_count = 0;
  for (size_t i = 0; i < hits.size(); ++i) {
    EXPECT_EQ(hits[i].hit != 0, rhits[i].hit) << i;
    if (!hits[i].hit) continue;
    ++hit_count;
    EXPECT_EQ(hits[i].face, rhits[i].face) << i;
    EXPECT_EQ(hits[i].t, rhits[i].t) << i;
  }
  EXPECT_GT(hit_count, 100u);  // the model covers part of the view
  // pick_many from one eye toward random points of the model's box, and one by one.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  const float eye[3] = {b.center[0], b.center[1], b.center[2] + 4 * b.radius};
  std::vector<float> dirs;
  const int rays = 600;  // more than one of the C API's 256-ray pieces
  for (int i = 0; i < rays; ++i)
    for (int a = 0; a < 3; ++a) dirs.push_back(b.center[a] + 0.6f * b.radius * u(rng) - eye[a]);
  std::vector<ssr_pick_hit> many(rays);
  ASSERT_EQ(ssr_instance_pick_many(c.inst, eye, 0, dirs.data(), rays, 1e30f, many.data()), SSR_OK);
  uint32_t many_hits = 0;
  for (int i = 0; i < rays; ++i) {
    ssr_pick_hit one{};
    ASSERT_EQ(ssr_instance_pick(c.inst, eye, &dirs[3 * i], 1e30f, &one), SSR_OK);
    EXPECT_EQ(many[i].hit, one.hit) << i;
    if (one.hit) {
      ++many_hits;
      EXPECT_EQ(many[i].face, one.face) << i;
    }
  }
  EXPECT_GT(many_hits, 60u);
  EXPECT_EQ(ssr_instance_pick_many(c.inst, nullptr, 0, dirs.data(), 3, 1e30f, many.data()),
            SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(ssr_instance_pick_pixels(c.inst, &cc, 0, 0, 4, 4, nullptr), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(ssr_instance_position_override_count(c.inst), 0u);
  const uint32_t node = b.rh->order()[0];
  const float xyz[3] = {0, 0, 0};
  ASSERT_EQ(ssr_instance_set_position_overrides(c.inst, &node, xyz, 1), SSR_OK);
  EXPECT_EQ(ssr_instance_position_override_count(c.inst), 1u);
}

TEST(RuntimeCApi, PickOptionsAndStatsMatchCpp) {
  const Built& b = built("cow.obj");
  CHandles c;
  open(b, &c);
  ssr_pick_options d{};
  ssr_pick_options_default(&d);
  const rt::PickOptions cd;
  EXPECT_EQ(d.after_change, int32_t(cd.after_change));
  EXPECT_EQ(d.medium_after_rays_per_face, cd.medium_after_rays_per_face);
  EXPECT_EQ(d.high_after_rays_per_face, cd.high_after_rays_per_face);
  EXPECT_EQ(d.brute_force_rays, cd.brute_force_rays);
  ssr_pick_options got{};
  ASSERT_EQ(ssr_instance_pick_options(c.inst, &got), SSR_OK);
  EXPECT_EQ(got.after_change, d.after_change);
  ssr_pick_stats st{};
  ASSERT_EQ(ssr_instance_pick_stats(c.inst, &st), SSR_OK);
  EXPECT_EQ(st.up_to_date, 0);
  EXPECT_EQ(st.builds, 0u);
  // Bad values are refused by name and change nothing; 256 would wrap to LOW in 8 bits.
  for (int32_t q : {-1, 3, 256}) {
    ssr_pick_options bad_q = d;
    bad_q.after_change = q;
    EXPECT_EQ(ssr_instance_set_pick_options(c.inst, &bad_q), SSR_ERROR_INVALID_ARGUMENT) << q;
    EXPECT_NE(std::string(ssr_last_error_message()).find("after_change"), std::string::npos) << q;
  }
  ssr_pick_options bad_t = d;
  bad_t.high_after_rays_per_face = std::nanf("");
  EXPECT_EQ(ssr_instance_set_pick_options(c.inst, &bad_t), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(ssr_instance_set_pick_options(c.inst, nullptr), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(ssr_instance_pick_stats(c.inst, nullptr), SSR_ERROR_INVALID_ARGUMENT);
  ASSERT_EQ(ssr_instance_pick_options(c.inst, &got), SSR_OK);
  EXPECT_EQ(got.after_change, d.after_change);
  EXPECT_EQ(got.high_after_rays_per_face, d.high_after_rays_per_face);
  // A fixed HIGH build: one build at the first pick, at that quality, no upgrade; the hit is
  // the C++ twin's with the same options.
  ssr_pick_options high = d;
  high.after_change = SSR_PICK_QUALITY_HIGH;
  high.brute_force_rays = 0;  // the build at the first pick
  ASSERT_EQ(ssr_instance_set_pick_options(c.inst, &high), SSR_OK) << ssr_last_error_message();
  auto ref = make_instance(b);
  rt::PickOptions rhigh;
  rhigh.after_change = rt::PickQuality::kHigh;
  rhigh.brute_force_rays = 0;
  ASSERT_TRUE(ref->set_pick_options(rhigh).ok());
  const uint32_t k = b.rh->interior_count() / 4;  // a cut with faces (the roots have none)
  ASSERT_EQ(ssr_instance_set_lod_position(c.inst, k, nullptr), SSR_OK);
  ref->set_lod_position(k);
  const float eye[3] = {b.center[0], b.center[1], b.center[2] + 4 * b.radius};
  const float dir[3] = {0, 0, -1};
  ssr_pick_hit hit{};
  ASSERT_EQ(ssr_instance_pick(c.inst, eye, dir, 1e30f, &hit), SSR_OK);
  rt::PickHit rhit;
  ASSERT_TRUE(ref->pick(eye, dir, 1e30f, &rhit).ok());
  EXPECT_EQ(hit.hit != 0, rhit.hit);
  EXPECT_EQ(hit.face, rhit.face);
  ASSERT_EQ(ssr_instance_pick_stats(c.inst, &st), SSR_OK);
  const rt::PickStats rst = ref->pick_stats();
  EXPECT_EQ(st.up_to_date, 1);
  EXPECT_EQ(st.quality, SSR_PICK_QUALITY_HIGH);
  EXPECT_EQ(st.quality, int32_t(rst.quality));
  EXPECT_EQ(st.builds, rst.builds);
  EXPECT_EQ(st.builds, 1u);
  EXPECT_EQ(st.upgrades, 0u);
  EXPECT_EQ(st.rays_on_cut, rst.rays_on_cut);
  EXPECT_EQ(st.brute_force_rays, 0u);
  // The default options trace the first rays after a cut change against every face.
  ASSERT_EQ(ssr_instance_set_pick_options(c.inst, &d), SSR_OK);
  ASSERT_EQ(ssr_instance_set_lod_position(c.inst, k / 2, nullptr), SSR_OK);
  ASSERT_EQ(ssr_instance_pick(c.inst, eye, dir, 1e30f, &hit), SSR_OK);
  ASSERT_EQ(ssr_instance_pick_stats(c.inst, &st), SSR_OK);
  EXPECT_EQ(st.brute_force_rays, 1u);
  EXPECT_EQ(st.up_to_date, 0);
  ASSERT_EQ(ssr_instance_pick_options(c.inst, &got), SSR_OK);
  EXPECT_EQ(got.brute_force_rays, cd.brute_force_rays);
}

// ---- ClusterCut -------------------------------------------------------------------------

struct CCluster {
  ssr_hierarchy* h = nullptr;
  ssr_cluster_cut* cut = nullptr;
  ~CCluster() {
    ssr_cluster_cut_release(cut);
    ssr_hierarchy_release(h);
  }
};

template <class T>
std::vector<T> c_array(const T* p, uint32_t n) {
  return p ? std::vector<T>(p, p + n) : std::vector<T>();
}
template <class T>
std::vector<T> cpp_array(std::span<const T> s) {
  return std::vector<T>(s.begin(), s.end());
}

/// The C cut's state, buffers and the ranges of a refresh() equal the C++ twin's.
void expect_same_cluster_cut(ssr_cluster_cut* c, rt::ClusterCut& ref, const std::string& where) {
  EXPECT_EQ(ssr_cluster_cut_cluster_count(c), ref.cluster_count()) << where;
  EXPECT_EQ(ssr_cluster_cut_face_count(c), ref.face_count()) << where;
  EXPECT_EQ(ssr_cluster_cut_front_count(c), ref.front_count()) << where;
  uint32_t n = 0;
  const uint32_t* prefixes = ssr_cluster_cut_prefixes(c, &n);
  EXPECT_EQ(c_array(prefixes, n), cpp_array(ref.prefixes())) << where;
  const uint8_t* applied = ssr_cluster_cut_applied(c, &n);
  EXPECT_EQ(c_array(applied, n), cpp_array(ref.applied())) << where;
  const uint32_t* clusters = ssr_cluster_cut_node_clusters(c, &n);
  EXPECT_EQ(c_array(clusters, n), cpp_array(ref.node_clusters())) << where;
  const uint8_t* culled = ssr_cluster_cut_culled(c, &n);
  EXPECT_EQ(c_array(culled, n), cpp_array(ref.culled())) << where;
  const float* v = ssr_cluster_cut_vertices(c, &n);
  EXPECT_EQ(size_t(n) * ref.hierarchy().vertex_stride(), ref.vertices().size()) << where;
  EXPECT_EQ(c_array(v, uint32_t(ref.vertices().size())), cpp_array(ref.vertices())) << where;
  const uint32_t* idx = ssr_cluster_cut_indices(c, &n);
  EXPECT_EQ(c_array(idx, n), cpp_array(ref.indices())) << where;
  const uint32_t* slot_wedges = ssr_cluster_cut_vertex_wedges(c, &n);
  EXPECT_EQ(c_array(slot_wedges, n), cpp_array(ref.vertex_wedges())) << where;
  const uint32_t* slot_nodes = ssr_cluster_cut_vertex_nodes(c, &n);
  EXPECT_EQ(c_array(slot_nodes, n), cpp_array(ref.vertex_nodes())) << where;
  const uint32_t* ids = ssr_cluster_cut_face_ids(c, &n);
  EXPECT_EQ(c_array(ids, n), cpp_array(ref.face_ids())) << where;
  const ssr_draw_range* draws = ssr_cluster_cut_draws(c, &n);
  ASSERT_EQ(n, ref.draws().size()) << where;
  uint32_t drawn = 0;
  for (uint32_t k = 0; k < n; ++k) {
    EXPECT_EQ(draws[k].first, ref.draws()[k].first) << where << " draw " << k;
    EXPECT_EQ(draws[k].count, ref.draws()[k].count) << where << " draw " << k;
    drawn += draws[k].count / 3;
  }
  EXPECT_EQ(drawn, ssr_cluster_cut_face_count(c)) << where;
  EXPECT_EQ(ssr_cluster_cut_count_turned_faces(c), ref.count_turned_faces()) << where;
  const ssr_range *vr = nullptr, *ir = nullptr;
  uint32_t vn = 0, in = 0;
  ASSERT_EQ(ssr_cluster_cut_refresh(c, &vr, &vn, &ir, &in), SSR_OK) << where;
  const rt::BufferUpdate u = ref.refresh();
  ASSERT_EQ(vn, u.vertex_ranges.size()) << where;
  ASSERT_EQ(in, u.index_ranges.size()) << where;
  for (uint32_t k = 0; k < vn; ++k) {
    EXPECT_EQ(vr[k].first, u.vertex_ranges[k].first) << where;
    EXPECT_EQ(vr[k].count, u.vertex_ranges[k].count) << where;
  }
  for (uint32_t k = 0; k < in; ++k) {
    EXPECT_EQ(ir[k].first, u.index_ranges[k].first) << where;
    EXPECT_EQ(ir[k].count, u.index_ranges[k].count) << where;
  }
}

void expect_same_stats(const ssr_cluster_select_stats& c, const rt::ClusterSelectStats& r, const std::string& where) {
  EXPECT_EQ(c.refined_steps, r.refined_steps) << where;
  EXPECT_EQ(c.coarsened_steps, r.coarsened_steps) << where;
  EXPECT_EQ(c.clusters_changed, r.clusters_changed) << where;
  EXPECT_EQ(c.clusters_culled, r.clusters_culled) << where;
  EXPECT_EQ(c.front_nodes, r.front_nodes) << where;
  EXPECT_EQ(c.faces, r.faces) << where;
  EXPECT_EQ(c.forced_steps, r.forced_steps) << where;
  EXPECT_EQ(c.fold_tests, r.fold_tests) << where;
}

TEST(RuntimeCApi, ClusterCutMatchesCppAlongACameraPath) {
  const Built& b = built("cow.obj", false, false, 64);
  ssr_load_options lo;
  ssr_load_options_default(&lo);
  EXPECT_EQ(lo.cluster_max_leaves, rt::LoadOptions{}.cluster_max_leaves);
  lo.cluster_max_leaves = 64;
  CCluster c;
  ASSERT_EQ(ssr_hierarchy_load_file_ex(b.path.c_str(), &lo, &c.h), SSR_OK) << ssr_last_error_message();
  ASSERT_EQ(ssr_cluster_cut_create(c.h, &c.cut), SSR_OK) << ssr_last_error_message();
  std::unique_ptr<rt::ClusterCut> ref;
  ASSERT_TRUE(rt::ClusterCut::create(b.rh, &ref).ok());
  ASSERT_GT(ssr_cluster_cut_cluster_count(c.cut), 1u);
  expect_same_cluster_cut(c.cut, *ref, "at the cluster roots");

  // The approach and half orbit with the default options, then the path back with other
  // options (coarser τ, no hysteresis, no culling, no fold-over prevention) and a transform.
  ssr_select_options o;
  ssr_select_options_default(&o);
  rt::SelectOptions ro;
  uint64_t steps = 0, culled = 0;
  const int frames = 40;
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      o.tau_pixels = ro.tau_pixels = 3;
      o.hysteresis = ro.hysteresis = 0;
      o.frustum_cull = o.backface_cull = 0, ro.frustum_cull = ro.backface_cull = false;
      o.prevent_foldovers = 0, ro.prevent_foldovers = false;
      const float m[16] = {1.5f, 0, 0, 0, 0, 1.5f, 0, 0, 0, 0, 1.5f, 0, 0.1f * b.radius, 0, 0, 1};
      ASSERT_EQ(ssr_cluster_cut_set_transform(c.cut, m), SSR_OK);
      ref->set_transform(m);
    }
    for (int i = 0; i < frames; ++i) {
      const int frame = pass == 0 ? i : frames - 1 - i;
      const rt::Camera cam = approach_camera(b, frame, frames);
      const ssr_camera cc = to_c(cam);
      ssr_cluster_select_stats st{};
      ASSERT_EQ(ssr_cluster_cut_select(c.cut, &cc, &o, &st), SSR_OK) << ssr_last_error_message();
      const rt::ClusterSelectStats rs = ref->select(cam, ro);
      const std::string where = "pass " + std::to_string(pass) + " frame " + std::to_string(frame);
      expect_same_stats(st, rs, where);
      EXPECT_EQ(st.faces, ssr_cluster_cut_face_count(c.cut)) << where;
      if (pass == 0) {
        EXPECT_EQ(ssr_cluster_cut_count_turned_faces(c.cut), 0u) << where;
      }
      steps += st.refined_steps + st.coarsened_steps;
      culled += st.clusters_culled;
      if (i % 8 == 0 || i == frames - 1) expect_same_cluster_cut(c.cut, *ref, where);
    }
  }
  EXPECT_GT(steps, 100u);  // the path moved the cut
  EXPECT_GT(culled, 0u);   // and culled some clusters (pass 0)
  // Null options are the defaults and a null stats pointer is allowed.
  const rt::Camera cam = approach_camera(b, 5, frames);
  const ssr_camera cc = to_c(cam);
  ASSERT_EQ(ssr_cluster_cut_select(c.cut, &cc, nullptr, nullptr), SSR_OK);
  (void)ref->select(cam, rt::SelectOptions{});
  expect_same_cluster_cut(c.cut, *ref, "null options");

  // The hierarchy handle may go first: the cut keeps its own reference.
  ssr_hierarchy_release(c.h);
  c.h = nullptr;
  ASSERT_EQ(ssr_cluster_cut_select(c.cut, &cc, &o, nullptr), SSR_OK);
  EXPECT_GT(ssr_cluster_cut_face_count(c.cut), 0u);
}

TEST(RuntimeCApi, ClusterCutRefusesBadArgumentsByName) {
  const Built& b = built("cow.obj", false, false, 64);
  auto names = [](const char* what) { return std::string(ssr_last_error_message()).find(what) != std::string::npos; };
  // A hierarchy loaded without cluster tables: refused, *out untouched.
  CCluster plain;
  ASSERT_EQ(ssr_hierarchy_load_file(b.path.c_str(), &plain.h), SSR_OK) << ssr_last_error_message();
  ssr_cluster_cut* none = nullptr;
  EXPECT_EQ(ssr_cluster_cut_create(plain.h, &none), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(names("ssr_cluster_cut_create")) << ssr_last_error_message();
  EXPECT_TRUE(names("cluster tables")) << ssr_last_error_message();
  EXPECT_EQ(none, nullptr);

  ssr_load_options lo;
  ssr_load_options_default(&lo);
  lo.cluster_max_leaves = 64;
  CCluster c;
  ASSERT_EQ(ssr_hierarchy_load_file_ex(b.path.c_str(), &lo, &c.h), SSR_OK) << ssr_last_error_message();
  EXPECT_EQ(ssr_cluster_cut_create(nullptr, &none), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(names("ssr_cluster_cut_create"));
  EXPECT_EQ(ssr_cluster_cut_create(c.h, nullptr), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(names("ssr_cluster_cut_create"));
  ASSERT_EQ(ssr_cluster_cut_create(c.h, &c.cut), SSR_OK) << ssr_last_error_message();
  EXPECT_STREQ(ssr_last_error_message(), "");

  const float m[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_EQ(ssr_cluster_cut_set_transform(nullptr, m), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(names("ssr_cluster_cut_set_transform"));
  EXPECT_EQ(ssr_cluster_cut_set_transform(c.cut, nullptr), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(names("ssr_cluster_cut_set_transform"));

  const ssr_camera cc = to_c(camera_at(b, 2));
  ssr_select_options o;
  ssr_select_options_default(&o);
  ssr_cluster_select_stats st{};
  EXPECT_EQ(ssr_cluster_cut_select(nullptr, &cc, &o, &st), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(names("ssr_cluster_cut_select"));
  EXPECT_EQ(ssr_cluster_cut_select(c.cut, nullptr, &o, &st), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(names("ssr_cluster_cut_select"));
  const uint32_t faces = ssr_cluster_cut_face_count(c.cut);
  o.tau_pixels = 0;
  EXPECT_EQ(ssr_cluster_cut_select(c.cut, &cc, &o, &st), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(names("ssr_cluster_cut_select") && names("tau_pixels")) << ssr_last_error_message();
  o.tau_pixels = std::nanf("");
  EXPECT_EQ(ssr_cluster_cut_select(c.cut, &cc, &o, &st), SSR_ERROR_INVALID_ARGUMENT);
  ssr_select_options_default(&o);
  o.hysteresis = 1;
  EXPECT_EQ(ssr_cluster_cut_select(c.cut, &cc, &o, &st), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(names("ssr_cluster_cut_select") && names("hysteresis")) << ssr_last_error_message();
  EXPECT_EQ(ssr_cluster_cut_face_count(c.cut), faces);  // refused calls change nothing

  const ssr_range *vr = nullptr, *ir = nullptr;
  uint32_t vn = 0, in = 0;
  EXPECT_EQ(ssr_cluster_cut_refresh(nullptr, &vr, &vn, &ir, &in), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(names("ssr_cluster_cut_refresh"));
  EXPECT_EQ(ssr_cluster_cut_refresh(c.cut, &vr, nullptr, &ir, &in), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(names("ssr_cluster_cut_refresh"));
  ASSERT_EQ(ssr_cluster_cut_refresh(c.cut, &vr, &vn, &ir, &in), SSR_OK);
  EXPECT_GT(in, 0u);  // the first refresh reports the buffers whole
  EXPECT_STREQ(ssr_last_error_message(), "");

  // Getters on a null cut: null and a zero count, never a crash.
  uint32_t n = 7;
  EXPECT_EQ(ssr_cluster_cut_vertices(nullptr, &n), nullptr);
  EXPECT_EQ(n, 0u);
  n = 7;
  EXPECT_EQ(ssr_cluster_cut_indices(nullptr, &n), nullptr);
  EXPECT_EQ(n, 0u);
  n = 7;
  EXPECT_EQ(ssr_cluster_cut_vertex_wedges(nullptr, &n), nullptr);
  EXPECT_EQ(n, 0u);
  EXPECT_EQ(ssr_cluster_cut_vertex_nodes(nullptr, nullptr), nullptr);
  n = 7;
  EXPECT_EQ(ssr_cluster_cut_face_ids(nullptr, &n), nullptr);
  EXPECT_EQ(n, 0u);
  n = 7;
  EXPECT_EQ(ssr_cluster_cut_draws(nullptr, &n), nullptr);
  EXPECT_EQ(n, 0u);
  n = 7;
  EXPECT_EQ(ssr_cluster_cut_prefixes(nullptr, &n), nullptr);
  EXPECT_EQ(n, 0u);
  EXPECT_EQ(ssr_cluster_cut_applied(nullptr, nullptr), nullptr);
  EXPECT_EQ(ssr_cluster_cut_node_clusters(nullptr, nullptr), nullptr);
  EXPECT_EQ(ssr_cluster_cut_culled(nullptr, nullptr), nullptr);
  EXPECT_EQ(ssr_cluster_cut_cluster_count(nullptr), 0u);
  EXPECT_EQ(ssr_cluster_cut_face_count(nullptr), 0u);
  EXPECT_EQ(ssr_cluster_cut_front_count(nullptr), 0u);
  EXPECT_EQ(ssr_cluster_cut_count_turned_faces(nullptr), 0u);
  ssr_cluster_cut_release(nullptr);
}

}  // namespace
}  // namespace semisimp::test
