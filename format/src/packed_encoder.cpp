// Packed layout writer: quantization, prediction, streaming order, zstd.
//
// The file holds, in this order: INFO, QUAN (when quantized), META, MATL, SKEL (every id:
// order list, children, wedge nodes, wedge parents), STRM (the per-node, per-wedge and
// per-face data in streaming order, in chunks), then PART, JOUR, TEXS, QUAD. A reader that
// has SKEL and the first chunks can show the coarse cuts (decode_prefix).
//
// Prediction, chosen for what a simplification hierarchy makes likely:
//  * a node's quantized position is coded against its parent's (decoded first, coarse to
//    fine); the second child against 2·parent − first child, since a collapse places the
//    parent near the middle of its children;
//  * error bounds and radii of interior children against their parent's codes (leaves,
//    usually 0, raw); cone axes and angles against the parent's;
//  * a sphere centre against its node's position; wedge attributes against the parent
//    wedge's; the order list as deltas from "previous + 1" (an unedited hierarchy costs
//    nothing); children against their parent's id;
//  * a face is grouped under the collapse that removes it (so face_death costs one count
//    per collapse) and, when its corners are one in each child's subtree plus one outside —
//    which is what "removed by this collapse" means — each corner in a child's subtree is
//    coded as its offset in that subtree's depth-first leaf range (usually 0 or tiny near
//    the leaves) plus its rank among its vertex's wedges (usually 0); other corners as
//    depth-first deltas. Faces whose corners do not fit are coded one corner at a time.
//    A group's first face id is predicted from its first corner (files list faces and
//    vertices in similar orders), the next ones from the previous id.
// Streams are separate (a chunk is one zstd frame of 16 streams), and fixed-width streams
// are byte-plane shuffled, which is what makes zstd effective on them.
//
// 2.0 streaming ids (EncodeOptions::renumber; the asset arrives renumbered by
// renumber.cpp): SKEL holds the tree's shape and the order of splits instead of ids, faces
// carry no id, and four fields move to streams of their own (20 in all): the high part of
// position codes (their low byte is near-uniform noise, the rest a magnitude zstd can
// model), the error deltas of interior children, corner wedge ranks and third-corner
// deltas — zstd keeps one set of literal statistics per stream region, and mixing these
// with the small child-range offsets cost about 17 bits per vertex on the bunny.
//
// 3.0 compact (EncodeOptions::compact; docs/format.md "Compact"): the same content, but
// positions, error bounds, face groups, symbols and corners go through an adaptive range
// coder (range_coder.h) into one stream per chunk, with the contexts of compact.h, and the
// split order and shape through one in SKEL (each split a uniform rank among the
// splittable nodes). A chunk is then written split by split — the cut update (CutTracker:
// the loaded faces filed under the cut nodes holding their corners, as a progressive-mesh
// decoder keeps the current mesh's neighbourhoods, Hoppe 1996 §5), the split's faces (each
// third corner as an index among the nodes adjacent to both children), the children's data
// (a copy of the parent's position as one flag, as half-edge collapses make; otherwise
// predicted by the mean of the child's ring in the cut).
// 3.1 (the decoder still reads 3.0) added 15-bit probabilities whose adaptation slows as a
// model ages, position residuals on the ring's scale along each axis, face symbols on the
// group's previous symbol, the wing coded first and predicted as the candidate on the face's
// side of the split's edge (CutTracker::follows), and a corner first looked up among its
// node's leaves that already share a face with the wing (CutTracker::corner_leaves).
// It writes the 3.2 coding (kCompactMinor; the decoder still reads 3.0 and 3.1): a child
// with a ring has its position coded in the ring's frame (compact.h, RingFrame: the two
// minor axes of the ring fan's normal first, then the major one on the plane through the
// parent), and the first child's "kept the parent's position" flag is conditioned on
// which child's ring is centred on the parent (CutTracker::kept_end_context).
#include <algorithm>
#include <cmath>

#include "compact.h"
#include "packed.h"

namespace semisimp::format::detail {
namespace {

float round_up_to_float(double v) {
  float f = float(v);
  if (double(f) < v) f = std::nextafter(f, INFINITY);
  return f;
}

class PackedEncoder {
 public:
  PackedEncoder(const Asset& a, const EncodeOptions& o)
      : a_(a), h_(a.hierarchy), o_(o), quantized_(o.quantize), stream_ids_(o.renumber || o.compact), compact_(o.compact) {
    if (compact_) m_ = std::make_unique<CompactModels>();
  }

  Status run(std::vector<uint8_t>* out) {
    build_skeleton(h_.leaf_count, h_.node_count, a_.mesh.wedge_count(), h_.children, h_.order, h_.wedge_node, &sk_);
    if (quantized_) SEMISIMP_RETURN_IF_ERROR(prepare_quantization());
    std::vector<SectionOut> sections;
    auto add = [&](uint32_t type, const std::vector<uint8_t>& raw, bool compress) -> Status {
      sections.emplace_back();
      return make_section(type, raw, compress, o_.zstd_level, &sections.back());
    };
    SEMISIMP_RETURN_IF_ERROR(add(kSecInfo, write_info(info_of(a_)), false));
    if (quantized_) SEMISIMP_RETURN_IF_ERROR(add(kSecQuant, write_quant(q_), false));
    SEMISIMP_RETURN_IF_ERROR(add(kSecMeta, write_meta(a_.metadata), true));
    SEMISIMP_RETURN_IF_ERROR(add(kSecMaterials, write_materials(a_.mesh.materials), true));
    SEMISIMP_RETURN_IF_ERROR(add(kSecSkeleton, write_skeleton(), true));
    sections.emplace_back();
    sections.back().type = kSecStream;
    SEMISIMP_RETURN_IF_ERROR(write_stream(&sections.back().bytes));
    SEMISIMP_RETURN_IF_ERROR(add_build_order_section(h_, stream_ids_, o_.zstd_level, &sections));
    if (!a_.partitions.empty()) SEMISIMP_RETURN_IF_ERROR(add(kSecPartitions, write_partitions(a_.partitions), true));
    if (!a_.journal.empty())
      SEMISIMP_RETURN_IF_ERROR(add(kSecJournal, std::vector<uint8_t>(a_.journal.begin(), a_.journal.end()), true));
    if (has_textures(a_.mesh.materials)) SEMISIMP_RETURN_IF_ERROR(add(kSecTextures, write_textures(a_.mesh.materials), true));
    if (!h_.quadrics.empty()) {
      std::vector<uint8_t> shuffled(h_.quadrics.size() * 8);
      shuffle_bytes(reinterpret_cast<const uint8_t*>(h_.quadrics.data()), h_.quadrics.size(), 8, shuffled.data());
      SEMISIMP_RETURN_IF_ERROR(add(kSecQuadrics, shuffled, true));
    }
    write_container((quantized_ ? kFileQuantized : 0) | (stream_ids_ ? kFileStreamIds : 0) | (compact_ ? kFileCompact : 0),
                    sections, kPackedAlignment, out, compact_ ? kCompactMinor : 0);
    return Status::Ok();
  }

