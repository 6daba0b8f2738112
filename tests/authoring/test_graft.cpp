// Rebuilding the hierarchy above a cut (hierarchy_graft.cpp): the grafted hierarchy is
// valid, keeps every cut up to the position bit for bit, and runs to one root per component.
#include <gtest/gtest.h>

#include <cmath>

#include "semisimp/authoring.h"
#include "test_support.h"

namespace semisimp::test {
namespace {

void expect_rebuild_keeps_finer_cuts(const Mesh& mesh, const Hierarchy& h, uint32_t P) {
  std::vector<NodeId> map;
  Hierarchy r = rebuild_above_cut(h, mesh, P, {}, &map);
  ASSERT_EQ(check_hierarchy(r), "");
  EXPECT_EQ(r.leaf_count, h.leaf_count);
  uint32_t roots_h = 0, roots_r = 0;
  for (NodeId p : h.parent) roots_h += !p.valid();
  for (NodeId p : r.parent) roots_r += !p.valid();
  EXPECT_EQ(roots_r, roots_h) << "one root per component, as before";
  std::vector<uint32_t> ch = face_counts(h, h.order), cr = face_counts(r, r.order);
  for (uint32_t k = 0; k <= P; ++k) ASSERT_EQ(cr[k], ch[k]) << "position " << k;
  EXPECT_EQ(cr.back(), ch.back());
  for (uint32_t k : {0u, P / 2, P}) {
    Mesh a = extract_cut_at_position(h, mesh, k), b = extract_cut_at_position(r, mesh, k);
    EXPECT_EQ(a.corners, b.corners) << "position " << k;
    EXPECT_EQ(a.positions, b.positions) << "position " << k;
    EXPECT_EQ(a.uv0, b.uv0) << "position " << k;
  }
  for (uint32_t k : {P + (uint32_t(r.order.size()) - P) / 2, uint32_t(r.order.size()) - 1}) {
    Mesh c = extract_cut_at_position(r, mesh, k);
    validate_mesh(c, "coarser cut");
    EXPECT_EQ(c.attributes, mesh.attributes);
  }
  // Kept nodes keep their values.
  uint32_t kept = 0;
  for (uint32_t n = 0; n < h.node_count(); ++n) {
    if (!map[n].valid()) continue;
    ++kept;
    for (int k = 0; k < 3; ++k) ASSERT_EQ(r.position[3 * map[n].value + k], h.position[3 * n + k]);
  }
  EXPECT_EQ(kept, h.leaf_count + P);
  // The new nodes' bounds (computed from their children's stored ones) enclose every leaf
  // below them and are no tighter than compute_bounds' (nor much looser).
  Hierarchy exact = r;
  compute_bounds(exact, mesh);
  for (uint32_t n = 0; n < r.node_count(); ++n) {
    ASSERT_GE(r.error_bound[n], exact.error_bound[n] * (1 - 1e-6f)) << "node " << n;
    ASSERT_LE(r.error_bound[n], 2 * exact.error_bound[n] + 1e-30f) << "node " << n;
    ASSERT_LE(exact.cone[4 * n + 3] - r.cone[4 * n + 3], 1e-3f) << "node " << n << ": a cone tighter than exact";
  }
  for (uint32_t v = 0; v < r.leaf_count; ++v) {
    const float* l = &mesh.positions[3 * size_t(v)];
    for (NodeId a = r.parent[v]; a.valid(); a = r.parent[a.value]) {
      const float* p = &r.position[3 * size_t(a.value)];
      const float* c = &r.sphere[4 * size_t(a.value)];
      auto d = [&](const float* x) {
        return std::sqrt((l[0] - x[0]) * (l[0] - x[0]) + (l[1] - x[1]) * (l[1] - x[1]) + (l[2] - x[2]) * (l[2] - x[2]));
      };
      ASSERT_LE(d(p), r.error_bound[a.value] * (1 + 1e-5f)) << "leaf " << v << " under node " << a.value;
      ASSERT_LE(d(c), c[3] * (1 + 1e-5f)) << "leaf " << v << " outside node " << a.value << "'s sphere";
    }
  }
}

TEST(RebuildAboveCut, CowKeepsFinerCutsAndEndsInOneRoot) {
  Mesh mesh = import_mesh(data_path("cow.obj"));
  Hierarchy h = build_hierarchy(mesh);
  expect_rebuild_keeps_finer_cuts(mesh, h, position_for_face_count(h, 1000));
  expect_rebuild_keeps_finer_cuts(mesh, h, 0);
}

TEST(RebuildAboveCut, TexturedModelAndEditedOrder) {
  Mesh mesh = import_mesh(data_path("spot.obj"));
  Hierarchy h = build_hierarchy(mesh);
  EditSession s(mesh, h);
  const uint32_t at = s.resolve(LodTarget::faces(3000));
  s.set_position(at);
  float c[3] = {mesh.positions[0], mesh.positions[1], mesh.positions[2]};
  s.preserve(s.select_sphere(c, 0.2f, SelectMode::kPatches), at, LodTarget::faces(800));
  expect_rebuild_keeps_finer_cuts(mesh, s.hierarchy(), s.position());
}

}  // namespace
}  // namespace semisimp::test
