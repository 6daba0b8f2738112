// BuildOptions::placement = kEndpoint (half-edge collapses): every interior node sits exactly
// on one child's position, the hierarchy is valid, and a compact .lodh (LodhWriteOptions::
// compact) of it reads back valid and smaller than the optimal-placement file. And the paired
// placement the builder's queue uses (detail::place2) gives detail::place's bits per lane.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "semisimp/authoring.h"
#include "../../authoring/src/quadric.h"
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

// place2 computes two placements in the two lanes of SSE2 registers, choosing between the
// solve and the segment fallback, and between optimum and endpoints, by lane masks. Every
// lane must give the bits of place() (or hierarchies would depend on which edges the queue
// happened to pair), whatever mix of cases the two lanes hold: well-conditioned quadrics
// (solve), planes and lines of minimisers (segment), a far optimum, a zero-length edge,
// endpoints that win, NaN-free and huge coordinates, and a grid too fine for the fast rounding.
TEST(Placement, PairedPlacementMatchesPlaceBitForBit) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  auto bits = [](double x) {
    uint64_t b;
    std::memcpy(&b, &x, 8);
    return b;
  };
  struct Case {
    detail::Quadric q;
    double u[3], v[3];
  };
  auto make = [&](int trial) {
    Case c;
    const int planes = 1 + trial % 5;  // 1 and 2 planes: singular, the segment decides
    const double scale = std::ldexp(1.0, trial % 24 - 12);
    for (int k = 0; k < planes; ++k) {
      double n[3] = {unit(rng), unit(rng), unit(rng)};
      if (trial % 7 == 0 && k > 0) n[0] = 1, n[1] = n[2] = 1e-9 * unit(rng);  // nearly parallel
      double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      for (double& x : n) x /= l;
      c.q += detail::Quadric::plane(n, scale * unit(rng), std::ldexp(1.0 + unit(rng), trial % 30 - 15));
    }
    for (int k = 0; k < 3; ++k) {
      c.u[k] = scale * 3 * unit(rng);
      c.v[k] = trial % 11 == 0 ? c.u[k] : c.u[k] + scale * std::ldexp(unit(rng), -(trial % 20));
    }
    if (trial % 13 == 0)  // the optimum far off the edge: the segment is taken instead
      for (int k = 0; k < 3; ++k) c.v[k] = c.u[k] + 1e-6 * scale * unit(rng);
    return c;
  };
  uint32_t solved = 0, segment = 0, endpoint = 0;
  for (double step : {std::ldexp(1.0, -36), std::ldexp(1.0, -8), std::ldexp(1.0, -1060)}) {
    const detail::Grid grid(step);
    for (int trial = 0; trial < 4000; ++trial) {
      const Case a = make(trial), b = make(trial * 7 + 3);
      double want_a[3], want_b[3], got_a[3], got_b[3], ea, eb;
      const double wa = detail::place(a.q, a.u, a.v, want_a, grid);
      const double wb = detail::place(b.q, b.u, b.v, want_b, grid);
      detail::place2(a.q, a.u, a.v, b.q, b.u, b.v, got_a, got_b, &ea, &eb, grid);
      ASSERT_EQ(bits(ea), bits(wa)) << "trial " << trial << " step " << step;
      ASSERT_EQ(bits(eb), bits(wb)) << "trial " << trial << " step " << step;
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(bits(got_a[k]), bits(want_a[k])) << "trial " << trial << " coordinate " << k;
        ASSERT_EQ(bits(got_b[k]), bits(want_b[k])) << "trial " << trial << " coordinate " << k;
      }
      double x[3];
      const bool on_end = std::memcmp(want_a, a.u, 24) == 0 || std::memcmp(want_a, a.v, 24) == 0;
      endpoint += on_end;
      if (!on_end) (a.q.solve(x, 1e-7) ? solved : segment)++;
    }
  }
  // Each way of choosing was exercised, not only one.
  EXPECT_GT(solved, 500u);
  EXPECT_GT(segment, 500u);
  EXPECT_GT(endpoint, 500u);
}

}  // namespace
}  // namespace semisimp::test
