// semisimp/authoring.h — the authoring library: import and export meshes, build the
// simplification hierarchy with quadric edge collapse, extract cuts and discrete LODs,
// measure surface distance.
//
// This header is the library's reference documentation. Everything here is in
// namespace semisimp. Conventions used throughout:
//
//  * Flat arrays indexed by strong 32-bit ids (VertexId, WedgeId, FaceId, NodeId,
//    MaterialId). An id's `value` of ~0u means "none"; ids of different kinds do not
//    convert into each other, so a face index can never be used as a vertex index.
//  * A *vertex* is a welded position: input vertices with bit-equal positions become one.
//    A *wedge* (corner attribute set) is a vertex plus one distinct combination of its
//    corner attributes (normal, UVs, colour, skinning) and material. Faces index wedges.
//    A UV seam, a normal crease or a material border is therefore an edge whose two
//    sides use different wedges at one of its ends; these survive import and export.
//  * Units are the model's own; nothing is rescaled.
//  * Errors in input or arguments throw semisimp::Error, whose what() is one line naming
//    the file (or argument) and the problem. Functions are reentrant: distinct objects may
//    be used on distinct threads at once; one object is not safe to mutate concurrently.
//  * Long operations take an optional ProgressFn that reports progress in [0,1] and may
//    abort the work by returning false (the function then throws Error{kAborted}).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace semisimp {

// ---------------------------------------------------------------------------------------
// Strong ids
// ---------------------------------------------------------------------------------------

/// A 32-bit index that only compares and converts within its own kind.
template <class Tag>
struct Id {
  uint32_t value = ~0u;
  constexpr Id() = default;
  constexpr explicit Id(uint32_t v) : value(v) {}
  constexpr bool valid() const { return value != ~0u; }
  constexpr explicit operator uint32_t() const { return value; }
  friend constexpr bool operator==(Id a, Id b) { return a.value == b.value; }
  friend constexpr bool operator!=(Id a, Id b) { return a.value != b.value; }
  friend constexpr bool operator<(Id a, Id b) { return a.value < b.value; }
};
using VertexId = Id<struct VertexTag>;      ///< a welded position (a leaf of the hierarchy)
using WedgeId = Id<struct WedgeTag>;        ///< a corner attribute set of one vertex
using FaceId = Id<struct FaceTag>;          ///< a triangle
using MaterialId = Id<struct MaterialTag>;  ///< an entry of Mesh::materials
using NodeId = Id<struct NodeTag>;          ///< a node of the simplification hierarchy

// ---------------------------------------------------------------------------------------
// Errors and progress
// ---------------------------------------------------------------------------------------

enum class ErrorCode : uint32_t {
  kIo = 1,              ///< file missing, unreadable or unwritable
  kUnsupported,         ///< unknown extension or unsupported feature of a format
  kMalformed,           ///< the file does not follow its format (truncated, bad syntax)
  kInvalidData,         ///< well-formed but unusable: NaN/Inf, index out of range, no triangles
  kInvalidArgument,     ///< an argument or option out of its range
  kAborted,             ///< a ProgressFn returned false
};

/// The one exception type of the authoring library. what() is a single line of the form
/// "FILE: problem" (or "argument: problem"); code() classifies it.
class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ErrorCode code() const { return code_; }

 private:
  ErrorCode code_;
};

/// Progress observer: called with a fraction in [0,1], from the calling thread, at most a
/// few hundred times per operation. Return false to abort the operation.
using ProgressFn = std::function<bool(float fraction)>;

// ---------------------------------------------------------------------------------------
// The mesh
// ---------------------------------------------------------------------------------------

/// Which per-wedge attribute arrays a Mesh carries (bit mask).
enum Attribute : uint32_t {
  kAttrNormal = 1u << 0,   ///< normals, 3 floats per wedge
  kAttrUV0 = 1u << 1,      ///< first texture coordinates, 2 floats per wedge
  kAttrUV1 = 1u << 2,      ///< second texture coordinates, 2 floats per wedge
  kAttrColor = 1u << 3,    ///< linear RGBA colour, 4 floats per wedge
  kAttrJoints = 1u << 4,   ///< skinning joint indices, 4 uint16 per wedge
  kAttrWeights = 1u << 5,  ///< skinning weights, 4 floats per wedge
};

/// A material as far as LOD authoring needs it: enough to export it unchanged.
struct Material {
  std::string name;
  float base_color[4] = {1, 1, 1, 1};  ///< linear RGBA factor
  float metallic = 0.0f;
  float roughness = 1.0f;
  bool double_sided = false;
  /// Base-colour texture. Either a URI/path as written in the source file (relative paths
  /// are relative to the directory of Mesh::source_path), or embedded bytes.
  std::string texture_uri;
  std::vector<uint8_t> texture_data;  ///< embedded image bytes (from .glb, data URIs)
  std::string texture_mime;           ///< "image/png" or "image/jpeg" when texture_data is set
  uint32_t texture_texcoord = 0;      ///< which UV set the texture uses (0 or 1)
};

/// The in-memory mesh every importer produces and every exporter and the hierarchy
/// builder consume. Triangles only. All arrays are flat; sizes are stated per field.
struct Mesh {
  // Vertices (welded positions).
  std::vector<float> positions;  ///< 3 per vertex

  // Wedges. Attribute arrays are empty unless the bit is set in `attributes`.
  std::vector<VertexId> wedge_vertex;  ///< 1 per wedge: the vertex it belongs to
  uint32_t attributes = 0;             ///< bit mask of Attribute
  std::vector<float> normals;          ///< 3 per wedge (unit length as imported)
  std::vector<float> uv0;              ///< 2 per wedge
  std::vector<float> uv1;              ///< 2 per wedge
  std::vector<float> colors;           ///< 4 per wedge
  std::vector<uint16_t> joints;        ///< 4 per wedge
  std::vector<float> weights;          ///< 4 per wedge

  // Faces.
  std::vector<WedgeId> corners;          ///< 3 per face, counter-clockwise seen from outside
  std::vector<MaterialId> face_material;  ///< 1 per face; indexes `materials`

  std::vector<Material> materials;  ///< at least one when there are faces
  std::string source_path;          ///< the file it was imported from ("" if built in memory)

  uint32_t vertex_count() const { return uint32_t(positions.size() / 3); }
  uint32_t wedge_count() const { return uint32_t(wedge_vertex.size()); }
  uint32_t face_count() const { return uint32_t(corners.size() / 3); }
  VertexId corner_vertex(FaceId f, uint32_t k) const {
    return wedge_vertex[corners[3 * f.value + k].value];
  }
};

