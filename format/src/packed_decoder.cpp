// Packed layout reader, whole-file and prefix (streaming) decoding.
//
// Safety is structural: every count is bounded by the bytes that must encode it before
// any array is allocated (a node takes at least 12 stream bytes, a face 4, a wedge 2 of
// SKEL, and zstd expands at most 32768×), so a small hostile file cannot make the decoder
// allocate much; the ids in SKEL are validated (ranges, one parent per node, order list a
// permutation with children first, wedge hierarchy) before anything is derived from them;
// every decoded code is range-checked (grid codes <= 2^bits − 1, face ids unseen and
// < face count, subtree offsets inside the subtree); every stream of a chunk must be
// consumed exactly. The result of a full decode passes validate().
//
// 2.0 streaming ids (file flag bit 2): SKEL holds the tree's shape and the split order, from
// which the ids are rebuilt (read_tree_shape: valid by construction, checked anyway); faces
// take their ids in stream order; chunks have 20 streams (packed.h). The decoded asset is
// then renumbered children first (renumber.cpp, children_first), as engines expect.
//
// 3.0 compact (file flag bit 3): the split order and shape are range-coded in SKEL
// (read_compact_shape), and each chunk's core values in its compact stream, read split by
// split with the encoder's cut tracker (read_compact_steps; docs/format.md "Compact"). The
// coder never reads past its bytes (a read past the end gives zeros and is reported once),
// every decoded value is range-checked as in 2.0, and a coded stream must be consumed
// exactly. Compact counts are bounded too: a node takes >= 8 stream bytes, a face >= 1, a
// split >= 2 adaptive bits of SKEL (max_adaptive_bits_per_byte). The compact coding is the
// file's minor version's: 3.0, 3.1 (15-bit probabilities, ring-scale position contexts,
// symbols on the previous symbol, the wing on the face's side of the edge, corners among the
// leaves already sharing a face with the wing) or 3.2 (3.1 with positions in the ring's
// frame and the kept-position flag on the children's rings); a newer one is refused.
//
// Streaming: chunks decode in file order, each needing only SKEL and earlier chunks (a
// child is predicted from its parent, introduced earlier). A prefix decode stops at the
// first chunk that has not fully arrived.
#include <algorithm>
#include <cmath>

#include "compact.h"
#include "packed.h"

namespace semisimp::format::detail {
namespace {

struct ChunkEntry {
  uint32_t step_end = 0, face_end = 0, raw_size = 0, stored_size = 0, crc = 0;
  uint64_t offset = 0;  // of its frame within the STRM section
};

class PackedDecoder {
 public:
  PackedDecoder(const uint8_t* data, size_t size, const DecodeOptions& o, bool prefix)
      : data_(data), size_(size), o_(o), prefix_(prefix) {}

  Status run(Asset* a, Prefix* prefix) {
    a_ = a;
    SEMISIMP_RETURN_IF_ERROR(read_head());
    SEMISIMP_RETURN_IF_ERROR(read_directory());
    SEMISIMP_RETURN_IF_ERROR(complete_section(kSecSkeleton, &skeleton_, &skeleton_scratch_));
    SEMISIMP_RETURN_IF_ERROR(allocate());
    SEMISIMP_RETURN_IF_ERROR(read_skeleton());
    uint32_t chunks_done = 0;
    for (uint32_t c = 0; c < chunks_.size(); ++c) {
      const ChunkEntry& e = chunks_[c];
      if (stream_->offset + e.offset + e.stored_size > size_) break;  // not arrived yet (prefix only)
      SEMISIMP_RETURN_IF_ERROR(read_chunk(c));
      ++chunks_done;
    }
    if (chunks_done == 0)
      return make_error(StatusCode::kTruncated, "section STRM: its first chunk (the roots) has not arrived (needs byte %llu)",
                        (unsigned long long)(stream_->offset + chunks_[0].offset + chunks_[0].stored_size));
    const bool all_chunks = chunks_done == chunks_.size();
    bool tail_complete = all_chunks;
    for (uint32_t type : {kSecPartitions, kSecJournal, kSecTextures, kSecQuadrics, kSecBuildOrder})
      if (const SectionRef* s = container_.find(type); s && !s->complete()) tail_complete = false;
    if (!prefix_ && !tail_complete)  // cannot happen for a complete file; kept as a guard
      return make_error(StatusCode::kTruncated, "file ends before its last sections");
    SEMISIMP_RETURN_IF_ERROR(read_tail());
    // Without BORD, a file with streaming ids means "the build order is the order list" (its
    // reader numbers interior nodes by order-list place), any other file "the id order".
    if (stream_ids_ && a->hierarchy.build_order.empty()) a->hierarchy.build_order = a->hierarchy.order;
    // The file numbers interior nodes coarse end first; callers get them children first
    // (children_first maps the build order and normalizes it).
    if (stream_ids_) children_first(a, nullptr);
    else normalize_build_order(&a->hierarchy);
    if (tail_complete) {
      SEMISIMP_RETURN_IF_ERROR(validate(*a));
    } else {
      // A partial asset: faces not yet loaded have kNone corners, so only values are checked
      // (zeros of nodes not yet loaded are valid values).
      SEMISIMP_RETURN_IF_ERROR(validate_values(core_of(*a)));
    }
    if (prefix) {
      prefix->collapses_loaded = chunks_[chunks_done - 1].step_end;
      prefix->nodes_loaded = sk_.intro_end(prefix->collapses_loaded);
      prefix->faces_loaded = chunks_[chunks_done - 1].face_end;
      prefix->complete = tail_complete;
    }
    return Status::Ok();
  }

 private:
  /// A section every later step needs in full (INFO, QUAN, META, MATL, SKEL).
  Status complete_section(uint32_t type, std::span<const uint8_t>* payload, std::vector<uint8_t>* scratch) {
    const SectionRef* s = container_.find(type);
    if (!s->complete())
      return make_error(StatusCode::kTruncated, "section %s has not fully arrived (%llu of %llu bytes; needs the first %llu bytes)",
                        type_name(type).c_str(), (unsigned long long)s->available, (unsigned long long)s->size,
                        (unsigned long long)(s->offset + s->size));
    if (o_.verify_checksums) SEMISIMP_RETURN_IF_ERROR(verify_section(*s));
    return section_payload(*s, o_.max_decoded_bytes, scratch, payload);
  }

  Status read_head() {
    SEMISIMP_RETURN_IF_ERROR(parse_container(data_, size_, prefix_, &container_));
    const Container& c = container_;
    if (c.file_flags & kFileFlat) return make_error(StatusCode::kInvalidArgument, "not a packed file");
    quantized_ = (c.file_flags & kFileQuantized) != 0;
    stream_ids_ = (c.file_flags & kFileStreamIds) != 0;
    compact_ = (c.file_flags & kFileCompact) != 0;
    if (compact_ && c.minor > kCompactMinor)
      return make_error(StatusCode::kUnsupportedVersion,
                        "header: file is .lodh version 3.%u with the compact coding of that version; this reader (%u.%u) "
                        "reads compact files 3.0 to 3.%u only (a newer semisimp is needed)",
                        c.minor, kVersionMajor, kVersionMinor, kCompactMinor);
    v31_ = compact_ && c.minor >= 1;
    v32_ = compact_ && c.minor >= 2;
    if (compact_) m_ = std::make_unique<CompactModels>();
    if (!c.find(kSecInfo)) return make_error(StatusCode::kMalformed, "packed file lacks its INFO section");
    std::vector<uint8_t> scratch;
    std::span<const uint8_t> p;
    if (c.find(kSecInfo)->flags != 0) return make_error(StatusCode::kMalformed, "section INFO: flags must be 0");
    SEMISIMP_RETURN_IF_ERROR(complete_section(kSecInfo, &p, &scratch));
    SEMISIMP_RETURN_IF_ERROR(read_info_section(p, &info_));
    SEMISIMP_RETURN_IF_ERROR(check_sections(c, false, quantized_, info_.attributes));
    if (info_.decoded_bytes() > o_.max_decoded_bytes)
      return make_error(StatusCode::kLimitExceeded, "decoded asset would take %llu bytes, the limit is %llu",
                        (unsigned long long)info_.decoded_bytes(), (unsigned long long)o_.max_decoded_bytes);
    if (quantized_) {
      SEMISIMP_RETURN_IF_ERROR(complete_section(kSecQuant, &p, &scratch));
      SEMISIMP_RETURN_IF_ERROR(read_quant(p, &q_));
    }
    SEMISIMP_RETURN_IF_ERROR(complete_section(kSecMeta, &p, &scratch));
    SEMISIMP_RETURN_IF_ERROR(read_meta(p, &a_->metadata));
    SEMISIMP_RETURN_IF_ERROR(complete_section(kSecMaterials, &p, &scratch));
    SEMISIMP_RETURN_IF_ERROR(read_materials(p, info_.material_count, &a_->mesh.materials, &texture_sizes_));
    return Status::Ok();
  }