 private:
  Status prepare_quantization() {
    q_.position_bits = o_.position_bits;
    q_.normal_bits = o_.normal_bits;
    q_.cone_bits = o_.cone_bits;
    q_.uv_bits = o_.uv_bits;
    q_.mantissa_bits = o_.scalar_mantissa_bits;
    const uint32_t N = h_.node_count, W = h_.wedge_count();
    // The position box covers node positions and sphere centres, so every code is in range.
    for (int k = 0; k < 3; ++k) {
      float lo = INFINITY, hi = -INFINITY;
      for (uint32_t n = 0; n < N; ++n)
        for (float v : {h_.positions[3 * size_t(n) + size_t(k)], h_.spheres[4 * size_t(n) + size_t(k)]}) {
          lo = std::min(lo, v);
          hi = std::max(hi, v);
        }
      const StridedValues values[2] = {{h_.positions.data() + k, N, 3}, {h_.spheres.data() + k, N, 4}};
      q_.pos[k] = N ? fit_grid(lo, hi, o_.position_bits, values) : make_grid(0, 0, o_.position_bits);
    }
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(q_.pos[k].dequantize(q_.pos[k].max_q)))
        return make_error(StatusCode::kInvalidArgument, "positions span too wide a range to quantize (axis %d); use exact mode", k);
    qpos_.resize(3 * size_t(N));
    for (size_t i = 0; i < qpos_.size(); ++i) qpos_[i] = q_.pos[i % 3].quantize(h_.positions[i]);
    prepare_codes();
    const uint32_t mask = a_.mesh.attributes;
    auto uv_grids = [&](const std::vector<float>& mesh_uv, const std::vector<float>& int_uv, Grid* grids,
                        std::vector<uint32_t>* codes) {
      for (int k = 0; k < 2; ++k) {
        float lo = INFINITY, hi = -INFINITY;
        for (const auto* arr : {&mesh_uv, &int_uv})
          for (size_t i = size_t(k); i < arr->size(); i += 2) {
            lo = std::min(lo, (*arr)[i]);
            hi = std::max(hi, (*arr)[i]);
          }
        const StridedValues values[2] = {{mesh_uv.data() + k, mesh_uv.size() / 2, 2}, {int_uv.data() + k, int_uv.size() / 2, 2}};
        grids[k] = W ? fit_grid(lo, hi, o_.uv_bits, values) : make_grid(0, 0, o_.uv_bits);
      }
      codes->resize(2 * size_t(W));
      for (uint32_t w = 0; w < W; ++w)
        for (int k = 0; k < 2; ++k) (*codes)[2 * size_t(w) + size_t(k)] = grids[k].quantize(uv_value(mesh_uv, int_uv, w, k));
    };
    if (mask & kAttrUV0) uv_grids(a_.mesh.wedges.uv0, h_.interior_wedges.uv0, q_.uv0, &quv_[0]);
    else q_.uv0[0] = q_.uv0[1] = make_grid(0, 0, o_.uv_bits);
    if (mask & kAttrUV1) uv_grids(a_.mesh.wedges.uv1, h_.interior_wedges.uv1, q_.uv1, &quv_[1]);
    else q_.uv1[0] = q_.uv1[1] = make_grid(0, 0, o_.uv_bits);
    for (const Grid* set : {q_.uv0, q_.uv1})
      for (int k = 0; k < 2; ++k)
        if (!std::isfinite(set[k].dequantize(set[k].max_q)))
          return make_error(StatusCode::kInvalidArgument, "texture coordinates span too wide a range to quantize; use exact mode");
    if (mask & kAttrNormal) {
      qnormal_.resize(2 * size_t(W));
      for (uint32_t w = 0; w < W; ++w) {
        const float* n = attr(a_.mesh.wedges.normals, h_.interior_wedges.normals, w, 3);
        oct_encode(n, o_.normal_bits, &qnormal_[2 * size_t(w)], &qnormal_[2 * size_t(w) + 1]);
      }
    }
    return Status::Ok();
  }

  /// Attribute row of wedge w (mesh part, then interior part).
  const float* attr(const std::vector<float>& mesh, const std::vector<float>& interior, uint32_t w, uint32_t comps) const {
    const uint32_t Wm = a_.mesh.wedge_count();
    return w < Wm ? &mesh[size_t(w) * comps] : &interior[size_t(w - Wm) * comps];
  }
  float uv_value(const std::vector<float>& mesh, const std::vector<float>& interior, uint32_t w, int k) const {
    return attr(mesh, interior, w, 2)[k];
  }

