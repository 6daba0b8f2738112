// Validation of .lodh content, shared by encode (refusing bad assets), both decoders and
// View::open (refusing bad files).
//
// It runs over spans (detail::Core) so the same code checks an Asset's vectors and a
// memory-mapped file in place. Everything is O(size) with one pass per array:
//  * acyclicity needs no graph search: the order list must be a permutation of the interior
//    nodes in which both children of a node come strictly before it, and a strict order of
//    positions admits no cycle; with "each node is a child of at most one node" the
//    children arrays then form a binary forest;
//  * the wedge hierarchy is checked against the node hierarchy (a wedge's parent is a wedge
//    of its node's parent), so it is acyclic by the same argument.
// Messages name the array, the element and what was expected.
#include <cmath>

#include "internal.h"

namespace semisimp::format {
namespace detail {
namespace {

Status size_error(const char* what, size_t actual, uint64_t expected) {
  return make_error(StatusCode::kInvalidData, "%s has %zu values, expected %llu", what, actual,
                    (unsigned long long)expected);
}

Status check_finite(std::span<const float> v, const char* what, uint32_t per) {
  for (size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      return make_error(StatusCode::kInvalidData, "%s of element %zu (component %zu) is not finite", what, i / per, i % per);
  return Status::Ok();
}

}  // namespace

std::vector<uint32_t> parents_from_children(uint32_t node_count, std::span<const uint32_t> children) {
  std::vector<uint32_t> parent(node_count, kNone);
  for (uint32_t n = 0; n < node_count; ++n)
    for (int k = 0; k < 2; ++k) {
      uint32_t c = children[2 * size_t(n) + size_t(k)];
      if (c != kNone) parent[c] = n;
    }
  return parent;
}

namespace {
// A list of N - L entries (the order list, the build order) holds every interior node once,
// each after both of its children. Children must be in range (checked before for the order list).
Status check_interior_list(const char* what, uint32_t L, uint32_t N, std::span<const uint32_t> children,
                           std::span<const uint32_t> list) {
  std::vector<uint32_t> position(N - L, kNone);
  for (uint32_t i = 0; i < N - L; ++i) {
    const uint32_t n = list[i];
    if (n < L || n >= N)
      return make_error(StatusCode::kInvalidData, "%s entry %u is node %u, not an interior node [%u, %u)", what, i, n, L, N);
    if (position[n - L] != kNone)
      return make_error(StatusCode::kInvalidData, "%s entry %u repeats node %u (first at entry %u)", what, i, n,
                        position[n - L]);
    position[n - L] = i;
  }
  for (uint32_t n = L; n < N; ++n)
    for (int k = 0; k < 2; ++k) {
      const uint32_t ch = children[2 * size_t(n) + size_t(k)];
      if (ch >= L && ch < N && position[ch - L] >= position[n - L])
        return make_error(StatusCode::kInvalidData,
                          "%s entry %u is node %u, before its child %u (entry %u): children must come first "
                          "(a cycle or an order violation)",
                          what, position[n - L], n, ch, position[ch - L]);
    }
  return Status::Ok();
}
}  // namespace

Status validate_structure(const Core& c) {
  const uint32_t L = c.leaf_count, N = c.node_count, Wm = c.mesh_wedge_count, W = c.wedge_count, F = c.face_count;
  if (L > N) return make_error(StatusCode::kInvalidData, "leaf count %u exceeds node count %u", L, N);
  if (Wm > W) return make_error(StatusCode::kInvalidData, "mesh wedge count %u exceeds wedge count %u", Wm, W);
  const uint32_t I = N - L;
  if (c.children.size() != 2 * uint64_t(N)) return size_error("children", c.children.size(), 2 * uint64_t(N));
  if (!c.parent.empty() && c.parent.size() != N) return size_error("parent", c.parent.size(), N);
  if (c.order.size() != I) return size_error("order list", c.order.size(), I);
  if (c.wedge_node.size() != W) return size_error("wedge_node", c.wedge_node.size(), W);
  if (c.wedge_parent.size() != W) return size_error("wedge_parent", c.wedge_parent.size(), W);
  if (c.corners.size() != 3 * uint64_t(F)) return size_error("corners", c.corners.size(), 3 * uint64_t(F));
  if (c.face_material.size() != F) return size_error("face_material", c.face_material.size(), F);
  if (c.face_death.size() != F) return size_error("face_death", c.face_death.size(), F);

  std::vector<uint32_t> owner(N, kNone);  // the parent each node gets from the children arrays
  for (uint32_t n = 0; n < N; ++n) {
    const uint32_t a = c.children[2 * size_t(n)], b = c.children[2 * size_t(n) + 1];
    if (n < L) {
      if (a != kNone || b != kNone)
        return make_error(StatusCode::kInvalidData, "leaf %u has children (%u, %u), expected none", n, a, b);
      continue;
    }
    for (uint32_t ch : {a, b}) {
      if (ch >= N)
        return make_error(StatusCode::kInvalidData, "interior node %u: child %u is out of range (node count %u)", n, ch, N);
      if (ch == n) return make_error(StatusCode::kInvalidData, "interior node %u is its own child (a cycle)", n);
      if (owner[ch] != kNone)
        return make_error(StatusCode::kInvalidData, "node %u is a child of both node %u and node %u", ch, owner[ch], n);
      owner[ch] = n;
    }
  }
  SEMISIMP_RETURN_IF_ERROR(check_interior_list("order list", L, N, c.children, c.order));
  if (!c.parent.empty())
    for (uint32_t n = 0; n < N; ++n)
      if (c.parent[n] != owner[n])
        return make_error(StatusCode::kInvalidData, "parent of node %u is %u, its children arrays say %u", n, c.parent[n],
                          owner[n]);
  for (uint32_t w = 0; w < W; ++w) {
    const uint32_t n = c.wedge_node[w];
    if (w < Wm ? n >= L : (n < L || n >= N))
      return make_error(StatusCode::kInvalidData, "%s wedge %u belongs to node %u, expected %s", w < Wm ? "mesh" : "interior",
                        w, n, w < Wm ? "a leaf" : "an interior node");
    const uint32_t p = c.wedge_parent[w];
    if (p == kNone) continue;
    if (p < Wm || p >= W)
      return make_error(StatusCode::kInvalidData, "wedge %u has parent wedge %u, expected an interior wedge [%u, %u)", w, p,
                        Wm, W);
    if (c.wedge_node[p] != owner[n])
      return make_error(StatusCode::kInvalidData,
                        "wedge %u (node %u) has parent wedge %u of node %u, expected a wedge of node %u (its node's parent)",
                        w, n, p, c.wedge_node[p], owner[n]);
  }
  for (uint32_t f = 0; f < F; ++f) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t w = c.corners[3 * size_t(f) + size_t(k)];
      if (w >= Wm)
        return make_error(StatusCode::kInvalidData, "face %u corner %d is wedge %u, expected a mesh wedge (< %u)", f, k, w, Wm);
    }
    if (c.face_material[f] >= c.material_count)
      return make_error(StatusCode::kInvalidData, "face %u has material %u, material count is %u", f, c.face_material[f],
                        c.material_count);
    const uint32_t d = c.face_death[f];
    if (d != kNone && (d < L || d >= N))
      return make_error(StatusCode::kInvalidData, "face %u dies at node %u, expected an interior node [%u, %u) or none", f, d,
                        L, N);
  }
  return Status::Ok();
}

Status validate_values(const Core& c) {
  const uint64_t N = c.node_count, W = c.wedge_count;
  if (c.positions.size() != 3 * N) return size_error("node positions", c.positions.size(), 3 * N);
  if (c.error_bound.size() != N) return size_error("error_bound", c.error_bound.size(), N);
  if (c.qslim_error.size() != N) return size_error("qslim_error", c.qslim_error.size(), N);
  if (c.spheres.size() != 4 * N) return size_error("spheres", c.spheres.size(), 4 * N);
  if (c.cones.size() != 4 * N) return size_error("cones", c.cones.size(), 4 * N);
  if (!c.quadrics.empty() && c.quadrics.size() != 10 * N) return size_error("quadrics", c.quadrics.size(), 10 * N);
  SEMISIMP_RETURN_IF_ERROR(check_finite(c.positions, "position", 3));
  SEMISIMP_RETURN_IF_ERROR(check_finite(c.error_bound, "error_bound", 1));
  SEMISIMP_RETURN_IF_ERROR(check_finite(c.qslim_error, "qslim_error", 1));
  SEMISIMP_RETURN_IF_ERROR(check_finite(c.spheres, "sphere", 4));
  SEMISIMP_RETURN_IF_ERROR(check_finite(c.cones, "cone", 4));
  for (size_t i = 0; i < c.quadrics.size(); ++i)
    if (!std::isfinite(c.quadrics[i]))
      return make_error(StatusCode::kInvalidData, "quadric of node %zu (coefficient %zu) is not finite", i / 10, i % 10);
  for (uint64_t n = 0; n < N; ++n) {
    if (c.error_bound[n] < 0)
      return make_error(StatusCode::kInvalidData, "error_bound of node %llu is %g, expected >= 0", (unsigned long long)n,
                        double(c.error_bound[n]));
    if (c.spheres[4 * n + 3] < 0)
      return make_error(StatusCode::kInvalidData, "sphere radius of node %llu is %g, expected >= 0", (unsigned long long)n,
                        double(c.spheres[4 * n + 3]));
    const float cs = c.cones[4 * n + 3];
    if (cs < -1 || cs > 1)
      return make_error(StatusCode::kInvalidData, "cone cosine of node %llu is %g, expected in [-1, 1]",
                        (unsigned long long)n, double(cs));
    if (n >= c.leaf_count && c.children.size() == 2 * N)
      for (int k = 0; k < 2; ++k) {
        const uint32_t ch = c.children[2 * n + uint64_t(k)];
        if (ch < N && c.error_bound[ch] > c.error_bound[n])
          return make_error(StatusCode::kInvalidData,
                            "error_bound is not monotone: node %llu has %g, less than its child %u's %g",
                            (unsigned long long)n, double(c.error_bound[n]), ch, double(c.error_bound[ch]));
      }
  }
  for (int a = 0; a < 6; ++a) {
    const bool on = (c.attributes & kAttributeBits[a]) != 0;
    const uint64_t expected = on ? W * kAttributeComponents[a] : 0;
    const size_t actual = a == 4 ? c.joints[0].size() + c.joints[1].size() : c.attr_f[a][0].size() + c.attr_f[a][1].size();
    if (actual != expected) return size_error(kAttributeNames[a], actual, expected);
    if (a != 4)
      for (int part = 0; part < 2; ++part)
        SEMISIMP_RETURN_IF_ERROR(check_finite(c.attr_f[a][part], kAttributeNames[a], kAttributeComponents[a]));
  }
  return Status::Ok();
}

Status validate_utf8(const std::string& text, const char* what) {
  const auto* s = reinterpret_cast<const uint8_t*>(text.data());
  const size_t n = text.size();
  for (size_t i = 0; i < n;) {
    const uint8_t b = s[i];
    size_t len;
    uint32_t cp;
    if (b < 0x80) { ++i; continue; }
    if ((b & 0xE0) == 0xC0) { len = 2; cp = b & 0x1F; }
    else if ((b & 0xF0) == 0xE0) { len = 3; cp = b & 0x0F; }
    else if ((b & 0xF8) == 0xF0) { len = 4; cp = b & 0x07; }
    else return make_error(StatusCode::kInvalidData, "%s is not UTF-8: byte %zu is %02X", what, i, b);
    if (i + len > n) return make_error(StatusCode::kInvalidData, "%s is not UTF-8: sequence at byte %zu is cut", what, i);
    for (size_t k = 1; k < len; ++k) {
      if ((s[i + k] & 0xC0) != 0x80)
        return make_error(StatusCode::kInvalidData, "%s is not UTF-8: byte %zu is not a continuation", what, i + k);
      cp = (cp << 6) | (s[i + k] & 0x3F);
    }
    static constexpr uint32_t kMin[5] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < kMin[len] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF))
      return make_error(StatusCode::kInvalidData, "%s is not UTF-8: invalid code point at byte %zu", what, i);
    i += len;
  }
  return Status::Ok();
}