  Status read_directory() {
    stream_ = container_.find(kSecStream);
    const uint32_t I = info_.node_count - info_.leaf_count;
    ByteReader r(stream_->data, size_t(stream_->available));
    const uint32_t count = r.u32();
    if (r.failed())
      return make_error(StatusCode::kTruncated, "section STRM: the chunk directory has not arrived (needs byte %llu)",
                        (unsigned long long)(stream_->offset + 4));
    if (count == 0 || count > uint64_t(I) + 1)
      return make_error(StatusCode::kMalformed, "section STRM: %u chunks, expected 1 to %llu", count,
                        (unsigned long long)I + 1);
    const uint64_t dir_size = 4 + uint64_t(count) * kChunkEntrySize + 4;
    if (dir_size > stream_->size)
      return make_error(StatusCode::kMalformed, "section STRM: a directory of %u chunks does not fit in %llu bytes", count,
                        (unsigned long long)stream_->size);
    if (dir_size > stream_->available)
      return make_error(StatusCode::kTruncated, "section STRM: the chunk directory has not arrived (needs byte %llu)",
                        (unsigned long long)(stream_->offset + dir_size));
    const uint32_t dir_crc = crc32c(stream_->data, size_t(dir_size - 4));
    chunks_.resize(count);
    uint64_t at = dir_size;
    for (uint32_t c = 0; c < count; ++c) {
      ChunkEntry& e = chunks_[c];
      e.step_end = r.u32();
      e.face_end = r.u32();
      e.raw_size = r.u32();
      e.stored_size = r.u32();
      e.crc = r.u32();
      e.offset = at;
      at += e.stored_size;
      total_raw_ += e.raw_size;
    }
    const uint32_t stored_crc = r.u32();
    if (stored_crc != dir_crc)
      return make_error(StatusCode::kChecksumMismatch, "section STRM: directory checksum is %08X, its bytes give %08X",
                        stored_crc, dir_crc);
    for (uint32_t c = 0; c < count; ++c) {
      const ChunkEntry& e = chunks_[c];
      const uint32_t prev_step = c ? chunks_[c - 1].step_end : 0, prev_face = c ? chunks_[c - 1].face_end : 0;
      if ((c > 0 && e.step_end <= prev_step) || e.step_end > I)
        return make_error(StatusCode::kMalformed, "section STRM: chunk %u ends at collapse %u, expected in (%u, %u]", c,
                          e.step_end, prev_step, I);
      if (e.face_end < prev_face || e.face_end > info_.face_count)
        return make_error(StatusCode::kMalformed, "section STRM: chunk %u ends at face %u, expected in [%u, %u]", c,
                          e.face_end, prev_face, info_.face_count);
      if (e.raw_size > o_.max_decoded_bytes || uint64_t(e.raw_size) > uint64_t(e.stored_size) * kMaxZstdRatio + 1024)
        return make_error(StatusCode::kMalformed, "section STRM: chunk %u claims %u bytes from a %u-byte frame", c,
                          e.raw_size, e.stored_size);
    }
    if (chunks_.back().step_end != I || chunks_.back().face_end != info_.face_count)
      return make_error(StatusCode::kMalformed, "section STRM: chunks end at collapse %u and face %u, expected %u and %u",
                        chunks_.back().step_end, chunks_.back().face_end, I, info_.face_count);
    if (at != stream_->size)
      return make_error(StatusCode::kMalformed, "section STRM: directory and frames take %llu bytes, the section has %llu",
                        (unsigned long long)at, (unsigned long long)stream_->size);
    return Status::Ok();
  }

  Status allocate() {
    const Info& i = info_;
    // Every node takes at least 12 bytes of stream (52 exact), every face at least 4.
    // Every interior node takes at least 3 bytes of SKEL (with streaming ids: its shape, and
    // the low byte and at least one more of its split) and every wedge 2.
    // Compact files range-code positions, error bounds and faces: a node still takes
    // 8 stream bytes (quadric error, sphere, cone), a face 1 (its material), and a split at
    // least two adaptive bits of SKEL (its shape), so at most max_adaptive_bits_per_byte / 2
    // splits per byte (184 in 3.0, 2940 with 3.1's finer probabilities).
    const uint64_t per_node = compact_ ? 8 : quantized_ ? 12 : 52, per_interior = 3, per_face = compact_ ? 1 : 4;
    if (uint64_t(i.node_count) * per_node > total_raw_ || uint64_t(i.face_count) * per_face > total_raw_)
      return make_error(StatusCode::kMalformed, "INFO declares %u nodes and %u faces, more than %llu stream bytes can hold",
                        i.node_count, i.face_count, (unsigned long long)total_raw_);
    const uint64_t interior = i.node_count - i.leaf_count;
    const bool skeleton_fits = compact_ ? interior <= (skeleton_.size() + 8) * (max_adaptive_bits_per_byte(prob_bits()) / 2) &&
                                              2 * uint64_t(i.wedge_count) <= skeleton_.size()
                                        : per_interior * interior + 2 * uint64_t(i.wedge_count) <= skeleton_.size();
    if (!skeleton_fits)
      return make_error(StatusCode::kMalformed, "section SKEL: %zu bytes cannot hold %u collapses and %u wedges",
                        skeleton_.size(), i.node_count - i.leaf_count, i.wedge_count);
    Mesh& m = a_->mesh;
    Hierarchy& h = a_->hierarchy;
    const size_t N = i.node_count, W = i.wedge_count, Wm = i.mesh_wedge_count, F = i.face_count;
    h.leaf_count = i.leaf_count;
    h.node_count = i.node_count;
    m.attributes = i.attributes;
    m.positions.assign(3 * size_t(i.leaf_count), 0);
    h.positions.assign(3 * N, 0);
    h.error_bound.assign(N, 0);
    h.qslim_error.assign(N, 0);
    h.spheres.assign(4 * N, 0);
    h.cones.assign(4 * N, 0);
    m.corners.assign(3 * F, kNone);
    m.face_material.assign(F, 0);
    h.face_death.assign(F, kNone);
    WedgeAttributes* parts[2] = {&m.wedges, &h.interior_wedges};
    const size_t counts[2] = {Wm, W - Wm};
    for (int p = 0; p < 2; ++p) {
      const uint32_t mask = i.attributes;
      if (mask & kAttrNormal) parts[p]->normals.assign(3 * counts[p], 0);
      if (mask & kAttrUV0) parts[p]->uv0.assign(2 * counts[p], 0);
      if (mask & kAttrUV1) parts[p]->uv1.assign(2 * counts[p], 0);
      if (mask & kAttrColor) parts[p]->colors.assign(4 * counts[p], 0);
      if (mask & kAttrJoints) parts[p]->joints.assign(4 * counts[p], 0);
      if (mask & kAttrWeights) parts[p]->weights.assign(4 * counts[p], 0);
    }
    if (quantized_) {
      codes_.assign(N, Codes());
      if (i.attributes & kAttrNormal) qnormal_.assign(2 * W, 0);
      if (i.attributes & kAttrUV0) quv_[0].assign(2 * W, 0);
      if (i.attributes & kAttrUV1) quv_[1].assign(2 * W, 0);
    }
    return Status::Ok();
  }

  /// 1.0 ids: the order list, then the children of every interior node.
  Status read_ids(ByteReader& r) {
    const uint32_t L = info_.leaf_count, N = info_.node_count, I = N - L;
    Hierarchy& h = a_->hierarchy;
    h.order.resize(I);
    int64_t prev = int64_t(L) - 1;
    for (uint32_t i = 0; i < I; ++i) {
      const int64_t n = prev + 1 + r.svarint();
      if (r.failed()) return make_error(StatusCode::kMalformed, "section SKEL: ends in order list entry %u", i);
      if (n < L || n >= N)
        return make_error(StatusCode::kInvalidData, "section SKEL: order list entry %u is %lld, not an interior node [%u, %u)", i,
                          (long long)n, L, N);
      h.order[i] = uint32_t(n);
      prev = n;
    }
    h.children.assign(2 * size_t(N), kNone);
    for (uint32_t n = L; n < N; ++n) {
      const int64_t c0 = int64_t(n) - r.svarint();
      const int64_t c1 = c0 + r.svarint();
      if (r.failed()) return make_error(StatusCode::kMalformed, "section SKEL: ends in the children of node %u", n);
      if (c0 < 0 || c0 >= N || c1 < 0 || c1 >= N)
        return make_error(StatusCode::kInvalidData, "section SKEL: children of node %u are %lld, %lld, expected ids < %u", n,
                          (long long)c0, (long long)c1, N);
      h.children[2 * size_t(n)] = uint32_t(c0);
      h.children[2 * size_t(n) + 1] = uint32_t(c1);
    }
    return Status::Ok();
  }

