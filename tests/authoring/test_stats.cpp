// validate_mesh and compute_stats on hand-built meshes with known topology, and on the
// tiny import files whose edge classes are known.
#include <gtest/gtest.h>

#include <cmath>

#include "test_support.h"

namespace semisimp {
namespace {

void expect_invalid(const Mesh& m, const char* fragment) {
  try {
    validate_mesh(m, "thing.obj");
    ADD_FAILURE() << "accepted; expected: " << fragment;
  } catch (const Error& e) {
    std::string what = e.what();
    EXPECT_EQ(e.code(), ErrorCode::kInvalidData);
    EXPECT_EQ(what.rfind("thing.obj: ", 0), 0u) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

TEST(MeshStats, Grid) {
  Mesh m = test::make_grid(2);
  validate_mesh(m);
  MeshStats s = compute_stats(m);
  EXPECT_EQ(s.vertices, 9u);
  EXPECT_EQ(s.wedges, 9u);
  EXPECT_EQ(s.faces, 8u);
  EXPECT_EQ(s.materials, 1u);
  EXPECT_EQ(s.components, 1u);
  EXPECT_EQ(s.boundary_edges, 8u);
  EXPECT_EQ(s.non_manifold_edges, 0u);
  EXPECT_EQ(s.seam_edges, 0u);
  EXPECT_EQ(s.attributes, uint32_t(kAttrNormal | kAttrUV0));
  EXPECT_EQ(s.bbox_min[0], 0.0f);
  EXPECT_EQ(s.bbox_max[1], 1.0f);
  EXPECT_EQ(s.bbox_max[2], 0.0f);
  EXPECT_FLOAT_EQ(s.diagonal(), std::sqrt(2.0f));
}

TEST(MeshStats, CubeSeams) {
  Mesh plain = test::make_cube(false);
  Mesh charts = test::make_cube(true);
  validate_mesh(plain);
  validate_mesh(charts);
  MeshStats p = compute_stats(plain), c = compute_stats(charts);
  EXPECT_EQ(p.boundary_edges, 0u);
  EXPECT_EQ(p.seam_edges, 0u);
  EXPECT_EQ(c.boundary_edges, 0u);
  EXPECT_EQ(c.seam_edges, 12u);  // every cube edge separates two charts; diagonals do not
  EXPECT_EQ(c.wedges, 24u);
  EXPECT_EQ(c.components, 1u);
}

TEST(MeshStats, NonManifoldAndBoundaryAreCountedNotFatal) {
  ImportReport r;
  Mesh m = import_mesh(test::data_path("tiny/nonmanifold.obj"), {}, &r);
  EXPECT_EQ(m.face_count(), 4u);
  MeshStats s = compute_stats(m);
  EXPECT_EQ(s.non_manifold_edges, 1u);
  EXPECT_EQ(s.boundary_edges, 9u);
  EXPECT_EQ(s.components, 2u);
  EXPECT_EQ(s.seam_edges, 0u);
}

TEST(MeshStats, DegenerateFaceInMemoryHasNoSelfEdge) {
  Mesh m = test::make_grid(1);
  // A face that repeats vertex 0: it adds the edge 0-1 once and no 0-0 edge.
  for (uint32_t w : {0u, 0u, 1u}) m.corners.push_back(WedgeId(w));
  m.face_material.push_back(MaterialId(0));
  validate_mesh(m);
  MeshStats s = compute_stats(m);
  EXPECT_EQ(s.faces, 3u);
  EXPECT_EQ(s.boundary_edges, 3u);  // 0-1 now has two faces
  EXPECT_EQ(s.components, 1u);
}

TEST(MeshStats, UnreferencedVerticesAreNotComponents) {
  Mesh m = test::make_grid(1);
  m.positions.insert(m.positions.end(), {5, 5, 5});
  MeshStats s = compute_stats(m);
  EXPECT_EQ(s.vertices, 5u);
  EXPECT_EQ(s.components, 1u);
  EXPECT_EQ(s.bbox_max[2], 5.0f);
}

TEST(MeshStats, EmptyMesh) {
  Mesh m;
  validate_mesh(m);
  MeshStats s = compute_stats(m);
  EXPECT_EQ(s.faces, 0u);
  EXPECT_EQ(s.components, 0u);
  EXPECT_EQ(s.diagonal(), 0.0f);
}

TEST(ValidateMesh, ReportsEachViolation) {
  {
    Mesh m = test::make_grid(1);
    m.positions.push_back(0);
    expect_invalid(m, "multiple of 3");
  }
  {
    Mesh m = test::make_grid(1);
    m.positions[4] = std::nanf("");
    expect_invalid(m, "non-finite position (element 1)");
  }
  {
    Mesh m = test::make_grid(1);
    m.wedge_vertex[2] = VertexId(9);
    expect_invalid(m, "wedge 2 refers to vertex 9");
  }
  {
    Mesh m = test::make_grid(1);
    m.uv0.pop_back();
    expect_invalid(m, "uv0 has 7 values, expected 8");
  }
  {
    Mesh m = test::make_grid(1);
    m.colors.assign(16, 1.0f);  // values without the kAttrColor bit
    expect_invalid(m, "colors has 16 values, expected 0");
  }
  {
    Mesh m = test::make_grid(1);
    m.attributes |= 1u << 9;
    expect_invalid(m, "unknown attribute bits");
  }
  {
    Mesh m = test::make_grid(1);
    m.normals[5] = INFINITY;
    expect_invalid(m, "non-finite normal (element 1)");
  }
  {
    Mesh m = test::make_grid(1);
    m.corners[4] = WedgeId(4);
    expect_invalid(m, "face 1 refers to wedge 4");
  }
  {
    Mesh m = test::make_grid(1);
    m.corners.pop_back();
    expect_invalid(m, "corners size 5");
  }
  {
    Mesh m = test::make_grid(1);
    m.face_material[1] = MaterialId(1);
    expect_invalid(m, "face 1 refers to material 1");
  }
  {
    Mesh m = test::make_grid(1);
    m.face_material.pop_back();
    expect_invalid(m, "face_material has 1 values, expected 2");
  }
  {
    Mesh m = test::make_grid(1);
    m.materials[0].texture_texcoord = 2;
    expect_invalid(m, "texture coordinate set 2");
  }
}

}  // namespace
}  // namespace semisimp