Status validate_partitions(const std::vector<Partition>& partitions, uint32_t face_count, uint32_t node_count) {
  for (size_t i = 0; i < partitions.size(); ++i) {
    const Partition& p = partitions[i];
    const uint32_t bound = p.kind == kPartitionFaces ? face_count : p.kind == kPartitionNodes ? node_count : kNone;
    if (bound == kNone) continue;
    for (size_t k = 0; k < p.ids.size(); ++k)
      if (p.ids[k] >= bound)
        return make_error(StatusCode::kInvalidData, "partition %zu (\"%.64s\") id %zu is %u, expected < %u (%s count)", i,
                          p.name.c_str(), k, p.ids[k], bound, p.kind == kPartitionFaces ? "face" : "node");
  }
  return Status::Ok();
}

Status validate_build_order(uint32_t L, uint32_t N, std::span<const uint32_t> children,
                            std::span<const uint32_t> build_order) {
  if (build_order.empty()) return Status::Ok();
  if (build_order.size() != N - L) return size_error("build order", build_order.size(), N - L);
  return check_interior_list("build order", L, N, children, build_order);
}

Status validate_materials(const std::vector<Material>& materials) {
  for (size_t i = 0; i < materials.size(); ++i) {
    const Material& m = materials[i];
    const float values[6] = {m.base_color[0], m.base_color[1], m.base_color[2], m.base_color[3], m.metallic, m.roughness};
    for (float v : values)
      if (!std::isfinite(v)) return make_error(StatusCode::kInvalidData, "material %zu has a non-finite parameter", i);
    if (m.texture_texcoord > 1)
      return make_error(StatusCode::kInvalidData, "material %zu uses texcoord %u, expected 0 or 1", i, m.texture_texcoord);
  }
  return Status::Ok();
}