  /// 2.0 streaming ids: the roots are leaves [0, leaf roots) and interior nodes [L, L +
  /// interior roots); each split, in streaming order, names an introduced, unsplit interior
  /// node and gives its children the next free ids of their kinds. So every id is in range,
  /// every node gets exactly one parent and the order list is a permutation with children
  /// first by construction; validate_structure checks it all again.
  Status read_tree_shape(ByteReader& r) {
    const uint32_t L = info_.leaf_count, N = info_.node_count, I = N - L;
    Hierarchy& h = a_->hierarchy;
    const uint64_t leaf_roots = r.varint(), interior_roots = r.varint();
    if (r.failed()) return make_error(StatusCode::kMalformed, "section SKEL: ends in the root counts");
    if (leaf_roots > L || interior_roots > I)
      return make_error(StatusCode::kInvalidData, "section SKEL: %llu leaf and %llu interior roots, the hierarchy has %u leaves and %u interior nodes",
                        (unsigned long long)leaf_roots, (unsigned long long)interior_roots, L, I);
    if (compact_) return read_compact_shape(r, uint32_t(leaf_roots), uint32_t(interior_roots));
    const uint8_t* shapes = r.take(I);
    if (!shapes) return make_error(StatusCode::kMalformed, "section SKEL: ends in the shapes of the %u splits", I);
    const uint8_t* lows = r.take(I);  // low bytes of the zigzag split deltas; the rest follow
    if (!lows) return make_error(StatusCode::kMalformed, "section SKEL: ends in the split nodes");
    h.children.assign(2 * size_t(N), kNone);
    h.order.assign(I, 0);
    std::vector<uint8_t> done(I, 0);
    uint32_t next_leaf = uint32_t(leaf_roots), next_interior = L + uint32_t(interior_roots);
    int64_t prev = int64_t(L) - 1;
    for (uint32_t s = 0; s < I; ++s) {
      const uint64_t z = lows[s] | std::min<uint64_t>(r.varint(), uint64_t(1) << 40) << 8;
      const int64_t x = prev + 1 + (int64_t(z >> 1) ^ -int64_t(z & 1));
      if (r.failed()) return make_error(StatusCode::kMalformed, "section SKEL: ends in split %u", s);
      if (x < L || x >= next_interior)
        return make_error(StatusCode::kInvalidData,
                          "section SKEL: split %u is of node %lld, expected an interior node introduced so far [%u, %u)", s,
                          (long long)x, L, next_interior);
      if (done[size_t(x - L)])
        return make_error(StatusCode::kInvalidData, "section SKEL: split %u splits node %lld a second time", s, (long long)x);
      done[size_t(x - L)] = 1;
      const uint8_t shape = shapes[s];
      if (shape > 3)
        return make_error(StatusCode::kMalformed, "section SKEL: split %u has shape %u, expected 0-3", s, shape);
      for (int k = 0; k < 2; ++k) {
        uint32_t child;
        if (shape >> k & 1) {
          if (next_interior >= N)
            return make_error(StatusCode::kInvalidData, "section SKEL: split %u introduces more than the %u interior nodes", s, I);
          child = next_interior++;
        } else {
          if (next_leaf >= L)
            return make_error(StatusCode::kInvalidData, "section SKEL: split %u introduces more than the %u leaves", s, L);
          child = next_leaf++;
        }
        h.children[2 * size_t(x) + size_t(k)] = child;
      }
      h.order[I - 1 - s] = uint32_t(x);
      prev = x;
    }
    if (next_leaf != L || next_interior != N)
      return make_error(StatusCode::kInvalidData, "section SKEL: roots and splits introduce %u of %u leaves and %u of %u interior nodes",
                        next_leaf, L, next_interior - L, I);
    return Status::Ok();
  }

  /// 3.0 compact: each split as a rank among the splittable nodes, then its shape
  /// (range-coded; the encoder's write_compact_shape). Checked as read_tree_shape checks.
  Status read_compact_shape(ByteReader& r, uint32_t leaf_roots, uint32_t interior_roots) {
    const uint32_t L = info_.leaf_count, N = info_.node_count, I = N - L;
    Hierarchy& h = a_->hierarchy;
    const uint64_t size = r.varint();
    if (r.failed() || size > r.remaining())
      return make_error(StatusCode::kMalformed, "section SKEL: the coded tree shape (%llu bytes) does not fit in the %zu bytes left",
                        (unsigned long long)size, r.remaining());
    RangeDecoder ac(r.take(size_t(size)), size_t(size), prob_bits());
    h.children.assign(2 * size_t(N), kNone);
    h.order.assign(I, 0);
    Fenwick front(I);
    std::vector<uint32_t> depth(I, 0);
    for (uint32_t k = 0; k < interior_roots; ++k) front.add(k, 1);
    uint32_t splittable = interior_roots, next_leaf = leaf_roots, next_interior = L + interior_roots;
    CompactModels& m = *m_;
    for (uint32_t s = 0; s < I; ++s) {
      if (splittable == 0)
        return make_error(StatusCode::kInvalidData, "section SKEL: split %u has no node left to split (%u of %u interior nodes introduced)",
                          s, next_interior - L, I);
      const uint32_t xi = front.find(ac.uniform(splittable)), x = L + xi;
      front.add(xi, -1);
      --splittable;
      const uint32_t d = std::min(depth[xi], kSizeBuckets - 1);
      const uint32_t b0 = ac.bit(m.shape[0][d]);
      const uint32_t b1 = ac.bit(m.shape[1 + b0][d]);
      if (ac.overrun()) return make_error(StatusCode::kMalformed, "section SKEL: the coded tree shape ends in split %u", s);
      for (uint32_t k = 0; k < 2; ++k) {
        uint32_t child;
        if ((k ? b1 : b0) != 0) {
          if (next_interior >= N)
            return make_error(StatusCode::kInvalidData, "section SKEL: split %u introduces more than the %u interior nodes", s, I);
          child = next_interior++;
          front.add(child - L, 1);
          ++splittable;
          depth[child - L] = depth[xi] + 1;
        } else {
          if (next_leaf >= L)
            return make_error(StatusCode::kInvalidData, "section SKEL: split %u introduces more than the %u leaves", s, L);
          child = next_leaf++;
        }
        h.children[2 * size_t(x) + k] = child;
      }
      h.order[I - 1 - s] = x;
    }
    if (!ac.finish())
      return make_error(StatusCode::kMalformed, "section SKEL: the coded tree shape is corrupt or has bytes left over");
    if (next_leaf != L || next_interior != N)
      return make_error(StatusCode::kInvalidData, "section SKEL: roots and splits introduce %u of %u leaves and %u of %u interior nodes",
                        next_leaf, L, next_interior - L, I);
    return Status::Ok();
  }

  Status read_skeleton() {
    const std::span<const uint8_t> p = skeleton_;
    ByteReader r(p.data(), p.size());
    const uint32_t L = info_.leaf_count, N = info_.node_count, W = info_.wedge_count, Wm = info_.mesh_wedge_count;
    Hierarchy& h = a_->hierarchy;
    if (stream_ids_) {
      SEMISIMP_RETURN_IF_ERROR(read_tree_shape(r));
    } else {
      SEMISIMP_RETURN_IF_ERROR(read_ids(r));
    }
    h.wedge_node.resize(W);
    int64_t prev_node = 0;
    for (uint32_t w = 0; w < W; ++w) {
      const int64_t n = prev_node + r.svarint();
      if (r.failed()) return make_error(StatusCode::kMalformed, "section SKEL: ends in the node of wedge %u", w);
      if (n < 0 || n >= N)
        return make_error(StatusCode::kInvalidData, "section SKEL: wedge %u belongs to node %lld, expected < %u", w,
                          (long long)n, N);
      h.wedge_node[w] = uint32_t(n);
      prev_node = n;
    }
    // Ids first, then what is derived from them: the wedge parents are coded relative to
    // the wedge groups, which only exist once the node hierarchy is known to be a forest.
    h.wedge_parent.assign(W, kNone);
    Core core;
    core.leaf_count = L;
    core.node_count = N;
    core.mesh_wedge_count = Wm;
    core.wedge_count = W;
    core.material_count = info_.material_count;
    core.children = h.children;
    core.order = h.order;
    core.wedge_node = h.wedge_node;
    core.wedge_parent = h.wedge_parent;
    Status st = validate_structure(core);
    if (!st.ok()) return with_context(st, "section SKEL");
    build_skeleton(L, N, Wm, h.children, h.order, h.wedge_node, &sk_);
    for (uint32_t w = 0; w < W; ++w) {
      const uint64_t code = r.varint();
      if (r.failed()) return make_error(StatusCode::kMalformed, "section SKEL: ends in the parent of wedge %u", w);
      if (code == 0) continue;
      const uint32_t pn = sk_.parent[h.wedge_node[w]];
      const uint64_t available = pn == kNone ? 0 : sk_.wedge_first[pn + 1] - sk_.wedge_first[pn];
      if (code - 1 >= available)
        return make_error(StatusCode::kInvalidData,
                          "section SKEL: wedge %u has parent code %llu, its node's parent has %llu wedges", w,
                          (unsigned long long)code, (unsigned long long)available);
      h.wedge_parent[w] = sk_.wedge_list[sk_.wedge_first[pn] + uint32_t(code - 1)];
    }
    if (!r.at_end())
      return make_error(StatusCode::kMalformed, "section SKEL: %zu unexpected bytes after the wedge parents", r.remaining());
    h.parent = sk_.parent;
    a_->mesh.wedge_vertex.assign(h.wedge_node.begin(), h.wedge_node.begin() + Wm);
    return Status::Ok();
  }

