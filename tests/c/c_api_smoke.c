/* The C API used from C (C99): semisimp/runtime_c.h must be a valid C header and the
 * runtime must link into a C program. Loads the .lodh given as argv[1], walks the slider,
 * a batch of splits, a view-dependent selection, a pick and a ClusterCut, and checks what
 * each returns against what the others imply (face counts, fronts, hits, draw ranges). Exit
 * 0 on success, 1 with a message naming the failed check otherwise. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "semisimp/runtime_c.h"

static int failures = 0;
#define CHECK(cond)                                                   \
  do {                                                                \
    if (!(cond)) {                                                    \
      fprintf(stderr, "c_api_smoke: check failed: %s (line %d): %s\n", \
              #cond, __LINE__, ssr_last_error_message());             \
      ++failures;                                                     \
    }                                                                 \
  } while (0)

static void look_down_z(ssr_camera* c, float distance) {
  int i;
  memset(c, 0, sizeof *c);
  for (i = 0; i < 4; ++i) c->view[5 * i] = 1;
  c->view[14] = -distance; /* eye at +distance on z, looking toward -z */
  c->projection[0] = 1.732f / (16.0f / 9.0f);
  c->projection[5] = 1.732f; /* 60 degrees vertical */
  c->projection[10] = -1.0002f;
  c->projection[11] = -1;
  c->projection[14] = -0.02f;
  c->viewport_width = 1920;
  c->viewport_height = 1080;
}

/* ClusterCut from C: refused on a hierarchy without cluster tables; on one loaded with
 * them, a selection whose draw ranges add up to its face count, with no face turned. */
static void cluster_cut_smoke(const char* path, ssr_hierarchy* without_tables) {
  ssr_load_options lo;
  ssr_hierarchy* h = NULL;
  ssr_cluster_cut* cut = NULL;
  ssr_select_options o;
  ssr_cluster_select_stats st;
  ssr_camera cam;
  const ssr_draw_range* draws;
  const ssr_range *vr, *ir;
  uint32_t draw_count = 0, vn = 0, in = 0, drawn = 0, index_count = 0, i;
  CHECK(ssr_cluster_cut_create(without_tables, &cut) == SSR_ERROR_INVALID_ARGUMENT);
  CHECK(strstr(ssr_last_error_message(), "ssr_cluster_cut_create") != NULL && cut == NULL);
  ssr_load_options_default(&lo);
  CHECK(lo.cluster_max_leaves == 0);
  lo.cluster_max_leaves = 64;
  if (ssr_hierarchy_load_file_ex(path, &lo, &h) != SSR_OK) {
    fprintf(stderr, "c_api_smoke: %s\n", ssr_last_error_message());
    ++failures;
    return;
  }
  CHECK(ssr_cluster_cut_create(h, &cut) == SSR_OK);
  ssr_hierarchy_release(h); /* the cut keeps the hierarchy alive */
  if (!cut) return;
  CHECK(ssr_cluster_cut_cluster_count(cut) > 1);
  ssr_select_options_default(&o);
  look_down_z(&cam, 10);
  CHECK(ssr_cluster_cut_select(cut, &cam, &o, &st) == SSR_OK);
  CHECK(st.faces == ssr_cluster_cut_face_count(cut) && st.faces > 0);
  CHECK(st.front_nodes == ssr_cluster_cut_front_count(cut));
  draws = ssr_cluster_cut_draws(cut, &draw_count);
  CHECK(draws != NULL && draw_count == ssr_cluster_cut_cluster_count(cut) + 1);
  (void)ssr_cluster_cut_indices(cut, &index_count);
  for (i = 0; i < draw_count; ++i) {
    CHECK(draws[i].first + draws[i].count <= index_count);
    drawn += draws[i].count / 3;
  }
  CHECK(drawn == st.faces);
  CHECK(ssr_cluster_cut_count_turned_faces(cut) == 0);
  CHECK(ssr_cluster_cut_refresh(cut, &vr, &vn, &ir, &in) == SSR_OK && in > 0);
  o.tau_pixels = 0;
  CHECK(ssr_cluster_cut_select(cut, &cam, &o, &st) == SSR_ERROR_INVALID_ARGUMENT);
  CHECK(strstr(ssr_last_error_message(), "ssr_cluster_cut_select") != NULL);
  ssr_cluster_cut_release(cut);
}