  /// Streaming ids (2.0): the asset is renumbered (renumber.cpp), so a child's id is the
  /// next free id of its kind; what remains is each split's shape and which node it splits.
  void write_tree_shape(ByteWriter* w) const {
    const uint32_t L = h_.leaf_count, I = h_.node_count - L;
    uint32_t leaf_roots = 0;
    for (uint32_t r = 0; r < sk_.root_count; ++r) leaf_roots += sk_.intro[r] < L ? 1 : 0;
    w->varint(leaf_roots);
    w->varint(sk_.root_count - leaf_roots);
    if (compact_) {
      write_compact_shape(w, sk_.root_count - leaf_roots);
      return;
    }
    for (uint32_t s = 0; s < I; ++s) {
      const uint32_t x = sk_.step_node(h_.order, s);
      w->u8(uint8_t((h_.children[2 * size_t(x)] >= L ? 1 : 0) | (h_.children[2 * size_t(x) + 1] >= L ? 2 : 0)));
    }
    // Split nodes: zigzag deltas, their low bytes first, then the rest of each as a varint.
    int64_t prev = int64_t(L) - 1;
    ByteWriter high;
    for (uint32_t s = 0; s < I; ++s) {
      const int64_t x = sk_.step_node(h_.order, s), r = x - prev - 1;
      const uint64_t z = (uint64_t(r) << 1) ^ uint64_t(r >> 63);
      w->u8(uint8_t(z & 0xFF));
      high.varint(z >> 8);
      prev = x;
    }
    w->raw(high.bytes.data(), high.bytes.size());
  }

  /// 3.0 compact: per split, the split node as a uniform rank among the splittable nodes
  /// (interior, introduced, not split yet; ids ascending), then its shape's two bits on the
  /// node's depth; range-coded, after a varint of the coded bytes' count.
  void write_compact_shape(ByteWriter* w, uint32_t interior_roots) const {
    const uint32_t L = h_.leaf_count, I = h_.node_count - L;
    Fenwick front(I);
    std::vector<uint32_t> depth(I, 0);
    for (uint32_t r = 0; r < interior_roots; ++r) front.add(r, 1);
    uint32_t splittable = interior_roots;
    RangeEncoder ac(kProbBits31);
    CompactModels& m = *m_;
    for (uint32_t s = 0; s < I; ++s) {
      const uint32_t x = sk_.step_node(h_.order, s), xi = x - L;
      ac.uniform(front.prefix(xi), splittable);
      front.add(xi, -1);
      --splittable;
      const uint32_t d = std::min(depth[xi], kSizeBuckets - 1);
      const uint32_t b0 = h_.children[2 * size_t(x)] >= L ? 1 : 0, b1 = h_.children[2 * size_t(x) + 1] >= L ? 1 : 0;
      ac.bit(m.shape[0][d], b0);
      ac.bit(m.shape[1 + b0][d], b1);
      for (int k = 0; k < 2; ++k) {
        const uint32_t c = h_.children[2 * size_t(x) + size_t(k)];
        if (c < L) continue;
        front.add(c - L, 1);
        ++splittable;
        depth[c - L] = depth[xi] + 1;
      }
    }
    const std::vector<uint8_t> bytes = ac.finish();
    w->varint(bytes.size());
    w->raw(bytes.data(), bytes.size());
  }

  std::vector<uint8_t> write_skeleton() const {
    ByteWriter w;
    const uint32_t L = h_.leaf_count, N = h_.node_count;
    if (stream_ids_) {
      write_tree_shape(&w);
      write_wedges(&w);
      return std::move(w.bytes);
    }
    int64_t prev = int64_t(L) - 1;
    for (uint32_t n : h_.order) {
      w.svarint(int64_t(n) - prev - 1);
      prev = n;
    }
    for (uint32_t n = L; n < N; ++n) {
      const int64_t c0 = h_.children[2 * size_t(n)], c1 = h_.children[2 * size_t(n) + 1];
      w.svarint(int64_t(n) - c0);
      w.svarint(c1 - c0);
    }
    write_wedges(&w);
    return std::move(w.bytes);
  }

  void write_wedges(ByteWriter* w) const {
    int64_t prev_node = 0;
    for (uint32_t node : h_.wedge_node) {
      w->svarint(int64_t(node) - prev_node);
      prev_node = node;
    }
    for (uint32_t p : h_.wedge_parent) w->varint(p == kNone ? 0 : 1 + uint64_t(sk_.wedge_rank[p]));
  }

  Status write_stream(std::vector<uint8_t>* out) {
    const uint32_t I = h_.node_count - h_.leaf_count, F = a_.mesh.face_count();
    // Faces by group: 0 = removed by no collapse, s + 1 = removed by streaming step s.
    group_first_.assign(size_t(I) + 2, 0);
    auto group_of = [&](uint32_t f) {
      const uint32_t d = h_.face_death[f];
      return d == kNone ? 0u : I - sk_.order_pos[d - h_.leaf_count];  // = s + 1
    };
    for (uint32_t f = 0; f < F; ++f) ++group_first_[group_of(f) + 1];
    for (uint32_t g = 0; g <= I; ++g) group_first_[g + 1] += group_first_[g];
    group_faces_.assign(F, 0);
    std::vector<uint32_t> fill(group_first_.begin(), group_first_.end() - 1);
    for (uint32_t f = 0; f < F; ++f) group_faces_[fill[group_of(f)]++] = f;

    const std::vector<uint32_t> ends = chunk_ends(I, o_.first_chunk_collapses);
    ByteWriter dir;
    dir.u32(uint32_t(ends.size()));
    std::vector<uint8_t> frames;
    uint32_t begin = 0;
    for (uint32_t end : ends) {
      std::vector<uint8_t> raw = write_chunk(begin, end);
      const size_t before = frames.size();
      SEMISIMP_RETURN_IF_ERROR(zstd_compress(raw, o_.zstd_level, &frames));
      const size_t stored = frames.size() - before;
      dir.u32(end);
      dir.u32(group_first_[end + 1]);
      dir.u32(uint32_t(raw.size()));
      dir.u32(uint32_t(stored));
      dir.u32(crc32c(frames.data() + before, stored));
      begin = end;
    }
    dir.u32(crc32c(dir.bytes.data(), dir.bytes.size()));
    *out = std::move(dir.bytes);
    out->insert(out->end(), frames.begin(), frames.end());
    return Status::Ok();
  }

