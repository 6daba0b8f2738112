// Geometric manipulation after Li & Watson, "Semiautomatic Simplification" (2001), §5.3:
// a cut node moves by δ; the change spreads to its neighbours in the current cut (δ_i =
// B(i)·δ with a user-shaped Bézier falloff over r edges), to its ancestors (its quadric is
// redefined from the planes of its faces in the cut, each ancestor's is the sum of its
// children's again and its position that sum's minimizer, by the builder's placement of
// Garland & Heckbert 1997) and to its descendants: directly (a local frame at the node, z
// from the averaged normals of its cut faces and y from one projected edge, before and
// after; descendants kept as detail vectors in that frame, so they turn as well as move) or
// attenuated (the direct motion times t = sqrt(ε_c/ε_m), ε the collapse's quadric error,
// so leaves stay).
//
// The cut is queried locally: a cut node's faces are the live original faces around the
// leaves of its subtree (vertex-face lists), each corner's cut node found by walking up
// from its leaf. A move costs O(patches touched × depth + ancestors + descendants moved),
// never O(model), and so does the update of the bounds it changes (error, spheres, cones:
// update_bounds below); the vertex-face lists are built once (prepare_moves or the first
// move, O(faces)). preview_move runs the same move and puts every value back.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "bounds_merge.h"
#include "edit_internal.h"
#include "quadric.h"

