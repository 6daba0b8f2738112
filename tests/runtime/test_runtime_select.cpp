// Runtime: view-dependent selection (refine near, coarsen far, hysteresis, culling), the
// triangle budget, and the screen-space deviation of a selected cut measured by sampling.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "runtime_test_support.h"

namespace semisimp::test {
namespace {

std::unique_ptr<rt::Instance> make(const Built& b) { return make_instance(b); }

TEST(RuntimeSelect, RefinesNearAndCoarsensFar) {
  const Built& b = built("spot.obj");
  auto inst = make(b);
  inst->select(camera_at(b, 150));
  const uint32_t far_faces = inst->face_count();
  EXPECT_EQ(check_instance(b, *inst), 0);
  rt::SelectStats near = inst->select(camera_at(b, 1.5f));
  const uint32_t near_faces = inst->face_count();
  EXPECT_GT(near.splits, 0u);
  EXPECT_GT(near_faces, 2 * far_faces);
  EXPECT_EQ(check_instance(b, *inst), 0);
  rt::SelectStats back = inst->select(camera_at(b, 150));
  EXPECT_GT(back.collapses, 0u);
  EXPECT_LT(inst->face_count(), near_faces / 2);
  EXPECT_EQ(inst->lod_position(), rt::kNone);
  EXPECT_EQ(check_instance(b, *inst), 0);
  // Every visible front node meets τ (select() does not refuse splits).
  rt::SelectOptions o;
  rt::Camera c = camera_at(b, 3);
  rt::SelectStats st = inst->select(c, o);
  uint32_t over = 0;
  for (uint32_t n : inst->front()) {
    rt::NodeView v = inst->view_of(c, rt::NodeId(n), o);
    if (n >= b.rh->leaf_count() && !v.outside_frustum && !v.back_facing && v.error_pixels > o.tau_pixels) ++over;
  }
  EXPECT_EQ(over, 0u) << st.refused_foldovers;
  EXPECT_EQ(st.unresolved_splits, 0u);
}

TEST(RuntimeSelect, HysteresisMakesRepeatedSelectionIdle) {
  const Built& b = built("cow.obj");
  auto inst = make(b);
  rt::SelectOptions o;  // fold-over prevention on: it must not make the cut flicker either
  const rt::Camera c = camera_at(b, 2.5f), d = camera_at(b, 2.6f);
  inst->select(c, o);
  rt::SelectStats again = inst->select(c, o);
  EXPECT_EQ(again.splits, 0u);
  EXPECT_EQ(again.collapses, 0u);
  // Alternating between two close cameras (4 % apart, h = 25 %) settles: no flicker.
  for (int i = 0; i < 2; ++i) {
    inst->select(d, o);
    inst->select(c, o);
  }
  for (int i = 0; i < 3; ++i) {
    rt::SelectStats x = inst->select(d, o), y = inst->select(c, o);
    EXPECT_EQ(x.splits + x.collapses + y.splits + y.collapses, 0u) << i;
  }
  // With fold-over prevention on, repeated selection converges within a few frames.
  o.prevent_foldovers = true;
  auto other = make(b);
  uint32_t ops = 1;
  for (int frame = 0; frame < 8 && ops > 0; ++frame) {
    rt::SelectStats st = other->select(c, o);
    ops = st.splits + st.collapses;
  }
  EXPECT_EQ(ops, 0u);
}

// select() remembers fold-over refusals until a face around the node changes. Once a
// selection makes no operation, every refusal it reports must still hold: a split the cut
// keeps refused (visible, error > τ) fails the fold-over check when tried directly.
TEST(RuntimeSelect, RememberedRefusalsStillHold) {
  for (const char* model : {"spot.obj", "cow.obj"}) {
    const Built& b = built(model);
    auto inst = make(b);
    rt::SelectOptions o;
    const float dir[3] = {0.8f, 0.3f, 0.5f};
    uint32_t refused = 0;
    // A moving camera first, so that refusals are remembered across frames.
    for (int frame = 0; frame < 12; ++frame) {
      const float t = float(frame) / 11;
      const float d[3] = {dir[0] + t, dir[1] - 0.5f * t, dir[2]};
      refused += inst->select(camera_at(b, 2.5f - 1.2f * t, d), o).refused_foldovers;
    }
    const float last[3] = {dir[0] + 1, dir[1] - 0.5f, dir[2]};
    const rt::Camera c = camera_at(b, 1.3f, last);
    uint32_t ops = 1;
    for (int frame = 0; frame < 20 && ops > 0; ++frame) {
      const rt::SelectStats st = inst->select(c, o);
      ops = st.splits + st.collapses;
      refused += st.refused_foldovers;
    }
    ASSERT_EQ(ops, 0u) << model;
    EXPECT_GT(refused, 0u) << model;  // the test exercises refusals
    EXPECT_EQ(check_instance(b, *inst), 0);
    const std::vector<uint32_t> front(inst->front().begin(), inst->front().end());
    for (uint32_t n : front) {
      if (n < b.rh->leaf_count()) continue;
      const rt::NodeView v = inst->view_of(c, rt::NodeId(n), o);
      if (v.outside_frustum || v.back_facing || v.error_pixels <= o.tau_pixels) continue;
      ASSERT_FALSE(inst->split(rt::NodeId(n), true)) << model << ": node " << n << " was refused but splits";
    }
  }
}

TEST(RuntimeSelect, CullingKeepsHiddenPartsCoarse) {
  const Built& b = built("spot.obj");
  auto culled = make(b), full = make(b);
  rt::Camera c = camera_at(b, 1.2f);
  rt::SelectOptions off;
  off.frustum_cull = off.backface_cull = false;
  culled->select(c);
  full->select(c, off);
  EXPECT_LT(culled->face_count(), full->face_count());
  EXPECT_EQ(check_instance(b, *culled), 0);
  // A camera looking away from the model keeps it at (nearly) its coarsest.
  const float eye[3] = {b.center[0], b.center[1], b.center[2] + 3 * b.radius};
  const float at[3] = {b.center[0], b.center[1], b.center[2] + 10 * b.radius};
  auto away = make(b);
  away->select(camera(eye, at, 0.01f, 100 * b.radius));
  EXPECT_EQ(away->counters().splits, 0u);
}

TEST(RuntimeSelect, TransformScalesTheError) {
  const Built& b = built("cow.obj");
  auto plain = make(b), scaled = make(b);
  const float s2[16] = {2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1};
  scaled->set_transform(s2);
  rt::SelectOptions off;
  off.frustum_cull = off.backface_cull = false;
  plain->select(camera_at(b, 6), off);
  scaled->select(camera_at(b, 6), off);
  EXPECT_GT(scaled->face_count(), plain->face_count());
}

TEST(RuntimeSelect, GeomorphWeightsRampAfterASplit) {
  const Built& b = built("spot.obj");
  auto inst = make(b);
  rt::SelectOptions o;
  const rt::Camera c = camera_at(b, 4);
  inst->select(c, o);
  auto m = inst->geomorph(c, o);
  ASSERT_EQ(m.size(), 4 * size_t(inst->vertex_count()));
  const auto nodes = inst->vertex_nodes();
  const auto parent = b.rh->parent();
  uint32_t ramping = 0;
  for (uint32_t v = 0; v < inst->vertex_count(); ++v) {
    const float t = m[4 * v + 3];
    ASSERT_GE(t, 0.0f);
    ASSERT_LE(t, 1.0f);
    const uint32_t p = parent[nodes[v]];
    if (p == rt::kNone) continue;
    EXPECT_EQ(m[4 * v], b.h.position[3 * p]);
    const float e = inst->view_of(c, rt::NodeId(p), o).error_pixels;
    if (e >= o.tau_pixels * (1 + o.hysteresis)) {
      EXPECT_EQ(t, 1.0f);
    }
    if (e <= o.tau_pixels) {
      EXPECT_EQ(t, 0.0f);
    }
    if (t > 0 && t < 1) ++ramping;
  }
  EXPECT_GT(ramping, 0u);
}

// Nearest hit of a ray among the cut's triangles, brute force (Möller–Trumbore).
double brute_force_t(const rt::Instance& inst, const double o[3], const double d[3], uint32_t* face) {
  const uint32_t st = inst.hierarchy().vertex_stride();
  auto v = inst.vertices();
  auto idx = inst.indices();
  double best = std::numeric_limits<double>::infinity();
  for (uint32_t f = 0; f < inst.face_count(); ++f) {
    double p[3][3];
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < 3; ++i) p[k][i] = v[size_t(idx[3 * f + k]) * st + i];
    double e1[3], e2[3], s[3];
    for (int i = 0; i < 3; ++i) e1[i] = p[1][i] - p[0][i], e2[i] = p[2][i] - p[0][i], s[i] = o[i] - p[0][i];
    double q[3] = {d[1] * e2[2] - d[2] * e2[1], d[2] * e2[0] - d[0] * e2[2], d[0] * e2[1] - d[1] * e2[0]};
    double det = e1[0] * q[0] + e1[1] * q[1] + e1[2] * q[2];
    if (std::fabs(det) < 1e-18) continue;
    double uu = (s[0] * q[0] + s[1] * q[1] + s[2] * q[2]) / det;
    double r[3] = {s[1] * e1[2] - s[2] * e1[1], s[2] * e1[0] - s[0] * e1[2], s[0] * e1[1] - s[1] * e1[0]};
    double vv = (d[0] * r[0] + d[1] * r[1] + d[2] * r[2]) / det;
    double t = (e2[0] * r[0] + e2[1] * r[1] + e2[2] * r[2]) / det;
    if (uu < 0 || vv < 0 || uu + vv > 1 || t < 0 || t >= best) continue;
    best = t;
    *face = inst.face_ids()[f];
  }
  return best;
}

TEST(RuntimePick, MatchesBruteForceOnTheCurrentCut) {
  const Built& b = built("spot.obj");
  auto inst = make(b);
  const float move[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 5, -2, 1, 1};  // picks are in world space
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> u(-1, 1);
  uint32_t hits = 0, misses = 0;
  for (int round = 0; round < 3; ++round) {
    inst->set_lod_position(round == 0 ? 0 : round == 1 ? b.rh->interior_count() - 200 : b.rh->interior_count() / 2);
    if (round == 2) inst->set_transform(move);
    const float shift[3] = {round == 2 ? 5.f : 0.f, round == 2 ? -2.f : 0.f, round == 2 ? 1.f : 0.f};
    for (int i = 0; i < 40; ++i) {
      float o[3], d[3];
      for (int k = 0; k < 3; ++k) {
        o[k] = b.center[k] + shift[k] + 3 * b.radius * u(rng);
        d[k] = b.center[k] + shift[k] + 0.5f * b.radius * u(rng) - o[k];
      }
      rt::PickHit hit;
      ASSERT_TRUE(inst->pick(o, d, 1e30f, &hit).ok());
      const double om[3] = {o[0] - shift[0], o[1] - shift[1], o[2] - shift[2]}, dm[3] = {d[0], d[1], d[2]};
      uint32_t face = rt::kNone;
      const double t = brute_force_t(*inst, om, dm, &face);
      ASSERT_EQ(hit.hit, std::isfinite(t)) << i;
      if (!hit.hit) {
        ++misses;
        continue;
      }
      ++hits;
      EXPECT_NEAR(hit.t, t, 1e-4 * (1 + t));
      EXPECT_EQ(inst->face_ids()[hit.face_slot], hit.face);
      if (face != hit.face) {
        EXPECT_NEAR(hit.t, t, 1e-5 * (1 + t));  // a tie on a shared edge
      }
    }
  }
  EXPECT_GT(hits, 20u);
  EXPECT_GT(misses, 5u);
  const float zero[16] = {};
  inst->set_transform(zero);
  rt::PickHit hit;
  const float o[3] = {0, 0, 0}, d[3] = {1, 0, 0};
  EXPECT_EQ(inst->pick(o, d, 1, &hit).code(), rt::ErrorCode::kInvalidArgument);
}

TEST(RuntimePick, ManyEqualsOneAtATime) {
  const Built& b = built("spot.obj");
  auto inst = make(b);
  inst->set_lod_position(b.rh->interior_count() / 3);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1, 1);
  // More rays than one internal chunk, half from one shared eye (origin_stride 0).
  const size_t n = 2500;
  std::vector<float> origins(3 * n), targets(3 * n), directions(3 * n);
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      origins[3 * i + k] = b.center[k] + 3 * b.radius * u(rng);
      targets[3 * i + k] = b.center[k] + 0.5f * b.radius * u(rng);
    }
  for (size_t stride : {size_t(1), size_t(0)}) {  // one origin per ray, one shared
    for (size_t i = 0; i < 3 * n; ++i) directions[i] = targets[i] - origins[stride * i + (stride ? 0 : i % 3)];
    std::vector<rt::PickHit> many(n);
    ASSERT_TRUE(inst->pick_many(origins.data(), stride, directions.data(), n, 1e30f, many.data()).ok());
    uint32_t hits = 0;
    for (size_t i = 0; i < n; ++i) {
      rt::PickHit one;
      ASSERT_TRUE(inst->pick(&origins[3 * stride * i], &directions[3 * i], 1e30f, &one).ok());
      ASSERT_EQ(one.hit, many[i].hit) << i;
      if (!one.hit) continue;
      ++hits;
      EXPECT_EQ(one.face, many[i].face) << i;
      EXPECT_EQ(one.t, many[i].t) << i;
      // The cut node under the hit: the vertex of the nearest corner.
      EXPECT_LT(inst->vertex_nodes()[inst->indices()[3 * many[i].face_slot]], b.rh->node_count());
    }
    EXPECT_GT(hits, n / 10) << "stride " << stride;
  }
}

