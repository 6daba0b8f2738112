// Helpers of the runtime tests: hierarchies built from the bundled models with the
// authoring library, written as .lodh and loaded back (by the authoring reader, as the
// reference, and by the runtime); comparison of an instance's incremental buffers with a
// from-scratch extraction of the same cut; cameras.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "../support/test_support.h"
#include "semisimp/authoring.h"
#include "semisimp/runtime.h"

namespace semisimp::test {

namespace rt = semisimp::runtime;

/// A model written as .lodh, the reference (authoring) arrays read back from that file,
/// and the runtime hierarchy loaded from it.
struct Built {
  std::string path;
  Mesh mesh;
  Hierarchy h;
  std::shared_ptr<const rt::Hierarchy> rh;
  float center[3] = {0, 0, 0};
  float radius = 1;
};

/// `tables`: load with LoadOptions::lod_position_tables (the slider fast path); `clusters`:
/// with LoadOptions::cluster_max_leaves (ClusterCut's tables).
inline const Built& built(const std::string& model, bool flat = false, bool tables = false, uint32_t clusters = 0) {
  static std::map<std::string, std::unique_ptr<Built>> cache;
  const std::string key =
      model + (flat ? "/flat" : "/packed") + (tables ? "/tables" : "") + "/clusters" + std::to_string(clusters);
  auto it = cache.find(key);
  if (it != cache.end()) return *it->second;
  auto b = std::make_unique<Built>();
  Mesh m = model == "grid" ? make_grid(10) : model == "cube" ? make_cube(true) : import_mesh(data_path(model));
  Hierarchy h = build_hierarchy(m);
  b->path = temp_dir() + "/" + "model" + (tables ? "_tables" : "") + ".lodh";
  LodhWriteOptions wo;
  wo.flat = flat;
  write_lodh(b->path, m, h, wo);
  read_lodh(b->path, b->mesh, b->h);
  rt::LoadOptions load;
  load.lod_position_tables = tables;
  load.cluster_max_leaves = clusters;
  rt::Status s = flat ? rt::map_file(b->path, &b->rh, load) : rt::load_file(b->path, &b->rh, load);
  EXPECT_TRUE(s.ok()) << s.message();
  float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
  for (size_t i = 0; i < b->mesh.positions.size(); ++i) {
    lo[i % 3] = std::min(lo[i % 3], b->mesh.positions[i]);
    hi[i % 3] = std::max(hi[i % 3], b->mesh.positions[i]);
  }
  float r2 = 0;
  for (int k = 0; k < 3; ++k) {
    b->center[k] = 0.5f * (lo[k] + hi[k]);
    r2 += 0.25f * (hi[k] - lo[k]) * (hi[k] - lo[k]);
  }
  b->radius = std::sqrt(r2);
  return *cache.emplace(key, std::move(b)).first->second;
}

/// One face of a cut, canonical: its corners' hierarchy wedges and the drawn data.
struct CutFace {
  bool alive = false;
  uint32_t wedge[3] = {0, 0, 0};
  std::vector<float> vertex[3];  // position then attributes, as in the runtime layout
  bool operator==(const CutFace&) const = default;
};

// A new instance of b's runtime hierarchy, as Instance::create makes it (test failure if it cannot).
inline std::unique_ptr<rt::Instance> make_instance(const Built& b) {
  std::unique_ptr<rt::Instance> inst;
  EXPECT_TRUE(rt::Instance::create(b.rh, &inst).ok());
  return inst;
}

inline std::vector<CutFace> faces_of(const rt::Instance& inst) {
  const uint32_t stride = inst.hierarchy().vertex_stride();
  std::vector<CutFace> out(inst.hierarchy().face_count());
  auto ids = inst.face_ids();
  auto idx = inst.indices();
  auto vw = inst.vertex_wedges();
  auto v = inst.vertices();
  for (size_t i = 0; i < ids.size(); ++i) {
    CutFace& f = out[ids[i]];
    EXPECT_FALSE(f.alive) << "face " << ids[i] << " twice";
    f.alive = true;
    for (int k = 0; k < 3; ++k) {
      uint32_t s = idx[3 * i + k];
      EXPECT_LT(s, inst.vertex_count());
      if (s >= inst.vertex_count()) return out;
      f.wedge[k] = vw[s];
      f.vertex[k].assign(v.begin() + size_t(s) * stride, v.begin() + size_t(s + 1) * stride);
    }
  }
  return out;
}

inline std::vector<CutFace> faces_of(const Built& b, const AppliedSet& applied) {
  CutMapping map;
  Mesh out = extract_cut(b.h, b.mesh, applied, &map);
  std::vector<CutFace> faces(b.mesh.face_count());
  for (uint32_t j = 0; j < out.face_count(); ++j) {
    CutFace& f = faces[map.face_source[j].value];
    f.alive = true;
    for (int k = 0; k < 3; ++k) {
      uint32_t w = out.corners[3 * j + k].value;
      f.wedge[k] = map.wedge_source[w].value;
      const float* p = &out.positions[3 * size_t(out.wedge_vertex[w].value)];
      f.vertex[k].assign(p, p + 3);
      auto add = [&](uint32_t bit, const auto& src, size_t width) {
        if (out.attributes & bit)
          for (size_t i = 0; i < width; ++i) f.vertex[k].push_back(float(src[width * w + i]));
      };
      add(kAttrNormal, out.normals, 3);
      add(kAttrUV0, out.uv0, 2);
      add(kAttrUV1, out.uv1, 2);
      add(kAttrColor, out.colors, 4);
      add(kAttrJoints, out.joints, 4);
      add(kAttrWeights, out.weights, 4);
    }
  }
  return faces;
}

inline AppliedSet applied_of(const rt::Instance& inst) {
  auto a = inst.applied();
  return AppliedSet(a.begin(), a.end());
}

/// The cut is valid (downward closed, front = cut nodes, faces non-degenerate) and the
/// buffers equal a from-scratch extraction of the same cut. Returns a failure count.
inline int check_instance(const Built& b, const rt::Instance& inst) {
  int failures = 0;
  AppliedSet a = applied_of(inst);
  std::string e = check_cut(b.h, a);
  if (!e.empty()) {
    ADD_FAILURE() << e;
    return 1;
  }
  std::vector<uint8_t> is_front(b.h.node_count(), 0);
  for (uint32_t n : inst.front()) is_front[n] = 1;
  for (uint32_t n = 0; n < b.h.node_count(); ++n) {
    bool cut = (n < b.h.leaf_count || a[n]) && (!b.h.parent[n].valid() || !a[b.h.parent[n].value]);
    if (cut != bool(is_front[n])) {
      ADD_FAILURE() << "node " << n << (cut ? " is a cut node missing from" : " is wrongly in") << " the front";
      return 1;
    }
  }
  auto nodes = inst.vertex_nodes();
  auto idx = inst.indices();
  for (size_t i = 0; i < inst.face_count(); ++i) {
    uint32_t n0 = nodes[idx[3 * i]], n1 = nodes[idx[3 * i + 1]], n2 = nodes[idx[3 * i + 2]];
    if (n0 == n1 || n1 == n2 || n0 == n2) {
      ADD_FAILURE() << "face " << inst.face_ids()[i] << " is degenerate";
      ++failures;
    }
  }
  std::vector<CutFace> got = faces_of(inst), want = faces_of(b, a);
  for (size_t f = 0; f < got.size(); ++f)
    if (!(got[f] == want[f]) && ++failures <= 3)
      ADD_FAILURE() << "face " << f << ": runtime " << (got[f].alive ? "alive" : "dead") << " wedges " << got[f].wedge[0]
                    << "," << got[f].wedge[1] << "," << got[f].wedge[2] << " vs scratch "
                    << (want[f].alive ? "alive" : "dead") << " " << want[f].wedge[0] << "," << want[f].wedge[1] << ","
                    << want[f].wedge[2];
  return failures;
}

/// A GPU-side copy kept up to date only through refresh()'s ranges (of an Instance or a
/// ClusterCut).
struct Shadow {
  std::vector<float> v;
  std::vector<uint32_t> i;
  /// Applies the ranges; returns false when the copy then differs from the buffers.
  template <class Cut>
  bool update(Cut& inst) {
    const uint32_t stride = inst.hierarchy().vertex_stride();
    rt::BufferUpdate u = inst.refresh();
    v.resize(size_t(u.vertex_count) * stride);
    i.resize(u.index_count);
    auto vs = inst.vertices();
    auto is = inst.indices();
    for (rt::Range r : u.vertex_ranges) {
      if (r.first + r.count > u.vertex_count) return false;
      std::copy(vs.begin() + size_t(r.first) * stride, vs.begin() + size_t(r.first + r.count) * stride,
                v.begin() + size_t(r.first) * stride);
    }
    for (rt::Range r : u.index_ranges) {
      if (r.first + r.count > u.index_count) return false;
      std::copy(is.begin() + r.first, is.begin() + r.first + r.count, i.begin() + r.first);
    }
    return std::equal(v.begin(), v.end(), vs.begin(), vs.end()) && std::equal(i.begin(), i.end(), is.begin(), is.end());
  }
};

inline void look_at(const float eye[3], const float at[3], float m[16]) {
  float f[3] = {at[0] - eye[0], at[1] - eye[1], at[2] - eye[2]};
  float fl = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  for (float& x : f) x /= fl;
  float up[3] = {0, 1, 0};
  if (std::fabs(f[1]) > 0.99f) up[1] = 0, up[2] = 1;
  float s[3] = {f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0]};
  float sl = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
  for (float& x : s) x /= sl;
  float u[3] = {s[1] * f[2] - s[2] * f[1], s[2] * f[0] - s[0] * f[2], s[0] * f[1] - s[1] * f[0]};
  std::memset(m, 0, 16 * sizeof(float));
  for (int k = 0; k < 3; ++k) {
    m[4 * k + 0] = s[k];
    m[4 * k + 1] = u[k];
    m[4 * k + 2] = -f[k];
  }
  m[12] = -(s[0] * eye[0] + s[1] * eye[1] + s[2] * eye[2]);
  m[13] = -(u[0] * eye[0] + u[1] * eye[1] + u[2] * eye[2]);
  m[14] = f[0] * eye[0] + f[1] * eye[1] + f[2] * eye[2];
  m[15] = 1;
}

