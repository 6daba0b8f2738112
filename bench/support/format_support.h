// Machinery of the .lodh size and speed benchmark (bench_format.cpp): the Asset of a mesh
// and its hierarchy (the same relabelling write_lodh does), the stripped variants whose
// size differences attribute the file's bytes to its parts, the section table and the
// chunk streams of an encoded file read back as docs/format.md lays them out, and the
// peer compressors (Draco through gltf-transform, meshopt through gltfpack) run on a .glb.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "semisimp/authoring.h"
#include "semisimp/format.h"

namespace semisimp::bench {

/// The Asset write_lodh would encode for `mesh` and `h` (no quadrics, no journal).
format::Asset make_asset(const Mesh& mesh, const Hierarchy& h);

/// Bytes of every array and string an Asset holds (what decode() outputs), counted at
/// element size: the "output" of the decode throughput figures.
uint64_t decoded_bytes(const format::Asset& asset);

/// The "positions + connectivity + hierarchy + per-node errors": `asset` with
/// everything else replaced by what the encoder stores in next to no bytes. Attributes and
/// textures removed; one default material; no quadrics, partitions, journal or metadata;
/// qslim_error 0; spheres centred on the node's position with radius 0 (stored as a zero
/// delta); cones all axis +Z, cosine -1 (zero deltas); the wedge hierarchy replaced by
/// one wedge per node (wedge n of node n, parent wedge = parent node), which is what a
/// positions-only mesh has. Kept: positions of every node, faces (corners, face_death),
/// children, order list, error bounds.
format::Asset core_asset(const format::Asset& asset);

/// One-part-at-a-time ablations of a core asset, each valid for encode(); the byte
/// difference to the core file is that part's cost.
format::Asset without_errors(const format::Asset& core);     ///< error_bound all 0
format::Asset without_positions(const format::Asset& core);  ///< every position 0
format::Asset without_faces(const format::Asset& core);      ///< F = 0
/// The mesh alone: no interior node (N = L, every leaf a root, order empty, every face
/// "never removed"). The difference is the hierarchy's cost, prediction effects included.
format::Asset without_hierarchy(const format::Asset& core);
/// The core asset with one of the full asset's parts put back.
format::Asset with_spheres(const format::Asset& core, const format::Asset& full);
format::Asset with_cones(const format::Asset& core, const format::Asset& full);
format::Asset with_qslim_error(const format::Asset& core, const format::Asset& full);
/// The builder's own wedge hierarchy (and the mesh wedges faces index), for the trivial one.
format::Asset with_wedges(const format::Asset& core, const format::Asset& full);

/// A section of an encoded file, from its section table.
struct SectionSize {
  std::string type;     ///< four characters, "SKEL"
  uint64_t stored = 0;  ///< bytes as stored (a compressed section: its u64 raw size included)
};
/// The section table of a .lodh file (already known to decode), in file order.
std::vector<SectionSize> section_sizes(const std::vector<uint8_t>& file);

/// The chunk streams of a packed file's STRM section, summed over its chunks: 16 in 1.0
/// files, 20 in 2.0 streaming-ids files (the last 4 are fields split out of the others).
struct StreamSizes {
  static constexpr int kCount = 21;  ///< 16 in 1.0, 20 in 2.0, 21 in 3.0 compact
  static const char* name(int stream);  ///< "positions", "error bounds", ...
  uint64_t raw[kCount] = {};   ///< bytes before zstd
  /// Bytes of each stream compressed alone, chunk by chunk, at `zstd_level`: an estimate
  /// of its share of the chunk frames (which compress the streams together).
  uint64_t alone[kCount] = {};
  uint64_t frames = 0;          ///< stored bytes of all chunk frames
  uint64_t chunk_table = 0;     ///< count, entries and their checksum
  uint32_t chunks = 0;
};
/// Reads the STRM section of a packed file (already known to decode). Empty (all zero)
/// when the file has none.
StreamSizes stream_sizes(const std::vector<uint8_t>& file, int zstd_level);

/// Runs `command` through the shell, its output discarded; returns its exit status.
int run_quiet(const std::string& command);
/// The size of a file in bytes, 0 when it does not exist.
uint64_t file_size(const std::string& path);

}  // namespace semisimp::bench
