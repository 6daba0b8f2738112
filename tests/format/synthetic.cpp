// Deterministic synthetic assets (see synthetic.h): grid, seam, attributes, a kd-style
// binary hierarchy with conservative errors, spheres and cones, a wedge hierarchy, face
// deaths from lowest common ancestors, and the extras (partitions, journal, metadata).
#include "synthetic.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

namespace semisimp::format::test {
namespace {

uint64_t splitmix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
uint64_t hash4(uint64_t a, uint64_t b, uint64_t c, uint64_t d) {
  return splitmix(splitmix(splitmix(splitmix(a) ^ b) ^ c) ^ d);
}
/// In [0, 1), exactly representable.
float unit(uint64_t h) { return float(h >> 40) * (1.0f / 16777216.0f); }

void normalize(float v[3]) {
  const float len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (len > 0) {
    v[0] /= len;
    v[1] /= len;
    v[2] /= len;
  } else {
    v[0] = 0;
    v[1] = 0;
    v[2] = 1;
  }
}

float dist(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

/// cos(angle(axis, child_axis) + child half-angle), or -1 past pi; sqrt only.
float merged_cos(const float axis[3], const float* child) {
  if (child[3] <= -1) return -1;
  float ca = axis[0] * child[0] + axis[1] * child[1] + axis[2] * child[2];
  ca = std::min(1.0f, std::max(-1.0f, ca));
  const float ct = child[3];
  if (ct < -ca) return -1;
  const float sa = std::sqrt(std::max(0.0f, 1 - ca * ca)), st = std::sqrt(std::max(0.0f, 1 - ct * ct));
  return std::max(-1.0f, std::min(1.0f, ca * ct - sa * st));
}

}  // namespace

std::vector<uint32_t> random_topological_order(const Hierarchy& h, uint64_t seed) {
  const uint32_t L = h.leaf_count, N = h.node_count;
  std::vector<uint32_t> ready, pending(N, 0), out;
  for (uint32_t n = L; n < N; ++n) {
    for (int k = 0; k < 2; ++k)
      if (h.children[2 * size_t(n) + size_t(k)] >= L) ++pending[n];
    if (pending[n] == 0) ready.push_back(n);
  }
  uint64_t r = seed;
  while (!ready.empty()) {
    r = splitmix(r);
    const size_t pick = size_t(r % ready.size());
    const uint32_t n = ready[pick];
    ready[pick] = ready.back();
    ready.pop_back();
    out.push_back(n);
    const uint32_t p = h.parent[n];
    if (p != kNone && --pending[p] == 0) ready.push_back(p);
  }
  return out;
}

Asset make_synthetic(const SyntheticOptions& o) {
  Asset a;
  Mesh& m = a.mesh;
  Hierarchy& h = a.hierarchy;
  const uint32_t nx = o.nx, ny = o.ny, C = o.components;
  const uint32_t mask = o.attributes;
  m.attributes = mask;
  // A smooth surface (a few polynomial bumps) plus a little noise, as a scanned or modelled
  // surface would be; white noise alone would make positions unrealistically costly.
  auto height = [&](uint32_t c, int64_t i, int64_t j) {
    i = std::max<int64_t>(0, std::min<int64_t>(nx - 1, i));
    j = std::max<int64_t>(0, std::min<int64_t>(ny - 1, j));
    float z = unit(hash4(o.seed, c, uint64_t(i), uint64_t(j))) * 0.01f;
    for (uint64_t b = 0; b < 4; ++b) {
      const float cx = unit(hash4(o.seed + 13, c, b, 0)) * float(nx), cy = unit(hash4(o.seed + 13, c, b, 1)) * float(ny);
      const float radius = (0.2f + 0.3f * unit(hash4(o.seed + 13, c, b, 2))) * float(std::max(nx, ny));
      const float ddx = (float(i) - cx) / radius, ddy = (float(j) - cy) / radius, r2 = ddx * ddx + ddy * ddy;
      if (r2 < 1) z += (unit(hash4(o.seed + 13, c, b, 3)) - 0.3f) * float(std::max(nx, ny)) * 0.1f * (1 - r2) * (1 - r2);
    }
    return z;
  };
  const float dx = 0.25f;
  auto vid = [&](uint32_t c, uint32_t i, uint32_t j) { return (c * ny + j) * nx + i; };
  const uint32_t seam_col = nx / 2;
  std::vector<uint32_t> first_wedge(size_t(C) * nx * ny), wedge_side;
  std::vector<float> vnormal;
  for (uint32_t c = 0; c < C; ++c)
    for (uint32_t j = 0; j < ny; ++j)
      for (uint32_t i = 0; i < nx; ++i) {
        const float z = height(c, i, j);
        m.positions.insert(m.positions.end(), {float(i + c * (nx + 1)) * dx, float(j) * dx, z});
        float n[3] = {-(height(c, int64_t(i) + 1, j) - height(c, int64_t(i) - 1, j)) / (2 * dx),
                      -(height(c, i, int64_t(j) + 1) - height(c, i, int64_t(j) - 1)) / (2 * dx), 1.0f};
        normalize(n);
        vnormal.insert(vnormal.end(), n, n + 3);
        const uint32_t v = vid(c, i, j);
        first_wedge[v] = uint32_t(m.wedge_vertex.size());
        const int sides = (o.seam && i == seam_col) ? 2 : 1;
        for (int side = 0; side < sides; ++side) {
          m.wedge_vertex.push_back(v);
          wedge_side.push_back(uint32_t(side));
          const float u = float(i) / float(nx - 1) + float(side), t = float(j) / float(ny - 1);
          if (mask & kAttrNormal) m.wedges.normals.insert(m.wedges.normals.end(), n, n + 3);
          if (mask & kAttrUV0) m.wedges.uv0.insert(m.wedges.uv0.end(), {u, t});
          if (mask & kAttrUV1) m.wedges.uv1.insert(m.wedges.uv1.end(), {t * 0.5f, u * 0.5f});
          if (mask & kAttrColor) {
            const uint64_t hc = hash4(o.seed + 7, c, i, j);
            m.wedges.colors.insert(m.wedges.colors.end(), {unit(hc), unit(hc * 3 + 1), unit(hc * 5 + 2), 1.0f});
          }
          if (mask & kAttrJoints)
            m.wedges.joints.insert(m.wedges.joints.end(), {uint16_t(j % 4), uint16_t(i % 4), uint16_t(c), uint16_t(side)});
          if (mask & kAttrWeights) m.wedges.weights.insert(m.wedges.weights.end(), {0.5f, 0.25f, 0.25f, 0.0f});
        }
      }
  for (uint32_t c = 0; c < C; ++c)
    for (uint32_t j = 0; j + 1 < ny; ++j)
      for (uint32_t i = 0; i + 1 < nx; ++i) {
        const bool right = i >= seam_col;
        auto w = [&](uint32_t ii, uint32_t jj) {
          const uint32_t v = vid(c, ii, jj);
          return first_wedge[v] + ((o.seam && right && ii == seam_col) ? 1u : 0u);
        };
        const uint32_t w00 = w(i, j), w10 = w(i + 1, j), w01 = w(i, j + 1), w11 = w(i + 1, j + 1);
        m.corners.insert(m.corners.end(), {w00, w10, w11, w00, w11, w01});
        m.face_material.insert(m.face_material.end(), {right ? 1u : 0u, right ? 1u : 0u});
      }
  Material left, rightm;
  left.name = "left";
  rightm.name = "right";
  rightm.base_color[0] = 0.5f;
  rightm.metallic = 0.5f;
  rightm.roughness = 0.25f;
  rightm.double_sided = true;
  rightm.texture_texcoord = 1;
  if (o.extras) {
    left.texture_uri = "tex/left.png";
    left.texture_mime = "image/png";
    for (int k = 0; k < 37; ++k) left.texture_data.push_back(uint8_t(k * 7 + 1));
  }
  m.materials = {left, rightm};

  // Hierarchy: leaves, then collapses pairing neighbours along x, then y, level by level.
  const uint32_t L = m.vertex_count();
  h.leaf_count = L;
  h.positions = m.positions;
  h.children.assign(2 * size_t(L), kNone);
  h.error_bound.assign(L, 0);
  h.qslim_error.assign(L, 0);
  for (uint32_t v = 0; v < L; ++v) {
    h.spheres.insert(h.spheres.end(), {m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2], 0.0f});
    // The leaf's cone holds its grid neighbours' normals (a stand-in for its faces').
    const uint32_t i = v % nx, j = (v / nx) % ny;
    float cs = 1;
    for (int64_t di = -1; di <= 1; ++di)
      for (int64_t dj = -1; dj <= 1; ++dj) {
        const int64_t ii = int64_t(i) + di, jj = int64_t(j) + dj;
        if (ii < 0 || jj < 0 || ii >= int64_t(nx) || jj >= int64_t(ny)) continue;
        const size_t u = size_t(v) + size_t(dj * int64_t(nx) + di);
        const float d = vnormal[3 * v] * vnormal[3 * u] + vnormal[3 * v + 1] * vnormal[3 * u + 1] + vnormal[3 * v + 2] * vnormal[3 * u + 2];
        cs = std::min(cs, d);
      }
    h.cones.insert(h.cones.end(), {vnormal[3 * v], vnormal[3 * v + 1], vnormal[3 * v + 2], std::max(-1.0f, cs * 0.999f)});
  }
  h.wedge_node = m.wedge_vertex;
  h.wedge_parent.assign(m.wedge_vertex.size(), kNone);
  std::vector<std::vector<uint32_t>> node_wedges(L);
  for (uint32_t w = 0; w < m.wedge_count(); ++w) node_wedges[m.wedge_vertex[w]].push_back(w);

