// The C API (semisimp/runtime_c.h): opaque handles over the C++ objects, codes and a
// per-thread last-error message. Every entry point catches everything.
#include "semisimp/runtime_c.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "semisimp/runtime.h"

using namespace semisimp::runtime;

struct ssr_hierarchy {
  std::shared_ptr<const Hierarchy> h;
  std::atomic<uint32_t> refs{1};
};
struct ssr_instance {
  std::unique_ptr<Instance> instance;
};
struct ssr_cluster_cut {
  std::unique_ptr<ClusterCut> cut;
};

static_assert(sizeof(ssr_range) == sizeof(Range), "ssr_range mirrors Range");
static_assert(sizeof(ssr_draw_range) == sizeof(DrawRange) && offsetof(ssr_draw_range, count) == offsetof(DrawRange, count),
              "ssr_draw_range mirrors DrawRange");
// A field appended to ClusterSelectStats must be mirrored in ssr_cluster_select_stats (and to_cluster_stats).
static_assert(sizeof(ssr_cluster_select_stats) == sizeof(ClusterSelectStats),
              "ssr_cluster_select_stats mirrors ClusterSelectStats field for field");
// ABI: cluster_max_leaves was appended to ssr_load_options; the older fields keep the offsets
// of the previous layout (on LP64 the size is unchanged too: the new field takes what was
// tail padding).
namespace {
struct ssr_load_options_before_clusters {
  int verify_checksums;
  uint64_t max_decoded_bytes;
  int lod_position_tables;
};
using LoadV1 = ssr_load_options_before_clusters;
static_assert(offsetof(ssr_load_options, verify_checksums) == offsetof(LoadV1, verify_checksums) &&
                  offsetof(ssr_load_options, max_decoded_bytes) == offsetof(LoadV1, max_decoded_bytes) &&
                  offsetof(ssr_load_options, lod_position_tables) == offsetof(LoadV1, lod_position_tables) &&
                  offsetof(ssr_load_options, cluster_max_leaves) >= offsetof(LoadV1, lod_position_tables) + sizeof(int),
              "ssr_load_options: the fields before cluster_max_leaves keep their offsets");
static_assert(sizeof(void*) != 8 || sizeof(ssr_load_options) == sizeof(LoadV1),
              "ssr_load_options: same size as before on LP64");
}  // namespace

namespace {

thread_local std::string g_last_error;

ssr_result report(const Status& s) {
  g_last_error = s.ok() ? std::string() : s.message();
  return ssr_result(s.code());
}
ssr_result bad(const char* what) {
  return report(Status(ErrorCode::kInvalidArgument, std::string(what) + ": null argument"));
}

template <class F>
ssr_result guard(const char* what, F&& body) {
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return report(Status(ErrorCode::kOutOfMemory, std::string(what) + ": out of memory"));
  } catch (...) {
    return report(Status(ErrorCode::kInternal, std::string(what) + ": unexpected exception"));
  }
}

ssr_result wrap(Status s, std::shared_ptr<const Hierarchy> h, ssr_hierarchy** out) {
  if (!s.ok()) return report(s);
  *out = new ssr_hierarchy;
  (*out)->h = std::move(h);
  return report(Status());
}

Camera to_camera(const ssr_camera& c) {
  Camera cam;
  for (int i = 0; i < 16; ++i) {
    cam.view[i] = c.view[i];
    cam.projection[i] = c.projection[i];
  }
  cam.viewport_width = c.viewport_width;
  cam.viewport_height = c.viewport_height;
  return cam;
}

SelectOptions to_options(const ssr_select_options* o) {
  SelectOptions s;
  if (!o) return s;
  s.tau_pixels = o->tau_pixels;
  s.hysteresis = o->hysteresis;
  s.frustum_cull = o->frustum_cull != 0;
  s.backface_cull = o->backface_cull != 0;
  s.prevent_foldovers = o->prevent_foldovers != 0;
  s.skip_settled = o->skip_settled != 0;
  s.screen_full_pass = o->screen_full_pass != 0;
  s.visit_fraction = o->visit_fraction;
  s.auto_skip = o->auto_skip != 0;
  return s;
}