Core core_of(const Asset& a) {
  const Hierarchy& h = a.hierarchy;
  Core c;
  c.leaf_count = h.leaf_count;
  c.node_count = h.node_count;
  c.mesh_wedge_count = a.mesh.wedge_count();
  c.wedge_count = h.wedge_count();
  c.face_count = a.mesh.face_count();
  c.material_count = uint32_t(a.mesh.materials.size());
  c.attributes = a.mesh.attributes;
  c.children = h.children;
  c.parent = h.parent;
  c.order = h.order;
  c.wedge_node = h.wedge_node;
  c.wedge_parent = h.wedge_parent;
  c.corners = a.mesh.corners;
  c.face_material = a.mesh.face_material;
  c.face_death = h.face_death;
  c.positions = h.positions;
  c.error_bound = h.error_bound;
  c.qslim_error = h.qslim_error;
  c.spheres = h.spheres;
  c.cones = h.cones;
  c.quadrics = h.quadrics;
  const WedgeAttributes* parts[2] = {&a.mesh.wedges, &h.interior_wedges};
  for (int p = 0; p < 2; ++p) {
    c.attr_f[0][p] = parts[p]->normals;
    c.attr_f[1][p] = parts[p]->uv0;
    c.attr_f[2][p] = parts[p]->uv1;
    c.attr_f[3][p] = parts[p]->colors;
    c.attr_f[5][p] = parts[p]->weights;
    c.joints[p] = parts[p]->joints;
  }
  return c;
}

}  // namespace detail

