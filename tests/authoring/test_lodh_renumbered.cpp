// read_lodh of a file written with renumbering (format 2.0 streaming ids): the authoring
// Hierarchy comes back children first, valid, with the same cuts up to the permutation.
#include <gtest/gtest.h>

#include "semisimp/authoring.h"
#include "test_support.h"

namespace semisimp::test {
namespace {

TEST(LodhRenumbered, ReadsBackAsAValidChildrenFirstHierarchyWithTheSameFaceCounts) {
  for (const char* name : {"cow.obj", "spot.obj"}) {
    Mesh mesh = import_mesh(data_path(name));
    Hierarchy h = build_hierarchy(mesh);
    std::string dir = temp_dir();
    LodhWriteOptions o;
    o.renumber = true;
    o.exact = true;
    write_lodh(dir + "/r.lodh", mesh, h, o);
    Mesh m2;
    Hierarchy h2;
    read_lodh(dir + "/r.lodh", m2, h2);
    ASSERT_EQ(check_hierarchy(h2), "") << name;
    EXPECT_EQ(h2.order, automatic_order(h2)) << name << ": the order list is the id order again";
    EXPECT_EQ(face_counts(h2, h2.order), face_counts(h, h.order)) << name;
    EXPECT_EQ(m2.face_count(), mesh.face_count());
    // The same surfaces at a few positions (exact layout: same positions up to permutation).
    for (uint32_t k : {0u, uint32_t(h.order.size() / 2), uint32_t(h.order.size() - 10)}) {
      Mesh a = extract_cut_at_position(h, mesh, k), b = extract_cut_at_position(h2, m2, k);
      ASSERT_EQ(a.face_count(), b.face_count());
      double sa = 0, sb = 0;
      for (float x : a.positions) sa += x;
      for (float x : b.positions) sb += x;
      EXPECT_NEAR(sa, sb, 1e-3 * (std::abs(sa) + 1)) << name << " position " << k;
    }
    // And it edits like any other file.
    EditSession s(m2, h2);
    s.set_position(s.resolve(LodTarget::faces(1000)));
    s.refine_locally(s.select_vertices({VertexId(0), VertexId(1)}));
    EXPECT_EQ(s.check(), "");
  }
}

}  // namespace
}  // namespace semisimp::test