  void put_float(uint32_t stream, float v) { s_[stream].f32(v); }

  void write_node(uint32_t x) {
    const uint32_t p = sk_.parent[x];
    const size_t xi = size_t(x);
    if (!quantized_) {
      for (int k = 0; k < 3; ++k) put_float(kStreamPosition, h_.positions[3 * xi + size_t(k)]);
      put_float(kStreamError, h_.error_bound[xi]);
      put_float(kStreamQslim, h_.qslim_error[xi]);
      for (int k = 0; k < 4; ++k) put_float(kStreamSphere, h_.spheres[4 * xi + size_t(k)]);
      for (int k = 0; k < 4; ++k) put_float(kStreamCone, h_.cones[4 * xi + size_t(k)]);
      return;
    }
    ByteWriter& pos = s_[kStreamPosition];
    if (compact_) write_compact_position(x, p);
    for (int k = 0; k < 3 && !compact_; ++k) {
      const int64_t qx = qpos_[3 * xi + size_t(k)];
      uint64_t v;
      if (p == kNone) {
        v = uint64_t(qx);
      } else {
        const int64_t qp = qpos_[3 * size_t(p) + size_t(k)];
        const uint32_t first = h_.children[2 * size_t(p)];
        const int64_t r = first == x ? qx - qp : qx - (2 * qp - int64_t(qpos_[3 * size_t(first) + size_t(k)]));
        v = (uint64_t(r) << 1) ^ uint64_t(r >> 63);  // zigzag
      }
      if (stream_ids_) {
        // 2.0: the low byte (near-uniform noise) apart from the rest (the magnitude).
        pos.u8(uint8_t(v & 0xFF));
        s_[kStreamPositionHigh].varint(v >> 8);
      } else {
        pos.varint(v);
      }
    }
    // Scalars: leaves raw (their error and radius are usually 0), interior children as a
    // delta from the parent's code (a child's bound is below its parent's, and close).
    const Codes& cx = codes_[xi];
    const bool predict = p != kNone && x >= h_.leaf_count;
    const Codes* cp = p != kNone ? &codes_[p] : nullptr;
    auto scalar = [&](uint32_t stream, uint32_t code, uint32_t parent_code) {
      if (compact_ && stream == kStreamError) {
        CompactModels& m = *m_;
        if (predict)
          ac_.sint(m.error_child[x == h_.children[2 * size_t(p)] ? 0 : 1][bucket(sk_.hi[x] - sk_.lo[x], kSizeBuckets - 1)],
                   int64_t(parent_code) - int64_t(code));
        else
          ac_.uint(p == kNone ? m.error_root : m.error_leaf, code);
        return;
      }
      if (predict) s_[stream_ids_ && stream == kStreamError ? kStreamErrorDelta : stream].svarint(int64_t(code) - int64_t(parent_code));
      else s_[stream].varint(code);
    };
    scalar(kStreamError, cx.error, cp ? cp->error : 0);
    s_[kStreamQslim].varint(cx.qslim);  // not monotone: a parent's does not predict it
    for (int k = 0; k < 3; ++k) s_[kStreamSphere].svarint(int64_t(cx.centre[k]) - int64_t(qpos_[3 * xi + size_t(k)]));
    scalar(kStreamSphere, cx.radius, cp ? cp->radius : 0);
    // Cones: axis and angle code against the parent's (a child's normals lie near its
    // parent's cone).
    for (int k = 0; k < 3; ++k) {
      const uint32_t c = k == 0 ? cx.cone_u : k == 1 ? cx.cone_v : cx.cone_cos;
      const uint32_t pc = !cp ? 0 : k == 0 ? cp->cone_u : k == 1 ? cp->cone_v : cp->cone_cos;
      if (cp) s_[kStreamCone].svarint(int64_t(c) - int64_t(pc));
      else s_[kStreamCone].varint(c);
    }
  }

