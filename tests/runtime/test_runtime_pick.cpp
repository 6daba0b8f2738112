// Runtime picking (pick.cpp): pick() and pick_many() return the hit a brute-force ray /
// triangle test over the current cut finds, at every Embree build quality, after cut
// changes, after the adaptive quality switch (PickOptions, also one ray at a time), under a
// transform (and the identity's shortcut bit for bit like the general path; a new transform
// on the same cut at the next pick, without a rebuild), for batches
// that are not multiples of the packet width, and for rays that miss or stop at t_max.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "runtime_test_support.h"

namespace semisimp::test {
namespace {

struct Brute {
  double t = std::numeric_limits<double>::infinity();
  uint32_t slot = rt::kNone;
  double margin = 0;  // smallest barycentric of the hit (how far inside its triangle)
};

// Möller–Trumbore in double for face slot f; false when the ray's line misses the plane.
bool ray_face(const rt::Instance& inst, uint32_t f, const double o[3], const double d[3], double* t, double* margin) {
  const uint32_t st = inst.hierarchy().vertex_stride();
  auto v = inst.vertices();
  auto idx = inst.indices();
  double p[3][3];
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < 3; ++i) p[k][i] = v[size_t(idx[3 * f + k]) * st + i];
  double e1[3], e2[3], s[3];
  for (int i = 0; i < 3; ++i) e1[i] = p[1][i] - p[0][i], e2[i] = p[2][i] - p[0][i], s[i] = o[i] - p[0][i];
  const double q[3] = {d[1] * e2[2] - d[2] * e2[1], d[2] * e2[0] - d[0] * e2[2], d[0] * e2[1] - d[1] * e2[0]};
  const double det = e1[0] * q[0] + e1[1] * q[1] + e1[2] * q[2];
  if (std::fabs(det) < 1e-30) return false;
  const double u = (s[0] * q[0] + s[1] * q[1] + s[2] * q[2]) / det;
  const double r[3] = {s[1] * e1[2] - s[2] * e1[1], s[2] * e1[0] - s[0] * e1[2], s[0] * e1[1] - s[1] * e1[0]};
  const double w = (d[0] * r[0] + d[1] * r[1] + d[2] * r[2]) / det;
  *t = (e2[0] * r[0] + e2[1] * r[1] + e2[2] * r[2]) / det;
  *margin = std::min({u, w, 1 - u - w});
  return true;
}

Brute brute_force(const rt::Instance& inst, const double o[3], const double d[3], double t_max) {
  Brute b;
  for (uint32_t f = 0; f < inst.face_count(); ++f) {
    double t, m;
    if (!ray_face(inst, f, o, d, &t, &m) || m < 0 || t < 0 || t > t_max || t >= b.t) continue;
    b = Brute{t, f, m};
  }
  return b;
}

// World → model space in double: the inverse of an affine column-major transform.
struct Affine {
  double inv[3][4];
  explicit Affine(const float m[16]) {
    const double a = m[0], b = m[4], c = m[8], d = m[1], e = m[5], f = m[9], g = m[2], h = m[6], i = m[10];
    const double det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
    const double r[3][3] = {{(e * i - f * h) / det, (c * h - b * i) / det, (b * f - c * e) / det},
                            {(f * g - d * i) / det, (a * i - c * g) / det, (c * d - a * f) / det},
                            {(d * h - e * g) / det, (b * g - a * h) / det, (a * e - b * d) / det}};
    for (int row = 0; row < 3; ++row) {
      for (int k = 0; k < 3; ++k) inv[row][k] = r[row][k];
      inv[row][3] = -(r[row][0] * m[12] + r[row][1] * m[13] + r[row][2] * m[14]);
    }
  }
  void point(const float x[3], double out[3]) const {
    for (int r = 0; r < 3; ++r) out[r] = inv[r][0] * x[0] + inv[r][1] * x[1] + inv[r][2] * x[2] + inv[r][3];
  }
  void vector(const float x[3], double out[3]) const {
    for (int r = 0; r < 3; ++r) out[r] = inv[r][0] * x[0] + inv[r][1] * x[1] + inv[r][2] * x[2];
  }
};

// Tallies of one comparison run: every pick is either the brute force's hit (same face,
// t to float rounding), an exact tie with it (another face at the same t, a shared edge),
// or a graze (a ray within 1e-6 of a triangle's edge, which float and double may see on
// either side); anything else fails the test at once.
struct Tally {
  uint32_t hits = 0, misses = 0, ties = 0, grazes = 0;
};

void expect_matches(const rt::Instance& inst, const Affine& to_model, const float* origins, size_t stride,
                    const float* dirs, size_t n, float t_max, const rt::PickHit* got, Tally* tally,
                    const char* what) {
  for (size_t i = 0; i < n; ++i) {
    double o[3], d[3];
    to_model.point(&origins[3 * stride * i], o);
    to_model.vector(&dirs[3 * i], d);
    const Brute b = brute_force(inst, o, d, t_max);
    const rt::PickHit& h = got[i];
    if (h.hit) {
      ASSERT_LT(h.face_slot, inst.face_count()) << what << " ray " << i;
      ASSERT_EQ(h.face, inst.face_ids()[h.face_slot]) << what << " ray " << i;
      EXPECT_LE(h.t, t_max) << what << " ray " << i;
    }
    if (h.hit && b.slot != rt::kNone && h.face_slot == b.slot) {
      ++tally->hits;
      ASSERT_NEAR(h.t, b.t, 1e-5 * (1 + b.t)) << what << " ray " << i;
      continue;
    }
    if (!h.hit && b.slot == rt::kNone) {
      ++tally->misses;
      continue;
    }
    if (h.hit) {  // another face than the brute force's (or a hit where it sees none)
      double t, m;
      ASSERT_TRUE(ray_face(inst, h.face_slot, o, d, &t, &m)) << what << " ray " << i;
      ASSERT_NEAR(h.t, t, 1e-5 * (1 + t)) << what << " ray " << i;
      if (b.slot != rt::kNone && std::fabs(t - b.t) <= 1e-5 * (1 + b.t) && m > -1e-6) {
        ++tally->ties;
        continue;
      }
      ASSERT_GT(m, -1e-6) << what << " ray " << i << ": the picked face is not under the ray";
      ASSERT_TRUE(b.slot == rt::kNone || t <= b.t + 1e-5 * (1 + b.t)) << what << " ray " << i;
      ++tally->grazes;
      continue;
    }
    ASSERT_LT(b.margin, 1e-6) << what << " ray " << i << ": missed a hit " << b.margin << " inside face " << b.slot;
    ++tally->grazes;
  }
}

// Rays of three kinds: from one eye toward random points of the model's box (the
// benchmark's incoherent rays), from random points around the model toward it, and away
// from it (misses). Directions are not normalised.
void make_rays(const Built& b, const float shift[3], size_t n, std::mt19937* rng, std::vector<float>* origins,
               std::vector<float>* dirs) {
  std::uniform_real_distribution<float> u(-1, 1);
  origins->resize(3 * n);
  dirs->resize(3 * n);
  const float eye[3] = {b.center[0] + shift[0] + 0.4f * b.radius, b.center[1] + shift[1] + 0.5f * b.radius,
                        b.center[2] + shift[2] + 2.2f * b.radius};
  for (size_t i = 0; i < n; ++i) {
    const int kind = int(i % 7 == 6 ? 2 : i % 3 == 1 ? 1 : 0);
    for (int k = 0; k < 3; ++k) {
      const float target = b.center[k] + shift[k] + 0.6f * b.radius * u(*rng);
      const float o = kind == 0 ? eye[k] : b.center[k] + shift[k] + 2.5f * b.radius * u(*rng);
      (*origins)[3 * i + k] = o;
      (*dirs)[3 * i + k] = kind == 2 ? o - (b.center[k] + shift[k]) : target - o;
    }
  }
}

constexpr float kIdentity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

// pick() and pick_many() agree bit for bit and match the brute force; `model` is the
// instance's transform, `shift` where it moves the model's centre.
void check_all(rt::Instance& inst, const Built& b, const float model[16], const float shift[3], std::mt19937* rng,
               Tally* tally, const char* what) {
  const Affine to_model(model);
  std::vector<float> origins, dirs;
  // Batch sizes around the 16-ray packet width and pick_many's 1024-ray chunk.
  for (size_t n : {size_t(1), size_t(15), size_t(17), size_t(1025)}) {
    make_rays(b, shift, n, rng, &origins, &dirs);
    std::vector<rt::PickHit> many(n), one(n);
    ASSERT_TRUE(inst.pick_many(origins.data(), 1, dirs.data(), n, 1e30f, many.data()).ok());
    for (size_t i = 0; i < n; ++i) ASSERT_TRUE(inst.pick(&origins[3 * i], &dirs[3 * i], 1e30f, &one[i]).ok());
    for (size_t i = 0; i < n; ++i) {  // the same Embree scene: bit for bit
      ASSERT_EQ(one[i].hit, many[i].hit) << what << " ray " << i;
      if (!one[i].hit) continue;
      EXPECT_EQ(one[i].face_slot, many[i].face_slot) << what << " ray " << i;
      EXPECT_EQ(one[i].t, many[i].t) << what << " ray " << i;
      EXPECT_EQ(one[i].u, many[i].u) << what << " ray " << i;
    }
    expect_matches(inst, to_model, origins.data(), 1, dirs.data(), n, 1e30f, many.data(), tally, what);
  }
  // One shared origin (origin_stride 0) and a t_max that cuts some hits off.
  make_rays(b, shift, 300, rng, &origins, &dirs);
  std::vector<rt::PickHit> many(300);
  const float t_max = 0.9f;  // directions reach the box's points at t = 1
  ASSERT_TRUE(inst.pick_many(origins.data(), 0, dirs.data(), 300, t_max, many.data()).ok());
  expect_matches(inst, to_model, origins.data(), 0, dirs.data(), 300, t_max, many.data(), tally, what);
}

TEST(RuntimePickExact, EveryQualityMatchesBruteForceAfterCutChangesUnderATransform) {
  const Built& b = built("cow.obj");
  std::mt19937 rng(5);
  // A rotation about y, a scale of 1.5 and a translation: t is kept by the model-space ray.
  const float c = std::cos(0.7f), s = std::sin(0.7f);
  const float moved[16] = {1.5f * c, 0, -1.5f * s, 0, 0, 1.5f, 0, 0, 1.5f * s, 0, 1.5f * c, 0, 3, -1, 2, 1};
  for (rt::PickQuality q : {rt::PickQuality::kLow, rt::PickQuality::kMedium, rt::PickQuality::kHigh}) {
    auto inst = make_instance(b);
    rt::PickOptions po;
    po.after_change = q;
    po.medium_after_rays_per_face = 0;
    po.high_after_rays_per_face = 0;
    po.brute_force_rays = 0;  // every ray on a scene of quality q
    ASSERT_TRUE(inst->set_pick_options(po).ok());
    Tally tally;
    const uint32_t I = b.rh->interior_count();
    for (int round = 0; round < 3; ++round) {
      inst->set_lod_position(round == 0 ? I / 2 : round == 1 ? I - 300 : I / 5);
      if (round == 2) inst->set_transform(moved);
      float shift[3] = {0, 0, 0};
      if (round == 2) {  // the model's centre in world space
        float w[3];
        for (int r = 0; r < 3; ++r)
          w[r] = moved[r] * b.center[0] + moved[4 + r] * b.center[1] + moved[8 + r] * b.center[2] + moved[12 + r];
        for (int k = 0; k < 3; ++k) shift[k] = w[k] - b.center[k];
      }
      check_all(*inst, b, round == 2 ? moved : kIdentity, shift, &rng, &tally, "fixed quality");
      const rt::PickStats st = inst->pick_stats();
      EXPECT_TRUE(st.up_to_date);
      EXPECT_EQ(st.quality, q);
      EXPECT_EQ(st.builds, uint64_t(round + 1));  // one build per cut change
      EXPECT_EQ(st.upgrades, 0u);  // thresholds 0: never
    }
    const uint32_t total = tally.hits + tally.misses + tally.ties + tally.grazes;
    EXPECT_GT(tally.hits, total / 5) << int(q);
    EXPECT_GT(tally.misses, total / 10) << int(q);
    EXPECT_LE(tally.ties + tally.grazes, total / 200 + 2) << int(q);
  }
}

TEST(RuntimePickExact, AdaptiveSwitchKeepsTheHitsAndCountsRays) {
  const Built& b = built("cow.obj");
  auto inst = make_instance(b);
  inst->set_lod_position(b.rh->interior_count() / 2);
  const float zero[3] = {0, 0, 0};
  std::mt19937 rng(6);
  std::vector<float> origins, dirs;
  const size_t n = 1000;
  make_rays(b, zero, n, &rng, &origins, &dirs);
  rt::PickOptions po;
  po.medium_after_rays_per_face = 1;  // switches after about one face-count of rays
  po.high_after_rays_per_face = 3;
  po.brute_force_rays = 0;  // the scene from the first ray
  ASSERT_TRUE(inst->set_pick_options(po).ok());
  EXPECT_EQ(inst->pick_options().high_after_rays_per_face, 3.0f);
  const uint32_t faces = inst->face_count();
  ASSERT_GT(faces, 1500u);

  std::vector<rt::PickHit> low(n), later(n);
  ASSERT_TRUE(inst->pick_many(origins.data(), 1, dirs.data(), n, 1e30f, low.data()).ok());
  rt::PickStats st = inst->pick_stats();
  EXPECT_EQ(st.quality, rt::PickQuality::kLow);
  EXPECT_EQ(st.rays_on_cut, n);
  EXPECT_EQ(st.builds, 1u);
  EXPECT_EQ(st.upgrades, 0u);
  Tally tally;
  const Affine id(kIdentity);
  // Keep tracing the same rays: the count crosses 1 and then 3 rays per face, and each
  // crossing call is traced on the rebuilt scene with the same answers.
  uint64_t rays = n;
  bool saw_medium = false, saw_high = false;
  uint32_t ties = 0;
  while (rays < 4 * uint64_t(faces)) {
    ASSERT_TRUE(inst->pick_many(origins.data(), 1, dirs.data(), n, 1e30f, later.data()).ok());
    rays += n;
    st = inst->pick_stats();
    const rt::PickQuality want = rays >= 3 * uint64_t(faces)  ? rt::PickQuality::kHigh
                                 : rays >= uint64_t(faces)    ? rt::PickQuality::kMedium
                                                              : rt::PickQuality::kLow;
    ASSERT_EQ(st.quality, want) << rays;
    EXPECT_EQ(st.rays_on_cut, rays);
    saw_medium |= want == rt::PickQuality::kMedium;
    saw_high |= want == rt::PickQuality::kHigh;
    for (size_t i = 0; i < n; ++i) {  // today's hit: the same face (or a tie at the same t)
      ASSERT_EQ(low[i].hit, later[i].hit) << i;
      if (!low[i].hit) continue;
      EXPECT_NEAR(low[i].t, later[i].t, 1e-5f * (1 + low[i].t)) << i;
      if (low[i].face_slot != later[i].face_slot) ++ties;
    }
    expect_matches(*inst, id, origins.data(), 1, dirs.data(), 200, 1e30f, later.data(), &tally, "adaptive");
  }
  EXPECT_TRUE(saw_medium);
  EXPECT_TRUE(saw_high);
  EXPECT_EQ(st.upgrades, 2u);
  EXPECT_EQ(st.builds, 1u);
  EXPECT_LE(tally.ties + tally.grazes, 10u);
  EXPECT_LE(ties, n / 100);

  // pick_pixels counts an eighth of its rays.
  const rt::Camera cam = camera_at(b, 2.5f);
  std::vector<rt::PickHit> px(64 * 32);
  ASSERT_TRUE(inst->pick_pixels(cam, 928, 524, 64, 32, px.data()).ok());
  EXPECT_EQ(inst->pick_stats().rays_on_cut, rays + 64 * 32 / 8);

  // A cut change: the next pick builds at after_change (kLow) and counts from zero.
  inst->set_lod_position(b.rh->interior_count() / 3);
  EXPECT_FALSE(inst->pick_stats().up_to_date);
  rt::PickHit one;
  ASSERT_TRUE(inst->pick(origins.data(), dirs.data(), 1e30f, &one).ok());
  st = inst->pick_stats();
  EXPECT_TRUE(st.up_to_date);
  EXPECT_EQ(st.quality, rt::PickQuality::kLow);
  EXPECT_EQ(st.rays_on_cut, 1u);
  EXPECT_EQ(st.builds, 2u);
  EXPECT_EQ(st.upgrades, 2u);
  Tally after;
  check_all(*inst, b, kIdentity, zero, &rng, &after, "after the cut change");

  // One batch large enough on its own is traced on the scene it pays for.
  inst->set_lod_position(b.rh->interior_count() / 2);
  std::vector<float> big_o, big_d;
  const size_t m = size_t(inst->face_count()) + 7;
  make_rays(b, zero, m, &rng, &big_o, &big_d);
  std::vector<rt::PickHit> big(m);
  ASSERT_TRUE(inst->pick_many(big_o.data(), 1, big_d.data(), m, 1e30f, big.data()).ok());
  st = inst->pick_stats();
  EXPECT_EQ(st.quality, rt::PickQuality::kMedium);
  EXPECT_EQ(st.builds, 3u);  // built once, at kMedium: no kLow build first
  EXPECT_EQ(st.upgrades, 2u);
  expect_matches(*inst, id, big_o.data(), 1, big_d.data(), 300, 1e30f, big.data(), &after, "one large batch");
  EXPECT_LE(after.ties + after.grazes, 10u);
}

// The identity transform skips the world → model product; a transform equal to the
// identity but not bit for bit (negative zeros) takes the general double-precision path.
// Both must give the same hits, bit for bit.
TEST(RuntimePickExact, IdentityShortcutMatchesTheGeneralPathBitForBit) {
  const Built& b = built("cow.obj");
  float signed_zero[16];
  std::copy(kIdentity, kIdentity + 16, signed_zero);
  signed_zero[1] = signed_zero[6] = signed_zero[12] = -0.0f;
  std::unique_ptr<rt::Instance> inst[2] = {make_instance(b), make_instance(b)};
  inst[1]->set_transform(signed_zero);
  rt::PickOptions po;
  po.medium_after_rays_per_face = po.high_after_rays_per_face = 0;
  for (auto& i : inst) {
    ASSERT_TRUE(i->set_pick_options(po).ok());
    i->set_lod_position(b.rh->interior_count() / 2);
  }
  const float zero[3] = {0, 0, 0};
  std::mt19937 rng(8);
  std::vector<float> origins, dirs;
  const size_t n = 700;
  make_rays(b, zero, n, &rng, &origins, &dirs);
  std::vector<rt::PickHit> one[2], many[2];
  for (int k = 0; k < 2; ++k) {
    one[k].resize(n);
    many[k].resize(n);
    for (size_t i = 0; i < n; ++i) ASSERT_TRUE(inst[k]->pick(&origins[3 * i], &dirs[3 * i], 1e30f, &one[k][i]).ok());
    ASSERT_TRUE(inst[k]->pick_many(origins.data(), 1, dirs.data(), n, 1e30f, many[k].data()).ok());
  }
  uint32_t hits = 0;
  for (size_t i = 0; i < n; ++i)
    for (const auto* v : {&one, &many}) {
      const rt::PickHit &a = (*v)[0][i], &c = (*v)[1][i];
      ASSERT_EQ(a.hit, c.hit) << i;
      hits += a.hit;
      EXPECT_EQ(a.face, c.face) << i;
      EXPECT_EQ(a.face_slot, c.face_slot) << i;
      EXPECT_EQ(a.t, c.t) << i;
      EXPECT_EQ(a.u, c.u) << i;
      EXPECT_EQ(a.v, c.v) << i;
    }
  EXPECT_GT(hits, n / 4);
  Tally tally;
  expect_matches(*inst[0], Affine(kIdentity), origins.data(), 1, dirs.data(), 200, 1e30f, one[0].data(), &tally,
                 "identity");
  EXPECT_LE(tally.ties + tally.grazes, 4u);
}

// The transform is picked up at the next pick without a rebuild (the picker caches its
// inverse under InstanceData::transform_serial): on one cut, single picks and pick_many
// follow identity → a transform → a singular one (an error, no hit) → another → the same
// values set again → identity, each checked against the brute force in model space.
TEST(RuntimePickExact, TransformChangesOnOneCutAreFollowedWithoutARebuild) {
  const Built& b = built("cow.obj");
  auto inst = make_instance(b);
  rt::PickOptions po;
  po.medium_after_rays_per_face = po.high_after_rays_per_face = 0;
  po.brute_force_rays = 0;  // one scene for the whole test
  ASSERT_TRUE(inst->set_pick_options(po).ok());
  inst->set_lod_position(b.rh->interior_count() / 2);
  const float c = std::cos(0.7f), s = std::sin(0.7f);
  const float moved[16] = {1.5f * c, 0, -1.5f * s, 0, 0, 1.5f, 0, 0, 1.5f * s, 0, 1.5f * c, 0, 3, -1, 2, 1};
  const float other[16] = {0, 0.8f, 0, 0, -0.8f, 0, 0, 0, 0, 0, 0.8f, 0, -2, 0.5f, 1, 1};  // 90° about z, scale 0.8
  const float singular[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1};
  std::mt19937 rng(11);
  Tally tally;
  uint32_t traced = 0;
  for (const float* m : {kIdentity, moved, singular, other, other, kIdentity}) {
    inst->set_transform(m);
    float shift[3];  // where the transform takes the model's centre
    for (int r = 0; r < 3; ++r)
      shift[r] = m[r] * b.center[0] + m[4 + r] * b.center[1] + m[8 + r] * b.center[2] + m[12 + r] - b.center[r];
    std::vector<float> origins, dirs;
    const size_t n = 150;
    make_rays(b, shift, n, &rng, &origins, &dirs);
    std::vector<rt::PickHit> one(n), many(n);
    if (m == singular) {
      for (size_t i = 0; i < n; i += 50) {
        rt::PickHit h;
        h.hit = true;
        EXPECT_EQ(inst->pick(&origins[3 * i], &dirs[3 * i], 1e30f, &h).code(), rt::ErrorCode::kInvalidArgument);
        EXPECT_FALSE(h.hit);
      }
      EXPECT_EQ(inst->pick_many(origins.data(), 1, dirs.data(), n, 1e30f, many.data()).code(),
                rt::ErrorCode::kInvalidArgument);
      continue;
    }
    for (size_t i = 0; i < n; ++i) ASSERT_TRUE(inst->pick(&origins[3 * i], &dirs[3 * i], 1e30f, &one[i]).ok());
    ASSERT_TRUE(inst->pick_many(origins.data(), 1, dirs.data(), n, 1e30f, many.data()).ok());
    for (size_t i = 0; i < n; ++i) {
      ASSERT_EQ(one[i].hit, many[i].hit) << i;
      EXPECT_EQ(one[i].face_slot, many[i].face_slot) << i;
      EXPECT_EQ(one[i].t, many[i].t) << i;
    }
    const Affine to_model(m);
    expect_matches(*inst, to_model, origins.data(), 1, dirs.data(), n, 1e30f, one.data(), &tally, "transform");
    traced += 2 * n;
  }
  EXPECT_GT(tally.hits, traced / 2 / 5);
  EXPECT_GT(tally.misses, traced / 2 / 10);
  EXPECT_LE(tally.ties + tally.grazes, 6u);
  const rt::PickStats st = inst->pick_stats();
  EXPECT_EQ(st.builds, 1u);  // transforms never rebuild the scene
  EXPECT_EQ(st.upgrades, 0u);
  EXPECT_EQ(st.rays_on_cut, uint64_t(traced));  // failed picks count nothing
}

// pick() one ray at a time: the scene is rebuilt exactly at the ray whose count reaches a
// threshold (the first integer count >= threshold × faces, as a pick_many would see it), and
// PickOptions::brute_force_rays: after a cut change the first rays are tested against every
// face (no scene built), hits as the brute-force reference gives them and as the scene built
// after them gives them; a call whose rays would pass the count builds; 0 always builds.
TEST(RuntimePickExact, FirstRaysAfterACutChangeAreTracedAgainstEveryFace) {
  const Built& b = built("cow.obj");
  auto inst = make_instance(b);
  const rt::PickOptions po;  // the defaults
  ASSERT_GE(po.brute_force_rays, 3u);
  const uint32_t N = po.brute_force_rays;
  const float c = std::cos(0.4f), s = std::sin(0.4f);
  const float moved[16] = {1.2f * c, 0, -1.2f * s, 0, 0, 1.2f, 0, 0, 1.2f * s, 0, 1.2f * c, 0, 1, 0.5f, -2, 1};
  inst->set_transform(moved);
  const Affine to_model(moved);
  inst->set_lod_position(b.rh->interior_count() / 2);
  float shift[3];  // where the transform moves the model's centre
  for (int r = 0; r < 3; ++r)
    shift[r] = moved[r] * b.center[0] + moved[4 + r] * b.center[1] + moved[8 + r] * b.center[2] + moved[12 + r] - b.center[r];
  std::mt19937 rng(21);
  std::vector<float> origins, dirs;
  make_rays(b, shift, 64, &rng, &origins, &dirs);
  Tally tally;
  std::vector<rt::PickHit> brute(N), built_hits(N);
  for (uint32_t i = 0; i < N; ++i) {
    ASSERT_TRUE(inst->pick(&origins[3 * i], &dirs[3 * i], 1e30f, &brute[i]).ok());
    const rt::PickStats st = inst->pick_stats();
    EXPECT_EQ(st.brute_force_rays, i + 1);
    EXPECT_EQ(st.builds, 0u);
    EXPECT_FALSE(st.up_to_date);
  }
  expect_matches(*inst, to_model, origins.data(), 1, dirs.data(), N, 1e30f, brute.data(), &tally, "brute force");
  EXPECT_GT(tally.hits, N / 2);
  // The next ray builds the scene; the same rays on it hit the same faces.
  for (uint32_t i = 0; i < N; ++i) ASSERT_TRUE(inst->pick(&origins[3 * i], &dirs[3 * i], 1e30f, &built_hits[i]).ok());
  rt::PickStats st = inst->pick_stats();
  EXPECT_EQ(st.builds, 1u);
  EXPECT_TRUE(st.up_to_date);
  EXPECT_EQ(st.brute_force_rays, N);
  EXPECT_EQ(st.rays_on_cut, uint64_t(2 * N));  // the brute-force rays count toward the upgrades
  for (uint32_t i = 0; i < N; ++i) {
    EXPECT_EQ(brute[i].hit, built_hits[i].hit) << i;
    if (brute[i].hit && built_hits[i].hit) {
      EXPECT_NEAR(brute[i].t, built_hits[i].t, 1e-4f * (1 + brute[i].t)) << i;
    }
  }
  // A new cut: a pick_many of fewer rays than the count is traced by brute force, one of more
  // builds; so does any call once the count is reached.
  inst->set_lod_position(b.rh->interior_count() / 3);
  std::vector<rt::PickHit> many(64);
  ASSERT_TRUE(inst->pick_many(origins.data(), 1, dirs.data(), N - 2, 1e30f, many.data()).ok());
  st = inst->pick_stats();
  EXPECT_EQ(st.brute_force_rays, uint64_t(2 * N - 2));
  EXPECT_EQ(st.builds, 1u);
  expect_matches(*inst, to_model, origins.data(), 1, dirs.data(), N - 2, 1e30f, many.data(), &tally, "brute force many");
  ASSERT_TRUE(inst->pick_many(origins.data(), 1, dirs.data(), 3, 1e30f, many.data()).ok());  // N + 1 > N: builds
  st = inst->pick_stats();
  EXPECT_EQ(st.builds, 2u);
  EXPECT_EQ(st.brute_force_rays, uint64_t(2 * N - 2));
  inst->set_lod_position(b.rh->interior_count() / 5);
  ASSERT_TRUE(inst->pick_many(origins.data(), 1, dirs.data(), 64, 1e30f, many.data()).ok());
  EXPECT_EQ(inst->pick_stats().builds, 3u);
  expect_matches(*inst, to_model, origins.data(), 1, dirs.data(), 64, 1e30f, many.data(), &tally, "built");
  // 0: always build.
  rt::PickOptions build;
  build.brute_force_rays = 0;
  ASSERT_TRUE(inst->set_pick_options(build).ok());
  inst->set_lod_position(b.rh->interior_count() / 4);
  rt::PickHit one;
  ASSERT_TRUE(inst->pick(&origins[0], &dirs[0], 1e30f, &one).ok());
  EXPECT_EQ(inst->pick_stats().builds, 4u);
  EXPECT_EQ(inst->pick_stats().brute_force_rays, uint64_t(2 * N - 2));
  EXPECT_LE(tally.ties + tally.grazes, 4u);
}

// set_pick_options takes effect at the next single pick even when the count is past the new
// threshold already.
TEST(RuntimePickOptions, SingleRaysUpgradeAtTheThresholdRay) {
  const Built& b = built("cow.obj");
  auto inst = make_instance(b);
  inst->set_lod_position(b.rh->interior_count() / 2);
  rt::PickOptions po;
  po.medium_after_rays_per_face = 0.37f;  // not a whole number of rays
  po.high_after_rays_per_face = 0.81f;
  po.brute_force_rays = 0;  // counted on scenes from the first ray
  ASSERT_TRUE(inst->set_pick_options(po).ok());
  const uint32_t faces = inst->face_count();
  const uint64_t at_medium = uint64_t(std::ceil(double(0.37f) * faces));
  const uint64_t at_high = uint64_t(std::ceil(double(0.81f) * faces));
  ASSERT_LT(at_medium + 10, at_high);
  const float zero[3] = {0, 0, 0};
  std::mt19937 rng(9);
  std::vector<float> origins, dirs;
  make_rays(b, zero, size_t(at_high) + 3, &rng, &origins, &dirs);
  std::vector<rt::PickHit> hits(origins.size() / 3);
  for (uint64_t i = 0; i < hits.size(); ++i) {
    ASSERT_TRUE(inst->pick(&origins[3 * i], &dirs[3 * i], 1e30f, &hits[i]).ok());
    const rt::PickStats st = inst->pick_stats();
    const uint64_t rays = i + 1;
    const rt::PickQuality want = rays >= at_high     ? rt::PickQuality::kHigh
                                 : rays >= at_medium ? rt::PickQuality::kMedium
                                                     : rt::PickQuality::kLow;
    ASSERT_EQ(int(st.quality), int(want)) << rays;
    ASSERT_EQ(st.rays_on_cut, rays);
    ASSERT_EQ(st.upgrades, uint64_t(want == rt::PickQuality::kHigh ? 2 : want == rt::PickQuality::kMedium ? 1 : 0));
  }
  Tally tally;
  const Affine id(kIdentity);
  for (uint64_t from : {uint64_t(0), at_medium, at_high}) {  // rays traced on each of the three scenes
    const size_t count = std::min<size_t>(100, hits.size() - from);
    expect_matches(*inst, id, &origins[3 * from], 1, &dirs[3 * from], count, 1e30f, &hits[from], &tally, "single");
  }
  EXPECT_LE(tally.ties + tally.grazes, 6u);

  // A new cut: 50 rays at kLow under the defaults (but brute force), then thresholds the
  // count has passed.
  inst->set_lod_position(b.rh->interior_count() / 3);
  rt::PickOptions defaults;
  defaults.brute_force_rays = 0;
  ASSERT_TRUE(inst->set_pick_options(defaults).ok());
  for (size_t i = 0; i < 50; ++i) ASSERT_TRUE(inst->pick(&origins[3 * i], &dirs[3 * i], 1e30f, &hits[i]).ok());
  rt::PickStats st = inst->pick_stats();
  EXPECT_EQ(st.quality, rt::PickQuality::kLow);
  EXPECT_EQ(st.upgrades, 2u);
  po.medium_after_rays_per_face = 1.0f / float(inst->face_count());  // one ray
  po.high_after_rays_per_face = 0;
  ASSERT_TRUE(inst->set_pick_options(po).ok());
  ASSERT_TRUE(inst->pick(&origins[0], &dirs[0], 1e30f, &hits[0]).ok());
  st = inst->pick_stats();
  EXPECT_EQ(st.quality, rt::PickQuality::kMedium);
  EXPECT_EQ(st.upgrades, 3u);
  EXPECT_EQ(st.rays_on_cut, 51u);
}

TEST(RuntimePickOptions, ValidatesAndRaisesTheQualityOfAnExistingScene) {
  const Built& b = built("spot.obj");
  auto inst = make_instance(b);
  const rt::PickOptions defaults;
  EXPECT_EQ(inst->pick_options().medium_after_rays_per_face, defaults.medium_after_rays_per_face);
  EXPECT_FALSE(inst->pick_stats().up_to_date);
  rt::PickOptions bad;
  bad.medium_after_rays_per_face = -1;
  EXPECT_EQ(inst->set_pick_options(bad).code(), rt::ErrorCode::kInvalidArgument);
  bad = rt::PickOptions{};
  bad.high_after_rays_per_face = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(inst->set_pick_options(bad).code(), rt::ErrorCode::kInvalidArgument);
  bad = rt::PickOptions{};
  bad.after_change = rt::PickQuality(7);
  const rt::Status st = inst->set_pick_options(bad);
  EXPECT_EQ(st.code(), rt::ErrorCode::kInvalidArgument);
  EXPECT_NE(std::string(st.message()).find("after_change"), std::string::npos);
  EXPECT_EQ(int(inst->pick_options().after_change), int(rt::PickQuality::kLow));  // unchanged

  inst->set_lod_position(b.rh->interior_count() / 2);
  rt::PickOptions built_at_once;
  built_at_once.brute_force_rays = 0;
  ASSERT_TRUE(inst->set_pick_options(built_at_once).ok());
  const float o[3] = {b.center[0], b.center[1], b.center[2] + 3 * b.radius}, d[3] = {0, 0, -1};
  rt::PickHit low, high;
  ASSERT_TRUE(inst->pick(o, d, 1e30f, &low).ok());
  EXPECT_EQ(inst->pick_stats().quality, rt::PickQuality::kLow);
  rt::PickOptions hi;
  hi.after_change = rt::PickQuality::kHigh;
  hi.brute_force_rays = 0;
  ASSERT_TRUE(inst->set_pick_options(hi).ok());
  ASSERT_TRUE(inst->pick(o, d, 1e30f, &high).ok());  // raised on the same cut
  rt::PickStats s = inst->pick_stats();
  EXPECT_EQ(s.quality, rt::PickQuality::kHigh);
  EXPECT_EQ(s.upgrades, 1u);
  ASSERT_TRUE(low.hit);
  EXPECT_EQ(low.hit, high.hit);
  EXPECT_NEAR(low.t, high.t, 1e-5f * (1 + low.t));
  // Lowering the options keeps the better scene until the cut changes.
  ASSERT_TRUE(inst->set_pick_options(built_at_once).ok());
  ASSERT_TRUE(inst->pick(o, d, 1e30f, &high).ok());
  EXPECT_EQ(inst->pick_stats().quality, rt::PickQuality::kHigh);
  inst->set_lod_position(b.rh->interior_count() / 3);
  ASSERT_TRUE(inst->pick(o, d, 1e30f, &high).ok());
  s = inst->pick_stats();
  EXPECT_EQ(s.quality, rt::PickQuality::kLow);
  EXPECT_EQ(s.builds, 2u);
}

}  // namespace
}  // namespace semisimp::test