/// Checks the structural invariants of a Mesh (array sizes agree with the counts and
/// the attribute mask, every id is in range, every coordinate finite). Throws
/// Error{kInvalidData} naming `what` (a file name or "mesh") and the first violation.
void validate_mesh(const Mesh& mesh, const std::string& what = "mesh");

/// Topology and content figures of a mesh, as `semisimp info` prints them.
struct MeshStats {
  uint32_t vertices = 0, faces = 0, wedges = 0, materials = 0;
  uint32_t components = 0;          ///< connected components (through shared vertices)
  uint32_t boundary_edges = 0;      ///< edges with exactly one incident face
  uint32_t non_manifold_edges = 0;  ///< edges with three or more incident faces
  uint32_t seam_edges = 0;          ///< interior edges whose two sides use different wedges
  uint32_t attributes = 0;          ///< Mesh::attributes
  float bbox_min[3] = {0, 0, 0}, bbox_max[3] = {0, 0, 0};
  float diagonal() const;           ///< length of the bounding-box diagonal
};
MeshStats compute_stats(const Mesh& mesh);

// ---------------------------------------------------------------------------------------
// Import and export
// ---------------------------------------------------------------------------------------

struct ImportOptions {
  /// Drop faces with two equal vertices or zero area. Always counted in the report.
  bool drop_degenerate = true;
  /// Drop a face whose vertex set equals an earlier face's (any winding).
  bool drop_duplicates = true;
  ProgressFn progress;
};

/// What the importer did and noticed; none of it is fatal.
struct ImportReport {
  uint32_t input_vertices = 0;       ///< vertices as listed in the file, before welding
  uint32_t input_faces = 0;          ///< polygons/triangles as listed in the file
  uint32_t triangulated_polygons = 0;  ///< polygons with more than 3 sides that were fanned
  uint32_t degenerate_faces_dropped = 0;
  uint32_t duplicate_faces_dropped = 0;
  std::vector<std::string> warnings;  ///< one line each, e.g. unsupported features skipped
};

/// Reads a mesh, choosing the format by extension (case-insensitive): .obj (with .mtl),
/// .ply (ascii and binary, faces and triangle strips), .off, .stl (ascii and binary),
/// .gltf and .glb (every triangle primitive of the default scene, node transforms applied).
/// Polygons are fan-triangulated. Equal positions are welded; distinct attribute values
/// stay distinct wedges. Throws Error naming the file on any problem: missing file,
/// unknown extension, truncated or malformed data, NaN/Inf, indices out of range, no
/// triangles left.
Mesh import_mesh(const std::string& path, const ImportOptions& options = {},
                 ImportReport* report = nullptr);

struct ExportOptions {
  /// glTF only: embed textures (and, for .gltf, buffers) as data instead of referencing
  /// files. .glb always embeds buffers; textures are embedded when this is set or when the
  /// source texture file cannot be referenced from the output's directory.
  bool embed_textures = false;
  /// Write normals/UVs/colours when present (OBJ/PLY write what the format can hold).
  bool write_attributes = true;
};

/// Writes a mesh, choosing the format by extension: .obj (+ .mtl beside it when there
/// are materials), .ply (binary little-endian), .gltf, .glb. Attributes, materials and
/// textures are kept (textures referenced or embedded, never dropped). The write is
/// atomic: data goes to a temporary file in the same directory which is renamed over
/// `path` only when complete; on error nothing is left behind. Throws Error.
void export_mesh(const Mesh& mesh, const std::string& path, const ExportOptions& options = {});

/// Writes `bytes` to `path` atomically (temporary file in the same directory, then
/// rename). Throws Error{kIo} naming the path.
void write_file_atomic(const std::string& path, const void* bytes, size_t size);

/// Reads a whole file. Throws Error{kIo} naming the path when it is missing or unreadable.
std::vector<uint8_t> read_file(const std::string& path);

// ---------------------------------------------------------------------------------------
// Export details and discrete LOD chains (export*.cpp)
// ---------------------------------------------------------------------------------------
// What each format holds (export_mesh above):
//  * .obj + .mtl: positions, one UV set (uv0, else uv1), normals; one `usemtl` group per
//    material (material names made unique and whitespace-free); .mtl with Kd, d, Pm, Pr,
//    map_Kd. Colours as `v x y z r g b [a]` when each vertex's wedges share one colour;
//    no skinning. Floats are printed as the shortest decimal that reads back bit-exactly.
//  * .ply (binary little-endian): one PLY vertex per wedge (x y z, nx ny nz, s t, red green
//    blue alpha, all float32), faces `list uchar int vertex_indices` plus `int
//    material_index` when there are several materials; header comments
//    `comment material M NAME` and `comment texture M URI`. No uv1 or skinning.
//  * .gltf / .glb: everything. One primitive per material, each with only the wedges it
//    uses. UVs are written with glTF's top-left origin (v' = 1 - v; the Mesh, like OBJ
//    and PLY, has its origin at the bottom-left). Values glTF forbids are repaired as
//    little as possible: non-unit normals renormalized (zero ones become +Z), skinning
//    weights made non-negative, duplicate joints merged and the sum normalized to 1.
//    JOINTS_0/WEIGHTS_0 are written only when the mesh has both. A .gltf gets its buffer
//    in NAME.bin (or a data URI with embed_textures).
// Textures: a texture_uri is referenced relative to the output's directory (absolute in
// OBJ/PLY when no relative path exists, embedded in glTF); a URL (containing "://") is
// passed through unchanged. Embedded texture_data is embedded again in glTF (GLB buffer
// view, or data URI with embed_textures) and otherwise written beside the output as
// NAME_texM.png/.jpg (M = material index). glTF can embed only PNG and JPEG images
// (recognized by their bytes); embedding anything else throws Error{kUnsupported}.

