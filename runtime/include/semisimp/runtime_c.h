/* semisimp/runtime_c.h — C API over semisimp/runtime.h, for engines in other languages.
 *
 * Same semantics as the C++ API (see runtime.h for units, matrices and thread safety):
 * opaque handles, every fallible call returns an ssr_result (0 = SSR_OK, else a code of
 * semisimp::runtime::ErrorCode) and never lets an exception out. The message of the last
 * error is kept per thread: ssr_last_error_message() returns it (never null, "" after a
 * success of a fallible call on this thread).
 *
 * Lifetime: ssr_hierarchy handles are reference counted (retain / release); an instance
 * holds a reference to its hierarchy, so the hierarchy may be released first. Pointers
 * returned by the buffer getters stay valid until the next non-const call on the instance.
 * An ssr_cluster_cut (the cluster-granular cut, at the end of this header) works the same way.
 */
#ifndef SEMISIMP_RUNTIME_C_H
#define SEMISIMP_RUNTIME_C_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef int32_t ssr_result;
enum {
  SSR_OK = 0,
  SSR_ERROR_IO = 1,
  SSR_ERROR_INVALID_FILE = 2,
  SSR_ERROR_INVALID_ARGUMENT = 3,
  SSR_ERROR_OUT_OF_MEMORY = 4,
  SSR_ERROR_INTERNAL = 5
};

typedef struct ssr_hierarchy ssr_hierarchy;
typedef struct ssr_instance ssr_instance;

typedef struct ssr_camera {
  float view[16];       /* world -> eye, column-major */
  float projection[16]; /* eye -> clip, column-major, OpenGL conventions */
  float viewport_width, viewport_height; /* pixels */
} ssr_camera;

typedef struct ssr_select_options {
  float tau_pixels;       /* > 0 */
  float hysteresis;       /* [0, 1) */
  int frustum_cull;       /* bool */
  int backface_cull;      /* bool */
  int prevent_foldovers;  /* bool */
  int skip_settled;       /* bool: skip settled front nodes (same cut; see SelectOptions::skip_settled) */
  int screen_full_pass;   /* bool: SIMD screen of the full pass (same cut; SelectOptions::screen_full_pass) */
  float visit_fraction;   /* amortized selection: fraction of the front per call, (0, 1]; 1 = whole front */
  int auto_skip;          /* bool: skip settled nodes in the calls where it pays (same cut; SelectOptions::auto_skip) */
} ssr_select_options;

typedef struct ssr_select_stats {
  uint32_t splits, collapses, refused_foldovers, front_nodes, faces;
  uint32_t skipped;  /* front visits skipped as settled */
  uint32_t screened; /* front visits passed over by the full pass's screen */
  uint32_t unresolved_splits; /* visible front nodes above tau left unsplit (refused; 0 from select) */
  uint32_t forced_splits;     /* select: splits beyond tau that undid a face turned against its original */
} ssr_select_stats;

/* Lifetime counters of an instance (Counters in runtime.h). */
typedef struct ssr_counters {
  uint64_t splits, collapses, refused_foldovers, foldover_checks, remembered_refusals;
} ssr_counters;

/* How selection sees one node (NodeView in runtime.h). */
typedef struct ssr_node_view {
  float error_pixels;   /* conservative screen-space size of the node's error bound */
  int outside_frustum;  /* bool */
  int back_facing;      /* bool */
} ssr_node_view;

/* LoadOptions: see runtime.h. */
typedef struct ssr_load_options {
  int verify_checksums;       /* bool: verify every section's CRC-32C (default 1) */
  uint64_t max_decoded_bytes; /* refuse files that would decode to more (default 4 GiB) */
  int lod_position_tables;    /* bool: build the LOD-position (slider) tables at load (default 0) */
  /* Appended (the fields above keep their offsets; on 64-bit targets the struct's size is
   * unchanged, the field takes what was tail padding): build ClusterCut's tables for clusters
   * of at most this many leaves (LoadOptions::cluster_max_leaves); 0 (default) builds none. */
  uint32_t cluster_max_leaves;
} ssr_load_options;

typedef struct ssr_range {
  uint32_t first, count;
} ssr_range;

/* The defaults of SelectOptions (see runtime.h). Always start from these: fields may be
 * appended to the options structs in later versions. */
void ssr_select_options_default(ssr_select_options* options);
/* The defaults of LoadOptions. */
void ssr_load_options_default(ssr_load_options* options);

const char* ssr_version(void);
const char* ssr_last_error_message(void);

ssr_result ssr_hierarchy_load_file(const char* path, ssr_hierarchy** out);
ssr_result ssr_hierarchy_load_memory(const void* data, size_t size, ssr_hierarchy** out);
ssr_result ssr_hierarchy_map_file(const char* path, ssr_hierarchy** out);
/* The same with LoadOptions (options may be null: the defaults), e.g. lod_position_tables
 * for an editor's slider, cluster_max_leaves for ssr_cluster_cut. */