  /// 3.0 compact: a node's position codes (CompactModels for the contexts).
  void write_compact_position(uint32_t x, uint32_t p) {
    CompactModels& m = *m_;
    const uint32_t* qx = &qpos_[3 * size_t(x)];
    if (p == kNone) {
      for (int k = 0; k < 3; ++k) ac_.uint(m.root_position, qx[k]);
      return;
    }
    const uint32_t* qp = &qpos_[3 * size_t(p)];
    const uint32_t first = h_.children[2 * size_t(p)], sibling = h_.children[2 * size_t(p) + 1];
    const bool second = x != first, leaf = x < h_.leaf_count;
    auto same = [&](uint32_t n) {
      const uint32_t* q = &qpos_[3 * size_t(n)];
      return q[0] == qp[0] && q[1] == qp[1] && q[2] == qp[2];
    };
    auto codes = [&](uint32_t n) { return &qpos_[3 * size_t(n)]; };
    int64_t pred[3] = {qp[0], qp[1], qp[2]};
    if (!second) {
      // Both flags first: which child (if any) kept the parent's position, so that the
      // other one's ring can include it.
      first_kept_parent_ = same(x);
      second_kept_parent_ = false;
      // 3.2: on which child's ring is centred on the parent (the kept end's).
      ac_.bit(m.same_as_parent32[leaf][cut_.kept_end_context(x, sibling, codes, qp, &first_sums_)], first_kept_parent_ ? 1 : 0);
      if (first_kept_parent_) return;
      second_kept_parent_ = same(sibling);
      ac_.bit(m.same_as_parent[1][sibling < h_.leaf_count], second_kept_parent_ ? 1 : 0);
    } else {
      if (second_kept_parent_) return;
      if (!first_kept_parent_)
        for (int k = 0; k < 3; ++k) pred[k] = 2 * int64_t(qp[k]) - int64_t(qpos_[3 * size_t(first) + size_t(k)]);
    }
    const bool other_end = second ? first_kept_parent_ : second_kept_parent_;
    // The mean of the child's ring in the cut (a first child's sibling only when it is
    // known: at the parent's position).
    const uint32_t skip = second || second_kept_parent_ ? kNone : sibling;
    // A first child's ring without its sibling was summed for the flag's context.
    RingSums fresh;
    if (skip == kNone) cut_.ring_sums(x, skip, codes, qp, &fresh);
    const RingSums& rs = skip == kNone ? fresh : first_sums_;
    const int64_t* sum = rs.sum;
    const uint64_t* spread = rs.spread;
    const uint32_t count = rs.count;
    const bool ring = count >= kMinRing;
    if (ring) blend_ring_prediction(pred, sum, count, other_end);
    const uint32_t kind = position_kind(second, leaf, other_end, ring);
    RingFrame f;
    if (ring && make_frame(rs.normal, &f)) {
      // 3.2: the minor axes, then the major one against the plane through the parent.
      int64_t t[3], q[3] = {qx[0], qx[1], qx[2]};
      frame_tangent_prediction(t, pred, sum, count, qp, second, leaf, other_end);
      ac_.sint(m.position_frame[kind - 6][0][spread_bucket(spread[f.t1], count)], q[f.t1] - t[f.t1]);
      ac_.sint(m.position_frame[kind - 6][1][spread_bucket(spread[f.t2], count)], q[f.t2] - t[f.t2]);
      const int64_t r = q[f.d] - frame_major_prediction(f, qp, q);
      ac_.sint(m.position_frame[kind - 6][2][cut_.height_bucket(x, skip, codes, qp, f)], f.normal[f.d] < 0 ? -r : r);
      return;
    }
    if (ring) {
      // 3.1: each axis on the ring's scale along it.
      for (int k = 0; k < 3; ++k)
        ac_.sint(m.position_ring[kind - 6][k][spread_bucket(spread[k], count)], int64_t(qx[k]) - pred[k]);
      return;
    }
    code_residuals(kind, sk_.hi[p] - sk_.lo[p], qx, pred);
  }

  void code_residuals(uint32_t kind, uint32_t parent_size, const uint32_t* q, const int64_t* pred) {
    CompactModels& m = *m_;
    uint32_t b[3];
    b[0] = bucket(parent_size, kSizeBuckets - 1);
    for (int k = 0; k < 3; ++k) {
      const int64_t r = int64_t(q[k]) - pred[k];
      ac_.sint(m.position[kind][k][b[k]], r);
      const uint32_t n = bucket(uint64_t(r < 0 ? -r : r), kSizeBuckets - 1);
      if (k == 0) b[1] = n;
      else if (k == 1) b[2] = (b[1] + n + 1) / 2;
    }
  }

  /// Every code of a node, computed once (children are predicted from their parent's).
  struct Codes {
    uint32_t error = 0, qslim = 0, radius = 0, centre[3] = {0, 0, 0}, cone_u = 0, cone_v = 0, cone_cos = 0;
  };

  void prepare_codes() {
    const uint32_t mb = q_.mantissa_bits;
    // Half the cell diagonal, and a float ulp of the box's largest coordinate per axis for
    // the rounding of dequantize().
    double d2 = 0;
    for (const Grid& g : q_.pos) {
      const double top = std::max(std::fabs(double(g.min)), std::fabs(double(g.dequantize(g.max_q))));
      const double e = 0.5 * double(g.step) + (double(std::nextafter(float(top), INFINITY)) - top);
      d2 += e * e;
    }
    centre_slack_ = std::sqrt(d2);
    // Centres that are all on the grid already (a decoded file being written again) have no
    // error: no slack, so that re-writing a decoded file gives back the same radii.
    bool centres_on_grid = true;
    for (uint32_t n = 0; n < h_.node_count && centres_on_grid; ++n)
      for (int k = 0; k < 3; ++k) {
        const float c = h_.spheres[4 * size_t(n) + size_t(k)];
        centres_on_grid = centres_on_grid && q_.pos[k].dequantize(q_.pos[k].quantize(c)) == c;
      }
    if (centres_on_grid) centre_slack_ = 0;
    codes_.resize(h_.node_count);
    for (uint32_t n = 0; n < h_.node_count; ++n) {
      const size_t xi = n;
      Codes& c = codes_[n];
      encode_scalar(h_.error_bound[xi], mb, &c.error);  // range checked in encode_packed
      encode_scalar(h_.qslim_error[xi], mb, &c.qslim);
      for (int k = 0; k < 3; ++k) c.centre[k] = q_.pos[k].quantize(h_.spheres[4 * xi + size_t(k)]);
      // The radius grows by the largest error the centre can have (half a grid cell's
      // diagonal, plus float rounding), then rounds up: the decoded sphere contains the
      // original one. The bound rather than each centre's actual error, so that equal
      // radii stay equal codes (leaves' zero radii cost nothing).
      encode_scalar(round_up_to_float(double(h_.spheres[4 * xi + 3]) + centre_slack_), mb, &c.radius);
      const float* axis = &h_.cones[4 * xi];
      oct_encode(axis, q_.cone_bits, &c.cone_u, &c.cone_v);
      float decoded[3];
      oct_decode(c.cone_u, c.cone_v, q_.cone_bits, decoded);
      // A cone that is exactly a decodable one (read from a quantized file) is kept as it
      // is: it already holds the widening of its first encoding.
      const uint32_t exact = exact_cone_cos_code(h_.cones[4 * xi + 3]);
      const bool same_axis = decoded[0] == axis[0] && decoded[1] == axis[1] && decoded[2] == axis[2];
      c.cone_cos = same_axis && exact <= kConeCodeMax ? exact : encode_cone_cos(widen_cone(axis, h_.cones[4 * xi + 3], decoded));
    }
  }

