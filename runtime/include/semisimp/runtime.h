// semisimp/runtime.h — the runtime an engine links: load a .lodh hierarchy once, keep any
// number of per-instance cuts over it, select view-dependent cuts by screen-space error,
// emit the cut's render buffers incrementally and pick with Embree. Never depends on the
// authoring library.
// A C API over this header is in semisimp/runtime_c.h; the design is in docs/runtime.md.
//
// Conventions used throughout:
//
//  * No exception crosses this API. Fallible calls return a Status (a code and a one-line
//    message naming the file, the offset or element, and what was expected). Calls that
//    cannot fail once their object exists (selection, refresh) are noexcept: every buffer
//    they touch is allocated when the Instance is created, so the cut-update loop neither
//    allocates nor makes virtual calls.
//  * Ids are 32-bit indices into the hierarchy's flat arrays (docs/format.md); kNone (~0u)
//    means "none". Nodes [0, leaf_count) are the leaves; a parent's id is greater than its
//    children's.
//  * Units are the model's own for geometry; screen errors are in pixels of the viewport.
//    Matrices are 4×4 floats, column-major, OpenGL conventions (camera looks down −z, clip
//    space x, y in [−w, w]); glm::value_ptr of glm::perspective / lookAt fits.
//  * Ownership and lifetime: a Hierarchy is immutable and held by std::shared_ptr; every
//    Instance keeps its Hierarchy alive. A mapped Hierarchy keeps its file mapping alive.
//  * Thread safety: a Hierarchy may be used by any number of threads at once. An Instance
//    is not synchronised: distinct instances (of one hierarchy or several) may be updated
//    on different threads at the same time; one instance must not be used by two threads
//    at once. Spans returned by an Instance stay valid until its next non-const call.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace semisimp::runtime {

/// Library version as "MAJOR.MINOR.PATCH". Never null.
const char* version();

/// The .lodh major version this runtime reads.
uint32_t format_major_version();

/// The invalid id.
inline constexpr uint32_t kNone = ~0u;

/// A node of the simplification hierarchy (a strong 32-bit id; ~0u is invalid).
struct NodeId {
  uint32_t value = kNone;
  constexpr NodeId() = default;
  constexpr explicit NodeId(uint32_t v) : value(v) {}
  constexpr bool valid() const { return value != kNone; }
  friend constexpr bool operator==(NodeId a, NodeId b) { return a.value == b.value; }
};

// ---------------------------------------------------------------------------------------
// Status
// ---------------------------------------------------------------------------------------

enum class ErrorCode : uint32_t {
  kOk = 0,
  kIo = 1,               ///< the file is missing, unreadable, or cannot be mapped
  kInvalidFile = 2,      ///< not a valid .lodh file (the message carries the decoder's reason)
  kInvalidArgument = 3,  ///< a bad argument: null pointer, id out of range, bad option
  kOutOfMemory = 4,      ///< an allocation failed (nothing was changed)
  kInternal = 5,         ///< a bug: an unexpected exception was caught at the boundary
};

/// Short stable name of a code ("ok", "io", ...). Never null.
const char* error_code_name(ErrorCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;  ///< ok
  Status(ErrorCode code, std::string message) : code_(code), message_(std::move(message)) {}
  bool ok() const { return code_ == ErrorCode::kOk; }
  ErrorCode code() const { return code_; }
  /// One line, e.g. "load_file 'a.lodh': truncated: section SKEL at byte 40: ...".
  const std::string& message() const { return message_; }

 private:
  ErrorCode code_ = ErrorCode::kOk;
  std::string message_;
};

// ---------------------------------------------------------------------------------------
// Hierarchy: the immutable, shared part
// ---------------------------------------------------------------------------------------

struct HierarchyData;  // internal

/// Per-wedge attributes present in the vertex buffer (same bits as format::Attribute).
enum Attribute : uint32_t {
  kAttrNormal = 1u << 0,   ///< 3 floats
  kAttrUV0 = 1u << 1,      ///< 2 floats
  kAttrUV1 = 1u << 2,      ///< 2 floats
  kAttrColor = 1u << 3,    ///< 4 floats, linear RGBA
  kAttrJoints = 1u << 4,   ///< 4 floats (the uint16 joint indices, converted exactly)
  kAttrWeights = 1u << 5,  ///< 4 floats
};

/// A loaded .lodh hierarchy: the decoded (or mapped) arrays plus arrays derived once at
/// load (per node the faces its split adds, its leaf interval and cone angle; per wedge its
/// children and leaf interval). Immutable; share it.
class Hierarchy {
 public:
  ~Hierarchy();
  Hierarchy(const Hierarchy&) = delete;
  Hierarchy& operator=(const Hierarchy&) = delete;

  uint32_t leaf_count() const;
  uint32_t node_count() const;
  uint32_t interior_count() const;  ///< == order().size()
  uint32_t face_count() const;      ///< faces of the original mesh
  uint32_t wedge_count() const;     ///< mesh wedges + interior wedges
  uint32_t leaf_wedge_count() const;
  uint32_t attributes() const;      ///< bit mask of Attribute
  bool mapped() const;              ///< true when the arrays live in a file mapping

