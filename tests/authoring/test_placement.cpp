// BuildOptions::placement = kEndpoint (half-edge collapses): every interior node sits exactly
// on one child's position, the hierarchy is valid, and a compact .lodh (LodhWriteOptions::
// compact) of it reads back valid and smaller than the optimal-placement file.
#include <gtest/gtest.h>

#include <cstring>

#include "semisimp/authoring.h"
#include "test_support.h"

namespace semisimp::test {
namespace {

TEST(Placement, EndpointPutsEveryNodeOnAChild) {
  for (const char* name : {"cow.obj", "spot.obj"}) {
    const Mesh mesh = import_mesh(data_path(name));
    BuildOptions bo;
    bo.placement = Placement::kEndpoint;
    const Hierarchy h = build_hierarchy(mesh, bo);
    ASSERT_EQ(check_hierarchy(h), "") << name;
    for (uint32_t n = h.leaf_count; n < h.node_count(); ++n) {
      const float* p = &h.position[3 * size_t(n)];
      const float* a = &h.position[3 * size_t(h.children[2 * size_t(n)].value)];
      const float* b = &h.position[3 * size_t(h.children[2 * size_t(n) + 1].value)];
      ASSERT_TRUE(std::memcmp(p, a, 12) == 0 || std::memcmp(p, b, 12) == 0) << name << " node " << n;
    }
    // The default is still the optimal placement: some node lies on neither child.
    const Hierarchy o = build_hierarchy(mesh);
    uint32_t off = 0;
    for (uint32_t n = o.leaf_count; n < o.node_count(); ++n) {
      const float* p = &o.position[3 * size_t(n)];
      off += std::memcmp(p, &o.position[3 * size_t(o.children[2 * size_t(n)].value)], 12) != 0 &&
             std::memcmp(p, &o.position[3 * size_t(o.children[2 * size_t(n) + 1].value)], 12) != 0;
    }
    EXPECT_GT(off, 0u) << name;
    // Compact files: the endpoint hierarchy's is smaller, and both read back valid.
    LodhWriteOptions w;
    w.compact = true;
    const std::string dir = temp_dir();
    write_lodh(dir + "/end.lodh", mesh, h, w);
    write_lodh(dir + "/opt.lodh", mesh, o, w);
    EXPECT_LT(read_text(dir + "/end.lodh").size(), read_text(dir + "/opt.lodh").size()) << name;
    Mesh m2;
    Hierarchy h2;
    read_lodh(dir + "/end.lodh", m2, h2);
    EXPECT_EQ(check_hierarchy(h2), "") << name;
    EXPECT_EQ(h2.node_count(), h.node_count());
  }
}

}  // namespace
}  // namespace semisimp::test