  /// Bytes a fixed-width stream must hold for `nodes` nodes and `wedges` wedges.
  uint64_t fixed_size(uint32_t stream, uint64_t nodes, uint64_t wedges) const {
    const uint32_t m = info_.attributes;
    switch (stream) {
      case kStreamPosition: return 12 * nodes;
      case kStreamError: case kStreamQslim: return 4 * nodes;
      case kStreamSphere: case kStreamCone: return 16 * nodes;
      case kStreamNormal: return (m & kAttrNormal) ? 12 * wedges : 0;
      case kStreamUV0: return (m & kAttrUV0) ? 8 * wedges : 0;
      case kStreamUV1: return (m & kAttrUV1) ? 8 * wedges : 0;
      case kStreamColor: return (m & kAttrColor) ? 16 * wedges : 0;
      case kStreamJoints: return (m & kAttrJoints) ? 8 * wedges : 0;
      case kStreamWeights: return (m & kAttrWeights) ? 16 * wedges : 0;
      default: return 0;
    }
  }

  Status read_chunk(uint32_t c) {
    const ChunkEntry& e = chunks_[c];
    const uint8_t* frame = stream_->data + e.offset;
    if (o_.verify_checksums) {
      const uint32_t crc = crc32c(frame, e.stored_size);
      if (crc != e.crc)
        return make_error(StatusCode::kChecksumMismatch, "section STRM: chunk %u (byte %llu) checksum is %08X, its bytes give %08X",
                          c, (unsigned long long)(stream_->offset + e.offset), e.crc, crc);
    }
    Status st = zstd_decompress(std::span<const uint8_t>(frame, e.stored_size), e.raw_size, &raw_);
    if (!st.ok()) return with_context(st, "section STRM: chunk " + std::to_string(c));
    const uint32_t s0 = c ? chunks_[c - 1].step_end : 0, s1 = e.step_end;
    const uint32_t t0 = c ? sk_.intro_end(s0) : 0, t1 = sk_.intro_end(s1);
    uint64_t wedges = 0;
    for (uint32_t t = t0; t < t1; ++t) wedges += sk_.wedge_first[sk_.intro[t] + 1] - sk_.wedge_first[sk_.intro[t]];

    ByteReader table(raw_.data(), raw_.size());
    const uint32_t streams = stream_count(stream_ids_, compact_);
    uint32_t sizes[kStreamCount3] = {};
    uint64_t total = 0;
    for (uint32_t k = 0; k < streams; ++k) {
      sizes[k] = table.u32();
      total += sizes[k];
    }
    if (table.failed() || total != table.remaining())
      return make_error(StatusCode::kMalformed, "section STRM: chunk %u: stream sizes total %llu, the chunk holds %zu", c,
                        (unsigned long long)total, table.remaining());
    const uint8_t* at = raw_.data() + 4 * streams;
    for (uint32_t k = 0; k < kStreamCount3; ++k) {
      size_t width = 0;
      if (fixed_width(k, quantized_, &width)) {
        const uint64_t expected = fixed_size(k, t1 - t0, wedges);
        if (sizes[k] != expected)
          return make_error(StatusCode::kMalformed, "section STRM: chunk %u: %s stream has %u bytes, expected %llu", c,
                            kStreamNames[k], sizes[k], (unsigned long long)expected);
        unshuffled_[k].resize(sizes[k]);
        if (sizes[k]) unshuffle_bytes(at, sizes[k] / width, width, unshuffled_[k].data());
        s_[k] = ByteReader(unshuffled_[k].data(), sizes[k]);
      } else {
        s_[k] = ByteReader(at, sizes[k]);
      }
      at += sizes[k];
    }
    if (compact_) {
      const size_t n = s_[kStreamCompact].remaining();
      ac_ = RangeDecoder(s_[kStreamCompact].take(n), n, prob_bits());
    }
    faces_in_chunk_ = 0;
    face_base_ = c ? chunks_[c - 1].face_end : 0;
    face_budget_ = e.face_end - face_base_;
    int64_t prev_id = -1;
    if (compact_) {
      SEMISIMP_RETURN_IF_ERROR(read_compact_steps(c, s0, s1, &prev_id));
    }
    // A stream that ends early reads as zeros: decoding goes on safely (every code is
    // range-checked) and the failure is reported once, here, rather than tested per value.
    for (uint32_t t = t0; t < t1 && !compact_; ++t) {
      const uint32_t x = sk_.intro[t];
      // The first child of x's parent, from the streaming order itself (children come in
      // pairs after the roots): no load from the parent's row of `children`, which is a
      // cache miss per node when ids are scattered.
      const uint32_t R = sk_.root_count;
      const uint32_t first = t < R ? kNone : sk_.intro[t - ((t - R) & 1)];
      Status st = read_node(c, x, first);
      for (uint32_t i = sk_.wedge_first[x]; st.ok() && i < sk_.wedge_first[x + 1]; ++i) st = read_wedge(c, sk_.wedge_list[i]);
      if (!st.ok()) return any_failed() ? stream_error(c, "node", x) : st;
    }
    if (any_failed()) return stream_error(c, "node", sk_.intro[t1 - 1]);
    if (c == 0 && !compact_) SEMISIMP_RETURN_IF_ERROR(read_group(c, kNone, &prev_id));
    const auto& order = a_->hierarchy.order;
    for (uint32_t s = s0; s < s1 && !compact_; ++s) SEMISIMP_RETURN_IF_ERROR(read_group(c, sk_.step_node(order, s), &prev_id));
    if (faces_in_chunk_ != face_budget_)
      return make_error(StatusCode::kMalformed, "section STRM: chunk %u holds %u faces, its directory entry says %u", c,
                        faces_in_chunk_, face_budget_);
    if (compact_ && !ac_.finish())
      return make_error(StatusCode::kMalformed, "section STRM: chunk %u: the compact stream is corrupt, %s", c,
                        ac_.overrun() ? "ends early" : "or has bytes left over");
    for (uint32_t k = 0; k < kStreamCount3; ++k)
      if (!s_[k].at_end())
        return make_error(StatusCode::kMalformed, "section STRM: chunk %u: %zu unread bytes in the %s stream", c,
                          s_[k].remaining(), kStreamNames[k]);
    return Status::Ok();
  }

  /// 3.0 compact: the roots and faces no collapse removes (chunk 0), then split by split
  /// the split's faces and its children's data (the encoder's order, write_chunk).
  Status read_compact_steps(uint32_t c, uint32_t s0, uint32_t s1, int64_t* prev_id) {
    auto node = [&](uint32_t x, uint32_t first) -> Status {
      Status st = read_node(c, x, first);
      for (uint32_t i = sk_.wedge_first[x]; st.ok() && i < sk_.wedge_first[x + 1]; ++i) st = read_wedge(c, sk_.wedge_list[i]);
      if (st.ok() && any_failed()) return stream_error(c, "node", x);
      return st.ok() ? st : any_failed() ? stream_error(c, "node", x) : st;
    };
    const Hierarchy& h = a_->hierarchy;
    if (s0 == 0) {
      if (c == 0) cut_.init(info_.node_count, info_.face_count);
      for (uint32_t t = 0; t < sk_.root_count; ++t) {
        SEMISIMP_RETURN_IF_ERROR(node(sk_.intro[t], kNone));
        cut_.add_root(sk_.intro[t]);
      }
      SEMISIMP_RETURN_IF_ERROR(read_group(c, kNone, prev_id));
    }
    for (uint32_t s = s0; s < s1; ++s) {
      const uint32_t x = sk_.step_node(h.order, s), a = h.children[2 * size_t(x)], b = h.children[2 * size_t(x) + 1];
      cut_.split(x, a, b, sk_.hi[a]);
      cut_.common_neighbours(a, b, &wings_);
      SEMISIMP_RETURN_IF_ERROR(read_group(c, x, prev_id));
      SEMISIMP_RETURN_IF_ERROR(node(a, a));
      SEMISIMP_RETURN_IF_ERROR(node(b, a));
    }
    return Status::Ok();
  }