  /// Floats per vertex of an Instance's vertex buffer: 3 (position) + the attributes of
  /// attributes(), in the order of the Attribute bits.
  uint32_t vertex_stride() const;
  /// Offset in floats of an attribute inside a vertex, or kNone when absent.
  uint32_t attribute_offset(Attribute a) const;

  std::span<const uint32_t> order() const;     ///< the order list (interior node ids)
  std::span<const uint32_t> parent() const;    ///< per node
  std::span<const uint32_t> children() const;  ///< 2 per node
  std::span<const float> error_bound() const;  ///< per node, model units
  std::span<const uint32_t> face_material() const;  ///< per original face

  /// Number of original faces alive at LOD position k (first k collapses applied).
  /// O(k) — for tools, not per frame.
  uint32_t faces_at_position(uint32_t k) const;

  /// Bytes held by this object (decoded arrays or 0 when mapped, plus derived arrays).
  size_t memory_bytes() const;

  const HierarchyData& data() const { return *d_; }  ///< internal

  explicit Hierarchy(std::unique_ptr<HierarchyData> d);  ///< internal: use the loaders

 private:
  std::unique_ptr<HierarchyData> d_;
};

struct LoadOptions {
  /// Verify the CRC-32C of every section (the header's and table's always are).
  bool verify_checksums = true;
  /// Refuse a file whose decoded arrays would take more bytes than this.
  uint64_t max_decoded_bytes = uint64_t(4) << 30;
  /// Also build the LOD-position tables that make Instance::set_lod_position (the editor's
  /// slider) a few sequential reads and scattered writes per position step instead of a
  /// general split or collapse (about 25× faster on a 1M-face model). They cost
  /// O(nodes + wedges + faces) time at load (about 1 s for 1.1 M nodes) and about 82 bytes
  /// per node (memory_bytes() counts them); off by default, since view-dependent selection
  /// does not use them.
  bool lod_position_tables = false;
  /// Also build the tables of the cluster-granular cut (ClusterCut) for clusters of at most
  /// this many leaves; 0 (the default) builds none. O(corners × log(cluster_max_leaves))
  /// time at load; memory_bytes() counts them. 256 is the measured default choice
  /// (bench/RESULTS.md, session 10).
  uint32_t cluster_max_leaves = 0;
};

/// Reads and decodes a .lodh file (packed or flat). On error *out is left null.
Status load_file(const std::string& path, std::shared_ptr<const Hierarchy>* out, const LoadOptions& options = {});

/// Decodes a .lodh file held in memory (copied; the caller may free `data` afterwards).
Status load_memory(const uint8_t* data, size_t size, std::shared_ptr<const Hierarchy>* out,
                   const LoadOptions& options = {});

/// Memory-maps a flat .lodh file and uses its arrays in place (no copy of the per-node
/// data; only the derived arrays are allocated). The file must not change while mapped.
/// A packed file cannot be used in place: it is decoded from the mapping, which is then
/// released (mapped() tells which happened).
Status map_file(const std::string& path, std::shared_ptr<const Hierarchy>* out, const LoadOptions& options = {});

// ---------------------------------------------------------------------------------------
// Cameras and selection options
// ---------------------------------------------------------------------------------------

struct Camera {
  float view[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};        ///< world → eye
  float projection[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};  ///< eye → clip (perspective)
  float viewport_width = 1920, viewport_height = 1080;                   ///< pixels
};