/// Writes a discrete LOD chain as one glTF 2.0 file (.gltf or .glb) using the MSFT_lod
/// extension: node 0 (the only node of the scene) holds lods[0] and
/// `extensions.MSFT_lod.ids` lists the nodes holding lods[1], lods[2], ...;
/// `extras.MSFT_screencoverage` on node 0 holds `screen_coverage` — for each LOD the
/// smallest fraction of the screen's area the object must cover for that LOD to be shown
/// (below the last value nothing is drawn). A single LOD is written as a plain mesh with
/// the extras and no MSFT_lod extension. Each LOD is its own glTF mesh; all LODs share
/// lods[0]'s materials and textures, so every LOD must have the same number of materials
/// (face_material indexes that shared list). Same format rules and atomicity as
/// export_mesh. Throws Error{kUnsupported} for another extension, Error{kInvalidArgument}
/// when lods is empty, screen_coverage.size() != lods.size(), the thresholds are not
/// finite, >= 0 and strictly decreasing, or the material counts differ, Error{kInvalidData}
/// for a structurally broken mesh, Error{kIo} when a file cannot be written.
void export_lod_chain(const std::vector<Mesh>& lods, const std::vector<float>& screen_coverage,
                      const std::string& path, const ExportOptions& options = {});

// ---------------------------------------------------------------------------------------
// The .lodh file (lodh_io.cpp): the mesh and its whole hierarchy, see docs/format.md
// ---------------------------------------------------------------------------------------

struct Hierarchy;  // below
namespace format {
struct Asset;  // semisimp/format.h
}

struct LodhWriteOptions {
  /// Packed (zstd, coarse end first, quantized unless `exact`) or flat (exact raw arrays,
  /// usable in place from a memory map).
  bool flat = false;
  /// Packed only: store every float exactly instead of quantizing.
  bool exact = false;
  /// Packed + quantized: bits per axis of positions on the bounding box, in [8, 24].
  uint32_t position_bits = 16;
  /// Also store the per-node quadrics (needed by geometric editing; recomputable).
  bool store_quadrics = false;
  std::string build_options_json;  ///< recorded in the file's metadata
  std::string journal_json;        ///< the edit journal, empty for none
  /// Let the writer renumber vertices, nodes, wedges and faces in streaming order
  /// (format::EncodeOptions::renumber): a much smaller, faster-loading packed file whose
  /// mesh and hierarchy are the same up to that permutation of ids. Refused with a journal.
  bool renumber = false;
  /// Format 3.0 "compact" (format::EncodeOptions::compact): streaming ids plus range-coded
  /// positions, tree, error bounds and faces; the smallest file, slower to decode, and
  /// smallest of all for hierarchies built with Placement::kEndpoint. Packed and quantized
  /// only (not with `flat` or `exact`); refused with a journal.
  bool compact = false;
  /// Packed + quantized: mantissa bits kept of error bounds, radii and quadric errors, in
  /// [4, 23] (rounded up, so bounds stay conservative; relative excess < 2^-bits).
  uint32_t error_mantissa_bits = 8;
};

/// Writes `mesh` (the hierarchy's source) and `hierarchy` to `path` as .lodh, atomically.
/// Throws Error{kInvalidData} when the pair is inconsistent, Error{kIo} on write failure.
void write_lodh(const std::string& path, const Mesh& mesh, const Hierarchy& hierarchy,
                const LodhWriteOptions& options = {});

/// Reads a .lodh file: fills `mesh` (the original mesh, source_path = `path`) and
/// `hierarchy` (quadrics empty unless stored; faces_removed recomputed). The decoder
/// refuses any corrupt, truncated or hostile file; the error names the file and the
/// section/offset. `journal_json`, when not null, receives the stored edit journal.
void read_lodh(const std::string& path, Mesh& mesh, Hierarchy& hierarchy,
               std::string* journal_json = nullptr);

/// The format library's in-memory form of `mesh` + `hierarchy`, exactly what write_lodh
/// encodes (the same arrays relabelled; quadrics only with options.store_quadrics). For
/// tools that inspect or vary what goes into a file (bench/bench_format.cpp).
void make_lodh_asset(const Mesh& mesh, const Hierarchy& hierarchy, const LodhWriteOptions& options,
                     format::Asset* out);

/// True when `path` ends in .lodh (case-insensitive).
bool is_lodh_path(const std::string& path);

// ---------------------------------------------------------------------------------------
// Surface distance (measure.cpp)
// ---------------------------------------------------------------------------------------

struct MeasureOptions {
  /// Samples per mesh, spread uniformly by area (plus every vertex). 0 picks a count from
  /// the face count (about 10 per face, between 100k and 2M).
  uint32_t samples = 0;
  uint32_t seed = 1;  ///< sampling is deterministic for a given seed
  ProgressFn progress;
};

/// Metro-style distances between two surfaces. One-sided figures go from the samples of
/// one mesh to the closest point of the other (Embree point queries); the symmetric ones
/// take the larger (Hausdorff) or pool both sample sets (mean, RMS).
struct SurfaceDistance {
  double hausdorff = 0, mean = 0, rms = 0;  ///< symmetric, model units
  double a_to_b_max = 0, b_to_a_max = 0;    ///< one-sided maxima
  double a_to_b_mean = 0, b_to_a_mean = 0;
  double diagonal = 0;                      ///< bounding-box diagonal of A (for relative figures)
  uint32_t samples_a = 0, samples_b = 0;
};
SurfaceDistance measure_distance(const Mesh& a, const Mesh& b, const MeasureOptions& options = {});

// ---------------------------------------------------------------------------------------
// Simplification hierarchy (simplify_*.cpp, hierarchy*.cpp)
// ---------------------------------------------------------------------------------------
// The builder runs greedy quadric edge collapse (Garland & Heckbert 1997, with Hoppe 1999
// attribute quadrics) to completion and records every collapse: the result is the
// simplification hierarchy of Li & Watson §5.1, a binary forest with one root per
// connected component, plus the automatic order list. See docs/hierarchy.md for the
// arrays, the wedge hierarchy, face death and the error bound.

/// Options of build_hierarchy. The defaults suit models with or without attributes.
/// Attribute weights say how much one unit of attribute difference costs, measured as a
/// displacement of that fraction of the model's bounding-box diagonal: with uv_weight 0.5,
/// moving a UV by 0.01 costs as much as moving the surface by 0.5% of the diagonal. A
/// weight of 0 ignores the attribute in the cost (interior wedges still get values).
/// Where a collapse puts its new node (BuildOptions::placement).
enum class Placement : uint32_t {
  kOptimal,   ///< the quadric's minimiser (Garland & Heckbert 1997 §4), or an endpoint when that is as good
  kEndpoint,  ///< a half-edge collapse: the endpoint with the smaller quadric error, never a new point
};

