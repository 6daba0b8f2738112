// Importer tests: exact expectations on the hand-made files of tests/data/tiny, one test
// per bad input of tests/data/bad (error code, file name and problem in what()),
// truncation of every binary file at every length, and plausible-exact counts on the
// bundled models.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "test_support.h"

namespace semisimp {
namespace {

using test::data_path;

Mesh load(const std::string& name, ImportReport* report = nullptr, const ImportOptions& options = {}) {
  return import_mesh(data_path(name), options, report);
}

// The import must fail with `code`; what() is one line starting with the path and
// containing each fragment.
void expect_error(const std::string& path, ErrorCode code, std::initializer_list<const char*> fragments) {
  try {
    import_mesh(path);
    ADD_FAILURE() << path << ": imported without error";
  } catch (const Error& e) {
    std::string what = e.what();
    EXPECT_EQ(int(e.code()), int(code)) << what;
    EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    for (const char* f : fragments) EXPECT_NE(what.find(f), std::string::npos) << what << "\n  lacks: " << f;
  }
}

std::array<float, 3> position(const Mesh& m, VertexId v) {
  return {m.positions[3 * v.value], m.positions[3 * v.value + 1], m.positions[3 * v.value + 2]};
}

// z of the (unnormalised) geometric normal of face f.
float face_normal_z(const Mesh& m, uint32_t f) {
  auto a = position(m, m.corner_vertex(FaceId(f), 0));
  auto b = position(m, m.corner_vertex(FaceId(f), 1));
  auto c = position(m, m.corner_vertex(FaceId(f), 2));
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

// The vertex at `p` (exactly), or an invalid id.
VertexId find_vertex(const Mesh& m, std::array<float, 3> p, float tolerance = 0.0f) {
  for (uint32_t v = 0; v < m.vertex_count(); ++v) {
    auto q = position(m, VertexId(v));
    if (std::fabs(q[0] - p[0]) <= tolerance && std::fabs(q[1] - p[1]) <= tolerance && std::fabs(q[2] - p[2]) <= tolerance)
      return VertexId(v);
  }
  return VertexId();
}

// The first wedge of vertex v.
uint32_t wedge_of(const Mesh& m, VertexId v) {
  for (uint32_t w = 0; w < m.wedge_count(); ++w)
    if (m.wedge_vertex[w] == v) return w;
  return ~0u;
}

std::vector<uint8_t> bytes_of(const std::string& name) { return read_file(data_path(name)); }

// Plain write (no fsync, unlike write_file_atomic): the loops below write thousands of files.
void write_bytes(const std::string& path, const uint8_t* data, size_t size) {
  FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr) << path;
  if (size) {
    ASSERT_EQ(std::fwrite(data, 1, size, f), size);
  }
  std::fclose(f);
}

// ---------------------------------------------------------------------------------------
// OBJ
// ---------------------------------------------------------------------------------------

TEST(ImportObj, QuadAndPentagonWithUvSeam) {
  ImportReport r;
  Mesh m = load("tiny/quad_pentagon.obj", &r);
  EXPECT_EQ(m.vertex_count(), 7u);  // v4 (-0.0) and v8 (0) weld
  EXPECT_EQ(m.wedge_count(), 9u);   // 4 quad corners + 5 pentagon corners (2 on the seam)
  EXPECT_EQ(m.face_count(), 5u);
  EXPECT_EQ(m.attributes, uint32_t(kAttrNormal | kAttrUV0));
  ASSERT_EQ(m.materials.size(), 1u);
  EXPECT_EQ(m.materials[0].name, "default");
  EXPECT_EQ(m.source_path, data_path("tiny/quad_pentagon.obj"));
  EXPECT_EQ(r.input_vertices, 8u);
  EXPECT_EQ(r.input_faces, 2u);
  EXPECT_EQ(r.triangulated_polygons, 2u);
  EXPECT_EQ(r.degenerate_faces_dropped, 0u);
  EXPECT_EQ(r.duplicate_faces_dropped, 0u);
  EXPECT_TRUE(r.warnings.empty());  // o, g and s are ignored silently
  // Welded position keeps +0.0, whichever sign came first.
  VertexId corner = find_vertex(m, {0, 1, 0});
  ASSERT_TRUE(corner.valid());
  EXPECT_FALSE(std::signbit(m.positions[3 * corner.value]));
  // vn 0 0 2 is normalised.
  for (uint32_t w = 0; w < m.wedge_count(); ++w) {
    EXPECT_EQ(m.normals[3 * w + 2], 1.0f);
    EXPECT_EQ(m.normals[3 * w], 0.0f);
  }
  // Fanning keeps the counter-clockwise winding.
  for (uint32_t f = 0; f < m.face_count(); ++f) EXPECT_GT(face_normal_z(m, f), 0.0f) << f;
  // The pentagon's corner at v2 uses vt5 = (0.6, 0).
  VertexId v2 = find_vertex(m, {1, 0, 0});
  std::vector<std::array<float, 2>> uvs;
  for (uint32_t w = 0; w < m.wedge_count(); ++w)
    if (m.wedge_vertex[w] == v2) uvs.push_back({m.uv0[2 * w], m.uv0[2 * w + 1]});
  ASSERT_EQ(uvs.size(), 2u);
  EXPECT_EQ(uvs[0], (std::array<float, 2>{0.5f, 0.0f}));
  EXPECT_EQ(uvs[1], (std::array<float, 2>{0.6f, 0.0f}));

  MeshStats s = compute_stats(m);
  EXPECT_EQ(s.seam_edges, 1u);
  EXPECT_EQ(s.boundary_edges, 7u);
  EXPECT_EQ(s.non_manifold_edges, 0u);
  EXPECT_EQ(s.components, 1u);
}

TEST(ImportObj, MaterialsFromMtl) {
  ImportReport r;
  Mesh m = load("tiny/materials.obj", &r);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings[0];
  EXPECT_EQ(m.vertex_count(), 8u);
  EXPECT_EQ(m.face_count(), 6u);
  EXPECT_EQ(m.wedge_count(), 12u);  // material borders split the wedges of v2 v3 v5 v6
  EXPECT_EQ(m.attributes, uint32_t(kAttrUV0));
  ASSERT_EQ(m.materials.size(), 3u);  // "unused" is not imported
  EXPECT_EQ(m.materials[0].name, "default");
  EXPECT_EQ(m.materials[1].name, "red");
  EXPECT_EQ(m.materials[2].name, "textured");
  const float red[4] = {1, 0, 0, 0.5f};
  const float tex[4] = {0.8f, 0.6f, 0.4f, 0.75f};
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(m.materials[1].base_color[k], red[k]);
    EXPECT_FLOAT_EQ(m.materials[2].base_color[k], tex[k]);
  }
  EXPECT_TRUE(m.materials[1].texture_uri.empty());
  EXPECT_EQ(m.materials[2].texture_uri, "textures/checker.png");
  EXPECT_FLOAT_EQ(m.materials[2].metallic, 0.3f);
  EXPECT_FLOAT_EQ(m.materials[2].roughness, 0.7f);
  const uint32_t expect_material[6] = {0, 0, 1, 1, 2, 2};
  for (uint32_t f = 0; f < 6; ++f) EXPECT_EQ(m.face_material[f].value, expect_material[f]);
  MeshStats s = compute_stats(m);
  EXPECT_EQ(s.seam_edges, 2u);
  EXPECT_EQ(s.materials, 3u);
}

TEST(ImportObj, VertexColours) {
  Mesh m = load("tiny/colors.obj");
  EXPECT_EQ(m.attributes, uint32_t(kAttrColor));
  ASSERT_EQ(m.wedge_count(), 3u);
  const std::vector<float> want = {1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 1};
  EXPECT_EQ(m.colors, want);
}

TEST(ImportObj, MissingMtlIsAWarning) {
  ImportReport r;
  Mesh m = load("tiny/missing_mtl.obj", &r);
  EXPECT_EQ(m.face_count(), 1u);
  ASSERT_EQ(m.materials.size(), 1u);
  EXPECT_EQ(m.materials[0].name, "wood");
  ASSERT_EQ(r.warnings.size(), 2u);
  EXPECT_NE(r.warnings[0].find("not_there.mtl"), std::string::npos) << r.warnings[0];
  EXPECT_NE(r.warnings[1].find("wood"), std::string::npos) << r.warnings[1];
}

TEST(ImportObj, DegenerateAndDuplicateFacesAreDroppedAndCounted) {
  ImportReport r;
  Mesh m = load("tiny/degenerate.obj", &r);
  EXPECT_EQ(r.input_faces, 6u);
  EXPECT_EQ(r.degenerate_faces_dropped, 2u);
  EXPECT_EQ(r.duplicate_faces_dropped, 2u);
  EXPECT_EQ(m.face_count(), 2u);
  EXPECT_EQ(m.vertex_count(), 4u);  // (2,0,0) was only used by a dropped face
  EXPECT_EQ(r.input_vertices, 6u);

  ImportOptions keep;
  keep.drop_degenerate = false;
  keep.drop_duplicates = false;
  ImportReport rk;
  Mesh k = load("tiny/degenerate.obj", &rk, keep);
  EXPECT_EQ(k.face_count(), 6u);
  EXPECT_EQ(k.vertex_count(), 5u);
  EXPECT_EQ(rk.degenerate_faces_dropped, 0u);
  EXPECT_EQ(rk.duplicate_faces_dropped, 0u);
  bool warned_degenerate = false, warned_duplicate = false;
  for (const std::string& w : rk.warnings) {
    warned_degenerate |= w.find("2 degenerate faces kept") != std::string::npos;
    warned_duplicate |= w.find("2 duplicate faces kept") != std::string::npos;
  }
  EXPECT_TRUE(warned_degenerate && warned_duplicate);
}

// ---------------------------------------------------------------------------------------
// PLY
// ---------------------------------------------------------------------------------------

TEST(ImportPly, AsciiCube) {
  ImportReport r;
  Mesh m = load("tiny/cube_ascii.ply", &r);
  EXPECT_EQ(m.vertex_count(), 8u);
  EXPECT_EQ(m.wedge_count(), 8u);
  EXPECT_EQ(m.face_count(), 12u);
  EXPECT_EQ(r.triangulated_polygons, 6u);
  EXPECT_EQ(m.attributes, uint32_t(kAttrColor));
  uint32_t w7 = wedge_of(m, find_vertex(m, {1, 1, 1}));
  uint32_t w1 = wedge_of(m, find_vertex(m, {1, 0, 0}));
  ASSERT_NE(w7, ~0u);
  ASSERT_NE(w1, ~0u);
  EXPECT_EQ(std::vector<float>(&m.colors[4 * w7], &m.colors[4 * w7 + 4]), (std::vector<float>{1, 1, 1, 1}));
  EXPECT_EQ(std::vector<float>(&m.colors[4 * w1], &m.colors[4 * w1 + 4]), (std::vector<float>{1, 0, 0, 1}));
  MeshStats s = compute_stats(m);
  EXPECT_EQ(s.boundary_edges, 0u);
  EXPECT_EQ(s.seam_edges, 0u);
  EXPECT_EQ(s.components, 1u);
}

TEST(ImportPly, BinaryLittleAndBigEndianAgree) {
  Mesh le = load("tiny/cube_le.ply");
  Mesh be = load("tiny/cube_be.ply");
  for (const Mesh* m : {&le, &be}) {
    EXPECT_EQ(m->vertex_count(), 8u);
    EXPECT_EQ(m->face_count(), 12u);
    EXPECT_EQ(m->wedge_count(), 16u);  // each vertex touches both materials
    EXPECT_EQ(m->attributes, uint32_t(kAttrColor));
    ASSERT_EQ(m->materials.size(), 2u);
    EXPECT_EQ(m->materials[0].name, "material_2");
    EXPECT_EQ(m->materials[1].name, "material_5");
    EXPECT_EQ(m->face_material[0].value, 1u);   // first side: material_index 5
    EXPECT_EQ(m->face_material[11].value, 0u);  // last side: material_index 2
    EXPECT_EQ(m->colors[3], 128.0f / 255.0f);
    EXPECT_EQ(compute_stats(*m).seam_edges, 8u);  // cube edges between the two groups
  }
  EXPECT_EQ(le.positions, be.positions);
  EXPECT_EQ(le.colors, be.colors);
  ASSERT_EQ(le.corners.size(), be.corners.size());
  for (size_t i = 0; i < le.corners.size(); ++i) EXPECT_EQ(le.corners[i], be.corners[i]);
}

TEST(ImportPly, TriangleStripsWithRestart) {
  ImportReport r;
  Mesh m = load("tiny/strips.ply", &r);
  EXPECT_EQ(m.vertex_count(), 6u);
  EXPECT_EQ(m.face_count(), 4u);
  EXPECT_EQ(r.input_faces, 4u);
  for (uint32_t f = 0; f < m.face_count(); ++f) EXPECT_GT(face_normal_z(m, f), 0.0f) << "strip triangle " << f;
  MeshStats s = compute_stats(m);
  EXPECT_EQ(s.boundary_edges, 6u);
  EXPECT_EQ(s.components, 1u);
}

TEST(ImportPly, MaterialCommentsNameMaterials) {
  // The header comments semisimp's PLY exporter writes; material 2 is declared but unused.
  std::string dir = test::temp_dir();
  test::write_text(dir + "/m.ply",
                   "ply\nformat ascii 1.0\ncomment material 0 wood grain\ncomment material 1 stone\n"
                   "comment material 2 unused\ncomment texture 1 tex/stone.png\nelement vertex 4\nproperty float x\n"
                   "property float y\nproperty float z\nproperty float s\nproperty float t\nelement face 2\n"
                   "property list uchar int vertex_indices\nproperty int material_index\nend_header\n"
                   "0 0 0 0 0\n1 0 0 1 0\n1 1 0 1 1\n0 1 0 0 1\n3 0 1 2 1\n3 0 2 3 0\n");
  Mesh m = import_mesh(dir + "/m.ply");
  EXPECT_EQ(m.attributes, uint32_t(kAttrUV0));
  ASSERT_EQ(m.materials.size(), 3u);
  EXPECT_EQ(m.materials[0].name, "wood grain");
  EXPECT_EQ(m.materials[1].name, "stone");
  EXPECT_EQ(m.materials[1].texture_uri, "tex/stone.png");
  EXPECT_EQ(m.face_material[0].value, 1u);
  EXPECT_EQ(m.face_material[1].value, 0u);
  EXPECT_EQ(m.wedge_count(), 6u);  // vertices 0 and 2 are on the material border
  std::filesystem::remove_all(dir);
}

TEST(ImportPly, HorseHasNormals) {
  Mesh m = load("horse.ply");
  EXPECT_EQ(m.vertex_count(), 48485u);
  EXPECT_EQ(m.face_count(), 96966u);
  EXPECT_EQ(m.attributes, uint32_t(kAttrNormal));
  for (uint32_t w = 0; w < m.wedge_count(); w += 997) {
    float len = std::sqrt(m.normals[3 * w] * m.normals[3 * w] + m.normals[3 * w + 1] * m.normals[3 * w + 1] +
                          m.normals[3 * w + 2] * m.normals[3 * w + 2]);
    EXPECT_NEAR(len, 1.0f, 1e-5f);
  }
}

// ---------------------------------------------------------------------------------------
// OFF and STL
// ---------------------------------------------------------------------------------------

TEST(ImportOff, CubeWithCommentsAndFaceColour) {
  ImportReport r;
  Mesh m = load("tiny/cube.off", &r);
  EXPECT_EQ(m.vertex_count(), 8u);
  EXPECT_EQ(m.face_count(), 12u);
  EXPECT_EQ(m.attributes, 0u);
  EXPECT_EQ(r.triangulated_polygons, 6u);
  EXPECT_EQ(compute_stats(m).boundary_edges, 0u);
}

TEST(ImportOff, ColouredTriangle) {
  Mesh m = load("tiny/triangle.off");
  EXPECT_EQ(m.attributes, uint32_t(kAttrColor));
  ASSERT_EQ(m.wedge_count(), 3u);
  const std::vector<float> want = {1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 51.0f / 255.0f};
  EXPECT_EQ(m.colors, want);
}

TEST(ImportStl, AsciiTetrahedronWelds) {
  ImportReport r;
  Mesh m = load("tiny/tetra_ascii.stl", &r);
  EXPECT_EQ(r.input_vertices, 12u);
  EXPECT_EQ(m.vertex_count(), 4u);
  EXPECT_EQ(m.wedge_count(), 4u);  // facet normals are ignored: one wedge per vertex
  EXPECT_EQ(m.face_count(), 4u);
  EXPECT_EQ(m.attributes, 0u);
  MeshStats s = compute_stats(m);
  EXPECT_EQ(s.boundary_edges, 0u);
  EXPECT_EQ(s.components, 1u);
}

TEST(ImportStl, BinaryCubeWithSolidHeader) {
  ImportReport r;
  Mesh m = load("tiny/cube.stl", &r);
  EXPECT_EQ(r.input_vertices, 36u);
  EXPECT_EQ(m.vertex_count(), 8u);
  EXPECT_EQ(m.face_count(), 12u);
  MeshStats s = compute_stats(m);
  EXPECT_EQ(s.boundary_edges, 0u);
  EXPECT_EQ(s.non_manifold_edges, 0u);
  EXPECT_EQ(s.diagonal(), std::sqrt(3.0f));
}

// ---------------------------------------------------------------------------------------
// glTF
// ---------------------------------------------------------------------------------------

TEST(ImportGltf, GlbTwoNodesTwoPrimitivesAllAttributes) {
  Mesh m = load("tiny/scene.glb");
  EXPECT_EQ(m.vertex_count(), 14u);  // (4 + 3) per node
  EXPECT_EQ(m.wedge_count(), 14u);
  EXPECT_EQ(m.face_count(), 6u);
  EXPECT_EQ(m.attributes, uint32_t(kAttrNormal | kAttrUV0 | kAttrUV1 | kAttrColor | kAttrJoints | kAttrWeights));
  ASSERT_EQ(m.materials.size(), 2u);
  const Material& t = m.materials[0];
  EXPECT_EQ(t.name, "textured");
  EXPECT_EQ(t.base_color[1], 0.5f);
  EXPECT_EQ(t.metallic, 0.25f);
  EXPECT_EQ(t.roughness, 0.5f);
  EXPECT_EQ(t.texture_texcoord, 1u);
  EXPECT_TRUE(t.texture_uri.empty());
  EXPECT_EQ(t.texture_mime, "image/png");
  EXPECT_EQ(t.texture_data, bytes_of("tiny/checker.png"));  // same bytes as embedded
  EXPECT_EQ(m.materials[1].name, "red");
  EXPECT_TRUE(m.materials[1].double_sided);
  EXPECT_FALSE(t.double_sided);

  // Plain node: (1,1,0) has every attribute as stored.
  uint32_t w = wedge_of(m, find_vertex(m, {1, 1, 0}));
  ASSERT_NE(w, ~0u);
  // glTF's UV origin is top-left, the Mesh's bottom-left: v is flipped on import.
  EXPECT_EQ(m.uv0[2 * w], 1.0f);  // stored (1, 0)
  EXPECT_EQ(m.uv0[2 * w + 1], 1.0f);
  EXPECT_EQ(m.uv1[2 * w], 1.0f);  // normalised ushort (65535, 65535)
  EXPECT_EQ(m.uv1[2 * w + 1], 0.0f);
  EXPECT_EQ(std::vector<float>(&m.colors[4 * w], &m.colors[4 * w + 4]), (std::vector<float>{0, 0, 1, 1}));
  EXPECT_EQ(std::vector<uint16_t>(&m.joints[4 * w], &m.joints[4 * w + 4]), (std::vector<uint16_t>{1, 2, 3, 4}));
  EXPECT_EQ(std::vector<float>(&m.weights[4 * w], &m.weights[4 * w + 4]), (std::vector<float>{0.5f, 0.25f, 0.125f, 0.125f}));
  // Moved node: T(0,0,2) R(90 deg about z) S(2): (1,0,0) -> (0,2,2), (1,1,0) -> (-2,2,2).
  EXPECT_TRUE(find_vertex(m, {0, 2, 2}, 1e-5f).valid());
  VertexId moved = find_vertex(m, {-2, 2, 2}, 1e-5f);
  ASSERT_TRUE(moved.valid());
  uint32_t wm = wedge_of(m, moved);
  EXPECT_NEAR(m.normals[3 * wm + 2], 1.0f, 1e-6f);  // rotation about z keeps +z
  EXPECT_EQ(m.materials[m.face_material[0].value].name, "textured");
  for (uint32_t f = 0; f < m.face_count(); ++f) EXPECT_GT(face_normal_z(m, f), 0.0f) << f;
  EXPECT_EQ(compute_stats(m).components, 4u);
}

TEST(ImportGltf, ExternalBufferStripMirroredAndNestedNodes) {
  ImportReport r;
  Mesh m = load("tiny/scene.gltf", &r);
  EXPECT_EQ(m.vertex_count(), 8u);
  EXPECT_EQ(m.face_count(), 4u);
  EXPECT_EQ(m.attributes, uint32_t(kAttrNormal | kAttrUV0));
  ASSERT_EQ(m.materials.size(), 1u);
  EXPECT_EQ(m.materials[0].name, "checker");
  EXPECT_EQ(m.materials[0].texture_uri, "checker.png");
  EXPECT_TRUE(m.materials[0].texture_data.empty());
  // Mirrored node: x in [-1, 0]; nested node: (x, y + 10, 5).
  EXPECT_TRUE(find_vertex(m, {-1, 1, 0}).valid());
  EXPECT_TRUE(find_vertex(m, {1, 11, 5}).valid());
  EXPECT_FALSE(find_vertex(m, {1, 0, 0}).valid());
  // The mirror flips the winding back: every face still faces +z like its normals.
  for (uint32_t f = 0; f < m.face_count(); ++f) EXPECT_GT(face_normal_z(m, f), 0.0f) << f;
  for (uint32_t w = 0; w < m.wedge_count(); ++w) EXPECT_EQ(m.normals[3 * w + 2], 1.0f);
  EXPECT_EQ(compute_stats(m).components, 2u);
}

// ---------------------------------------------------------------------------------------
// Bad inputs
// ---------------------------------------------------------------------------------------

TEST(ImportErrors, MissingFile) { expect_error(data_path("bad/does_not_exist.obj"), ErrorCode::kIo, {"cannot open"}); }

TEST(ImportErrors, UnknownExtension) {
  expect_error(data_path("bad/mesh.xyz"), ErrorCode::kUnsupported,
               {"unknown extension '.xyz' (expected .obj, .ply, .off, .stl, .gltf or .glb)"});
}

TEST(ImportErrors, ExtensionIsCaseInsensitive) {
  std::string dir = test::temp_dir();
  std::filesystem::copy_file(data_path("tiny/colors.obj"), dir + "/COLORS.OBJ");
  EXPECT_EQ(import_mesh(dir + "/COLORS.OBJ").face_count(), 1u);
  std::filesystem::remove_all(dir);
}

TEST(ImportErrors, TruncatedBinaryPly) { expect_error(data_path("bad/truncated.ply"), ErrorCode::kMalformed, {"truncated", "(face 5)"}); }

TEST(ImportErrors, TruncatedStl) { expect_error(data_path("bad/truncated.stl"), ErrorCode::kMalformed, {"truncated", "12 triangles"}); }

TEST(ImportErrors, TruncatedGlb) { expect_error(data_path("bad/truncated.glb"), ErrorCode::kMalformed, {"truncated", "2368 bytes"}); }

TEST(ImportErrors, GarbageNumberInObj) {
  expect_error(data_path("bad/garbage_number.obj"), ErrorCode::kMalformed, {"bad number 'abc'", "(line 2)"});
}

TEST(ImportErrors, NanCoordinate) { expect_error(data_path("bad/nan.obj"), ErrorCode::kInvalidData, {"NaN", "(line 3)"}); }

TEST(ImportErrors, InfCoordinate) { expect_error(data_path("bad/inf.obj"), ErrorCode::kInvalidData, {"Inf", "(line 4)"}); }

TEST(ImportErrors, ObjIndexOutOfRange) {
  expect_error(data_path("bad/index_range.obj"), ErrorCode::kInvalidData, {"vertex index 9 out of range", "(line 5)"});
}

TEST(ImportErrors, PlyIndexOutOfRange) {
  expect_error(data_path("bad/index_range.ply"), ErrorCode::kInvalidData, {"vertex index 7 out of range", "(face 1)"});
}

TEST(ImportErrors, OffIndexOutOfRange) {
  expect_error(data_path("bad/index_range.off"), ErrorCode::kInvalidData, {"vertex index 3 out of range", "(line 7)"});
}

TEST(ImportErrors, NoTriangles) { expect_error(data_path("bad/no_triangles.obj"), ErrorCode::kInvalidData, {"no triangles"}); }

TEST(ImportErrors, GltfAccessorOutOfBufferRange) {
  expect_error(data_path("bad/accessor_range.gltf"), ErrorCode::kMalformed, {"accessor 0", "POSITION", "exceed buffer view 0"});
}

TEST(ImportErrors, OnlyDegenerateFacesLeaveNoTriangles) {
  std::string dir = test::temp_dir();
  test::write_text(dir + "/flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n");
  expect_error(dir + "/flat.obj", ErrorCode::kInvalidData, {"no triangles", "2 degenerate"});
  std::filesystem::remove_all(dir);
}

// Small malformed inputs of every text format, written on the fly.
TEST(ImportErrors, MalformedTextInputs) {
  std::string dir = test::temp_dir();
  struct Case {
    const char* name;
    const char* text;
    ErrorCode code;
    const char* fragment;
  } cases[] = {
      {"zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", ErrorCode::kInvalidData, "index 0"},
      {"negative.obj", "v 0 0 0\nf -1 -2 -3\n", ErrorCode::kInvalidData, "(line 2)"},
      {"vt.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n", ErrorCode::kInvalidData, "texture coordinate index 2"},
      {"two.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", ErrorCode::kMalformed, "face with 2 vertices"},
      {"corner.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/2/3/4 2 3\n", ErrorCode::kMalformed, "(line 4)"},
      {"huge.obj", "v 0 1e999 0\n", ErrorCode::kInvalidData, "(line 1)"},
      {"noheader.ply", "format ascii 1.0\n", ErrorCode::kMalformed, "magic"},
      {"noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", ErrorCode::kMalformed, "end_header"},
      {"nox.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float y\nend_header\n1\n", ErrorCode::kMalformed, "x, y, z"},
      {"count.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
       ErrorCode::kMalformed, "truncated"},
      {"list.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n",
       ErrorCode::kMalformed, "(face 0)"},
      {"type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n", ErrorCode::kMalformed, "float128"},
      {"short.off", "OFF\n100 1 0\n0 0 0\n", ErrorCode::kMalformed, "truncated"},
      {"header.off", "OFX\n", ErrorCode::kMalformed, "not an OFF file"},
      {"binary.off", "OFF BINARY\n", ErrorCode::kUnsupported, "binary OFF"},
      {"bad.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 zero\n", ErrorCode::kMalformed, "(line 4)"},
      {"tiny.stl", "abc", ErrorCode::kMalformed, "truncated"},
      {"empty.gltf", "", ErrorCode::kMalformed, "glTF"},
      {"json.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [", ErrorCode::kMalformed, "glTF"},
      {"nomesh.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"scenes\": [{\"nodes\": [0]}], \"nodes\": [{\"mesh\": 3}]}",
       ErrorCode::kMalformed, "mesh 3 does not exist"},
      {"cycle.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"scenes\": [{\"nodes\": [0]}], \"nodes\": [{\"children\": [1]}, {\"children\": [0]}]}",
       ErrorCode::kMalformed, "reached twice"},
      {"nobin.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"buffers\": [{\"uri\": \"missing.bin\", \"byteLength\": 12}]}",
       ErrorCode::kIo, "missing.bin"},
      {"sparse.gltf",
       "{\"asset\":{\"version\":\"2.0\"},\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0}}]}],"
       "\"buffers\":[{\"uri\":\"data:application/octet-stream;base64,AAAAAAAAAAAAAAAA\",\"byteLength\":12}],\"bufferViews\":[{\"buffer\":0,\"byteLength\":12}],"
       "\"accessors\":[{\"componentType\":5126,\"count\":3,\"type\":\"VEC3\",\"sparse\":{\"count\":1,\"indices\":{\"bufferView\":0,\"componentType\":5125},\"values\":{\"bufferView\":0}}}]}",
       ErrorCode::kUnsupported, "sparse"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    test::write_text(dir + "/" + c.name, c.text);
    expect_error(dir + "/" + c.name, c.code, {c.fragment});
  }
  std::filesystem::remove_all(dir);
}

// Every prefix of each binary file fails cleanly (an Error, never a crash).
TEST(ImportErrors, BinaryFilesTruncatedAtEveryLength) {
  std::string dir = test::temp_dir();
  for (const char* name : {"cube_le.ply", "cube_be.ply", "cube.stl", "scene.glb"}) {
    std::vector<uint8_t> full = bytes_of(std::string("tiny/") + name);
    std::string ext = std::strrchr(name, '.');
    std::string path = dir + "/cut" + ext;
    for (size_t n = 0; n < full.size(); ++n) {
      write_bytes(path, full.data(), n);
      try {
        import_mesh(path);
        ADD_FAILURE() << name << " cut at " << n << " imported";
      } catch (const Error& e) {
        EXPECT_NE(e.code(), ErrorCode::kIo) << e.what();
      }
    }
  }
  std::filesystem::remove_all(dir);
}

// Overwriting bytes anywhere (every fifth, with 0x00 and 0xff) gives an Error or a valid
// mesh, never a crash.
TEST(ImportErrors, CorruptedBytesNeverCrash) {
  std::string dir = test::temp_dir();
  for (const char* name : {"cube_le.ply", "cube.stl", "scene.glb"}) {
    std::vector<uint8_t> full = bytes_of(std::string("tiny/") + name);
    std::string ext = std::strrchr(name, '.');
    std::string path = dir + "/bad" + ext;
    for (size_t i = 0; i < full.size(); i += 5) {
      for (uint8_t value : {uint8_t(0xff), uint8_t(0x00)}) {
        std::vector<uint8_t> copy = full;
        copy[i] = value;
        write_bytes(path, copy.data(), copy.size());
        try {
          Mesh m = import_mesh(path);
          validate_mesh(m);
        } catch (const Error&) {
        }
      }
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(ImportErrors, ProgressCanAbort) {
  ImportOptions o;
  int calls = 0;
  o.progress = [&](float f) {
    EXPECT_GE(f, 0.0f);
    EXPECT_LE(f, 1.0f);
    return ++calls < 2;
  };
  try {
    import_mesh(data_path("cow.obj"), o);
    ADD_FAILURE() << "not aborted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kAborted);
  }
}

// ---------------------------------------------------------------------------------------
// Bundled models
// ---------------------------------------------------------------------------------------

TEST(ImportModels, Cow) {
  ImportReport r;
  Mesh m = load("cow.obj", &r);
  EXPECT_EQ(m.vertex_count(), 2903u);
  EXPECT_EQ(m.face_count(), 5804u);
  EXPECT_EQ(r.degenerate_faces_dropped + r.duplicate_faces_dropped, 0u);
  validate_mesh(m);
}

TEST(ImportModels, BunnyCountsAndUnusedVertices) {
  ImportReport r;
  Mesh m = load("stanford-bunny.obj", &r);
  EXPECT_EQ(r.input_vertices, 35947u);
  EXPECT_EQ(r.input_faces, 69451u);
  // bun_zipper lists 1113 vertices that no face uses; the importer removes them.
  EXPECT_EQ(m.vertex_count(), 34834u);
  EXPECT_EQ(m.face_count(), 69451u);
  EXPECT_EQ(r.degenerate_faces_dropped + r.duplicate_faces_dropped, 0u);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("1113 welded vertices used by no face were removed"), std::string::npos) << r.warnings[0];
  EXPECT_EQ(m.attributes, 0u);
  MeshStats s = compute_stats(m);
  EXPECT_GT(s.boundary_edges, 0u);  // open bottom
  EXPECT_EQ(s.components, 1u);
}

TEST(ImportModels, SpotHasUvSeams) {
  Mesh m = load("spot.obj");
  EXPECT_EQ(m.vertex_count(), 2930u);
  EXPECT_EQ(m.face_count(), 5856u);
  EXPECT_EQ(m.attributes, uint32_t(kAttrUV0));
  MeshStats s = compute_stats(m);
  EXPECT_GT(s.wedges, s.vertices);
  EXPECT_GT(s.seam_edges, 0u);
  EXPECT_EQ(s.boundary_edges, 0u);
}

TEST(ImportModels, TeapotWeldsDuplicateVertices) {
  ImportReport r;
  Mesh m = load("teapot.obj", &r);
  EXPECT_EQ(r.input_vertices, 3644u);
  EXPECT_EQ(m.vertex_count(), 3241u);  // 403 repeated positions weld
  EXPECT_EQ(m.face_count(), 6320u);
  EXPECT_GT(compute_stats(m).boundary_edges, 0u);
}

TEST(ImportModels, FandiskAndSuzanne) {
  Mesh f = load("fandisk.obj");
  EXPECT_EQ(f.vertex_count(), 6475u);
  EXPECT_EQ(f.face_count(), 12946u);
  ImportReport r;
  Mesh s = load("suzanne.obj", &r);
  // Two pairs of vertices share positions; after welding one triangle repeats another.
  EXPECT_EQ(r.input_vertices, 507u);
  EXPECT_EQ(s.vertex_count(), 505u);
  EXPECT_EQ(s.face_count(), 967u);
  EXPECT_EQ(r.duplicate_faces_dropped, 1u);
  EXPECT_EQ(r.input_faces, 500u);
  EXPECT_EQ(r.triangulated_polygons, 468u);
  EXPECT_EQ(s.attributes, uint32_t(kAttrNormal));
}

}  // namespace
}  // namespace semisimp