// pick_pixels against brute force: every pixel of a small viewport (and a rectangle that
// runs past its edge), with the ray of the documented construction (near-plane point,
// unit direction toward the far plane, t in world units), under a transform.
TEST(RuntimePick, PixelsMatchBruteForce) {
  const Built& b = built("spot.obj");
  auto inst = make(b);
  inst->set_lod_position(b.rh->interior_count() - 1200);
  const float move[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 2, -1, 0.5f, 1};
  inst->set_transform(move);
  const double shift[3] = {2, -1, 0.5};
  float eye[3], at[3];
  for (int k = 0; k < 3; ++k) at[k] = b.center[k] + float(shift[k]);
  eye[0] = at[0] + 0.7f * b.radius, eye[1] = at[1] + 0.4f * b.radius, eye[2] = at[2] + 1.3f * b.radius;
  const float near_plane = 0.1f * b.radius, far_plane = 10 * b.radius;
  rt::Camera c = camera(eye, at, near_plane, far_plane);
  c.viewport_width = 96;
  c.viewport_height = 54;
  // The camera's basis (as look_at builds it) gives each pixel's ray directly.
  double f[3], s[3], u[3], fl = 0, sl = 0;
  for (int k = 0; k < 3; ++k) fl += double(at[k] - eye[k]) * (at[k] - eye[k]);
  for (int k = 0; k < 3; ++k) f[k] = (at[k] - eye[k]) / std::sqrt(fl);
  s[0] = -f[2], s[1] = 0, s[2] = f[0];  // f × (0, 1, 0)
  for (double x : s) sl += x * x;
  for (double& x : s) x /= std::sqrt(sl);
  u[0] = s[1] * f[2] - s[2] * f[1], u[1] = s[2] * f[0] - s[0] * f[2], u[2] = s[0] * f[1] - s[1] * f[0];
  const double ty = std::tan(30.0 * 3.14159265358979 / 180), tx = ty * c.viewport_width / c.viewport_height;
  struct Rect {
    uint32_t x0, y0, w, h;
  };
  uint32_t hits = 0, misses = 0, edge_ties = 0;
  for (const Rect r : {Rect{0, 0, 96, 54}, Rect{90, 50, 9, 7}}) {
    std::vector<rt::PickHit> got(size_t(r.w) * r.h);
    ASSERT_TRUE(inst->pick_pixels(c, r.x0, r.y0, r.w, r.h, got.data()).ok());
    for (uint32_t y = 0; y < r.h; ++y)
      for (uint32_t x = 0; x < r.w; ++x) {
        const double nx = (r.x0 + x + 0.5) * 2 / c.viewport_width - 1, ny = 1 - (r.y0 + y + 0.5) * 2 / c.viewport_height;
        double d[3], o[3];
        for (int k = 0; k < 3; ++k) {
          d[k] = f[k] + nx * tx * s[k] + ny * ty * u[k];
          o[k] = eye[k] + near_plane * d[k] - shift[k];  // model space
        }
        const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        for (double& v : d) v /= len;
        uint32_t face = rt::kNone;
        const double t = brute_force_t(*inst, o, d, &face);
        const rt::PickHit& g = got[size_t(y) * r.w + x];
        ASSERT_EQ(g.hit, std::isfinite(t) && t <= (far_plane - near_plane) * len) << x << "," << y;
        if (!g.hit) {
          ++misses;
          continue;
        }
        ++hits;
        EXPECT_NEAR(g.t, t, 1e-4 * (b.radius + t)) << x << "," << y;
        EXPECT_EQ(inst->face_ids()[g.face_slot], g.face);
        if (face != g.face) ++edge_ties;
      }
  }
  EXPECT_GT(hits, 500u);
  EXPECT_GT(misses, 500u);
  EXPECT_LE(edge_ties, hits / 100);
  rt::Camera empty = c;
  empty.viewport_width = 0;
  rt::PickHit one;
  EXPECT_EQ(inst->pick_pixels(empty, 0, 0, 1, 1, &one).code(), rt::ErrorCode::kInvalidArgument);
  EXPECT_EQ(inst->pick_pixels(c, 0, 0, 1, 1, nullptr).code(), rt::ErrorCode::kInvalidArgument);
}