struct BuildOptions {
  /// Per unit of normal difference (unit vectors); >= 0. Small by default: normals mostly
  /// follow the geometry, and creases are kept by the wedge rules, not by this weight.
  float normal_weight = 0.002f;
  float uv_weight = 0.5f;       ///< per unit of uv0 and uv1 difference; >= 0
  float color_weight = 0.1f;    ///< per unit of RGBA difference (0..1 channels); >= 0
  /// Weight of the planes through each boundary edge (and non-manifold edge), perpendicular
  /// to its faces (Garland & Heckbert 1997 §6.2), relative to the area weight of a face: a
  /// plane gets boundary_weight × edge length². Large values pin the outline. >= 0.
  float boundary_weight = 2.0f;
  /// The same for seam edges: interior edges whose two sides differ at an endpoint in UVs,
  /// colour or skinning, or whose faces have different materials. Holds the seam's geometry
  /// so texture charts keep their outline. Creases in normals alone get no planes (the face
  /// planes on both sides hold them). >= 0.
  float seam_weight = 1.0f;
  /// Veto a collapse that would turn a surviving face's normal by more than acos(flip_min_dot)
  /// or make it degenerate (Garland & Heckbert 1997 §7 "mesh inversion").
  bool prevent_flips = true;
  /// In [-1, 1). 0.74 rejects turns beyond about 42°: on the bundled models it measures lower
  /// error at 1% of the faces than looser settings, and the runtime's fold-over check refuses
  /// fewer of its splits, so view-dependent cuts come closer to their screen-error target
  /// (0.2, about 78°, until session 4; bench/RESULTS.md).
  float flip_min_dot = 0.74f;
  /// Veto a collapse whose node would have more than this many neighbours (0: no limit).
  /// Keeps fans from forming around one node, at some cost in error.
  uint32_t max_valence = 0;
  /// Partitions (Li & Watson §5.4): empty, or one label per mesh vertex (partition_vertices
  /// makes them). A collapse joining two different labels is vetoed until nothing else can
  /// be collapsed anywhere (every other veto lifted), so each connected piece of a partition
  /// simplifies to one node before it merges with its neighbours, and until then no face of
  /// any cut has corners in two partitions unless it had them in the input.
  std::vector<uint32_t> partition;
  /// Seeded geometric quadrics: empty, or 10 doubles per mesh vertex in the layout of
  /// Hierarchy::quadric (model coordinates), used as the vertices' geometric quadrics in
  /// place of their face planes and boundary/seam planes (attribute terms still come from
  /// the faces). rebuild_above_cut passes the cut nodes' own quadrics, so the costs and
  /// placements above the cut continue the original build instead of restarting.
  std::vector<double> vertex_quadrics;
  /// Called with the fraction of collapses done; return false to abort (Error{kAborted}).
  ProgressFn progress;
  /// kEndpoint makes every node's position a copy of one child's (a half-edge collapse;
  /// the cost and every veto are evaluated at that point), so a compact .lodh
  /// (LodhWriteOptions / format::EncodeOptions::compact) stores one flag per collapse
  /// instead of a position: about 30 bits per vertex less at 16-bit positions, at a cost
  /// in simplification error that bench_simplify reports. Interior wedge attributes are
  /// still fitted by the attribute quadric at that position. Default kOptimal.
  Placement placement = Placement::kOptimal;
};

/// What partition_vertices groups by.
enum class PartitionBy : uint32_t {
  kMaterial,  ///< the material of the vertex's faces
  kUVChart,   ///< the UV chart: faces joined across edges whose two sides share wedges
  kSkin,      ///< the dominant joint: largest total skinning weight over the vertex's wedges
};

/// One partition label per mesh vertex, for BuildOptions::partition. A vertex on a border between partitions (faces of
/// two materials or charts around it) takes the lowest of their labels, so borders belong
/// to one side and no collapse crosses them. Vertices of no face get label 0. kSkin needs
/// kAttrJoints and kAttrWeights (Error{kInvalidArgument} otherwise).
std::vector<uint32_t> partition_vertices(const Mesh& mesh, PartitionBy by);

/// The simplification hierarchy and its automatic order list, as flat arrays.
///
/// Nodes: ids [0, leaf_count) are the leaves, one per Mesh vertex (NodeId(v) is
/// VertexId(v)); interior nodes follow in the order the builder created them, so a parent's
/// id is always greater than its children's. Wedges mirror nodes: ids [0, leaf_wedge_count)
/// are the Mesh's wedges, interior wedges follow, a wedge's parent id is greater than its own.
/// A collapse (a, b) -> p gives p one wedge per group of a's and b's wedges that met in a
/// face removed by the collapse (union-find); a group none of whose wedges is still used by
/// a surviving face is *retired* instead (wedge_parent invalid): above that node, faces that
/// reach it in some other cut keep its attributes. Wedges join only when they met in a
/// removed face, so a wedge never spans two charts (no face of any cut mixes charts or
/// materials); joining two wedges of one node, which glues the two sides of a seam, happens
/// only when nothing else can be collapsed.
///
/// Per node, sizes per element: children 2 (invalid for leaves), parent 1 (invalid for
/// roots), position 3, quadric 10, qslim_error, error_bound, sphere 4, cone 4,
/// faces_removed 1. Per wedge: wedge_node, wedge_parent, and the attribute arrays of the
/// mask `attributes` with the Mesh's layout. Per original face: face_death.
///
/// Immutable once built except through the editing functions; safe to read from many
/// threads at once.
struct Hierarchy {
  uint32_t leaf_count = 0;        ///< = mesh.vertex_count()
  uint32_t leaf_wedge_count = 0;  ///< = mesh.wedge_count()
  uint32_t face_count = 0;        ///< = mesh.face_count()
  uint32_t attributes = 0;        ///< = mesh.attributes

  std::vector<NodeId> children;  ///< 2 per node
  std::vector<NodeId> parent;    ///< 1 per node
  std::vector<float> position;   ///< 3 per node, model units
  /// 10 per node: the geometric quadric (face planes and boundary/seam constraint planes of
  /// the node's leaves; no attribute terms) as a00 a01 a02 a11 a12 a22 b0 b1 b2 c in model
  /// coordinates; Q(x) = xᵀAx + 2bᵀx + c, in area × length². May be empty in a hierarchy
  /// read from a file stored without quadrics.
  std::vector<double> quadric;
  /// The cost that ordered the collapse creating the node (geometric plus weighted
  /// attribute quadric error at `position`, area × length²); 0 for leaves. Not monotone.
  std::vector<float> qslim_error;
  /// Conservative, monotone (a parent's is >= its children's) bound on how far any leaf
  /// below the node is from the node's position: under any cut, a point of an original face
  /// moves by at most the largest error_bound among the cut nodes of the face's three
  /// corners (model units). See docs/hierarchy.md.
  std::vector<float> error_bound;
  /// 4 per node: centre and radius of a sphere holding the node's leaves and the positions
  /// of every node of its subtree (so the position of any cut node below it).
  std::vector<float> sphere;
  /// 4 per node: unit axis and cos(half-angle) of a cone holding the unit normals of the
  /// original faces around the node's leaves; cos = -1 means "no culling" (all directions);
  /// a node whose leaves have no faces gets axis (0, 0, 1), cos 1.
  std::vector<float> cone;
  std::vector<uint32_t> faces_removed;  ///< per node: faces whose death is that node

