// Rebuilding the hierarchy above a cut (hierarchy_graft.cpp): the grafted hierarchy is
// valid, keeps every cut up to the position bit for bit, and runs to one root per component.
#include <gtest/gtest.h>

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