TEST(RuntimeBudget, RespectsTheBudgetAndUsesIt) {
  const Built& b = built("spot.obj");
  auto inst = make(b);
  rt::Camera c = camera_at(b, 2.0f);
  float last_max = std::numeric_limits<float>::infinity();
  uint32_t last_budget = 0;
  for (uint32_t budget : {100u, 400u, 1500u, 4000u, 1000u, 200u}) {
    rt::SelectStats st = inst->select_budget(c, budget);
    EXPECT_LE(inst->face_count(), budget);
    EXPECT_EQ(st.faces, inst->face_count());
    EXPECT_EQ(check_instance(b, *inst), 0);
    float max_error = 0;
    for (uint32_t n : inst->front())
      if (n >= b.rh->leaf_count()) {
        rt::NodeView v = inst->view_of(c, rt::NodeId(n));
        if (!v.outside_frustum && !v.back_facing) max_error = std::max(max_error, v.error_pixels);
      }
    if (budget >= 1000 && budget <= 4000) {
      EXPECT_GT(inst->face_count(), budget * 8 / 10) << budget;  // the budget is used
    }
    if (budget > last_budget) {
      EXPECT_LE(max_error, last_max) << budget;  // a larger budget never gives a worse cut
    }
    last_max = max_error;
    last_budget = budget;
  }
}

