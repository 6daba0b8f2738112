// Runtime: the ray-cast picture of a cut (render.cpp) — exact coverage of a hand-built unit
// cube under orthographic and perspective cameras, shading, wireframe, patch colours,
// supersampling, determinism, argument checks, and an Instance's cut drawn as its buffers.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "runtime_test_support.h"

namespace semisimp::test {
namespace {

// The unit cube [0,1]³, 8 vertices, 12 faces, counter-clockwise from outside. The front
// face (z = 1) is vertices 4 5 6 7 split along its (0,0)–(1,1) diagonal.
const float kCubeVertices[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
const uint32_t kCubeIndices[] = {4, 5, 6, 4, 6, 7, 0, 2, 1, 0, 3, 2, 0, 1, 5, 0, 5, 4,
                                 3, 6, 2, 3, 7, 6, 0, 4, 7, 0, 7, 3, 1, 2, 6, 1, 6, 5};
const uint32_t kCubeNodes[] = {10, 11, 12, 13, 14, 15, 16, 17};

rt::RenderMesh cube() {
  rt::RenderMesh m;
  m.vertices = kCubeVertices;
  m.stride = 3;
  m.indices = kCubeIndices;
  m.vertex_nodes = kCubeNodes;
  return m;
}

// Looking down −z at the cube's front from (0.5, 0.5, 5); orthographic over
// [−1, 1]² around the axis, so the front face covers exactly the middle half of the image.
rt::Camera ortho(uint32_t w, uint32_t h) {
  rt::Camera c;
  const float eye[3] = {0.5f, 0.5f, 5}, at[3] = {0.5f, 0.5f, 0};
  look_at(eye, at, c.view);
  const float n = 1, f = 10;
  std::memset(c.projection, 0, sizeof c.projection);
  c.projection[0] = 1;
  c.projection[5] = 1;
  c.projection[10] = -2 / (f - n);
  c.projection[14] = -(f + n) / (f - n);
  c.projection[15] = 1;
  c.viewport_width = float(w);
  c.viewport_height = float(h);
  return c;
}

bool is(const rt::Image& im, uint32_t x, uint32_t y, uint8_t r, uint8_t g, uint8_t b) {
  const uint8_t* p = &im.rgb[3 * (size_t(y) * im.width + x)];
  return p[0] == r && p[1] == g && p[2] == b;
}
bool background(const rt::Image& im, uint32_t x, uint32_t y) { return is(im, x, y, 255, 255, 255); }

uint32_t count_background(const rt::Image& im) {
  uint32_t n = 0;
  for (uint32_t y = 0; y < im.height; ++y)
    for (uint32_t x = 0; x < im.width; ++x) n += background(im, x, y);
  return n;
}

uint8_t srgb(float linear) {
  const float s = linear <= 0.0031308f ? 12.92f * linear : 1.055f * std::pow(linear, 1.0f / 2.4f) - 0.055f;
  return uint8_t(std::lround(s * 255.0f));
}

TEST(RuntimeRender, OrthographicCubeCoversExactlyItsFrontSquare) {
  rt::Image im;
  rt::RenderOptions o;
  ASSERT_TRUE(rt::render(cube(), ortho(20, 20), o, &im).ok());
  ASSERT_EQ(im.width, 20u);
  ASSERT_EQ(im.height, 20u);
  ASSERT_EQ(im.rgb.size(), 3u * 20 * 20);
  // Pixel centres x + 0.5 map to world x = (x + 0.5)/10 − 0.5: columns and rows 5..14 hit.
  const uint8_t r = srgb(o.base_color[0]), g = srgb(o.base_color[1]), b = srgb(o.base_color[2]);
  for (uint32_t y = 0; y < 20; ++y)
    for (uint32_t x = 0; x < 20; ++x) {
      const bool inside = x >= 5 && x < 15 && y >= 5 && y < 15;
      // Facing the eye head-on: shade 1, the base colour itself.
      EXPECT_TRUE(inside ? is(im, x, y, r, g, b) : background(im, x, y)) << x << "," << y;
    }
  EXPECT_EQ(count_background(im), 400u - 100u);

  // 2×2 supersampling: the square's edges lie on pixel boundaries, so nothing changes.
  o.supersample = 2;
  rt::Image ss;
  ASSERT_TRUE(rt::render(cube(), ortho(20, 20), o, &ss).ok());
  EXPECT_EQ(ss.rgb, im.rgb);
}

TEST(RuntimeRender, PerspectiveCoverageIsExactAndSymmetric) {
  const float eye[3] = {0.5f, 0.5f, 3}, at[3] = {0.5f, 0.5f, 0.5f};
  rt::Camera c = camera(eye, at, 0.1f, 10);  // 60° vertical, 1920×1080 aspect
  c.viewport_width = 48;
  c.viewport_height = 27;
  rt::Image im;
  ASSERT_TRUE(rt::render(cube(), c, rt::RenderOptions{}, &im).ok());
  // The front face is at distance 2, half-width 0.5: |ndc| < 0.25/tan 30° in each axis,
  // scaled by the aspect along x.
  const double half = 0.25 / std::tan(30.0 * 3.14159265358979 / 180.0);
  uint32_t want = 0;
  for (uint32_t y = 0; y < 27; ++y)
    for (uint32_t x = 0; x < 48; ++x) {
      const double nx = 2.0 * (x + 0.5) / 48 - 1, ny = 1 - 2.0 * (y + 0.5) / 27;
      const bool inside = std::fabs(nx) * (48.0 / 27.0) < half && std::fabs(ny) < half;
      want += inside;
      EXPECT_EQ(!background(im, x, y), inside) << x << "," << y;
      EXPECT_EQ(background(im, x, y), background(im, 47 - x, y));
      EXPECT_EQ(background(im, x, y), background(im, x, 26 - y));
    }
  EXPECT_EQ(48u * 27u - count_background(im), want);
  // |nx| < 0.2436 → columns 18..29; |ny| < 0.4330 → rows 8..18 (margins ≥ 0.15 px).
  EXPECT_EQ(want, 12u * 11u);
}

TEST(RuntimeRender, WireframeDarkensExactlyTheInteriorDiagonal) {
  rt::RenderOptions o;
  o.wireframe = true;
  o.wire_width_pixels = 0.8f;  // centres on the square's border are 0.5 px from it: not wire
  rt::Image im;
  ASSERT_TRUE(rt::render(cube(), ortho(20, 20), o, &im).ok());
  const uint8_t k = srgb(o.wire_color[0]);
  uint32_t dark = 0;
  for (uint32_t y = 0; y < 20; ++y)
    for (uint32_t x = 0; x < 20; ++x)
      if (is(im, x, y, k, k, k)) {
        ++dark;
        EXPECT_EQ(x + y, 19u) << x << "," << y;  // the (0,0)–(1,1) diagonal, y down
      }
  EXPECT_EQ(dark, 10u);
  EXPECT_EQ(count_background(im), 300u);  // the wire changes no coverage
}

TEST(RuntimeRender, PatchesColourEachCornersRegion) {
  rt::RenderOptions o;
  o.patches = true;
  rt::Image im;
  ASSERT_TRUE(rt::render(cube(), ortho(40, 40), o, &im).ok());
  std::set<uint32_t> colours;
  for (size_t i = 0; i < im.rgb.size(); i += 3)
    colours.insert(uint32_t(im.rgb[i]) << 16 | uint32_t(im.rgb[i + 1]) << 8 | im.rgb[i + 2]);
  EXPECT_EQ(colours.size(), 5u);  // the four corners of the front face, and the background
  // Nodes are needed for patches.
  rt::RenderMesh m = cube();
  m.vertex_nodes = {};
  EXPECT_EQ(rt::render(m, ortho(40, 40), o, &im).code(), rt::ErrorCode::kInvalidArgument);
}

TEST(RuntimeRender, DeterministicAndRefusesBadArguments) {
  const float eye[3] = {2.5f, 1.8f, 3.1f}, at[3] = {0.5f, 0.5f, 0.5f};
  rt::Camera c = camera(eye, at, 0.1f, 20);
  c.viewport_width = 64;
  c.viewport_height = 36;
  rt::RenderOptions o;
  o.wireframe = o.patches = true;
  o.supersample = 2;
  rt::Image a, b;
  ASSERT_TRUE(rt::render(cube(), c, o, &a).ok());
  ASSERT_TRUE(rt::render(cube(), c, o, &b).ok());
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_LT(count_background(a), 64u * 36u);
  EXPECT_GT(count_background(a), 0u);

  EXPECT_EQ(rt::render(cube(), c, o, nullptr).code(), rt::ErrorCode::kInvalidArgument);
  rt::Camera zero = c;
  zero.viewport_width = 0;
  EXPECT_EQ(rt::render(cube(), zero, o, &a).code(), rt::ErrorCode::kInvalidArgument);
  rt::RenderOptions bad = o;
  bad.supersample = 5;
  EXPECT_EQ(rt::render(cube(), c, bad, &a).code(), rt::ErrorCode::kInvalidArgument);
  const uint32_t out_of_range[] = {0, 1, 8};
  rt::RenderMesh m = cube();
  m.indices = out_of_range;
  rt::Status s = rt::render(m, c, rt::RenderOptions{}, &a);
  EXPECT_EQ(s.code(), rt::ErrorCode::kInvalidArgument);
  EXPECT_NE(s.message().find("index 2"), std::string::npos) << s.message();
  rt::Camera singular = c;
  std::memset(singular.projection, 0, sizeof singular.projection);
  EXPECT_EQ(rt::render(cube(), singular, o, &a).code(), rt::ErrorCode::kInvalidArgument);
  // An empty mesh is all background.
  rt::RenderMesh empty;
  ASSERT_TRUE(rt::render(empty, c, o, &a).ok());
  EXPECT_EQ(count_background(a), 64u * 36u);
}

TEST(RuntimeRender, InstanceIsDrawnFromItsCurrentBuffers) {
  const Built& b = built("spot.obj");
  std::unique_ptr<rt::Instance> inst;
  ASSERT_TRUE(rt::Instance::create(b.rh, &inst).ok());
  rt::Camera c = camera_at(b, 3);
  c.viewport_width = 96;
  c.viewport_height = 54;
  rt::RenderOptions o;
  o.patches = true;
  std::vector<uint32_t> hits;
  for (uint32_t k : {0u, b.rh->interior_count() / 2, b.rh->interior_count() - 20}) {
    (void)inst->set_lod_position(k);
    rt::Image direct, viabuffers;
    ASSERT_TRUE(rt::render(*inst, c, o, &direct).ok());
    rt::RenderMesh m;
    m.vertices = inst->vertices();
    m.stride = b.rh->vertex_stride();
    m.indices = inst->indices();
    m.vertex_nodes = inst->vertex_nodes();
    ASSERT_TRUE(rt::render(m, c, o, &viabuffers).ok());
    EXPECT_EQ(direct.rgb, viabuffers.rgb);
    hits.push_back(96u * 54u - count_background(direct));
    EXPECT_GT(hits.back(), 96u * 54u / 50) << k;  // spot fills about a quarter of its sphere's disc
  }
  // A model transform moves the picture: shifted far to the side, nothing is hit.
  o.model_to_world[12] = 100 * b.radius;
  rt::Image moved;
  ASSERT_TRUE(rt::render(*inst, c, o, &moved).ok());
  EXPECT_EQ(count_background(moved), 96u * 54u);
}

}  // namespace
}  // namespace semisimp::test