Status validate(const Asset& a) {
  using namespace detail;
  const Mesh& m = a.mesh;
  const Hierarchy& h = a.hierarchy;
  if (m.positions.size() % 3) return make_error(StatusCode::kInvalidData, "mesh positions: %zu values, not a multiple of 3", m.positions.size());
  if (m.corners.size() % 3) return make_error(StatusCode::kInvalidData, "mesh corners: %zu values, not a multiple of 3", m.corners.size());
  if (m.vertex_count() != h.leaf_count)
    return make_error(StatusCode::kInvalidData, "hierarchy leaf_count %u differs from the mesh's %u vertices", h.leaf_count,
                      m.vertex_count());
  if (h.positions.size() != 3 * uint64_t(h.node_count))
    return size_error("hierarchy positions", h.positions.size(), 3 * uint64_t(h.node_count));
  if (h.parent.size() != h.node_count) return size_error("hierarchy parent", h.parent.size(), h.node_count);
  if (h.wedge_node.size() < m.wedge_vertex.size())
    return size_error("hierarchy wedge_node", h.wedge_node.size(), m.wedge_vertex.size());
  if (h.leaf_count <= h.node_count && !m.positions.empty() &&
      std::memcmp(m.positions.data(), h.positions.data(), m.positions.size() * sizeof(float)) != 0)
    for (size_t i = 0; i < m.positions.size(); ++i)
      if (std::memcmp(&m.positions[i], &h.positions[i], sizeof(float)) != 0)
        return make_error(StatusCode::kInvalidData, "leaf %zu: hierarchy position differs from the mesh vertex", i / 3);
  for (size_t w = 0; w < m.wedge_vertex.size(); ++w)
    if (m.wedge_vertex[w] != h.wedge_node[w])
      return make_error(StatusCode::kInvalidData, "mesh wedge %zu: wedge_vertex %u differs from hierarchy wedge_node %u", w,
                        m.wedge_vertex[w], h.wedge_node[w]);
  if (m.attributes & ~uint32_t(kAttrAll))
    return make_error(StatusCode::kInvalidData, "attribute mask %08X has unknown bits", m.attributes);
  const WedgeAttributes* parts[2] = {&m.wedges, &h.interior_wedges};
  const uint64_t counts[2] = {m.wedge_vertex.size(), h.wedge_node.size() - m.wedge_vertex.size()};
  for (int p = 0; p < 2; ++p) {
    const size_t sizes[6] = {parts[p]->normals.size(), parts[p]->uv0.size(),    parts[p]->uv1.size(),
                             parts[p]->colors.size(),  parts[p]->joints.size(), parts[p]->weights.size()};
    for (int k = 0; k < 6; ++k) {
      const uint64_t expected = (m.attributes & kAttributeBits[k]) ? counts[p] * kAttributeComponents[k] : 0;
      if (sizes[k] != expected)
        return make_error(StatusCode::kInvalidData, "%s wedge %s: %zu values, expected %llu", p ? "interior" : "mesh",
                          kAttributeNames[k], sizes[k], (unsigned long long)expected);
    }
  }
  const Core core = core_of(a);
  SEMISIMP_RETURN_IF_ERROR(validate_structure(core));
  SEMISIMP_RETURN_IF_ERROR(validate_values(core));
  SEMISIMP_RETURN_IF_ERROR(validate_materials(m.materials));
  SEMISIMP_RETURN_IF_ERROR(validate_partitions(a.partitions, m.face_count(), h.node_count));
  SEMISIMP_RETURN_IF_ERROR(validate_build_order(h.leaf_count, h.node_count, h.children, h.build_order));
  SEMISIMP_RETURN_IF_ERROR(validate_utf8(a.journal, "journal"));
  SEMISIMP_RETURN_IF_ERROR(validate_utf8(a.metadata.build_options, "build options"));
  return Status::Ok();
}

}  // namespace semisimp::format