  Status stream_error(uint32_t c, const char* what, uint32_t id) const {
    if (compact_ && ac_.overrun())
      return make_error(StatusCode::kMalformed, "section STRM: chunk %u: the compact stream ends early (at %s %u)", c, what, id);
    for (uint32_t k = 0; k < kStreamCount3; ++k)
      if (s_[k].failed())
        return make_error(StatusCode::kMalformed, "section STRM: chunk %u: the %s stream ends early (at %s %u)", c,
                          kStreamNames[k], what, id);
    return make_error(StatusCode::kMalformed, "section STRM: chunk %u: bad data at %s %u", c, what, id);
  }

  bool any_failed() const {
    bool f = false;
    for (const ByteReader& r : s_) f |= r.failed();
    return f || (compact_ && ac_.overrun());
  }

  Status code_error(uint32_t c, const char* what, uint32_t id, int64_t value, uint64_t max) const {
    return make_error(StatusCode::kInvalidData, "section STRM: chunk %u: %s of %u decodes to code %lld, expected [0, %llu]", c,
                      what, id, (long long)value, (unsigned long long)max);
  }

  /// `first`: the first child of x's parent (kNone for a root).
  Status read_node(uint32_t c, uint32_t x, uint32_t first) {
    Hierarchy& h = a_->hierarchy;
    const size_t xi = x;
    if (!quantized_) {
      for (int k = 0; k < 3; ++k) h.positions[3 * xi + size_t(k)] = s_[kStreamPosition].f32();
      h.error_bound[xi] = s_[kStreamError].f32();
      h.qslim_error[xi] = s_[kStreamQslim].f32();
      for (int k = 0; k < 4; ++k) h.spheres[4 * xi + size_t(k)] = s_[kStreamSphere].f32();
      for (int k = 0; k < 4; ++k) h.cones[4 * xi + size_t(k)] = s_[kStreamCone].f32();
    } else {
      const uint32_t p = sk_.parent[x];
      Codes& cx = codes_[xi];
      int64_t compact_q[3];
      if (compact_) read_compact_position(x, p, first, compact_q);
      for (int k = 0; k < 3; ++k) {
        int64_t q;
        if (compact_) {
          q = compact_q[k];
        } else if (stream_ids_) {
          // 2.0: low byte, then the rest; a root's code or a child's zigzag residual.
          const uint64_t v = s_[kStreamPosition].u8() | std::min<uint64_t>(s_[kStreamPositionHigh].varint(), uint64_t(1) << 40) << 8;
          if (p == kNone) {
            q = int64_t(v);
          } else {
            const int64_t qp = codes_[p].pos[k];
            const int64_t pred = first == x ? qp : 2 * qp - int64_t(codes_[first].pos[k]);
            q = pred + (int64_t(v >> 1) ^ -int64_t(v & 1));
          }
        } else if (p == kNone) {
          q = int64_t(std::min<uint64_t>(s_[kStreamPosition].varint(), uint64_t(1) << 40));
        } else {
          const int64_t qp = codes_[p].pos[k];
          const int64_t pred = first == x ? qp : 2 * qp - int64_t(codes_[first].pos[k]);
          q = pred + s_[kStreamPosition].svarint();
        }
        if (q < 0 || q > q_.pos[k].max_q) return code_error(c, "position of node", x, q, q_.pos[k].max_q);
        codes_[xi].pos[k] = uint32_t(q);
        h.positions[3 * xi + size_t(k)] = q_.pos[k].dequantize(uint32_t(q));
      }
      const uint32_t mb = q_.mantissa_bits;
      const bool predict = p != kNone && x >= h.leaf_count;
      const Codes* cp = p != kNone ? &codes_[p] : nullptr;
      SEMISIMP_RETURN_IF_ERROR(scalar(c, kStreamError, "error bound of node", x, mb, predict, cp ? cp->error : 0, &cx.error,
                                      &h.error_bound[xi]));
      SEMISIMP_RETURN_IF_ERROR(scalar(c, kStreamQslim, "quadric error of node", x, mb, false, 0, &cx.qslim,
                                      &h.qslim_error[xi]));
      for (int k = 0; k < 3; ++k) {
        const int64_t q = int64_t(cx.pos[k]) + s_[kStreamSphere].svarint();
        if (q < 0 || q > q_.pos[k].max_q) return code_error(c, "sphere centre of node", x, q, q_.pos[k].max_q);
        h.spheres[4 * xi + size_t(k)] = q_.pos[k].dequantize(uint32_t(q));
      }
      SEMISIMP_RETURN_IF_ERROR(scalar(c, kStreamSphere, "sphere radius of node", x, mb, predict, cp ? cp->radius : 0,
                                      &cx.radius, &h.spheres[4 * xi + 3]));
      const uint64_t max = (uint64_t(1) << q_.cone_bits) - 1;
      uint32_t* cone_codes[3] = {&cx.cone_u, &cx.cone_v, &cx.cone_cos};
      for (int k = 0; k < 3; ++k) {
        const uint64_t limit = k < 2 ? max : kConeCodeMax;
        const int64_t pc = !cp ? 0 : k == 0 ? cp->cone_u : k == 1 ? cp->cone_v : cp->cone_cos;
        const int64_t q = cp ? pc + s_[kStreamCone].svarint() : int64_t(std::min<uint64_t>(s_[kStreamCone].varint(), uint64_t(1) << 40));
        if (q < 0 || uint64_t(q) > limit) return code_error(c, k < 2 ? "cone axis of node" : "cone cosine of node", x, q, limit);
        *cone_codes[k] = uint32_t(q);
      }
      oct_decode(cx.cone_u, cx.cone_v, q_.cone_bits, &h.cones[4 * xi]);
      h.cones[4 * xi + 3] = decode_cone_cos(cx.cone_cos);
    }
    if (x < h.leaf_count)
      for (int k = 0; k < 3; ++k) a_->mesh.positions[3 * xi + size_t(k)] = h.positions[3 * xi + size_t(k)];
    return Status::Ok();
  }

