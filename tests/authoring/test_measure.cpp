// measure_distance: Metro-style surface distance on tiny meshes whose distances are known
// in closed form.
#include <gtest/gtest.h>

#include <cmath>

#include "semisimp/authoring.h"
#include "test_support.h"

namespace semisimp {
namespace {

Mesh transformed(Mesh m, float scale, float dz) {
  for (size_t i = 0; i < m.positions.size(); i += 3) {
    m.positions[i] *= scale;
    m.positions[i + 1] *= scale;
    m.positions[i + 2] = m.positions[i + 2] * scale + dz;
  }
  return m;
}

TEST(MeasureDistance, IdenticalMeshesAreAtZero) {
  for (const Mesh& m : {test::make_grid(8), test::make_cube(false), test::make_cube(true)}) {
    // Not exactly 0: a sample inside a face is interpolated in single precision.
    SurfaceDistance d = measure_distance(m, m);
    EXPECT_NEAR(d.hausdorff, 0.0, 1e-6);
    EXPECT_NEAR(d.mean, 0.0, 1e-7);
    EXPECT_NEAR(d.rms, 0.0, 1e-7);
    EXPECT_NEAR(d.a_to_b_max, 0.0, 1e-6);
    EXPECT_NEAR(d.b_to_a_max, 0.0, 1e-6);
  }
}

TEST(MeasureDistance, TranslatedGridIsAtTheOffsetEverywhere) {
  Mesh a = test::make_grid(10), b = transformed(a, 1.0f, 0.1f);
  SurfaceDistance d = measure_distance(a, b);
  EXPECT_NEAR(d.hausdorff, 0.1, 1e-5);
  EXPECT_NEAR(d.mean, 0.1, 1e-5);
  EXPECT_NEAR(d.rms, 0.1, 1e-5);
  EXPECT_NEAR(d.a_to_b_max, 0.1, 1e-5);
  EXPECT_NEAR(d.b_to_a_max, 0.1, 1e-5);
  EXPECT_NEAR(d.a_to_b_mean, 0.1, 1e-5);
  EXPECT_NEAR(d.b_to_a_mean, 0.1, 1e-5);
  EXPECT_NEAR(d.diagonal, std::sqrt(2.0), 1e-6);
}

TEST(MeasureDistance, HalfSizeGridGivesKnownOneSidedDistances) {
  // B = [0,0.5]² lies inside A = [0,1]²: B's points are all on A, while A's far corner
  // (1,1) is sqrt(0.5) from B's corner (0.5,0.5). The area mean of A→B over the unit
  // square is 2·(1/4·1/4) + 1/4·(1/2)·(√2 + ln(1+√2))/3 = 0.2206495...
  Mesh a = test::make_grid(10), b = transformed(a, 0.5f, 0.0f);
  SurfaceDistance d = measure_distance(a, b);
  EXPECT_NEAR(d.b_to_a_max, 0.0, 1e-6);
  EXPECT_NEAR(d.b_to_a_mean, 0.0, 1e-6);
  EXPECT_NEAR(d.a_to_b_max, std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(d.hausdorff, std::sqrt(0.5), 1e-6);
  const double expected_mean = 0.125 + 0.125 * (std::sqrt(2.0) + std::log(1.0 + std::sqrt(2.0))) / 3.0;
  EXPECT_NEAR(d.a_to_b_mean, expected_mean, 2e-3);
  // The pooled mean weights both sample sets; B contributes zeros.
  EXPECT_NEAR(d.mean, d.a_to_b_mean * d.samples_a / (d.samples_a + d.samples_b), 1e-9);
}

TEST(MeasureDistance, EnlargedCubeReachesEdgesAndCorners) {
  // B = [-0.1,1.1]³ around A = [0,1]³. Every point of A is 0.1 from B's parallel side;
  // B's corners are 0.1·√3 from A's corners, through the corner region of the triangle test.
  Mesh a = test::make_cube(false), b = a;
  for (float& c : b.positions) c = c * 1.2f - 0.1f;
  SurfaceDistance d = measure_distance(a, b);
  EXPECT_NEAR(d.a_to_b_max, 0.1, 1e-6);
  EXPECT_NEAR(d.a_to_b_mean, 0.1, 1e-6);
  EXPECT_NEAR(d.b_to_a_max, 0.1 * std::sqrt(3.0), 1e-6);
  EXPECT_GT(d.b_to_a_mean, 0.1);
  EXPECT_LT(d.b_to_a_mean, 0.1 * std::sqrt(3.0));
  EXPECT_NEAR(d.hausdorff, 0.1 * std::sqrt(3.0), 1e-6);
}

TEST(MeasureDistance, SampleCountIsRequestedPlusUsedVertices) {
  Mesh a = test::make_grid(4), b = test::make_cube(false);
  MeasureOptions o;
  o.samples = 1000;
  SurfaceDistance d = measure_distance(a, b, o);
  EXPECT_EQ(d.samples_a, 1000u + 25u);
  EXPECT_EQ(d.samples_b, 1000u + 8u);
  // Automatic count: at least 100k area samples for small meshes.
  SurfaceDistance autod = measure_distance(a, b);
  EXPECT_EQ(autod.samples_a, 100000u + 25u);
}

TEST(MeasureDistance, UnreferencedVerticesAreNotSampled) {
  Mesh a = test::make_grid(4), b = a;
  b.positions.insert(b.positions.end(), {5.0f, 5.0f, 5.0f});  // used by no face
  SurfaceDistance d = measure_distance(a, b);
  EXPECT_NEAR(d.hausdorff, 0.0, 1e-6);
}

TEST(MeasureDistance, DeterministicForASeed) {
  Mesh a = test::make_grid(6), b = transformed(test::make_grid(3), 0.7f, 0.05f);
  MeasureOptions o;
  o.samples = 20000;
  o.seed = 7;
  SurfaceDistance d1 = measure_distance(a, b, o), d2 = measure_distance(a, b, o);
  EXPECT_EQ(d1.hausdorff, d2.hausdorff);
  EXPECT_EQ(d1.mean, d2.mean);
  EXPECT_EQ(d1.rms, d2.rms);
  EXPECT_EQ(d1.a_to_b_mean, d2.a_to_b_mean);
  o.seed = 8;
  SurfaceDistance d3 = measure_distance(a, b, o);
  EXPECT_NE(d1.a_to_b_mean, d3.a_to_b_mean);
  EXPECT_NEAR(d1.a_to_b_mean, d3.a_to_b_mean, 1e-3);
}

TEST(MeasureDistance, RejectsEmptyMeshAndHonoursAbort) {
  Mesh empty, grid = test::make_grid(2);
  EXPECT_THROW(measure_distance(empty, grid), Error);
  EXPECT_THROW(measure_distance(grid, empty), Error);
  MeasureOptions o;
  o.progress = [](float) { return false; };
  try {
    measure_distance(grid, grid, o);
    FAIL() << "expected an abort";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kAborted);
  }
}

}  // namespace
}  // namespace semisimp
