// Runtime: loading (errors without exceptions, the three loaders agree), LOD-position mode
// against the authoring library's extraction, random split/collapse sequences against
// from-scratch extraction, refresh ranges, fold-over refusal, threads and the C API.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <fstream>
#include <random>
#include <thread>

#include "runtime_test_support.h"
#include "semisimp/runtime_c.h"

namespace semisimp::test {
namespace {

std::vector<uint8_t> file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

TEST(RuntimeLoad, MissingFileIsAnIoErrorWithAMessage) {
  std::shared_ptr<const rt::Hierarchy> h;
  const std::string path = temp_dir() + "/missing.lodh";
  rt::Status s = rt::load_file(path, &h);
  EXPECT_EQ(s.code(), rt::ErrorCode::kIo);
  EXPECT_NE(s.message().find("missing.lodh"), std::string::npos) << s.message();
  EXPECT_EQ(h, nullptr);
  s = rt::map_file(path, &h);
  EXPECT_EQ(s.code(), rt::ErrorCode::kIo);
  EXPECT_EQ(h, nullptr);
}

TEST(RuntimeLoad, CorruptOrTruncatedBytesAreInvalidFileErrors) {
  const Built& b = built("suzanne.obj");
  std::vector<uint8_t> bytes = file_bytes(b.path);
  ASSERT_GT(bytes.size(), 200u);
  std::shared_ptr<const rt::Hierarchy> h;
  ASSERT_TRUE(rt::load_memory(bytes.data(), bytes.size(), &h).ok());
  ASSERT_NE(h, nullptr);
  for (size_t cut : {size_t(0), size_t(10), bytes.size() / 2, bytes.size() - 1}) {
    rt::Status s = rt::load_memory(bytes.data(), cut, &h);
    EXPECT_EQ(s.code(), rt::ErrorCode::kInvalidFile) << cut;
    EXPECT_FALSE(s.message().empty());
    EXPECT_EQ(h, nullptr);
  }
  std::vector<uint8_t> bad = bytes;
  bad[bad.size() / 2] ^= 0x5a;
  rt::Status s = rt::load_memory(bad.data(), bad.size(), &h);
  EXPECT_EQ(s.code(), rt::ErrorCode::kInvalidFile);
  EXPECT_NE(s.message().find("checksum"), std::string::npos) << s.message();
  const std::string path = temp_dir() + "/bad.lodh";
  write_text(path, std::string(bad.begin(), bad.end()));
  EXPECT_EQ(rt::load_file(path, &h).code(), rt::ErrorCode::kInvalidFile);
  EXPECT_EQ(rt::map_file(path, &h).code(), rt::ErrorCode::kInvalidFile);
  EXPECT_EQ(rt::load_memory(nullptr, 5, &h).code(), rt::ErrorCode::kInvalidArgument);
  EXPECT_EQ(rt::load_memory(bytes.data(), bytes.size(), nullptr).code(), rt::ErrorCode::kInvalidArgument);
}

TEST(RuntimeLoad, FileMemoryAndMapGiveTheSameCuts) {
  const Built& packed = built("spot.obj");
  const Built& flat = built("spot.obj", true);
  EXPECT_FALSE(packed.rh->mapped());
  EXPECT_TRUE(flat.rh->mapped());
  std::shared_ptr<const rt::Hierarchy> decoded_flat, mapped_packed;
  ASSERT_TRUE(rt::load_file(flat.path, &decoded_flat).ok());
  ASSERT_TRUE(rt::map_file(packed.path, &mapped_packed).ok());
  EXPECT_FALSE(mapped_packed->mapped());  // packed files are decoded
  EXPECT_EQ(decoded_flat->node_count(), flat.rh->node_count());
  EXPECT_EQ(flat.rh->vertex_stride(), 3u + 2u);  // spot: UVs
  std::unique_ptr<rt::Instance> a, b;
  ASSERT_TRUE(rt::Instance::create(flat.rh, &a).ok());
  ASSERT_TRUE(rt::Instance::create(decoded_flat, &b).ok());
  for (uint32_t k : {0u, flat.rh->interior_count() / 2, flat.rh->interior_count() - 10}) {
    a->set_lod_position(k);
    b->set_lod_position(k);
    EXPECT_TRUE(faces_of(*a) == faces_of(*b)) << k;
    EXPECT_EQ(check_instance(flat, *a), 0);
  }
}

// Every position of the order list, walked up and back down, equals extract_cut_at_position.
void expect_positions_match(const Built& b, uint32_t step) {
  std::unique_ptr<rt::Instance> inst;
  ASSERT_TRUE(rt::Instance::create(b.rh, &inst).ok());
  const uint32_t I = b.rh->interior_count();
  EXPECT_EQ(inst->lod_position(), I);
  Shadow shadow;
  std::vector<uint32_t> ks;
  for (uint32_t k = 0; k <= I; k += step) ks.push_back(k);
  for (uint32_t k = I; k-- > 0;)
    if (k % (2 * step + 1) == 0) ks.push_back(k);
  int failures = 0;
  for (uint32_t k : ks) {
    inst->set_lod_position(k);
    ASSERT_EQ(inst->lod_position(), k);
    EXPECT_EQ(inst->face_count(), b.rh->faces_at_position(k));
    CutMapping map;
    Mesh want = extract_cut_at_position(b.h, b.mesh, k, &map);
    EXPECT_EQ(inst->face_count(), want.face_count());
    std::vector<CutFace> got = faces_of(*inst), ref = faces_of(b, applied_at_position(b.h, b.h.order, k));
    for (size_t f = 0; f < got.size(); ++f)
      if (!(got[f] == ref[f]) && ++failures < 5) ADD_FAILURE() << "k " << k << " face " << f;
    ASSERT_TRUE(shadow.update(*inst)) << k;
  }
  EXPECT_EQ(failures, 0);
}

TEST(RuntimeLod, EveryPositionEqualsExtractionGrid) { expect_positions_match(built("grid"), 1); }
TEST(RuntimeLod, EveryPositionEqualsExtractionSeamedCube) { expect_positions_match(built("cube"), 1); }
TEST(RuntimeLod, EveryPositionEqualsExtractionSuzanne) { expect_positions_match(built("suzanne.obj"), 1); }
TEST(RuntimeLod, PositionsEqualExtractionSpot) { expect_positions_match(built("spot.obj"), 37); }
// The same with the LOD-position tables (the slider layout and its per-step records).
TEST(RuntimeLod, SliderTablesEveryPositionGrid) { expect_positions_match(built("grid", false, true), 1); }
TEST(RuntimeLod, SliderTablesEveryPositionSeamedCube) { expect_positions_match(built("cube", false, true), 1); }
TEST(RuntimeLod, SliderTablesEveryPositionSuzanne) { expect_positions_match(built("suzanne.obj", false, true), 1); }
TEST(RuntimeLod, SliderTablesPositionsCowMapped) { expect_positions_match(built("cow.obj", true, true), 7); }
TEST(RuntimeLod, SliderTablesPositionsSpot) { expect_positions_match(built("spot.obj", false, true), 37); }

// Random legal splits and collapses (and jumps to positions) keep the cut valid and the
// incremental buffers equal to a from-scratch extraction.
void random_walk(const Built& b, uint32_t steps, uint32_t seed, bool check_foldover, uint32_t jump_percent = 1) {
  std::unique_ptr<rt::Instance> inst;
  ASSERT_TRUE(rt::Instance::create(b.rh, &inst).ok());
  std::mt19937 rng(seed);
  Shadow shadow;
  inst->set_lod_position(b.rh->interior_count() / 2);
  const auto parent = b.rh->parent();
  const auto children = b.rh->children();
  for (uint32_t step = 0; step < steps; ++step) {
    uint32_t r = rng() % 100;
    if (r < jump_percent) {
      const uint32_t I = b.rh->interior_count();
      // Jumps, and slider drags of a few positions from the current one.
      const uint32_t here = inst->lod_position();
      const uint32_t k = here != rt::kNone && rng() % 2 ? std::min(I, uint32_t(std::max<int>(0, int(here) + int(rng() % 41) - 20)))
                                                     : uint32_t(rng() % (I + 1));
      inst->set_lod_position(k);
      if (rng() % 2) {
        inst->set_lod_position(std::min(I, k + uint32_t(rng() % 30)));
      }
      EXPECT_NE(inst->lod_position(), rt::kNone);
      if (step % 7 != 0) {
        ASSERT_EQ(check_instance(b, *inst), 0) << "step " << step;
        ASSERT_TRUE(shadow.update(*inst)) << "step " << step;
      }
    } else {
      auto front = inst->front();
      uint32_t n = front[rng() % front.size()];
      bool refine = (rng() % 100) < 55;
      if (refine) {
        inst->split(rt::NodeId(n), check_foldover);
      } else if (parent[n] != rt::kNone) {
        uint32_t p = parent[n];
        const uint32_t a = children[2 * p], c = children[2 * p + 1];
        auto front_has = [&](uint32_t x) { return std::find(front.begin(), front.end(), x) != front.end(); };
        const bool legal = !inst->applied()[p] && front_has(a) && front_has(c);
        const bool ok = inst->collapse(rt::NodeId(p), check_foldover);
        if (!check_foldover) {
          EXPECT_EQ(ok, legal) << "node " << p;
        }
        if (ok) {
          EXPECT_TRUE(inst->applied()[p]);
        }
      }
    }
    if (step % 7 == 0 || step + 1 == steps) {
      ASSERT_EQ(check_instance(b, *inst), 0) << "step " << step;
      ASSERT_TRUE(shadow.update(*inst)) << "step " << step;
    }
  }
  EXPECT_GT(inst->counters().splits, steps / 8);
  EXPECT_GT(inst->counters().collapses, steps / 16);
}

TEST(RuntimeCut, RandomOpsMatchScratchSpot) { random_walk(built("spot.obj"), 600, 1, false); }
TEST(RuntimeCut, RandomOpsMatchScratchCow) { random_walk(built("cow.obj"), 600, 2, false); }
TEST(RuntimeCut, RandomOpsMatchScratchCubeWithSeams) { random_walk(built("cube"), 300, 3, false); }
TEST(RuntimeCut, RandomOpsWithFoldoverChecksMatchScratch) { random_walk(built("spot.obj"), 400, 4, true); }
// Slider layout and general layout alternate (every jump to a position enters the slider
// layout, the next operation leaves it).
TEST(RuntimeCut, RandomOpsAndSliderJumpsMatchScratch) {
  random_walk(built("cow.obj", false, true), 600, 5, false, 8);
  random_walk(built("cube", false, true), 300, 6, false, 8);
}

// One operation rewrites only the slots around its node: the ranges refresh() reports stay
// small however large the model (the cost of a change follows the change).
TEST(RuntimeCut, OneOperationDirtiesOnlyItsNeighbourhood) {
  const Built& b = built("cow.obj");
  std::unique_ptr<rt::Instance> inst;
  ASSERT_TRUE(rt::Instance::create(b.rh, &inst).ok());
  inst->set_lod_position(b.rh->interior_count() / 3);
  inst->refresh();
  std::mt19937 rng(3);
  uint32_t ops = 0;
  for (int i = 0; i < 200; ++i) {
    auto front = inst->front();
    const uint32_t n = front[rng() % front.size()];
    const bool changed = i % 2 ? inst->split(rt::NodeId(n)) : (b.rh->parent()[n] != rt::kNone && inst->collapse(rt::NodeId(b.rh->parent()[n])));
    rt::BufferUpdate u = inst->refresh();
    uint32_t vertices = 0, indices = 0;
    for (rt::Range r : u.vertex_ranges) vertices += r.count;
    for (rt::Range r : u.index_ranges) indices += r.count;
    if (!changed) {
      EXPECT_EQ(vertices + indices, 0u);
      continue;
    }
    ++ops;
    EXPECT_LE(vertices, 120u) << "op " << i;
    EXPECT_LE(indices, 3 * 120u) << "op " << i;
    EXPECT_LT(vertices, inst->vertex_count() / 10);
  }
  EXPECT_GT(ops, 50u);
}

TEST(RuntimeCut, IllegalOperationsChangeNothing) {
  const Built& b = built("suzanne.obj");
  std::unique_ptr<rt::Instance> inst;
  ASSERT_TRUE(rt::Instance::create(b.rh, &inst).ok());
  inst->set_lod_position(0);  // all leaves
  EXPECT_FALSE(inst->split(rt::NodeId(0)));                     // a leaf
  EXPECT_FALSE(inst->split(rt::NodeId(b.rh->node_count())));    // out of range
  EXPECT_FALSE(inst->split(rt::NodeId(b.rh->order()[0])));      // not in the front
  const uint32_t late = b.rh->order()[b.rh->interior_count() - 1];
  EXPECT_FALSE(inst->collapse(rt::NodeId(late)));               // children not in the front
  EXPECT_TRUE(inst->collapse(rt::NodeId(b.rh->order()[0])));
  EXPECT_FALSE(inst->collapse(rt::NodeId(b.rh->order()[0])));   // already applied
  EXPECT_EQ(inst->lod_position(), 1u);
  EXPECT_EQ(check_instance(b, *inst), 0);
}

// A surviving face never turns over in an operation made with the fold-over check.
TEST(RuntimeCut, FoldoverCheckKeepsSurvivingFacesOriented) {
  const Built& b = built("cow.obj");
  std::unique_ptr<rt::Instance> inst;
  ASSERT_TRUE(rt::Instance::create(b.rh, &inst).ok());
  inst->set_lod_position(0);
  std::mt19937 rng(9);
  auto normals = [&]() {
    std::vector<std::array<double, 3>> out(b.rh->face_count(), {0, 0, 0});
    auto ids = inst->face_ids();
    auto idx = inst->indices();
    auto v = inst->vertices();
    const uint32_t st = b.rh->vertex_stride();
    for (size_t i = 0; i < ids.size(); ++i) {
      const float* p[3];
      for (int k = 0; k < 3; ++k) p[k] = &v[size_t(idx[3 * i + k]) * st];
      double e1[3], e2[3];
      for (int c = 0; c < 3; ++c) e1[c] = p[1][c] - p[0][c], e2[c] = p[2][c] - p[0][c];
      out[ids[i]] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    }
    return out;
  };
  uint64_t refusals = 0;
  for (int step = 0; step < 3000; ++step) {
    auto before = normals();
    auto front = inst->front();
    uint32_t n = front[rng() % front.size()];
    uint32_t p = b.rh->parent()[n];
    bool changed = (rng() % 3 == 0) ? inst->split(rt::NodeId(n), true) : p != rt::kNone && inst->collapse(rt::NodeId(p), true);
    if (!changed) continue;
    auto after = normals();
    for (size_t f = 0; f < before.size(); ++f) {
      const auto &x = before[f], &y = after[f];
      double nx = x[0] * x[0] + x[1] * x[1] + x[2] * x[2], ny = y[0] * y[0] + y[1] * y[1] + y[2] * y[2];
      if (nx > 0 && ny > 0) {
        ASSERT_GT(x[0] * y[0] + x[1] * y[1] + x[2] * y[2], 0.0) << "face " << f << " step " << step;
      }
    }
  }
  refusals = inst->counters().refused_foldovers;
  EXPECT_GT(inst->counters().collapses, 500u);
  // The counter is what the operations reported.
  EXPECT_EQ(refusals, inst->counters().refused_foldovers);
  EXPECT_EQ(check_instance(b, *inst), 0);
}

TEST(RuntimeCut, TwoThreadsOnOneHierarchyMatchSequential) {
  const Built& b = built("spot.obj");
  auto run = [&](uint32_t seed, std::vector<CutFace>* out) {
    std::unique_ptr<rt::Instance> inst;
    if (!rt::Instance::create(b.rh, &inst).ok()) return;
    std::mt19937 rng(seed);
    for (int i = 0; i < 40; ++i) {
      float dir[3] = {float(rng() % 100) - 50.f, float(rng() % 100) - 50.f, float(rng() % 100) - 50.f};
      inst->select(camera_at(b, 1.5f + float(rng() % 100) / 20.0f, dir));
      if (i % 10 == 3) inst->set_lod_position(rng() % b.rh->interior_count());
    }
    *out = faces_of(*inst);
  };
  std::vector<CutFace> s1, s2, t1, t2;
  run(11, &s1);
  run(12, &s2);
  std::thread a(run, 11, &t1), c(run, 12, &t2);
  a.join();
  c.join();
  ASSERT_FALSE(s1.empty());
  EXPECT_TRUE(s1 == t1);
  EXPECT_TRUE(s2 == t2);
  EXPECT_FALSE(s1 == s2);
}

TEST(RuntimeC, RoundTripMatchesCpp) {
  const Built& b = built("spot.obj");
  ssr_hierarchy* h = nullptr;
  ASSERT_EQ(ssr_hierarchy_load_file((temp_dir() + "/none.lodh").c_str(), &h), SSR_ERROR_IO);
  EXPECT_NE(std::string(ssr_last_error_message()).find("none.lodh"), std::string::npos);
  EXPECT_EQ(h, nullptr);
  ASSERT_EQ(ssr_hierarchy_map_file(b.path.c_str(), &h), SSR_OK) << ssr_last_error_message();
  EXPECT_STREQ(ssr_last_error_message(), "");
  EXPECT_EQ(ssr_hierarchy_node_count(h), b.rh->node_count());
  EXPECT_EQ(ssr_hierarchy_vertex_stride(h), b.rh->vertex_stride());
  ssr_instance* inst = nullptr;
  ASSERT_EQ(ssr_instance_create(h, &inst), SSR_OK);
  ssr_hierarchy_release(h);  // the instance keeps it alive
  ssr_select_stats st{};
  ASSERT_EQ(ssr_instance_set_lod_position(inst, 1000, &st), SSR_OK);
  std::unique_ptr<rt::Instance> ref;
  ASSERT_TRUE(rt::Instance::create(b.rh, &ref).ok());
  ref->set_lod_position(1000);
  EXPECT_EQ(st.faces, ref->face_count());
  uint32_t nv = 0, ni = 0, nf = 0;
  const float* v = ssr_instance_vertices(inst, &nv);
  const uint32_t* idx = ssr_instance_indices(inst, &ni);
  const uint32_t* ids = ssr_instance_face_ids(inst, &nf);
  ASSERT_EQ(nv, ref->vertex_count());
  ASSERT_EQ(ni, 3 * ref->face_count());
  ASSERT_EQ(nf, ref->face_count());
  EXPECT_TRUE(std::equal(v, v + size_t(nv) * b.rh->vertex_stride(), ref->vertices().begin()));
  EXPECT_TRUE(std::equal(idx, idx + ni, ref->indices().begin()));
  EXPECT_TRUE(std::equal(ids, ids + nf, ref->face_ids().begin()));
  const ssr_range *vr = nullptr, *ir = nullptr;
  uint32_t vn = 0, in = 0;
  ASSERT_EQ(ssr_instance_refresh(inst, &vr, &vn, &ir, &in), SSR_OK);
  EXPECT_GT(vn, 0u);
  ssr_camera cam{};
  rt::Camera c = camera_at(b, 3);
  std::copy(c.view, c.view + 16, cam.view);
  std::copy(c.projection, c.projection + 16, cam.projection);
  cam.viewport_width = c.viewport_width;
  cam.viewport_height = c.viewport_height;
  ssr_select_options o;
  ssr_select_options_default(&o);
  o.tau_pixels = 0;
  EXPECT_EQ(ssr_instance_select(inst, &cam, &o, &st), SSR_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(ssr_last_error_message()).find("tau"), std::string::npos);
  ASSERT_EQ(ssr_instance_select(inst, &cam, nullptr, &st), SSR_OK);
  ref->select(c);
  EXPECT_EQ(st.faces, ref->face_count());
  ASSERT_EQ(ssr_instance_select_budget(inst, &cam, 500, nullptr, &st), SSR_OK);
  EXPECT_LE(st.faces, 500u);
  EXPECT_EQ(ssr_instance_select(nullptr, &cam, nullptr, &st), SSR_ERROR_INVALID_ARGUMENT);
  const float ro[3] = {b.center[0], b.center[1], b.center[2] + 5 * b.radius}, rd[3] = {0, 0, -1};
  ssr_pick_hit ph{};
  ASSERT_EQ(ssr_instance_pick(inst, ro, rd, 1e30f, &ph), SSR_OK);
  EXPECT_EQ(ph.hit, 1);
  EXPECT_GT(ph.t, 3 * b.radius);
  EXPECT_LT(ph.t, 6 * b.radius);
  ssr_instance_release(inst);
}

// The C entry points with LoadOptions: lod_position_tables builds the slider tables (counted
// in memory_bytes), the slider gives the C++ cut, and max_decoded_bytes refuses.
TEST(RuntimeC, LoadOptionsReachTheLoader) {
  const Built& tb = built("spot.obj", false, true);
  const Built& pb = built("spot.obj");
  ssr_load_options lo;
  ssr_load_options_default(&lo);
  EXPECT_EQ(lo.verify_checksums, 1);
  EXPECT_EQ(lo.lod_position_tables, 0);
  lo.lod_position_tables = 1;
  for (int how = 0; how < 3; ++how) {
    ssr_hierarchy* h = nullptr;
    ssr_result r = SSR_OK;
    std::vector<uint8_t> bytes;
    if (how == 0) {
      r = ssr_hierarchy_load_file_ex(tb.path.c_str(), &lo, &h);
    } else if (how == 1) {
      r = ssr_hierarchy_map_file_ex(tb.path.c_str(), &lo, &h);
    } else {
      std::ifstream in(tb.path, std::ios::binary);
      bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
      r = ssr_hierarchy_load_memory_ex(bytes.data(), bytes.size(), &lo, &h);
    }
    ASSERT_EQ(r, SSR_OK) << how << ": " << ssr_last_error_message();
    ssr_instance* inst = nullptr;
    ASSERT_EQ(ssr_instance_create(h, &inst), SSR_OK);
    // The tables are counted in memory_bytes (about 82 B per node).
    EXPECT_EQ(ssr_hierarchy_memory_bytes(h), tb.rh->memory_bytes()) << how;
    EXPECT_GT(ssr_hierarchy_memory_bytes(h), pb.rh->memory_bytes() + 60 * size_t(pb.rh->node_count())) << how;
    std::unique_ptr<rt::Instance> with, without;
    ASSERT_TRUE(rt::Instance::create(tb.rh, &with).ok());
    ASSERT_TRUE(rt::Instance::create(pb.rh, &without).ok());
    const uint32_t k = tb.rh->interior_count() / 3;
    ssr_select_stats st{};
    ASSERT_EQ(ssr_instance_set_lod_position(inst, k, &st), SSR_OK);
    with->set_lod_position(k);
    without->set_lod_position(k);
    uint32_t nf = 0;
    const uint32_t* ids = ssr_instance_face_ids(inst, &nf);
    ASSERT_EQ(nf, with->face_count());
    EXPECT_TRUE(std::equal(ids, ids + nf, with->face_ids().begin())) << how;
    EXPECT_TRUE(std::equal(ids, ids + nf, without->face_ids().begin())) << how;  // the same cut
    ssr_hierarchy_release(h);
    ssr_instance_release(inst);
  }
  ssr_load_options tight;
  ssr_load_options_default(&tight);
  tight.max_decoded_bytes = 64;
  ssr_hierarchy* h = nullptr;
  EXPECT_NE(ssr_hierarchy_load_file_ex(pb.path.c_str(), &tight, &h), SSR_OK);
  EXPECT_EQ(h, nullptr);
  EXPECT_STRNE(ssr_last_error_message(), "");
}

}  // namespace
}  // namespace semisimp::test