  /// 3.0 compact: a node's three position codes (unchecked; the caller range-checks).
  void read_compact_position(uint32_t x, uint32_t p, uint32_t first, int64_t* q) {
    CompactModels& m = *m_;
    if (p == kNone) {
      for (int k = 0; k < 3; ++k) q[k] = ac_.uint(m.root_position);
      return;
    }
    const uint32_t* qp = codes_[p].pos;
    const uint32_t sibling = a_->hierarchy.children[2 * size_t(p) + 1];
    const bool second = x != first, leaf = x < info_.leaf_count;
    // A first child's kept sibling is at the parent's position (its codes are not set yet).
    auto codes = [&](uint32_t n) { return n == sibling && !second ? qp : codes_[n].pos; };
    int64_t pred[3] = {qp[0], qp[1], qp[2]};
    if (!second) {
      BitModel& flag =
          v32_ ? m.same_as_parent32[leaf][cut_.kept_end_context(x, sibling, codes, qp, &first_sums_)] : m.same_as_parent[0][leaf];
      first_kept_parent_ = ac_.bit(flag) != 0;
      second_kept_parent_ = false;
      if (!first_kept_parent_) second_kept_parent_ = ac_.bit(m.same_as_parent[1][sibling < info_.leaf_count]) != 0;
    }
    if ((!second && first_kept_parent_) || (second && second_kept_parent_)) {
      for (int k = 0; k < 3; ++k) q[k] = qp[k];
      return;
    }
    if (second && !first_kept_parent_)
      for (int k = 0; k < 3; ++k) pred[k] = 2 * int64_t(qp[k]) - int64_t(codes_[first].pos[k]);
    const bool other_end = second ? first_kept_parent_ : second_kept_parent_;
    const uint32_t skip = second || second_kept_parent_ ? kNone : sibling;
    int64_t sum_31[3];
    uint64_t spread_31[3];
    RingSums fresh;
    // 3.2: a first child's ring without its sibling was summed for the flag's context.
    if (v32_ && skip == kNone) cut_.ring_sums(x, skip, codes, qp, &fresh);
    const RingSums& rs = skip == kNone ? fresh : first_sums_;
    const uint32_t count = v32_ ? rs.count : cut_.ring_sum(x, skip, codes, sum_31, qp, v31_ ? spread_31 : nullptr);
    const int64_t* sum = v32_ ? rs.sum : sum_31;
    const uint64_t* spread = v32_ ? rs.spread : spread_31;
    const bool ring = count >= kMinRing;
    if (ring) blend_ring_prediction(pred, sum, count, other_end);
    const uint32_t kind = position_kind(second, leaf, other_end, ring);
    RingFrame f;
    if (v32_ && ring && make_frame(rs.normal, &f)) {
      // 3.2: the minor axes, then the major one against the plane through the parent.
      int64_t t[3];
      frame_tangent_prediction(t, pred, sum, count, qp, second, leaf, other_end);
      q[f.t1] = t[f.t1] + ac_.sint(m.position_frame[kind - 6][0][spread_bucket(spread[f.t1], count)]);
      q[f.t2] = t[f.t2] + ac_.sint(m.position_frame[kind - 6][1][spread_bucket(spread[f.t2], count)]);
      const int64_t r = ac_.sint(m.position_frame[kind - 6][2][cut_.height_bucket(x, skip, codes, qp, f)]);
      q[f.d] = frame_major_prediction(f, qp, q) + (f.normal[f.d] < 0 ? -r : r);
      return;
    }
    if (v31_ && ring) {
      for (int k = 0; k < 3; ++k) q[k] = pred[k] + ac_.sint(m.position_ring[kind - 6][k][spread_bucket(spread[k], count)]);
      return;
    }
    uint32_t b[3];
    b[0] = bucket(sk_.hi[p] - sk_.lo[p], kSizeBuckets - 1);
    for (int k = 0; k < 3; ++k) {
      const int64_t r = ac_.sint(m.position[kind][k][b[k]]);
      q[k] = pred[k] + r;
      const uint32_t n = bucket(uint64_t(r < 0 ? -r : r), kSizeBuckets - 1);
      if (k == 0) b[1] = n;
      else if (k == 1) b[2] = (b[1] + n + 1) / 2;
    }
  }

  /// A scalar code: raw, or (predict) a delta from the parent's code.
  Status scalar(uint32_t c, uint32_t stream, const char* what, uint32_t x, uint32_t mb, bool predict, uint32_t parent_code,
                uint32_t* code, float* out) {
    if (predict && stream_ids_ && stream == kStreamError) stream = kStreamErrorDelta;
    int64_t v;
    if (compact_ && stream != kStreamSphere && stream != kStreamQslim) {
      CompactModels& m = *m_;
      const uint32_t p = sk_.parent[x];
      if (predict)
        v = int64_t(parent_code) -
            ac_.sint(m.error_child[x == a_->hierarchy.children[2 * size_t(p)] ? 0 : 1][bucket(sk_.hi[x] - sk_.lo[x], kSizeBuckets - 1)]);
      else
        v = ac_.uint(p == kNone ? m.error_root : m.error_leaf);
    } else {
      v = predict ? int64_t(parent_code) + s_[stream].svarint()
                  : int64_t(std::min<uint64_t>(s_[stream].varint(), uint64_t(1) << 40));
    }
    if (v < 0 || v > int64_t(UINT32_MAX) || !decode_scalar(uint32_t(v), mb, out))
      return make_error(StatusCode::kInvalidData, "section STRM: chunk %u: %s %u has code %lld, not a finite value", c, what,
                        x, (long long)v);
    *code = uint32_t(v);
    return Status::Ok();
  }

  float* wedge_row(std::vector<float>& mesh, std::vector<float>& interior, uint32_t w, uint32_t comps) {
    const uint32_t Wm = info_.mesh_wedge_count;
    return w < Wm ? &mesh[size_t(w) * comps] : &interior[size_t(w - Wm) * comps];
  }

  Status read_wedge(uint32_t c, uint32_t w) {
    WedgeAttributes &mw = a_->mesh.wedges, &iw = a_->hierarchy.interior_wedges;
    const uint32_t mask = info_.attributes, p = a_->hierarchy.wedge_parent[w];
    auto code = [&](uint32_t stream, const std::vector<uint32_t>& codes, int k, uint64_t max, const char* what,
                    uint32_t* out) -> Status {
      const int64_t q = p == kNone ? int64_t(std::min<uint64_t>(s_[stream].varint(), uint64_t(1) << 40))
                                   : int64_t(codes[2 * size_t(p) + size_t(k)]) + s_[stream].svarint();
      if (q < 0 || uint64_t(q) > max) return code_error(c, what, w, q, max);
      *out = uint32_t(q);
      return Status::Ok();
    };
    if (mask & kAttrNormal) {
      float* n = wedge_row(mw.normals, iw.normals, w, 3);
      if (!quantized_) {
        for (int k = 0; k < 3; ++k) n[k] = s_[kStreamNormal].f32();
      } else {
        const uint64_t max = (uint64_t(1) << q_.normal_bits) - 1;
        for (int k = 0; k < 2; ++k)
          SEMISIMP_RETURN_IF_ERROR(code(kStreamNormal, qnormal_, k, max, "normal of wedge", &qnormal_[2 * size_t(w) + size_t(k)]));
        oct_decode(qnormal_[2 * size_t(w)], qnormal_[2 * size_t(w) + 1], q_.normal_bits, n);
      }
    }
    for (int set = 0; set < 2; ++set) {
      if (!(mask & (set ? kAttrUV1 : kAttrUV0))) continue;
      const uint32_t stream = set ? kStreamUV1 : kStreamUV0;
      float* uv = wedge_row(set ? mw.uv1 : mw.uv0, set ? iw.uv1 : iw.uv0, w, 2);
      if (!quantized_) {
        for (int k = 0; k < 2; ++k) uv[k] = s_[stream].f32();
        continue;
      }
      const Grid* grids = set ? q_.uv1 : q_.uv0;
      for (int k = 0; k < 2; ++k) {
        uint32_t* q = &quv_[set][2 * size_t(w) + size_t(k)];
        SEMISIMP_RETURN_IF_ERROR(code(stream, quv_[set], k, grids[k].max_q, set ? "uv1 of wedge" : "uv0 of wedge", q));
        uv[k] = grids[k].dequantize(*q);
      }
    }
    if (mask & kAttrColor) {
      float* v = wedge_row(mw.colors, iw.colors, w, 4);
      for (int k = 0; k < 4; ++k) v[k] = s_[kStreamColor].f32();
    }
    if (mask & kAttrJoints) {
      const uint32_t Wm = info_.mesh_wedge_count;
      uint16_t* j = w < Wm ? &mw.joints[4 * size_t(w)] : &iw.joints[4 * size_t(w - Wm)];
      for (int k = 0; k < 4; ++k) j[k] = s_[kStreamJoints].u16();
    }
    if (mask & kAttrWeights) {
      float* v = wedge_row(mw.weights, iw.weights, w, 4);
      for (int k = 0; k < 4; ++k) v[k] = s_[kStreamWeights].f32();
    }
    return Status::Ok();
  }

  /// A corner given by a depth-first leaf index and a rank among that leaf's wedges.
  Status corner(uint32_t c, uint32_t split, int64_t dfs, uint64_t rank, uint32_t* out) const {
    if (dfs < 0 || dfs >= int64_t(sk_.leaf_count))
      return make_error(StatusCode::kInvalidData,
                        "section STRM: chunk %u: a face of node %u's group has a corner at leaf index %lld, expected < %u", c,
                        split, (long long)dfs, sk_.leaf_count);
    const uint32_t first = sk_.dfs_wedge_first[size_t(dfs)], count = sk_.dfs_wedge_first[size_t(dfs) + 1] - first;
    if (rank >= count)
      return make_error(StatusCode::kInvalidData,
                        "section STRM: chunk %u: a face of node %u's group has corner wedge rank %llu, vertex %u has %u wedges",
                        c, split, (unsigned long long)rank, sk_.dfs_leaf[size_t(dfs)], count);
    *out = sk_.dfs_wedge_list[first + uint32_t(rank)];
    return Status::Ok();
  }