struct SelectOptions {
  /// Screen-space error threshold τ in pixels: a node is split while the projection of
  /// its error_bound exceeds τ. > 0.
  float tau_pixels = 1.0f;
  /// Hysteresis h in [0, 1): a node is collapsed only once its projected error is below
  /// τ·(1 − h) (and culling uses spheres grown by h), so a cut does not flicker.
  float hysteresis = 0.25f;
  bool frustum_cull = true;   ///< do not refine nodes whose sphere is outside the frustum
  bool backface_cull = true;  ///< do not refine nodes whose normal cone faces away
  /// Keep every face of the cut facing the way its original face does (the dot product of
  /// their normals > 0). A collapse that would turn a surviving face against its original
  /// (reverse or flatten it) is refused (SelectStats::refused_foldovers); select()'s splits
  /// are never refused, since a refused split leaves the node's whole patch above τ: a split
  /// that leaves a turned face is followed, after the pass, by splits of that face's
  /// coarsest corner until no face around is turned (SelectStats::forced_splits). The
  /// original mesh faces its own way, so these end. select_budget() does the same, then
  /// merges (checked) to get back under its face count if the repairs passed it. The single
  /// operations (Instance::split / collapse with check_foldover) refuse instead.
  bool prevent_foldovers = true;
  /// Skip settled front nodes (select() only): a node whose split and collapse tests both
  /// failed with a margin is not tested again until the camera has moved (accumulated since
  /// that test) by as much as the margin allows, which cannot change either answer. The
  /// selected cut and every counter are those of a full pass; false forces the full pass.
  /// Used only while the view is a similarity (rotation, translation, uniform scale) and
  /// projection, viewport, transform and the other options stay the same between calls.
  /// Off by default (auto_skip decides per call instead): on the 1.11M mesh's 300-frame
  /// fly-through the screened full pass is ~5% cheaper than skipping every call; with a 4×
  /// slower camera skipping is ~9% cheaper, on the 19k-face bunny cut 4-28% (bench/RESULTS.md,
  /// session 8). With screen_full_pass the nodes due for a test are screened four at a time,
  /// as by the full pass.
  bool skip_settled = false;
  /// The full pass (skip_settled off or unusable) screens four front nodes at a time with
  /// SIMD tests that err toward "might act" and runs the exact tests only where one might:
  /// the same cut, operations and counters as without; false runs the exact tests on every
  /// node (for comparisons). No effect without SSE2.
  bool screen_full_pass = true;
  /// Amortized selection (Hoppe 1997 §5), select() only: in (0, 1), each call visits about
  /// this fraction of the front, going on from where the previous call stopped, so a full
  /// round takes about 1 / visit_fraction calls. The pass costs that fraction; the price is
  /// that a needed split or collapse may wait up to a round (bench_runtime --visit-fraction
  /// measures the operations a full pass would still make). Settled-node skipping is off
  /// while amortized. 1 (or any value outside (0, 1)): every call visits the whole front.
  float visit_fraction = 1.0f;
  /// With skip_settled false, select() still skips settled nodes in the calls where that
  /// pays: a skipping call that skipped at least 80% of the front is followed by another,
  /// one that skipped less by full passes, and after 16 full passes it tries skipping again
  /// (two calls; each failed try doubles the wait, up to 128). Either way the cut, the operations and their order are those of a
  /// full pass (only SelectStats::skipped / screened tell the calls apart). On the 1.11M
  /// mesh's fly-through it costs 0.98-1.01× the full pass at the bench's camera speed and
  /// 0.85× with the camera 4× slower (bunny 0.98× / 0.74×; bench/RESULTS.md, session 8).
  /// false: skipping only as skip_settled says. Not used while amortized.
  bool auto_skip = true;
};

/// What one selection call did.
struct SelectStats {
  uint32_t splits = 0, collapses = 0;
  uint32_t refused_foldovers = 0;  ///< operations refused because a face would fold over
  uint32_t front_nodes = 0;        ///< nodes in the cut afterwards
  uint32_t faces = 0;              ///< faces in the cut afterwards
  uint32_t skipped = 0;            ///< front visits skipped as settled (SelectOptions::skip_settled)
  uint32_t screened = 0;           ///< front visits passed over by the full pass's screen (screen_full_pass)
  /// Splits wanted (visible, above τ) and refused for a fold-over: each leaves a front node
  /// above τ. 0 from select(), which does not refuse splits (SelectOptions::prevent_foldovers).
  uint32_t unresolved_splits = 0;
  /// select() and select_budget(): splits made to undo a face turned against its original
  /// by the call's splits (included in splits).
  uint32_t forced_splits = 0;
};

/// The projected error of a node in pixels and its visibility, as selection sees it
/// (exposed so tests and tools can check a cut against τ).
struct NodeView {
  float error_pixels = 0;  ///< conservative screen-space size of error_bound
  bool outside_frustum = false;
  bool back_facing = false;
};

/// A range [first, first + count) of elements (vertices or indices) that changed.
struct Range {
  uint32_t first = 0, count = 0;
};

/// The changes since the previous refresh(), for a GPU upload.
struct BufferUpdate {
  std::span<const Range> vertex_ranges;  ///< in vertices (multiply by the stride for floats)
  std::span<const Range> index_ranges;   ///< in indices (3 per face)
  uint32_t vertex_count = 0;             ///< vertices in use: [0, vertex_count)
  uint32_t index_count = 0;              ///< indices in use: [0, index_count)
};

/// The first surface a ray meets in an instance's current cut (see Instance::pick).
struct PickHit {
  bool hit = false;
  uint32_t face = kNone;        ///< original face id (face_ids() of the hit slot)
  uint32_t face_slot = kNone;   ///< index of the face in the index buffer (3 indices each)
  float t = 0;                  ///< ray parameter: hit point = origin + t · direction
  float u = 0, v = 0;           ///< barycentrics of corners 1 and 2 of the face slot
};

/// Embree build quality of an instance's picking scene (see PickOptions). Costs measured on
/// the 1.11M mesh's 90.7k-face cut, one thread (bench/RESULTS.md, "Session 8, picking").
enum class PickQuality : uint8_t {
  kLow = 0,     ///< Embree's morton builder: cheapest build (~0.1 µs per face), slowest rays
  kMedium = 1,  ///< SAH with spatial pre-splits (up to 1.5× the faces): ~6-7× kLow's build,
                ///< ~1.7-1.9× its incoherent rays per second
  kHigh = 2,    ///< SAH with full spatial splits (up to 2× the faces): ~30-40× kLow's build,
                ///< ~1.05× kMedium's rays per second
};

