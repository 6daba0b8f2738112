// semisimp/format.h — the .lodh binary container: the in-memory Asset it carries, encode,
// decode, validation, a streaming (prefix) loader and a zero-copy View.
//
// This header is the library's reference documentation; the byte layout is specified in
// docs/format.md. Conventions used throughout:
//
//  * Depends on nothing else of semisimp (only zstd, privately). The runtime links it
//    without the authoring library.
//  * No exception crosses this API: every fallible call returns a Status or StatusOr<T>
//    with an explicit code and a one-line message naming the section, the offset or the
//    element, and what was expected. Out-of-memory is reported as kLimitExceeded.
//  * Decoders are safe on untrusted input: any byte string, of any length, yields either a
//    valid Asset (one that passes validate()) or an error — never a crash, an unbounded
//    allocation or a read outside the buffer. They are tested by truncation at every
//    length, by every single-byte change of the header and section table, and by fuzzing.
//  * Ids are plain 32-bit indices into flat arrays; ~0u (kNone) means "none".
//  * Units are the model's own. Floats are IEEE-754 binary32, stored little-endian.
//  * Thread safety: all functions are reentrant; distinct calls may run concurrently.
//    A View is immutable and may be shared between threads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace semisimp::format {

/// Newest version of the .lodh layout this build reads and writes. Readers accept every
/// file of a major version from kOldestReadableMajor to kVersionMajor, whatever its minor
/// version (newer minor versions add section types, which older readers skip), and refuse
/// any other major version with kUnsupportedVersion. The one exception: a minor version may
/// change the compact coding (3.1 did), so a compact file (EncodeOptions::compact) of a
/// newer minor version than this reader's is refused with kUnsupportedVersion too.
///
/// The writer stamps each file with the oldest version whose layout holds it: 1.0 unless
/// EncodeOptions::renumber made a packed file use the 2.0 "streaming ids" coding (ids
/// implied by the streaming order), or 3.2 when EncodeOptions::compact asked for the
/// "compact" coding (range-coded core values; 3.0 and 3.1 files, its earlier codings, are
/// still read),
/// so files a 1.0 reader can read stay readable by it.
inline constexpr uint16_t kVersionMajor = 3;
inline constexpr uint16_t kVersionMinor = 2;
inline constexpr uint16_t kOldestReadableMajor = 1;

/// "MAJOR.MINOR" of the newest layout, for tools and diagnostics. Never null.
const char* version_string();

/// The invalid id.
inline constexpr uint32_t kNone = ~0u;

// ---------------------------------------------------------------------------------------
// Status
// ---------------------------------------------------------------------------------------

enum class StatusCode : uint32_t {
  kOk = 0,
  kTruncated,           ///< the data ends before what it declares (file, section, stream)
  kNotLodh,             ///< the magic bytes are not those of a .lodh file
  kUnsupportedVersion,  ///< a major version this reader does not read
  kChecksumMismatch,    ///< a header, table, section or chunk checksum disagrees
  kMalformed,           ///< the layout is broken: offsets, sizes, flags, trailing bytes, codes
  kInvalidData,         ///< well-formed but inconsistent: ids out of range, cycles, NaN ...
  kLimitExceeded,       ///< larger than DecodeOptions::max_decoded_bytes, or out of memory
  kInvalidArgument,     ///< a bad argument: invalid Asset to encode, bad options, a View
                        ///< over a packed file or a misaligned buffer
};

/// Short stable name of a code ("ok", "truncated", ...). Never null.
const char* status_code_name(StatusCode code);