  uint32_t collapses = 0;
  auto collapse = [&](uint32_t a, uint32_t b) {
    const uint32_t n = uint32_t(h.children.size() / 2);
    h.children.insert(h.children.end(), {a, b});
    const float* pa = &h.positions[3 * size_t(a)];
    const float* pb = &h.positions[3 * size_t(b)];
    const float d = dist(pa, pb);
    const uint64_t hn = hash4(o.seed + 3, n, 0, 0);
    float p[3];
    for (int k = 0; k < 3; ++k) p[k] = (pa[k] + pb[k]) * 0.5f + (unit(hn >> (8 * k)) - 0.5f) * 0.1f * d;
    h.positions.insert(h.positions.end(), p, p + 3);
    h.error_bound.push_back(std::max(h.error_bound[a], h.error_bound[b]) + d * 0.5f);
    h.qslim_error.push_back(d * d * 0.1f);
    float r = 0;
    for (uint32_t ch : {a, b}) r = std::max(r, h.spheres[4 * size_t(ch) + 3] + dist(&h.spheres[4 * size_t(ch)], p));
    h.spheres.insert(h.spheres.end(), {p[0], p[1], p[2], r * 1.0001f});
    float axis[3];
    for (int k = 0; k < 3; ++k) axis[k] = h.cones[4 * size_t(a) + size_t(k)] + h.cones[4 * size_t(b) + size_t(k)];
    normalize(axis);
    const float cs = std::min(merged_cos(axis, &h.cones[4 * size_t(a)]), merged_cos(axis, &h.cones[4 * size_t(b)]));
    h.cones.insert(h.cones.end(), {axis[0], axis[1], axis[2], cs});
    // Interior wedges: one per UV side present among the children's wedges.
    node_wedges.emplace_back();
    for (uint32_t side = 0; side < 2; ++side) {
      std::vector<uint32_t> members;
      for (uint32_t ch : {a, b})
        for (uint32_t w : node_wedges[ch])
          if (wedge_side[w] == side) members.push_back(w);
      if (members.empty()) continue;
      const uint32_t nw = uint32_t(h.wedge_node.size());
      h.wedge_node.push_back(n);
      h.wedge_parent.push_back(kNone);
      wedge_side.push_back(side);
      node_wedges[n].push_back(nw);
      for (uint32_t w : members) h.wedge_parent[w] = nw;
      const uint32_t Wm = m.wedge_count();
      auto avg = [&](const std::vector<float>& mesh_arr, std::vector<float>& int_arr, uint32_t comps, bool unitize) {
        std::vector<float> s(comps, 0.0f);
        for (uint32_t w : members)
          for (uint32_t k = 0; k < comps; ++k)
            s[k] += w < Wm ? mesh_arr[size_t(w) * comps + k] : int_arr[size_t(w - Wm) * comps + k];
        for (float& x : s) x /= float(members.size());
        if (unitize) normalize(s.data());
        int_arr.insert(int_arr.end(), s.begin(), s.end());
      };
      WedgeAttributes& iw = h.interior_wedges;
      if (mask & kAttrNormal) avg(m.wedges.normals, iw.normals, 3, true);
      if (mask & kAttrUV0) avg(m.wedges.uv0, iw.uv0, 2, false);
      if (mask & kAttrUV1) avg(m.wedges.uv1, iw.uv1, 2, false);
      if (mask & kAttrColor) avg(m.wedges.colors, iw.colors, 4, false);
      if (mask & kAttrWeights) avg(m.wedges.weights, iw.weights, 4, false);
      if (mask & kAttrJoints) {
        const uint32_t w = members[0];
        const uint16_t* j = w < Wm ? &m.wedges.joints[4 * size_t(w)] : &iw.joints[4 * size_t(w - Wm)];
        iw.joints.insert(iw.joints.end(), j, j + 4);
      }
    }
    h.order.push_back(n);
    ++collapses;
    return n;
  };
  // active[c]: the current cut of component c as a grid of node ids (row-major, w × hgt).
  struct Active {
    std::vector<uint32_t> ids;
    uint32_t w, hgt;
  };
  std::vector<Active> active(C);
  for (uint32_t c = 0; c < C; ++c) {
    active[c].w = nx;
    active[c].hgt = ny;
    for (uint32_t j = 0; j < ny; ++j)
      for (uint32_t i = 0; i < nx; ++i) active[c].ids.push_back(vid(c, i, j));
  }
  bool along_x = true;
  auto busy = [&] {
    for (const Active& ac : active)
      if (ac.w > 1 || ac.hgt > 1) return true;
    return false;
  };
  while (busy()) {
    for (uint32_t c = 0; c < C; ++c) {
      Active& ac = active[c];
      Active next;
      if (along_x && ac.w > 1) {
        next.w = (ac.w + 1) / 2;
        next.hgt = ac.hgt;
        for (uint32_t j = 0; j < ac.hgt; ++j)
          for (uint32_t i = 0; i < ac.w; i += 2)
            next.ids.push_back(i + 1 < ac.w ? collapse(ac.ids[j * ac.w + i], ac.ids[j * ac.w + i + 1]) : ac.ids[j * ac.w + i]);
      } else if (!along_x && ac.hgt > 1) {
        next.w = ac.w;
        next.hgt = (ac.hgt + 1) / 2;
        for (uint32_t j = 0; j < ac.hgt; j += 2)
          for (uint32_t i = 0; i < ac.w; ++i)
            next.ids.push_back(j + 1 < ac.hgt ? collapse(ac.ids[j * ac.w + i], ac.ids[(j + 1) * ac.w + i]) : ac.ids[j * ac.w + i]);
      } else {
        continue;
      }
      ac = next;
    }
    along_x = !along_x;
  }
  if (o.max_collapses < collapses) {
    // A partial hierarchy: keep the first collapses (their children were all made earlier).
    const uint32_t keep_nodes = L + o.max_collapses;
    h.children.resize(2 * size_t(keep_nodes));
    h.positions.resize(3 * size_t(keep_nodes));
    h.error_bound.resize(keep_nodes);
    h.qslim_error.resize(keep_nodes);
    h.spheres.resize(4 * size_t(keep_nodes));
    h.cones.resize(4 * size_t(keep_nodes));
    h.order.resize(o.max_collapses);
    size_t keep_wedges = m.wedge_count();
    while (keep_wedges < h.wedge_node.size() && h.wedge_node[keep_wedges] < keep_nodes) ++keep_wedges;
    const size_t kept_interior = keep_wedges - m.wedge_count();
    h.wedge_node.resize(keep_wedges);
    h.wedge_parent.resize(keep_wedges);
    for (uint32_t& p : h.wedge_parent)
      if (p != kNone && p >= keep_wedges) p = kNone;
    WedgeAttributes& iw = h.interior_wedges;
    if (!iw.normals.empty()) iw.normals.resize(3 * kept_interior);
    if (!iw.uv0.empty()) iw.uv0.resize(2 * kept_interior);
    if (!iw.uv1.empty()) iw.uv1.resize(2 * kept_interior);
    if (!iw.colors.empty()) iw.colors.resize(4 * kept_interior);
    if (!iw.joints.empty()) iw.joints.resize(4 * kept_interior);
    if (!iw.weights.empty()) iw.weights.resize(4 * kept_interior);
  }
  h.node_count = uint32_t(h.children.size() / 2);
  const uint32_t N = h.node_count;
  auto make_parents = [&] {
    h.parent.assign(N, kNone);
    for (uint32_t n = L; n < N; ++n) {
      h.parent[h.children[2 * size_t(n)]] = n;
      h.parent[h.children[2 * size_t(n) + 1]] = n;
    }
  };
  make_parents();
  // Random topological order: repeatedly pick a random ready collapse.
  auto random_order = [&](uint64_t salt) { return random_topological_order(h, o.seed * 977 + salt); };
  if (o.greedy_ids) {
    const std::vector<uint32_t> collapse_order = random_order(1);
    std::vector<uint32_t> new_id(N);
    for (uint32_t n = 0; n < L; ++n) new_id[n] = n;
    for (uint32_t i = 0; i < collapse_order.size(); ++i) new_id[collapse_order[i]] = L + i;
    auto remap_node = [&](uint32_t n) { return n == kNone ? kNone : new_id[n]; };
    Hierarchy r = h;
    for (uint32_t n = 0; n < N; ++n) {
      const uint32_t m2 = new_id[n];
      for (int k = 0; k < 2; ++k) r.children[2 * size_t(m2) + size_t(k)] = remap_node(h.children[2 * size_t(n) + size_t(k)]);
      for (int k = 0; k < 3; ++k) r.positions[3 * size_t(m2) + size_t(k)] = h.positions[3 * size_t(n) + size_t(k)];
      r.error_bound[m2] = h.error_bound[n];
      r.qslim_error[m2] = h.qslim_error[n];
      for (int k = 0; k < 4; ++k) r.spheres[4 * size_t(m2) + size_t(k)] = h.spheres[4 * size_t(n) + size_t(k)];
      for (int k = 0; k < 4; ++k) r.cones[4 * size_t(m2) + size_t(k)] = h.cones[4 * size_t(n) + size_t(k)];
    }
    for (uint32_t i = 0; i < h.order.size(); ++i) r.order[i] = L + i;
    // Interior wedges follow their nodes' new numbering.
    const uint32_t Wm = m.wedge_count(), W = uint32_t(h.wedge_node.size());
    std::vector<uint32_t> wedges;
    for (uint32_t w = Wm; w < W; ++w) wedges.push_back(w);
    std::stable_sort(wedges.begin(), wedges.end(), [&](uint32_t x, uint32_t y) { return new_id[h.wedge_node[x]] < new_id[h.wedge_node[y]]; });
    std::vector<uint32_t> new_w(W);
    for (uint32_t w = 0; w < Wm; ++w) new_w[w] = w;
    for (uint32_t i = 0; i < wedges.size(); ++i) new_w[wedges[i]] = Wm + i;
    for (uint32_t w = 0; w < W; ++w) {
      r.wedge_node[new_w[w]] = remap_node(h.wedge_node[w]);
      r.wedge_parent[new_w[w]] = h.wedge_parent[w] == kNone ? kNone : new_w[h.wedge_parent[w]];
    }
    auto permute = [&](const std::vector<float>& in, std::vector<float>& out, uint32_t comps) {
      for (uint32_t w = Wm; w < W; ++w)
        for (uint32_t k = 0; k < comps; ++k) out[size_t(new_w[w] - Wm) * comps + k] = in[size_t(w - Wm) * comps + k];
    };
    if (mask & kAttrNormal) permute(h.interior_wedges.normals, r.interior_wedges.normals, 3);
    if (mask & kAttrUV0) permute(h.interior_wedges.uv0, r.interior_wedges.uv0, 2);
    if (mask & kAttrUV1) permute(h.interior_wedges.uv1, r.interior_wedges.uv1, 2);
    if (mask & kAttrColor) permute(h.interior_wedges.colors, r.interior_wedges.colors, 4);
    if (mask & kAttrWeights) permute(h.interior_wedges.weights, r.interior_wedges.weights, 4);
    if (mask & kAttrJoints)
      for (uint32_t w = Wm; w < W; ++w)
        for (uint32_t k = 0; k < 4; ++k)
          r.interior_wedges.joints[size_t(new_w[w] - Wm) * 4 + k] = h.interior_wedges.joints[size_t(w - Wm) * 4 + k];
    h = r;
    make_parents();
  }
  if (o.shuffle_order) h.order = random_order(0);
  // Face deaths: the deepest lowest common ancestor of the corners' leaves.
  std::vector<uint32_t> pos(N, kNone), depth(N, 0);
  for (uint32_t i = 0; i < h.order.size(); ++i) pos[h.order[i]] = i;
  for (uint32_t i = uint32_t(h.order.size()); i-- > 0;) {
    const uint32_t n = h.order[i];
    for (int k = 0; k < 2; ++k) depth[h.children[2 * size_t(n) + size_t(k)]] = depth[n] + 1;
  }
  auto lca = [&](uint32_t x, uint32_t y) {
    while (x != y) {
      if (depth[x] < depth[y]) std::swap(x, y);
      if (h.parent[x] == kNone) return kNone;
      x = h.parent[x];
    }
    return x;
  };
  for (uint32_t f = 0; f < m.face_count(); ++f) {
    uint32_t v[3];
    for (int k = 0; k < 3; ++k) v[k] = m.wedge_vertex[m.corners[3 * size_t(f) + size_t(k)]];
    uint32_t best = kNone;
    for (auto [x, y] : {std::pair{v[0], v[1]}, std::pair{v[1], v[2]}, std::pair{v[0], v[2]}}) {
      const uint32_t l = lca(x, y);
      if (l != kNone && (best == kNone || pos[l] < pos[best])) best = l;
    }
    h.face_death.push_back(best);
  }
  if (o.quadrics)
    for (uint32_t n = 0; n < N; ++n)
      for (int k = 0; k < 10; ++k) h.quadrics.push_back(double(unit(hash4(o.seed + 5, n, uint64_t(k), 0))) * 4.0 - 1.0);
  if (o.extras) {
    Partition faces{"left half", kPartitionFaces, {}};
    for (uint32_t f = 0; f < m.face_count(); ++f)
      if (m.face_material[f] == 0) faces.ids.push_back(f);
    Partition nodes{"last collapses", kPartitionNodes, {}};
    for (size_t i = h.order.size() >= 5 ? h.order.size() - 5 : 0; i < h.order.size(); ++i) nodes.ids.push_back(h.order[i]);
    a.partitions = {faces, nodes, Partition{"user kind", 7, {1, 2, 3, 99999}}};
    a.journal = "{\"edits\":[{\"op\":\"reorder\",\"node\":5,\"note\":\"caf\xC3\xA9\"}]}";
    a.metadata = {"synthetic/grid.obj", "{\"seed\":" + std::to_string(o.seed) + "}", "semisimp-test 1"};
  }
  return a;
}

// The assets the format tests run over: plain, shuffled order, several components (with
// builder-like ids too), partial hierarchies, no attributes, many attributes, leaves only.
std::vector<SyntheticOptions> synthetic_variety() {
  std::vector<SyntheticOptions> v;
  v.push_back({});
  SyntheticOptions s;
  s.shuffle_order = true;
  s.seed = 3;
  v.push_back(s);
  s = {};
  s.components = 3;
  s.nx = 5;
  s.ny = 4;
  v.push_back(s);
  s.greedy_ids = true;  // the same, ids in the order a greedy builder would give them
  v.push_back(s);
  s = {};
  s.max_collapses = 20;  // partial: several roots, faces no collapse removes
  s.shuffle_order = true;
  v.push_back(s);
  s = {};
  s.attributes = 0;
  s.seam = false;
  s.quadrics = false;
  s.extras = false;
  v.push_back(s);
  s = {};
  s.attributes = kAttrNormal | kAttrUV1 | kAttrJoints;
  s.nx = 2;
  s.ny = 2;
  v.push_back(s);
  s = {};
  s.max_collapses = 0;  // leaves only
  v.push_back(s);
  return v;
}

std::vector<uint32_t> cut_faces(const Asset& a, uint32_t lod) {
  const Hierarchy& h = a.hierarchy;
  const uint32_t L = h.leaf_count;
  std::vector<uint32_t> pos(h.node_count, kNone);
  for (uint32_t i = 0; i < h.order.size(); ++i) pos[h.order[i]] = i;
  auto applied = [&](uint32_t n) { return n != kNone && n >= L && pos[n] < lod; };
  std::vector<uint32_t> out;
  for (uint32_t f = 0; f < a.mesh.face_count(); ++f) {
    if (a.mesh.corners[3 * size_t(f)] == kNone) continue;
    uint32_t w[3], n[3];
    for (int k = 0; k < 3; ++k) {
      w[k] = a.mesh.corners[3 * size_t(f) + size_t(k)];
      while (applied(h.parent[h.wedge_node[w[k]]]) && h.wedge_parent[w[k]] != kNone) w[k] = h.wedge_parent[w[k]];
      n[k] = h.wedge_node[w[k]];
    }
    if (n[0] != n[1] && n[1] != n[2] && n[0] != n[2]) out.insert(out.end(), {f, w[0], w[1], w[2]});
  }
  return out;
}

namespace {

template <class T>
bool diff(std::ostringstream& s, const char* name, const std::vector<T>& a, const std::vector<T>& b) {
  if (a.size() != b.size()) {
    s << name << ": sizes " << a.size() << " vs " << b.size();
    return true;
  }
  for (size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(&a[i], &b[i], sizeof(T)) != 0) {
      s << name << "[" << i << "]: " << +a[i] << " vs " << +b[i];
      return true;
    }
  return false;
}

bool diff_attrs(std::ostringstream& s, const char* part, const WedgeAttributes& a, const WedgeAttributes& b) {
  s << part << " ";
  return diff(s, "normals", a.normals, b.normals) || diff(s, "uv0", a.uv0, b.uv0) || diff(s, "uv1", a.uv1, b.uv1) ||
         diff(s, "colors", a.colors, b.colors) || diff(s, "joints", a.joints, b.joints) ||
         diff(s, "weights", a.weights, b.weights);
}

}  // namespace

std::string first_difference(const Asset& a, const Asset& b) {
  std::ostringstream s;
  const Hierarchy &ha = a.hierarchy, &hb = b.hierarchy;
  if (ha.leaf_count != hb.leaf_count || ha.node_count != hb.node_count || a.mesh.attributes != b.mesh.attributes) {
    s << "counts/mask differ";
    return s.str();
  }
  if (diff(s, "mesh.positions", a.mesh.positions, b.mesh.positions) ||
      diff(s, "wedge_vertex", a.mesh.wedge_vertex, b.mesh.wedge_vertex) ||
      diff_attrs(s, "mesh", a.mesh.wedges, b.mesh.wedges) || diff(s, "corners", a.mesh.corners, b.mesh.corners) ||
      diff(s, "face_material", a.mesh.face_material, b.mesh.face_material) || diff(s, "children", ha.children, hb.children) ||
      diff(s, "parent", ha.parent, hb.parent) || diff(s, "positions", ha.positions, hb.positions) ||
      diff(s, "error_bound", ha.error_bound, hb.error_bound) || diff(s, "qslim_error", ha.qslim_error, hb.qslim_error) ||
      diff(s, "spheres", ha.spheres, hb.spheres) || diff(s, "cones", ha.cones, hb.cones) ||
      diff(s, "quadrics", ha.quadrics, hb.quadrics) || diff(s, "wedge_node", ha.wedge_node, hb.wedge_node) ||
      diff(s, "wedge_parent", ha.wedge_parent, hb.wedge_parent) ||
      diff_attrs(s, "interior", ha.interior_wedges, hb.interior_wedges) ||
      diff(s, "face_death", ha.face_death, hb.face_death) || diff(s, "order", ha.order, hb.order))
    return s.str();
  if (!(a.mesh.materials == b.mesh.materials)) return "materials differ";
  if (!(a.partitions == b.partitions)) return "partitions differ";
  if (a.journal != b.journal) return "journal differs";
  if (!(a.metadata == b.metadata)) return "metadata differs";
  return "";
}

double vector_angle(const float* a, const float* b) {
  const double cx = double(a[1]) * b[2] - double(a[2]) * b[1], cy = double(a[2]) * b[0] - double(a[0]) * b[2],
               cz = double(a[0]) * b[1] - double(a[1]) * b[0];
  const double d = double(a[0]) * b[0] + double(a[1]) * b[1] + double(a[2]) * b[2];
  return std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), d);
}

