// The LOD-position fast path (the editor's slider): a fixed "slider layout" of an
// instance's buffers, computed once per hierarchy at load, in which moving one position
// along the order list is a handful of sequential reads and scattered writes.
//
// Method. Along the order list every face is alive on a prefix of positions [0, end_f)
// (docs/hierarchy.md: a face is in the cut of position k while its death node is not
// applied). Vertex slots are given to *chains*: at a collapse (a, b → n) each wedge of n
// that stays in use inherits the slot of the child wedge with the most corners (the other
// children's slots end, their surviving corners are rewritten to the inherited slot), and a
// retired wedge keeps its slot and is redrawn at n. Every chain starts at position 0 (a leaf
// wedge) and lives on a prefix [0, end_c) of positions; front slots are chains of nodes in
// the same way (n takes its first child's slot; its second child's ends). Ordering faces,
// chains and front chains by decreasing end makes the sets alive at position k exactly the
// prefixes [0, count(k)) — the buffers stay dense without ever moving a slot:
//  * collapse k → k + 1: the counts shrink (the dead faces and ended slots are the last
//    ones), the inherited vertex slots get the new wedge and node, the rewritten corners
//    get the inherited slot, front[slot of a] = n;
//  * split k + 1 → k: the inverse, plus the re-entering suffixes of faces and vertices
//    written from tables of their state at their last alive position (sequential).
// One record per step lists exactly those writes. The result is bit for bit that of the
// general operations in cut_update.cpp (the same cut, wedges and vertex data), only in
// other slots; refresh() reports the scattered writes plus the re-entered suffixes.
//
// Entering slider mode from another layout costs O(nodes + wedges + faces) once
// (slider_build); leaving it (any split, collapse or selection) rebuilds the general
// arrays — corner and wedge lists, face_slot, wedge_slot, front_pos — in the same time
// (ensure_general).
#include <algorithm>
#include <cstring>

#include "internal.h"