ssr_result ssr_hierarchy_load_file_ex(const char* path, const ssr_load_options* options, ssr_hierarchy** out);
ssr_result ssr_hierarchy_load_memory_ex(const void* data, size_t size, const ssr_load_options* options,
                                        ssr_hierarchy** out);
ssr_result ssr_hierarchy_map_file_ex(const char* path, const ssr_load_options* options, ssr_hierarchy** out);
void ssr_hierarchy_retain(ssr_hierarchy* h);
void ssr_hierarchy_release(ssr_hierarchy* h); /* null is ignored */
uint32_t ssr_hierarchy_node_count(const ssr_hierarchy* h);
uint32_t ssr_hierarchy_interior_count(const ssr_hierarchy* h);
uint32_t ssr_hierarchy_face_count(const ssr_hierarchy* h);
uint32_t ssr_hierarchy_vertex_stride(const ssr_hierarchy* h); /* floats per vertex */
size_t ssr_hierarchy_memory_bytes(const ssr_hierarchy* h);   /* Hierarchy::memory_bytes */
uint32_t ssr_hierarchy_leaf_count(const ssr_hierarchy* h);
/* The order list (interior node ids, interior_count of them); null for a null handle. */
const uint32_t* ssr_hierarchy_order(const ssr_hierarchy* h, uint32_t* count);
/* Faces alive at LOD position k (Hierarchy::faces_at_position; O(k), for tools). */
uint32_t ssr_hierarchy_faces_at_position(const ssr_hierarchy* h, uint32_t k);

ssr_result ssr_instance_create(ssr_hierarchy* h, ssr_instance** out);
void ssr_instance_release(ssr_instance* instance); /* null is ignored */
ssr_result ssr_instance_set_transform(ssr_instance* instance, const float model_to_world[16]);
/* options may be null (defaults); stats may be null. */
ssr_result ssr_instance_select(ssr_instance* instance, const ssr_camera* camera, const ssr_select_options* options,
                               ssr_select_stats* stats);
ssr_result ssr_instance_select_budget(ssr_instance* instance, const ssr_camera* camera, uint32_t max_faces,
                                      const ssr_select_options* options, ssr_select_stats* stats);
ssr_result ssr_instance_set_lod_position(ssr_instance* instance, uint32_t k, ssr_select_stats* stats);
/* The LOD position of the cut, or 0xFFFFFFFF when the cut is not a position cut. */
uint32_t ssr_instance_lod_position(const ssr_instance* instance);

/* Single operations (Instance::split / collapse): *made (may be null) is 1 when the
 * operation was made, 0 when it was not legal or (check_foldover) would turn a face against
 * its original face (reverse or flatten it).
 * SSR_ERROR_INVALID_ARGUMENT for a null instance or a node id out of range. */
ssr_result ssr_instance_split(ssr_instance* instance, uint32_t node, int check_foldover, int* made);
ssr_result ssr_instance_collapse(ssr_instance* instance, uint32_t node, int check_foldover, int* made);
/* Many operations as one change (Instance::apply): the splits in order, then the collapses;
 * illegal entries are skipped; *made (may be null) receives the number made. A null array
 * is allowed with a zero count. */
ssr_result ssr_instance_apply(ssr_instance* instance, const uint32_t* splits, size_t split_count,
                              const uint32_t* collapses, size_t collapse_count, uint32_t* made);
/* How selection sees node n (Instance::view_of); options may be null. */
ssr_result ssr_instance_view_of(const ssr_instance* instance, const ssr_camera* camera, uint32_t node,
                                const ssr_select_options* options, ssr_node_view* view);
ssr_result ssr_instance_counters(const ssr_instance* instance, ssr_counters* counters);

/* The cut: front node ids (no order) and per node 1 if applied (node_count bytes). */
const uint32_t* ssr_instance_front(const ssr_instance* instance, uint32_t* count);
const uint8_t* ssr_instance_applied(const ssr_instance* instance, uint32_t* count);

/* Current buffers: vertex_count vertices of stride floats, index_count indices. */
const float* ssr_instance_vertices(const ssr_instance* instance, uint32_t* vertex_count);
const uint32_t* ssr_instance_indices(const ssr_instance* instance, uint32_t* index_count);
const uint32_t* ssr_instance_face_ids(const ssr_instance* instance, uint32_t* face_count);
/* Per vertex slot: its hierarchy wedge and its cut node. */
const uint32_t* ssr_instance_vertex_wedges(const ssr_instance* instance, uint32_t* vertex_count);
const uint32_t* ssr_instance_vertex_nodes(const ssr_instance* instance, uint32_t* vertex_count);
/* Geomorph data (Instance::geomorph): 4 floats per vertex slot (coarse xyz, weight t);
 * *data stays valid until the next change of the instance. options may be null. */