  /// Per original face: the node whose collapse removes it (the lowest of the pairwise
  /// lowest common ancestors of its corners' leaves). A face is in a cut exactly when its
  /// death node is not applied. A face whose corners repeat a vertex dies at that leaf and
  /// is in no cut; invalid only when its corners lie in different trees (never, once built).
  std::vector<NodeId> face_death;

  std::vector<NodeId> wedge_node;     ///< per wedge: its node
  std::vector<WedgeId> wedge_parent;  ///< per wedge: the wedge of parent(node) it joins, or invalid
  std::vector<float> normals;         ///< 3 per wedge when kAttrNormal (unit length)
  std::vector<float> uv0;             ///< 2 per wedge when kAttrUV0
  std::vector<float> uv1;             ///< 2 per wedge when kAttrUV1
  std::vector<float> colors;          ///< 4 per wedge when kAttrColor
  std::vector<uint16_t> joints;       ///< 4 per wedge when kAttrJoints
  std::vector<float> weights;         ///< 4 per wedge when kAttrWeights

  /// The automatic order list: every interior node once, children before parents.
  std::vector<NodeId> order;
  /// The automatic (build) order: the order the builders collapsed the interior nodes in,
  /// which automatic_order() returns, edit journals replay from and tools call
  /// "automatic". Empty — what build_hierarchy leaves — means the interior nodes in id
  /// order. Every renumbering that moves interior ids (renumber_depth_first's post-order,
  /// streaming ids on .lodh read) makes it explicit and maps it, and clears it again when
  /// it becomes the id order. After a segment or partition (rebuild_above_cut) it is the
  /// kept nodes in their build order, then the rebuild's collapses in the order the
  /// rebuild made them: the hierarchy's own builds, not the order of an earlier hierarchy
  /// (whose journal replays only on that hierarchy). Otherwise, like `order`, every
  /// interior node once, children first (check_build_order). Stored in .lodh files.
  std::vector<NodeId> build_order;

  uint32_t node_count() const { return uint32_t(parent.size()); }
  uint32_t interior_count() const { return node_count() - leaf_count; }
  uint32_t wedge_count() const { return uint32_t(wedge_node.size()); }
  bool is_leaf(NodeId n) const { return n.value < leaf_count; }
};

/// Builds the hierarchy of `mesh` (validated first) by greedy quadric edge collapse run to
/// completion: every connected component ends as one root (an isolated vertex is a leaf
/// that is its own root). Collapse legality, in order of precedence: a collapse that joins
/// two wedges of one node (crossing a seam), breaks the link condition (would pinch the
/// surface or its boundary), flips a face or exceeds max_valence is vetoed; when no legal
/// collapse is left anywhere the vetoes are lifted one class at a time, flips first and
/// seams last, for as long as needed. Deterministic: the same input and options give the
/// same hierarchy. Single-threaded. Throws Error{kInvalidData} for a broken mesh,
/// Error{kInvalidArgument} for an option out of range, Error{kAborted} from progress.
Hierarchy build_hierarchy(const Mesh& mesh, const BuildOptions& options = {});

/// Recomputes error_bound, sphere and cone of every node from the positions, children and
/// the original faces of `mesh` (the builder calls it; editing calls it after moving
/// nodes). O(nodes + faces).
void compute_bounds(Hierarchy& h, const Mesh& mesh);

/// Checks that `order` is an order list of `h`: every interior node exactly once, each
/// after both of its children. Returns "" when it is, else a one-line description of the
/// first violation ("order[12]: node 40 before its child 37").
std::string check_order(const Hierarchy& h, const std::vector<NodeId>& order);

/// Checks the structural invariants of a hierarchy (array sizes, ids in range, parent and
/// children agree, parents after children, wedges follow their nodes, h.order valid). For
/// decoded or edited hierarchies. Returns "" or the first violation.
std::string check_hierarchy(const Hierarchy& h);

/// Face count at every LOD position of `order`: element k is the number of faces in the
/// cut after the first k collapses (size order.size() + 1, non-increasing).
std::vector<uint32_t> face_counts(const Hierarchy& h, const std::vector<NodeId>& order);

/// The smallest LOD position of h.order whose face count is <= target_faces
/// (h.order.size() if none is).
uint32_t position_for_face_count(const Hierarchy& h, uint32_t target_faces);

/// The largest LOD position k of h.order such that each of the first k collapses has
/// error_bound <= max_error (the order need not be sorted by error: this is the longest
/// such prefix).
uint32_t position_for_error(const Hierarchy& h, float max_error);

/// Which nodes are applied: one byte per node, 1 when the collapse creating it is performed.
/// Leaves count as applied whatever their byte says. A cut is valid when it is downward
/// closed; the cut nodes are the applied nodes whose parent is not applied.
using AppliedSet = std::vector<uint8_t>;

/// The applied set of LOD position k of `order` (k <= order.size()).
AppliedSet applied_at_position(const Hierarchy& h, const std::vector<NodeId>& order, uint32_t k);

/// Returns "" when `applied` has one byte per node and is downward closed, else the first
/// violation ("node 40 applied but its child 37 is not").
std::string check_cut(const Hierarchy& h, const AppliedSet& applied);

/// The cut of at most `max_faces` faces found top-down from the roots by splitting, while
/// one fits, the front node of largest qslim_error (hierarchy_best_cut.cpp). Ignores the order
/// list: it stops only when no split of its front fits, so it lands on or just under the
/// budget where an order-list prefix may jump past it (suzanne: 11 → 9 faces), and on an
/// automatically built hierarchy it measures better at small face counts (bench/RESULTS.md).
/// An edited order list is the author's: tools follow LOD positions for edited hierarchies.
/// Valid cut (downward closed); O(nodes + s log s) for s splits.
AppliedSet cut_for_face_budget(const Hierarchy& h, uint32_t max_faces);