namespace {

double ulp(float v) { return double(std::nextafter(std::fabs(v), INFINITY)) - double(std::fabs(v)); }

std::string fail(const char* what, size_t index, double got, double bound) {
  std::ostringstream s;
  s << what << " of element " << index << ": " << got << " vs bound " << bound;
  return s.str();
}

/// Steps of a box over `values` (stride `stride`, components [first, first + comps)).
double grid_step(const std::vector<const std::vector<float>*>& arrays, size_t stride, size_t k, uint32_t bits) {
  double lo = INFINITY, hi = -INFINITY;
  for (const auto* a : arrays)
    for (size_t i = k; i < a->size(); i += stride) {
      lo = std::min(lo, double((*a)[i]));
      hi = std::max(hi, double((*a)[i]));
    }
  return hi > lo ? (hi - lo) / double((1u << bits) - 1) * (1 + 1e-6) : 0;
}

}  // namespace

std::string check_within_bounds(const Asset& a, const Asset& d, const EncodeOptions& o) {
  const Hierarchy &ha = a.hierarchy, &hd = d.hierarchy;
  // Ids and unquantized data: exact.
  Asset ids_a = a, ids_d = d;
  for (Asset* x : {&ids_a, &ids_d}) {
    Hierarchy& h = x->hierarchy;
    h.positions.clear();
    h.error_bound.clear();
    h.qslim_error.clear();
    h.spheres.clear();
    h.cones.clear();
    x->mesh.positions.clear();
    for (WedgeAttributes* w : {&x->mesh.wedges, &h.interior_wedges}) {
      w->normals.clear();
      w->uv0.clear();
      w->uv1.clear();
    }
  }
  if (std::string diff = first_difference(ids_a, ids_d); !diff.empty()) return "exact part: " + diff;
  if (d.mesh.positions.size() != a.mesh.positions.size() || hd.positions.size() != ha.positions.size() ||
      hd.spheres.size() != ha.spheres.size() || hd.cones.size() != ha.cones.size())
    return "array sizes differ";
  if (!d.mesh.positions.empty() && std::memcmp(d.mesh.positions.data(), hd.positions.data(), d.mesh.positions.size() * 4) != 0)
    return "mesh positions are not the leaves' rows";

  double step[3];
  for (size_t k = 0; k < 3; ++k) {
    // The box covers positions (stride 3) and sphere centres (stride 4).
    double lo = INFINITY, hi = -INFINITY;
    for (uint32_t n = 0; n < ha.node_count; ++n)
      for (float v : {ha.positions[3 * n + k], ha.spheres[4 * n + k]}) {
        lo = std::min(lo, double(v));
        hi = std::max(hi, double(v));
      }
    step[k] = hi > lo ? (hi - lo) / double((1u << o.position_bits) - 1) * (1 + 1e-6) : 0;
  }
  const double rel = std::ldexp(1.0, -int(o.scalar_mantissa_bits));
  float top = 0;  // the largest coordinate magnitude of the box
  for (float v : ha.positions) top = std::max(top, std::fabs(v));
  for (size_t i = 0; i < ha.spheres.size(); ++i)
    if (i % 4 != 3) top = std::max(top, std::fabs(ha.spheres[i]));
  top *= 1.0001f;
  for (uint32_t n = 0; n < ha.node_count; ++n) {
    for (int k = 0; k < 3; ++k) {
      const float x = ha.positions[3 * n + k], y = hd.positions[3 * n + k];
      const double bound = 0.5 * step[k] + ulp(x);
      if (std::fabs(double(x) - double(y)) > bound) return fail("position", n, std::fabs(double(x) - double(y)), bound);
    }
    const double e = ha.error_bound[n], ed = hd.error_bound[n];
    if (ed < e || ed > e * (1 + rel) + 1e-45) return fail("error bound (rounded up)", n, ed, e);
    const double q = std::fabs(ha.qslim_error[n]), qd = std::fabs(hd.qslim_error[n]);
    if (qd < q || qd > q * (1 + rel) + 1e-45) return fail("quadric error (rounded up)", n, qd, q);
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double dc = double(ha.spheres[4 * n + k]) - double(hd.spheres[4 * n + k]);
      if (std::fabs(dc) > 0.5 * step[k] + ulp(ha.spheres[4 * n + k])) return fail("sphere centre", n, std::fabs(dc), 0.5 * step[k]);
      d2 += dc * dc;
    }
    const double need = double(ha.spheres[4 * n + 3]) + std::sqrt(d2);
    if (double(hd.spheres[4 * n + 3]) < need) return fail("sphere radius (must contain the original)", n, hd.spheres[4 * n + 3], need);
    // At most the radius plus half the grid cell's diagonal (+ulps), rounded up.
    const double most = (double(ha.spheres[4 * n + 3]) + 0.5 * std::sqrt(step[0] * step[0] + step[1] * step[1] + step[2] * step[2]) +
                         4 * ulp(top)) * (1 + rel);
    if (double(hd.spheres[4 * n + 3]) > most) return fail("sphere radius (too large)", n, hd.spheres[4 * n + 3], most);
    const float* ca = &ha.cones[4 * n];
    const float* cd = &hd.cones[4 * n];
    if (cd[3] > -1) {
      if (ca[3] <= -1) return fail("cone (original has no culling)", n, cd[3], -1);
      const double theta = std::acos(double(ca[3])), theta_d = std::acos(double(cd[3]));
      const double axis_error = vector_angle(ca, cd);
      if (theta_d + 1e-12 < theta + axis_error) return fail("cone (must contain the original)", n, theta_d, theta + axis_error);
      // Not much wider: the axis error bound, the sin(θ/2) code step, the 1e-6 rad slack.
      const double widening = 1.5 * 2.0 / double((1u << o.cone_bits) - 1) + 2.0 / 65535 / std::cos(theta_d / 2) + 2e-6;
      if (theta_d - theta > widening) return fail("cone (widened too much)", n, theta_d - theta, widening);
    }
  }
  const double normal_bound = 1.5 * 2.0 / double((1u << o.normal_bits) - 1);
  for (const auto& [orig, dec] : {std::pair{&a.mesh.wedges.normals, &d.mesh.wedges.normals},
                                  std::pair{&ha.interior_wedges.normals, &hd.interior_wedges.normals}}) {
    if (orig->size() != dec->size()) return "normal array sizes differ";
    for (size_t i = 0; i < orig->size(); i += 3) {
      const double err = vector_angle(&(*orig)[i], &(*dec)[i]);
      if (err > normal_bound) return fail("normal", i / 3, err, normal_bound);
    }
  }
  for (int set = 0; set < 2; ++set) {
    const std::vector<float>* pa[2] = {set ? &a.mesh.wedges.uv1 : &a.mesh.wedges.uv0, set ? &ha.interior_wedges.uv1 : &ha.interior_wedges.uv0};
    const std::vector<float>* pd[2] = {set ? &d.mesh.wedges.uv1 : &d.mesh.wedges.uv0, set ? &hd.interior_wedges.uv1 : &hd.interior_wedges.uv0};
    for (size_t k = 0; k < 2; ++k) {
      const double st = grid_step({pa[0], pa[1]}, 2, k, o.uv_bits);
      for (int part = 0; part < 2; ++part) {
        if (pa[part]->size() != pd[part]->size()) return "uv array sizes differ";
        for (size_t i = k; i < pa[part]->size(); i += 2) {
          const double err = std::fabs(double((*pa[part])[i]) - double((*pd[part])[i]));
          if (err > 0.5 * st + ulp((*pa[part])[i])) return fail(set ? "uv1" : "uv0", i / 2, err, 0.5 * st);
        }
      }
    }
  }
  return "";
}

}  // namespace semisimp::format::test