// Sampled screen-space deviation: every sampled point x of an original face, drawn at
// x' = Σ βᵢ c(lᵢ) (its corners' cut-node positions), projects within τ + slack pixels.
void expect_deviation_within_tau(const Built& b, float distance, float tau) {
  auto inst = make(b);
  rt::SelectOptions o;
  o.tau_pixels = tau;
  o.frustum_cull = o.backface_cull = false;  // every part counts (fold-over prevention on: it refuses no split)
  rt::Camera c = camera_at(b, distance);
  inst->select(c, o);
  ASSERT_GT(inst->counters().splits, 0u);
  // Cut node of every node (parents have greater ids).
  const auto parent = b.rh->parent();
  const auto applied = inst->applied();
  std::vector<uint32_t> cut(b.rh->node_count());
  for (uint32_t n = b.rh->node_count(); n-- > 0;)
    cut[n] = parent[n] != rt::kNone && applied[parent[n]] ? cut[parent[n]] : n;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  double worst = 0;
  for (uint32_t f = 0; f < b.mesh.face_count(); ++f) {
    uint32_t l[3];
    for (int k = 0; k < 3; ++k) l[k] = b.mesh.corner_vertex(FaceId(f), k).value;
    for (int s = 0; s < 6; ++s) {
      double w0 = u(rng), w1 = u(rng);
      if (w0 + w1 > 1) w0 = 1 - w0, w1 = 1 - w1;
      const double w[3] = {w0, w1, 1 - w0 - w1};
      double x[3] = {0, 0, 0}, y[3] = {0, 0, 0};
      for (int k = 0; k < 3; ++k)
        for (int i = 0; i < 3; ++i) {
          x[i] += w[k] * b.h.position[3 * size_t(l[k]) + i];
          y[i] += w[k] * b.h.position[3 * size_t(cut[l[k]]) + i];
        }
      double px[2], py[2];
      if (!project(c, x, px) || !project(c, y, py)) continue;
      worst = std::max(worst, std::hypot(px[0] - py[0], px[1] - py[1]));
    }
  }
  // Stated slack: the linearisation's second-order term, far below 10 % at these distances.
  EXPECT_LE(worst, 1.1 * tau) << "worst sampled deviation " << worst << " px";
  EXPECT_GT(worst, 0.05 * tau);  // the cut is not trivially the leaves
}

TEST(RuntimeSelect, SampledDeviationWithinTauSpot) { expect_deviation_within_tau(built("spot.obj"), 3, 1.0f); }
TEST(RuntimeSelect, SampledDeviationWithinTauCowCoarse) { expect_deviation_within_tau(built("cow.obj"), 4, 8.0f); }
TEST(RuntimeSelect, SampledDeviationWithinTauSuzanneNear) {
  expect_deviation_within_tau(built("suzanne.obj"), 8, 2.0f);
}

}  // namespace
}  // namespace semisimp::test
