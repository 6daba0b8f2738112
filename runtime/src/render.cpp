// A headless picture of a cut: one Embree 3 ray per sample (Wald et al. 2014), flat
// two-sided Lambert shading under a headlight, optional screen-space wireframe and
// per-cut-node patch colours.
//
// The positions are copied to world space (the model transform applied once, 4 floats per
// vertex so Embree's 16-byte reads stay inside the copy), so hits, normals and distances
// need no per-ray transform and a non-uniform scale shades correctly. Primary rays are
// unprojected from normalised device coordinates through the inverse of view ×
// projection, near plane to far plane, which serves perspective and orthographic cameras
// alike. The wireframe is measured where it is seen: the hit face's corners are projected
// to pixels and a sample is wire when its 2-D distance to an edge line is below half the
// width (for a point inside the triangle the nearest edge line is the nearest edge), as in
// Bærentzen et al., "Single-pass Wireframe Rendering" (SIGGRAPH 2006 sketch). Samples are
// averaged in linear light and the pixel is sRGB-encoded. Everything runs on the calling
// thread with a single-threaded Embree device, so the bytes are the same on every run.
#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <new>

#include "internal.h"
#include "semisimp/runtime.h"

namespace semisimp::runtime {

// General 4×4 inverse by cofactors (also used by pick.cpp) (layout-agnostic: the inverse of the transpose is the
// transpose of the inverse). False when singular.
bool invert4x4(const double m[16], double inv[16]) {
  double t[16];
  t[0] = m[5] * m[10] * m[15] - m[5] * m[11] * m[14] - m[9] * m[6] * m[15] + m[9] * m[7] * m[14] +
         m[13] * m[6] * m[11] - m[13] * m[7] * m[10];
  t[4] = -m[4] * m[10] * m[15] + m[4] * m[11] * m[14] + m[8] * m[6] * m[15] - m[8] * m[7] * m[14] -
         m[12] * m[6] * m[11] + m[12] * m[7] * m[10];
  t[8] = m[4] * m[9] * m[15] - m[4] * m[11] * m[13] - m[8] * m[5] * m[15] + m[8] * m[7] * m[13] +
         m[12] * m[5] * m[11] - m[12] * m[7] * m[9];
  t[12] = -m[4] * m[9] * m[14] + m[4] * m[10] * m[13] + m[8] * m[5] * m[14] - m[8] * m[6] * m[13] -
          m[12] * m[5] * m[10] + m[12] * m[6] * m[9];
  t[1] = -m[1] * m[10] * m[15] + m[1] * m[11] * m[14] + m[9] * m[2] * m[15] - m[9] * m[3] * m[14] -
         m[13] * m[2] * m[11] + m[13] * m[3] * m[10];
  t[5] = m[0] * m[10] * m[15] - m[0] * m[11] * m[14] - m[8] * m[2] * m[15] + m[8] * m[3] * m[14] +
         m[12] * m[2] * m[11] - m[12] * m[3] * m[10];
  t[9] = -m[0] * m[9] * m[15] + m[0] * m[11] * m[13] + m[8] * m[1] * m[15] - m[8] * m[3] * m[13] -
         m[12] * m[1] * m[11] + m[12] * m[3] * m[9];
  t[13] = m[0] * m[9] * m[14] - m[0] * m[10] * m[13] - m[8] * m[1] * m[14] + m[8] * m[2] * m[13] +
          m[12] * m[1] * m[10] - m[12] * m[2] * m[9];
  t[2] = m[1] * m[6] * m[15] - m[1] * m[7] * m[14] - m[5] * m[2] * m[15] + m[5] * m[3] * m[14] +
         m[13] * m[2] * m[7] - m[13] * m[3] * m[6];
  t[6] = -m[0] * m[6] * m[15] + m[0] * m[7] * m[14] + m[4] * m[2] * m[15] - m[4] * m[3] * m[14] -
         m[12] * m[2] * m[7] + m[12] * m[3] * m[6];
  t[10] = m[0] * m[5] * m[15] - m[0] * m[7] * m[13] - m[4] * m[1] * m[15] + m[4] * m[3] * m[13] +
          m[12] * m[1] * m[7] - m[12] * m[3] * m[5];
  t[14] = -m[0] * m[5] * m[14] + m[0] * m[6] * m[13] + m[4] * m[1] * m[14] - m[4] * m[2] * m[13] -
          m[12] * m[1] * m[6] + m[12] * m[2] * m[5];
  t[3] = -m[1] * m[6] * m[11] + m[1] * m[7] * m[10] + m[5] * m[2] * m[11] - m[5] * m[3] * m[10] -
         m[9] * m[2] * m[7] + m[9] * m[3] * m[6];
  t[7] = m[0] * m[6] * m[11] - m[0] * m[7] * m[10] - m[4] * m[2] * m[11] + m[4] * m[3] * m[10] +
         m[8] * m[2] * m[7] - m[8] * m[3] * m[6];
  t[11] = -m[0] * m[5] * m[11] + m[0] * m[7] * m[9] + m[4] * m[1] * m[11] - m[4] * m[3] * m[9] -
          m[8] * m[1] * m[7] + m[8] * m[3] * m[5];
  t[15] = m[0] * m[5] * m[10] - m[0] * m[6] * m[9] - m[4] * m[1] * m[10] + m[4] * m[2] * m[9] +
          m[8] * m[1] * m[6] - m[8] * m[2] * m[5];
  const double det = m[0] * t[0] + m[1] * t[4] + m[2] * t[8] + m[3] * t[12];
  if (!(std::fabs(det) > 0) || !std::isfinite(det)) return false;
  for (int i = 0; i < 16; ++i) inv[i] = t[i] / det;
  return true;
}

namespace {

constexpr uint32_t kMaxSide = 16384;

struct Embree {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Embree() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

// c = a × b for column-major 4×4 matrices.
void multiply(const float a[16], const float b[16], double c[16]) {
  for (int col = 0; col < 4; ++col)
    for (int row = 0; row < 4; ++row) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += double(a[4 * k + row]) * double(b[4 * col + k]);
      c[4 * col + row] = s;
    }
}


// p' = M · (x, y, z, 1), column-major; returns the 4 components.
void transform(const double m[16], double x, double y, double z, double out[4]) {
  for (int r = 0; r < 4; ++r) out[r] = m[r] * x + m[4 + r] * y + m[8 + r] * z + m[12 + r];
}

// A stable, well-spread colour per node id (integer hash → hue on a pastel wheel).
void patch_color(uint32_t node, float c[3]) {
  uint32_t h = node * 0x9E3779B1u;
  h ^= h >> 15;
  h *= 0x85EBCA77u;
  h ^= h >> 13;
  const float hue = float(h & 0xFFFF) / 65536.0f * 6.0f;
  const float lift = 0.35f + 0.45f * float((h >> 16) & 0xFF) / 255.0f;  // vary lightness a little
  const int sector = int(hue);
  const float f = hue - float(sector);
  const float lo = 0.08f, hi = 0.85f;
  const float rise = lo + (hi - lo) * f, fall = hi - (hi - lo) * f;
  const float rgb[6][3] = {{hi, rise, lo}, {fall, hi, lo}, {lo, hi, rise}, {lo, fall, hi}, {rise, lo, hi}, {hi, lo, fall}};
  for (int k = 0; k < 3; ++k) c[k] = rgb[sector % 6][k] * (0.6f + 0.4f * lift);
}

uint8_t encode_srgb(float linear) {
  const float x = std::clamp(linear, 0.0f, 1.0f);
  const float s = x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
  return uint8_t(std::lround(s * 255.0f));
}

// Distance from pixel point (px, py) to the line through a and b, in pixels.
double line_distance(const double a[2], const double b[2], double px, double py) {
  const double ex = b[0] - a[0], ey = b[1] - a[1];
  const double len = std::sqrt(ex * ex + ey * ey);
  if (!(len > 0)) return std::hypot(px - a[0], py - a[1]);
  return std::fabs(ex * (py - a[1]) - ey * (px - a[0])) / len;
}

bool valid_color(const float c[3]) {
  for (int k = 0; k < 3; ++k)
    if (!(c[k] >= 0.0f && c[k] <= 1.0f)) return false;
  return true;
}

// What every sample of one picture shares.
struct Frame {
  const RenderOptions* options;
  const RenderMesh* mesh;
  const float* world;  // 4 floats per vertex, world space
  RTCScene scene;
  double view_projection[16], inverse[16];
  uint32_t width, height;
};

// The linear colour seen through pixel point (px, py) (y down): background, or the hit
// face's shaded colour, or the wire colour near one of its edges.
void sample(const Frame& f, double px, double py, float color[3]) {
  const RenderOptions& o = *f.options;
  const double nx = 2.0 * px / f.width - 1.0, ny = 1.0 - 2.0 * py / f.height;
  double a[4], b[4];
  transform(f.inverse, nx, ny, -1.0, a);
  transform(f.inverse, nx, ny, 1.0, b);
  for (int k = 0; k < 3; ++k) color[k] = o.background[k];
  if (a[3] != 0 && b[3] != 0) {
    double org[3], dir[3];
    for (int k = 0; k < 3; ++k) {
      org[k] = a[k] / a[3];
      dir[k] = b[k] / b[3] - org[k];
    }
    RTCRayHit rh{};
    rh.ray.org_x = float(org[0]), rh.ray.org_y = float(org[1]), rh.ray.org_z = float(org[2]);
    rh.ray.dir_x = float(dir[0]), rh.ray.dir_y = float(dir[1]), rh.ray.dir_z = float(dir[2]);
    rh.ray.tnear = 0;
    rh.ray.tfar = 1;
    rh.ray.mask = ~0u;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    rtcIntersect1(f.scene, &ctx, &rh);
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
      const uint32_t* tri = &f.mesh->indices[3 * size_t(rh.hit.primID)];
      const float* c[3] = {&f.world[4 * size_t(tri[0])], &f.world[4 * size_t(tri[1])], &f.world[4 * size_t(tri[2])]};
      double e1[3], e2[3];
      for (int k = 0; k < 3; ++k) e1[k] = c[1][k] - c[0][k], e2[k] = c[2][k] - c[0][k];
      const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                           e1[0] * e2[1] - e1[1] * e2[0]};
      const double nl = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      const double dl = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
      const double cosine =
          nl > 0 && dl > 0 ? std::fabs(n[0] * dir[0] + n[1] * dir[1] + n[2] * dir[2]) / (nl * dl) : 0.0;
      const float shade = o.ambient + (1.0f - o.ambient) * float(cosine);
      float base[3] = {o.base_color[0], o.base_color[1], o.base_color[2]};
      if (o.patches) {
        const float bary[3] = {1.0f - rh.hit.u - rh.hit.v, rh.hit.u, rh.hit.v};
        const int nearest = bary[0] >= bary[1] && bary[0] >= bary[2] ? 0 : bary[1] >= bary[2] ? 1 : 2;
        patch_color(f.mesh->vertex_nodes[tri[nearest]], base);
      }
      for (int k = 0; k < 3; ++k) color[k] = base[k] * shade;
      if (o.wireframe) {
        double pix[3][2];
        bool in_front = true;
        for (int i = 0; i < 3 && in_front; ++i) {
          double clip[4];
          transform(f.view_projection, c[i][0], c[i][1], c[i][2], clip);
          in_front = clip[3] > 0;
          pix[i][0] = (clip[0] / clip[3] + 1.0) * 0.5 * f.width;
          pix[i][1] = (1.0 - clip[1] / clip[3]) * 0.5 * f.height;
        }
        // A face reaching behind the eye has no finite projection; its edges go undrawn.
        if (in_front) {
          const double d = std::min({line_distance(pix[0], pix[1], px, py), line_distance(pix[1], pix[2], px, py),
                                     line_distance(pix[2], pix[0], px, py)});
          if (d < 0.5 * double(o.wire_width_pixels))
            for (int k = 0; k < 3; ++k) color[k] = o.wire_color[k];
        }
      }
    }
  }
}

