// Runtime position overrides (Instance::set_position_overrides, the editor's drag): an
// instance with overrides shows exactly what an instance of a hierarchy whose node
// positions were moved shows — after setting them on the current cut, through any sequence
// of splits, collapses, selections and slider steps (general and table layouts), in the
// fold-over check, geomorphs and picking — and clearing them gives the original back. Also
// the fold-over counters (Counters::foldover_checks, remembered_refusals).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "runtime_test_support.h"
#include "semisimp/runtime_c.h"

namespace semisimp::test {
namespace {

// The reference: `b`'s mesh and hierarchy with the listed node positions replaced (leaves
// are mesh vertices: theirs too), written flat (positions stored exactly) and loaded.
// Bounds are deliberately not recomputed: overrides keep the loaded bounds, so the moved
// hierarchy must select the same cuts for the comparison to be exact.
struct Moved {
  Built built;
  std::vector<uint32_t> nodes[2];  // two batches of overridden nodes
  std::vector<float> xyz[2];
};

std::unique_ptr<Moved> make_moved(const Built& b, uint32_t seed, bool tables) {
  auto out = std::make_unique<Moved>();
  Mesh m = b.mesh;
  Hierarchy h = b.h;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1, 1);
  for (uint32_t n = 0; n < h.node_count(); ++n) {
    const uint32_t r = rng() % 16;
    if (r >= 3) continue;  // about 3 in 16 nodes move, a third of them in the second batch
    const int batch = r == 2;
    out->nodes[batch].push_back(n);
    for (int k = 0; k < 3; ++k) {
      const float p = h.position[3 * size_t(n) + k] + 0.01f * b.radius * u(rng);
      out->xyz[batch].push_back(p);
      h.position[3 * size_t(n) + k] = p;
      if (n < h.leaf_count) m.positions[3 * size_t(n) + k] = p;
    }
  }
  Built& mb = out->built;
  mb.path = temp_dir() + "/moved_" + std::to_string(seed) + ".lodh";
  LodhWriteOptions wo;
  wo.flat = true;
  write_lodh(mb.path, m, h, wo);
  read_lodh(mb.path, mb.mesh, mb.h);
  rt::LoadOptions lo;
  lo.lod_position_tables = tables;
  rt::Status s = rt::load_file(mb.path, &mb.rh, lo);
  EXPECT_TRUE(s.ok()) << s.message();
  std::copy(b.center, b.center + 3, mb.center);
  mb.radius = b.radius;
  return out;
}

std::unique_ptr<rt::Instance> make_instance(const std::shared_ptr<const rt::Hierarchy>& h) {
  std::unique_ptr<rt::Instance> inst;
  EXPECT_TRUE(rt::Instance::create(h, &inst).ok());
  return inst;
}

bool set(rt::Instance& inst, const Moved& mv, int batch) {
  return inst.set_position_overrides(mv.nodes[batch], mv.xyz[batch]);
}

// Random splits and collapses, the same on both instances; with fold-over checks on
// every other step, so the check must see the overridden positions to agree.
void same_random_ops(rt::Instance& a, rt::Instance& b, std::mt19937& rng, uint32_t steps) {
  const auto parent = a.hierarchy().parent();
  for (uint32_t i = 0; i < steps; ++i) {
    auto front = a.front();
    const uint32_t n = front[rng() % front.size()];
    const bool check = i % 2 == 0;
    if (rng() % 100 < 55) {
      ASSERT_EQ(a.split(rt::NodeId(n), check), b.split(rt::NodeId(n), check)) << "split " << n;
    } else if (parent[n] != rt::kNone) {
      ASSERT_EQ(a.collapse(rt::NodeId(parent[n]), check), b.collapse(rt::NodeId(parent[n]), check))
          << "collapse " << parent[n];
    }
  }
}

TEST(RuntimeOverrides, RandomOpsEqualTheMovedHierarchyAndClearRestores) {
  const Built& b = built("cow.obj");
  auto mv = make_moved(b, 11, false);
  auto a = make_instance(b.rh);
  auto ref = make_instance(mv->built.rh);
  Shadow shadow;
  std::mt19937 rng(7);
  // Batch 0 on a fresh instance, then operations that draw new vertices at moved nodes.
  ASSERT_TRUE(set(*a, *mv, 0));
  EXPECT_EQ(a->position_override_count(), mv->nodes[0].size());
  a->set_lod_position(b.rh->interior_count() / 2);
  for (int i = 0; i < 200; ++i) {
    auto front = a->front();
    a->split(rt::NodeId(front[rng() % front.size()]));
  }
  ASSERT_TRUE(shadow.update(*a));
  // Batch 1 on the current cut: rewritten at once, reported by refresh().
  ASSERT_TRUE(set(*a, *mv, 1));
  ASSERT_EQ(check_instance(mv->built, *a), 0);
  ASSERT_TRUE(shadow.update(*a));
  // From the same cut, both instances take the same operations.
  {
    std::vector<uint32_t> applied_nodes;
    for (uint32_t n = b.rh->leaf_count(); n < b.rh->node_count(); ++n)
      if (!a->applied()[n]) applied_nodes.push_back(n);
    // Bring `ref` to a's cut: split everything a has split, parents first.
    std::sort(applied_nodes.rbegin(), applied_nodes.rend());
    for (uint32_t n : applied_nodes) ASSERT_TRUE(ref->split(rt::NodeId(n)));
  }
  ASSERT_EQ(check_instance(mv->built, *ref), 0);
  for (int round = 0; round < 6; ++round) {
    same_random_ops(*a, *ref, rng, 100);
    auto aa = a->applied(), ra = ref->applied();
    ASSERT_TRUE(std::equal(aa.begin(), aa.end(), ra.begin(), ra.end())) << "round " << round;
    ASSERT_EQ(check_instance(mv->built, *a), 0) << "round " << round;
    ASSERT_TRUE(shadow.update(*a)) << "round " << round;
  }
  EXPECT_EQ(a->counters().refused_foldovers, ref->counters().refused_foldovers);
  // Cleared: the original hierarchy's buffers, at once and after more operations.
  a->clear_position_overrides();
  EXPECT_EQ(a->position_override_count(), 0u);
  ASSERT_EQ(check_instance(b, *a), 0);
  ASSERT_TRUE(shadow.update(*a));
  for (int i = 0; i < 100; ++i) {
    auto front = a->front();
    a->split(rt::NodeId(front[rng() % front.size()]));
  }
  ASSERT_EQ(check_instance(b, *a), 0);
  ASSERT_TRUE(shadow.update(*a));
}

// The slider, general path and table path: overrides set at a position cut, slider steps in
// both directions, overrides changed while in the table layout, then operations.
void slider_case(bool tables) {
  const Built& b = built("cow.obj", false, tables);
  auto mv = make_moved(b, tables ? 12 : 13, tables);
  auto a = make_instance(b.rh);
  Shadow shadow;
  const uint32_t I = b.rh->interior_count();
  a->set_lod_position(I / 3);
  ASSERT_TRUE(set(*a, *mv, 0));
  ASSERT_TRUE(set(*a, *mv, 1));
  ASSERT_EQ(check_instance(mv->built, *a), 0);
  ASSERT_TRUE(shadow.update(*a));
  std::mt19937 rng(tables ? 5 : 6);
  for (int i = 0; i < 12; ++i) {
    const uint32_t k = i % 3 == 0 ? uint32_t(rng() % (I + 1)) : std::min(I, a->lod_position() + uint32_t(rng() % 40));
    a->set_lod_position(k);
    ASSERT_EQ(check_instance(mv->built, *a), 0) << "position " << k;
    ASSERT_TRUE(shadow.update(*a)) << "position " << k;
  }
  // Cleared and set again while at a position (the table layout when tables exist).
  a->clear_position_overrides();
  ASSERT_EQ(check_instance(b, *a), 0);
  ASSERT_TRUE(shadow.update(*a));
  a->set_lod_position(I / 4);
  ASSERT_EQ(check_instance(b, *a), 0);
  ASSERT_TRUE(set(*a, *mv, 1));
  ASSERT_TRUE(set(*a, *mv, 0));
  ASSERT_EQ(check_instance(mv->built, *a), 0);
  ASSERT_TRUE(shadow.update(*a));
  for (int i = 0; i < 100; ++i) {  // leaves the table layout
    auto front = a->front();
    a->split(rt::NodeId(front[rng() % front.size()]));
  }
  ASSERT_EQ(check_instance(mv->built, *a), 0);
  ASSERT_TRUE(shadow.update(*a));
  a->set_lod_position(I / 2);
  ASSERT_EQ(check_instance(mv->built, *a), 0);
  ASSERT_TRUE(shadow.update(*a));
}

TEST(RuntimeOverrides, SliderStepsEqualTheMovedHierarchy) { slider_case(false); }
TEST(RuntimeOverrides, SliderTableStepsEqualTheMovedHierarchy) { slider_case(true); }

// View-dependent selection with fold-over prevention, geomorphs and picking agree with the
// moved hierarchy (same bounds, so the same decisions; the same slots, so the same hits).
TEST(RuntimeOverrides, SelectionGeomorphAndPickingEqualTheMovedHierarchy) {
  const Built& b = built("spot.obj");
  auto mv = make_moved(b, 14, false);
  auto a = make_instance(b.rh);
  auto ref = make_instance(mv->built.rh);
  ASSERT_TRUE(set(*a, *mv, 0));
  ASSERT_TRUE(set(*a, *mv, 1));
  rt::SelectOptions o;
  o.tau_pixels = 0.5f;
  const float dirs[3][3] = {{0.3f, 0.2f, 1.0f}, {1.0f, 0.4f, -0.2f}, {-0.5f, 1.0f, 0.3f}};
  uint64_t picks_hit = 0;
  for (int v = 0; v < 3; ++v) {
    const rt::Camera cam = camera_at(b, 1.5f + v, dirs[v]);
    const rt::SelectStats sa = a->select(cam, o), sr = ref->select(cam, o);
    EXPECT_EQ(sa.splits, sr.splits);
    EXPECT_EQ(sa.collapses, sr.collapses);
    EXPECT_EQ(sa.refused_foldovers, sr.refused_foldovers);
    auto aa = a->applied(), ra = ref->applied();
    ASSERT_TRUE(std::equal(aa.begin(), aa.end(), ra.begin(), ra.end())) << "view " << v;
    ASSERT_EQ(check_instance(mv->built, *a), 0) << "view " << v;
    auto ga = a->geomorph(cam, o);
    auto gr = ref->geomorph(cam, o);
    ASSERT_TRUE(std::equal(ga.begin(), ga.end(), gr.begin(), gr.end())) << "view " << v;
    // Rays from the eye through a grid of pixels: the same hits.
    std::vector<rt::PickHit> ha(64 * 36), hr(64 * 36);
    ASSERT_TRUE(a->pick_pixels(cam, 928, 522, 64, 36, ha.data()).ok());
    ASSERT_TRUE(ref->pick_pixels(cam, 928, 522, 64, 36, hr.data()).ok());
    for (size_t i = 0; i < ha.size(); ++i) {
      ASSERT_EQ(ha[i].hit, hr[i].hit) << "view " << v << " pixel " << i;
      picks_hit += ha[i].hit;
      if (!ha[i].hit) continue;
      ASSERT_EQ(ha[i].face_slot, hr[i].face_slot) << "view " << v << " pixel " << i;
      ASSERT_EQ(ha[i].t, hr[i].t) << "view " << v << " pixel " << i;
    }
  }
  EXPECT_GT(picks_hit, 1000u);
  // Picking follows an override change without any cut change: a ray that hit a face whose
  // corners were all moved far away now misses it.
  {
    const rt::Camera cam = camera_at(b, 2.0f);
    rt::PickHit before;
    ASSERT_TRUE(a->pick_pixels(cam, 960, 540, 1, 1, &before).ok());
    ASSERT_TRUE(before.hit);
    auto idx = a->indices();
    auto nodes = a->vertex_nodes();
    std::vector<uint32_t> moved;
    std::vector<float> xyz;
    for (int k = 0; k < 3; ++k) {
      moved.push_back(nodes[idx[3 * before.face_slot + k]]);
      xyz.insert(xyz.end(), {b.center[0] + 100 * b.radius, b.center[1], b.center[2]});
    }
    ASSERT_TRUE(a->set_position_overrides(moved, xyz));
    rt::PickHit after;
    ASSERT_TRUE(a->pick_pixels(cam, 960, 540, 1, 1, &after).ok());
    EXPECT_TRUE(!after.hit || after.face_slot != before.face_slot || after.t > before.t);
  }
}

// Setting one node's override rewrites only the vertices drawn at it.
TEST(RuntimeOverrides, OneOverrideDirtiesOnlyItsVertices) {
  const Built& b = built("cow.obj");
  auto a = make_instance(b.rh);
  a->set_lod_position(b.rh->interior_count() / 3);
  a->split(rt::NodeId(a->front()[0]));  // the general layout
  a->refresh();
  const uint32_t n = a->vertex_nodes()[a->vertex_count() / 2];
  uint32_t drawn = 0;
  for (uint32_t x : a->vertex_nodes()) drawn += x == n;
  const float p[3] = {1, 2, 3};
  ASSERT_TRUE(a->set_position_overrides(std::span<const uint32_t>(&n, 1), p));
  rt::BufferUpdate u = a->refresh();
  uint32_t covered = 0;
  for (rt::Range r : u.vertex_ranges) covered += r.count;
  EXPECT_GE(covered, drawn);
  EXPECT_LE(covered, 5 * drawn);
  EXPECT_TRUE(u.index_ranges.empty());
  const uint32_t stride = b.rh->vertex_stride();
  for (uint32_t v = 0; v < a->vertex_count(); ++v)
    if (a->vertex_nodes()[v] == n) {
      for (int k = 0; k < 3; ++k) EXPECT_EQ(a->vertices()[size_t(v) * stride + k], p[k]);
    }
}

TEST(RuntimeOverrides, BadArgumentsChangeNothing) {
  const Built& b = built("cow.obj");
  auto a = make_instance(b.rh);
  a->set_lod_position(b.rh->interior_count() / 2);
  a->refresh();
  const std::vector<float> before(a->vertices().begin(), a->vertices().end());
  const uint32_t good = a->vertex_nodes()[0], bad = b.rh->node_count();
  const float p[6] = {1, 2, 3, 4, 5, 6};
  const float nan[3] = {1, std::nanf(""), 3};
  const uint32_t two_ids[2] = {good, bad};
  EXPECT_FALSE(a->set_position_overrides(std::span<const uint32_t>(&good, 1), std::span<const float>(p, 2)));
  EXPECT_FALSE(a->set_position_overrides(two_ids, p));
  EXPECT_FALSE(a->set_position_overrides(std::span<const uint32_t>(&good, 1), nan));
  EXPECT_EQ(a->position_override_count(), 0u);
  EXPECT_TRUE(std::equal(before.begin(), before.end(), a->vertices().begin(), a->vertices().end()));
  EXPECT_TRUE(a->refresh().vertex_ranges.empty());
  EXPECT_TRUE(a->set_position_overrides({}, {}));

  // The C API: the same, with messages naming the element.
  ssr_hierarchy* h = nullptr;
  ASSERT_EQ(ssr_hierarchy_load_file(b.path.c_str(), &h), SSR_OK);
  ssr_instance* ci = nullptr;
  ASSERT_EQ(ssr_instance_create(h, &ci), SSR_OK);
  ssr_hierarchy_release(h);
  ASSERT_EQ(ssr_instance_set_position_overrides(ci, two_ids, p, 2), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(ssr_last_error_message()).find("nodes[1]"), std::string::npos) << ssr_last_error_message();
  ASSERT_EQ(ssr_instance_set_position_overrides(ci, &good, nan, 1), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(ssr_last_error_message()).find("xyz[1]"), std::string::npos) << ssr_last_error_message();
  EXPECT_EQ(ssr_instance_set_position_overrides(ci, nullptr, p, 1), SSR_ERROR_INVALID_ARGUMENT);
  // With every node overridden, every vertex moves; cleared, every vertex comes back.
  ASSERT_EQ(ssr_instance_set_lod_position(ci, b.rh->interior_count() / 2, nullptr), SSR_OK);
  uint32_t vc = 0;
  const float* v = ssr_instance_vertices(ci, &vc);
  ASSERT_GT(vc, 0u);
  std::vector<uint32_t> roots(b.rh->node_count());
  for (uint32_t n = 0; n < b.rh->node_count(); ++n) roots[n] = n;
  std::vector<float> xyz(3 * roots.size(), 0.25f);
  const std::vector<float> orig(v, v + size_t(vc) * b.rh->vertex_stride());
  ASSERT_EQ(ssr_instance_set_position_overrides(ci, roots.data(), xyz.data(), roots.size()), SSR_OK);
  v = ssr_instance_vertices(ci, &vc);
  for (uint32_t i = 0; i < vc; ++i)
    for (int k = 0; k < 3; ++k) ASSERT_EQ(v[size_t(i) * b.rh->vertex_stride() + k], 0.25f);
  ASSERT_EQ(ssr_instance_clear_position_overrides(ci), SSR_OK);
  v = ssr_instance_vertices(ci, &vc);
  EXPECT_TRUE(std::equal(orig.begin(), orig.end(), v));
  ssr_instance_release(ci);
}

// The fold-over counters: every operation select() makes is checked (a split for the faces
// it leaves turned, a collapse before it is made), and once the cut has converged a refused
// collapse is answered from memory without a check. The camera comes close, then backs off,
// so that collapses are wanted and some are refused.
TEST(RuntimeCounters, FoldChecksAndRememberedRefusals) {
  const Built& b = built("spot.obj");
  auto a = make_instance(b.rh);
  rt::SelectOptions o;
  o.tau_pixels = 0.5f;
  for (int i = 0; i < 8; ++i) (void)a->select(camera_at(b, 1.2f), o);
  const rt::Camera cam = camera_at(b, 6.0f);
  uint64_t ops = 1;
  for (int i = 0; i < 20 && ops > 0; ++i) {
    const rt::Counters c0 = a->counters();
    const rt::SelectStats st = a->select(cam, o);
    const rt::Counters c1 = a->counters();
    ops = uint64_t(st.splits) + st.collapses;
    EXPECT_GE(c1.foldover_checks - c0.foldover_checks, ops);
    EXPECT_EQ(c1.refused_foldovers - c0.refused_foldovers, st.refused_foldovers);
    EXPECT_GE(c1.refused_foldovers - c0.refused_foldovers, c1.remembered_refusals - c0.remembered_refusals);
  }
  ASSERT_EQ(ops, 0u) << "selection did not converge";
  const rt::Counters c0 = a->counters();
  const rt::SelectStats st = a->select(cam, o);
  const rt::Counters c1 = a->counters();
  EXPECT_EQ(st.splits + st.collapses, 0u);
  EXPECT_GT(st.refused_foldovers, 0u) << "the case needs refusals to mean anything";
  EXPECT_EQ(c1.foldover_checks, c0.foldover_checks);
  EXPECT_EQ(c1.remembered_refusals - c0.remembered_refusals, st.refused_foldovers);
}

}  // namespace
}  // namespace semisimp::test