/// How an instance builds its Embree scene for picking (Instance::set_pick_options). The
/// defaults: a cheap kLow build at the first pick after a cut change (what an interactive
/// pick per frame wants), then rebuilds at kMedium and kHigh once enough rays have been
/// traced against the same cut for the better scene to pay for itself. The rebuild runs
/// inside the pick call that crosses a threshold (on 90k faces ~60 ms for kMedium, ~320 ms
/// for kHigh, one thread): a caller that cannot take such a pause sets the thresholds to 0.
struct PickOptions {
  /// Quality of the build at the first pick after a cut change (the "update").
  PickQuality after_change = PickQuality::kLow;
  /// Rebuild at kMedium, before tracing, when the rays traced against the current cut
  /// (this call's included) reach this many per face of the cut; 0 never. Rays of pick()
  /// and pick_many() count 1, pick_pixels()' coherent packet rays 1/8 (each costs about a
  /// fifth of an incoherent ray, and a better scene saves it less: 5-20 % against 35-50 %).
  /// 4 is the measured break-even for incoherent rays (kMedium build time over the time it
  /// saves per ray: ~3.1 rays per face at 90.7k faces, ~5.8 at 19k), so a cut whose
  /// rays stop right after the rebuild costs at most about twice what staying at kLow would
  /// have (ski rental); a single 1920×1080 pick_pixels does not trigger it.
  float medium_after_rays_per_face = 4;
  /// The same for kHigh; 0 never. Measured break-even from kMedium: ~350 rays per face at
  /// 90.7k faces, ~200 at 19k (kHigh saves only ~5 % of a ray for ~5× kMedium's build).
  float high_after_rays_per_face = 250;
  /// After a cut change, the first this many rays of pick() and pick_many() (a call's rays
  /// together) are tested against every face of the cut instead of building a scene; the
  /// call that would pass the count builds. A brute-force ray costs ~20-30 ns per face,
  /// the kLow build ~90-110 (measured: 8.7 against 32.5 ms at 293k faces, 0.75 against 3.9
  /// at 44k), so 4 is the ski-rental count: a pick per cut change (hovering while the view
  /// moves) answers ~4× sooner, and a cut that keeps being picked pays at most about twice
  /// the build. pick_pixels always builds. 0: always build.
  uint32_t brute_force_rays = 4;
};

/// The state of an instance's picking scene (Instance::pick_stats).
struct PickStats {
  bool up_to_date = false;                  ///< a scene exists and matches the current cut
  PickQuality quality = PickQuality::kLow;  ///< quality of the scene's last build
  uint64_t rays_on_cut = 0;                 ///< rays counted against the scene's cut (see PickOptions)
  uint64_t builds = 0;                      ///< builds at a cut change (or the first pick)
  uint64_t upgrades = 0;                    ///< rebuilds at a higher quality on an unchanged cut
  uint64_t brute_force_rays = 0;            ///< rays tested against every face (PickOptions), lifetime
};

/// Lifetime counters of an Instance.
struct Counters {
  uint64_t splits = 0, collapses = 0, refused_foldovers = 0;
  /// Fold-over checks actually run (split or collapse with the check on), and refusals
  /// select() answered from memory without a check (both included in refused_foldovers
  /// when refused).
  uint64_t foldover_checks = 0, remembered_refusals = 0;
};

// ---------------------------------------------------------------------------------------
// Instance: one cut, one transform, one pair of render buffers
// ---------------------------------------------------------------------------------------

struct InstanceData;  // internal

/// One cut of a shared Hierarchy with its own transform and render buffers. A new
/// instance shows the coarsest cut (LOD position interior_count(): the roots).
///
/// Render buffers: the vertex buffer holds one vertex per hierarchy wedge used by a face
/// of the cut (position of the wedge's cut node, the wedge's attributes; vertex_stride()
/// floats each); the index buffer holds 3 vertex indices per face of the cut, counter-
/// clockwise. Both are dense ([0, count) is all in use) and change in place: a split or a
/// collapse rewrites only the slots of the faces and vertices around the changed nodes
/// (freed slots are filled by moving the last one). refresh() lists the changed ranges.
class Instance {
 public:
  /// Creates an instance; allocates the buffers it needs (about 53 bytes per node, 69 per
  /// face, 20 per wedge, 41 + 4 × stride per leaf wedge and 108 per leaf for the front, its
  /// selection cache and its settled-node margins). Only these allocate later: position
  /// overrides (set_position_overrides: 8 bytes per node at the first call, 16 per
  /// overridden node), apply() its scratch, and select() its collapse-refusal keys (4 bytes
  /// per node, at its first call, never inside its pass). On Linux, arrays of 4 MB
  /// or more are asked for transparent huge pages (madvise): they are read at random, and
  /// with 4 KB pages most such reads on a 1M-face model also miss the TLB.
  static Status create(std::shared_ptr<const Hierarchy> hierarchy, std::unique_ptr<Instance>* out);
  ~Instance();
  Instance(const Instance&) = delete;
  Instance& operator=(const Instance&) = delete;

  const Hierarchy& hierarchy() const;

  /// Model → world transform (column-major 4×4; rotation, translation, uniform or
  /// non-uniform scale — errors are scaled by the largest axis scale). Default identity.
  void set_transform(const float model_to_world[16]) noexcept;