/// A 60° (vertical) perspective camera at `eye` looking at `at`, 1920×1080.
inline rt::Camera camera(const float eye[3], const float at[3], float near_plane, float far_plane) {
  rt::Camera c;
  look_at(eye, at, c.view);
  const float aspect = c.viewport_width / c.viewport_height;
  const float f = 1.0f / std::tan(0.5f * 60.0f * 3.14159265f / 180.0f);
  std::memset(c.projection, 0, sizeof c.projection);
  c.projection[0] = f / aspect;
  c.projection[5] = f;
  c.projection[10] = (far_plane + near_plane) / (near_plane - far_plane);
  c.projection[11] = -1;
  c.projection[14] = 2 * far_plane * near_plane / (near_plane - far_plane);
  return c;
}

/// A camera looking at the model's centre from `distance` radii along direction `dir`.
inline rt::Camera camera_at(const Built& b, float distance, const float dir[3] = nullptr) {
  static const float z[3] = {0.3f, 0.2f, 1.0f};
  if (!dir) dir = z;
  float l = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  float eye[3];
  for (int k = 0; k < 3; ++k) eye[k] = b.center[k] + dir[k] / l * distance * b.radius;
  return camera(eye, b.center, 0.01f * b.radius, 1000 * b.radius * distance);
}