  void write_wedge(uint32_t w) {
    const WedgeAttributes &mw = a_.mesh.wedges, &iw = h_.interior_wedges;
    const uint32_t mask = a_.mesh.attributes, p = h_.wedge_parent[w];
    if (mask & kAttrNormal) {
      if (!quantized_) {
        for (int k = 0; k < 3; ++k) put_float(kStreamNormal, attr(mw.normals, iw.normals, w, 3)[k]);
      } else {
        for (int k = 0; k < 2; ++k) {
          const int64_t c = qnormal_[2 * size_t(w) + size_t(k)];
          if (p == kNone) s_[kStreamNormal].varint(uint64_t(c));
          else s_[kStreamNormal].svarint(c - int64_t(qnormal_[2 * size_t(p) + size_t(k)]));
        }
      }
    }
    for (int set = 0; set < 2; ++set) {
      if (!(mask & (set ? kAttrUV1 : kAttrUV0))) continue;
      const uint32_t stream = set ? kStreamUV1 : kStreamUV0;
      if (!quantized_) {
        for (int k = 0; k < 2; ++k) put_float(stream, attr(set ? mw.uv1 : mw.uv0, set ? iw.uv1 : iw.uv0, w, 2)[k]);
        continue;
      }
      for (int k = 0; k < 2; ++k) {
        const int64_t c = quv_[set][2 * size_t(w) + size_t(k)];
        if (p == kNone) s_[stream].varint(uint64_t(c));
        else s_[stream].svarint(c - int64_t(quv_[set][2 * size_t(p) + size_t(k)]));
      }
    }
    if (mask & kAttrColor)
      for (int k = 0; k < 4; ++k) put_float(kStreamColor, attr(mw.colors, iw.colors, w, 4)[k]);
    if (mask & kAttrJoints) {
      const uint32_t Wm = a_.mesh.wedge_count();
      const uint16_t* j = w < Wm ? &mw.joints[4 * size_t(w)] : &iw.joints[4 * size_t(w - Wm)];
      for (int k = 0; k < 4; ++k) s_[kStreamJoints].u16(j[k]);
    }
    if (mask & kAttrWeights)
      for (int k = 0; k < 4; ++k) put_float(kStreamWeights, attr(mw.weights, iw.weights, w, 4)[k]);
  }

  /// Corner k of face f: its leaf's depth-first index and its rank among the leaf's wedges.
  uint32_t dfs_of(uint32_t w) const { return sk_.lo[h_.wedge_node[w]]; }
  // Which of a face's corners w[0..2] lie in the leaf ranges of children a and b of the node
  // whose split returns it: the last such corner (ia, ib) and how many (na, nb).
  void corners_in_children(const uint32_t* w, uint32_t a, uint32_t b, int* ia, int* ib, int* na, int* nb) const {
    *ia = *ib = -1;
    *na = *nb = 0;
    for (int k = 0; k < 3; ++k) {
      const uint32_t d = dfs_of(w[k]);
      if (d >= sk_.lo[a] && d < sk_.hi[a]) *ia = k, ++*na;
      if (d >= sk_.lo[b] && d < sk_.hi[b]) *ib = k, ++*nb;
    }
  }

  /// The first face of a group is predicted from its first corner: meshes list faces and
  /// vertices in a similar order, at about F/W faces per wedge; later faces of a group (the
  /// few around one collapsed edge) follow the previous id closely.
  int64_t predict_face(uint32_t first_corner) const {
    const uint64_t Wm = std::max<uint64_t>(1, a_.mesh.wedge_count());
    return int64_t(uint64_t(first_corner) * a_.mesh.face_count() / Wm);
  }

  void write_face(uint32_t f, uint32_t split, bool first_of_group, int64_t* prev_id) {
    const uint32_t* w = &a_.mesh.corners[3 * size_t(f)];
    face_ = f;
    write_corners(w, split);
    s_[kStreamFaceMaterial].varint(a_.mesh.face_material[f]);
    if (!stream_ids_) s_[kStreamFaceId].svarint(int64_t(f) - (first_of_group ? predict_face(w[0]) : *prev_id + 1));
    *prev_id = f;
  }

