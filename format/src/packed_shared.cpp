// What the packed encoder and decoder both derive from the hierarchy's ids, so that none
// of it is stored: the streaming order, depth-first leaf ranges and wedge groups.
//
// Streaming order ("intro" order): the roots by ascending id, then the two children of the
// last entry of the order list, then of the one before it, and so on. A node is introduced
// by its parent's split, and every non-root node has exactly one parent, so the order
// lists each node once, parents before children; its first roots + 2k entries are the
// nodes of the cut at LOD position (interior - k) and above it.
// Leaf ranges: with subtree leaf counts computed along the order list (children first)
// and offsets handed down along it in reverse (parents first), every subtree's leaves are
// one contiguous range of the depth-first leaf sequence — no recursion, no stack, O(n).
#include <algorithm>
#include <cmath>

#include "packed.h"

namespace semisimp::format::detail {

const char* const kStreamNames[kStreamCount3] = {
    "positions", "error bounds", "quadric errors", "spheres", "cones", "normals", "uv0", "uv1",
    "colors", "joints", "weights", "face groups", "face ids", "face symbols", "face corners", "face materials",
    "position high parts", "interior error bounds", "corner ranks", "corner deltas", "compact"};

bool fixed_width(uint32_t stream, bool quantized, size_t* width) {
  switch (stream) {
    case kStreamColor: case kStreamWeights: *width = 4; return true;
    case kStreamJoints: *width = 2; return true;
    case kStreamPosition: case kStreamError: case kStreamQslim: case kStreamSphere: case kStreamCone:
    case kStreamNormal: case kStreamUV0: case kStreamUV1:
      *width = 4;
      return !quantized;
    default: return false;
  }
}

void build_skeleton(uint32_t L, uint32_t N, uint32_t Wm, std::span<const uint32_t> children,
                    std::span<const uint32_t> order, std::span<const uint32_t> wedge_node, Skeleton* sk) {
  const uint32_t I = N - L, W = uint32_t(wedge_node.size());
  sk->leaf_count = L;
  sk->node_count = N;
  sk->mesh_wedge_count = Wm;
  sk->wedge_count = W;
  sk->parent = parents_from_children(N, children);
  sk->order_pos.assign(I, 0);
  for (uint32_t i = 0; i < I; ++i) sk->order_pos[order[i] - L] = i;

  sk->intro.clear();
  sk->intro.reserve(N);
  for (uint32_t n = 0; n < N; ++n)
    if (sk->parent[n] == kNone) sk->intro.push_back(n);
  sk->root_count = uint32_t(sk->intro.size());
  for (uint32_t s = 0; s < I; ++s) {
    const uint32_t p = order[I - 1 - s];
    sk->intro.push_back(children[2 * size_t(p)]);
    sk->intro.push_back(children[2 * size_t(p) + 1]);
  }

  std::vector<uint32_t> size(N, 1);
  for (uint32_t i = 0; i < I; ++i) {
    const uint32_t n = order[i];
    size[n] = size[children[2 * size_t(n)]] + size[children[2 * size_t(n) + 1]];
  }
  sk->lo.assign(N, 0);
  sk->hi.assign(N, 0);
  uint32_t next = 0;
  for (uint32_t r = 0; r < sk->root_count; ++r) {
    const uint32_t n = sk->intro[r];
    sk->lo[n] = next;
    next += size[n];
  }
  for (uint32_t i = I; i-- > 0;) {
    const uint32_t n = order[i], a = children[2 * size_t(n)], b = children[2 * size_t(n) + 1];
    sk->lo[a] = sk->lo[n];
    sk->lo[b] = sk->lo[n] + size[a];
  }
  sk->dfs_leaf.assign(L, 0);
  for (uint32_t n = 0; n < N; ++n) {
    sk->hi[n] = sk->lo[n] + size[n];
    if (n < L) sk->dfs_leaf[sk->lo[n]] = n;
  }

  sk->wedge_first.assign(size_t(N) + 1, 0);
  for (uint32_t w = 0; w < W; ++w) ++sk->wedge_first[wedge_node[w] + 1];
  for (uint32_t n = 0; n < N; ++n) sk->wedge_first[n + 1] += sk->wedge_first[n];
  sk->wedge_list.assign(W, 0);
  sk->wedge_rank.assign(W, 0);
  std::vector<uint32_t> fill(sk->wedge_first.begin(), sk->wedge_first.end() - 1);
  for (uint32_t w = 0; w < W; ++w) {
    const uint32_t n = wedge_node[w];
    sk->wedge_rank[w] = fill[n] - sk->wedge_first[n];
    sk->wedge_list[fill[n]++] = w;
  }
  // The leaves' wedge groups again, in depth-first leaf order: a face's corners are near
  // each other in that order, so the decoder reads one array near where it read last
  // instead of three arrays indexed by leaf id per corner.
  sk->dfs_wedge_first.assign(size_t(L) + 1, 0);
  for (uint32_t d = 0; d < L; ++d) {
    const uint32_t leaf = sk->dfs_leaf[d];
    sk->dfs_wedge_first[d + 1] = sk->dfs_wedge_first[d] + (sk->wedge_first[leaf + 1] - sk->wedge_first[leaf]);
  }
  sk->dfs_wedge_list.resize(sk->dfs_wedge_first[L]);
  for (uint32_t d = 0; d < L; ++d) {
    const uint32_t leaf = sk->dfs_leaf[d];
    std::copy(sk->wedge_list.begin() + sk->wedge_first[leaf], sk->wedge_list.begin() + sk->wedge_first[leaf + 1],
              sk->dfs_wedge_list.begin() + sk->dfs_wedge_first[d]);
  }
}

std::vector<uint32_t> chunk_ends(uint32_t interior_count, uint32_t first_chunk_collapses) {
  std::vector<uint32_t> ends;
  uint64_t step = std::max<uint32_t>(1, first_chunk_collapses), end = 0;
  do {
    end = std::min<uint64_t>(interior_count, end + step);
    ends.push_back(uint32_t(end));
    step = std::min<uint64_t>(step * 2, kMaxChunkCollapses);
  } while (end < interior_count);
  return ends;
}

Status check_quant_bits(uint32_t pb, uint32_t nb, uint32_t cb, uint32_t ub, uint32_t mb) {
  if (pb < 8 || pb > 24) return make_error(StatusCode::kInvalidArgument, "position bits %u outside [8, 24]", pb);
  if (nb < 6 || nb > 16) return make_error(StatusCode::kInvalidArgument, "normal bits %u outside [6, 16]", nb);
  if (cb < 6 || cb > 16) return make_error(StatusCode::kInvalidArgument, "cone bits %u outside [6, 16]", cb);
  if (ub < 8 || ub > 24) return make_error(StatusCode::kInvalidArgument, "uv bits %u outside [8, 24]", ub);
  if (mb < 4 || mb > 23) return make_error(StatusCode::kInvalidArgument, "mantissa bits %u outside [4, 23]", mb);
  return Status::Ok();
}

std::vector<uint8_t> write_quant(const Quant& q) {
  ByteWriter w;
  w.u8(uint8_t(q.position_bits));
  w.u8(uint8_t(q.normal_bits));
  w.u8(uint8_t(q.cone_bits));
  w.u8(uint8_t(q.uv_bits));
  w.u8(uint8_t(q.mantissa_bits));
  w.u8(0);
  w.u8(0);
  w.u8(0);
  for (const Grid& g : q.pos) w.f32(g.min);
  for (const Grid& g : q.pos) w.f32(g.step);
  for (const Grid* set : {q.uv0, q.uv1}) {
    for (int k = 0; k < 2; ++k) w.f32(set[k].min);
    for (int k = 0; k < 2; ++k) w.f32(set[k].step);
  }
  return std::move(w.bytes);
}

Status read_quant(std::span<const uint8_t> bytes, Quant* q) {
  if (bytes.size() != 64)
    return make_error(bytes.size() < 64 ? StatusCode::kTruncated : StatusCode::kMalformed,
                      "section QUAN: %zu bytes, expected 64", bytes.size());
  ByteReader r(bytes.data(), bytes.size());
  q->position_bits = r.u8();
  q->normal_bits = r.u8();
  q->cone_bits = r.u8();
  q->uv_bits = r.u8();
  q->mantissa_bits = r.u8();
  for (int i = 0; i < 3; ++i)
    if (uint8_t z = r.u8(); z != 0)
      return make_error(StatusCode::kMalformed, "section QUAN: reserved byte %d is %u, expected 0", 5 + i, z);
  Status bits = check_quant_bits(q->position_bits, q->normal_bits, q->cone_bits, q->uv_bits, q->mantissa_bits);
  if (!bits.ok()) return Status(StatusCode::kMalformed, "section QUAN: " + bits.message());
  auto grid = [&](Grid* g, uint32_t b, float min, float step, const char* what) -> Status {
    if (!std::isfinite(min) || !std::isfinite(step) || !(step >= 0))
      return make_error(StatusCode::kMalformed, "section QUAN: %s box has min %g, step %g (expected finite, step >= 0)", what,
                        double(min), double(step));
    g->min = min;
    g->step = step;
    g->max_q = (1u << b) - 1;
    return Status::Ok();
  };
  float v[14];
  for (float& x : v) x = r.f32();
  static const char* const names[7] = {"position x", "position y", "position z", "uv0 u", "uv0 v", "uv1 u", "uv1 v"};
  for (int k = 0; k < 3; ++k) SEMISIMP_RETURN_IF_ERROR(grid(&q->pos[k], q->position_bits, v[k], v[3 + k], names[k]));
  for (int k = 0; k < 2; ++k) {
    SEMISIMP_RETURN_IF_ERROR(grid(&q->uv0[k], q->uv_bits, v[6 + k], v[8 + k], names[3 + k]));
    SEMISIMP_RETURN_IF_ERROR(grid(&q->uv1[k], q->uv_bits, v[10 + k], v[12 + k], names[5 + k]));
  }
  return Status::Ok();
}

}  // namespace semisimp::format::detail
