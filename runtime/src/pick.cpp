// Ray picking against an instance's current cut with Embree 3 (Wald et al. 2014).
//
// The scene is one triangle geometry whose vertex and index buffers are the instance's own
// render buffers, shared (Embree reads them in place: the vertex buffer's stride is the
// render stride and it keeps one spare vertex, so Embree's 16-byte reads of the last
// vertex stay inside it). It is rebuilt lazily: the first pick after a split or collapse
// commits it again (O(faces)); picks on an unchanged cut cost one traversal. The ray is
// taken to model space with the inverse of the instance's transform, which keeps t.
#include <embree3/rtcore.h>

#include <cmath>
#include <limits>
#include <new>

#include "internal.h"

namespace semisimp::runtime {
namespace {

struct Picker {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Picker() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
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

}  // namespace

Status Instance::pick(const float origin[3], const float direction[3], float t_max, PickHit* hit) noexcept {
  if (!origin || !direction || !hit) return Status(ErrorCode::kInvalidArgument, "pick: null argument");
  *hit = PickHit{};
  InstanceData& s = *d_;
  double inv[12];
  if (!invert_affine(s.model, inv)) return Status(ErrorCode::kInvalidArgument, "pick: the transform is singular");
  if (s.face_count == 0) return Status();
  try {
    if (!s.picker) {
      auto p = std::make_shared<Picker>();
      p->device = rtcNewDevice("threads=1");
      if (!p->device) return Status(ErrorCode::kInternal, "pick: rtcNewDevice failed");
      s.picker = p;
    }
    Picker& p = *static_cast<Picker*>(s.picker.get());
    const uint64_t version = s.counters.splits + s.counters.collapses;
    if (!p.scene || s.picker_version != version) {
      if (p.scene) rtcReleaseScene(p.scene);
      p.scene = rtcNewScene(p.device);
      RTCGeometry g = rtcNewGeometry(p.device, RTC_GEOMETRY_TYPE_TRIANGLE);
      rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, s.vertices.data(), 0,
                                 sizeof(float) * s.h->stride, s.vertex_count);
      rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, s.indices.data(), 0,
                                 3 * sizeof(uint32_t), s.face_count);
      rtcCommitGeometry(g);
      rtcAttachGeometry(p.scene, g);
      rtcReleaseGeometry(g);
      rtcCommitScene(p.scene);
      if (rtcGetDeviceError(p.device) != RTC_ERROR_NONE) {
        rtcReleaseScene(p.scene);
        p.scene = nullptr;
        return Status(ErrorCode::kInternal, "pick: Embree could not build the scene");
      }
      s.picker_version = version;
    }
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh{};
    float o[3], d[3];
    for (int r = 0; r < 3; ++r) {
      o[r] = float(inv[3 * r] * origin[0] + inv[3 * r + 1] * origin[1] + inv[3 * r + 2] * origin[2] + inv[9 + r]);
      d[r] = float(inv[3 * r] * direction[0] + inv[3 * r + 1] * direction[1] + inv[3 * r + 2] * direction[2]);
    }
    rh.ray.org_x = o[0], rh.ray.org_y = o[1], rh.ray.org_z = o[2];
    rh.ray.dir_x = d[0], rh.ray.dir_y = d[1], rh.ray.dir_z = d[2];
    rh.ray.tnear = 0;
    rh.ray.tfar = t_max;
    rh.ray.mask = ~0u;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(p.scene, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return Status();
    hit->hit = true;
    hit->face_slot = rh.hit.primID;
    hit->face = s.slot_face[rh.hit.primID];
    hit->t = rh.ray.tfar;
    hit->u = rh.hit.u;
    hit->v = rh.hit.v;
    return Status();
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kOutOfMemory, "pick: out of memory");
  } catch (...) {
    return Status(ErrorCode::kInternal, "pick: unexpected exception");
  }
}

}  // namespace semisimp::runtime