  /// A face's corners: its symbol, then the fields it implies (docs/format.md, "Faces"),
  /// from their streams or, in compact files, from the range coder in the same order.
  Status read_corners(uint32_t c, uint32_t split, uint32_t* w) {
    CompactModels* m = m_.get();
    uint32_t symbol;
    if (compact_) {
      BitModel* t = v31_ ? m->symbol31[split != kNone][prev_symbol_] : m->symbol[split != kNone];
      uint32_t node = 1;
      for (int i = 0; i < 3; ++i) node = 2 * node + ac_.bit(t[node]);
      symbol = node - 8;
      prev_symbol_ = symbol;
    } else {
      symbol = s_[kStreamFaceSymbol].u8();
    }
    if (s_[kStreamFaceSymbol].failed() || (compact_ && ac_.overrun())) return stream_error(c, "face group of node", split);
    ByteReader& in = s_[kStreamFaceCorner];
    ByteReader& ranks = s_[stream_ids_ ? kStreamCornerRank : kStreamFaceCorner];
    ByteReader& deltas = s_[stream_ids_ ? kStreamCornerDelta : kStreamFaceCorner];
    auto failed = [&] { return in.failed() || ranks.failed() || deltas.failed() || (compact_ && ac_.overrun()); };
    const uint32_t where = split;  // for messages: faces are named by their group until their id is known
    if (symbol < kSymbolRaw && split != kNone) {
      const int ia = int(symbol) / 2, ib = symbol % 2 == 0 ? (ia + 1) % 3 : (ia + 2) % 3, io = 3 - ia - ib;
      const uint32_t a = a_->hierarchy.children[2 * size_t(split)], b = a_->hierarchy.children[2 * size_t(split) + 1];
      uint64_t oa, ra, ob, rb, ro;
      int64_t delta;
      uint32_t wing = kNone;
      if (compact_ && v31_) {
        // 3.1: the wing first, then the corners as leaves of their nodes (read_compact_leaf).
        const bool in_wing = ac_.bit(m->wing_found[wings_.empty() ? 0 : wings_.size() == 1 ? 1 : 2]) != 0;
        if (in_wing) {
          if (wings_.empty())
            return make_error(StatusCode::kInvalidData, "section STRM: chunk %u: a face removed by node %u names a wing, there is none",
                              c, split);
          // The first candidate on the face's side of the split's edge, predicted (the
          // encoder's write_wing_index).
          const uint32_t n = uint32_t(wings_.size());
          uint32_t pred = kNone;
          for (uint32_t k = 0; n >= 2 && k < n && pred == kNone; ++k)
            if (cut_.follows(a, wings_[k]) == (ib == (ia + 1) % 3)) pred = k;
          uint32_t i;
          if (pred == kNone) {
            i = ac_.uniform(n);
          } else if (ac_.bit(m->wing_side)) {
            i = pred;
          } else {
            i = ac_.uniform(n - 1);
            i += i >= pred ? 1 : 0;
          }
          wing = wings_[i];
          wings_.erase(wings_.begin() + i);
        }
        oa = read_compact_leaf(0, a, wing, b);
        ra = ac_.uint(m->rank[0]);
        ob = read_compact_leaf(1, b, wing, a);
        rb = ac_.uint(m->rank[1]);
        if (in_wing) {
          const uint64_t offset = read_compact_leaf(2, wing, a, b);
          if (offset >= sk_.hi[wing] - sk_.lo[wing])
            return make_error(StatusCode::kInvalidData,
                              "section STRM: chunk %u: a face removed by node %u has a corner outside its wing's subtree", c, split);
          delta = int64_t(sk_.lo[wing] + offset) - int64_t(sk_.lo[a] + oa);
        } else {
          delta = ac_.sint(m->third[bucket(sk_.hi[split] - sk_.lo[split], kSizeBuckets - 1)]);
        }
        ro = ac_.uint(m->rank[2]);
      } else if (compact_) {
        oa = ac_.uint(m->offset[0][bucket(sk_.hi[a] - sk_.lo[a], kSizeBuckets - 1)]);
        ra = ac_.uint(m->rank[0]);
        ob = ac_.uint(m->offset[1][bucket(sk_.hi[b] - sk_.lo[b], kSizeBuckets - 1)]);
        rb = ac_.uint(m->rank[1]);
        const bool in_wing = ac_.bit(m->wing_found[wings_.empty() ? 0 : wings_.size() == 1 ? 1 : 2]) != 0;
        if (in_wing) {
          if (wings_.empty())
            return make_error(StatusCode::kInvalidData, "section STRM: chunk %u: a face removed by node %u names a wing, there is none",
                              c, split);
          const uint32_t i = ac_.uniform(uint32_t(wings_.size())), wn = wings_[i];
          const uint64_t offset = ac_.uint(m->offset[2][bucket(sk_.hi[wn] - sk_.lo[wn], kSizeBuckets - 1)]);
          wings_.erase(wings_.begin() + i);
          if (offset >= sk_.hi[wn] - sk_.lo[wn])
            return make_error(StatusCode::kInvalidData,
                              "section STRM: chunk %u: a face removed by node %u has a corner outside its wing's subtree", c, split);
          wing = wn;
          delta = int64_t(sk_.lo[wn] + offset) - int64_t(sk_.lo[a] + oa);
        } else {
          delta = ac_.sint(m->third[bucket(sk_.hi[split] - sk_.lo[split], kSizeBuckets - 1)]);
        }
        ro = ac_.uint(m->rank[2]);
      } else {
        // In this order: 1.0 interleaves them in one stream.
        oa = in.varint(), ra = ranks.varint(), ob = in.varint(), rb = ranks.varint();
        delta = deltas.svarint();
        ro = ranks.varint();
      }
      if (failed()) return stream_error(c, "face group of node", where);
      if (oa >= sk_.hi[a] - sk_.lo[a] || ob >= sk_.hi[b] - sk_.lo[b])
        return make_error(StatusCode::kInvalidData,
                          "section STRM: chunk %u: a face removed by node %u has a corner outside its child's subtree", c,
                          split);
      const int64_t da = int64_t(sk_.lo[a] + oa), db = int64_t(sk_.lo[b] + ob);
      SEMISIMP_RETURN_IF_ERROR(corner(c, where, da, ra, &w[ia]));
      SEMISIMP_RETURN_IF_ERROR(corner(c, where, db, rb, &w[ib]));
      SEMISIMP_RETURN_IF_ERROR(corner(c, where, da + delta, ro, &w[io]));
      if (compact_) {
        uint32_t dfs[3], node[3];
        dfs[ia] = uint32_t(da), dfs[ib] = uint32_t(db), dfs[io] = uint32_t(da + delta);
        node[ia] = a, node[ib] = b;
        node[io] = wing != kNone ? wing : cut_.find(sk_.dfs_leaf[dfs[io]], sk_.parent.data());
        cut_.add_face(face_base_ + faces_in_chunk_, dfs, node);
      }
      return Status::Ok();
    }
    if (symbol == kSymbolRaw) {
      int64_t ref = split == kNone ? 0 : sk_.lo[split];
      uint32_t dfs[3], node[3];
      for (int k = 0; k < 3; ++k) {
        const int64_t d = ref + (compact_ ? ac_.sint(m->raw_delta) : deltas.svarint());
        const uint64_t rank = compact_ ? ac_.uint(m->rank[2]) : ranks.varint();
        if (failed()) return stream_error(c, "face group of node", where);
        SEMISIMP_RETURN_IF_ERROR(corner(c, where, d, rank, &w[k]));
        ref = d;
        dfs[k] = uint32_t(d);
        node[k] = compact_ ? cut_.find(sk_.dfs_leaf[size_t(d)], sk_.parent.data()) : kNone;
      }
      if (compact_) cut_.add_face(face_base_ + faces_in_chunk_, dfs, node);
      return Status::Ok();
    }
    return make_error(StatusCode::kMalformed, "section STRM: chunk %u: a face of node %u's group has corner symbol %u, expected 0-%u%s",
                      c, split, symbol, kSymbolRaw, split == kNone ? " (only 6 for faces no collapse removes)" : "");
  }

  /// 3.1: the offset in node n's leaf range of a corner's leaf (write_compact_leaf):
  /// nothing for a leaf, else one of n's leaves already sharing a face with o1 or o2, or
  /// the offset itself (unchecked; the caller range-checks).
  uint64_t read_compact_leaf(uint32_t k, uint32_t n, uint32_t o1, uint32_t o2) {
    CompactModels& m = *m_;
    const uint32_t size = sk_.hi[n] - sk_.lo[n];
    if (size == 1) return 0;
    cut_.corner_leaves(n, o1, o2, &known_);
    if (!known_.empty() && ac_.bit(m.leaf_known[k][std::min<size_t>(known_.size(), 3) - 1]))
      return uint64_t(known_[ac_.uniform(uint32_t(known_.size()))]) - sk_.lo[n];
    return ac_.uint(m.offset[k][bucket(size, kSizeBuckets - 1)]);
  }