/// The result of an operation: a code, and for errors a one-line message.
class [[nodiscard]] Status {
 public:
  Status() = default;  ///< ok
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status Ok() { return Status(); }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  /// One line, e.g. "section SKEL at byte 40: children of node 12: id 99 >= node count 20".
  const std::string& message() const { return message_; }
  /// "code: message", for logs.
  std::string to_string() const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

/// A value or an error Status. Accessing value() of an error aborts the process (there
/// are no exceptions): check ok() first.
template <class T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(Status status) : status_(std::move(status)) {  // NOLINT: implicit by design
    if (status_.ok()) status_ = Status(StatusCode::kInvalidArgument, "StatusOr built from an ok Status without a value");
  }
  StatusOr(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design

  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  T& value() & { check(); return *value_; }
  const T& value() const& { check(); return *value_; }
  T&& value() && { check(); return std::move(*value_); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  void check() const {
    if (!value_) __builtin_trap();
  }
  Status status_;
  std::optional<T> value_;
};

// ---------------------------------------------------------------------------------------
// The Asset: everything a .lodh file carries
// ---------------------------------------------------------------------------------------

/// Which per-wedge attribute arrays an Asset carries (bit mask, same bits as the authoring
/// library's Attribute).
enum Attribute : uint32_t {
  kAttrNormal = 1u << 0,   ///< 3 floats per wedge
  kAttrUV0 = 1u << 1,      ///< 2 floats per wedge
  kAttrUV1 = 1u << 2,      ///< 2 floats per wedge
  kAttrColor = 1u << 3,    ///< 4 floats per wedge (linear RGBA)
  kAttrJoints = 1u << 4,   ///< 4 uint16 per wedge
  kAttrWeights = 1u << 5,  ///< 4 floats per wedge
  kAttrAll = 63u,
};

/// A material, enough to export it unchanged.
struct Material {
  std::string name;
  float base_color[4] = {1, 1, 1, 1};  ///< linear RGBA factor
  float metallic = 0.0f;
  float roughness = 1.0f;
  bool double_sided = false;
  std::string texture_uri;            ///< base-colour texture as written in the source
  std::vector<uint8_t> texture_data;  ///< embedded image bytes (may be empty)
  std::string texture_mime;           ///< "image/png", "image/jpeg" when texture_data is set
  uint32_t texture_texcoord = 0;      ///< which UV set the texture uses: 0 or 1
  bool operator==(const Material&) const = default;
};

/// Per-wedge attribute arrays; an array is non-empty exactly when its bit is in the
/// owner's attribute mask, and then holds (components × wedges) values.
struct WedgeAttributes {
  std::vector<float> normals;    ///< 3 per wedge
  std::vector<float> uv0;        ///< 2 per wedge
  std::vector<float> uv1;        ///< 2 per wedge
  std::vector<float> colors;     ///< 4 per wedge
  std::vector<uint16_t> joints;  ///< 4 per wedge
  std::vector<float> weights;    ///< 4 per wedge
  bool operator==(const WedgeAttributes&) const = default;
};

/// The original (input) mesh. Triangles only. A *wedge* is a vertex plus one combination
/// of corner attributes; faces index wedges.
struct Mesh {
  std::vector<float> positions;        ///< 3 per vertex
  uint32_t attributes = 0;             ///< bit mask of Attribute (applies to every wedge)
  std::vector<uint32_t> wedge_vertex;  ///< 1 per mesh wedge: its vertex
  WedgeAttributes wedges;              ///< attributes of the mesh wedges
  std::vector<uint32_t> corners;       ///< 3 mesh-wedge ids per face, counter-clockwise
  std::vector<uint32_t> face_material;  ///< 1 per face: index into `materials`
  std::vector<Material> materials;      ///< at least one when there are faces
  bool operator==(const Mesh&) const = default;

  uint32_t vertex_count() const { return uint32_t(positions.size() / 3); }
  uint32_t wedge_count() const { return uint32_t(wedge_vertex.size()); }
  uint32_t face_count() const { return uint32_t(corners.size() / 3); }
};

/// The simplification hierarchy (a binary forest) over the mesh, with its wedge
/// hierarchy and order list. Nodes [0, leaf_count) are the mesh vertices (leaf n is
/// vertex n); nodes [leaf_count, node_count) are interior nodes, one per edge collapse.
/// Every per-node array covers all nodes, leaves included.
struct Hierarchy {
  uint32_t leaf_count = 0;  ///< == mesh.vertex_count()
  uint32_t node_count = 0;  ///< >= leaf_count
  std::vector<uint32_t> children;  ///< 2 per node: the merged nodes; kNone, kNone for leaves
  std::vector<uint32_t> parent;    ///< 1 per node; kNone for roots. Must agree with children;
                                   ///< packed files recompute it, flat files store it
  std::vector<float> positions;    ///< 3 per node; leaf rows equal mesh.positions
  std::vector<float> error_bound;  ///< 1 per node, >= 0, conservative, and monotone up the
                                   ///< tree: error_bound[parent] >= error_bound[child]
  std::vector<float> qslim_error;  ///< 1 per node: the quadric error of the collapse
  std::vector<float> spheres;      ///< 4 per node: centre xyz, radius >= 0 (bounds the patch)
  std::vector<float> cones;        ///< 4 per node: axis xyz (unit), cos of the half-angle in
                                   ///< [-1, 1]; -1 means "no back-face culling"
  std::vector<double> quadrics;    ///< optional: empty, or 10 per node (the editor can also
                                   ///< recompute them)

  /// Wedge hierarchy. Wedges [0, mesh wedges) are the mesh wedges; interior wedges follow.
  std::vector<uint32_t> wedge_node;    ///< 1 per wedge; the leaf part equals mesh.wedge_vertex;
                                       ///< interior wedges belong to interior nodes
  std::vector<uint32_t> wedge_parent;  ///< 1 per wedge: kNone, or an interior wedge of the
                                       ///< parent of this wedge's node
  WedgeAttributes interior_wedges;     ///< attributes of interior wedges, mesh layout/mask

  std::vector<uint32_t> face_death;  ///< 1 per face: the interior node whose collapse removes
                                     ///< it, or kNone if no collapse does
  std::vector<uint32_t> order;       ///< the order list: every interior node exactly once,
                                     ///< both children of a node before it
  /// The automatic (build) order: the builder's collapse order, which an edit journal
  /// replays from and tools call "automatic". Optional: empty means the interior nodes in
  /// id order (leaf_count, leaf_count + 1, ...), which is what every file without a BORD
  /// section means (docs/format.md); otherwise, like `order`, every interior node exactly
  /// once, both children of a node before it. A build_order equal to the id order is the
  /// same as an empty one: encode() stores neither and decode() returns it empty. Every
  /// renumbering (renumber_for_streaming) maps it. Stored in a few bytes: none when it is
  /// what a reader assumes, one when it equals `order` (an order list never edited).
  std::vector<uint32_t> build_order;
  bool operator==(const Hierarchy&) const = default;

  uint32_t interior_count() const { return node_count - leaf_count; }
  uint32_t wedge_count() const { return uint32_t(wedge_node.size()); }
};

/// What a Partition's ids refer to. Other values are allowed and left unchecked.
enum PartitionKind : uint32_t {
  kPartitionFaces = 0,  ///< ids are face ids (checked < face count)
  kPartitionNodes = 1,  ///< ids are node ids (checked < node count)
};

/// A named set of ids (a user partition of the model, paper §5.4).
struct Partition {
  std::string name;
  uint32_t kind = kPartitionFaces;
  std::vector<uint32_t> ids;
  bool operator==(const Partition&) const = default;
};

struct Metadata {
  std::string source_name;    ///< the file the asset was built from (any bytes)
  std::string build_options;  ///< JSON text (UTF-8) of the options it was built with
  std::string tool_version;   ///< e.g. "semisimp 0.1.0"
  bool operator==(const Metadata&) const = default;
};

/// Everything a .lodh file carries.
struct Asset {
  Mesh mesh;
  Hierarchy hierarchy;
  std::vector<Partition> partitions;
  std::string journal;  ///< the edit journal as UTF-8 JSON text; empty = none
  Metadata metadata;
  bool operator==(const Asset&) const = default;
};

/// Checks every invariant documented above: array sizes agree with the counts and masks,
/// every id in range, children/parent consistent, no cycles, the order list a permutation
/// of the interior nodes with children first (the build order too, when set), the wedge
/// hierarchy following the node hierarchy, floats finite, error bounds non-negative and monotone, radii >= 0, cone
/// cosines in [-1, 1], JSON texts valid UTF-8. O(size). Returns kInvalidData naming the
/// first violation. encode() refuses what this refuses, and every decoded Asset passes.
Status validate(const Asset& asset);

// ---------------------------------------------------------------------------------------
// Encode
// ---------------------------------------------------------------------------------------

enum class Layout : uint32_t {
  /// Compressed (zstd over predicted streams) and, by default, quantized. The hierarchy is
  /// in streaming order, coarse end first, so decode_prefix() can show the root cut early.
  kPacked = 0,
  /// Exact and uncompressed: every array is a raw little-endian section aligned to 64
  /// bytes, usable in place from a memory map through View.
  kFlat = 1,
};

struct EncodeOptions {
  Layout layout = Layout::kPacked;
  /// kPacked only: quantize (bounds in docs/format.md). false stores every float exactly.
  /// Idempotent: writing a decoded quantized file again with the same options gives back
  /// the same values bit for bit (re-saving does not drift).
  bool quantize = true;
  /// Bits per axis of positions and sphere centres on the bounding box, in [8, 24].
  /// Bound: half a step per axis (step = extent / (2^bits - 1)) plus one float ulp.
  /// Sphere radii grow by half a grid cell's diagonal, so decoded spheres contain the
  /// original ones.
  uint32_t position_bits = 16;
  /// Bits per octahedral component of normals, in [6, 16]. Decoded normals are unit
  /// vectors within 1.5 * 2 / (2^bits - 1) radians of the original direction.
  uint32_t normal_bits = 12;
  /// Bits per octahedral component of cone axes, in [6, 16]; cones are widened to cover
  /// the axis error, so culling stays conservative.
  uint32_t cone_bits = 10;
  /// Bits per component of texture coordinates on their bounding box, in [8, 24].
  uint32_t uv_bits = 16;
  /// Mantissa bits kept of error bounds, radii and quadric errors, in [4, 23]. Values are
  /// rounded up in magnitude: relative error < 2^-bits, and bounds stay conservative.
  uint32_t scalar_mantissa_bits = 8;
  /// zstd level, in [1, 19].
  int zstd_level = 9;
  /// Collapses in the first streaming chunk; each next chunk holds twice as many (at most
  /// 65536). Smaller first chunks show the root cut sooner. In [1, 65536].
  uint32_t first_chunk_collapses = 256;
  /// Let the writer renumber vertices (leaves), interior nodes, wedges and faces in
  /// streaming order (renumber_for_streaming() below). The decoded asset is then the same
  /// asset up to that permutation, not the one passed in: same mesh, same hierarchy, same
  /// order of collapses, but other ids (partitions are remapped with it). A packed file
  /// then stores no ids but the tree's shape and the order of splits (docs/format.md,
  /// version 2.0 "streaming ids"): much smaller, and faster to decode, since every node and
  /// face is written sequentially. Refused (kInvalidArgument) for an asset with an edit
  /// journal, whose entries name node ids. Off by default: ids are kept as they are.
  bool renumber = false;
  /// The "compact" coding, version 3.1 (docs/format.md, "Compact"): a packed, quantized file with
  /// streaming ids (implies `renumber`, with its conditions) whose positions, error
  /// bounds, tree shape, split order and face corners are range-coded with adaptive
  /// contexts and predicted from the cut's neighbourhood instead of zstd-compressed: the
  /// core content (positions, connectivity, hierarchy, error bounds) 25-30 % smaller than
  /// 2.0, about 45 % smaller when the hierarchy was built with the builder's
  /// Placement::kEndpoint (a position equal to the parent's costs one flag); 3-5x slower
  /// to decode. Decodes to exactly what the 2.0 file of the same asset and options decodes
  /// to. Requires kPacked and `quantize` (kInvalidArgument otherwise). Read by 3.1 readers
  /// (a 3.0 reader refuses it or fails on its streams; this reader still reads 3.0's).
  bool compact = false;
};

/// Old id -> new id maps of a renumbering, one entry per node, wedge and face, and each
/// face's corner rotation: new face face[f] has corners (k + face_rotation[f]) % 3 of old
/// face f, k = 0, 1, 2 (the same triangle, same orientation).
struct Renumbering {
  std::vector<uint32_t> node, wedge, face;
  std::vector<uint8_t> face_rotation;
};

/// The streaming renumbering EncodeOptions::renumber applies, in the numbering the decoder
/// of such a file returns. Leaves are numbered in the order the streaming order
/// (docs/format.md) introduces them; interior nodes **children first**: node n gets id
/// L + its index in the order list (so the order list becomes L, L + 1, ..., and every
/// parent's id is above its children's, as engines' bottom-up sweeps expect); wedges by
/// their new node (ties by old id); faces by the collapse that removes them in streaming
/// order (first those no collapse removes), then by corner symbol parity
/// (docs/format.md), ties by old id; a face removed by a collapse has its corners rotated
/// (orientation kept) to start at its corner in the collapse's child0 subtree. (The file
/// itself numbers interior nodes coarse end first, which is what lets it store none of
/// them; the decoder maps them back.) Every array of `in` is permuted accordingly (the
/// build order too: made explicit when it was the id order, cleared when it becomes it);
/// partitions of kind kPartitionFaces and kPartitionNodes have their ids mapped, other
/// kinds are copied. The result passes validate(), and renumbering it again changes
/// nothing. `in` must pass validate() and have no journal (kInvalidArgument otherwise).
/// `map` may be null.
Status renumber_for_streaming(const Asset& in, Asset* out, Renumbering* map = nullptr);

/// Writes `asset` as a .lodh file into *out (replacing its contents). Refuses an asset
/// that validate() refuses, or options out of range, with kInvalidArgument (also, when
/// quantizing, values so close to the float range's end that rounding up would overflow).
/// Deterministic: equal inputs give equal bytes (with the same zstd version).
Status encode(const Asset& asset, const EncodeOptions& options, std::vector<uint8_t>* out);

// ---------------------------------------------------------------------------------------
// Decode
// ---------------------------------------------------------------------------------------

struct DecodeOptions {
  /// Verify the CRC-32C of every section and chunk (the header's and table's always are).
  bool verify_checksums = true;
  /// Refuse (kLimitExceeded) a file whose decoded Asset would take more bytes than this,
  /// before allocating it. Bounds the memory a hostile file can make the decoder take.
  uint64_t max_decoded_bytes = uint64_t(4) << 30;
};

/// Decodes a whole .lodh file (either layout). The buffer must hold exactly the file:
/// a shorter one is kTruncated, a longer one kMalformed ("trailing bytes"). Unknown
/// section types are skipped. The result passes validate().
StatusOr<Asset> decode(const uint8_t* data, size_t size, const DecodeOptions& options = {});

/// Checks a file as decode() does, without returning the Asset.
Status validate_file(const uint8_t* data, size_t size, const DecodeOptions& options = {});

/// Header facts, readable from the first 64 bytes plus the section table.
struct FileInfo {
  uint16_t version_major = 0, version_minor = 0;
  Layout layout = Layout::kPacked;
  bool quantized = false;
  uint64_t file_size = 0;      ///< as declared in the header
  uint32_t section_count = 0;
  uint64_t header_bytes = 0;   ///< header + section table: what decode_prefix needs first
};
/// Reads and checks the header and the section table only (which must be present).
StatusOr<FileInfo> read_info(const uint8_t* data, size_t size);

/// The coarse part of a packed file from a prefix of its bytes (streaming load).
///
/// The packed layout stores, after small fixed sections, the hierarchy's skeleton
/// (children, order list, wedge hierarchy: all ids) and then the per-node and per-face data
/// in streaming order: the roots first, then the children of the *last* collapse of the
/// order list, then of the one before it, and so on, in chunks. A prefix holding the first
/// k collapses' chunks gives the cut at LOD position (interior_count - k) exactly.
///
/// `asset` has every array at full size: the ids (hierarchy.children, parent, order,
/// wedge_node, wedge_parent, mesh.wedge_vertex) are complete; per-node data
/// (hierarchy.positions, error_bound, qslim_error, spheres, cones, mesh.positions,
/// wedge attributes of those nodes) is set for the loaded nodes and zero elsewhere;
/// faces are set for the loaded faces — those alive at the cut, which are exactly the faces
/// whose face_death is kNone or one of the last k order entries — and for the others
/// corners are kNone, face_material 0 and face_death kNone. Partitions, journal, textures,
/// quadrics and the build order are present once their sections have fully arrived.
struct Prefix {
  Asset asset;
  uint32_t collapses_loaded = 0;  ///< k: the last k order entries have their children loaded
  uint32_t nodes_loaded = 0;      ///< roots + 2k
  uint32_t faces_loaded = 0;
  bool complete = false;          ///< the whole file arrived and decoded as decode() would
  /// The LOD position whose cut the loaded part shows (order.size() - k).
  uint32_t lod_position() const { return uint32_t(asset.hierarchy.order.size()) - collapses_loaded; }
};

/// Decodes the coarse part of a packed file from its first `available` bytes. Needs the
/// header, section table, every section before the stream (a few KB plus the skeleton) and
/// the stream's first chunk (the roots and the first collapses); before that it returns
/// kTruncated, and from then on it succeeds with ever more collapses loaded. Every loaded
/// chunk is checksummed and validated as in decode(); a chunk that has not fully arrived is
/// ignored. When the whole file is available the result is complete and equals decode().
/// Each call decodes from the start (O(available)); a flat file is not streamable: it must
/// be complete (and is then decoded whole).
StatusOr<Prefix> decode_prefix(const uint8_t* data, size_t available, const DecodeOptions& options = {});

// ---------------------------------------------------------------------------------------
// Zero-copy view of a flat file
// ---------------------------------------------------------------------------------------

/// Spans straight into the bytes of a kFlat file (for instance a memory map). The View
/// borrows the buffer: the caller keeps it alive and unchanged while the View is used.
/// open() checks everything decode() checks (O(size), no copy), so the arrays may be
/// trusted. Each span has the documented Asset layout; wedge attribute spans cover all
/// wedges (mesh wedges, then interior wedges). The buffer must be 8-byte aligned (mmap
/// and operator new are); otherwise open() returns kInvalidArgument.
class View {
 public:
  static StatusOr<View> open(const uint8_t* data, size_t size, const DecodeOptions& options = {});

  uint32_t leaf_count() const { return leaf_count_; }
  uint32_t node_count() const { return node_count_; }
  uint32_t mesh_wedge_count() const { return mesh_wedge_count_; }
  uint32_t wedge_count() const { return wedge_count_; }
  uint32_t face_count() const { return face_count_; }
  uint32_t material_count() const { return material_count_; }
  uint32_t attributes() const { return attributes_; }

  // Hot arrays (per node unless stated).
  std::span<const float> positions() const { return positions_; }      ///< 3 per node
  std::span<const uint32_t> children() const { return children_; }     ///< 2 per node
  std::span<const uint32_t> parent() const { return parent_; }
  std::span<const float> error_bound() const { return error_bound_; }
  std::span<const float> spheres() const { return spheres_; }          ///< 4 per node
  std::span<const float> cones() const { return cones_; }              ///< 4 per node
  std::span<const uint32_t> order() const { return order_; }           ///< interior count
  // Other arrays.
  std::span<const float> qslim_error() const { return qslim_error_; }
  std::span<const double> quadrics() const { return quadrics_; }       ///< 10 per node, or empty
  std::span<const uint32_t> wedge_node() const { return wedge_node_; }  ///< per wedge
  std::span<const uint32_t> wedge_parent() const { return wedge_parent_; }
  std::span<const float> normals() const { return normals_; }  ///< 3 per wedge, or empty
  std::span<const float> uv0() const { return uv0_; }
  std::span<const float> uv1() const { return uv1_; }
  std::span<const float> colors() const { return colors_; }
  std::span<const uint16_t> joints() const { return joints_; }
  std::span<const float> weights() const { return weights_; }
  std::span<const uint32_t> corners() const { return corners_; }        ///< 3 per face
  std::span<const uint32_t> face_material() const { return face_material_; }
  std::span<const uint32_t> face_death() const { return face_death_; }

 private:
  friend struct ViewAccess;
  uint32_t leaf_count_ = 0, node_count_ = 0, mesh_wedge_count_ = 0, wedge_count_ = 0;
  uint32_t face_count_ = 0, material_count_ = 0, attributes_ = 0;
  std::span<const float> positions_, error_bound_, spheres_, cones_, qslim_error_;
  std::span<const uint32_t> children_, parent_, order_, wedge_node_, wedge_parent_;
  std::span<const double> quadrics_;
  std::span<const float> normals_, uv0_, uv1_, colors_, weights_;
  std::span<const uint16_t> joints_;
  std::span<const uint32_t> corners_, face_material_, face_death_;
};

// ---------------------------------------------------------------------------------------
// Utilities
// ---------------------------------------------------------------------------------------

/// CRC-32C (Castagnoli, reflected, init and final xor ~0) of a byte range: the checksum
/// every section, chunk, the header and the section table carry. crc32c("123456789") ==
/// 0xE3069283. `seed` continues a previous result.
uint32_t crc32c(const uint8_t* data, size_t size, uint32_t seed = 0);

}  // namespace semisimp::format
