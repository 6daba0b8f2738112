// Tables of the cluster-granular cut (ClusterCut; cluster_cut.cpp), built once per
// hierarchy at load (LoadOptions::cluster_max_leaves).
//
// Method: clustered progressive meshes (Yoon, Salomon, Gayle & Manocha 2004, "Quick-VDR":
// a cluster hierarchy over progressive meshes; Sander & Mitchell 2005, "Progressive
// Buffers": per-cluster static vertex and index buffers changed by precomputed records).
// The clusters are the maximal subtrees of at most S leaves; the nodes above them stay split.
// Within a cluster the cut is a prefix of its interior nodes sorted by effective error bound
// (a node's bound raised to its descendants', so the order is monotone and every prefix is
// downward closed: a valid cut of the cluster). Four layouts make a prefix step a short list
// of writes:
//  * face slots: the faces whose death node is in cluster c get the slots [face_lo[c],
//    face_lo[c + 1]), latest death first, so the faces alive at prefix p are the first
//    alive(c, p) of the range; faces dying above the clusters (always alive) come last;
//  * the side order: every index-buffer entry (3 · slot + corner) of every face ever alive,
//    sorted by its leaf's depth-first rank and then by the leaf wedge's depth-first rank in
//    the wedge forest, so the entries under any node form one contiguous range [side, end);
//  * vertex slots are chains of wedges (as the slider layout's): slot s starts at leaf wedge
//    s, and at a collapse each wedge of the node takes over the slot of its child wedge with
//    the most corners; a step's vertex records say which slots show which wedge at which node;
//  * per step (seq entry = one collapse) the index writes of the collapse and of its split:
//    the entries in its range whose slot changes (the corners of the other child wedges), of
//    faces drawn after the step or dying outside the cluster. A face dying in the cluster is
//    not written while dead: the entries it owns then hold the values of the prefix it died
//    at, which is the prefix it comes back at, and those owned by other clusters are written
//    by theirs (for them it dies outside), so every drawn face's entries are current.
// Built by simulating each cluster's sequence once: O(Σ steps' ranges) = O(corners × depth in
// the cluster) time, O(corners + writes) memory.
#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "internal.h"