  /// 3.0 compact: the fields of write_corners, range-coded in the same order.
  void write_compact_corners(const uint32_t* w, uint32_t split) {
    CompactModels& m = *m_;
    auto symbol = [&](uint32_t v) {
      BitModel* t = m.symbol31[split != kNone][prev_symbol_];
      uint32_t node = 1;
      for (int i = 2; i >= 0; --i) {
        const uint32_t b = (v >> i) & 1;
        ac_.bit(t[node], b);
        node = 2 * node + b;
      }
      prev_symbol_ = v;
    };
    if (split != kNone) {
      const uint32_t a = h_.children[2 * size_t(split)], b = h_.children[2 * size_t(split) + 1];
      int ia, ib, na, nb;
      corners_in_children(w, a, b, &ia, &ib, &na, &nb);
      if (na == 1 && nb == 1) {
        const int io = 3 - ia - ib;
        symbol(uint32_t(ia * 2 + (ib == (ia + 1) % 3 ? 0 : 1)));
        // The third corner first: in one of the wing candidates (nodes adjacent to both
        // children in the cut), as the candidate's index; else (below) as a depth-first
        // delta. A used candidate is dropped (a split's faces have distinct wings).
        const uint32_t d_o = dfs_of(w[io]);
        uint32_t found = uint32_t(wings_.size());
        for (uint32_t i = 0; i < wings_.size(); ++i)
          if (d_o >= sk_.lo[wings_[i]] && d_o < sk_.hi[wings_[i]]) found = i;
        const bool in_wing = found < wings_.size();
        ac_.bit(m.wing_found[wings_.empty() ? 0 : wings_.size() == 1 ? 1 : 2], in_wing ? 1 : 0);
        uint32_t node[3];
        node[ia] = a;
        node[ib] = b;
        node[io] = kNone;
        if (in_wing) {
          node[io] = wings_[found];
          write_wing_index(found, a, ib == (ia + 1) % 3);
          wings_.erase(wings_.begin() + found);
        }
        // Then the corners in a and b (and in the wing) as leaves of their node: one of the
        // node's leaves already sharing a face with the wing or the other child (the
        // split's earlier faces), or an offset in the node's leaf range.
        const uint32_t wn = node[io];
        write_compact_leaf(0, a, dfs_of(w[ia]), wn, b);
        ac_.uint(m.rank[0], sk_.wedge_rank[w[ia]]);
        write_compact_leaf(1, b, dfs_of(w[ib]), wn, a);
        ac_.uint(m.rank[1], sk_.wedge_rank[w[ib]]);
        if (in_wing) {
          write_compact_leaf(2, wn, d_o, a, b);
        } else {
          ac_.sint(m.third[bucket(sk_.hi[split] - sk_.lo[split], kSizeBuckets - 1)], int64_t(d_o) - int64_t(dfs_of(w[ia])));
          node[io] = cut_.find(h_.wedge_node[w[io]], sk_.parent.data());
        }
        ac_.uint(m.rank[2], sk_.wedge_rank[w[io]]);
        const uint32_t dfs[3] = {dfs_of(w[0]), dfs_of(w[1]), dfs_of(w[2])};
        cut_.add_face(face_, dfs, node);
        return;
      }
    }
    symbol(kSymbolRaw);
    int64_t ref = split == kNone ? 0 : sk_.lo[split];
    uint32_t dfs[3], node[3];
    for (int k = 0; k < 3; ++k) {
      const int64_t d = dfs_of(w[k]);
      ac_.sint(m.raw_delta, d - ref);
      ac_.uint(m.rank[2], sk_.wedge_rank[w[k]]);
      ref = d;
      dfs[k] = uint32_t(d);
      node[k] = cut_.find(h_.wedge_node[w[k]], sk_.parent.data());
    }
    cut_.add_face(face_, dfs, node);
  }

  /// 3.1: the index of a face's wing among the candidates: the first candidate on the
  /// face's side of the split's edge is predicted (a face a -> b -> w has its neighbour
  /// across w-a running a -> w, CutTracker::follows(a, w); a face a -> w -> b the other way),
  /// one flag when it is right; otherwise (or with no such candidate) uniform among the rest.
  void write_wing_index(uint32_t found, uint32_t a, bool a_then_b) {
    const uint32_t n = uint32_t(wings_.size());
    const uint32_t pred = predicted_wing(a, a_then_b);
    if (pred < n) {
      ac_.bit(m_->wing_side, found == pred ? 1 : 0);
      if (found == pred) return;
      ac_.uniform(found - (found > pred ? 1 : 0), n - 1);
      return;
    }
    ac_.uniform(found, n);
  }
  uint32_t predicted_wing(uint32_t a, bool a_then_b) {
    if (wings_.size() < 2) return kNone;
    for (uint32_t i = 0; i < wings_.size(); ++i)
      if (cut_.follows(a, wings_[i]) == a_then_b) return i;
    return kNone;
  }

  /// 3.1: the leaf (depth-first index d) of a corner in node n's subtree: nothing when n is
  /// a leaf; else whether it is one of n's leaves that already share a face with o1 or o2
  /// (and which), or its offset in n's leaf range. `k`: 0, 1 for the children, 2 the wing.
  void write_compact_leaf(uint32_t k, uint32_t n, uint32_t d, uint32_t o1, uint32_t o2) {
    CompactModels& m = *m_;
    const uint32_t size = sk_.hi[n] - sk_.lo[n];
    if (size == 1) return;
    cut_.corner_leaves(n, o1, o2, &known_);
    if (!known_.empty()) {
      const auto it = std::lower_bound(known_.begin(), known_.end(), d);
      const bool hit = it != known_.end() && *it == d;
      ac_.bit(m.leaf_known[k][std::min<size_t>(known_.size(), 3) - 1], hit ? 1 : 0);
      if (hit) {
        ac_.uniform(uint32_t(it - known_.begin()), uint32_t(known_.size()));
        return;
      }
    }
    ac_.uint(m.offset[k][bucket(size, kSizeBuckets - 1)], d - sk_.lo[n]);
  }

  void write_corners(const uint32_t* w, uint32_t split) {
    if (compact_) {
      write_compact_corners(w, split);
      return;
    }
    ByteWriter& out = s_[kStreamFaceCorner];
    ByteWriter& ranks = s_[stream_ids_ ? kStreamCornerRank : kStreamFaceCorner];
    ByteWriter& deltas = s_[stream_ids_ ? kStreamCornerDelta : kStreamFaceCorner];
    if (split != kNone) {
      const uint32_t a = h_.children[2 * size_t(split)], b = h_.children[2 * size_t(split) + 1];
      int ia, ib, na, nb;
      corners_in_children(w, a, b, &ia, &ib, &na, &nb);
      if (na == 1 && nb == 1) {
        const int io = 3 - ia - ib;
        s_[kStreamFaceSymbol].u8(uint8_t(ia * 2 + (ib == (ia + 1) % 3 ? 0 : 1)));
        out.varint(dfs_of(w[ia]) - sk_.lo[a]);
        ranks.varint(sk_.wedge_rank[w[ia]]);
        out.varint(dfs_of(w[ib]) - sk_.lo[b]);
        ranks.varint(sk_.wedge_rank[w[ib]]);
        deltas.svarint(int64_t(dfs_of(w[io])) - int64_t(dfs_of(w[ia])));
        ranks.varint(sk_.wedge_rank[w[io]]);
        return;
      }
    }
    s_[kStreamFaceSymbol].u8(kSymbolRaw);
    int64_t ref = split == kNone ? 0 : sk_.lo[split];
    for (int k = 0; k < 3; ++k) {
      const int64_t d = dfs_of(w[k]);
      deltas.svarint(d - ref);
      ranks.varint(sk_.wedge_rank[w[k]]);
      ref = d;
    }
  }