  /// View-dependent selection: starting from the current cut, splits every front node
  /// whose projected error exceeds τ and that is visible (in the frustum, not back-facing,
  /// when culling is on), and collapses every pair whose parent's projected error is below
  /// τ·(1 − h) or whose parent is culled. Cost: O(front + changes): one sequential pass
  /// over a per-front-slot copy of the spheres, errors and cones it tests, plus the
  /// operations. Afterwards every visible front node has error ≤ τ (splits are never
  /// refused; see SelectOptions::prevent_foldovers). A refused collapse is checked again only
  /// after an operation changed a face around its children (before that the check cannot
  /// give another answer). With
  /// SelectOptions::skip_settled, a node whose tests failed with a margin is not tested
  /// again until the camera has moved enough to use up that margin (same cut, fewer tests).
  SelectStats select(const Camera& camera, const SelectOptions& options = {}) noexcept;

  /// Triangle-budget selection: the cut with at most `max_faces` faces that minimises the
  /// largest projected error of a visible front node (greedy best-first: split the node of
  /// largest error while its split fits, collapsing pairs of smaller error to make room).
  /// Culled nodes count as error 0. O((front + changes) log front).
  SelectStats select_budget(const Camera& camera, uint32_t max_faces, const SelectOptions& options = {}) noexcept;

  /// LOD-position mode (the editor's slider): makes the cut exactly that of position k of
  /// the order list (k clamped to interior_count()). Cost O(|k − current position|) from
  /// a position cut, O(interior_count) once after view-dependent selection. Never refuses
  /// (fold-over prevention does not apply: the order list is the author's).
  /// With LoadOptions::lod_position_tables, a step is a precomputed record of a few writes
  /// (no slot ever moves: the buffers use a fixed "slider layout" whose slots alive at k are
  /// prefixes); switching to that layout, and back at the next select / select_budget /
  /// split / collapse, costs O(nodes + wedges + faces) once each. Same cut and buffer
  /// contents either way (only the slot order differs).
  SelectStats set_lod_position(uint32_t k) noexcept;

  /// The LOD position of the current cut, or kNone when the cut is not a position cut.
  uint32_t lod_position() const noexcept;

  /// Single operations (for tools and tests). split: n must be in the front and interior;
  /// collapse: both children of n must be in the front. Returns false (and changes
  /// nothing) when the operation is not legal or, with `check_foldover`, would turn a face against its original face (SelectOptions::prevent_foldovers).
  bool split(NodeId n, bool check_foldover = false) noexcept;
  bool collapse(NodeId n, bool check_foldover = false) noexcept;

  /// Many single operations as one change, for editors (an edit of the order list becomes
  /// a few thousand splits and collapses): the splits in the order given, then the
  /// collapses in the order given, each made or skipped as split() / collapse() without the
  /// fold-over check would decide at its turn (node ids; illegal entries are skipped).
  /// Returns the number made. Afterwards the cut, the front (as a set), counters(),
  /// lod_position() and the buffers' contents (each face's wedges and vertices) are those
  /// of the same calls made one by one; only slot orders may differ, and refresh()
  /// reports what changed as usual. Cost: O(entries) for the legality, plus
  /// O(corners whose cut node differs between the cut before and the cut after): a corner
  /// under a chain of d collapses moves once instead of d times, and an operation undone
  /// later in the same batch costs nothing, and the vertex slots a split frees are reused
  /// by its children's vertices instead of being refilled from the end. The first call
  /// allocates 1 byte per node; scratch lists grow with the batch and
  /// the cut (24 bytes per face of the cut; if memory runs out, the operations are made one
  /// by one). 1.6–1.9× faster than the single calls on the editor's 6,033-split elimination
  /// on 1.11M faces (bench/RESULTS.md, "Editor").
  uint32_t apply(std::span<const uint32_t> splits, std::span<const uint32_t> collapses) noexcept;

  /// How selection sees node n under `camera` with the current transform.
  NodeView view_of(const Camera& camera, NodeId n, const SelectOptions& options = {}) const noexcept;

  // The cut.
  std::span<const uint8_t> applied() const noexcept;  ///< per node: 1 if applied (leaves: 1)
  std::span<const uint32_t> front() const noexcept;   ///< the cut's nodes, in no order
  uint32_t face_count() const noexcept;
  uint32_t vertex_count() const noexcept;

  // The render buffers (see the class comment).
  std::span<const float> vertices() const noexcept;       ///< vertex_count() × stride floats
  std::span<const uint32_t> indices() const noexcept;     ///< 3 × face_count()
  std::span<const uint32_t> face_ids() const noexcept;    ///< per face slot: original face id
  std::span<const uint32_t> vertex_wedges() const noexcept;  ///< per vertex: hierarchy wedge
  std::span<const uint32_t> vertex_nodes() const noexcept;   ///< per vertex: its cut node

  /// The ranges of vertices and indices written since the previous refresh() (merged,
  /// sorted, clipped to the counts), then forgets them. The spans live until the next
  /// call that changes the instance.
  BufferUpdate refresh() noexcept;

