// Synthetic .lodh assets for the format tests: a height-field grid mesh with a UV seam,
// two materials and every attribute, and a binary simplification hierarchy over it built
// by pairing neighbouring nodes along x and y alternately (a balanced kd-tree, the shape a
// quadric-collapse builder produces on a regular surface). Everything is computed with
// integer hashing, + − × ÷ and sqrt only, so the asset is bit-identical on every IEEE-754
// platform (the golden files depend on that).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "semisimp/format.h"

namespace semisimp::format::test {

struct SyntheticOptions {
  uint32_t nx = 9, ny = 7;         ///< grid vertices per row / column (>= 2 each)
  uint32_t attributes = kAttrAll;  ///< which wedge attributes to generate
  bool seam = true;                ///< a UV seam down the middle column (extra wedges)
  uint32_t components = 1;         ///< copies of the grid side by side (one tree each)
  /// Stop merging after this many collapses (kNone: run to one root per component). A
  /// partial hierarchy has several roots and faces no collapse removes.
  uint32_t max_collapses = kNone;
  /// Reorder the order list randomly (keeping children first), as an editor would.
  bool shuffle_order = false;
  /// Number interior nodes (and their wedges) in a random collapse order, as a greedy
  /// cost-driven builder does (the order list is then ascending ids); otherwise they are
  /// numbered level by level, spatially coherent.
  bool greedy_ids = false;
  bool quadrics = true;
  bool extras = true;  ///< partitions, journal, metadata, a texture
  uint64_t seed = 1;
};

Asset make_synthetic(const SyntheticOptions& options = {});

/// A random topological order of h's interior nodes (children first; h.parent set), as
/// another build could collapse them: Kahn's algorithm drawing from the ready set.
std::vector<uint32_t> random_topological_order(const Hierarchy& h, uint64_t seed);

/// A spread of SyntheticOptions every codec test runs over (synthetic.cpp lists them).
std::vector<SyntheticOptions> synthetic_variety();

/// The faces alive at the cut of `asset` after the first `lod_position` collapses, as cut
/// wedge triples (corners mapped up the wedge hierarchy). Uses only loaded data, so it
/// also works on a Prefix's asset at its lod_position().
std::vector<uint32_t> cut_faces(const Asset& asset, uint32_t lod_position);

/// Human-readable first difference between two assets ("" if equal).
std::string first_difference(const Asset& a, const Asset& b);

/// Checks `decoded` against `original` as docs/format.md states for a quantized file
/// written with `options`: ids and unquantized values exact, positions and UVs within half
/// a step (+1 ulp), error bounds and radii rounded up by less than 2^-M, decoded spheres
/// and cones containing the original ones, normals within 1.5·2/(2^bits−1) rad.
/// Returns "" or the first violation.
std::string check_within_bounds(const Asset& original, const Asset& decoded, const EncodeOptions& options);

/// Angle between two vectors, accurate for tiny angles (atan2 of |a×b| and a·b).
double vector_angle(const float* a, const float* b);

}  // namespace semisimp::format::test
