// Size and speed figures of the layouts on synthetic assets, printed in one fixed format
// per line (they diff cleanly between runs), with loose regression bounds. The numbers on
// real models are the lead's to measure; docs/format.md records these.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>

#include "lodh_file.h"
#include "semisimp/format.h"
#include "synthetic.h"

namespace semisimp::format::test {
namespace {

double cpu_seconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + double(t.tv_nsec) * 1e-9;
}

/// Bits per input vertex of the whole file; prints the per-section split too.
double bits_per_vertex(const char* name, const Asset& a, const EncodeOptions& o) {
  std::vector<uint8_t> f;
  EXPECT_TRUE(encode(a, o, &f).ok());
  const double L = a.hierarchy.leaf_count;
  std::printf("[size] %-34s %9zu bytes %7.2f bits/vertex:", name, f.size(), double(f.size()) * 8 / L);
  for (const RawSection& s : split_file(f).sections) {
    char t[5] = {0};
    std::memcpy(t, &s.type, 4);
    if (s.bytes.size() * 8 / L >= 0.05) std::printf(" %s %.1f", t, double(s.bytes.size()) * 8 / L);
  }
  std::printf("\n");
  return double(f.size()) * 8 / L;
}

/// The "positions + connectivity + hierarchy + per-node errors" asset of the issue: no
/// attributes, extras or quadrics, and spheres/cones that cost nothing.
Asset bare(SyntheticOptions so) {
  so.attributes = 0;
  so.seam = false;
  so.extras = false;
  so.quadrics = false;
  Asset a = make_synthetic(so);
  Hierarchy& h = a.hierarchy;
  for (uint32_t n = 0; n < h.node_count; ++n) {
    for (int k = 0; k < 3; ++k) h.spheres[4 * n + k] = h.positions[3 * n + k];
    h.spheres[4 * n + 3] = 0;
    h.cones[4 * n] = 0;
    h.cones[4 * n + 1] = 0;
    h.cones[4 * n + 2] = 1;
    h.cones[4 * n + 3] = -1;
  }
  return a;
}

TEST(Size, BitsPerVertexOnSyntheticGrids) {
  for (bool greedy : {false, true}) {
    SyntheticOptions so;
    so.nx = so.ny = 128;
    so.greedy_ids = greedy;
    const char* numbering = greedy ? "greedy ids" : "coherent ids";
    std::printf("[size] 128x128 grid, %u vertices, %s\n", 128u * 128u, numbering);
    EncodeOptions q, e, f;
    e.quantize = false;
    f.layout = Layout::kFlat;
    const double b = bits_per_vertex("bare (issue's metric), quantized", bare(so), q);
    EncodeOptions r = q;
    r.renumber = true;  // 2.0 streaming ids
    const double br = bits_per_vertex("bare, quantized, renumbered", bare(so), r);
    EXPECT_LT(br, b);
    SyntheticOptions core = so;
    core.attributes = 0;
    core.seam = false;
    core.extras = false;
    core.quadrics = false;
    const double c = bits_per_vertex("+ spheres + cones, quantized", make_synthetic(core), q);
    SyntheticOptions full = so;
    full.extras = false;
    full.quadrics = false;
    const double fq = bits_per_vertex("+ all attributes, quantized", make_synthetic(full), q);
    const double fe = bits_per_vertex("+ all attributes, exact", make_synthetic(full), e);
    const double ff = bits_per_vertex("+ all attributes, flat", make_synthetic(full), f);
    // Loose regression bounds (measured: see docs/format.md).
    EXPECT_LT(b, greedy ? 150 : 100);
    EXPECT_LT(b, c);
    EXPECT_LT(c, fq);
    EXPECT_LT(fq, fe);
    EXPECT_LT(fe * 2, ff);
  }
}

TEST(Size, DecodeThroughput) {
  SyntheticOptions so;
  so.nx = so.ny = 128;
  so.extras = false;
  so.quadrics = false;
  const Asset a = make_synthetic(so);
  EncodeOptions flat;
  flat.layout = Layout::kFlat;
  std::vector<uint8_t> flat_file;
  ASSERT_TRUE(encode(a, flat, &flat_file).ok());
  const double output_mb = double(flat_file.size()) / 1e6;  // the decoded arrays' size
  for (int mode = 0; mode < 3; ++mode) {
    EncodeOptions o;
    o.quantize = mode == 0;
    if (mode == 2) o.layout = Layout::kFlat;
    std::vector<uint8_t> file;
    ASSERT_TRUE(encode(a, o, &file).ok());
    double best = 1e9;
    for (int i = 0; i < 5; ++i) {
      const double t0 = cpu_seconds();
      StatusOr<Asset> d = decode(file.data(), file.size());
      best = std::min(best, cpu_seconds() - t0);
      ASSERT_TRUE(d.ok());
    }
    double view = 1e9;
    if (mode == 2)
      for (int i = 0; i < 5; ++i) {
        const double t0 = cpu_seconds();
        StatusOr<View> v = View::open(file.data(), file.size());
        view = std::min(view, cpu_seconds() - t0);
        ASSERT_TRUE(v.ok());
      }
    const char* names[3] = {"packed quantized", "packed exact", "flat"};
    std::printf("[speed] decode %-17s %8.2f MB output in %7.2f ms CPU: %7.0f MB/s", names[mode], output_mb, best * 1e3,
                output_mb / best);
    if (mode == 2) std::printf("; View::open (validates in place) %.2f ms", view * 1e3);
    std::printf("\n");
  }
}

}  // namespace
}  // namespace semisimp::format::test