namespace semisimp::runtime {

namespace {

// The smallest sphere containing spheres a and b (centre, radius; model units).
void merge_spheres(const float* a, const float* b, float* out) {
  const double d[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
  const double dist = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  if (dist + b[3] <= a[3]) {
    std::copy(a, a + 4, out);
    return;
  }
  if (dist + a[3] <= b[3]) {
    std::copy(b, b + 4, out);
    return;
  }
  const double r = 0.5 * (dist + a[3] + b[3]);
  const double t = (r - a[3]) / dist;
  for (int i = 0; i < 3; ++i) out[i] = float(a[i] + t * d[i]);
  // Rounded centres: grow by a relative 1e-6 so both inputs stay inside.
  out[3] = float(r * (1 + 1e-6) + 1e-30);
}

}  // namespace

void build_cluster_tables(HierarchyData& d, uint32_t S) {
  using CT = HierarchyData::ClusterTables;
  d.ct = CT{};
  const uint32_t N = d.N, L = d.L, W = d.W, F = d.F;
  if (S == 0 || N == 0) return;
  for (uint32_t w = 0; w < W; ++w)
    if (d.wedge_parent[w] != kNone && d.wedge_node[d.wedge_parent[w]] != d.parent[d.wedge_node[w]]) return;
  CT t;
  t.max_leaves = S;
  // Clusters, top-down (parents have greater ids).
  t.cluster_of.assign(N, kNone);
  for (uint32_t n = N; n-- > 0;) {
    const uint32_t p = d.parent[n];
    if (p != kNone && t.cluster_of[p] != kNone) t.cluster_of[n] = t.cluster_of[p];
    else if (d.node_span[n] <= S) {
      t.cluster_of[n] = uint32_t(t.root.size());
      t.root.push_back(n);
    }
  }
  const uint32_t K = uint32_t(t.root.size());
  if (K == 0) return;
  t.leaves.resize(K);
  for (uint32_t c = 0; c < K; ++c) t.leaves[c] = d.node_span[t.root[c]];
  // Effective bounds and enclosing spheres, bottom-up.
  std::vector<float> eff(d.error_bound.begin(), d.error_bound.end());
  std::vector<float> enc(d.spheres.begin(), d.spheres.end());
  for (uint32_t n = L; n < N; ++n) {
    if (t.cluster_of[n] == kNone) continue;
    for (int k = 0; k < 2; ++k) {
      const uint32_t ch = d.children[2 * size_t(n) + k];
      eff[n] = std::max(eff[n], eff[ch]);
      float m[4];
      merge_spheres(&enc[4 * size_t(n)], &enc[4 * size_t(ch)], m);
      std::copy(m, m + 4, &enc[4 * size_t(n)]);
    }
  }
  t.sphere.resize(4 * size_t(K));
  for (uint32_t c = 0; c < K; ++c) std::copy_n(&enc[4 * size_t(t.root[c])], 4, &t.sphere[4 * size_t(c)]);
  // Sequences: interior nodes of each cluster by (effective bound, id).
  t.seq_offset.assign(size_t(K) + 1, 0);
  for (uint32_t n = L; n < N; ++n)
    if (t.cluster_of[n] != kNone) ++t.seq_offset[t.cluster_of[n] + 1];
  for (uint32_t c = 0; c < K; ++c) t.seq_offset[c + 1] += t.seq_offset[c];
  t.seq.resize(t.seq_offset[K]);
  {
    std::vector<uint32_t> cur(t.seq_offset.begin(), t.seq_offset.end() - 1);
    for (uint32_t n = L; n < N; ++n)
      if (t.cluster_of[n] != kNone) t.seq[cur[t.cluster_of[n]]++] = n;
  }
  t.place.assign(N, kNone);
  t.bound.resize(t.seq.size());
  for (uint32_t c = 0; c < K; ++c) {
    auto b = t.seq.begin() + t.seq_offset[c], e = t.seq.begin() + t.seq_offset[c + 1];
    std::sort(b, e, [&](uint32_t x, uint32_t y) { return eff[x] < eff[y] || (eff[x] == eff[y] && x < y); });
    for (uint32_t i = t.seq_offset[c]; i < t.seq_offset[c + 1]; ++i) {
      t.place[t.seq[i]] = i - t.seq_offset[c];
      t.bound[i] = eff[t.seq[i]];
    }
  }
  // Face slots: per cluster by death place, latest first (stable by id); then the faces alive
  // at every cut (dying above the clusters or never).
  std::vector<uint32_t> face_cluster(F, kNone);
  t.face_lo.assign(size_t(K) + 2, 0);
  for (uint32_t f = 0; f < F; ++f) {
    const uint32_t death = d.face_death[f];
    if (death != kNone && death < L) continue;  // never alive
    const uint32_t c = death == kNone ? K : (t.cluster_of[death] == kNone ? K : t.cluster_of[death]);
    face_cluster[f] = c;
    ++t.face_lo[c + 1];
  }
  for (uint32_t c = 0; c <= K; ++c) t.face_lo[c + 1] += t.face_lo[c];
  t.slots = t.face_lo[K + 1];
  t.slot_face.resize(t.slots);
  {
    std::vector<uint32_t> cur(t.face_lo.begin(), t.face_lo.end() - 1);
    for (uint32_t f = 0; f < F; ++f)
      if (face_cluster[f] != kNone) t.slot_face[cur[face_cluster[f]]++] = f;
  }
  t.alive_offset.assign(size_t(K) + 1, 0);
  for (uint32_t c = 0; c < K; ++c) {
    auto b = t.slot_face.begin() + t.face_lo[c], e = t.slot_face.begin() + t.face_lo[c + 1];
    std::stable_sort(b, e, [&](uint32_t x, uint32_t y) { return t.place[d.face_death[x]] > t.place[d.face_death[y]]; });
    t.alive_offset[c + 1] = t.alive_offset[c] + t.size(c) + 1;
  }
  t.alive.assign(t.alive_offset[K], 0);
  for (uint32_t c = 0; c < K; ++c) {
    // alive(c, p) = faces of the range with death place ≥ p.
    uint32_t* a = &t.alive[t.alive_offset[c]];
    for (uint32_t s = t.face_lo[c]; s < t.face_lo[c + 1]; ++s) ++a[t.place[d.face_death[t.slot_face[s]]]];
    uint32_t acc = 0;
    for (uint32_t p = t.size(c) + 1; p-- > 0;) {
      acc += a[p];
      a[p] = acc;
    }
  }
  // Index entries at prefix 0 and the side array (by leaf rank, then leaf-wedge rank).
  const size_t E = 3 * size_t(t.slots);
  t.leaf_index.resize(E);
  for (uint32_t s = 0; s < t.slots; ++s)
    for (uint32_t k = 0; k < 3; ++k) t.leaf_index[3 * size_t(s) + k] = d.corners[3 * size_t(t.slot_face[s]) + k];
  std::vector<uint32_t> rank_start(size_t(L) + 1, 0);
  for (size_t e = 0; e < E; ++e) ++rank_start[d.node_lo[d.wedge_node[t.leaf_index[e]]] + 1];
  for (uint32_t r = 0; r < L; ++r) rank_start[r + 1] += rank_start[r];
  t.side.resize(E);
  {
    std::vector<uint32_t> cur(rank_start.begin(), rank_start.end() - 1);
    for (size_t e = 0; e < E; ++e) t.side[cur[d.node_lo[d.wedge_node[t.leaf_index[e]]]]++] = uint32_t(e);
    for (uint32_t r = 0; r < L; ++r)
      std::sort(t.side.begin() + rank_start[r], t.side.begin() + rank_start[r + 1], [&](uint32_t x, uint32_t y) {
        const uint32_t wx = d.wedge_lo[t.leaf_index[x]], wy = d.wedge_lo[t.leaf_index[y]];
        return wx < wy || (wx == wy && x < y);
      });
  }
  // Faces: internal (corners and death in one cluster) or cross.
  std::vector<uint8_t> internal(t.slots, 0);
  {
    for (uint32_t sl = 0; sl < t.slots; ++sl) {
      uint32_t o[3];
      for (uint32_t k = 0; k < 3; ++k) o[k] = t.cluster_of[d.wedge_node[t.leaf_index[3 * size_t(sl) + k]]];
      const uint32_t dc = face_cluster[t.slot_face[sl]];
      internal[sl] = o[0] == o[1] && o[1] == o[2] && (dc == o[0] || dc == K);
    }
  }
  // Cross faces that no reachable configuration turns need no test at run time. A corner's
  // wedge is one of its chain (its leaf wedge and the parent wedges while their nodes are in
  // its cluster; for a corner in the face's death cluster only below the death node, since
  // the face is drawn only while that is not applied); a face with two corners at one node
  // is not drawn. The corners of one cluster move together (one prefix), those of different
  // clusters independently: if no such combination turns the face, it is "safe" (a superset
  // of the reachable combinations, so conservative); a chain that ends at a wedge without
  // parent below its cluster's root (drawn at an ancestor's position) is never safe.
  std::vector<uint8_t> safe(t.slots, 0);
  // Node x is y or an ancestor of y (leaf intervals: y's inside x's; HierarchyData::node_contains
  // only tests y's first leaf, which an ancestor of x also passes).
  auto contains = [&](uint32_t x, uint32_t y) {
    const uint32_t off = d.node_lo[y] - d.node_lo[x];
    return off < d.node_span[x] && d.node_span[y] <= d.node_span[x] - off;
  };
  {
    std::vector<uint32_t> chain[3], events;
    std::vector<std::array<uint32_t, 3>> states[3];
    for (uint32_t sl = 0; sl < t.slots; ++sl) {
      if (internal[sl]) continue;
      const uint32_t f = t.slot_face[sl], death = d.face_death[f], q = d.face_normal[f];
      if (q == 0) {  // a degenerate original is never tested
        safe[sl] = 1;
        continue;
      }
      bool retired = false;
      for (int k = 0; k < 3; ++k) {
        chain[k].clear();
        uint32_t w = t.leaf_index[3 * size_t(sl) + k];
        const uint32_t c = t.cluster_of[d.wedge_node[w]];
        chain[k].push_back(d.wedge_node[w]);
        for (uint32_t up; (up = d.wedge_parent[w]) != kNone && t.cluster_of[d.wedge_node[up]] == c;) {
          if (death != kNone && death >= L && contains(d.wedge_node[up], death)) break;
          w = up;
          chain[k].push_back(d.wedge_node[w]);
        }
        if (d.wedge_parent[w] == kNone && d.wedge_node[w] != t.root[c] && !(death != kNone && death >= L &&
                                                                              contains(d.parent[d.wedge_node[w]], death)))
          retired = true;
      }
      if (retired) continue;
      const double o[3] = {double(int8_t(q & 0xff)), double(int8_t((q >> 8) & 0xff)), double(int8_t((q >> 16) & 0xff))};
      // Corners owned by one cluster move together: at prefix p each is at its chain's
      // highest node applied at p (chain nodes are nested, so their places increase). So a
      // group's joint positions are those at p = 0 and just after each of its chain nodes'
      // places (while the face is drawn, if the group's cluster is its death's); groups of
      // different clusters combine freely.
      uint32_t gc[3], gn = 0;
      for (int k = 0; k < 3; ++k) {
        const uint32_t c = t.cluster_of[chain[k][0]];
        bool seen = false;
        for (uint32_t g = 0; g < gn; ++g) seen |= gc[g] == c;
        if (!seen) gc[gn++] = c;
      }
      for (uint32_t g = 0; g < gn; ++g) {
        const uint32_t c = gc[g];
        uint32_t pmax = t.size(c);
        if (death != kNone && death >= L && t.cluster_of[death] == c) pmax = t.place[death];
        events.clear();
        events.push_back(0);
        for (int k = 0; k < 3; ++k)
          if (t.cluster_of[chain[k][0]] == c)
            for (size_t j = 1; j < chain[k].size(); ++j)
              if (t.place[chain[k][j]] + 1 <= pmax) events.push_back(t.place[chain[k][j]] + 1);
        std::sort(events.begin(), events.end());
        events.erase(std::unique(events.begin(), events.end()), events.end());
        states[g].clear();
        for (uint32_t pv : events) {
          std::array<uint32_t, 3> st{kNone, kNone, kNone};
          for (int k = 0; k < 3; ++k) {
            if (t.cluster_of[chain[k][0]] != c) continue;
            size_t j = 0;
            while (j + 1 < chain[k].size() && t.place[chain[k][j + 1]] < pv) ++j;
            st[k] = chain[k][j];
          }
          states[g].push_back(st);
        }
      }
      bool ok = true;
      auto test = [&](const std::array<uint32_t, 3>& nodes) {
        const uint32_t a = nodes[0], b = nodes[1], c = nodes[2];
        if (a == b || b == c || a == c) return;  // not drawn
        double n[3];
        triangle_normal(&d.positions[3 * size_t(a)], &d.positions[3 * size_t(b)], &d.positions[3 * size_t(c)], n);
        if (n[0] * o[0] + n[1] * o[1] + n[2] * o[2] <= 0) ok = false;
      };
      auto merge = [](std::array<uint32_t, 3> x, const std::array<uint32_t, 3>& y) {
        for (int k = 0; k < 3; ++k)
          if (y[k] != kNone) x[k] = y[k];
        return x;
      };
      for (const auto& s0 : states[0]) {
        if (gn == 1) test(s0);
        else
          for (const auto& s1 : states[1]) {
            if (gn == 2) test(merge(s0, s1));
            else
              for (const auto& s2 : states[2]) test(merge(merge(s0, s1), s2));
            if (!ok) break;
          }
        if (!ok) break;
      }
      safe[sl] = ok;
    }
  }
  // Cross corners of the faces that are not safe, per owning cluster by side position.
  t.cross_offset.assign(size_t(K) + 1, 0);
  for (size_t e = 0; e < E; ++e)
    if (!internal[e / 3] && !safe[e / 3]) ++t.cross_offset[t.cluster_of[d.wedge_node[t.leaf_index[e]]] + 1];
  for (uint32_t c = 0; c < K; ++c) t.cross_offset[c + 1] += t.cross_offset[c];
  t.cross.resize(t.cross_offset[K]);
  {
    std::vector<uint32_t> cc(t.cross_offset.begin(), t.cross_offset.end() - 1);
    for (uint32_t i = 0; i < E; ++i) {  // in side order, so each cluster's list is sorted
      const uint32_t e = t.side[i], sl = e / 3;
      if (internal[sl] || safe[sl]) continue;
      const uint32_t f = t.slot_face[sl], dc = face_cluster[f];
      const uint32_t place = dc == K ? 0 : t.place[d.face_death[f]];
      t.cross[cc[t.cluster_of[d.wedge_node[t.leaf_index[e]]]]++] = {i, sl, dc, place, d.face_normal[f]};
    }
  }
  t.cone.resize(4 * size_t(K));
  for (uint32_t c = 0; c < K; ++c) std::copy_n(&d.cones[4 * size_t(t.root[c])], 4, &t.cone[4 * size_t(c)]);
  t.Kp = (K + 3) & ~3u;
  t.lanes.assign(size_t(CT::kLanes) * t.Kp, 0.0f);
  for (uint32_t c = 0; c < K; ++c) {
    float* l = t.lanes.data();
    for (int k = 0; k < 4; ++k) l[(CT::kCx + k) * size_t(t.Kp) + c] = t.sphere[4 * size_t(c) + k];
    for (int k = 0; k < 4; ++k) l[(CT::kAx + k) * size_t(t.Kp) + c] = t.cone[4 * size_t(c) + k];
    const float cs = t.cone[4 * size_t(c) + 3];
    l[CT::kSin * size_t(t.Kp) + c] = std::sqrt(std::max(0.0f, 1 - cs * cs));
  }
  // Retired wedges: no parent wedge, at a node below its cluster's root.
  t.retired_offset.assign(size_t(K) + 1, 0);
  for (uint32_t w = 0; w < W; ++w) {
    const uint32_t x = d.wedge_node[w], c = t.cluster_of[x];
    if (d.wedge_parent[w] == kNone && c != kNone && x != t.root[c]) ++t.retired_offset[c + 1];
  }
  for (uint32_t c = 0; c < K; ++c) t.retired_offset[c + 1] += t.retired_offset[c];
  t.retired.resize(t.retired_offset[K]);
  {
    std::vector<uint32_t> rc(t.retired_offset.begin(), t.retired_offset.end() - 1);
    for (uint32_t w = 0; w < W; ++w) {
      const uint32_t x = d.wedge_node[w], c = t.cluster_of[x];
      if (d.wedge_parent[w] == kNone && c != kNone && x != t.root[c]) t.retired[rc[c]++] = w;
    }
  }
  // Each node's wedges (CSR).
  std::vector<uint32_t> nw_offset(size_t(N) + 1, 0), nw(W);
  for (uint32_t w = 0; w < W; ++w) ++nw_offset[d.wedge_node[w] + 1];
  for (uint32_t n = 0; n < N; ++n) nw_offset[n + 1] += nw_offset[n];
  {
    std::vector<uint32_t> cc(nw_offset.begin(), nw_offset.end() - 1);
    for (uint32_t w = 0; w < W; ++w) nw[cc[d.wedge_node[w]]++] = w;
  }
  // Steps: each cluster's sequence simulated once over its side range, the internal faces
  // it changes tested after each step.
  t.steps.assign(t.seq.size() + 1, CT::Step{0, 0, 0, 0, 0, 0});
  t.floor_good.assign(t.alive.size(), 0);
  t.wedge_slot.assign(W, kNone);
  for (uint32_t w = 0; w < d.LW; ++w) t.wedge_slot[w] = w;
  std::vector<uint32_t> cur(t.leaf_index);  // per index entry: its wedge at the simulated prefix
  std::vector<uint32_t> wcount(W, 0);       // corners of the range at each wedge (scratch)
  std::vector<uint32_t> rcut(W, kNone);     // retired wedges: the cut node they are drawn at
  for (uint32_t w : t.retired) rcut[w] = d.wedge_node[w];
  std::vector<uint8_t> app(N, 0);
  std::fill(app.begin(), app.begin() + L, uint8_t(1));
  std::vector<uint32_t> after, before;  // per range entry: its new / old slot, or kNone (unchanged)
  auto encode = [&](const std::vector<uint32_t>& v, uint32_t lo) {
    for (size_t i = 0; i < v.size(); ++i)
      if (v[i] != kNone) t.writes.push_back({t.side[lo + i], v[i]});
  };
  // Where wedge w is drawn: its node, or for a wedge without a parent the node's highest
  // applied ancestor in its cluster.
  auto wpos = [&](uint32_t w) {
    uint32_t x = d.wedge_node[w];
    if (d.wedge_parent[w] == kNone) {
      const uint32_t c = t.cluster_of[x];
      for (uint32_t p; (p = d.parent[x]) != kNone && t.cluster_of[p] == c && app[p];) x = p;
    }
    return &d.positions[3 * size_t(x)];
  };
  auto turned = [&](uint32_t sl) {
    const uint32_t q = d.face_normal[t.slot_face[sl]];
    if (q == 0) return false;
    double n[3];
    triangle_normal(wpos(cur[3 * size_t(sl)]), wpos(cur[3 * size_t(sl) + 1]), wpos(cur[3 * size_t(sl) + 2]), n);
    return n[0] * double(int8_t(q & 0xff)) + n[1] * double(int8_t((q >> 8) & 0xff)) +
               n[2] * double(int8_t((q >> 16) & 0xff)) <=
           0;
  };
  std::vector<uint8_t> tflag(t.slots, 0);  // internal face drawn and turned at the simulated prefix
  std::vector<uint32_t> tstamp(t.slots, 0);
  for (uint32_t c = 0; c < K; ++c) {
    int64_t bad = 0;
    uint32_t* floor = &t.floor_good[t.alive_offset[c]];
    const uint32_t* alive_at = &t.alive[t.alive_offset[c]];
    floor[0] = 0;
    for (uint32_t i = t.seq_offset[c]; i < t.seq_offset[c + 1]; ++i) {
      const uint32_t n = t.seq[i], k = i - t.seq_offset[c];
      const uint32_t a = d.children[2 * size_t(n)], b = d.children[2 * size_t(n) + 1];
      const uint32_t lo = rank_start[d.node_lo[n]], hi = rank_start[d.node_lo[n] + d.node_span[n]];
      CT::Step& st = t.steps[i];
      st.side = lo;
      st.end = hi;
      st.vrec = uint32_t(t.vrecs.size());
      // Slots: each wedge of n takes its busiest child wedge's.
      for (uint32_t j = lo; j < hi; ++j) ++wcount[cur[t.side[j]]];
      for (uint32_t q = nw_offset[n]; q < nw_offset[n + 1]; ++q) {
        const uint32_t p = nw[q];
        uint32_t heavy = kNone;
        for (uint32_t x = d.wchild_offset[p]; x < d.wchild_offset[p + 1]; ++x) {
          const uint32_t ch = d.wchild[x];
          if (heavy == kNone || wcount[ch] > wcount[heavy]) heavy = ch;
        }
        if (heavy == kNone) continue;  // derive() refuses interior wedges without leaf wedges
        t.wedge_slot[p] = t.wedge_slot[heavy];
        t.vrecs.push_back({t.wedge_slot[p], p, n, heavy, d.wedge_node[heavy]});
      }
      for (uint32_t j = lo; j < hi; ++j) wcount[cur[t.side[j]]] = 0;
      for (uint32_t r = t.retired_offset[c]; r < t.retired_offset[c + 1]; ++r) {
        const uint32_t w = t.retired[r];
        if (rcut[w] != a && rcut[w] != b) continue;
        t.vrecs.push_back({t.wedge_slot[w], w, n, w, rcut[w]});
        rcut[w] = n;
      }
      // Index entries: those whose corner moves to a wedge with another slot, and of those
      // only the faces drawn after the step (after the collapse, at prefix k + 1; after the
      // split, at k) or dying outside this cluster. A face dying here is skipped while dead:
      // its entries owned by this cluster then keep the values of the prefix it died at,
      // which is the prefix it comes back at (its death's split), and the entries owned by
      // other clusters are always written by theirs (for them it dies outside).
      after.assign(hi - lo, kNone);
      before.assign(hi - lo, kNone);
      for (uint32_t j = lo; j < hi; ++j) {
        uint32_t& w = cur[t.side[j]];
        const uint32_t up = d.wedge_parent[w];
        if (up == kNone || d.wedge_node[up] != n) continue;
        if (t.wedge_slot[up] != t.wedge_slot[w]) {
          const uint32_t f = t.slot_face[t.side[j] / 3];
          const bool here = face_cluster[f] == c;
          const uint32_t dp = here ? t.place[d.face_death[f]] : kNone;
          if (!here || dp >= k + 1) after[j - lo] = t.wedge_slot[up];
          if (!here || dp >= k) before[j - lo] = t.wedge_slot[w];
        }
        w = up;
      }
      app[n] = 1;
      st.collapse = uint32_t(t.writes.size());
      encode(after, lo);
      st.split = uint32_t(t.writes.size());
      encode(before, lo);
      // Prefix k + 1: the drawn internal faces of the range (alive: slot before alive_at[k + 1]
      // in the cluster's range, or always for those dying above) tested again; the cluster's
      // count of turned ones kept.
      for (uint32_t j = lo; j < hi; ++j) {
        const uint32_t sl = t.side[j] / 3;
        if (!internal[sl] || tstamp[sl] == i + 1) continue;
        tstamp[sl] = i + 1;
        const bool drawn = sl >= t.face_lo[K] || sl - t.face_lo[c] < alive_at[k + 1];
        const uint8_t now = drawn && turned(sl);
        bad += int64_t(now) - int64_t(tflag[sl]);
        tflag[sl] = now;
      }
      const bool good = bad == 0;
      floor[k + 1] = good ? k + 1 : floor[k];
    }
  }
  t.writes.shrink_to_fit();
  t.vrecs.shrink_to_fit();
  t.steps.back().collapse = t.steps.back().split = uint32_t(t.writes.size());
  t.steps.back().vrec = uint32_t(t.vrecs.size());
  // Each step's first cross entry (the lists are sorted by side position).
  for (uint32_t c = 0; c < K; ++c) {
    const auto b = t.cross.begin() + t.cross_offset[c], e = t.cross.begin() + t.cross_offset[c + 1];
    for (uint32_t i = t.seq_offset[c]; i < t.seq_offset[c + 1]; ++i)
      t.steps[i].cross = uint32_t(
          std::lower_bound(b, e, t.steps[i].side, [](const CT::Cross& y, uint32_t v) { return y.side < v; }) -
          t.cross.begin());
  }
  std::vector<uint32_t>().swap(t.side);  // positions in it are kept (steps, cross lists); the array is not needed
  t.K = K;
  d.ct = std::move(t);
}

size_t cluster_tables_bytes(const HierarchyData& d) {
  const auto& t = d.ct;
  auto b = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  return b(t.cluster_of) + b(t.place) + b(t.root) + b(t.leaves) + b(t.sphere) + b(t.seq_offset) + b(t.seq) +
         b(t.bound) + b(t.steps) + b(t.writes) + b(t.side) + b(t.face_lo) + b(t.alive_offset) +
         b(t.alive) + b(t.slot_face) + b(t.leaf_index) + b(t.retired_offset) + b(t.retired) + b(t.floor_good) + b(t.vrecs) + b(t.wedge_slot) +
         b(t.cross_offset) + b(t.cross) + b(t.cone) + b(t.lanes);
}

}  // namespace semisimp::runtime