/// The coarsest cut whose every cut node has error_bound <= max_error (applied exactly when
/// the node's bound is <= max_error; valid because bounds are monotone). Never more faces than
/// the cut at position_for_error. O(nodes).
AppliedSet cut_for_error(const Hierarchy& h, float max_error);

/// Where each element of an extracted mesh came from.
struct CutMapping {
  std::vector<NodeId> vertex_node;   ///< per output vertex: its cut node
  std::vector<WedgeId> wedge_source;  ///< per output wedge: its hierarchy wedge
  std::vector<FaceId> face_source;   ///< per output face: the original face
};

/// The mesh of a cut: one vertex per cut node used by a surviving face, one wedge per
/// hierarchy wedge reached from a surviving face's corners, faces in original order with
/// their materials; materials and source_path copied from `source` (the mesh the hierarchy
/// was built from). Throws Error{kInvalidArgument} when `applied` is not a valid cut or
/// `source` does not match `h`. O(nodes + wedges + faces).
Mesh extract_cut(const Hierarchy& h, const Mesh& source, const AppliedSet& applied,
                 CutMapping* mapping = nullptr);

/// extract_cut at LOD position k of h.order (k clamped to the order's length).
Mesh extract_cut_at_position(const Hierarchy& h, const Mesh& source, uint32_t k,
                             CutMapping* mapping = nullptr);

/// Options of renumber_depth_first.
struct DepthFirstOptions {
  /// Interior nodes numbered in the depth-first walk's post-order, so every subtree's
  /// interior nodes are one id range ending at its root (what the runtime's fly-through
  /// measured fastest; bench/RESULTS.md). false keeps their relative build order (ids of
  /// interior nodes unchanged). Either way automatic_order(h) is still the build order:
  /// post-order ids record it in Hierarchy::build_order.
  bool interior_post_order = true;
};

/// Old id → new id of each node, wedge and face (renumber_depth_first).
struct IdRenumbering {
  std::vector<uint32_t> node, wedge, face;
};

/// Renumbers a mesh and its hierarchy in depth-first memory order (hierarchy_renumber.cpp):
/// leaves (= mesh vertices) in the order a depth-first walk from the roots (child 0 first;
/// trees by their smallest old leaf) meets them, interior nodes in the walk's post-order
/// (see DepthFirstOptions), wedges by their new node, faces by their new death node (ties
/// by old id). Every subtree's leaves, wedges and faces are then contiguous, which is what
/// a view-dependent runtime touches together. The result is the same mesh and hierarchy up
/// to the permutation: the same cuts, order list and build order (remapped), positions and
/// bounds; parents stay above children; check_hierarchy passes. Renumbering twice is the identity the
/// second time. `map` (when not null) receives the permutation, e.g. to remap per-vertex
/// partition labels or ids kept elsewhere (an edit journal names node ids: renumber before
/// editing, not after). Throws Error{kInvalidData} when the hierarchy fails check_hierarchy
/// or `mesh` is not its source. O(nodes + wedges + faces).
void renumber_depth_first(Mesh& mesh, Hierarchy& h, const DepthFirstOptions& options = {},
                          IdRenumbering* map = nullptr);


// ---------------------------------------------------------------------------------------
// Hierarchy manipulation (hierarchy_graft.cpp), Li & Watson §5.4 — in progress
// ---------------------------------------------------------------------------------------

/// The hierarchy above a cut built again: the cut at LOD position `position` of h.order is
/// extracted, simplified to completion by build_hierarchy(options), and the result grafted
/// onto the applied part of h. The nodes at or below the cut keep their values (ids
/// renumbered: leaves keep theirs, applied interior nodes are compacted in id order), the
/// nodes above the cut are replaced, and the order list is h.order's first `position`
/// entries followed by the new collapses; positions up to `position` give the same cuts.
/// The build order (Hierarchy::build_order) becomes h's restricted to the kept nodes, then
/// the new collapses (empty again when that is the id order, as it is for an h without one).
/// `node_map` (when not null) receives, per node of h, its id in the result, or invalid
/// for a replaced node. `options.partition`, when not empty, holds one label per node of
/// h (only the cut nodes' labels matter): the cut is then simplified partition by
/// partition before the partitions merge (segmented resimplification). When h has
/// quadrics, each cut node's own geometric quadric seeds the sub-build (the queue is that
/// of the original build at the cut: costs and placements continue it; attribute terms
/// restart from the cut's faces); without them the cut's face planes are used.
/// options.vertex_quadrics is ignored. Kept nodes keep their bounds; the new nodes' follow
/// from their children's stored ones (conservative and monotone, at most slightly looser
/// than compute_bounds would give). O(model) copying plus the build of the cut.
Hierarchy rebuild_above_cut(const Hierarchy& h, const Mesh& mesh, uint32_t position, const BuildOptions& options = {},
                            std::vector<NodeId>* node_map = nullptr);

// ---------------------------------------------------------------------------------------
// Edit sessions: order manipulation (edit_*.cpp), Li & Watson §5.2
// ---------------------------------------------------------------------------------------
// An EditSession owns a mesh, its hierarchy (whose `order` is the session's current order
// list), a LOD position, an undo/redo history and the journal. Every edit is a permutation
// of one window of the order list that keeps the partial order (each node after both of
// its children), so face counts change only inside the window; an edit costs O(window +
// selection), never O(model). Positions follow the vocabulary: LOD position k applies the
// first k collapses, order[k-1] is the last applied one. docs/edit-script.md describes the
// script and journal format; the same JSON is what `semisimp edit --script` reads, what
// journal_json() writes and what a .lodh file stores.

/// A place on the LOD axis as a user or an edit script names it: a LOD position of the
/// session's current order, or a face count.
struct LodTarget {
  enum Kind : uint32_t { kPosition, kFaces };
  Kind kind = kPosition;
  uint32_t value = 0;
  static LodTarget position(uint32_t k) { return {kPosition, k}; }
  static LodTarget faces(uint32_t n) { return {kFaces, n}; }
};

/// What a region (sphere, box, material) selects among the nodes of the current cut,
/// matching the paper's "a single vertex, a series of edges, or a patch".
enum class SelectMode : uint32_t {
  kVertices,  ///< cut nodes whose position lies in the region
  kEdges,     ///< both ends of every edge of the cut whose two end positions lie in the region
  kPatches,   ///< cut nodes whose patch has an original vertex (leaf) in the region
};