/// Frame i of n of the selection tests' camera path: an approach from 3.5 to 1.2 radii,
/// then half an orbit with a gentle bob in elevation.
inline rt::Camera approach_camera(const Built& b, int i, int n, float near_scale = 0.01f) {
  const float t = float(i) / float(n);
  const float dist = 3.5f - 2.3f * std::min(1.0f, 2 * t), az = t < 0.5f ? 0 : 3.1415927f * (2 * t - 1);
  const float el = 0.2f + 0.3f * std::sin(3 * t);
  float eye[3] = {std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el)};
  for (int k = 0; k < 3; ++k) eye[k] = b.center[k] + dist * b.radius * eye[k];
  return camera(eye, b.center, near_scale * b.radius, 100 * b.radius);
}

/// Two instances show the same cut slot for slot: fronts, indices and vertices equal.
inline bool same_cut(const rt::Instance& x, const rt::Instance& y) {
  return std::ranges::equal(x.front(), y.front()) && std::ranges::equal(x.indices(), y.indices()) &&
         std::ranges::equal(x.vertices(), y.vertices());
}

/// Twin instances driven alike, one with a selection shortcut (screen, skipping, refusal
/// memory) and one without: "" when the two select() results agree and the cuts are the
/// same slot for slot, else the first difference (for EXPECT_EQ(..., "") << where).
inline std::string twin_difference(const rt::SelectStats& a, const rt::SelectStats& b, const rt::Instance& x,
                                   const rt::Instance& y) {
  const std::pair<const char*, uint32_t> fields[][2] = {
      {{"splits", a.splits}, {"", b.splits}},
      {{"collapses", a.collapses}, {"", b.collapses}},
      {{"refused_foldovers", a.refused_foldovers}, {"", b.refused_foldovers}},
      {{"unresolved_splits", a.unresolved_splits}, {"", b.unresolved_splits}},
      {{"front_nodes", a.front_nodes}, {"", b.front_nodes}},
      {{"faces", a.faces}, {"", b.faces}}};
  for (const auto& f : fields)
    if (f[0].second != f[1].second)
      return std::string(f[0].first) + " " + std::to_string(f[0].second) + " vs " + std::to_string(f[1].second);
  return same_cut(x, y) ? "" : "the cuts differ (front, indices or vertices)";
}

/// Pixel coordinates of a model-space point (identity transform), or false behind the eye.
inline bool project(const rt::Camera& c, const double p[3], double out[2]) {
  double e[4], clip[4];
  for (int r = 0; r < 4; ++r)
    e[r] = c.view[r] * p[0] + c.view[4 + r] * p[1] + c.view[8 + r] * p[2] + c.view[12 + r];
  for (int r = 0; r < 4; ++r)
    clip[r] = c.projection[r] * e[0] + c.projection[4 + r] * e[1] + c.projection[8 + r] * e[2] +
              c.projection[12 + r] * e[3];
  if (clip[3] <= 0) return false;
  out[0] = (clip[0] / clip[3] + 1) * 0.5 * c.viewport_width;
  out[1] = (clip[1] / clip[3] + 1) * 0.5 * c.viewport_height;
  return true;
}

}  // namespace semisimp::test
