// Shared definitions of the packed layout's encoder and decoder (not installed):
// the quantization frame (QUAN), the streams of a chunk, and the Skeleton — what both
// sides derive from the ids alone (streaming order, leaf ranges, wedge lists), so that
// none of it is stored.
#pragma once

#include "internal.h"

namespace semisimp::format::detail {

/// QUAN: quantization parameters and boxes (64 bytes).
struct Quant {
  uint32_t position_bits = 0, normal_bits = 0, cone_bits = 0, uv_bits = 0, mantissa_bits = 0;
  Grid pos[3], uv0[2], uv1[2];
};
std::vector<uint8_t> write_quant(const Quant& q);
Status read_quant(std::span<const uint8_t> bytes, Quant* q);
/// The option ranges (also the ranges a QUAN section must respect).
Status check_quant_bits(uint32_t position_bits, uint32_t normal_bits, uint32_t cone_bits, uint32_t uv_bits,
                        uint32_t mantissa_bits);

/// The streams of a chunk, in their order in the chunk.
enum Stream : uint32_t {
  kStreamPosition, kStreamError, kStreamQslim, kStreamSphere, kStreamCone,
  kStreamNormal, kStreamUV0, kStreamUV1, kStreamColor, kStreamJoints, kStreamWeights,
  kStreamFaceGroup, kStreamFaceId, kStreamFaceSymbol, kStreamFaceCorner, kStreamFaceMaterial,
  kStreamCount,
  // 2.0 streaming ids only: fields split out of the streams above, so that zstd's
  // per-stream literal statistics see one kind of value each.
  kStreamPositionHigh = kStreamCount,  ///< quantized positions: value >> 8 (the low byte stays in kStreamPosition)
  kStreamErrorDelta,                   ///< error bounds of interior children (parent deltas)
  kStreamCornerRank,                   ///< every corner's rank among its leaf's wedges
  kStreamCornerDelta,                  ///< depth-first deltas of third and raw corners
  kStreamCount2,
  // 3.0 compact only: the range-coded values (positions, error bounds, face groups,
  // symbols and corners); the streams those had in 2.0 stay empty.
  kStreamCompact = kStreamCount2,
  kStreamCount3
};
extern const char* const kStreamNames[kStreamCount3];
/// Streams of a chunk: 16 in 1.0, 20 with streaming ids, 21 in compact files.
inline uint32_t stream_count(bool stream_ids, bool compact = false) {
  return compact ? kStreamCount3 : stream_ids ? kStreamCount2 : kStreamCount;
}
/// Whether a stream holds fixed-width values (stored byte-shuffled), and their width:
/// colors, weights, joints always; the others only in exact files.
bool fixed_width(uint32_t stream, bool quantized, size_t* width);
inline constexpr uint32_t kChunkEntrySize = 20;  ///< step_end, face_end, raw, stored, crc
inline constexpr uint32_t kMaxChunkCollapses = 65536;
/// Face symbol meaning "corners coded one by one" (no split structure used).
inline constexpr uint8_t kSymbolRaw = 6;

/// Derived from validated ids; identical on both sides.
struct Skeleton {
  uint32_t leaf_count = 0, node_count = 0, mesh_wedge_count = 0, wedge_count = 0;
  std::vector<uint32_t> parent;       ///< per node
  std::vector<uint32_t> order_pos;    ///< per interior node (id - leaf_count): order entry
  std::vector<uint32_t> intro;        ///< node ids in streaming order
  uint32_t root_count = 0;
  std::vector<uint32_t> lo, hi;       ///< per node: its leaves are dfs_leaf[lo, hi)
  std::vector<uint32_t> dfs_leaf;     ///< leaves in depth-first order (children[0] first)
  std::vector<uint32_t> wedge_first;  ///< node_count + 1 offsets into wedge_list
  std::vector<uint32_t> wedge_list;   ///< wedges grouped by node, ascending within a node
  std::vector<uint32_t> wedge_rank;   ///< per wedge: its index within its node's group
  /// The leaves' groups in depth-first order: leaf dfs_leaf[d] has the wedges
  /// dfs_wedge_list[dfs_wedge_first[d], dfs_wedge_first[d + 1]).
  std::vector<uint32_t> dfs_wedge_first, dfs_wedge_list;

  /// Nodes introduced by the first `steps` collapses (plus the roots).
  uint32_t intro_end(uint32_t steps) const { return root_count + 2 * steps; }
  /// The node split at streaming step s (0 = the last entry of the order list).
  uint32_t step_node(std::span<const uint32_t> order, uint32_t s) const { return order[order.size() - 1 - s]; }
};
/// `children`, `order`, `wedge_node` must have passed validate_structure.
void build_skeleton(uint32_t leaf_count, uint32_t node_count, uint32_t mesh_wedge_count,
                    std::span<const uint32_t> children, std::span<const uint32_t> order,
                    std::span<const uint32_t> wedge_node, Skeleton* sk);

/// The steps of each chunk: [0, ends[0]), [ends[0], ends[1]), ...; always at least one
/// chunk (the first also carries the roots and the faces no collapse removes).
std::vector<uint32_t> chunk_ends(uint32_t interior_count, uint32_t first_chunk_collapses);

/// The numbering a streaming-ids file is written in (renumber.cpp): leaves and interior
/// nodes each in streaming order (coarse first), wedges by node, faces by streaming group.
/// `in` must pass validate() and have no journal. `map` may be null.
Status renumber_intro(const Asset& in, Asset* out, Renumbering* map);
/// Renumbers a valid asset's interior nodes to L + their place in the order list (children
/// before parents) and its interior wedges by their new node, ties by old id; leaves, mesh
/// wedges and faces keep their ids. What the decoder of a streaming-ids file applies to
/// the file's numbering. `map` may be null.
void children_first(Asset* a, Renumbering* map);

Status encode_packed(const Asset& asset, const EncodeOptions& options, std::vector<uint8_t>* out);
/// With `prefix`, decodes what the first `size` bytes allow and fills it; else the file
/// must be complete.
Status decode_packed(const uint8_t* data, size_t size, const DecodeOptions& options, Asset* asset, Prefix* prefix);

}  // namespace semisimp::format::detail
