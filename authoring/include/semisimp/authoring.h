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
#include <stdexcept>
#include <string>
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
// SECTION-HIERARCHY: declarations of the hierarchy builder, cuts and extraction go here.

}  // namespace semisimp