/// How a vertex move spreads (Li & Watson §5.3).
struct MoveOptions {
  /// Neighbour propagation: cut nodes i edges away from the moved node in the current cut
  /// (0 < i < radius) move by B(i/radius)·δ. 0 or 1 moves the node alone.
  uint32_t radius = 0;
  /// B is the cubic Bézier with control values 1, falloff[0], falloff[1], 0 over [0, 1]:
  /// B(0) = 1, B(1) = 0. The default {1, 0} is a smooth ease-out; {2/3, 1/3} is linear.
  float falloff[2] = {1.0f, 0.0f};
  /// Ancestor propagation: each moved node's quadric is redefined from the planes of its
  /// faces in the current cut, each ancestor's is summed again from its children and its
  /// position re-minimized (the builder's placement), up to the root.
  bool ancestors = true;
  enum class Descendants : uint32_t {
    kNone,        ///< descendants stay
    kDirect,      ///< descendants follow the moved node's local frame rigidly (detail vectors)
    kAttenuated,  ///< the direct motion scaled by t = sqrt(ε_c / ε_m); leaves stay
  };
  Descendants descendants = Descendants::kNone;
};

/// An edit that a later segment made obsolete (EditSession::segment): its effect lay wholly
/// in the part of the hierarchy the segment rebuilt.
struct ObsoleteEdit {
  std::string edit_json;  ///< the edit's journal record (one edit-script entry, JSON)
  std::string reason;     ///< one line: what the edit changed and which cut replaced it
};

/// An edit session: order manipulation (§5.2) and geometric manipulation (§5.3) of one
/// hierarchy, with undo/redo and the journal. Not copyable; movable. Not thread-safe.
class EditSession {
 public:
  /// Takes the mesh and its hierarchy (h.order is the starting order, which may already be
  /// edited). `prior_journal_json` is the journal of the edits that produced h.order (as
  /// stored in a .lodh), kept at the head of journal_json(); those edits cannot be undone.
  /// The position starts at 0 (all leaves). Throws Error{kInvalidData} when the pair is
  /// inconsistent or the prior journal is not an edit script.
  EditSession(Mesh mesh, Hierarchy hierarchy, const std::string& prior_journal_json = "");
  ~EditSession();
  EditSession(EditSession&&) noexcept;
  EditSession& operator=(EditSession&&) noexcept;

  const Mesh& mesh() const;
  /// The hierarchy; hierarchy().order is the current order list.
  const Hierarchy& hierarchy() const;

  // --- LOD positions -------------------------------------------------------------------
  uint32_t position() const;
  uint32_t max_position() const;                ///< = order size
  void set_position(uint32_t k);                ///< clamped to [0, max_position()]; not an edit
  uint32_t face_count() const;                  ///< faces of the cut at position()
  uint32_t face_count_at(uint32_t k) const;     ///< O(1): kept up to date by every edit
  /// The LOD position a target names: a position as is (clamped), a face count as the
  /// smallest position whose cut has at most that many faces (max_position() if none).
  uint32_t resolve(LodTarget target) const;
  /// The index of interior node n in the order list (O(1)); ~0u for leaves.
  uint32_t order_index(NodeId n) const;
  bool is_applied(NodeId n) const;     ///< leaves always; interior: order_index < position()
  bool is_cut_node(NodeId n) const;    ///< applied, and its parent (if any) is not
  NodeId cut_node_of(VertexId leaf) const;  ///< the cut node whose patch holds the leaf
  std::vector<NodeId> cut_nodes() const;    ///< ascending ids, O(nodes)
  AppliedSet applied() const;               ///< for extract_cut, O(nodes)

  // --- Selection (of cut nodes at position(); results ascending, without repeats) ------
  /// Checks that every node is a cut node; throws Error{kInvalidArgument} naming the first
  /// that is not.
  std::vector<NodeId> select_nodes(const std::vector<NodeId>& nodes) const;
  /// The cut nodes holding these original vertices.
  std::vector<NodeId> select_vertices(const std::vector<VertexId>& leaves) const;
  /// Both ends of each given edge, which must be edges of the current cut (a face of the
  /// cut has both ends as corners); throws Error{kInvalidArgument} otherwise.
  std::vector<NodeId> select_edges(const std::vector<std::pair<NodeId, NodeId>>& edges) const;
  std::vector<NodeId> select_sphere(const float center[3], float radius, SelectMode mode) const;
  std::vector<NodeId> select_box(const float lo[3], const float hi[3], SelectMode mode) const;
  /// Cut nodes at corners of faces of material m: faces of the current cut for kVertices and
  /// kEdges, original faces (patches) for kPatches.
  std::vector<NodeId> select_material(MaterialId m, SelectMode mode) const;

  // --- Edits (each undoable and journaled; each throws Error{kInvalidArgument} naming the
  // --- offending node or target and leaves the session unchanged) -----------------------
  /// Li & Watson §5.2 reordering of interior node n to order index `index`. Later (refining
  /// reordering): n lands at `index` and its ancestors met on the way move right after it,
  /// in their order. Earlier (simplifying reordering): n lands at `index` and its
  /// descendants met on the way move right before it. Other entries keep their relative
  /// order. Returns n's new index (clamped when the list ends first). The position stays.
  uint32_t reorder(NodeId n, uint32_t index);
  /// Local refinement at position(): each given cut node (interior) is replaced in the
  /// cut by its children. Its collapse moves to the end of the applied prefix and the
  /// position drops by one per node, so the rest of the cut stays as it is. Leaves (which
  /// have no children) are skipped; with nothing left to refine nothing happens.
  void refine_locally(const std::vector<NodeId>& cut_nodes);
  /// Local simplification at position(): each given cut node is replaced by its parent.
  /// The parents' collapses, and those of any of their descendants not yet applied (the
  /// unselected siblings' subtrees), move to the start of the unapplied suffix, in their
  /// order; the position grows by their number. Roots are skipped.
  void simplify_locally(const std::vector<NodeId>& cut_nodes);
  /// Feature preservation: `nodes`, cut nodes at position `at`, stay visible down to
  /// `to` (coarser than `at`). From `at` on, collapses are applied in order except the
  /// ancestors of `nodes`, which are deferred, until the cut has at most to's face count
  /// (to's face count in the order before the edit when `to` is a position). The deferred
  /// ancestors follow, then the rest. The position becomes the new cut's.
  void preserve(const std::vector<NodeId>& nodes, uint32_t at, LodTarget to);
  /// Feature elimination: `nodes`, cut nodes at position `at`, become visible up to `to`
  /// (finer than `at`). Going back from `at`, collapses are un-applied in reverse order
  /// except the descendants of `nodes`, which stay applied, until the cut has at least
  /// to's face count. The position becomes the new cut's.
  void eliminate(const std::vector<NodeId>& nodes, uint32_t at, LodTarget to);