  std::vector<uint8_t> write_chunk(uint32_t s0, uint32_t s1) {
    for (ByteWriter& s : s_) s.bytes.clear();
    const uint32_t t0 = s0 == 0 ? 0 : sk_.intro_end(s0), t1 = sk_.intro_end(s1);
    auto node_and_wedges = [&](uint32_t x) {
      write_node(x);
      for (uint32_t i = sk_.wedge_first[x]; i < sk_.wedge_first[x + 1]; ++i) write_wedge(sk_.wedge_list[i]);
    };
    int64_t prev_id = -1;
    if (compact_) {
      // Split by split: the split's faces (their wings among the cut's neighbours), then
      // its children's data (predicted from their rings). Other streams keep their order.
      auto group = [&](uint32_t g, uint32_t split) {
        ac_.uint(m_->group[split != kNone], group_first_[g + 1] - group_first_[g]);
        prev_symbol_ = 7;
        for (uint32_t i = group_first_[g]; i < group_first_[g + 1]; ++i)
          write_face(group_faces_[i], split, i == group_first_[g], &prev_id);
      };
      if (s0 == 0) {
        cut_.init(h_.node_count, a_.mesh.face_count());
        for (uint32_t t = 0; t < sk_.root_count; ++t) {
          node_and_wedges(sk_.intro[t]);
          cut_.add_root(sk_.intro[t]);
        }
        group(0, kNone);
      }
      for (uint32_t s = s0; s < s1; ++s) {
        const uint32_t x = sk_.step_node(h_.order, s), a = h_.children[2 * size_t(x)], b = h_.children[2 * size_t(x) + 1];
        cut_.split(x, a, b, sk_.hi[a]);
        cut_.common_neighbours(a, b, &wings_);
        group(s + 1, x);
        node_and_wedges(a);
        node_and_wedges(b);
      }
      s_[kStreamCompact].bytes = ac_.finish();
    }
    for (uint32_t t = t0; t < t1 && !compact_; ++t) node_and_wedges(sk_.intro[t]);
    auto write_group = [&](uint32_t g, uint32_t split) {
      s_[kStreamFaceGroup].varint(group_first_[g + 1] - group_first_[g]);
      for (uint32_t i = group_first_[g]; i < group_first_[g + 1]; ++i)
        write_face(group_faces_[i], split, i == group_first_[g], &prev_id);
    };
    if (s0 == 0 && !compact_) write_group(0, kNone);
    for (uint32_t s = s0; s < s1 && !compact_; ++s) write_group(s + 1, sk_.step_node(h_.order, s));

    ByteWriter raw;
    const uint32_t streams = stream_count(stream_ids_, compact_);
    for (uint32_t k = 0; k < streams; ++k) raw.u32(uint32_t(s_[k].bytes.size()));
    for (uint32_t k = 0; k < streams; ++k) {
      size_t width = 0;
      const std::vector<uint8_t>& b = s_[k].bytes;
      if (fixed_width(k, quantized_, &width) && !b.empty()) {
        const size_t at = raw.bytes.size();
        raw.bytes.resize(at + b.size());
        shuffle_bytes(b.data(), b.size() / width, width, raw.bytes.data() + at);
      } else {
        raw.raw(b.data(), b.size());
      }
    }
    return std::move(raw.bytes);
  }

  const Asset& a_;
  const Hierarchy& h_;
  const EncodeOptions& o_;
  const bool quantized_;
  const bool stream_ids_;  ///< 2.0 streaming ids: the asset is renumbered, ids are implied
  const bool compact_;     ///< 3.0: core values range-coded into kStreamCompact
  std::unique_ptr<CompactModels> m_;  ///< compact contexts, carried from chunk to chunk
  RangeEncoder ac_{kProbBits31};      ///< the current chunk's compact stream (3.1's precision, also 3.2's)
  bool first_kept_parent_ = false;    ///< compact: the current pair's first child = parent
  bool second_kept_parent_ = false;   ///< compact: the current pair's second child = parent
  CutTracker cut_;                    ///< compact: the cut's faces, coarse to fine
  RingSums first_sums_;               ///< compact 3.2: the pair's first child's ring without its sibling
  std::vector<uint32_t> wings_;       ///< compact: wing candidates of the current split
  std::vector<uint32_t> known_;       ///< compact 3.1: a node's leaves already sharing a face with the wing
  uint32_t face_ = 0;                 ///< the face being written
  uint32_t prev_symbol_ = 7;          ///< compact 3.1: the group's previous face's symbol (7: none)
  Skeleton sk_;
  Quant q_;
  std::vector<uint32_t> qpos_, qnormal_, quv_[2];
  std::vector<Codes> codes_;
  double centre_slack_ = 0;
  std::vector<uint32_t> group_first_, group_faces_;
  ByteWriter s_[kStreamCount3];
};

}  // namespace

Status encode_packed(const Asset& a, const EncodeOptions& o, std::vector<uint8_t>* out) {
  if (o.quantize) {
    // Scalars must survive rounding up (a value within 2^-M of FLT_MAX would not).
    const uint32_t mb = o.scalar_mantissa_bits;
    uint32_t code;
    const Hierarchy& h = a.hierarchy;
    for (uint32_t n = 0; n < h.node_count; ++n) {
      const float r = h.spheres[4 * size_t(n) + 3];
      if (!encode_scalar(h.error_bound[n], mb, &code) || !encode_scalar(h.qslim_error[n], mb, &code) ||
          !encode_scalar(r * 2 + 1, mb, &code))
        return make_error(StatusCode::kInvalidArgument, "node %u: error, quadric error or radius too large to quantize", n);
    }
  }
  return PackedEncoder(a, o).run(out);
}

}  // namespace semisimp::format::detail