int main(int argc, char** argv) {
  ssr_hierarchy* h = NULL;
  ssr_instance* inst = NULL;
  ssr_select_options o;
  ssr_select_stats st;
  ssr_counters counters;
  ssr_camera cam;
  ssr_pick_hit hit;
  const uint32_t* front;
  uint32_t front_count = 0, order_count = 0, made = 0, faces_roots, faces_leaves, i;
  const uint32_t* order;
  uint32_t* splits;
  const float direction[3] = {0, 0, -1};
  float origin[3] = {0, 0, 0};
  const float* v;
  const uint32_t* idx;
  uint32_t vertex_count = 0, index_count = 0, stride, c, k;
  if (argc != 2) {
    fprintf(stderr, "usage: c_api_smoke FILE.lodh\n");
    return 2;
  }
  CHECK(ssr_hierarchy_load_file("/nonexistent/none.lodh", &h) == SSR_ERROR_IO);
  CHECK(strstr(ssr_last_error_message(), "none.lodh") != NULL);
  if (ssr_hierarchy_map_file(argv[1], &h) != SSR_OK) {
    fprintf(stderr, "c_api_smoke: %s\n", ssr_last_error_message());
    return 1;
  }
  CHECK(ssr_instance_create(h, &inst) == SSR_OK);
  if (!inst) return 1;
  order = ssr_hierarchy_order(h, &order_count);
  CHECK(order != NULL && order_count > 0);
  faces_roots = ssr_hierarchy_faces_at_position(h, order_count);
  faces_leaves = ssr_hierarchy_face_count(h);
  CHECK(faces_roots < faces_leaves);

  /* The slider: all leaves, then the roots. */
  CHECK(ssr_instance_set_lod_position(inst, 0, &st) == SSR_OK);
  CHECK(st.faces == faces_leaves);
  CHECK(ssr_instance_lod_position(inst) == 0);
  CHECK(ssr_instance_set_lod_position(inst, order_count, &st) == SSR_OK);
  CHECK(st.faces == faces_roots);

  /* A batch: split every front node (the roots). */
  front = ssr_instance_front(inst, &front_count);
  CHECK(front_count == st.front_nodes);
  splits = (uint32_t*)malloc(sizeof(uint32_t) * (front_count + 1));
  for (i = 0; i < front_count; ++i) splits[i] = front[i];
  CHECK(ssr_instance_apply(inst, splits, front_count, NULL, 0, &made) == SSR_OK);
  CHECK(made > 0 && made <= front_count);
  free(splits);
  CHECK(ssr_instance_counters(inst, &counters) == SSR_OK);
  CHECK(counters.splits >= made);

  /* View-dependent selection from the default options: refines toward the camera. */
  ssr_select_options_default(&o);
  CHECK(o.tau_pixels > 0 && o.visit_fraction == 1.0f);
  look_down_z(&cam, 10);
  CHECK(ssr_instance_select(inst, &cam, &o, &st) == SSR_OK);
  CHECK(st.faces > 0 && st.faces <= faces_leaves);
  o.tau_pixels = -1;
  CHECK(ssr_instance_select(inst, &cam, &o, &st) == SSR_ERROR_INVALID_ARGUMENT);
  CHECK(strlen(ssr_last_error_message()) > 0);

  /* A ray along -z through the centroid of face slot 0 of the all-leaves cut must hit
   * (the model's box is well inside z < 1000). */
  CHECK(ssr_instance_set_lod_position(inst, 0, NULL) == SSR_OK);
  v = ssr_instance_vertices(inst, &vertex_count);
  idx = ssr_instance_indices(inst, &index_count);
  stride = ssr_hierarchy_vertex_stride(h);
  CHECK(index_count == 3 * faces_leaves && vertex_count > 0 && stride >= 3);
  for (c = 0; c < 3; ++c)
    for (k = 0; k < 2; ++k) origin[k] += v[(size_t)idx[c] * stride + k] / 3;
  origin[2] = 1000;
  CHECK(ssr_instance_pick(inst, origin, direction, 1e30f, &hit) == SSR_OK);
  CHECK(hit.hit == 1 && hit.face < faces_leaves && hit.t > 0);
  ssr_instance_release(inst);
  cluster_cut_smoke(argv[1], h);
  ssr_hierarchy_release(h);
  if (failures) return 1;
  printf("c_api_smoke: ok (%u nodes in the order list, %u faces at the roots)\n", order_count, faces_roots);
  return 0;
}
