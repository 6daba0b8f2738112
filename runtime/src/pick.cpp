// Ray picking against an instance's current cut with Embree 3 (Wald et al. 2014).
//
// The scene is one triangle geometry whose vertex and index buffers are the instance's own
// render buffers, shared (Embree reads them in place: the vertex buffer's stride is the
// render stride and it keeps one spare vertex, so Embree's 16-byte reads of the last
// vertex stay inside it). Scene and geometry live as long as the instance's picker, or
// until the build quality moves to another Embree device (below). The first pick after a split or collapse updates them in place: the shared buffers are
// re-declared only when their item count (or address) changed, otherwise marked with
// rtcUpdateGeometryBuffer, then geometry and scene are committed again. Refit
// (RTC_BUILD_QUALITY_REFIT) is not used: it needs an unchanged topology, and every cut
// change replaces faces (positions change alone only through position overrides, an
// editor's drag, which rebuild too; geomorphs are a separate buffer). The ray is taken to
// model space with the inverse of the instance's transform (cached in the picker), which
// keeps t.
//
// Build quality (PickOptions): the scene is RTC_SCENE_FLAG_DYNAMIC (and
// RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION, for the per-ray prefetch below) and built after a cut
// change at RTC_BUILD_QUALITY_LOW (Embree's morton builder, ~0.1 µs per face), which keeps
// the update of an interactive pick cheap. Incoherent rays then cost ~440 ns each on the
// 1.11M mesh's 90k-face cut, almost all of it Embree's traversal. kMedium is Embree's HIGH
// build with spatial pre-splits (device option presplits=1, up to 1.5× the faces): it traces
// as fast as Embree's default HIGH build (SAH cost 13.4 against 14.3; binned SAH, the
// former kMedium, 18.6) for ~1/4 of its build time (~60 ms at 90k faces), 1.7-1.9× LOW's
// rays. kHigh is the full spatial-split build with up to 2× the faces replicated (Embree's
// default 1.2×; SAH cost 12.1): ~5 % faster again for ~5× kMedium's build (~320 ms).
// Embree takes these builder settings per device, so the picker keeps one device per
// setting (kDeviceConfig; a device costs ~0.1 ms and ~0.1 MB) and moves to a fresh scene
// when the quality changes device: a fresh scene builds as fast as a rebuilt one, and
// neither the scene flag DYNAMIC nor the geometry's own quality changes a HIGH build.
// The picker counts the rays traced against the current cut and rebuilds at kMedium, then
// kHigh, once the count reaches the measured break-even (build time over the time saved per
// ray, in rays per face of the cut): a ski-rental rule, so a caller whose rays stop right
// after a rebuild pays at most about twice the cheaper choice in hindsight. The count
// includes the rays of the call about to be traced, so one large pick_many is traced on the
// scene it pays for. pick_pixels' coherent rays count 1/8: each costs ~1/5 of an incoherent
// one and a better scene saves them only 5-20 % (one 1920×1080 viewport at 121k faces:
// 12.2 M rays/s at LOW against 10.2 with a rebuild triggered at a quarter weight). Ray
// streams and packets for incoherent rays were measured and not kept (bench/RESULTS.md,
// session 7): rtcIntersect1M traces as fast as rtcIntersect1, and 16-ray packets of rays
// sorted by direction octant and Morton code win only for batches of ~16k rays or more at
// LOW (about even at HIGH); in pick_many's 1024-ray chunks they lose 4-50 %.
//
// The per-ray path (sessions 8-9): pick() traces its ray itself (not through pick_many); its
// common case is one inline test (the transform's serial, InstanceData::transform_serial,
// against the one its cached inverse was computed for, instead of comparing the 64-byte
// matrix; then current(): cut version and a precomputed ray count for the next upgrade, no
// floating-point threshold per ray) and returns an ok Status made in place; the identity
// transform skips the double-precision world → model product (it would give the same
// floats). The slot → face lookup of the hit (a random read of slot_face after Embree's
// traversal has evicted it: 4-8 % of a ray on the 1.11M mesh's cut) is prefetched during the
// traversal: pick() and pick_many() pass Embree a context filter
// (RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION) that accepts every candidate hit and prefetches its
// slot's entry. Same process, one scene: on the 90.7k-face cut 1.035 against the filter off
// (1.037 for no lookup at all; the filter's call itself ~1.00), on the 265k-face cut the bench
// selects since the fold-over fix 1.012-1.015 (no lookup: 1.06-1.08; the prefetch comes too
// late there, and that lookup is most of what pick() still loses to bare rtcIntersect1 on the
// same scene; on the 90.7k cut ~1-2 % is left). The filter changes which of two faces at
// exactly the same t a ray reports (a shared edge: 114 of the bench's 200k rays), nothing
// else; pick_pixels' coherent packets do not use it. Measured and not kept (bench/RESULTS.md,
// session 9): a private slot → face copy on a transparent huge page (1.00-1.02), primID = face
// id through an index buffer over all faces of the mesh (the build walks them all: the kLow
// update 3.2× slower), Embree's indexed layouts (bvh8/bvh4/qbvh8.triangle4i: 0.47-0.64×).
//
// Brute force after a cut change (PickOptions::brute_force_rays, session 9): the first rays
// of pick() and pick_many() on a new cut are tested against every face of the cut's index
// buffer (Möller & Trumbore 1997, vertices prefetched 16 faces ahead) instead of building a
// scene: ~20-30 ns per face per ray against ~90-110 ns per face for the kLow build (8.7
// against 32.5 ms at 293k faces), so the default of 4 rays is the ski-rental count, and a
// hover pick per frame while the view moves costs ~1/4 of a build. The rays count toward the
// upgrades once the scene is built.
//
// pick_pixels: primary rays of a pixel rectangle, unprojected through the inverse of
// projection × view, traced in 4×4 pixel tiles as rtcIntersect16 packets with the
// coherent-rays context flag, so neighbouring rays share the BVH traversal (Wald et al.
// 2001's packet tracing, as Embree implements it).
#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <vector>