  /// Geometric manipulation (Li & Watson §5.3) at position(): cut node `node` moves by
  /// `delta` (model units) and the change spreads as `options` say. Positions of the moved
  /// nodes, of their descendants and ancestors and of the mesh's vertices (when leaves
  /// move) change; the order list does not. Error bounds, spheres and cones of the moved
  /// nodes, of their ancestors and of the leaves around moved leaves are updated at once
  /// (O(moved + ancestors), never O(model); interior bounds from the children's stored
  /// ones: conservative, possibly a little looser than compute_bounds). Undoable (bounds
  /// restored bit for bit) and journaled (op "move").
  void move(NodeId node, const float delta[3], const MoveOptions& options = {});
  /// What move(node, delta, options) would do, without doing it: `nodes` receives the
  /// nodes whose positions it would change (ascending) and `positions` their new positions
  /// (3 floats each). The session is left bit for bit as it was (no journal, no history);
  /// for an editor's drag preview, followed by one move() when the drag ends. Same
  /// arguments, errors and cost as move() (without the bounds update). Not thread-safe:
  /// the session's positions change during the call.
  void preview_move(NodeId node, const float delta[3], const MoveOptions& options, std::vector<NodeId>* nodes,
                    std::vector<float>* positions);
  /// Builds now what the first move() builds (the vertex → face lists, O(faces); the
  /// quadrics when the hierarchy has none), so that the first move stays interactive on a
  /// big model. Optional; idempotent.
  void prepare_moves();
  /// The nodes whose positions the last move(), or the last undo() or redo() of a move,
  /// changed (ascending ids; empty after an order edit or the undo/redo of one). An editor
  /// shows these at once (runtime position overrides) instead of reloading. Valid until the
  /// next call that changes the session.
  const std::vector<NodeId>& last_moved_nodes() const;

  /// Hierarchy manipulation (Li & Watson §5.4): the selected cut nodes at position() form a
  /// patch that is simplified on its own, to one node where the patch is connected, before
  /// it merges with the rest. Patch nodes on the patch's border (sharing a cut face with an
  /// unselected node) go to the surround. The hierarchy above the cut is rebuilt with
  /// default BuildOptions (rebuild_above_cut), seeded with the cut nodes' own quadrics (when
  /// the hierarchy has none, the face planes of their leaves), and node ids change (the
  /// cut's nodes keep their relative order); earlier journal entries keep the ids they had.
  /// Undoable. Throws Error{kInvalidArgument} when no patch node is left off the border.
  ///
  /// Returns the edits the segment made obsolete: edits since the previous segment (or the
  /// session's start) that changed only what the rebuild replaced — order edits whose window
  /// lies wholly above the cut, moves that changed only nodes above it — and whose effect no
  /// kept later edit read. They leave the journal's edits for its "obsolete" list (with the
  /// reason); replaying the journal gives the same hierarchy without them. Undoing the
  /// segment puts them back.
  std::vector<ObsoleteEdit> segment(const std::vector<NodeId>& patch);
  /// Partitions beyond the paper (issue 8): the hierarchy above the cut at position() is
  /// rebuilt as by segment, with every cut node labelled by partition_vertices(mesh(), by)
  /// (the label most of its leaves carry; the lowest on a tie), so each connected region of
  /// one label — material, UV chart, dominant skinning joint — simplifies to one node before
  /// it merges with its neighbours, and until regions merge no cut has a face joining two
  /// labels unless that face's corners already carried two at position(). Undoable,
  /// journaled (op "partition"); returns the edits it made obsolete, as segment does.
  /// Throws Error{kInvalidArgument} for kSkin on a mesh without joints and weights.
  std::vector<ObsoleteEdit> partition(PartitionBy by);
  /// The journal's obsolete edits: the prior journal's, then this session's, oldest first.
  std::vector<ObsoleteEdit> obsolete_edits() const;

  // --- History -------------------------------------------------------------------------
  bool undo();  ///< false when nothing to undo; restores order and position exactly
  bool redo();  ///< false when nothing to redo
  size_t undo_depth() const;
  size_t redo_depth() const;

  /// The journal: the prior journal's edits then this session's (undone ones excluded),
  /// as an edit script (docs/edit-script.md) with every selection resolved to node ids and
  /// every target to a face count or index, so that replaying it on the same hierarchy
  /// with the order it started from gives the same order list bit for bit.
  std::string journal_json() const;
  /// Applies an edit script (docs/edit-script.md). Each edit is applied, journaled and
  /// undoable on its own. Throws Error naming `what` and the edit ("EDITS.json: edits[3]:
  /// select: node 17 is not in the cut at position 120"): kMalformed for text that is not
  /// JSON, kUnsupported for a newer script version, kInvalidData for anything else wrong in
  /// the script. Edits before the bad one stay applied (undo them to roll back).
  void apply_script(const std::string& json_text, const std::string& what = "edit script");

  /// Verifies the session's invariants (the order list keeps the partial order, indices
  /// and face counts agree with it). "" when they hold, else the first violation. Debug
  /// builds run it after every edit and abort on a violation.
  std::string check() const;

  struct Impl;  ///< the session's state (internal; authoring/src/edit_internal.h)

 private:
  std::unique_ptr<Impl> impl_;
};

/// The automatic order list of a built hierarchy: Hierarchy::build_order when set, else its
/// interior nodes in id order — the order the builder collapsed them either way, whatever
/// the ids. Replaying a journal starts from this order; `semisimp info` calls an order list
/// equal to it "automatic". O(interior nodes).
std::vector<NodeId> automatic_order(const Hierarchy& h);

/// Checks Hierarchy::build_order: "" when it is empty or an order list of h (every interior
/// node once, each after both of its children), else a one-line description of the first
/// violation ("build_order: order[3]: node 40 before its child 37"). EditSession and
/// read_lodh refuse a hierarchy that fails it, .lodh encoding and decoding too.
std::string check_build_order(const Hierarchy& h);

}  // namespace semisimp