ssr_result ssr_instance_geomorph(ssr_instance* instance, const ssr_camera* camera, const ssr_select_options* options,
                                 const float** data, uint32_t* vertex_count);
/* Changed ranges since the previous refresh (see Instance::refresh). */
ssr_result ssr_instance_refresh(ssr_instance* instance, const ssr_range** vertex_ranges, uint32_t* vertex_range_count,
                                const ssr_range** index_ranges, uint32_t* index_range_count);

/* Position overrides for editors (Instance::set_position_overrides): node i of `nodes`
 * (count ids) is drawn at xyz[3i..3i+2], model units. SSR_ERROR_INVALID_ARGUMENT (nothing
 * changed) for a null pointer with count > 0, an id out of range or a non-finite value. */
ssr_result ssr_instance_set_position_overrides(ssr_instance* instance, const uint32_t* nodes, const float* xyz,
                                               size_t count);
/* Removes every override (Instance::clear_position_overrides). */
ssr_result ssr_instance_clear_position_overrides(ssr_instance* instance);
uint32_t ssr_instance_position_override_count(const ssr_instance* instance);

typedef struct ssr_pick_hit {
  int hit;             /* bool */
  uint32_t face;       /* original face id */
  uint32_t face_slot;  /* face index in the index buffer */
  float t, u, v;       /* ray parameter, barycentrics of corners 1 and 2 */
} ssr_pick_hit;

/* World-space ray against the current cut (Embree; see Instance::pick). */
ssr_result ssr_instance_pick(ssr_instance* instance, const float origin[3], const float direction[3], float t_max,
                             ssr_pick_hit* hit);
/* count rays at once (Instance::pick_many): ray i from origins + 3*origin_stride*i (stride 1:
 * one origin per ray, 0: one shared origin) along directions + 3i; hits[i] its result. */
ssr_result ssr_instance_pick_many(ssr_instance* instance, const float* origins, size_t origin_stride,
                                  const float* directions, size_t count, float t_max, ssr_pick_hit* hits);
/* The pixels of a viewport rectangle (Instance::pick_pixels): hits[(y - y0) * width + (x - x0)]
 * receives pixel (x, y), y down from the top row; width * height hits. */
ssr_result ssr_instance_pick_pixels(ssr_instance* instance, const ssr_camera* camera, uint32_t x0, uint32_t y0,
                                    uint32_t width, uint32_t height, ssr_pick_hit* hits);

/* How picks build the Embree scene (Instance::set_pick_options, PickOptions in runtime.h):
 * after_change is the quality of the build at the first pick after a cut change (one of
 * SSR_PICK_QUALITY_*); the scene is rebuilt at MEDIUM / HIGH once the rays traced against
 * the same cut reach that many per face of the cut (0: never). Start from
 * ssr_pick_options_default (fields may be appended in later versions). */
enum { SSR_PICK_QUALITY_LOW = 0, SSR_PICK_QUALITY_MEDIUM = 1, SSR_PICK_QUALITY_HIGH = 2 };
typedef struct ssr_pick_options {
  int32_t after_change;
  float medium_after_rays_per_face;
  float high_after_rays_per_face;
  uint32_t brute_force_rays; /* rays after a cut change tested against every face before a scene is built; 0: always build */
} ssr_pick_options;
void ssr_pick_options_default(ssr_pick_options* options);
/* SSR_ERROR_INVALID_ARGUMENT (nothing changed) for an unknown quality or a negative or
 * non-finite threshold. */
ssr_result ssr_instance_set_pick_options(ssr_instance* instance, const ssr_pick_options* options);
ssr_result ssr_instance_pick_options(const ssr_instance* instance, ssr_pick_options* options);

/* The picking scene's state (Instance::pick_stats). */
typedef struct ssr_pick_stats {
  int32_t up_to_date; /* bool: a scene exists and matches the current cut */
  int32_t quality;    /* SSR_PICK_QUALITY_* of its last build */
  uint64_t rays_on_cut, builds, upgrades;
  uint64_t brute_force_rays; /* rays tested against every face (lifetime) */
} ssr_pick_stats;
ssr_result ssr_instance_pick_stats(const ssr_instance* instance, ssr_pick_stats* stats);

/* ---------------------------------------------------------------------------------------
 * ClusterCut (runtime.h, "ClusterCut"): the view-dependent cut that moves by per-cluster
 * prefix steps. Needs a hierarchy loaded with ssr_load_options.cluster_max_leaves > 0.
 * Buffers: one vertex slot per leaf wedge (stride floats: the wedge the slot shows, at its
 * cut node's position), three indices per face slot, grouped by cluster; draw the ranges of
 * ssr_cluster_cut_draws (one per cluster, then one for the faces above the clusters):
 * indices outside them are stale but valid. Pointers returned by the getters stay valid
 * until the next non-const call on the cut. A cut holds a reference to its hierarchy, so the
 * hierarchy may be released first.
 * ------------------------------------------------------------------------------------- */