  /// Geomorph data for smooth transitions, per vertex (the slots of vertices()): 4 floats,
  /// the *coarse* position (that of the parent of the vertex's cut node, where the vertex
  /// goes when that node collapses; its own for a root) and a weight t in [0, 1]. Draw at
  /// mix(coarse, position, t). t = clamp((e_p − τ) / (h·τ), 0, 1) with e_p the parent's
  /// projected error: 0 when the split has just happened (e_p = τ) and through the whole
  /// hysteresis band, so neither a split nor a collapse pops; 1 once e_p ≥ τ(1 + h). While
  /// morphing, the drawn deviation is bounded by τ(1 + h) instead of τ. O(vertices); call
  /// after a selection with the same camera and options. Valid until the next change.
  std::span<const float> geomorph(const Camera& camera, const SelectOptions& options = {}) noexcept;

  /// Casts a world-space ray (origin + t · direction, t in [0, t_max]) against the current
  /// cut with Embree. The first call after the cut changed updates the instance's Embree
  /// scene in place over its own buffers (shared, not copied; dynamic scene, low-quality
  /// rebuild: O(faces)); the first call also creates an Embree device and scene for this
  /// instance (the first kHigh build a second device: Embree takes builder settings per
  /// device). With the default PickOptions a call whose rays bring the cut's count past a
  /// threshold rebuilds the scene at a higher quality first (set_pick_options). Returns
  /// kOutOfMemory / kInternal if Embree fails.
  Status pick(const float origin[3], const float direction[3], float t_max, PickHit* hit) noexcept;

  /// pick() for `count` rays at once (Embree ray streams, rtcIntersect1M): ray i has
  /// direction directions[3i..3i+2] and origin origins[3·origin_stride·i ..]: origin_stride
  /// 1 for one origin per ray, 0 for one origin shared by all (e.g. the eye). hits[i]
  /// receives ray i's result, as pick() would give it. Usually a little cheaper per ray.
  Status pick_many(const float* origins, size_t origin_stride, const float* directions, size_t count,
                   float t_max, PickHit* hits) noexcept;

  /// Picks the pixels of a rectangle of the camera's viewport: one ray per pixel centre
  /// (pixel (x, y), y down from the top row, at NDC (2(x + ½)/w − 1, 1 − 2(y + ½)/h)),
  /// from the near plane to the far plane, unprojected through the inverse of
  /// projection × view (perspective or orthographic). hits[(y − y0)·width + (x − x0)]
  /// receives pixel (x, y); its t is the world-space distance from the near-plane point.
  /// Rays are traced as coherent 4×4 packets (rtcIntersect16), several times faster per
  /// ray than pick() for primary rays. The rectangle may extend past the viewport. Errors:
  /// kInvalidArgument for a null `hits`, an empty viewport, a singular camera or transform.
  Status pick_pixels(const Camera& camera, uint32_t x0, uint32_t y0, uint32_t width, uint32_t height,
                     PickHit* hits) noexcept;

  /// Sets how picks build the Embree scene (PickOptions). Takes effect at the next pick:
  /// a scene built below the quality the options now ask for is rebuilt then; a better one
  /// is kept until the cut changes. Errors: kInvalidArgument for a negative or non-finite
  /// threshold or an unknown quality (nothing changes).
  Status set_pick_options(const PickOptions& options) noexcept;
  PickOptions pick_options() const noexcept;
  /// The picking scene's quality, ray count and build counts (PickStats).
  PickStats pick_stats() const noexcept;

  /// Position overrides, for editors: show moved vertices (a drag) on this instance
  /// without loading a new Hierarchy. Sets the override of each listed node to
  /// xyz[3i..3i+2] (model units; a node listed twice takes its last entry; nodes not listed
  /// keep theirs). From then on every vertex the instance writes for a cut node with an
  /// override has that position: at once for the current cut (its slots are rewritten and
  /// reported by the next refresh()), and in every later split, collapse, selection and
  /// set_lod_position step (the slider tables too), in geomorph()'s coarse positions, in
  /// the fold-over check, and in picking (the Embree scene is rebuilt at the next pick). So
  /// the buffers equal those of a hierarchy loaded with the moved positions, except that
  /// error bounds, spheres and normal cones stay this hierarchy's: fine for the slider and
  /// picking, but view-dependent selection then tests stale bounds until the caller loads a
  /// new Hierarchy. Returns false and changes nothing when xyz.size() != 3·nodes.size(), a
  /// node id is out of range, a coordinate is not finite, or memory runs out. Cost:
  /// O(listed nodes + vertices drawn at them) in the general layout, plus one pass over the
  /// vertex slots in the slider layout; the first call allocates 8 bytes per node. Without
  /// overrides the instance pays one branch per vertex written.
  bool set_position_overrides(std::span<const uint32_t> nodes, std::span<const float> xyz) noexcept;
  /// Removes every override: the vertices drawn at overridden nodes go back to the
  /// hierarchy's positions at once (reported by the next refresh()).
  void clear_position_overrides() noexcept;
  /// Number of nodes with an override.
  uint32_t position_override_count() const noexcept;

  Counters counters() const noexcept;