LoadOptions to_load_options(const ssr_load_options* o) {
  LoadOptions l;
  if (!o) return l;
  l.verify_checksums = o->verify_checksums != 0;
  l.max_decoded_bytes = o->max_decoded_bytes;
  l.lod_position_tables = o->lod_position_tables != 0;
  l.cluster_max_leaves = o->cluster_max_leaves;
  return l;
}

Status check_options(const SelectOptions& o) {
  if (!(o.tau_pixels > 0)) return Status(ErrorCode::kInvalidArgument, "select: tau_pixels must be > 0");
  if (!(o.hysteresis >= 0 && o.hysteresis < 1))
    return Status(ErrorCode::kInvalidArgument, "select: hysteresis must be in [0, 1)");
  return Status();
}

void to_stats(const SelectStats& s, ssr_select_stats* out) {
  if (out)
    *out = ssr_select_stats{s.splits, s.collapses, s.refused_foldovers, s.front_nodes, s.faces, s.skipped, s.screened,
                           s.unresolved_splits, s.forced_splits};
}

void to_cluster_stats(const ClusterSelectStats& s, ssr_cluster_select_stats* out) {
  if (out)
    *out = ssr_cluster_select_stats{s.refined_steps, s.coarsened_steps, s.clusters_changed, s.clusters_culled,
                                    s.front_nodes,   s.faces,           s.forced_steps,     s.fold_tests};
}

// A span's data and size through a C getter (null and 0 for a null handle's empty span).
template <class T, class U>
const U* span_out(std::span<const T> s, uint32_t* count) {
  if (count) *count = uint32_t(s.size());
  return reinterpret_cast<const U*>(s.data());
}

ssr_pick_hit to_hit(const PickHit& h) { return ssr_pick_hit{h.hit ? 1 : 0, h.face, h.face_slot, h.t, h.u, h.v}; }

Status node_out_of_range(const char* what, uint32_t node, uint32_t count) {
  return Status(ErrorCode::kInvalidArgument, std::string(what) + ": node " + std::to_string(node) +
                                                 " is out of range (node count " + std::to_string(count) + ")");
}

// ssr_instance_split / _collapse: the node checked against the hierarchy, then the C++ call.
ssr_result single_op(const char* what, bool (Instance::*op)(NodeId, bool) noexcept, ssr_instance* i, uint32_t node,
                     int check_foldover, int* made) {
  if (!i) return bad(what);
  const uint32_t N = i->instance->hierarchy().node_count();
  if (node >= N) return report(node_out_of_range(what, node, N));
  const bool ok = (i->instance.get()->*op)(NodeId(node), check_foldover != 0);
  if (made) *made = ok ? 1 : 0;
  return report(Status());
}

}  // namespace

