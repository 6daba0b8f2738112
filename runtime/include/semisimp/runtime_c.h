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
} ssr_select_options;

typedef struct ssr_select_stats {
  uint32_t splits, collapses, refused_foldovers, front_nodes, faces;
  uint32_t skipped; /* front visits skipped as settled */
} ssr_select_stats;

/* LoadOptions: see runtime.h. */
typedef struct ssr_load_options {
  int verify_checksums;       /* bool: verify every section's CRC-32C (default 1) */
  uint64_t max_decoded_bytes; /* refuse files that would decode to more (default 4 GiB) */
  int lod_position_tables;    /* bool: build the LOD-position (slider) tables at load (default 0) */
} ssr_load_options;

typedef struct ssr_range {
  uint32_t first, count;
} ssr_range;

/* The defaults of SelectOptions (tau 1 px, hysteresis 0.25, all culling, checks and skipping on). */
void ssr_select_options_default(ssr_select_options* options);
/* The defaults of LoadOptions. */
void ssr_load_options_default(ssr_load_options* options);

const char* ssr_version(void);
const char* ssr_last_error_message(void);

ssr_result ssr_hierarchy_load_file(const char* path, ssr_hierarchy** out);
ssr_result ssr_hierarchy_load_memory(const void* data, size_t size, ssr_hierarchy** out);
ssr_result ssr_hierarchy_map_file(const char* path, ssr_hierarchy** out);
/* The same with LoadOptions (options may be null: the defaults), e.g. lod_position_tables
 * for an editor's slider. */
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

ssr_result ssr_instance_create(ssr_hierarchy* h, ssr_instance** out);
void ssr_instance_release(ssr_instance* instance); /* null is ignored */
ssr_result ssr_instance_set_transform(ssr_instance* instance, const float model_to_world[16]);
/* options may be null (defaults); stats may be null. */
ssr_result ssr_instance_select(ssr_instance* instance, const ssr_camera* camera, const ssr_select_options* options,
                               ssr_select_stats* stats);
ssr_result ssr_instance_select_budget(ssr_instance* instance, const ssr_camera* camera, uint32_t max_faces,
                                      const ssr_select_options* options, ssr_select_stats* stats);
ssr_result ssr_instance_set_lod_position(ssr_instance* instance, uint32_t k, ssr_select_stats* stats);

/* Current buffers: vertex_count vertices of stride floats, index_count indices. */
const float* ssr_instance_vertices(const ssr_instance* instance, uint32_t* vertex_count);
const uint32_t* ssr_instance_indices(const ssr_instance* instance, uint32_t* index_count);
const uint32_t* ssr_instance_face_ids(const ssr_instance* instance, uint32_t* face_count);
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

typedef struct ssr_pick_hit {
  int hit;             /* bool */
  uint32_t face;       /* original face id */
  uint32_t face_slot;  /* face index in the index buffer */
  float t, u, v;       /* ray parameter, barycentrics of corners 1 and 2 */
} ssr_pick_hit;

/* World-space ray against the current cut (Embree; see Instance::pick). */
ssr_result ssr_instance_pick(ssr_instance* instance, const float origin[3], const float direction[3], float t_max,
                             ssr_pick_hit* hit);

#ifdef __cplusplus
}
#endif
#endif