typedef struct ssr_cluster_cut ssr_cluster_cut;

/* Indices [first, first + count) of the index buffer (DrawRange). */
typedef struct ssr_draw_range {
  uint32_t first, count;
} ssr_draw_range;

/* What one ssr_cluster_cut_select did (ClusterSelectStats in runtime.h). */
typedef struct ssr_cluster_select_stats {
  uint32_t refined_steps, coarsened_steps; /* prefix steps (splits, collapses) */
  uint32_t clusters_changed;               /* clusters whose prefix moved */
  uint32_t clusters_culled;                /* clusters outside the frustum or back-facing */
  uint32_t front_nodes;                    /* nodes in the cut afterwards */
  uint32_t faces;                          /* faces drawn afterwards */
  uint32_t forced_steps; /* steps refined so that no drawn face turns against its original (in refined_steps) */
  uint32_t fold_tests;   /* drawn faces tested for a turn */
} ssr_cluster_select_stats;

/* A cut at the cluster roots. SSR_ERROR_INVALID_ARGUMENT for a null argument or a hierarchy
 * loaded without cluster tables (the message says which). */
ssr_result ssr_cluster_cut_create(ssr_hierarchy* h, ssr_cluster_cut** out);
void ssr_cluster_cut_release(ssr_cluster_cut* cut); /* destroys the cut; null is ignored */
ssr_result ssr_cluster_cut_set_transform(ssr_cluster_cut* cut, const float model_to_world[16]);
/* ClusterCut::select: options may be null (defaults; skip_settled, screen_full_pass,
 * visit_fraction and auto_skip do not apply), stats may be null. */
ssr_result ssr_cluster_cut_select(ssr_cluster_cut* cut, const ssr_camera* camera, const ssr_select_options* options,
                                  ssr_cluster_select_stats* stats);
/* 0 for a null cut. */
uint32_t ssr_cluster_cut_cluster_count(const ssr_cluster_cut* cut);
uint32_t ssr_cluster_cut_face_count(const ssr_cluster_cut* cut);  /* faces drawn */
uint32_t ssr_cluster_cut_front_count(const ssr_cluster_cut* cut); /* nodes in the cut */
/* Per cluster: collapses applied (cluster_count entries); per node: 1 if applied and its
 * cluster (0xFFFFFFFF above the clusters) (node_count entries); per cluster: 1 if culled by
 * the last select. Null (and *count 0) for a null cut. */
const uint32_t* ssr_cluster_cut_prefixes(const ssr_cluster_cut* cut, uint32_t* count);
const uint8_t* ssr_cluster_cut_applied(const ssr_cluster_cut* cut, uint32_t* count);
const uint32_t* ssr_cluster_cut_node_clusters(const ssr_cluster_cut* cut, uint32_t* count);
const uint8_t* ssr_cluster_cut_culled(const ssr_cluster_cut* cut, uint32_t* count);
/* The buffers: vertex_count (= leaf wedges) vertex slots of stride floats; index_count = 3
 * per face slot; per vertex slot the wedge it shows and that wedge's cut node; one original
 * face id per face slot; the draw ranges. Null (*count 0) for a null cut. */
const float* ssr_cluster_cut_vertices(const ssr_cluster_cut* cut, uint32_t* vertex_count);
const uint32_t* ssr_cluster_cut_indices(const ssr_cluster_cut* cut, uint32_t* index_count);
const uint32_t* ssr_cluster_cut_vertex_wedges(const ssr_cluster_cut* cut, uint32_t* vertex_count);
const uint32_t* ssr_cluster_cut_vertex_nodes(const ssr_cluster_cut* cut, uint32_t* vertex_count);
const uint32_t* ssr_cluster_cut_face_ids(const ssr_cluster_cut* cut, uint32_t* slot_count);
const ssr_draw_range* ssr_cluster_cut_draws(const ssr_cluster_cut* cut, uint32_t* draw_count);
/* Index and vertex ranges written since the previous refresh (ClusterCut::refresh; the
 * first call reports both buffers whole). */
ssr_result ssr_cluster_cut_refresh(ssr_cluster_cut* cut, const ssr_range** vertex_ranges, uint32_t* vertex_range_count,
                                   const ssr_range** index_ranges, uint32_t* index_range_count);
/* Drawn faces turned against their original faces (for tests and tools; O(face slots));
 * 0 for a null cut. */
uint32_t ssr_cluster_cut_count_turned_faces(const ssr_cluster_cut* cut);

#ifdef __cplusplus
}
#endif
#endif