extern "C" {

void ssr_select_options_default(ssr_select_options* o) {
  if (!o) return;
  SelectOptions d;
  *o = ssr_select_options{d.tau_pixels,       d.hysteresis,   d.frustum_cull,     d.backface_cull,
                          d.prevent_foldovers, d.skip_settled, d.screen_full_pass, d.visit_fraction,
                          d.auto_skip};
}

const char* ssr_version(void) { return version(); }
const char* ssr_last_error_message(void) { return g_last_error.c_str(); }

void ssr_load_options_default(ssr_load_options* o) {
  if (!o) return;
  LoadOptions d;
  *o = ssr_load_options{d.verify_checksums, d.max_decoded_bytes, d.lod_position_tables, d.cluster_max_leaves};
}

ssr_result ssr_hierarchy_load_file_ex(const char* path, const ssr_load_options* o, ssr_hierarchy** out) {
  return guard("ssr_hierarchy_load_file", [&] {
    if (!path || !out) return bad("ssr_hierarchy_load_file");
    std::shared_ptr<const Hierarchy> h;
    Status s = load_file(path, &h, to_load_options(o));
    return wrap(std::move(s), std::move(h), out);
  });
}
ssr_result ssr_hierarchy_load_memory_ex(const void* data, size_t size, const ssr_load_options* o,
                                        ssr_hierarchy** out) {
  return guard("ssr_hierarchy_load_memory", [&] {
    if (!out) return bad("ssr_hierarchy_load_memory");
    std::shared_ptr<const Hierarchy> h;
    Status s = load_memory(static_cast<const uint8_t*>(data), size, &h, to_load_options(o));
    return wrap(std::move(s), std::move(h), out);
  });
}
ssr_result ssr_hierarchy_map_file_ex(const char* path, const ssr_load_options* o, ssr_hierarchy** out) {
  return guard("ssr_hierarchy_map_file", [&] {
    if (!path || !out) return bad("ssr_hierarchy_map_file");
    std::shared_ptr<const Hierarchy> h;
    Status s = map_file(path, &h, to_load_options(o));
    return wrap(std::move(s), std::move(h), out);
  });
}
ssr_result ssr_hierarchy_load_file(const char* path, ssr_hierarchy** out) {
  return ssr_hierarchy_load_file_ex(path, nullptr, out);
}
ssr_result ssr_hierarchy_load_memory(const void* data, size_t size, ssr_hierarchy** out) {
  return ssr_hierarchy_load_memory_ex(data, size, nullptr, out);
}
ssr_result ssr_hierarchy_map_file(const char* path, ssr_hierarchy** out) {
  return ssr_hierarchy_map_file_ex(path, nullptr, out);
}
void ssr_hierarchy_retain(ssr_hierarchy* h) {
  if (h) h->refs.fetch_add(1, std::memory_order_relaxed);
}
void ssr_hierarchy_release(ssr_hierarchy* h) {
  if (h && h->refs.fetch_sub(1, std::memory_order_acq_rel) == 1) delete h;
}
uint32_t ssr_hierarchy_node_count(const ssr_hierarchy* h) { return h ? h->h->node_count() : 0; }
uint32_t ssr_hierarchy_interior_count(const ssr_hierarchy* h) { return h ? h->h->interior_count() : 0; }
uint32_t ssr_hierarchy_face_count(const ssr_hierarchy* h) { return h ? h->h->face_count() : 0; }
uint32_t ssr_hierarchy_vertex_stride(const ssr_hierarchy* h) { return h ? h->h->vertex_stride() : 0; }
size_t ssr_hierarchy_memory_bytes(const ssr_hierarchy* h) { return h ? h->h->memory_bytes() : 0; }
uint32_t ssr_hierarchy_leaf_count(const ssr_hierarchy* h) { return h ? h->h->leaf_count() : 0; }
const uint32_t* ssr_hierarchy_order(const ssr_hierarchy* h, uint32_t* count) {
  if (count) *count = h ? uint32_t(h->h->order().size()) : 0;
  return h ? h->h->order().data() : nullptr;
}
uint32_t ssr_hierarchy_faces_at_position(const ssr_hierarchy* h, uint32_t k) {
  return h ? h->h->faces_at_position(k) : 0;
}

ssr_result ssr_instance_create(ssr_hierarchy* h, ssr_instance** out) {
  return guard("ssr_instance_create", [&] {
    if (!h || !out) return bad("ssr_instance_create");
    std::unique_ptr<Instance> inst;
    Status s = Instance::create(h->h, &inst);
    if (!s.ok()) return report(s);
    *out = new ssr_instance{std::move(inst)};
    return report(Status());
  });
}
void ssr_instance_release(ssr_instance* i) { delete i; }

ssr_result ssr_instance_set_transform(ssr_instance* i, const float m[16]) {
  if (!i || !m) return bad("ssr_instance_set_transform");
  i->instance->set_transform(m);
  return report(Status());
}
ssr_result ssr_instance_select(ssr_instance* i, const ssr_camera* c, const ssr_select_options* o,
                               ssr_select_stats* stats) {
  if (!i || !c) return bad("ssr_instance_select");
  SelectOptions opt = to_options(o);
  if (Status s = check_options(opt); !s.ok()) return report(s);
  to_stats(i->instance->select(to_camera(*c), opt), stats);
  return report(Status());
}
ssr_result ssr_instance_select_budget(ssr_instance* i, const ssr_camera* c, uint32_t max_faces,
                                      const ssr_select_options* o, ssr_select_stats* stats) {
  if (!i || !c) return bad("ssr_instance_select_budget");
  SelectOptions opt = to_options(o);
  if (Status s = check_options(opt); !s.ok()) return report(s);
  to_stats(i->instance->select_budget(to_camera(*c), max_faces, opt), stats);
  return report(Status());
}
ssr_result ssr_instance_set_lod_position(ssr_instance* i, uint32_t k, ssr_select_stats* stats) {
  if (!i) return bad("ssr_instance_set_lod_position");
  to_stats(i->instance->set_lod_position(k), stats);
  return report(Status());
}

uint32_t ssr_instance_lod_position(const ssr_instance* i) { return i ? i->instance->lod_position() : kNone; }

ssr_result ssr_instance_split(ssr_instance* i, uint32_t node, int check_foldover, int* made) {
  return single_op("ssr_instance_split", &Instance::split, i, node, check_foldover, made);
}
ssr_result ssr_instance_collapse(ssr_instance* i, uint32_t node, int check_foldover, int* made) {
  return single_op("ssr_instance_collapse", &Instance::collapse, i, node, check_foldover, made);
}
ssr_result ssr_instance_apply(ssr_instance* i, const uint32_t* splits, size_t split_count, const uint32_t* collapses,
                              size_t collapse_count, uint32_t* made) {
  if (!i || (split_count > 0 && !splits) || (collapse_count > 0 && !collapses)) return bad("ssr_instance_apply");
  const uint32_t n = i->instance->apply(std::span<const uint32_t>(splits, split_count),
                                        std::span<const uint32_t>(collapses, collapse_count));
  if (made) *made = n;
  return report(Status());
}
ssr_result ssr_instance_view_of(const ssr_instance* i, const ssr_camera* c, uint32_t node, const ssr_select_options* o,
                                ssr_node_view* view) {
  if (!i || !c || !view) return bad("ssr_instance_view_of");
  const uint32_t N = i->instance->hierarchy().node_count();
  if (node >= N) return report(node_out_of_range("ssr_instance_view_of", node, N));
  SelectOptions opt = to_options(o);
  if (Status s = check_options(opt); !s.ok()) return report(s);
  const NodeView v = i->instance->view_of(to_camera(*c), NodeId(node), opt);
  *view = ssr_node_view{v.error_pixels, v.outside_frustum ? 1 : 0, v.back_facing ? 1 : 0};
  return report(Status());
}
ssr_result ssr_instance_counters(const ssr_instance* i, ssr_counters* out) {
  if (!i || !out) return bad("ssr_instance_counters");
  const Counters c = i->instance->counters();
  *out = ssr_counters{c.splits, c.collapses, c.refused_foldovers, c.foldover_checks, c.remembered_refusals};
  return report(Status());
}
const uint32_t* ssr_instance_front(const ssr_instance* i, uint32_t* count) {
  if (count) *count = i ? uint32_t(i->instance->front().size()) : 0;
  return i ? i->instance->front().data() : nullptr;
}
const uint8_t* ssr_instance_applied(const ssr_instance* i, uint32_t* count) {
  if (count) *count = i ? uint32_t(i->instance->applied().size()) : 0;
  return i ? i->instance->applied().data() : nullptr;
}
const uint32_t* ssr_instance_vertex_wedges(const ssr_instance* i, uint32_t* count) {
  if (count) *count = i ? i->instance->vertex_count() : 0;
  return i ? i->instance->vertex_wedges().data() : nullptr;
}
const uint32_t* ssr_instance_vertex_nodes(const ssr_instance* i, uint32_t* count) {
  if (count) *count = i ? i->instance->vertex_count() : 0;
  return i ? i->instance->vertex_nodes().data() : nullptr;
}
ssr_result ssr_instance_geomorph(ssr_instance* i, const ssr_camera* c, const ssr_select_options* o, const float** data,
                                 uint32_t* count) {
  if (!i || !c || !data) return bad("ssr_instance_geomorph");
  SelectOptions opt = to_options(o);
  if (Status s = check_options(opt); !s.ok()) return report(s);
  const std::span<const float> g = i->instance->geomorph(to_camera(*c), opt);
  *data = g.data();
  if (count) *count = uint32_t(g.size() / 4);
  return report(Status());
}

const float* ssr_instance_vertices(const ssr_instance* i, uint32_t* count) {
  if (!i) return nullptr;
  if (count) *count = i->instance->vertex_count();
  return i->instance->vertices().data();
}
const uint32_t* ssr_instance_indices(const ssr_instance* i, uint32_t* count) {
  if (!i) return nullptr;
  if (count) *count = 3 * i->instance->face_count();
  return i->instance->indices().data();
}
const uint32_t* ssr_instance_face_ids(const ssr_instance* i, uint32_t* count) {
  if (!i) return nullptr;
  if (count) *count = i->instance->face_count();
  return i->instance->face_ids().data();
}
ssr_result ssr_instance_refresh(ssr_instance* i, const ssr_range** vr, uint32_t* vn, const ssr_range** ir,
                                uint32_t* in) {
  if (!i || !vr || !vn || !ir || !in) return bad("ssr_instance_refresh");
  BufferUpdate u = i->instance->refresh();
  *vr = reinterpret_cast<const ssr_range*>(u.vertex_ranges.data());
  *vn = uint32_t(u.vertex_ranges.size());
  *ir = reinterpret_cast<const ssr_range*>(u.index_ranges.data());
  *in = uint32_t(u.index_ranges.size());
  return report(Status());
}

ssr_result ssr_instance_set_position_overrides(ssr_instance* i, const uint32_t* nodes, const float* xyz,
                                               size_t count) {
  return guard("ssr_instance_set_position_overrides", [&] {
    if (!i || (count > 0 && (!nodes || !xyz))) return bad("ssr_instance_set_position_overrides");
    const uint32_t N = i->instance->hierarchy().node_count();
    for (size_t k = 0; k < count; ++k) {
      if (nodes[k] >= N)
        return report(Status(ErrorCode::kInvalidArgument,
                             "ssr_instance_set_position_overrides: nodes[" + std::to_string(k) + "] = " +
                                 std::to_string(nodes[k]) + " is out of range (node count " + std::to_string(N) + ")"));
      for (size_t c = 3 * k; c < 3 * k + 3; ++c)
        if (!std::isfinite(xyz[c]))
          return report(Status(ErrorCode::kInvalidArgument,
                               "ssr_instance_set_position_overrides: xyz[" + std::to_string(c) + "] is not finite"));
    }
    if (!i->instance->set_position_overrides(std::span<const uint32_t>(nodes, count),
                                             std::span<const float>(xyz, 3 * count)))
      return report(Status(ErrorCode::kOutOfMemory, "ssr_instance_set_position_overrides: out of memory"));
    return report(Status());
  });
}
ssr_result ssr_instance_clear_position_overrides(ssr_instance* i) {
  if (!i) return bad("ssr_instance_clear_position_overrides");
  i->instance->clear_position_overrides();
  return report(Status());
}

uint32_t ssr_instance_position_override_count(const ssr_instance* i) {
  return i ? i->instance->position_override_count() : 0;
}

ssr_result ssr_instance_pick(ssr_instance* i, const float origin[3], const float direction[3], float t_max,
                             ssr_pick_hit* hit) {
  if (!i || !origin || !direction || !hit) return bad("ssr_instance_pick");
  PickHit h;
  Status s = i->instance->pick(origin, direction, t_max, &h);
  *hit = to_hit(h);
  return report(s);
}
// The batch picks convert Embree's PickHit records to ssr_pick_hit in bounded pieces
// (256 rays, or bands of four pixel rows: whole 4×4 packets), not in one buffer of the
// caller's size.
ssr_result ssr_instance_pick_many(ssr_instance* i, const float* origins, size_t origin_stride, const float* directions,
                                  size_t count, float t_max, ssr_pick_hit* hits) {
  return guard("ssr_instance_pick_many", [&] {
    if (!i || (count > 0 && (!origins || !directions || !hits))) return bad("ssr_instance_pick_many");
    constexpr size_t kChunk = 256;
    PickHit h[kChunk];
    for (size_t b = 0; b < count; b += kChunk) {
      const size_t n = std::min(kChunk, count - b);
      Status s = i->instance->pick_many(origins + 3 * origin_stride * b, origin_stride, directions + 3 * b, n, t_max, h);
      if (!s.ok()) return report(s);
      for (size_t k = 0; k < n; ++k) hits[b + k] = to_hit(h[k]);
    }
    return report(Status());
  });
}
ssr_result ssr_instance_pick_pixels(ssr_instance* i, const ssr_camera* c, uint32_t x0, uint32_t y0, uint32_t width,
                                    uint32_t height, ssr_pick_hit* hits) {
  return guard("ssr_instance_pick_pixels", [&] {
    if (!i || !c || !hits) return bad("ssr_instance_pick_pixels");
    const Camera cam = to_camera(*c);
    if (width == 0 || height == 0) {  // nothing to trace: let the C++ call validate the camera
      PickHit none;
      return report(i->instance->pick_pixels(cam, x0, y0, width, height, &none));
    }
    constexpr uint32_t kRows = 4;
    std::vector<PickHit> band(size_t(width) * std::min(kRows, height));
    for (uint32_t y = 0; y < height; y += kRows) {
      const uint32_t rows = std::min(kRows, height - y);
      Status s = i->instance->pick_pixels(cam, x0, y0 + y, width, rows, band.data());
      if (!s.ok()) return report(s);
      for (size_t k = 0; k < size_t(width) * rows; ++k) hits[size_t(y) * width + k] = to_hit(band[k]);
    }
    return report(Status());
  });
}


void ssr_pick_options_default(ssr_pick_options* o) {
  if (!o) return;
  PickOptions d;
  *o = ssr_pick_options{int32_t(d.after_change), d.medium_after_rays_per_face, d.high_after_rays_per_face,
                        d.brute_force_rays};
}
ssr_result ssr_instance_set_pick_options(ssr_instance* i, const ssr_pick_options* o) {
  if (!i || !o) return bad("ssr_instance_set_pick_options");
  // Range-checked here: PickQuality is 8 bits wide, a C int would wrap into a valid value.
  if (o->after_change < SSR_PICK_QUALITY_LOW || o->after_change > SSR_PICK_QUALITY_HIGH)
    return report(Status(ErrorCode::kInvalidArgument, "ssr_instance_set_pick_options: after_change " +
                                                          std::to_string(o->after_change) +
                                                          " is not an SSR_PICK_QUALITY_* value"));
  PickOptions p;
  p.after_change = PickQuality(uint8_t(o->after_change));
  p.medium_after_rays_per_face = o->medium_after_rays_per_face;
  p.high_after_rays_per_face = o->high_after_rays_per_face;
  p.brute_force_rays = o->brute_force_rays;
  return report(i->instance->set_pick_options(p));
}
ssr_result ssr_instance_pick_options(const ssr_instance* i, ssr_pick_options* o) {
  if (!i || !o) return bad("ssr_instance_pick_options");
  const PickOptions p = i->instance->pick_options();
  *o = ssr_pick_options{int32_t(p.after_change), p.medium_after_rays_per_face, p.high_after_rays_per_face,
                        p.brute_force_rays};
  return report(Status());
}
ssr_result ssr_instance_pick_stats(const ssr_instance* i, ssr_pick_stats* o) {
  if (!i || !o) return bad("ssr_instance_pick_stats");
  const PickStats p = i->instance->pick_stats();
  *o = ssr_pick_stats{p.up_to_date ? 1 : 0, int32_t(p.quality), p.rays_on_cut, p.builds, p.upgrades,
                      p.brute_force_rays};
  return report(Status());
}

// ---- ClusterCut ---------------------------------------------------------------------

ssr_result ssr_cluster_cut_create(ssr_hierarchy* h, ssr_cluster_cut** out) {
  return guard("ssr_cluster_cut_create", [&] {
    if (!h || !out) return bad("ssr_cluster_cut_create");
    std::unique_ptr<ClusterCut> cut;
    Status s = ClusterCut::create(h->h, &cut);
    if (!s.ok()) return report(Status(s.code(), "ssr_cluster_cut_create: " + s.message()));
    *out = new ssr_cluster_cut{std::move(cut)};
    return report(Status());
  });
}
void ssr_cluster_cut_release(ssr_cluster_cut* c) { delete c; }

ssr_result ssr_cluster_cut_set_transform(ssr_cluster_cut* c, const float m[16]) {
  if (!c || !m) return bad("ssr_cluster_cut_set_transform");
  c->cut->set_transform(m);
  return report(Status());
}
ssr_result ssr_cluster_cut_select(ssr_cluster_cut* c, const ssr_camera* cam, const ssr_select_options* o,
                                  ssr_cluster_select_stats* stats) {
  if (!c || !cam) return bad("ssr_cluster_cut_select");
  SelectOptions opt = to_options(o);
  if (Status s = check_options(opt); !s.ok())
    return report(Status(s.code(), "ssr_cluster_cut_select: " + s.message()));
  to_cluster_stats(c->cut->select(to_camera(*cam), opt), stats);
  return report(Status());
}
uint32_t ssr_cluster_cut_cluster_count(const ssr_cluster_cut* c) { return c ? c->cut->cluster_count() : 0; }
uint32_t ssr_cluster_cut_face_count(const ssr_cluster_cut* c) { return c ? c->cut->face_count() : 0; }
uint32_t ssr_cluster_cut_front_count(const ssr_cluster_cut* c) { return c ? c->cut->front_count() : 0; }

const uint32_t* ssr_cluster_cut_prefixes(const ssr_cluster_cut* c, uint32_t* count) {
  if (!c) return span_out<uint32_t, uint32_t>({}, count);
  return span_out<uint32_t, uint32_t>(c->cut->prefixes(), count);
}
const uint8_t* ssr_cluster_cut_applied(const ssr_cluster_cut* c, uint32_t* count) {
  if (!c) return span_out<uint8_t, uint8_t>({}, count);
  return span_out<uint8_t, uint8_t>(c->cut->applied(), count);
}
const uint32_t* ssr_cluster_cut_node_clusters(const ssr_cluster_cut* c, uint32_t* count) {
  if (!c) return span_out<uint32_t, uint32_t>({}, count);
  return span_out<uint32_t, uint32_t>(c->cut->node_clusters(), count);
}
const uint8_t* ssr_cluster_cut_culled(const ssr_cluster_cut* c, uint32_t* count) {
  if (!c) return span_out<uint8_t, uint8_t>({}, count);
  return span_out<uint8_t, uint8_t>(c->cut->culled(), count);
}
const float* ssr_cluster_cut_vertices(const ssr_cluster_cut* c, uint32_t* count) {
  if (count) *count = 0;
  if (!c) return nullptr;
  const std::span<const float> v = c->cut->vertices();
  if (count) *count = uint32_t(v.size() / c->cut->hierarchy().vertex_stride());
  return v.data();
}
const uint32_t* ssr_cluster_cut_indices(const ssr_cluster_cut* c, uint32_t* count) {
  if (!c) return span_out<uint32_t, uint32_t>({}, count);
  return span_out<uint32_t, uint32_t>(c->cut->indices(), count);
}
const uint32_t* ssr_cluster_cut_vertex_wedges(const ssr_cluster_cut* c, uint32_t* count) {
  if (!c) return span_out<uint32_t, uint32_t>({}, count);
  return span_out<uint32_t, uint32_t>(c->cut->vertex_wedges(), count);
}
const uint32_t* ssr_cluster_cut_vertex_nodes(const ssr_cluster_cut* c, uint32_t* count) {
  if (!c) return span_out<uint32_t, uint32_t>({}, count);
  return span_out<uint32_t, uint32_t>(c->cut->vertex_nodes(), count);
}
const uint32_t* ssr_cluster_cut_face_ids(const ssr_cluster_cut* c, uint32_t* count) {
  if (!c) return span_out<uint32_t, uint32_t>({}, count);
  return span_out<uint32_t, uint32_t>(c->cut->face_ids(), count);
}
const ssr_draw_range* ssr_cluster_cut_draws(const ssr_cluster_cut* c, uint32_t* count) {
  if (!c) return span_out<DrawRange, ssr_draw_range>({}, count);
  return span_out<DrawRange, ssr_draw_range>(c->cut->draws(), count);
}
ssr_result ssr_cluster_cut_refresh(ssr_cluster_cut* c, const ssr_range** vr, uint32_t* vn, const ssr_range** ir,
                                   uint32_t* in) {
  if (!c || !vr || !vn || !ir || !in) return bad("ssr_cluster_cut_refresh");
  const BufferUpdate u = c->cut->refresh();
  *vr = reinterpret_cast<const ssr_range*>(u.vertex_ranges.data());
  *vn = uint32_t(u.vertex_ranges.size());
  *ir = reinterpret_cast<const ssr_range*>(u.index_ranges.data());
  *in = uint32_t(u.index_ranges.size());
  return report(Status());
}
uint32_t ssr_cluster_cut_count_turned_faces(const ssr_cluster_cut* c) { return c ? c->cut->count_turned_faces() : 0; }

}  // extern "C"