namespace semisimp {
namespace {

using detail::Quadric;

std::string num(uint64_t x) { return std::to_string(x); }

struct Frame {
  double x[3], y[3], z[3];
  bool ok = false;
};

void cross(const double a[3], const double b[3], double out[3]) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}
double dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
bool normalize(double v[3]) {
  double l = std::sqrt(dot(v, v));
  if (!(l > 1e-300)) return false;
  v[0] /= l, v[1] /= l, v[2] /= l;
  return true;
}

// The unit normal and area of triangle abc; false when it is degenerate.
bool triangle_normal(const float* a, const float* b, const float* c, double n[3], double* area) {
  double e1[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
  double e2[3] = {double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
  cross(e1, e2, n);
  double len = std::sqrt(dot(n, n));
  if (!(len > 0)) return false;
  n[0] /= len, n[1] /= len, n[2] /= len;
  *area = 0.5 * len;
  return true;
}

// The area-weighted quadric of the plane of triangle abc (zero when degenerate).
Quadric face_quadric(const float* a, const float* b, const float* c) {
  double n[3], area;
  if (!triangle_normal(a, b, c, n, &area)) return Quadric{};
  return Quadric::plane(n, -(n[0] * a[0] + n[1] * a[1] + n[2] * a[2]), area);
}

double bezier(float c1, float c2, double t) {
  double u = 1 - t;
  return u * u * u + 3 * u * u * t * c1 + 3 * u * t * t * c2;
}

const char* descendants_name(MoveOptions::Descendants d) {
  switch (d) {
    case MoveOptions::Descendants::kNone: return "none";
    case MoveOptions::Descendants::kDirect: return "direct";
    case MoveOptions::Descendants::kAttenuated: return "attenuated";
  }
  return "none";
}

// Local queries on the cut at position P.
struct CutQuery {
  const EditSession::Impl& s;
  uint32_t P;

  uint32_t cut_node_of_leaf(uint32_t v) const {
    uint32_t n = v;
    for (uint32_t p = s.h.parent[n].value; p != ~0u && s.applied(p, P); p = s.h.parent[p].value) n = p;
    return n;
  }
  bool alive(uint32_t f) const {
    uint32_t d = s.h.face_death[f].value;
    return d != ~0u && !s.applied(d, P);
  }
  // Leaves of the subtree of n.
  void leaves(uint32_t n, std::vector<uint32_t>& out) const {
    out.clear();
    std::vector<uint32_t> stack{n};
    while (!stack.empty()) {
      uint32_t x = stack.back();
      stack.pop_back();
      if (x < s.L()) {
        out.push_back(x);
        continue;
      }
      stack.push_back(s.h.children[2 * size_t(x)].value);
      stack.push_back(s.h.children[2 * size_t(x) + 1].value);
    }
  }
  // The live faces around cut node n, with their three corners' cut nodes.
  void faces(uint32_t n, std::vector<uint32_t>& faces_out, std::vector<uint32_t>& corners_out) const {
    std::vector<uint32_t> lv;
    leaves(n, lv);
    faces_out.clear();
    corners_out.clear();
    for (uint32_t v : lv)
      for (uint32_t i = s.vf_start[v]; i < s.vf_start[v + 1]; ++i) {
        uint32_t f = s.vf_faces[i];
        if (!alive(f)) continue;
        faces_out.push_back(f);
        for (int k = 0; k < 3; ++k) corners_out.push_back(cut_node_of_leaf(s.mesh.corner_vertex(FaceId(f), k).value));
      }
  }
};

const float* pos(const EditSession::Impl& s, uint32_t n) { return &s.h.position[3 * size_t(n)]; }

// A node's stored quadric (10 doubles: a00 a01 a02 a11 a12 a22 b0 b1 b2 c) as a Quadric.
Quadric load_quadric(const std::vector<double>& a, uint32_t n) {
  const double* q = &a[10 * size_t(n)];
  Quadric r;
  r.a00 = q[0], r.a01 = q[1], r.a02 = q[2], r.a11 = q[3], r.a12 = q[4], r.a22 = q[5];
  r.b0 = q[6], r.b1 = q[7], r.b2 = q[8], r.c = q[9];
  return r;
}
void store_quadric(std::vector<double>& a, uint32_t n, const Quadric& r) {
  double* q = &a[10 * size_t(n)];
  q[0] = r.a00, q[1] = r.a01, q[2] = r.a02, q[3] = r.a11, q[4] = r.a12, q[5] = r.a22;
  q[6] = r.b0, q[7] = r.b1, q[8] = r.b2, q[9] = r.c;
}

// The local frame at cut node n (Li & Watson §5.3) from its faces (corner cut nodes, current
// positions) and the edge to its lowest-id neighbour.
Frame frame_at(const EditSession::Impl& s, uint32_t n, const std::vector<uint32_t>& corners) {
  Frame fr;
  double z[3] = {0, 0, 0};
  uint32_t nb = ~0u;
  for (size_t i = 0; i + 2 < corners.size(); i += 3) {
    double nrm[3], area;
    if (triangle_normal(pos(s, corners[i]), pos(s, corners[i + 1]), pos(s, corners[i + 2]), nrm, &area))
      z[0] += nrm[0], z[1] += nrm[1], z[2] += nrm[2];
    for (int k = 0; k < 3; ++k)
      if (corners[i + k] != n) nb = std::min(nb, corners[i + k]);
  }
  if (nb == ~0u || !normalize(z)) return fr;
  const float *p = pos(s, n), *q = pos(s, nb);
  double e[3] = {double(q[0]) - p[0], double(q[1]) - p[1], double(q[2]) - p[2]};
  double along = dot(e, z);
  double y[3] = {e[0] - along * z[0], e[1] - along * z[1], e[2] - along * z[2]};
  if (!normalize(y)) return fr;
  double x[3];
  cross(y, z, x);
  for (int k = 0; k < 3; ++k) fr.x[k] = x[k], fr.y[k] = y[k], fr.z[k] = z[k];
  fr.ok = true;
  return fr;
}

// Bounds of one node as the history stores them: error bound, sphere (4), cone (4).
constexpr size_t kBoundFloats = 9;
void read_bounds(const Hierarchy& h, uint32_t n, float* out) {
  out[0] = h.error_bound[n];
  std::copy_n(&h.sphere[4 * size_t(n)], 4, out + 1);
  std::copy_n(&h.cone[4 * size_t(n)], 4, out + 5);
}
void write_bounds(Hierarchy& h, uint32_t n, const float* in) {
  h.error_bound[n] = in[0];
  std::copy_n(in + 1, 4, &h.sphere[4 * size_t(n)]);
  std::copy_n(in + 5, 4, &h.cone[4 * size_t(n)]);
}

using detail::kPi;

}  // namespace

void EditSession::Impl::ensure_adjacency() {
  if (!vf_start.empty()) return;
  const uint32_t V = L(), F = mesh.face_count();
  vf_start.assign(V + 1, 0);
  for (uint32_t f = 0; f < F; ++f)
    for (int k = 0; k < 3; ++k) ++vf_start[mesh.corner_vertex(FaceId(f), k).value + 1];
  for (uint32_t v = 0; v < V; ++v) vf_start[v + 1] += vf_start[v];
  vf_faces.assign(vf_start[V], 0);
  std::vector<uint32_t> fill(vf_start.begin(), vf_start.end() - 1);
  for (uint32_t f = 0; f < F; ++f)
    for (int k = 0; k < 3; ++k) vf_faces[fill[mesh.corner_vertex(FaceId(f), k).value]++] = f;
}

void EditSession::Impl::ensure_quadrics() {
  if (!h.quadric.empty()) return;
  // A file stored without quadrics: the face planes (area weighted) of each leaf, summed up
  // the tree. The builder's boundary and seam planes are not recomputed.
  const uint32_t N = h.node_count();
  std::vector<Quadric> q(N);
  for (uint32_t f = 0; f < mesh.face_count(); ++f) {
    const float* p[3];
    for (int k = 0; k < 3; ++k) p[k] = &mesh.positions[3 * size_t(mesh.corner_vertex(FaceId(f), k).value)];
    Quadric pq = face_quadric(p[0], p[1], p[2]);
    for (int k = 0; k < 3; ++k) q[mesh.corner_vertex(FaceId(f), k).value] += pq;
  }
  for (uint32_t n = L(); n < N; ++n) q[n] = q[h.children[2 * size_t(n)].value] + q[h.children[2 * size_t(n) + 1].value];
  h.quadric.resize(10 * size_t(N));
  for (uint32_t n = 0; n < N; ++n) store_quadric(h.quadric, n, q[n]);
}

void EditSession::Impl::apply_geometry(const EditChange& c, bool after) {
  const std::vector<float>& p = after ? c.pos_after : c.pos_before;
  for (size_t i = 0; i < c.pos_nodes.size(); ++i) {
    uint32_t n = c.pos_nodes[i];
    for (int k = 0; k < 3; ++k) {
      h.position[3 * size_t(n) + k] = p[3 * i + k];
      if (n < L()) mesh.positions[3 * size_t(n) + k] = p[3 * i + k];
    }
  }
  const std::vector<double>& q = after ? c.quadric_after : c.quadric_before;
  for (size_t i = 0; i < c.quadric_nodes.size(); ++i)
    std::copy(q.begin() + 10 * i, q.begin() + 10 * i + 10, h.quadric.begin() + 10 * size_t(c.quadric_nodes[i]));
  const std::vector<float>& b = after ? c.bounds_after : c.bounds_before;
  for (size_t i = 0; i < c.bound_nodes.size(); ++i) write_bounds(h, c.bound_nodes[i], &b[kBoundFloats * i]);
  if (!c.pos_nodes.empty() && c.bound_nodes.empty()) bounds_dirty = true;  // a move made without bounds
}

// Bounds after a move. A node's bounds depend only on the positions in its subtree (and, for
// a leaf's cone, on its incident faces), so a move changes the bounds of the moved nodes, of
// the leaves sharing a face with a moved leaf (their cones) and of every ancestor of those.
// Leaves are recomputed exactly as compute_bounds does (hierarchy_bounds.cpp: the same face
// normals, summed in face-id order); interior nodes bottom-up from their children's stored
// bounds by the recurrences hierarchy_graft.cpp uses for new nodes, with a child's stored
// error bound standing in for its R: conservative and monotone, possibly a little looser
// than a full compute_bounds (which would cost O(model): 0.3-0.5 s on 1.1M faces).
void EditSession::Impl::update_bounds(EditChange& c) {
  const uint32_t N = h.node_count();
  if (h.error_bound.size() != N || h.sphere.size() != 4 * size_t(N) || h.cone.size() != 4 * size_t(N)) {
    bounds_dirty = true;  // no bounds to update: compute_bounds at the next read
    return;
  }
  ensure_adjacency();
  const uint32_t mark = new_epoch();
  std::vector<uint32_t>& nodes = c.bound_nodes;
  nodes.clear();
  auto add = [&](uint32_t n) {
    for (; n != ~0u && stamp[n] != mark; n = h.parent[n].value) {
      stamp[n] = mark;
      nodes.push_back(n);
    }
  };
  for (uint32_t n : c.pos_nodes) {
    add(n);
    if (n >= L()) continue;
    for (uint32_t i = vf_start[n]; i < vf_start[n + 1]; ++i)
      for (int k = 0; k < 3; ++k) add(mesh.corner_vertex(FaceId(vf_faces[i]), k).value);
  }
  std::sort(nodes.begin(), nodes.end());  // children before parents
  c.bounds_before.resize(kBoundFloats * nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) read_bounds(h, nodes[i], &c.bounds_before[kBoundFloats * i]);
  for (uint32_t n : nodes) {
    if (n < L()) leaf_bounds(n);
    else interior_bounds(n);
  }
  c.bounds_after.resize(kBoundFloats * nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) read_bounds(h, nodes[i], &c.bounds_after[kBoundFloats * i]);
}

void EditSession::Impl::leaf_bounds(uint32_t v) {
  // As compute_bounds: the unit normals of the non-degenerate incident faces, their sum's
  // direction as the axis and the widest of them from it as the half-angle.
  double sum[3] = {0, 0, 0};
  bool has = false;
  auto normal = [&](uint32_t f, double n[3]) {
    uint32_t c[3];
    for (int k = 0; k < 3; ++k) c[k] = mesh.corner_vertex(FaceId(f), k).value;
    if (c[0] == c[1] || c[1] == c[2] || c[0] == c[2]) return false;
    const float *p0 = &mesh.positions[3 * size_t(c[0])], *p1 = &mesh.positions[3 * size_t(c[1])],
                *p2 = &mesh.positions[3 * size_t(c[2])];
    double e1[3] = {double(p1[0]) - p0[0], double(p1[1]) - p0[1], double(p1[2]) - p0[2]};
    double e2[3] = {double(p2[0]) - p0[0], double(p2[1]) - p0[1], double(p2[2]) - p0[2]};
    cross(e1, e2, n);
    double l = std::sqrt(dot(n, n));
    if (!(l > 0)) return false;
    n[0] /= l, n[1] /= l, n[2] /= l;
    return true;
  };
  for (uint32_t i = vf_start[v]; i < vf_start[v + 1]; ++i) {
    double n[3];
    if (!normal(vf_faces[i], n)) continue;
    has = true;
    for (int k = 0; k < 3; ++k) sum[k] += n[k];
  }
  double axis[3] = {0, 0, 1}, angle = has ? 0.0 : -1.0;
  const double l = std::sqrt(dot(sum, sum));
  if (has && l > 1e-9) {
    for (int k = 0; k < 3; ++k) axis[k] = sum[k] / l;
    double min_dot = 1.0;
    for (uint32_t i = vf_start[v]; i < vf_start[v + 1]; ++i) {
      double n[3];
      if (normal(vf_faces[i], n)) min_dot = std::min(min_dot, dot(axis, n));
    }
    angle = std::acos(std::clamp(min_dot, -1.0, 1.0)) + 1e-6;
  } else if (has) {
    angle = kPi;
  }
  h.error_bound[v] = 0.0f;
  for (int k = 0; k < 3; ++k) h.sphere[4 * size_t(v) + k] = h.position[3 * size_t(v) + k];
  h.sphere[4 * size_t(v) + 3] = 0.0f;
  for (int k = 0; k < 3; ++k) h.cone[4 * size_t(v) + k] = float(axis[k]);
  h.cone[4 * size_t(v) + 3] = angle < 0 ? 1.0f : angle >= kPi ? -1.0f : float(std::cos(std::min(angle, kPi)));
}

void EditSession::Impl::interior_bounds(uint32_t n) { detail::bound_from_children(h, n); }

EditChange EditSession::Impl::apply_move(NodeId node, const float delta[3], const MoveOptions& o) {
  Impl& s = *this;
  const uint32_t P = s.position;
  s.require_cut_nodes({node}, P, "move");
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(delta[k])) throw Error(ErrorCode::kInvalidArgument, "move: delta must be finite");
  if (!std::isfinite(o.falloff[0]) || !std::isfinite(o.falloff[1]))
    throw Error(ErrorCode::kInvalidArgument, "move: falloff control values must be finite");
  if (o.radius > 1000) throw Error(ErrorCode::kInvalidArgument, "move: radius " + num(o.radius) + " exceeds 1000 edges");
  s.ensure_adjacency();
  if (o.ancestors) s.ensure_quadrics();
  CutQuery cq{s, P};

  // 1. Neighbour propagation: breadth-first over the cut's edges, distance < radius.
  std::vector<uint32_t> moved{node.value};
  std::vector<double> weight{1.0};
  std::vector<std::vector<uint32_t>> corners_of(1);  // faces around each moved node
  std::vector<uint32_t> faces;
  const uint32_t mark = s.new_epoch();
  s.stamp[node.value] = mark;
  cq.faces(node.value, faces, corners_of[0]);
  if (o.radius > 1) {
    std::vector<size_t> frontier{0}, next;  // indices into `moved`
    std::vector<uint32_t> found;
    for (uint32_t d = 1; d < o.radius && !frontier.empty(); ++d) {
      found.clear();
      for (size_t xi : frontier)
        for (uint32_t c : corners_of[xi])
          if (s.stamp[c] != mark) {
            s.stamp[c] = mark;
            found.push_back(c);
          }
      std::sort(found.begin(), found.end());  // deterministic order
      const double w = bezier(o.falloff[0], o.falloff[1], double(d) / double(o.radius));
      next.clear();
      for (uint32_t c : found) {
        next.push_back(moved.size());
        moved.push_back(c);
        weight.push_back(w);
        corners_of.emplace_back();
        cq.faces(c, faces, corners_of.back());
      }
      frontier.swap(next);
    }
  }

  EditChange change;
  // Records a node's position before it changes (each node once).
  const uint32_t seen = s.new_epoch();
  auto touch = [&](uint32_t n) {
    if (s.stamp[n] == seen) return;
    s.stamp[n] = seen;
    change.pos_nodes.push_back(n);
    for (int k = 0; k < 3; ++k) change.pos_before.push_back(s.h.position[3 * size_t(n) + k]);
  };

  // 2. Frames before the move (descendant propagation).
  const bool with_desc = o.descendants != MoveOptions::Descendants::kNone;
  std::vector<Frame> before(moved.size());
  std::vector<std::array<double, 3>> old_pos(moved.size());
  for (size_t i = 0; i < moved.size(); ++i) {
    const float* p = pos(s, moved[i]);
    old_pos[i] = {p[0], p[1], p[2]};
    if (with_desc) before[i] = frame_at(s, moved[i], corners_of[i]);
  }
  // 3. The moves themselves.
  for (size_t i = 0; i < moved.size(); ++i) {
    touch(moved[i]);
    for (int k = 0; k < 3; ++k) s.h.position[3 * size_t(moved[i]) + k] = float(old_pos[i][k] + weight[i] * delta[k]);
  }
  // 4. Descendants: detail vectors in the frame before, re-expressed in the frame after.
  if (with_desc) {
    std::vector<uint32_t> stack;
    for (size_t i = 0; i < moved.size(); ++i) {
      const uint32_t m = moved[i];
      if (m < s.L()) continue;
      Frame a = frame_at(s, m, corners_of[i]), b = before[i];
      const bool rotate = a.ok && b.ok;
      const double* o0 = old_pos[i].data();
      const float* pm = pos(s, m);
      const double em = s.h.qslim_error[m];
      stack.assign({s.h.children[2 * size_t(m)].value, s.h.children[2 * size_t(m) + 1].value});
      while (!stack.empty()) {
        uint32_t d = stack.back();
        stack.pop_back();
        if (d >= s.L()) {
          stack.push_back(s.h.children[2 * size_t(d)].value);
          stack.push_back(s.h.children[2 * size_t(d) + 1].value);
        }
        double t = 1;
        if (o.descendants == MoveOptions::Descendants::kAttenuated) {
          t = em > 0 ? std::sqrt(std::max(0.0, double(s.h.qslim_error[d])) / em) : 0.0;
          t = std::min(t, 1.0);
          if (d < s.L() || t == 0) continue;  // leaves (ε = 0) stay
        }
        float* pd = &s.h.position[3 * size_t(d)];
        double rel[3] = {pd[0] - o0[0], pd[1] - o0[1], pd[2] - o0[2]};
        double target[3];
        if (rotate) {
          double v[3] = {dot(rel, b.x), dot(rel, b.y), dot(rel, b.z)};
          for (int k = 0; k < 3; ++k) target[k] = pm[k] + v[0] * a.x[k] + v[1] * a.y[k] + v[2] * a.z[k];
        } else {
          for (int k = 0; k < 3; ++k) target[k] = pm[k] + rel[k];
        }
        touch(d);
        for (int k = 0; k < 3; ++k) pd[k] = float(pd[k] + t * (target[k] - pd[k]));
      }
    }
  }
  // 5. Ancestors: redefined quadrics of the moved nodes, sums and placements above them.
  if (o.ancestors) {
    const uint32_t qmark = s.new_epoch();
    std::vector<uint32_t> up;
    auto save_quadric = [&](uint32_t n) {
      change.quadric_nodes.push_back(n);
      change.quadric_before.insert(change.quadric_before.end(), s.h.quadric.begin() + 10 * size_t(n),
                                   s.h.quadric.begin() + 10 * size_t(n) + 10);
    };
    for (size_t i = 0; i < moved.size(); ++i) {
      const uint32_t m = moved[i];
      Quadric q;
      const std::vector<uint32_t>& c = corners_of[i];
      for (size_t j = 0; j + 2 < c.size(); j += 3) q += face_quadric(pos(s, c[j]), pos(s, c[j + 1]), pos(s, c[j + 2]));
      s.stamp[m] = qmark;
      save_quadric(m);
      store_quadric(s.h.quadric, m, q);
      for (uint32_t p = s.h.parent[m].value; p != ~0u && s.stamp[p] != qmark; p = s.h.parent[p].value) {
        s.stamp[p] = qmark;
        up.push_back(p);
      }
    }
    std::sort(up.begin(), up.end());  // children before parents
    for (uint32_t p : up) {
      save_quadric(p);
      const uint32_t a = s.h.children[2 * size_t(p)].value, b = s.h.children[2 * size_t(p) + 1].value;
      Quadric q = load_quadric(s.h.quadric, a) + load_quadric(s.h.quadric, b);
      store_quadric(s.h.quadric, p, q);
      double u[3] = {pos(s, a)[0], pos(s, a)[1], pos(s, a)[2]}, v[3] = {pos(s, b)[0], pos(s, b)[1], pos(s, b)[2]};
      double x[3];
      detail::place(q, u, v, x, s.grid);
      touch(p);
      for (int k = 0; k < 3; ++k) s.h.position[3 * size_t(p) + k] = float(x[k]);
    }
    for (uint32_t n : change.quadric_nodes)
      change.quadric_after.insert(change.quadric_after.end(), s.h.quadric.begin() + 10 * size_t(n),
                                  s.h.quadric.begin() + 10 * size_t(n) + 10);
  }
  for (uint32_t n : change.pos_nodes) {
    for (int k = 0; k < 3; ++k) change.pos_after.push_back(s.h.position[3 * size_t(n) + k]);
    if (n < s.L())
      for (int k = 0; k < 3; ++k) s.mesh.positions[3 * size_t(n) + k] = s.h.position[3 * size_t(n) + k];
  }
  change.position_before = change.position_after = P;
  return change;
}

void EditSession::move(NodeId node, const float delta[3], const MoveOptions& o) {
  Impl& s = *impl_;
  EditChange change = s.apply_move(node, delta, o);
  s.update_bounds(change);
  s.last_moved.clear();
  for (uint32_t n : change.pos_nodes) s.last_moved.push_back(NodeId(n));
  std::sort(s.last_moved.begin(), s.last_moved.end());
  change.record = {{"op", "move"},
                   {"at", {{"position", s.position}}},
                   {"node", node.value},
                   {"delta", {delta[0], delta[1], delta[2]}},
                   {"radius", o.radius},
                   {"falloff", {o.falloff[0], o.falloff[1]}},
                   {"ancestors", o.ancestors},
                   {"descendants", descendants_name(o.descendants)}};
  s.undo.push_back(std::move(change));
  s.redo.clear();
  s.debug_check();
}

void EditSession::preview_move(NodeId node, const float delta[3], const MoveOptions& o, std::vector<NodeId>* nodes,
                               std::vector<float>* positions) {
  Impl& s = *impl_;
  const bool dirty = s.bounds_dirty;
  EditChange change = s.apply_move(node, delta, o);
  s.apply_geometry(change, false);  // back to the state before, bit for bit
  s.bounds_dirty = dirty;           // the bounds were never changed
  std::vector<uint32_t> idx(change.pos_nodes.size());
  for (uint32_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::sort(idx.begin(), idx.end(), [&](uint32_t a, uint32_t b) { return change.pos_nodes[a] < change.pos_nodes[b]; });
  nodes->resize(idx.size());
  positions->resize(3 * idx.size());
  for (size_t i = 0; i < idx.size(); ++i) {
    (*nodes)[i] = NodeId(change.pos_nodes[idx[i]]);
    std::copy_n(&change.pos_after[3 * size_t(idx[i])], 3, &(*positions)[3 * i]);
  }
}

void EditSession::prepare_moves() {
  impl_->ensure_adjacency();
  if (!impl_->h.quadric.empty() || impl_->h.node_count() == 0) return;
  impl_->ensure_quadrics();
}

const std::vector<NodeId>& EditSession::last_moved_nodes() const { return impl_->last_moved; }

}  // namespace semisimp