  /// For tests of selection's caches: -1 while the instance is in the slider layout (the
  /// next select() refills the cache), else the number of front slots whose cached node and
  /// parent records (spheres, errors, cones, parent, sibling) differ from a rebuild from the
  /// hierarchy (0 when consistent).
  int check_selection_cache() const noexcept;

  explicit Instance(std::unique_ptr<InstanceData> d);  ///< internal: use create()

 private:
  std::unique_ptr<InstanceData> d_;
};

// ---------------------------------------------------------------------------------------
// ClusterCut: a view-dependent cut that moves by whole per-cluster steps (cluster_cut.cpp)
// ---------------------------------------------------------------------------------------

/// A range of the index buffer to draw: indices [first, first + count).
struct DrawRange {
  uint32_t first = 0, count = 0;
};

/// What one ClusterCut::select did.
struct ClusterSelectStats {
  uint32_t refined_steps = 0, coarsened_steps = 0;  ///< prefix steps (splits, collapses)
  uint32_t clusters_changed = 0;  ///< clusters whose prefix moved
  uint32_t clusters_culled = 0;   ///< clusters outside the frustum or back-facing
  uint32_t front_nodes = 0;       ///< nodes in the cut afterwards
  uint32_t faces = 0;             ///< faces drawn afterwards (the sum of draws()' counts / 3)
  /// Prefix steps refined because a face of the cut would otherwise face against its
  /// original face (SelectOptions::prevent_foldovers; included in refined_steps).
  uint32_t forced_steps = 0;
  uint32_t fold_tests = 0;  ///< drawn faces tested for a turn (prevent_foldovers)
};

struct ClusterCutData;  // internal

/// The view-dependent cut for engines that want the per-frame update to cost little more
/// than the upload: the hierarchy is split into clusters (the maximal subtrees of at most
/// LoadOptions::cluster_max_leaves leaves; the nodes above them stay split), and within each
/// cluster the cut is a prefix of its nodes ordered by error bound, moved a step at a time by
/// precomputed lists of index writes (the design, its figures and its limits are in
/// docs/runtime.md, "Cluster-granular cuts"). Against Instance::select: the same τ test, made
/// conservatively per cluster (one scale for all its nodes, from a sphere enclosing theirs),
/// so every visible node of the cut still projects to at most τ, for ~1.1-1.6× the faces
/// (1.14× / 1.30× / 1.60× at 64 / 256 / 1024 leaves on the 1.11M mesh's fly-through, where it
/// costs 1/13-1/18 of Instance::select); no per-node culling inside a visible cluster;
/// coarsest cut = the cluster roots, or finer where a root would turn a face (on small
/// models with large clusters that can be many times the per-node coarsest cut).
///
/// Buffers: the vertex buffer has a slot per leaf wedge (vertex_stride() floats: a wedge's
/// attributes at its cut node's position); a slot is a chain of wedges, since at a collapse
/// each wedge of the node takes over the slot of its child wedge with the most corners (so
/// only the other children's corners are rewritten, and the slot moves to the node's
/// position). The index buffer has a fixed slot of three indices per face ever alive,
/// grouped by cluster. What to draw is draws(): one range per cluster (its
/// alive faces are a prefix of its slots) plus one for the faces above the clusters (a
/// multi-draw); indices outside the ranges may be stale but are valid vertex indices. refresh()
/// reports the index (and vertex) ranges written since the last call.
class ClusterCut {
 public:
  /// Creates a cut at the cluster roots (or, where a root would turn a face, the finest
  /// prefix below that does not). kInvalidArgument when the hierarchy was loaded without
  /// cluster tables (LoadOptions::cluster_max_leaves) or has a shape they cannot describe.
  /// Allocates ~12 bytes per face slot, 4 × stride + 8 per leaf wedge, 1 per node and ~60 per
  /// cluster; select() allocates only when one call's fold repairs add more than ~3 tasks
  /// per cluster to its reserved list.
  static Status create(std::shared_ptr<const Hierarchy> hierarchy, std::unique_ptr<ClusterCut>* out);
  ~ClusterCut();
  ClusterCut(const ClusterCut&) = delete;
  ClusterCut& operator=(const ClusterCut&) = delete;

  const Hierarchy& hierarchy() const;
  void set_transform(const float model_to_world[16]) noexcept;  ///< as Instance::set_transform

  /// Chooses every cluster's prefix for the camera (SelectOptions' τ, hysteresis, culling
  /// and fold-over prevention; screen_full_pass false tests the clusters one at a time instead
  /// of four, for comparisons; skip_settled, visit_fraction and auto_skip do not apply) and
  /// moves to it. A visible cluster (its enclosing sphere not outside the
  /// frustum, its root's normal cone not facing away) gets the coarsest prefix whose nodes
  /// all project to at most τ at that sphere, and coarsens only to what projects to at most
  /// τ(1 − h); a cluster culled with its sphere grown by h collapses to its root. With
  /// prevent_foldovers, a face of the cut turned against its original face (their normals'
  /// dot product <= 0) makes the cluster of its coarsest corner refine a step, until none
  /// is (at the latest at the leaves). O(clusters + steps + the corners they rewrite).
  ClusterSelectStats select(const Camera& camera, const SelectOptions& options = {}) noexcept;