  Status read_group(uint32_t c, uint32_t split, int64_t* prev_id) {
    const uint64_t count = compact_ ? ac_.uint(m_->group[split != kNone]) : s_[kStreamFaceGroup].varint();
    prev_symbol_ = 7;
    if (s_[kStreamFaceGroup].failed() || (compact_ && ac_.overrun())) return stream_error(c, "group of collapse", split);
    if (count > face_budget_ - faces_in_chunk_)
      return make_error(StatusCode::kMalformed, "section STRM: chunk %u: collapse of node %u removes %llu faces, at most %u remain",
                        c, split, (unsigned long long)count, face_budget_ - faces_in_chunk_);
    Mesh& m = a_->mesh;
    const uint32_t F = info_.face_count;
    for (uint64_t i = 0; i < count; ++i) {
      uint32_t w[3];
      SEMISIMP_RETURN_IF_ERROR(read_corners(c, split, w));
      const uint64_t material = s_[kStreamFaceMaterial].varint();
      int64_t id;
      if (stream_ids_) {
        id = face_base_ + faces_in_chunk_;  // faces are numbered in the order the stream lists them
      } else {
        const int64_t predicted = i == 0 ? int64_t(uint64_t(w[0]) * F / std::max<uint64_t>(1, info_.mesh_wedge_count)) : *prev_id + 1;
        id = predicted + s_[kStreamFaceId].svarint();
      }
      if (s_[kStreamFaceMaterial].failed() || s_[kStreamFaceId].failed()) return stream_error(c, "face group of node", split);
      if (id < 0 || id >= F)
        return make_error(StatusCode::kInvalidData, "section STRM: chunk %u: face id %lld, expected < %u", c, (long long)id, F);
      const uint32_t f = uint32_t(id);
      if (m.corners[3 * size_t(f)] != kNone)
        return make_error(StatusCode::kInvalidData, "section STRM: chunk %u: face %u appears twice", c, f);
      if (material >= info_.material_count)
        return make_error(StatusCode::kInvalidData, "section STRM: chunk %u: face %u has material %llu, material count is %u", c,
                          f, (unsigned long long)material, info_.material_count);
      *prev_id = id;
      for (int k = 0; k < 3; ++k) m.corners[3 * size_t(f) + size_t(k)] = w[k];
      m.face_material[f] = uint32_t(material);
      a_->hierarchy.face_death[f] = split;
      ++faces_in_chunk_;
    }
    return Status::Ok();
  }

  Status read_tail() {
    std::vector<uint8_t> scratch;
    std::span<const uint8_t> p;
    auto ready = [&](uint32_t type) -> const SectionRef* {
      const SectionRef* s = container_.find(type);
      return s && s->complete() ? s : nullptr;
    };
    auto payload = [&](const SectionRef* s) -> Status {
      if (o_.verify_checksums) SEMISIMP_RETURN_IF_ERROR(verify_section(*s));
      return section_payload(*s, o_.max_decoded_bytes, &scratch, &p);
    };
    // Sections this reader does not know are checksummed too, so every byte of a complete
    // file is. (STRM's own CRC is not re-verified: its directory CRC and chunk CRCs, checked
    // as they were read, cover each of its bytes.)
    if (o_.verify_checksums)
      for (const SectionRef& s : container_.sections)
        if (s.complete() && !is_known_section(s.type)) SEMISIMP_RETURN_IF_ERROR(verify_section(s));
    if (const SectionRef* s = ready(kSecPartitions)) {
      SEMISIMP_RETURN_IF_ERROR(payload(s));
      SEMISIMP_RETURN_IF_ERROR(read_partitions(p, &a_->partitions));
      SEMISIMP_RETURN_IF_ERROR(validate_partitions(a_->partitions, info_.face_count, info_.node_count));
    }
    if (const SectionRef* s = ready(kSecBuildOrder)) {  // places, not ids: any numbering
      SEMISIMP_RETURN_IF_ERROR(payload(s));
      SEMISIMP_RETURN_IF_ERROR(read_build_order(p, a_->hierarchy.order, &a_->hierarchy.build_order));
    }
    if (const SectionRef* s = ready(kSecJournal)) {
      SEMISIMP_RETURN_IF_ERROR(payload(s));
      a_->journal.assign(reinterpret_cast<const char*>(p.data()), p.size());
      SEMISIMP_RETURN_IF_ERROR(validate_utf8(a_->journal, "journal"));
    }
    if (const SectionRef* s = container_.find(kSecTextures)) {
      if (s->complete()) {
        SEMISIMP_RETURN_IF_ERROR(payload(s));
        SEMISIMP_RETURN_IF_ERROR(read_textures(p, texture_sizes_, &a_->mesh.materials));
      }
    } else {
      for (uint64_t size : texture_sizes_)
        if (size) return make_error(StatusCode::kMalformed, "section MATL: materials declare texture bytes but there is no TEXS section");
    }
    if (const SectionRef* s = ready(kSecQuadrics)) {
      const uint64_t n = uint64_t(info_.node_count) * 10;
      if (n * 8 > o_.max_decoded_bytes)
        return make_error(StatusCode::kLimitExceeded, "section QUAD: %llu quadric bytes exceed the limit", (unsigned long long)(n * 8));
      SEMISIMP_RETURN_IF_ERROR(payload(s));
      if (p.size() != n * 8)
        return make_error(StatusCode::kInvalidData, "section QUAD: %zu bytes, expected %llu (10 doubles × %u nodes)", p.size(),
                          (unsigned long long)(n * 8), info_.node_count);
      a_->hierarchy.quadrics.resize(size_t(n));
      if (n) unshuffle_bytes(p.data(), size_t(n), 8, reinterpret_cast<uint8_t*>(a_->hierarchy.quadrics.data()));
    }
    SEMISIMP_RETURN_IF_ERROR(validate_materials(a_->mesh.materials));
    return validate_utf8(a_->metadata.build_options, "build options");
  }

  const uint8_t* data_;
  size_t size_;
  const DecodeOptions& o_;
  const bool prefix_;
  Asset* a_ = nullptr;
  Container container_;
  Info info_;
  Quant q_;
  bool quantized_ = false;
  std::vector<uint64_t> texture_sizes_;
  std::vector<uint8_t> skeleton_scratch_;
  std::span<const uint8_t> skeleton_;
  const SectionRef* stream_ = nullptr;
  std::vector<ChunkEntry> chunks_;
  uint64_t total_raw_ = 0;
  Skeleton sk_;
  /// Codes of decoded nodes, for predicting their children.
  /// One record per node (not one array per field): a child reads its parent's codes with
  /// one cache miss, which dominates decoding when ids are scattered in streaming order.
  struct Codes {
    uint32_t pos[3] = {0, 0, 0};
    uint32_t error = 0, qslim = 0, radius = 0, cone_u = 0, cone_v = 0, cone_cos = 0;
  };
  std::vector<uint32_t> qnormal_, quv_[2];
  std::vector<Codes> codes_;
  std::vector<uint8_t> raw_;
  std::vector<uint8_t> unshuffled_[kStreamCount3];
  ByteReader s_[kStreamCount3];
  bool compact_ = false;              ///< 3.0: core values range-coded (kStreamCompact)
  bool v31_ = false;                  ///< compact coding 3.1 (minor version 1; docs/format.md "Compact 3.1")
  RingSums first_sums_;               ///< compact 3.2: the pair's first child's ring without its sibling
  bool v32_ = false;                  ///< compact coding 3.2 (minor version 2; docs/format.md "Compact 3.2")
  uint32_t prob_bits() const { return v31_ ? kProbBits31 : kProbBits; }
  uint32_t prev_symbol_ = 7;          ///< 3.1: the group's previous face's symbol (7: none)
  std::unique_ptr<CompactModels> m_;  ///< compact contexts, carried from SKEL through the chunks
  RangeDecoder ac_;                   ///< the current chunk's compact stream
  bool first_kept_parent_ = false;    ///< compact: the current pair's first child = parent
  bool second_kept_parent_ = false;   ///< compact: the current pair's second child = parent
  CutTracker cut_;                    ///< compact: the cut's faces, coarse to fine
  std::vector<uint32_t> wings_;       ///< compact: wing candidates of the current split
  std::vector<uint32_t> known_;       ///< compact 3.1: a node's leaves already sharing a face with the wing
  uint32_t faces_in_chunk_ = 0, face_budget_ = 0, face_base_ = 0;
  bool stream_ids_ = false;  ///< 2.0 streaming ids: tree shape in SKEL, no face ids
};

}  // namespace

Status decode_packed(const uint8_t* data, size_t size, const DecodeOptions& o, Asset* a, Prefix* prefix) {
  return PackedDecoder(data, size, o, prefix != nullptr).run(a, prefix);
}

}  // namespace semisimp::format::detail