Status render_checked(const RenderMesh& mesh, const Camera& camera, const RenderOptions& o, Image* out) {
  if (!out) return Status(ErrorCode::kInvalidArgument, "render: null image");
  const double wf = std::round(double(camera.viewport_width)), hf = std::round(double(camera.viewport_height));
  if (!(wf >= 1 && wf <= kMaxSide && hf >= 1 && hf <= kMaxSide))
    return Status(ErrorCode::kInvalidArgument, "render: the camera's viewport must be 1..16384 pixels a side, got " +
                                                   std::to_string(camera.viewport_width) + " x " +
                                                   std::to_string(camera.viewport_height));
  if (o.supersample < 1 || o.supersample > 4)
    return Status(ErrorCode::kInvalidArgument,
                  "render: supersample must be in [1, 4], got " + std::to_string(o.supersample));
  if (!valid_color(o.background) || !valid_color(o.base_color) || !valid_color(o.wire_color) ||
      !(o.ambient >= 0.0f && o.ambient <= 1.0f) || !(o.wire_width_pixels >= 0.0f && o.wire_width_pixels < 1e6f))
    return Status(ErrorCode::kInvalidArgument, "render: colours and ambient must be in [0, 1], wire width >= 0");
  if (mesh.stride < 3 || mesh.vertices.size() % mesh.stride != 0 || mesh.indices.size() % 3 != 0)
    return Status(ErrorCode::kInvalidArgument, "render: vertices must hold stride (>= 3) floats each and indices 3 per face");
  const size_t vertex_count = mesh.vertices.size() / mesh.stride, face_count = mesh.indices.size() / 3;
  if (vertex_count >= kNone || face_count >= kNone)
    return Status(ErrorCode::kInvalidArgument, "render: more than 2^32 - 1 vertices or faces");
  for (size_t i = 0; i < mesh.indices.size(); ++i)
    if (mesh.indices[i] >= vertex_count)
      return Status(ErrorCode::kInvalidArgument, "render: index " + std::to_string(i) + " is " +
                                                     std::to_string(mesh.indices[i]) + ", expected < " +
                                                     std::to_string(vertex_count) + " (the vertex count)");
  if (o.patches && mesh.vertex_nodes.size() != vertex_count)
    return Status(ErrorCode::kInvalidArgument, "render: patches need one vertex_nodes entry per vertex");
  double view_projection[16], inverse[16];
  multiply(camera.projection, camera.view, view_projection);
  if (!invert4x4(view_projection, inverse))
    return Status(ErrorCode::kInvalidArgument, "render: view x projection is singular");

  const uint32_t W = uint32_t(wf), H = uint32_t(hf);
  double model[16];
  for (int i = 0; i < 16; ++i) model[i] = o.model_to_world[i];
  std::vector<float> world(4 * (vertex_count + 1), 0.0f);
  for (size_t v = 0; v < vertex_count; ++v) {
    const float* p = &mesh.vertices[v * mesh.stride];
    double w[4];
    transform(model, p[0], p[1], p[2], w);
    for (int k = 0; k < 3; ++k) world[4 * v + k] = float(w[k]);
  }

  Embree e;
  e.device = rtcNewDevice("threads=1");
  if (!e.device) return Status(ErrorCode::kInternal, "render: rtcNewDevice failed");
  e.scene = rtcNewScene(e.device);
  if (face_count > 0) {
    RTCGeometry g = rtcNewGeometry(e.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, world.data(), 0, 4 * sizeof(float),
                               vertex_count);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, mesh.indices.data(), 0,
                               3 * sizeof(uint32_t), face_count);
    rtcCommitGeometry(g);
    rtcAttachGeometry(e.scene, g);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(e.scene);
  if (const RTCError err = rtcGetDeviceError(e.device); err != RTC_ERROR_NONE)
    return Status(err == RTC_ERROR_OUT_OF_MEMORY ? ErrorCode::kOutOfMemory : ErrorCode::kInternal,
                  "render: Embree could not build the scene");

  out->width = W;
  out->height = H;
  out->rgb.assign(size_t(3) * W * H, 0);
  Frame f{&o, &mesh, world.data(), e.scene, {}, {}, W, H};
  std::copy_n(view_projection, 16, f.view_projection);
  std::copy_n(inverse, 16, f.inverse);
  const uint32_t S = o.supersample;
  const float inv_samples = 1.0f / float(S * S);
  for (uint32_t y = 0; y < H; ++y) {
    for (uint32_t x = 0; x < W; ++x) {
      float sum[3] = {0, 0, 0};
      for (uint32_t sy = 0; sy < S; ++sy)
        for (uint32_t sx = 0; sx < S; ++sx) {
          float color[3];
          sample(f, x + (sx + 0.5) / S, y + (sy + 0.5) / S, color);
          for (int k = 0; k < 3; ++k) sum[k] += color[k];
        }
      uint8_t* p = &out->rgb[3 * (size_t(y) * W + x)];
      for (int k = 0; k < 3; ++k) p[k] = encode_srgb(sum[k] * inv_samples);
    }
  }
  return Status();
}

}  // namespace

// The messages are built from strings too, so everything runs inside the catch.
Status render(const RenderMesh& mesh, const Camera& camera, const RenderOptions& options, Image* out) noexcept {
  try {
    return render_checked(mesh, camera, options, out);
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kOutOfMemory, "render: out of memory");
  } catch (...) {
    return Status(ErrorCode::kInternal, "render: unexpected exception");
  }
}

Status render(const Instance& instance, const Camera& camera, const RenderOptions& options, Image* out) noexcept {
  RenderMesh m;
  m.vertices = instance.vertices();
  m.stride = instance.hierarchy().vertex_stride();
  m.indices = instance.indices();
  m.vertex_nodes = instance.vertex_nodes();
  return render(m, camera, options, out);
}

}  // namespace semisimp::runtime