  uint32_t cluster_count() const noexcept;
  std::span<const uint32_t> prefixes() const noexcept;  ///< per cluster: collapses applied
  std::span<const uint8_t> applied() const noexcept;    ///< per node: 1 if applied (as Instance::applied)
  std::span<const uint32_t> node_clusters() const noexcept;  ///< per node: its cluster, kNone above them
  std::span<const uint8_t> culled() const noexcept;     ///< per cluster: culled by the last select()
  uint32_t face_count() const noexcept;                 ///< faces drawn
  uint32_t front_count() const noexcept;                ///< nodes in the cut

  std::span<const float> vertices() const noexcept;    ///< leaf_wedge_count() slots × stride floats
  std::span<const uint32_t> indices() const noexcept;  ///< 3 vertex slots per face slot
  std::span<const uint32_t> vertex_wedges() const noexcept;  ///< per vertex slot: the wedge it shows
  std::span<const uint32_t> vertex_nodes() const noexcept;   ///< per vertex slot: that wedge's cut node
  std::span<const uint32_t> face_ids() const noexcept; ///< per face slot: original face id
  std::span<const DrawRange> draws() const noexcept;   ///< per cluster, then the faces above
  /// Index and vertex ranges written since the previous refresh() (merged and sorted, in
  /// 64-index blocks), then forgets them; index_count / vertex_count are the buffers' sizes.
  BufferUpdate refresh() noexcept;

  /// For tests and tools, O(face slots): the drawn faces turned against their original
  /// faces, and the indices of the drawn faces copied into one dense list.
  uint32_t count_turned_faces() const noexcept;
  void drawn_indices(std::vector<uint32_t>* out) const;

  explicit ClusterCut(std::unique_ptr<ClusterCutData> d);  ///< internal: use create()

 private:
  std::unique_ptr<ClusterCutData> d_;
};

// ---------------------------------------------------------------------------------------
// Pictures: a headless ray-cast render of a cut (render.cpp)
// ---------------------------------------------------------------------------------------

/// An 8-bit sRGB picture: width × height pixels, 3 bytes (R, G, B) each, rows top first
/// (the order PNG expects).
struct Image {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> rgb;  ///< 3 × width × height bytes
};

/// How to draw. Colours are linear RGB in [0, 1] (shading and supersampling average in
/// linear light; the image is sRGB-encoded).
struct RenderOptions {
  float background[3] = {1, 1, 1};         ///< where the primary ray misses
  float base_color[3] = {0.62f, 0.66f, 0.72f};  ///< surface colour without --patches
  /// Shading = colour × (ambient + (1 − ambient)·|n·d|): a Lambert headlight (the light is
  /// at the eye), two-sided, flat (the face's geometric normal n, the ray direction d).
  float ambient = 0.15f;
  /// Draw every edge of the cut: a sample is wire when its screen distance to an edge of
  /// the face it hit is below wire_width_pixels / 2 (both faces of an edge draw half).
  bool wireframe = false;
  float wire_width_pixels = 1.0f;
  float wire_color[3] = {0.02f, 0.02f, 0.02f};
  /// Colour each sample by the cut node of the nearest corner of the face it hit (a hash
  /// colour per node), so each cut node shows as a patch around its vertex.
  bool patches = false;
  /// Samples per pixel along each axis (1 = one centred ray; 2 = a 2×2 grid). In [1, 4].
  uint32_t supersample = 1;
  /// Model → world transform to draw with (column-major; the Instance's own is not
  /// exposed: pass what was given to Instance::set_transform). Default identity.
  float model_to_world[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
};

/// Triangles to draw, borrowed for the duration of the call: `vertices` holds `stride`
/// floats per vertex, the position first; `indices` 3 per face. `vertex_nodes` (one per
/// vertex) is needed only for RenderOptions::patches. An Instance's buffers fit as they are.
struct RenderMesh {
  std::span<const float> vertices;
  uint32_t stride = 3;
  std::span<const uint32_t> indices;
  std::span<const uint32_t> vertex_nodes;
};

/// Ray-casts `mesh` with Embree from `camera` into *out, which gets
/// round(camera.viewport_width) × round(camera.viewport_height) pixels (each in
/// [1, 16384]). The camera maps the whole image: pixel (x, y), y down, samples normalised
/// device coordinates (2(x + s)/W − 1, 1 − 2(y + s)/H); a ray runs from the near plane to
/// the far plane of view × projection (perspective or orthographic). Builds its own Embree
/// device and scene (O(faces), a world-space copy of the positions), then casts
/// supersample² rays per pixel on the calling thread. Deterministic: the same input gives
/// the same bytes. Thread-safe (touches nothing shared). kInvalidArgument for a bad size,
/// option, index or a singular view × projection; kOutOfMemory / kInternal if Embree fails.
Status render(const RenderMesh& mesh, const Camera& camera, const RenderOptions& options, Image* out) noexcept;

/// Renders an instance's current cut (its vertices(), indices() and vertex_nodes()).
Status render(const Instance& instance, const Camera& camera, const RenderOptions& options, Image* out) noexcept;

}  // namespace semisimp::runtime