#include "internal.h"

namespace semisimp::runtime {
namespace {

// Embree device configurations (rtcNewDevice), one per builder setting: one build thread
// (the caller's: instances are picked on different threads at once), and the spatial-split
// SAH builder tuned per quality. [0] builds kLow (morton) and kMedium (RTC_BUILD_QUALITY_HIGH
// with spatial pre-splits, up to 1.5× the primitives); [1] builds kHigh (the full
// spatial-split SAH, up to 2× the primitives; Embree's default is 1.2×). Measured on the
// 1.11M mesh's 90.7k-face cut, same process, alternated (bench/RESULTS.md, session 8): the
// pre-split build traces as fast as the default HIGH build for ~1/4 of its build time, and
// 2× replications trace ~5-9 % faster than 1.2× for ~1.45× the build (more than 2×: no gain).
constexpr const char* kDeviceConfig[2] = {"threads=1,presplits=1,max_spatial_split_replications=1.5",
                                          "threads=1,max_spatial_split_replications=2"};

int device_of(PickQuality q) { return q == PickQuality::kHigh ? 1 : 0; }

struct Picker {
  RTCDevice devices[2] = {};   // kDeviceConfig, created when first needed
  RTCScene scene = nullptr;
  int scene_device = 0;        // the device the scene and geometry belong to
  RTCGeometry geom = nullptr;  // owned by the scene
  const void* vptr = nullptr;  // shared buffers as last declared to Embree
  const void* iptr = nullptr;
  uint32_t vcount = 0, fcount = 0;
  std::vector<RTCRayHit> batch;  // pick_many scratch
  uint64_t transform_serial = ~uint64_t(0);  // InstanceData::transform_serial `inverse` was computed for
  double inverse[12] = {};       // the transform's affine inverse (invert_affine), when inverse_ok
  bool inverse_ok = false;
  bool identity = false;         // the transform is the identity: rays are used as given
  PickOptions options;
  PickQuality quality = PickQuality::kLow;  // of the scene's last build
  uint64_t rays_on_cut = 0;                 // counted since the cut's build (PickOptions)
  // rays_on_cut at which the options ask for a better scene (wanted_quality rises above
  // `quality`); 0 forces the full check (after set_pick_options).
  uint64_t next_upgrade = 0;
  uint64_t builds = 0, upgrades = 0;
  // PickOptions::brute_force_rays: the cut version brute_rays counts rays on (those traced
  // by brute force since it changed), and the lifetime total.
  uint64_t brute_version = ~uint64_t(0), brute_rays = 0, brute_total = 0;
  ~Picker() {
    if (scene) rtcReleaseScene(scene);
    for (RTCDevice d : devices)
      if (d) rtcReleaseDevice(d);
  }
};

// Inverse of the affine part of a column-major 4×4; false when singular.
bool invert_affine(const float m[16], double inv[12]) {
  const double a = m[0], b = m[4], c = m[8], d = m[1], e = m[5], f = m[9], g = m[2], h = m[6], i = m[10];
  const double A = e * i - f * h, B = -(d * i - f * g), C = d * h - e * g;
  const double det = a * A + b * B + c * C;
  if (!(std::fabs(det) > 0)) return false;
  const double r[9] = {A / det, -(b * i - c * h) / det, (b * f - c * e) / det,
                       B / det, (a * i - c * g) / det,  -(a * f - c * d) / det,
                       C / det, -(a * h - b * g) / det, (a * e - b * d) / det};
  for (int k = 0; k < 9; ++k) inv[k] = r[k];  // row-major 3×3
  for (int row = 0; row < 3; ++row)
    inv[9 + row] = -(r[3 * row] * m[12] + r[3 * row + 1] * m[13] + r[3 * row + 2] * m[14]);
  return true;
}

constexpr float kIdentity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

// World → model space for one call: the inverse of the instance's transform, or nothing to
// do for the identity (the double path would give the same floats for finite rays).
struct ToModel {
  const double* inv = nullptr;
  bool identity = false;
};

// The inverse of the instance's transform: cached in the picker (a pick per mouse event
// should not redo a 3×3 inverse in double); false when singular.
bool model_inverse(const InstanceData& s, double scratch[12], ToModel* out) {
  Picker* p = static_cast<Picker*>(s.picker.get());
  if (!p) {
    out->inv = scratch;
    out->identity = std::memcmp(s.model, kIdentity, sizeof kIdentity) == 0;
    return invert_affine(s.model, scratch);
  }
  if (p->transform_serial != s.transform_serial) {
    p->inverse_ok = invert_affine(s.model, p->inverse);
    p->identity = std::memcmp(s.model, kIdentity, sizeof kIdentity) == 0;
    p->transform_serial = s.transform_serial;
  }
  out->inv = p->inverse;
  out->identity = p->identity;
  return p->inverse_ok;
}

Picker* picker_of(InstanceData& s) {
  if (!s.picker) s.picker = std::make_shared<Picker>();
  return static_cast<Picker*>(s.picker.get());
}

uint64_t cut_version(const InstanceData& s) { return s.counters.splits + s.counters.collapses + s.geometry_serial; }

// kMedium and kHigh are both Embree's HIGH build, on devices configured differently.
RTCBuildQuality embree_quality(PickQuality q) {
  return q == PickQuality::kLow ? RTC_BUILD_QUALITY_LOW : RTC_BUILD_QUALITY_HIGH;
}

// The quality the options ask for after `rays` rays against a cut of `faces` faces.
PickQuality wanted_quality(const PickOptions& o, uint64_t rays, uint32_t faces) {
  PickQuality q = o.after_change;
  const double r = double(rays), f = double(faces);
  if (o.medium_after_rays_per_face > 0 && r >= double(o.medium_after_rays_per_face) * f)
    q = std::max(q, PickQuality::kMedium);
  if (o.high_after_rays_per_face > 0 && r >= double(o.high_after_rays_per_face) * f) q = PickQuality::kHigh;
  return q;
}

// The smallest ray count at which wanted_quality(o, count, faces) exceeds `q` (~0: never).
uint64_t next_upgrade(const PickOptions& o, PickQuality q, uint32_t faces) {
  uint64_t next = ~uint64_t(0);
  const auto at = [&](float per_face) {  // the first integer r with double(r) >= per_face · faces
    const double x = std::ceil(double(per_face) * double(faces));
    next = std::min(next, x >= 1.8e19 ? ~uint64_t(0) : uint64_t(x));
  };
  if (q < PickQuality::kMedium && o.medium_after_rays_per_face > 0) at(o.medium_after_rays_per_face);
  if (q < PickQuality::kHigh && o.high_after_rays_per_face > 0) at(o.high_after_rays_per_face);
  return next;
}

// up_to_date's common case, inline in the per-ray path: the scene shows the current cut
// and the `rays` more do not reach the next upgrade; counts them.
inline Picker* current(InstanceData& s, uint64_t rays) {
  Picker* p = static_cast<Picker*>(s.picker.get());
  if (!p || !p->scene || s.picker_version != cut_version(s) || p->rays_on_cut + rays >= p->next_upgrade) return nullptr;
  p->rays_on_cut += rays;
  return p;
}

// Brings the picker's scene up to the current cut, at the quality the options ask for once
// `rays` more rays are counted against it (and counts them); nullptr with *status set on
// failure.
Picker* up_to_date(InstanceData& s, uint64_t rays, Status* status) {
  if (Picker* p = current(s, rays)) return p;
  Picker& p = *picker_of(s);
  const uint64_t version = cut_version(s);
  const bool stale = !p.scene || s.picker_version != version;
  const uint64_t counted = (stale ? (p.brute_version == version ? p.brute_rays : 0) : p.rays_on_cut) + rays;
  const PickQuality want =
      std::max(stale ? PickQuality::kLow : p.quality, wanted_quality(p.options, counted, s.face_count));
  if (!stale && want <= p.quality) {
    p.rays_on_cut = counted;
    p.next_upgrade = next_upgrade(p.options, p.quality, s.face_count);
    return &p;
  }
  const int dev = device_of(want);
  if (!p.devices[dev]) {
    p.devices[dev] = rtcNewDevice(kDeviceConfig[dev]);
    if (!p.devices[dev]) {
      *status = Status(ErrorCode::kInternal, "pick: rtcNewDevice failed");
      return nullptr;
    }
  }
  if (p.scene && p.scene_device != dev) {  // Embree objects do not move between devices
    rtcReleaseScene(p.scene);
    p.scene = nullptr;
  }
  const bool fresh = !p.scene;
  if (fresh) {
    p.scene = rtcNewScene(p.devices[dev]);
    p.scene_device = dev;
    rtcSetSceneFlags(p.scene, RTC_SCENE_FLAG_DYNAMIC | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
    p.geom = rtcNewGeometry(p.devices[dev], RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcAttachGeometry(p.scene, p.geom);
    rtcReleaseGeometry(p.geom);  // the scene holds it
    p.vptr = p.iptr = nullptr;
    p.vcount = p.fcount = 0;
    p.quality = PickQuality::kLow;
    rtcSetSceneBuildQuality(p.scene, RTC_BUILD_QUALITY_LOW);
    rtcSetGeometryBuildQuality(p.geom, RTC_BUILD_QUALITY_LOW);
  }
  if (want != p.quality) {  // Embree re-creates its acceleration structure at the next commit
    rtcSetSceneBuildQuality(p.scene, embree_quality(want));
    rtcSetGeometryBuildQuality(p.geom, embree_quality(want));
  }
  if (stale || fresh) {
    if (p.vptr != s.vertices.data() || p.vcount != s.vertex_count) {
      rtcSetSharedGeometryBuffer(p.geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, s.vertices.data(), 0,
                                 sizeof(float) * s.h->stride, s.vertex_count);
      p.vptr = s.vertices.data();
      p.vcount = s.vertex_count;
    } else {
      rtcUpdateGeometryBuffer(p.geom, RTC_BUFFER_TYPE_VERTEX, 0);
    }
    if (p.iptr != s.indices.data() || p.fcount != s.face_count) {
      rtcSetSharedGeometryBuffer(p.geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, s.indices.data(), 0,
                                 3 * sizeof(uint32_t), s.face_count);
      p.iptr = s.indices.data();
      p.fcount = s.face_count;
    } else {
      rtcUpdateGeometryBuffer(p.geom, RTC_BUFFER_TYPE_INDEX, 0);
    }
  }
  rtcCommitGeometry(p.geom);
  rtcCommitScene(p.scene);
  if (rtcGetDeviceError(p.devices[dev]) != RTC_ERROR_NONE) {
    rtcReleaseScene(p.scene);
    p.scene = nullptr;
    p.geom = nullptr;
    s.picker_version = ~uint64_t(0);
    *status = Status(ErrorCode::kInternal, "pick: Embree could not build the scene");
    return nullptr;
  }
  p.quality = want;
  ++(stale ? p.builds : p.upgrades);
  p.rays_on_cut = counted;
  p.next_upgrade = next_upgrade(p.options, p.quality, s.face_count);
  s.picker_version = version;
  return &p;
}

void to_model(const ToModel& m, const float origin[3], const float direction[3], float t_max, RTCRayHit* rh) {
  float o[3], d[3];
  if (m.identity) {
    for (int r = 0; r < 3; ++r) o[r] = origin[r], d[r] = direction[r];
  } else {
    const double* inv = m.inv;
    for (int r = 0; r < 3; ++r) {
      o[r] = float(inv[3 * r] * origin[0] + inv[3 * r + 1] * origin[1] + inv[3 * r + 2] * origin[2] + inv[9 + r]);
      d[r] = float(inv[3 * r] * direction[0] + inv[3 * r + 1] * direction[1] + inv[3 * r + 2] * direction[2]);
    }
  }
  rh->ray.org_x = o[0], rh->ray.org_y = o[1], rh->ray.org_z = o[2];
  rh->ray.dir_x = d[0], rh->ray.dir_y = d[1], rh->ray.dir_z = d[2];
  rh->ray.tnear = 0;
  rh->ray.tfar = t_max;
  rh->ray.time = 0;
  rh->ray.mask = ~0u;
  rh->ray.id = 0;
  rh->ray.flags = 0;
  rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

void to_hit(const InstanceData& s, const RTCRayHit& rh, PickHit* hit) {
  *hit = PickHit{};
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return;
  hit->hit = true;
  hit->face_slot = rh.hit.primID;
  hit->face = s.slot_face[rh.hit.primID];
  hit->t = rh.ray.tfar;
  hit->u = rh.hit.u;
  hit->v = rh.hit.v;
}

// The intersect context of pick() and pick_many(): Embree's, extended with the face table
// the hit's slot is looked up in (Embree hands the filter the context it was given, so the
// filter may read what follows it: the documented way to pass data to a filter).
struct PickContext {
  RTCIntersectContext embree;  // first: what Embree sees
  const uint32_t* slot_face;
};

// Context filter (RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION): Embree calls it for every
// candidate hit, closer than the ray's tfar, during the traversal. It accepts every hit
// (valid[] left as is) and prefetches the candidate's slot → face entry, so the lookup after
// the traversal finds it in cache instead of waiting for a line the traversal evicted.
void prefetch_face(const RTCFilterFunctionNArguments* args) {
  const uint32_t* table = reinterpret_cast<const PickContext*>(args->context)->slot_face;
  for (unsigned i = 0; i < args->N; ++i)
    if (args->valid[i]) __builtin_prefetch(table + RTCHitN_primID(args->hit, args->N, i));
}

void init_context(const InstanceData& s, PickContext* c) {
  rtcInitIntersectContext(&c->embree);
  c->embree.filter = prefetch_face;
  c->slot_face = s.slot_face.data();
}

// World point of NDC (x, y, z) through the column-major inverse of projection × view.
bool unproject(const double inv[16], double x, double y, double z, double out[3]) {
  double p[4];
  for (int r = 0; r < 4; ++r) p[r] = inv[r] * x + inv[4 + r] * y + inv[8 + r] * z + inv[12 + r];
  if (!(std::fabs(p[3]) > 0)) return false;
  for (int r = 0; r < 3; ++r) out[r] = p[r] / p[3];
  return true;
}

}  // namespace

Status Instance::pick_pixels(const Camera& camera, uint32_t x0, uint32_t y0, uint32_t width, uint32_t height,
                             PickHit* hits) noexcept {
  const size_t count = size_t(width) * height;
  if (count == 0) return Status();
  if (!hits) return Status(ErrorCode::kInvalidArgument, "pick_pixels: null argument");
  for (size_t i = 0; i < count; ++i) hits[i] = PickHit{};
  if (!(camera.viewport_width > 0) || !(camera.viewport_height > 0))
    return Status(ErrorCode::kInvalidArgument, "pick_pixels: the viewport is empty");
  InstanceData& s = *d_;
  double inv_model[12], pv[16], inv_pv[16];
  if (!invert_affine(s.model, inv_model))
    return Status(ErrorCode::kInvalidArgument, "pick_pixels: the transform is singular");
  const ToModel to_model_space{inv_model, false};
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) {
      double v = 0;
      for (int k = 0; k < 4; ++k) v += double(camera.projection[4 * k + r]) * camera.view[4 * c + k];
      pv[4 * c + r] = v;
    }
  if (!invert4x4(pv, inv_pv)) return Status(ErrorCode::kInvalidArgument, "pick_pixels: the camera is singular");
  if (s.face_count == 0) return Status();
  try {
    Status st;
    Picker* p = up_to_date(s, (count + 7) / 8, &st);  // coherent packet rays count 1/8 (PickOptions)
    if (!p) return st;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    const double sx = 2.0 / camera.viewport_width, sy = 2.0 / camera.viewport_height;
    alignas(64) RTCRayHit16 packet;
    alignas(64) int valid[16];
    RTCRayHit one;
    for (uint32_t ty = 0; ty < height; ty += 4)
      for (uint32_t tx = 0; tx < width; tx += 4) {
        for (int k = 0; k < 16; ++k) {
          const uint32_t dx = tx + (k & 3), dy = ty + (k >> 2);
          valid[k] = 0;
          packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
          packet.ray.tnear[k] = 0;
          packet.ray.tfar[k] = -1;  // inactive lanes
          packet.ray.org_x[k] = packet.ray.org_y[k] = packet.ray.org_z[k] = 0;
          packet.ray.dir_x[k] = packet.ray.dir_y[k] = 0;
          packet.ray.dir_z[k] = 1;
          packet.ray.time[k] = 0;
          packet.ray.mask[k] = ~0u;
          packet.ray.id[k] = 0;
          packet.ray.flags[k] = 0;
          if (dx >= width || dy >= height) continue;
          const double nx = (double(x0) + dx + 0.5) * sx - 1, ny = 1 - (double(y0) + dy + 0.5) * sy;
          double a[3], b[3];
          if (!unproject(inv_pv, nx, ny, -1, a) || !unproject(inv_pv, nx, ny, 1, b)) continue;
          float o[3], d[3];
          double len = 0;
          for (int c = 0; c < 3; ++c) len += (b[c] - a[c]) * (b[c] - a[c]);
          len = std::sqrt(len);
          if (!(len > 0)) continue;
          for (int c = 0; c < 3; ++c) {
            o[c] = float(a[c]);
            d[c] = float((b[c] - a[c]) / len);
          }
          to_model(to_model_space, o, d, float(len), &one);
          packet.ray.org_x[k] = one.ray.org_x, packet.ray.org_y[k] = one.ray.org_y, packet.ray.org_z[k] = one.ray.org_z;
          packet.ray.dir_x[k] = one.ray.dir_x, packet.ray.dir_y[k] = one.ray.dir_y, packet.ray.dir_z[k] = one.ray.dir_z;
          packet.ray.tfar[k] = one.ray.tfar;
          valid[k] = -1;
        }
        rtcIntersect16(valid, p->scene, &ctx, &packet);
        for (int k = 0; k < 16; ++k) {
          if (!valid[k] || packet.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
          const uint32_t dx = tx + (k & 3), dy = ty + (k >> 2);
          PickHit& h = hits[size_t(dy) * width + dx];
          h.hit = true;
          h.face_slot = packet.hit.primID[k];
          h.face = s.slot_face[h.face_slot];
          h.t = packet.ray.tfar[k];
          h.u = packet.hit.u[k];
          h.v = packet.hit.v[k];
        }
      }
    return Status();
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kOutOfMemory, "pick_pixels: out of memory");
  } catch (...) {
    return Status(ErrorCode::kInternal, "pick_pixels: unexpected exception");
  }
}

namespace {

// PickOptions::brute_force_rays: whether the `rays` of this call are traced against every
// face, the scene not showing the current cut and the rays since the cut changed (these
// included) not passing the option's count; counts them if so.
bool brute_force(InstanceData& s, uint64_t rays) {
  Picker& p = *picker_of(s);
  const uint64_t version = cut_version(s);
  if (p.scene && s.picker_version == version) return false;
  if (p.brute_version != version) {
    p.brute_version = version;
    p.brute_rays = 0;
  }
  if (p.brute_rays + rays > p.options.brute_force_rays) return false;
  p.brute_rays += rays;
  p.brute_total += rays;
  return true;
}

// One model-space ray against every face of the cut (Möller & Trumbore 1997, single
// precision, both sides): the nearest hit with 0 <= t < tfar, ties to the lower slot; u, v
// are the barycentrics of corners 1 and 2 as Embree reports them. Sets rh's hit fields and
// tfar as rtcIntersect1 would.
void trace_brute(const InstanceData& s, RTCRayHit* rh) {
  const float* V = s.vertices.data();
  const uint32_t* I = s.indices.data();
  const size_t stride = s.h->stride;
  const float o[3] = {rh->ray.org_x, rh->ray.org_y, rh->ray.org_z};
  const float d[3] = {rh->ray.dir_x, rh->ray.dir_y, rh->ray.dir_z};
  float best = rh->ray.tfar, bu = 0, bv = 0;
  uint32_t best_slot = kNone;
  constexpr uint32_t kAhead = 16;  // faces whose vertices are fetched ahead (random lines)
  for (uint32_t f = 0; f < s.face_count; ++f) {
    if (f + kAhead < s.face_count)
      for (int k = 0; k < 3; ++k) __builtin_prefetch(V + I[3 * size_t(f + kAhead) + k] * stride);
    const float* a = V + I[3 * size_t(f)] * stride;
    const float* b = V + I[3 * size_t(f) + 1] * stride;
    const float* c = V + I[3 * size_t(f) + 2] * stride;
    const float e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const float pv[3] = {d[1] * e2[2] - d[2] * e2[1], d[2] * e2[0] - d[0] * e2[2], d[0] * e2[1] - d[1] * e2[0]};
    const float det = e1[0] * pv[0] + e1[1] * pv[1] + e1[2] * pv[2];
    if (det == 0) continue;
    const float inv = 1 / det;
    const float tv[3] = {o[0] - a[0], o[1] - a[1], o[2] - a[2]};
    const float u = (tv[0] * pv[0] + tv[1] * pv[1] + tv[2] * pv[2]) * inv;
    if (!(u >= 0 && u <= 1)) continue;
    const float qv[3] = {tv[1] * e1[2] - tv[2] * e1[1], tv[2] * e1[0] - tv[0] * e1[2], tv[0] * e1[1] - tv[1] * e1[0]};
    const float v = (d[0] * qv[0] + d[1] * qv[1] + d[2] * qv[2]) * inv;
    if (!(v >= 0 && u + v <= 1)) continue;
    const float t = (e2[0] * qv[0] + e2[1] * qv[1] + e2[2] * qv[2]) * inv;
    if (t >= rh->ray.tnear && t < best) {
      best = t;
      best_slot = f;
      bu = u;
      bv = v;
    }
  }
  if (best_slot == kNone) return;
  rh->ray.tfar = best;
  rh->hit.geomID = 0;
  rh->hit.primID = best_slot;
  rh->hit.u = bu;
  rh->hit.v = bv;
}

// What pick() and pick_many() do first: the transform's inverse (`scratch` holds it when
// the instance has no picker yet) and the scene brought up to date for `rays` more rays, or
// *brute set when they are traced against every face instead (PickOptions::brute_force_rays).
// *p is null when there is nothing to trace (no face), on failure (the status says) or with
// *brute.
Status prepare(InstanceData& s, uint64_t rays, double scratch[12], ToModel* m, Picker** p, bool* brute) noexcept {
  *p = nullptr;
  *brute = false;
  if (!model_inverse(s, scratch, m)) return Status(ErrorCode::kInvalidArgument, "pick: the transform is singular");
  if (s.face_count == 0) return Status();
  try {
    if ((*brute = brute_force(s, rays))) return Status();
    Status st;
    *p = up_to_date(s, rays, &st);
    return st;
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kOutOfMemory, "pick: out of memory");
  } catch (...) {
    return Status(ErrorCode::kInternal, "pick: unexpected exception");
  }
}

// One ray through rtcIntersect1, without the stream set-up.
void trace_one(const InstanceData& s, const Picker& p, const ToModel& m, const float origin[3],
               const float direction[3], float t_max, PickHit* hit) {
  PickContext ctx;
  init_context(s, &ctx);
  RTCRayHit rh;
  to_model(m, origin, direction, t_max, &rh);
  rtcIntersect1(p.scene, &ctx.embree, &rh);
  to_hit(s, rh, hit);
}

}  // namespace

// The single-ray path, kept short: with the transform's inverse cached (one serial compared)
// and the scene current (current()) a ray costs these checks, one rtcIntersect1 and the
// slot → face lookup, and returns an ok Status made in place; anything else takes prepare().
Status Instance::pick(const float origin[3], const float direction[3], float t_max, PickHit* hit) noexcept {
  if (!origin || !direction || !hit) return Status(ErrorCode::kInvalidArgument, "pick: null argument");
  *hit = PickHit{};
  InstanceData& s = *d_;
  if (Picker* p = static_cast<Picker*>(s.picker.get());
      p && p->transform_serial == s.transform_serial && p->inverse_ok && s.face_count != 0 && (p = current(s, 1))) {
    trace_one(s, *p, ToModel{p->inverse, p->identity}, origin, direction, t_max, hit);
    return Status();
  }
  double scratch[12];
  ToModel m;
  Picker* p;
  bool brute;
  const Status st = prepare(s, 1, scratch, &m, &p, &brute);
  if (p) {
    trace_one(s, *p, m, origin, direction, t_max, hit);
  } else if (brute) {
    RTCRayHit rh;
    to_model(m, origin, direction, t_max, &rh);
    trace_brute(s, &rh);
    to_hit(s, rh, hit);
  }
  return st;
}

Status Instance::pick_many(const float* origins, size_t origin_stride, const float* directions, size_t count,
                           float t_max, PickHit* hits) noexcept {
  if (count == 0) return Status();
  if (!origins || !directions || !hits) return Status(ErrorCode::kInvalidArgument, "pick: null argument");
  for (size_t i = 0; i < count; ++i) hits[i] = PickHit{};
  InstanceData& s = *d_;
  double scratch[12];
  ToModel m;
  Picker* p;
  bool brute;
  const Status st = prepare(s, count, scratch, &m, &p, &brute);
  if (brute) {
    for (size_t i = 0; i < count; ++i) {
      RTCRayHit rh;
      to_model(m, origins + 3 * origin_stride * i, directions + 3 * i, t_max, &rh);
      trace_brute(s, &rh);
      to_hit(s, rh, &hits[i]);
    }
    return st;
  }
  if (!p) return st;
  if (count == 1) {
    trace_one(s, *p, m, origins, directions, t_max, hits);
    return st;
  }
  try {
    PickContext ctx;
    init_context(s, &ctx);
    constexpr size_t kChunk = 1024;
    p->batch.resize(std::min(count, kChunk));
    for (size_t b = 0; b < count; b += kChunk) {
      const size_t n = std::min(kChunk, count - b);
      for (size_t i = 0; i < n; ++i)
        to_model(m, origins + 3 * origin_stride * (b + i), directions + 3 * (b + i), t_max, &p->batch[i]);
      rtcIntersect1M(p->scene, &ctx.embree, p->batch.data(), unsigned(n), sizeof(RTCRayHit));
      for (size_t i = 0; i < n; ++i) to_hit(s, p->batch[i], &hits[b + i]);
    }
    return Status();
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kOutOfMemory, "pick: out of memory");
  } catch (...) {
    return Status(ErrorCode::kInternal, "pick: unexpected exception");
  }
}

Status Instance::set_pick_options(const PickOptions& options) noexcept {
  const auto bad = [](float x) { return !std::isfinite(x) || x < 0; };
  if (bad(options.medium_after_rays_per_face) || bad(options.high_after_rays_per_face))
    return Status(ErrorCode::kInvalidArgument,
                  "set_pick_options: a rays-per-face threshold is negative or not finite (expected >= 0; 0 = never)");
  if (options.after_change != PickQuality::kLow && options.after_change != PickQuality::kMedium &&
      options.after_change != PickQuality::kHigh)
    return Status(ErrorCode::kInvalidArgument, "set_pick_options: after_change is not a PickQuality");
  try {
    Picker* p = picker_of(*d_);
    p->options = options;
    p->next_upgrade = 0;  // the next pick checks the new thresholds
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kOutOfMemory, "set_pick_options: out of memory");
  }
  return Status();
}

PickOptions Instance::pick_options() const noexcept {
  const Picker* p = static_cast<const Picker*>(d_->picker.get());
  return p ? p->options : PickOptions{};
}

PickStats Instance::pick_stats() const noexcept {
  PickStats st;
  const Picker* p = static_cast<const Picker*>(d_->picker.get());
  if (!p) return st;
  st.up_to_date = p->scene && d_->picker_version == cut_version(*d_);
  st.quality = p->quality;
  st.rays_on_cut = p->rays_on_cut;
  st.builds = p->builds;
  st.upgrades = p->upgrades;
  st.brute_force_rays = p->brute_total;
  return st;
}

}  // namespace semisimp::runtime