namespace semisimp::runtime {

namespace {
constexpr uint32_t kEntryWords = 10;  // slot, new wedge, old wedge, old node, new and old position
}  // namespace

void build_position_tables(HierarchyData& d) {
  using PT = HierarchyData::PositionTables;
  d.pt = PT{};
  const uint32_t N = d.N, L = d.L, W = d.W, F = d.F, I = uint32_t(d.order.size());
  if (I != N - L || I == 0) return;
  // ap[n]: first position at which n is applied (leaves 0).
  std::vector<uint32_t> ap(N, 0);
  for (uint32_t i = 0; i < I; ++i) {
    const uint32_t n = d.order[i];
    if (n < L || n >= N || ap[n] != 0) return;
    ap[n] = i + 1;
  }
  for (uint32_t n = 0; n < N; ++n)
    if (d.parent[n] != kNone && ap[d.parent[n]] <= ap[n]) return;
  for (uint32_t w = 0; w < W; ++w)
    if (d.wedge_parent[w] != kNone && d.wedge_node[d.wedge_parent[w]] != d.parent[d.wedge_node[w]]) return;

  PT t;
  // Faces by decreasing end (counting sort, stable by id).
  std::vector<uint32_t> fend(F), bucket(size_t(I) + 3, 0);
  for (uint32_t f = 0; f < F; ++f) {
    const uint32_t death = d.face_death[f];
    fend[f] = death == kNone ? I + 1 : death < L ? 0 : ap[death];
    ++bucket[fend[f]];
  }
  t.face_count_at.assign(size_t(I) + 1, 0);
  {
    uint32_t alive = 0;  // faces with end > k
    for (uint32_t k = I + 1; k-- > 0;) {
      t.face_count_at[k] = alive + bucket[k + 1];
      alive += bucket[k + 1];
    }
    // Slot start of each end value: ends I + 1 first.
    std::vector<uint32_t> start(size_t(I) + 2, 0);
    uint32_t at = 0;
    for (uint32_t e = I + 1; e >= 1; --e) {
      start[e] = at;
      at += bucket[e];
    }
    t.face_order.resize(at);
    for (uint32_t f = 0; f < F; ++f)
      if (fend[f] > 0) t.face_order[start[fend[f]]++] = f;
  }
  const uint32_t FA = uint32_t(t.face_order.size());
  std::vector<uint32_t> face_slot(F, kNone);
  for (uint32_t s = 0; s < FA; ++s) face_slot[t.face_order[s]] = s;

  // Front chains: a leaf starts one; n continues its first child's; the second child's
  // ends at ap[n]; roots' never end (I + 1).
  {
    std::vector<uint32_t> fchain(N), cend(L, I + 1);
    for (uint32_t n = 0; n < N; ++n) {
      if (n < L) {
        fchain[n] = n;
      } else {
        fchain[n] = fchain[d.children[2 * size_t(n)]];
        cend[fchain[d.children[2 * size_t(n) + 1]]] = ap[n];
      }
    }
    std::vector<uint32_t> cnt(size_t(I) + 2, 0), start(size_t(I) + 2, 0), slot(L);
    for (uint32_t c = 0; c < L; ++c) ++cnt[cend[c]];
    uint32_t at = 0;
    for (uint32_t e = I + 1; e >= 1; --e) {
      start[e] = at;
      at += cnt[e];
    }
    for (uint32_t c = 0; c < L; ++c) slot[c] = start[cend[c]]++;
    t.node_front_slot.resize(N);
    for (uint32_t n = 0; n < N; ++n) t.node_front_slot[n] = slot[fchain[n]];
  }

  // Wedges of each node (CSR).
  std::vector<uint32_t> nw_off(size_t(N) + 1, 0), nw(W);
  for (uint32_t w = 0; w < W; ++w) ++nw_off[d.wedge_node[w] + 1];
  for (uint32_t n = 0; n < N; ++n) nw_off[n + 1] += nw_off[n];
  {
    std::vector<uint32_t> cur(nw_off.begin(), nw_off.end() - 1);
    for (uint32_t w = 0; w < W; ++w) nw[cur[d.wedge_node[w]]++] = w;
  }

  // The sweep, simulated once over vertex chains: per chain its alive corners (intrusive
  // list), current wedge and cut node, and end; retired wedges in use listed per cut node.
  std::vector<uint32_t> ch_count, ch_head, ch_end, ch_wedge, ch_node;
  std::vector<uint32_t> cnext(3 * size_t(F), kNone), cprev(3 * size_t(F), kNone), cchain(3 * size_t(F), kNone);
  std::vector<uint32_t> wedge_chain(W, kNone), rhead(N, kNone), rnext(W, kNone);
  auto link = [&](uint32_t c, uint32_t ch) {
    cchain[c] = ch;
    cprev[c] = kNone;
    cnext[c] = ch_head[ch];
    if (ch_head[ch] != kNone) cprev[ch_head[ch]] = c;
    ch_head[ch] = c;
    ++ch_count[ch];
  };
  auto unlink = [&](uint32_t c) {
    const uint32_t ch = cchain[c], p = cprev[c], n = cnext[c];
    if (p != kNone) cnext[p] = n;
    else ch_head[ch] = n;
    if (n != kNone) cprev[n] = p;
    --ch_count[ch];
  };
  for (uint32_t s = 0; s < FA; ++s) {
    const uint32_t f = t.face_order[s];
    for (uint32_t j = 0; j < 3; ++j) {
      const uint32_t c = 3 * f + j, l = d.corners[c];
      if (wedge_chain[l] == kNone) {
        wedge_chain[l] = uint32_t(ch_count.size());
        ch_count.push_back(0);
        ch_head.push_back(kNone);
        ch_end.push_back(kNone);
        ch_wedge.push_back(l);
        ch_node.push_back(d.wedge_node[l]);
        if (d.wedge_parent[l] == kNone) {
          rnext[l] = rhead[d.wedge_node[l]];
          rhead[d.wedge_node[l]] = l;
        }
      }
      link(c, wedge_chain[l]);
    }
  }
  std::vector<uint32_t> death_chain(3 * size_t(FA), kNone);
  t.step_offset.resize(size_t(I) + 1);
  std::vector<uint32_t>& rec = t.steps;
  rec.reserve(size_t(I) * 12);
  std::vector<uint32_t> entries, groups;  // of one step
  auto bits = [](float f) {
    uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u;
  };
  // A vertex entry: slot (chain until remapped), new and old wedge, old cut node, then the
  // new and old positions (so that a step reads them in sequence, not from the mapping).
  auto add_entry = [&](uint32_t chain, uint32_t wnew, uint32_t wold, uint32_t nnew, uint32_t nold) {
    entries.insert(entries.end(), {chain, wnew, wold, nold});
    for (uint32_t x : {nnew, nold})
      for (int i = 0; i < 3; ++i) entries.push_back(bits(d.positions[3 * size_t(x) + i]));
  };
  for (uint32_t k = 0; k < I; ++k) {
    const uint32_t n = d.order[k], a = d.children[2 * size_t(n)], b = d.children[2 * size_t(n) + 1];
    t.step_offset[k] = uint32_t(rec.size());
    entries.clear();
    groups.clear();
    uint32_t nv = 0, ng = 0;
    // The faces dying here: their corners leave their chains (which may end).
    for (uint32_t i = d.added_offset[n]; i < d.added_offset[n + 1]; ++i) {
      const uint32_t f = d.added_faces[i];
      for (uint32_t j = 0; j < 3; ++j) {
        const uint32_t c = 3 * f + j, ch = cchain[c];
        death_chain[3 * size_t(face_slot[f]) + j] = ch;
        unlink(c);
        if (ch_count[ch] == 0) ch_end[ch] = k + 1;
      }
    }
    // Wedges of n in use: inherit the busiest child chain, absorb the others.
    for (uint32_t i = nw_off[n]; i < nw_off[n + 1]; ++i) {
      const uint32_t w = nw[i];
      uint32_t best = kNone;
      for (uint32_t j = d.wchild_offset[w]; j < d.wchild_offset[w + 1]; ++j) {
        const uint32_t ch = wedge_chain[d.wchild[j]];
        if (ch != kNone && ch_end[ch] == kNone && ch_wedge[ch] == d.wchild[j] &&
            (best == kNone || ch_count[ch] > ch_count[best]))
          best = ch;
      }
      if (best == kNone) continue;
      wedge_chain[w] = best;
      add_entry(best, w, ch_wedge[best], n, ch_node[best]);
      ++nv;
      ch_wedge[best] = w;
      ch_node[best] = n;
      for (uint32_t j = d.wchild_offset[w]; j < d.wchild_offset[w + 1]; ++j) {
        const uint32_t ch = wedge_chain[d.wchild[j]];
        if (ch == kNone || ch == best || ch_end[ch] != kNone || ch_wedge[ch] != d.wchild[j]) continue;
        groups.insert(groups.end(), {best, ch, ch_count[ch]});
        ++ng;
        uint32_t c;
        while ((c = ch_head[ch]) != kNone) {
          groups.push_back(3 * face_slot[c / 3] + c % 3);
          unlink(c);
          link(c, best);
        }
        ch_end[ch] = k + 1;
      }
      if (d.wedge_parent[w] == kNone) {
        rnext[w] = rhead[n];
        rhead[n] = w;
      }
    }
    // Retired wedges drawn at a or b: drawn at n from now on.
    for (uint32_t x : {a, b}) {
      uint32_t r = rhead[x];
      rhead[x] = kNone;
      while (r != kNone) {
        const uint32_t next = rnext[r], ch = wedge_chain[r];
        if (ch_end[ch] == kNone && ch_wedge[ch] == r) {
          add_entry(ch, r, r, n, x);
          ++nv;
          ch_node[ch] = n;
          rnext[r] = rhead[n];
          rhead[n] = r;
        }
        r = next;
      }
    }
    rec.insert(rec.end(), {a, b, t.node_front_slot[n], nv, ng});
    rec.insert(rec.end(), entries.begin(), entries.end());
    rec.insert(rec.end(), groups.begin(), groups.end());
  }
  t.step_offset[I] = uint32_t(rec.size());
  // Live chains at the roots never end; every chain's last wedge and node are its state at
  // its last alive position (ch_wedge / ch_node are not changed after a chain ends).
  const uint32_t C = uint32_t(ch_count.size());
  if (C > d.LW) return;
  for (uint32_t c = 0; c < C; ++c)
    if (ch_end[c] == kNone) ch_end[c] = I + 1;
  std::vector<uint32_t> slot_of(C);
  {
    std::vector<uint32_t> cnt(size_t(I) + 2, 0), start(size_t(I) + 2, 0);
    for (uint32_t c = 0; c < C; ++c) ++cnt[ch_end[c]];
    uint32_t at = 0;
    for (uint32_t e = I + 1; e >= 1; --e) {
      start[e] = at;
      at += cnt[e];
    }
    for (uint32_t c = 0; c < C; ++c) slot_of[c] = start[ch_end[c]]++;
    t.vertex_count_at.assign(size_t(I) + 1, 0);
    uint32_t alive = 0;
    for (uint32_t k = I + 1; k-- > 0;) {
      alive += cnt[k + 1];
      t.vertex_count_at[k] = alive;
    }
  }
  t.end_wedge.resize(C);
  t.end_node.resize(C);
  t.end_position.resize(3 * size_t(C));
  for (uint32_t c = 0; c < C; ++c) {
    t.end_wedge[slot_of[c]] = ch_wedge[c];
    t.end_node[slot_of[c]] = ch_node[c];
    std::memcpy(&t.end_position[3 * size_t(slot_of[c])], &d.positions[3 * size_t(ch_node[c])], 3 * sizeof(float));
  }
  t.wedge_slot.assign(W, kNone);
  for (uint32_t w = 0; w < W; ++w)
    if (wedge_chain[w] != kNone) t.wedge_slot[w] = slot_of[wedge_chain[w]];
  // Faces alive at the roots never die: their indices at position I.
  for (uint32_t s = 0; s < FA; ++s)
    for (uint32_t j = 0; j < 3; ++j) {
      uint32_t& dc = death_chain[3 * size_t(s) + j];
      if (dc == kNone) dc = cchain[3 * size_t(t.face_order[s]) + j];
      dc = slot_of[dc];
    }
  t.death_indices = std::move(death_chain);
  for (uint32_t k = 0; k < I; ++k) {
    uint32_t* r = &rec[t.step_offset[k]];
    const uint32_t nv = r[3], ng = r[4];
    r += 5;
    for (uint32_t i = 0; i < nv; ++i, r += kEntryWords) r[0] = slot_of[r[0]];
    for (uint32_t g = 0; g < ng; ++g) {
      r[0] = slot_of[r[0]];
      r[1] = slot_of[r[1]];
      r += 3 + r[2];
    }
  }
  rec.shrink_to_fit();
  d.pt = std::move(t);
}

size_t position_tables_bytes(const HierarchyData& d) {
  const HierarchyData::PositionTables& t = d.pt;
  size_t b = 0;
  for (const std::vector<uint32_t>* v : {&t.face_order, &t.face_count_at, &t.vertex_count_at, &t.death_indices,
                                         &t.end_wedge, &t.end_node, &t.wedge_slot, &t.node_front_slot,
                                         &t.step_offset, &t.steps})
    b += v->size() * sizeof(uint32_t);
  return b + t.end_position.size() * sizeof(float);
}

// ---------------------------------------------------------------------------------------
// Instance side
// ---------------------------------------------------------------------------------------

namespace {

// Dirty marks. A long sweep dirties most slots: marks are then set without list entries,
// per 64-slot block (kScan; InstanceData::vblock), and refresh() scans them all; a short
// move lists them as the general operations do.
template <bool kScan>
inline void mark(std::vector<uint8_t>& marks, std::vector<uint8_t>& blocks, std::vector<uint32_t>& list,
                 uint32_t slot) {
  if (kScan) {
    blocks[slot >> 6] = 1;
  } else if (!marks[slot]) {
    marks[slot] = 1;
    list.push_back(slot);
  }
}

// A vertex slot of the slider layout gets its wedge, cut node and position.
template <bool kScan>
inline void slider_vertex(InstanceData& s, const HierarchyData& h, uint32_t slot, uint32_t wedge, uint32_t node,
                          const void* position) {
  s.slot_wedge[slot] = wedge;
  s.slot_node[slot] = node;
  if (!s.ovr_nodes.empty()) position = node_position(s, node);  // the record holds the hierarchy's
  std::memcpy(&s.vertices[size_t(slot) * h.stride], position, 3 * sizeof(float));
  if (h.attributes) write_vertex_attributes(s, slot);
  mark<kScan>(s.vdirty, s.vblock, s.vdirty_list, slot);
}

// The slider layout of position k, from any state. Returns the number of interior nodes
// whose applied flag became 0 (splits) and 1 (collapses).
void slider_build(InstanceData& s, uint32_t k, uint32_t* splits, uint32_t* collapses) {
  const HierarchyData& h = *s.h;
  const HierarchyData::PositionTables& t = h.pt;
  const uint32_t N = h.N, L = h.L, W = h.W, I = uint32_t(h.order.size());
  uint32_t sp = 0, co = 0;
  for (uint32_t i = 0; i < I; ++i) {
    const uint8_t want = i < k;
    uint8_t& a = s.applied[h.order[i]];
    sp += a && !want;
    co += !a && want;
    a = want;
  }
  *splits = sp;
  *collapses = co;
  s.front.resize(L - k);  // within the capacity reserved at create
  for (uint32_t n = 0; n < N; ++n)
    if (s.applied[n] && (h.parent[n] == kNone || !s.applied[h.parent[n]])) s.front[t.node_front_slot[n]] = n;
  // Cut wedge of every wedge and cut node of every node at k (parents have greater ids),
  // in two arrays the general layout rebuilds anyway.
  std::vector<uint32_t>& cw = s.wedge_cutnode;
  std::vector<uint32_t>& cn = s.front_pos;
  for (uint32_t w = W; w-- > 0;) {
    const uint32_t p = h.wedge_parent[w];
    cw[w] = p != kNone && s.applied[h.wedge_node[p]] ? cw[p] : w;
  }
  for (uint32_t n = N; n-- > 0;) {
    const uint32_t p = h.parent[n];
    cn[n] = p != kNone && s.applied[p] ? cn[p] : n;
  }
  std::copy(t.face_order.begin(), t.face_order.end(), s.slot_face.begin());
  s.face_count = t.face_count_at[k];
  for (uint32_t f = 0; f < s.face_count; ++f) {
    const uint32_t face = t.face_order[f];
    for (uint32_t j = 0; j < 3; ++j) {
      const uint32_t w = cw[h.corners[3 * size_t(face) + j]], v = t.wedge_slot[w];
      s.indices[3 * size_t(f) + j] = v;
      s.slot_wedge[v] = w;
      s.slot_node[v] = h.wedge_parent[w] != kNone ? h.wedge_node[w] : cn[h.wedge_node[w]];
    }
  }
  s.vertex_count = t.vertex_count_at[k];
  for (uint32_t v = 0; v < s.vertex_count; ++v)
    slider_vertex<true>(s, h, v, s.slot_wedge[v], s.slot_node[v], node_position(s, s.slot_node[v]));
  s.vscan = true;
  s.fgrow_from = 0;
  s.slider = true;
  s.is_position = true;
  s.position = k;
}

// The lines step k writes (the same in both directions), a few steps ahead: the writes of
// one step are independent of those of the next, so their misses overlap.
template <bool kScan>
inline void prefetch_step(const InstanceData& s, const HierarchyData& h, uint32_t k) {
  const HierarchyData::PositionTables& t = h.pt;
  const uint32_t* r = &t.steps[t.step_offset[k]];
  const uint32_t n = h.order[k], nv = r[3], ng = r[4];
  __builtin_prefetch(&s.applied[n], 1);
  __builtin_prefetch(s.front.data() + r[2], 1);
  r += 5;
  for (uint32_t i = 0; i < nv; ++i, r += kEntryWords) {
    __builtin_prefetch(&s.vertices[size_t(r[0]) * h.stride], 1);
    __builtin_prefetch(&s.slot_wedge[r[0]], 1);
    __builtin_prefetch(&s.slot_node[r[0]], 1);
  }
  for (uint32_t g = 0; g < ng; ++g) {
    const uint32_t m = r[2];
    for (uint32_t i = 0; i < m; ++i) {
      __builtin_prefetch(&s.indices[r[3 + i]], 1);
      if (!kScan) __builtin_prefetch(&s.fdirty[r[3 + i] / 3], 1);
    }
    r += 3 + m;
  }
  // Vertex slots a split re-enters.
  for (uint32_t v = t.vertex_count_at[k + 1]; v < t.vertex_count_at[k]; ++v)
    __builtin_prefetch(&s.vertices[size_t(v) * h.stride], 1);
}

// Rewrites corners of surviving faces to vertex slot `to`.
template <bool kScan>
inline void slider_corners(InstanceData& s, const uint32_t* __restrict pos, uint32_t m, uint32_t to) {
  uint32_t* __restrict idx = s.indices.data();
  for (uint32_t i = 0; i < m; ++i) {
    const uint32_t p = pos[i];
    idx[p] = to;
    mark<kScan>(s.fdirty, s.fblock, s.fdirty_list, p / 3);
  }
}

// Position k → k + 1: the collapse of order[k].
template <bool kScan>
inline void collapse_step(InstanceData& s, const HierarchyData& h, uint32_t k) {
  const HierarchyData::PositionTables& t = h.pt;
  const uint32_t* r = &t.steps[t.step_offset[k]];
  const uint32_t n = h.order[k], nv = r[3], ng = r[4];
  s.applied[n] = 1;
  s.front[r[2]] = n;
  s.front.pop_back();
  r += 5;
  for (uint32_t i = 0; i < nv; ++i, r += kEntryWords) slider_vertex<kScan>(s, h, r[0], r[1], n, r + 4);
  for (uint32_t g = 0; g < ng; ++g) {
    slider_corners<kScan>(s, r + 3, r[2], r[0]);
    r += 3 + r[2];
  }
  s.face_count = t.face_count_at[k + 1];
  s.vertex_count = t.vertex_count_at[k + 1];
  s.position = k + 1;
}

// Position k + 1 → k: the split of order[k].
template <bool kScan>
inline void split_step(InstanceData& s, const HierarchyData& h, uint32_t k) {
  const HierarchyData::PositionTables& t = h.pt;
  const uint32_t* r = &t.steps[t.step_offset[k]];
  const uint32_t n = h.order[k], nv = r[3], ng = r[4];
  s.applied[n] = 0;
  s.front[r[2]] = r[0];
  s.front.push_back(r[1]);
  r += 5;
  for (uint32_t i = 0; i < nv; ++i, r += kEntryWords) slider_vertex<kScan>(s, h, r[0], r[2], r[3], r + 7);
  for (uint32_t g = 0; g < ng; ++g) {
    slider_corners<kScan>(s, r + 3, r[2], r[1]);
    r += 3 + r[2];
  }
  const uint32_t f0 = t.face_count_at[k + 1], f1 = t.face_count_at[k];
  if (f1 > f0) {
    std::memcpy(&s.indices[3 * size_t(f0)], &t.death_indices[3 * size_t(f0)], 3 * size_t(f1 - f0) * sizeof(uint32_t));
    s.fgrow_from = std::min(s.fgrow_from, f0);
  }
  const uint32_t v0 = t.vertex_count_at[k + 1], v1 = t.vertex_count_at[k];
  for (uint32_t v = v0; v < v1; ++v)
    slider_vertex<kScan>(s, h, v, t.end_wedge[v], t.end_node[v], &t.end_position[3 * size_t(v)]);
  s.face_count = f1;
  s.vertex_count = v1;
  s.position = k;
}

constexpr uint32_t kPrefetchSteps = 16;

template <bool kScan>
void slider_move(InstanceData& s, const HierarchyData& h, uint32_t k) {
  const uint32_t from = s.position;
  if (from < k) {
    for (uint32_t i = from; i < std::min(k, from + kPrefetchSteps); ++i) prefetch_step<kScan>(s, h, i);
    for (uint32_t i = from; i < k; ++i) {
      if (i + kPrefetchSteps < k) prefetch_step<kScan>(s, h, i + kPrefetchSteps);
      collapse_step<kScan>(s, h, i);
    }
  } else if (from > k) {
    for (uint32_t i = from; i > std::max(k, from - std::min(from, kPrefetchSteps)); --i)
      prefetch_step<kScan>(s, h, i - 1);
    for (uint32_t i = from; i > k; --i) {
      if (i >= k + kPrefetchSteps + 1) prefetch_step<kScan>(s, h, i - 1 - kPrefetchSteps);
      split_step<kScan>(s, h, i - 1);
    }
  }
  if (kScan) s.vscan = s.fscan = true;
}

}  // namespace

void slider_set_position(InstanceData& s, uint32_t k, SelectStats& st) noexcept {
  const HierarchyData& h = *s.h;
  if (!s.slider) {
    uint32_t sp = 0, co = 0;
    // From a position cut: the same cut in the slider layout, then one step per position;
    // from another cut: straight to k.
    slider_build(s, s.is_position ? s.position : k, &sp, &co);
    st.splits += sp;
    st.collapses += co;
    s.counters.splits += sp;
    s.counters.collapses += co;
  }
  const uint32_t from = s.position, steps = from < k ? k - from : from - k;
  // About 8 slots written per step: list them unless that nears the scan threshold of
  // refresh() (1/32 of the slots), when one scan of the marks is cheaper.
  if (uint64_t(steps) * 8 * 32 >= std::min(s.fdirty.size(), s.vdirty.size()) || s.fscan || s.vscan)
    slider_move<true>(s, h, k);
  else
    slider_move<false>(s, h, k);
  if (from < k) {
    st.collapses += steps;
    s.counters.collapses += steps;
  } else {
    st.splits += steps;
    s.counters.splits += steps;
  }
}

void ensure_general(InstanceData& s) noexcept {
  if (!s.slider) return;
  std::fill(s.face_slot.begin(), s.face_slot.end(), kNone);
  for (InstanceData::CornerLink& c : s.corner) c.wedge = c.next = c.prev = kNone;
  std::fill(s.wedge_head.begin(), s.wedge_head.end(), kNone);
  std::fill(s.leaf_hint.begin(), s.leaf_hint.end(), kNone);
  std::fill(s.node_whead.begin(), s.node_whead.end(), kNone);
  std::fill(s.wedge_wnext.begin(), s.wedge_wnext.end(), kNone);
  std::fill(s.wedge_wprev.begin(), s.wedge_wprev.end(), kNone);
  std::fill(s.wedge_cutnode.begin(), s.wedge_cutnode.end(), kNone);
  std::fill(s.wedge_slot.begin(), s.wedge_slot.end(), kNone);
  std::fill(s.front_pos.begin(), s.front_pos.end(), kNone);
  s.finfo.resize(s.front.size());  // within the capacity reserved at create
  for (uint32_t i = 0; i < s.front.size(); ++i) {
    s.front_pos[s.front[i]] = i;
    fill_front_info(s, i);
  }
  for (uint32_t v = 0; v < s.vertex_count; ++v) {
    const uint32_t w = s.slot_wedge[v], node = s.slot_node[v];
    s.wedge_slot[w] = v;
    s.wedge_cutnode[w] = node;
    s.wedge_wprev[w] = kNone;
    s.wedge_wnext[w] = s.node_whead[node];
    if (s.node_whead[node] != kNone) s.wedge_wprev[s.node_whead[node]] = w;
    s.node_whead[node] = w;
  }
  for (uint32_t i = 0; i < s.face_count; ++i) {
    const uint32_t f = s.slot_face[i];
    s.face_slot[f] = i;
    for (uint32_t j = 0; j < 3; ++j) {
      const uint32_t c = 3 * f + j, w = s.slot_wedge[s.indices[3 * size_t(i) + j]];
      s.corner[c].wedge = w;
      s.leaf_hint[s.corner[c].leaf] = w;
      s.corner[c].prev = kNone;
      s.corner[c].next = s.wedge_head[w];
      if (s.wedge_head[w] != kNone) s.corner[s.wedge_head[w]].prev = c;
      s.wedge_head[w] = c;
    }
  }
  forget_refusals(s);  // the slider steps do not stamp
  s.slider = false;
}

}  // namespace semisimp::runtime
