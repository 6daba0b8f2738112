// export_mesh and export_lod_chain: exact file contents for tiny meshes, atomicity, texture
// handling, glTF validity (Khronos glTF-Validator through tests/tools/validate_gltf.mjs),
// the MSFT_lod layout, and import -> export -> import round trips of the bundled models.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "semisimp/authoring.h"
#include "test_support.h"

namespace semisimp {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::file_exists;
using test::list_dir;
using test::read_text;
using test::temp_dir;

// Two valid 2x2 RGBA PNGs (red and blue), small enough to embed in the test.
const std::vector<uint8_t> kRedPng = {
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00,
    0x00, 0x00, 0x02, 0x00, 0x00, 0x00, 0x02, 0x08, 0x06, 0x00, 0x00, 0x00, 0x72, 0xb6, 0x0d, 0x24, 0x00,
    0x00, 0x00, 0x11, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0xf8, 0xcf, 0xc0, 0xf0, 0x1f, 0x84, 0x19,
    0x60, 0x0c, 0x00, 0x47, 0xca, 0x07, 0xf9, 0x67, 0x59, 0x6e, 0xb7, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45,
    0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
const std::vector<uint8_t> kBluePng = {
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00,
    0x00, 0x00, 0x02, 0x00, 0x00, 0x00, 0x02, 0x08, 0x06, 0x00, 0x00, 0x00, 0x72, 0xb6, 0x0d, 0x24, 0x00,
    0x00, 0x00, 0x10, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0x60, 0x60, 0xf8, 0xff, 0x1f, 0x82, 0xa1,
    0x0c, 0x00, 0x3f, 0xd2, 0x07, 0xf9, 0xb4, 0x12, 0x4f, 0xcd, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e,
    0x44, 0xae, 0x42, 0x60, 0x82};

void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  write_file_atomic(path, bytes.data(), bytes.size());
}

// A 2x2-quad grid with a bump, carrying every attribute and two materials split down the
// middle: material 0 ("skin A") has an embedded PNG, material 1 ("metal") a texture file
// `tex/blue.png` beside its (fictitious) source file `SRC_DIR/model.obj`. Wedges are one
// per (vertex, material) pair, as an importer would make them.
Mesh make_full_mesh(const std::string& src_dir) {
  Mesh m;
  m.attributes = kAttrNormal | kAttrUV0 | kAttrUV1 | kAttrColor | kAttrJoints | kAttrWeights;
  for (uint32_t j = 0; j <= 2; ++j)
    for (uint32_t i = 0; i <= 2; ++i)
      m.positions.insert(m.positions.end(), {0.5f * float(i), 0.5f * float(j), (i == 1 && j == 1) ? 0.25f : 0.0f});
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> wedge_of;
  auto wedge = [&](uint32_t v, uint32_t mat) {
    auto it = wedge_of.find({v, mat});
    if (it != wedge_of.end()) return it->second;
    uint32_t w = m.wedge_count();
    wedge_of[{v, mat}] = w;
    m.wedge_vertex.push_back(VertexId(v));
    float x = m.positions[3 * v], y = m.positions[3 * v + 1];
    float nx = x - 0.5f, ny = y - 0.5f, nz = 1.0f;
    float len = std::sqrt(nx * nx + ny * ny + nz * nz);
    m.normals.insert(m.normals.end(), {nx / len, ny / len, nz / len});
    m.uv0.insert(m.uv0.end(), {x, y});
    m.uv1.insert(m.uv1.end(), {2.0f * x + float(mat), 3.0f * y});
    m.colors.insert(m.colors.end(), {x, y, 0.5f, mat ? 0.75f : 1.0f});
    m.joints.insert(m.joints.end(), {uint16_t(v), uint16_t(v + 1), 0, 0});
    m.weights.insert(m.weights.end(), {0.75f, 0.25f, 0.0f, 0.0f});
    return w;
  };
  for (uint32_t j = 0; j < 2; ++j)
    for (uint32_t i = 0; i < 2; ++i) {
      uint32_t a = j * 3 + i, b = a + 1, c = a + 3, d = c + 1;
      uint32_t mat = i;  // left column material 0, right column material 1
      for (uint32_t v : {a, b, d, a, d, c}) m.corners.push_back(WedgeId(wedge(v, mat)));
      m.face_material.push_back(MaterialId(mat));
      m.face_material.push_back(MaterialId(mat));
    }
  Material skin;
  skin.name = "skin A";
  const float skin_color[4] = {0.8f, 0.6f, 0.4f, 1.0f};
  std::copy(skin_color, skin_color + 4, skin.base_color);
  skin.metallic = 0.25f;
  skin.roughness = 0.5f;
  skin.double_sided = true;
  skin.texture_data = kRedPng;
  skin.texture_mime = "image/png";
  Material metal;
  metal.name = "metal";
  metal.base_color[3] = 0.5f;
  metal.metallic = 1.0f;
  metal.texture_uri = "tex/blue.png";
  metal.texture_texcoord = 1;
  m.materials = {skin, metal};
  fs::create_directories(src_dir + "/tex");
  write_bytes(src_dir + "/tex/blue.png", kBluePng);
  m.source_path = src_dir + "/model.obj";
  return m;
}

// ---- reading glTF output back (JSON + binary buffer) ----

struct Gltf {
  json j;
  std::vector<uint8_t> bin;  // buffer 0
};

uint32_t le32(const uint8_t* p) { return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24; }

// Reads .glb (JSON + BIN chunk) or .gltf with a sidecar buffer file.
Gltf load_gltf(const std::string& path) {
  Gltf g;
  std::vector<uint8_t> bytes = read_file(path);
  if (path.ends_with(".glb")) {
    EXPECT_GE(bytes.size(), 20u);
    EXPECT_EQ(std::memcmp(bytes.data(), "glTF", 4), 0);
    EXPECT_EQ(le32(&bytes[8]), bytes.size());
    uint32_t json_len = le32(&bytes[12]);
    g.j = json::parse(bytes.begin() + 20, bytes.begin() + 20 + json_len);
    size_t at = 20 + json_len;
    if (at + 8 <= bytes.size()) {
      uint32_t bin_len = le32(&bytes[at]);
      g.bin.assign(bytes.begin() + long(at) + 8, bytes.begin() + long(at) + 8 + bin_len);
    }
  } else {
    g.j = json::parse(bytes.begin(), bytes.end());
    std::string uri = g.j["buffers"][0]["uri"];
    if (!uri.starts_with("data:")) g.bin = read_file(fs::path(path).parent_path() / uri);
  }
  return g;
}

// The values of accessor `a` as doubles (float, uint16 or uint32 components).
std::vector<double> accessor_values(const Gltf& g, int a) {
  const json& acc = g.j["accessors"][a];
  const json& view = g.j["bufferViews"][acc["bufferView"].get<int>()];
  size_t offset = view.value("byteOffset", 0) + acc.value("byteOffset", 0);
  static const std::map<std::string, int> kComponents = {{"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4}};
  size_t n = acc["count"].get<size_t>() * size_t(kComponents.at(acc["type"]));
  int type = acc["componentType"];
  std::vector<double> out;
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* p = g.bin.data() + offset;
    if (type == 5126) {
      float f;
      std::memcpy(&f, p + 4 * i, 4);
      out.push_back(f);
    } else if (type == 5123) {
      uint16_t u;
      std::memcpy(&u, p + 2 * i, 2);
      out.push_back(u);
    } else {
      EXPECT_EQ(type, 5125);
      uint32_t u;
      std::memcpy(&u, p + 4 * i, 4);
      out.push_back(u);
    }
  }
  return out;
}

// ---- the Khronos validator ----

// Runs the validator on `file`; fails (never skips) when node or the validator is missing.
::testing::AssertionResult ValidGltf(const std::string& file, json* report_out = nullptr) {
  const std::string dir = SEMISIMP_GLTF_VALIDATOR_DIR;
  if (!file_exists(dir + "/package.json"))
    return ::testing::AssertionFailure() << "glTF-Validator is not installed at " << dir
                                         << " (run scripts/setup.sh)";
  test::CommandResult r = test::run("node '" + std::string(SEMISIMP_SOURCE_DIR) + "/tests/tools/validate_gltf.mjs' '" +
                                    dir + "' '" + file + "'");
  if (r.exit_code == 127) return ::testing::AssertionFailure() << "node is not installed (needed by the glTF tests)";
  if (r.exit_code != 0 && r.exit_code != 1)
    return ::testing::AssertionFailure() << "validator did not run (exit " << r.exit_code << "): " << r.err;
  json report;
  try {
    report = json::parse(r.out);
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "validator printed no JSON report: " << e.what() << "\n" << r.out;
  }
  if (report_out) *report_out = report;
  if (report["issues"]["numErrors"] != 0 || r.exit_code != 0)
    return ::testing::AssertionFailure() << file << " has validation errors:\n" << report["issues"].dump(2);
  return ::testing::AssertionSuccess();
}

std::set<std::string> issue_codes(const json& report) {
  std::set<std::string> codes;
  for (const json& m : report["issues"]["messages"]) codes.insert(m["code"].get<std::string>());
  return codes;
}

template <class F>
void expect_error(ErrorCode code, const std::string& needle, F&& f) {
  try {
    f();
    ADD_FAILURE() << "no Error thrown (expected one mentioning '" << needle << "')";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

// =======================================================================================
// Dispatch and atomicity
// =======================================================================================

TEST(Export, UnsupportedExtensionIsRejectedAndWritesNothing) {
  std::string dir = temp_dir();
  for (const char* name : {"mesh.stl", "mesh", "mesh.objx"}) {
    std::string path = dir + "/" + name;
    expect_error(ErrorCode::kUnsupported, path, [&] { export_mesh(test::make_grid(1), path); });
    expect_error(ErrorCode::kUnsupported, ".obj, .ply, .gltf or .glb", [&] { export_mesh(test::make_grid(1), path); });
  }
  EXPECT_TRUE(list_dir(dir).empty());
}

TEST(Export, ExtensionIsCaseInsensitive) {
  std::string dir = temp_dir();
  export_mesh(test::make_grid(1), dir + "/A.OBJ");
  export_mesh(test::make_grid(1), dir + "/B.Ply");
  export_mesh(test::make_grid(1), dir + "/C.GLB");
  EXPECT_EQ(list_dir(dir), (std::vector<std::string>{"A.OBJ", "A.mtl", "B.Ply", "C.GLB"}));
}

TEST(Export, MissingDirectoryThrowsIoAndLeavesNothing) {
  std::string dir = temp_dir();
  Mesh full = make_full_mesh(dir + "/src");
  for (const char* ext : {".obj", ".ply", ".gltf", ".glb"}) {
    std::string path = dir + "/missing/out" + ext;
    expect_error(ErrorCode::kIo, dir + "/missing/", [&] { export_mesh(full, path); });
  }
  EXPECT_EQ(list_dir(dir), (std::vector<std::string>{"src"}));
  EXPECT_EQ(list_dir(dir + "/src"), (std::vector<std::string>{"tex"}));
}

TEST(Export, FailedMainWriteRemovesTheSidecarsAlreadyWritten) {
  // The output name is an existing directory: sidecars (.mtl, image, .bin) are written
  // first, then renaming the main file fails; nothing of this export may remain.
  std::string dir = temp_dir();
  Mesh full = make_full_mesh(dir + "/src");
  for (const char* ext : {".obj", ".ply", ".gltf"}) {
    std::string out = dir + "/out";
    fs::create_directories(out + "/x" + ext);
    expect_error(ErrorCode::kIo, out + "/x" + ext, [&] { export_mesh(full, out + "/x" + ext); });
    EXPECT_EQ(list_dir(out), (std::vector<std::string>{std::string("x") + ext})) << ext;
    fs::remove_all(out);
  }
}

TEST(Export, BrokenMeshIsRejected) {
  std::string dir = temp_dir();
  Mesh m = test::make_grid(1);
  m.corners[4] = WedgeId(99);
  for (const char* ext : {".obj", ".ply", ".gltf", ".glb"})
    expect_error(ErrorCode::kInvalidData, "wedge out of range", [&] { export_mesh(m, dir + "/m" + ext); });
  Mesh empty;
  expect_error(ErrorCode::kInvalidData, "no faces", [&] { export_mesh(empty, dir + "/e.glb"); });
  Mesh nan = test::make_grid(1);
  nan.positions[4] = std::nanf("");
  expect_error(ErrorCode::kInvalidData, "vertex 1", [&] { export_mesh(nan, dir + "/n.obj"); });
  Mesh short_uv = test::make_grid(1);
  short_uv.uv0.pop_back();
  expect_error(ErrorCode::kInvalidData, "uv0", [&] { export_mesh(short_uv, dir + "/u.ply"); });
  EXPECT_TRUE(list_dir(dir).empty());
}

// =======================================================================================
// OBJ
// =======================================================================================

TEST(ExportObj, GridIsWrittenExactly) {
  std::string dir = temp_dir();
  export_mesh(test::make_grid(1), dir + "/g.obj");
  EXPECT_EQ(list_dir(dir), (std::vector<std::string>{"g.mtl", "g.obj"}));
  EXPECT_EQ(read_text(dir + "/g.obj"),
            "# semisimp export: 4 vertices, 2 faces\nmtllib g.mtl\n"
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
            "vt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\n"
            "vn 0 0 1\nvn 0 0 1\nvn 0 0 1\nvn 0 0 1\n"
            "usemtl grid\nf 1/1/1 2/2/2 4/4/4\nf 1/1/1 4/4/4 3/3/3\n");
  EXPECT_EQ(read_text(dir + "/g.mtl"), "# semisimp export\nnewmtl grid\nKd 1 1 1\nd 1\nPm 0\nPr 1\n\n");
}

TEST(ExportObj, CubeWithoutAttributesHasPlainFaces) {
  std::string dir = temp_dir();
  export_mesh(test::make_cube(false), dir + "/c.obj");
  std::string text = read_text(dir + "/c.obj");
  EXPECT_NE(text.find("v 1 1 1\n"), std::string::npos);
  EXPECT_NE(text.find("usemtl cube\nf 1 3 4\nf 1 4 2\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("vt"), std::string::npos);
  EXPECT_EQ(text.find("vn"), std::string::npos);
}

TEST(ExportObj, WriteAttributesFalseDropsUvAndNormals) {
  std::string dir = temp_dir();
  ExportOptions o;
  o.write_attributes = false;
  export_mesh(test::make_grid(1), dir + "/g.obj", o);
  std::string text = read_text(dir + "/g.obj");
  EXPECT_EQ(text.find("vt"), std::string::npos);
  EXPECT_EQ(text.find("vn"), std::string::npos);
  EXPECT_NE(text.find("f 1 2 4\n"), std::string::npos);
}

TEST(ExportObj, FloatsUseShortestExactDecimal) {
  std::string dir = temp_dir();
  Mesh m = test::make_grid(1);
  m.positions[0] = 0.1f;
  m.positions[1] = 1.0f / 3.0f;
  m.positions[2] = -1e-30f;
  export_mesh(m, dir + "/g.obj");
  EXPECT_NE(read_text(dir + "/g.obj").find("v 0.1 0.33333334 -1e-30\n"), std::string::npos);
}

TEST(ExportObj, MaterialsGroupsAndTextures) {
  std::string dir = temp_dir();
  Mesh full = make_full_mesh(dir + "/src");
  full.face_material[0] = MaterialId(1);  // interleave: face 0 now joins the second group
  fs::create_directories(dir + "/out");
  export_mesh(full, dir + "/out/m.obj");
  EXPECT_EQ(list_dir(dir + "/out"), (std::vector<std::string>{"m.mtl", "m.obj", "m_tex0.png"}));
  EXPECT_EQ(read_file(dir + "/out/m_tex0.png"), kRedPng);
  EXPECT_EQ(read_text(dir + "/out/m.mtl"),
            "# semisimp export\n"
            "newmtl skin_A\nKd 0.8 0.6 0.4\nd 1\nPm 0.25\nPr 0.5\nmap_Kd m_tex0.png\n\n"
            "newmtl metal\nKd 1 1 1\nd 0.5\nPm 1\nPr 1\nmap_Kd ../src/tex/blue.png\n\n");
  std::string text = read_text(dir + "/out/m.obj");
  // One usemtl per material, in material order; 3 faces of material 0, 5 of material 1.
  size_t a = text.find("usemtl skin_A\n"), b = text.find("usemtl metal\n");
  ASSERT_NE(a, std::string::npos);
  ASSERT_NE(b, std::string::npos);
  EXPECT_LT(a, b);
  EXPECT_EQ(text.find("usemtl", b + 1), std::string::npos);
  auto count_faces = [](const std::string& s) {
    size_t n = 0;
    for (size_t p = s.find("\nf "); p != std::string::npos; p = s.find("\nf ", p + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count_faces(text.substr(a, b - a)), 3u);
  EXPECT_EQ(count_faces(text.substr(b)), 5u);
  EXPECT_NE(text.find("v 0.5 0.5 0.25\n"), std::string::npos);
  EXPECT_NE(text.find("vt 0.5 0.5\n"), std::string::npos);
  EXPECT_NE(text.find("vn 0 0 1\n"), std::string::npos);
}

TEST(ExportObj, VertexColoursGoOnTheVertexLineWhenWedgesAgree) {
  std::string dir = temp_dir();
  Mesh m = test::make_grid(1);
  m.attributes |= kAttrColor;
  m.colors = {1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 1, 0.5f, 0.5f, 0.5f, 1};
  export_mesh(m, dir + "/rgb.obj");
  EXPECT_NE(read_text(dir + "/rgb.obj").find("v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nv 1 1 0 0.5 0.5 0.5\n"),
            std::string::npos);
  m.colors[3] = 0.25f;  // one alpha below 1: every v line gets an alpha
  export_mesh(m, dir + "/rgba.obj");
  EXPECT_NE(read_text(dir + "/rgba.obj").find("v 0 0 0 1 0 0 0.25\nv 1 0 0 0 1 0 1\n"), std::string::npos);
  // Two wedges of vertex 0 with different colours: OBJ cannot hold that, no colours.
  m.wedge_vertex[1] = VertexId(0);
  export_mesh(m, dir + "/none.obj");
  EXPECT_NE(read_text(dir + "/none.obj").find("v 0 0 0\nv 1 0 0\n"), std::string::npos);
}

TEST(ExportObj, MaterialNamesAreMadeUniqueAndNonEmpty) {
  std::string dir = temp_dir();
  Mesh m = test::make_grid(1);
  m.materials = {Material{}, Material{}, Material{}};
  m.materials[0].name = "a b";
  m.materials[1].name = "a_b";
  m.face_material = {MaterialId(1), MaterialId(2)};
  export_mesh(m, dir + "/g.obj");
  std::string mtl = read_text(dir + "/g.mtl");
  EXPECT_NE(mtl.find("newmtl a_b\n"), std::string::npos);
  EXPECT_NE(mtl.find("newmtl a_b_1\n"), std::string::npos);
  EXPECT_NE(mtl.find("newmtl material_2\n"), std::string::npos);
  std::string obj = read_text(dir + "/g.obj");
  EXPECT_NE(obj.find("usemtl a_b_1\nf 1/1/1 2/2/2 4/4/4\nusemtl material_2\nf 1/1/1 4/4/4 3/3/3\n"),
            std::string::npos)
      << obj;
}

TEST(ExportObj, JpegTextureDataGetsJpgName) {
  std::string dir = temp_dir();
  Mesh m = test::make_grid(1);
  m.materials[0].texture_data = {0xFF, 0xD8, 0xFF, 0xE0, 1, 2, 3};
  export_mesh(m, dir + "/g.obj");
  EXPECT_EQ(list_dir(dir), (std::vector<std::string>{"g.mtl", "g.obj", "g_tex0.jpg"}));
  EXPECT_NE(read_text(dir + "/g.mtl").find("map_Kd g_tex0.jpg\n"), std::string::npos);
}

// =======================================================================================
// PLY
// =======================================================================================

TEST(ExportPly, HeaderAndSizeOfFullMesh) {
  std::string dir = temp_dir();
  Mesh full = make_full_mesh(dir + "/src");
  fs::create_directories(dir + "/out");
  export_mesh(full, dir + "/out/m.ply");
  EXPECT_EQ(list_dir(dir + "/out"), (std::vector<std::string>{"m.ply", "m_tex0.png"}));
  std::string text = read_text(dir + "/out/m.ply");
  const std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment semisimp export\n"
      "comment material 0 skin A\ncomment texture 0 m_tex0.png\n"
      "comment material 1 metal\ncomment texture 1 ../src/tex/blue.png\n"
      "element vertex 12\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "property float s\nproperty float t\n"
      "property float red\nproperty float green\nproperty float blue\nproperty float alpha\n"
      "element face 8\nproperty list uchar int vertex_indices\nproperty int material_index\nend_header\n";
  ASSERT_EQ(text.substr(0, header.size()), header);
  EXPECT_EQ(text.size(), header.size() + 12 * 12 * 4 + 8 * (1 + 12 + 4));
  // First PLY vertex is wedge 0: vertex 0 at the origin, then its normal.
  float first[4];
  std::memcpy(first, text.data() + header.size(), sizeof first);
  EXPECT_EQ(first[0], 0.0f);
  EXPECT_EQ(first[1], 0.0f);
  EXPECT_EQ(first[2], 0.0f);
  EXPECT_EQ(first[3], full.normals[0]);
  // Last face: material 1.
  int32_t last_material;
  std::memcpy(&last_material, text.data() + text.size() - 4, 4);
  EXPECT_EQ(last_material, 1);
}

TEST(ExportPly, CubeWithoutAttributesUsesWeldedVertices) {
  std::string dir = temp_dir();
  export_mesh(test::make_cube(false), dir + "/c.ply");
  std::string text = read_text(dir + "/c.ply");
  const std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment semisimp export\ncomment material 0 cube\n"
      "element vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 12\nproperty list uchar int vertex_indices\nend_header\n";
  ASSERT_EQ(text.substr(0, header.size()), header);
  EXPECT_EQ(text.size(), header.size() + 8 * 12 + 12 * 13);
}

// =======================================================================================
// glTF
// =======================================================================================

TEST(ExportGltf, SimpleMeshesValidateInEveryContainer) {
  std::string dir = temp_dir();
  ExportOptions embed;
  embed.embed_textures = true;
  int k = 0;
  for (const Mesh& m : {test::make_grid(3), test::make_cube(true), test::make_cube(false)}) {
    std::string base = dir + "/m" + std::to_string(k++);
    export_mesh(m, base + ".gltf");
    export_mesh(m, base + ".glb");
    export_mesh(m, base + "e.gltf", embed);
    EXPECT_TRUE(ValidGltf(base + ".gltf"));
    EXPECT_TRUE(ValidGltf(base + ".glb"));
    EXPECT_TRUE(ValidGltf(base + "e.gltf"));
    EXPECT_TRUE(file_exists(base + ".bin"));
    EXPECT_FALSE(file_exists(base + "e.bin"));
    Gltf g = load_gltf(base + ".gltf");
    EXPECT_EQ(g.j["buffers"][0]["uri"], "m" + std::to_string(k - 1) + ".bin");
    EXPECT_EQ(g.j["buffers"][0]["byteLength"], g.bin.size());
    std::string embedded_uri = load_gltf(base + "e.gltf").j["buffers"][0]["uri"];
    EXPECT_TRUE(embedded_uri.starts_with("data:application/octet-stream;base64,"));
  }
  EXPECT_EQ(list_dir(dir).size(), 12u);  // 3 x (.gltf, .bin, .glb, e.gltf): no temp files
}

TEST(ExportGltf, GridHasExactAccessors) {
  std::string dir = temp_dir();
  export_mesh(test::make_grid(1), dir + "/g.glb");
  Gltf g = load_gltf(dir + "/g.glb");
  ASSERT_EQ(g.j["meshes"].size(), 1u);
  const json& prim = g.j["meshes"][0]["primitives"][0];
  EXPECT_EQ(prim["mode"], 4);
  EXPECT_EQ(prim["material"], 0);
  std::set<std::string> names;
  for (auto& [k, v] : prim["attributes"].items()) names.insert(k);
  EXPECT_EQ(names, (std::set<std::string>{"NORMAL", "POSITION", "TEXCOORD_0"}));
  const json& pos = g.j["accessors"][prim["attributes"]["POSITION"].get<int>()];
  EXPECT_EQ(pos["min"], json({0.0, 0.0, 0.0}));
  EXPECT_EQ(pos["max"], json({1.0, 1.0, 0.0}));
  EXPECT_EQ(accessor_values(g, prim["indices"]), (std::vector<double>{0, 1, 3, 0, 3, 2}));
  EXPECT_EQ(g.j["accessors"][prim["indices"].get<int>()]["componentType"], 5123);
  // v is flipped to glTF's top-left origin.
  EXPECT_EQ(accessor_values(g, prim["attributes"]["TEXCOORD_0"]), (std::vector<double>{0, 1, 1, 1, 0, 0, 1, 0}));
  EXPECT_EQ(g.j["materials"][0]["name"], "grid");
  EXPECT_EQ(g.j["materials"][0]["pbrMetallicRoughness"]["metallicFactor"], 0.0);
  EXPECT_EQ(g.j["scenes"][0]["nodes"], json({0}));
  EXPECT_EQ(g.j["scene"], 0);
}

TEST(ExportGltf, FullMeshValidatesWithTexturesInEveryContainer) {
  std::string dir = temp_dir();
  Mesh full = make_full_mesh(dir + "/src");
  fs::create_directories(dir + "/out");
  ExportOptions embed;
  embed.embed_textures = true;
  export_mesh(full, dir + "/out/a.gltf");
  export_mesh(full, dir + "/out/b.glb");
  export_mesh(full, dir + "/out/c.gltf", embed);
  export_mesh(full, dir + "/out/d.glb", embed);
  EXPECT_EQ(list_dir(dir + "/out"),
            (std::vector<std::string>{"a.bin", "a.gltf", "a_tex0.png", "b.glb", "c.gltf", "d.glb"}));
  for (const char* f : {"a.gltf", "b.glb", "c.gltf", "d.glb"}) {
    json report;
    EXPECT_TRUE(ValidGltf(dir + "/out/" + f, &report)) << f;
    // Every accessor, view, image and material is used; no data is emitted in vain. The
    // one exception is the UV set a primitive's material does not sample: it is mesh
    // data (e.g. a lightmap set) and is kept.
    for (const json& msg : report["issues"]["messages"]) {
      if (msg["code"] != "UNUSED_OBJECT") continue;
      EXPECT_NE(msg["pointer"].get<std::string>().find("/attributes/TEXCOORD_"), std::string::npos) << f << msg;
    }
    EXPECT_EQ(report["info"]["materialCount"], 2) << f;
    EXPECT_EQ(report["info"]["hasTextures"], true) << f;
    EXPECT_EQ(report["info"]["maxUVs"], 2) << f;
    EXPECT_EQ(report["info"]["maxInfluences"], 4) << f;
  }
  EXPECT_EQ(read_file(dir + "/out/a_tex0.png"), kRedPng);

  // Separate: embedded bytes as a sidecar image, the file texture by relative URI.
  Gltf a = load_gltf(dir + "/out/a.gltf");
  ASSERT_EQ(a.j["images"].size(), 2u);
  EXPECT_EQ(a.j["images"][0]["uri"], "a_tex0.png");
  EXPECT_EQ(a.j["images"][1]["uri"], "../src/tex/blue.png");
  // GLB without embedding: the embedded texture in a buffer view, the file by reference.
  Gltf b = load_gltf(dir + "/out/b.glb");
  EXPECT_EQ(b.j["images"][0]["mimeType"], "image/png");
  ASSERT_TRUE(b.j["images"][0].contains("bufferView"));
  const json& view = b.j["bufferViews"][b.j["images"][0]["bufferView"].get<int>()];
  const long at = view.value("byteOffset", 0L);
  EXPECT_EQ(std::vector<uint8_t>(b.bin.begin() + at, b.bin.begin() + at + view["byteLength"].get<long>()), kRedPng);
  EXPECT_EQ(b.j["images"][1]["uri"], "../src/tex/blue.png");
  // Embedded .gltf: both images as data URIs.
  Gltf c = load_gltf(dir + "/out/c.gltf");
  for (int i = 0; i < 2; ++i)
    EXPECT_TRUE(c.j["images"][i]["uri"].get<std::string>().starts_with("data:image/png;base64,"));
  // Embedded GLB: both images in buffer views.
  Gltf d = load_gltf(dir + "/out/d.glb");
  for (int i = 0; i < 2; ++i) EXPECT_TRUE(d.j["images"][i].contains("bufferView"));

  // Materials: factors, double-sidedness, texture bindings (material 1 samples UV set 1).
  const json& m0 = a.j["materials"][0];
  const json& m1 = a.j["materials"][1];
  EXPECT_EQ(m0["name"], "skin A");
  EXPECT_EQ(m0["doubleSided"], true);
  EXPECT_EQ(m0["pbrMetallicRoughness"]["baseColorFactor"], json({0.8f, 0.6f, 0.4f, 1.0f}));
  EXPECT_EQ(m0["pbrMetallicRoughness"]["metallicFactor"], 0.25);
  EXPECT_EQ(m0["pbrMetallicRoughness"]["roughnessFactor"], 0.5);
  EXPECT_EQ(m0["pbrMetallicRoughness"]["baseColorTexture"]["index"], 0);
  EXPECT_FALSE(m0["pbrMetallicRoughness"]["baseColorTexture"].contains("texCoord"));
  EXPECT_EQ(m1["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"], 1);
  EXPECT_EQ(m1["alphaMode"], "BLEND");

  // Primitives: one per material, each with only its own wedges (6 left, 6 right).
  const json& prims = a.j["meshes"][0]["primitives"];
  ASSERT_EQ(prims.size(), 2u);
  for (int p = 0; p < 2; ++p) {
    EXPECT_EQ(prims[p]["material"], p);
    EXPECT_EQ(a.j["accessors"][prims[p]["attributes"]["POSITION"].get<int>()]["count"], 6);
    EXPECT_EQ(a.j["accessors"][prims[p]["indices"].get<int>()]["count"], 12);
  }
  // Wedge 0 (origin, material 0) comes first in primitive 0 with its exact values.
  std::vector<double> nrm = accessor_values(a, prims[0]["attributes"]["NORMAL"]);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(nrm[k], full.normals[k]);
  std::vector<double> col = accessor_values(a, prims[1]["attributes"]["COLOR_0"]);
  EXPECT_EQ(col[3], 0.75);
  std::vector<double> jnt = accessor_values(a, prims[0]["attributes"]["JOINTS_0"]);
  EXPECT_EQ(std::vector<double>(jnt.begin(), jnt.begin() + 4), (std::vector<double>{0, 1, 0, 0}));
  std::vector<double> wgt = accessor_values(a, prims[0]["attributes"]["WEIGHTS_0"]);
  EXPECT_EQ(std::vector<double>(wgt.begin(), wgt.begin() + 4), (std::vector<double>{0.75, 0.25, 0, 0}));
  // Its first wedge is wedge 4 (vertex (0.5, 0), material 1): uv1 = (2, 0), flipped to (2, 1).
  std::vector<double> uv1 = accessor_values(a, prims[1]["attributes"]["TEXCOORD_1"]);
  EXPECT_EQ(std::vector<double>(uv1.begin(), uv1.begin() + 2), (std::vector<double>{2, 1}));
}

TEST(ExportGltf, InvalidValuesAreRepairedForTheValidator) {
  std::string dir = temp_dir();
  Mesh m = make_full_mesh(dir + "/src");
  // Wedge 0: zero normal, weights summing to 0.5 with a repeated joint, a negative one.
  std::fill_n(&m.normals[0], 3, 0.0f);
  m.joints[0] = 7, m.joints[1] = 7, m.joints[2] = 3, m.joints[3] = 9;
  m.weights[0] = 0.2f, m.weights[1] = 0.1f, m.weights[2] = 0.2f, m.weights[3] = -0.5f;
  // Wedge 1: a long normal; all-zero weights.
  m.normals[3] = 0, m.normals[4] = 3, m.normals[5] = 4;
  std::fill_n(&m.weights[4], 4, 0.0f);
  // Wedge 2: 0.7 0.2 0.1, a sum the validator's float accumulation may find off by an ulp:
  // kept or renormalized, the result must validate.
  m.weights[8] = 0.7f, m.weights[9] = 0.2f, m.weights[10] = 0.1f, m.weights[11] = 0.0f;
  export_mesh(m, dir + "/r.gltf");
  EXPECT_TRUE(ValidGltf(dir + "/r.gltf"));
  Gltf g = load_gltf(dir + "/r.gltf");
  const json& attrs = g.j["meshes"][0]["primitives"][0]["attributes"];
  std::vector<double> nrm = accessor_values(g, attrs["NORMAL"]);
  EXPECT_EQ(std::vector<double>(nrm.begin(), nrm.begin() + 6), (std::vector<double>{0, 0, 1, 0, 0.6f, 0.8f}));
  std::vector<double> jnt = accessor_values(g, attrs["JOINTS_0"]);
  std::vector<double> wgt = accessor_values(g, attrs["WEIGHTS_0"]);
  EXPECT_EQ(std::vector<double>(jnt.begin(), jnt.begin() + 8), (std::vector<double>{7, 0, 3, 0, 1, 0, 0, 0}));
  EXPECT_NEAR(wgt[0], 0.6, 1e-7);
  EXPECT_EQ(wgt[1], 0.0);
  EXPECT_NEAR(wgt[2], 0.4, 1e-7);
  EXPECT_EQ(wgt[3], 0.0);
  EXPECT_EQ(std::vector<double>(wgt.begin() + 4, wgt.begin() + 8), (std::vector<double>{1, 0, 0, 0}));
}

TEST(ExportGltf, LargePrimitivesUse32BitIndices) {
  std::string dir = temp_dir();
  export_mesh(test::make_grid(254), dir + "/small.glb");  // 65025 wedges
  export_mesh(test::make_grid(256), dir + "/large.glb");  // 66049 wedges
  Gltf s = load_gltf(dir + "/small.glb"), l = load_gltf(dir + "/large.glb");
  EXPECT_EQ(s.j["accessors"][s.j["meshes"][0]["primitives"][0]["indices"].get<int>()]["componentType"], 5123);
  EXPECT_EQ(l.j["accessors"][l.j["meshes"][0]["primitives"][0]["indices"].get<int>()]["componentType"], 5125);
  EXPECT_TRUE(ValidGltf(dir + "/small.glb"));
  EXPECT_TRUE(ValidGltf(dir + "/large.glb"));
}

TEST(ExportGltf, TextureWithoutUvsGetsAZeroUvSet) {
  std::string dir = temp_dir();
  Mesh m = test::make_cube(false);
  m.materials[0].texture_data = kRedPng;
  export_mesh(m, dir + "/c.glb");
  EXPECT_TRUE(ValidGltf(dir + "/c.glb"));
  Gltf g = load_gltf(dir + "/c.glb");
  std::vector<double> uv = accessor_values(g, g.j["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"]);
  EXPECT_EQ(uv, std::vector<double>(16, 0.0));
}

TEST(ExportGltf, MissingTextureFileCannotBeEmbedded) {
  std::string dir = temp_dir();
  Mesh m = test::make_grid(1);
  m.materials[0].texture_uri = dir + "/nothere.png";
  ExportOptions embed;
  embed.embed_textures = true;
  expect_error(ErrorCode::kIo, "nothere.png", [&] { export_mesh(m, dir + "/g.glb", embed); });
  EXPECT_TRUE(list_dir(dir).empty());
  export_mesh(m, dir + "/g.gltf");  // referencing needs no file
  EXPECT_EQ(load_gltf(dir + "/g.gltf").j["images"][0]["uri"], "nothere.png");
}

TEST(ExportGltf, OnlyPngAndJpegAreEmbedded) {
  std::string dir = temp_dir();
  Mesh m = test::make_grid(1);
  m.materials[0].texture_data = {'B', 'M', 1, 2, 3, 4};  // a BMP header: not embeddable in glTF
  m.materials[0].texture_mime = "image/bmp";
  expect_error(ErrorCode::kUnsupported, "image/bmp", [&] { export_mesh(m, dir + "/g.glb"); });
  ExportOptions embed;
  embed.embed_textures = true;
  expect_error(ErrorCode::kUnsupported, "PNG and JPEG", [&] { export_mesh(m, dir + "/g.gltf", embed); });
  EXPECT_TRUE(list_dir(dir).empty());
  export_mesh(m, dir + "/g.gltf");  // referencing files: the bytes become a sidecar
  EXPECT_EQ(list_dir(dir), (std::vector<std::string>{"g.bin", "g.gltf", "g_tex0.bin"}));
  // A declared type is overridden by the bytes.
  m.materials[0].texture_data = kRedPng;
  m.materials[0].texture_mime = "image/jpeg";
  export_mesh(m, dir + "/p.glb");
  EXPECT_EQ(load_gltf(dir + "/p.glb").j["images"][0]["mimeType"], "image/png");
  EXPECT_TRUE(ValidGltf(dir + "/p.glb"));
}

TEST(ExportGltf, UrlTexturesArePassedThroughUnchanged) {
  std::string dir = temp_dir();
  Mesh m = test::make_grid(1);
  m.materials[0].texture_uri = "https://example.com/tex%201.png";
  ExportOptions embed;
  embed.embed_textures = true;
  export_mesh(m, dir + "/g.glb", embed);  // a URL cannot be embedded: it stays a reference
  EXPECT_EQ(load_gltf(dir + "/g.glb").j["images"][0]["uri"], "https://example.com/tex%201.png");
  export_mesh(m, dir + "/g.obj");
  EXPECT_NE(read_text(dir + "/g.mtl").find("map_Kd https://example.com/tex%201.png\n"), std::string::npos);
}

// =======================================================================================
// LOD chains (MSFT_lod)
// =======================================================================================

TEST(ExportLodChain, WritesMsftLodAndValidates) {
  std::string dir = temp_dir();
  Mesh full = make_full_mesh(dir + "/src");
  Mesh lod1 = full;  // a coarser stand-in: only the first two faces (material 0)
  lod1.corners.resize(2 * 3);
  lod1.face_material.resize(2);
  std::vector<Mesh> lods = {full, lod1, test::make_grid(1)};
  lods[2].materials = full.materials;  // same material list; the grid uses material 0
  lods[2].source_path = full.source_path;
  const std::vector<float> coverage = {0.5f, 0.2f, 0.01f};
  for (const char* name : {"chain.gltf", "chain.glb"}) {
    std::string path = dir + "/" + name;
    export_lod_chain(lods, coverage, path);
    json report;
    EXPECT_TRUE(ValidGltf(path, &report)) << name;
    EXPECT_EQ(issue_codes(report).count("UNSUPPORTED_EXTENSION"), 1u) << report["issues"].dump(2);
    Gltf g = load_gltf(path);
    EXPECT_EQ(g.j["extensionsUsed"], json({"MSFT_lod"}));
    EXPECT_EQ(g.j["scenes"][0]["nodes"], json({0}));
    ASSERT_EQ(g.j["nodes"].size(), 3u);
    ASSERT_EQ(g.j["meshes"].size(), 3u);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(g.j["nodes"][i]["mesh"], i);
    EXPECT_EQ(g.j["nodes"][0]["extensions"]["MSFT_lod"]["ids"], json({1, 2}));
    EXPECT_EQ(g.j["nodes"][0]["extras"]["MSFT_screencoverage"], json({0.5f, 0.2f, 0.01f}));
    EXPECT_EQ(g.j["materials"].size(), 2u);
    EXPECT_EQ(g.j["images"].size(), 2u);  // shared by every LOD, written once
    EXPECT_EQ(g.j["meshes"][0]["primitives"].size(), 2u);
    EXPECT_EQ(g.j["meshes"][1]["primitives"].size(), 1u);  // lod1 kept only material 0 faces
    EXPECT_EQ(g.j["meshes"][2]["primitives"].size(), 1u);
    EXPECT_EQ(g.j["meshes"][1]["primitives"][0]["material"], 0);
  }
  EXPECT_EQ(list_dir(dir), (std::vector<std::string>{"chain.bin", "chain.glb", "chain.gltf", "chain_tex0.png", "src"}));
}

TEST(ExportLodChain, RejectsBadArguments) {
  std::string dir = temp_dir();
  std::vector<Mesh> two = {test::make_grid(2), test::make_grid(1)};
  expect_error(ErrorCode::kInvalidArgument, "empty", [&] { export_lod_chain({}, {}, dir + "/a.glb"); });
  expect_error(ErrorCode::kInvalidArgument, "1 values for 2 LODs",
               [&] { export_lod_chain(two, {0.5f}, dir + "/a.glb"); });
  expect_error(ErrorCode::kInvalidArgument, "screen_coverage[1]",
               [&] { export_lod_chain(two, {0.5f, 0.5f}, dir + "/a.glb"); });
  expect_error(ErrorCode::kInvalidArgument, "screen_coverage[0]",
               [&] { export_lod_chain(two, {std::nanf(""), 0.5f}, dir + "/a.glb"); });
  expect_error(ErrorCode::kUnsupported, ".gltf or .glb", [&] { export_lod_chain(two, {0.5f, 0.1f}, dir + "/a.obj"); });
  two[1].materials.push_back(Material{});
  expect_error(ErrorCode::kInvalidArgument, "lods[1]", [&] { export_lod_chain(two, {0.5f, 0.1f}, dir + "/a.glb"); });
  expect_error(ErrorCode::kIo, dir + "/no/", [&] {
    export_lod_chain({test::make_grid(1)}, {0.5f}, dir + "/no/a.glb");
  });
  EXPECT_TRUE(list_dir(dir).empty());
}

TEST(ExportLodChain, SingleLodIsAPlainMeshWithItsCoverage) {
  std::string dir = temp_dir();
  export_lod_chain({test::make_cube(true)}, {0.25f}, dir + "/one.glb");
  json report;
  EXPECT_TRUE(ValidGltf(dir + "/one.glb", &report));
  EXPECT_EQ(report["issues"]["numWarnings"], 0) << report["issues"].dump(2);
  Gltf g = load_gltf(dir + "/one.glb");
  EXPECT_EQ(g.j["nodes"].size(), 1u);
  EXPECT_FALSE(g.j["nodes"][0].contains("extensions"));
  EXPECT_FALSE(g.j.contains("extensionsUsed"));
  EXPECT_EQ(g.j["nodes"][0]["extras"]["MSFT_screencoverage"], json({0.25f}));
}

// =======================================================================================
// Round trips: import -> export -> import
// =======================================================================================

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Which attributes each format carries back.
uint32_t carried(const std::string& ext) {
  if (ext == ".obj") return kAttrNormal | kAttrUV0 | kAttrColor;
  if (ext == ".ply") return kAttrNormal | kAttrUV0 | kAttrColor;
  return kAttrNormal | kAttrUV0 | kAttrUV1 | kAttrColor | kAttrJoints | kAttrWeights;
}

// Faces in the order the OBJ and glTF writers emit them: grouped by material, stable.
std::vector<uint32_t> emitted_face_order(const Mesh& m, const std::string& ext) {
  std::vector<uint32_t> order(m.face_count());
  for (uint32_t f = 0; f < m.face_count(); ++f) order[f] = f;
  if (ext != ".ply")
    std::stable_sort(order.begin(), order.end(),
                     [&](uint32_t x, uint32_t y) { return m.face_material[x] < m.face_material[y]; });
  return order;
}

// b must be a re-import of a written as `ext`: same counts, and corner by corner the same
// position bits and attribute values. UVs are bit-exact except through glTF, whose
// top-left origin costs one rounding of 1 - v each way; normals may be renormalized by
// the importer (an ulp or two).
void expect_round_trip(const Mesh& a, const Mesh& b, const std::string& ext, const std::string& what) {
  SCOPED_TRACE(what + " via " + ext);
  ASSERT_EQ(b.vertex_count(), a.vertex_count());
  ASSERT_EQ(b.face_count(), a.face_count());
  EXPECT_EQ(b.wedge_count(), a.wedge_count());
  EXPECT_EQ(b.attributes, a.attributes & carried(ext));
  ASSERT_EQ(b.materials.size(), a.materials.size());
  std::vector<uint32_t> order = emitted_face_order(a, ext);
  const bool gltf = ext == ".gltf" || ext == ".glb";
  size_t bad = 0;
  auto check = [&](bool ok, const char* field, uint32_t f) {
    if (!ok && bad++ < 5) ADD_FAILURE() << field << " differs at face " << f;
  };
  for (uint32_t fb = 0; fb < b.face_count(); ++fb) {
    uint32_t fa = order[fb];
    check(a.materials[a.face_material[fa].value].name == b.materials[b.face_material[fb].value].name ||
              ext == ".ply",
          "material", fb);
    for (int k = 0; k < 3; ++k) {
      uint32_t wa = a.corners[3 * fa + k].value, wb = b.corners[3 * fb + k].value;
      uint32_t va = a.wedge_vertex[wa].value, vb = b.wedge_vertex[wb].value;
      for (int c = 0; c < 3; ++c) check(same_bits(a.positions[3 * va + c], b.positions[3 * vb + c]), "position", fb);
      if (b.attributes & kAttrNormal)
        for (int c = 0; c < 3; ++c) check(std::abs(a.normals[3 * wa + c] - b.normals[3 * wb + c]) <= 2.5e-7f, "normal", fb);
      for (uint32_t bit : {kAttrUV0, kAttrUV1}) {
        if (!(b.attributes & bit)) continue;
        const std::vector<float>& ua = bit == kAttrUV0 ? a.uv0 : a.uv1;
        const std::vector<float>& ub = bit == kAttrUV0 ? b.uv0 : b.uv1;
        for (int c = 0; c < 2; ++c) {
          float x = ua[2 * wa + c], y = ub[2 * wb + c];
          bool ok = gltf ? std::abs(x - y) <= 1.2e-7f * std::max(1.0f, std::abs(x)) : same_bits(x, y);
          if (!ok && bad < 5) ADD_FAILURE() << "uv component " << c << " was " << x << ", is " << y;
          check(ok, "uv", fb);
        }
      }
      if (b.attributes & kAttrColor)
        for (int c = 0; c < 4; ++c) check(same_bits(a.colors[4 * wa + c], b.colors[4 * wb + c]), "colour", fb);
      if (b.attributes & kAttrJoints)
        for (int c = 0; c < 4; ++c) check(a.joints[4 * wa + c] == b.joints[4 * wb + c], "joint", fb);
      if (b.attributes & kAttrWeights)
        for (int c = 0; c < 4; ++c) check(same_bits(a.weights[4 * wa + c], b.weights[4 * wb + c]), "weight", fb);
    }
  }
  EXPECT_EQ(bad, 0u);
}

std::string resolved_texture(const Mesh& m, uint32_t material) {
  fs::path p(m.materials[material].texture_uri);
  if (p.is_relative()) p = fs::path(m.source_path).parent_path() / p;
  return fs::weakly_canonical(p).string();
}

const char* const kModels[] = {"cow.obj",    "stanford-bunny.obj", "horse.ply",  "spot.obj",
                               "fandisk.obj", "teapot.obj",        "suzanne.obj"};

TEST(ExportRoundTrip, EveryModelThroughEveryFormat) {
  std::string dir = temp_dir();
  for (const char* model : kModels) {
    Mesh a = import_mesh(test::data_path(model));
    for (const char* ext : {".obj", ".ply", ".gltf", ".glb"}) {
      std::string out = dir + "/" + fs::path(model).stem().string() + ext;
      export_mesh(a, out);
      Mesh b = import_mesh(out);
      expect_round_trip(a, b, ext, model);
      if (std::string(ext) == ".glb") {
        EXPECT_TRUE(ValidGltf(out)) << model;
      }
    }
  }
}

TEST(ExportRoundTrip, FullMeshThroughEveryFormat) {
  std::string dir = temp_dir();
  Mesh a = make_full_mesh(dir + "/src");
  fs::create_directories(dir + "/out");
  for (const char* ext : {".obj", ".ply", ".gltf", ".glb"}) {
    std::string out = dir + "/out/full" + ext;
    export_mesh(a, out);
    Mesh b = import_mesh(out);
    Mesh expected = a;
    if (std::string(ext) == ".obj") {
      // OBJ names are whitespace-free; the border vertices' two colours cannot be per-vertex.
      expected.materials[0].name = "skin_A";
      expected.attributes &= ~uint32_t(kAttrColor);
      expected.colors.clear();
    }
    expect_round_trip(expected, b, ext, "full mesh");
    if (std::string(ext) == ".ply") continue;
    // Materials and textures survive OBJ and glTF.
    for (uint32_t m = 0; m < 2; ++m) {
      EXPECT_EQ(b.materials[m].name, expected.materials[m].name) << ext;
      for (int c = 0; c < 4; ++c) EXPECT_EQ(b.materials[m].base_color[c], a.materials[m].base_color[c]) << ext;
      EXPECT_EQ(b.materials[m].metallic, a.materials[m].metallic) << ext;
      EXPECT_EQ(b.materials[m].roughness, a.materials[m].roughness) << ext;
    }
    EXPECT_EQ(resolved_texture(b, 1), resolved_texture(a, 1)) << ext;
    if (std::string(ext) == ".glb") {
      EXPECT_EQ(b.materials[0].texture_data, kRedPng);
      EXPECT_EQ(b.materials[0].texture_mime, "image/png");
      EXPECT_EQ(b.materials[1].texture_texcoord, 1u);
      EXPECT_EQ(b.materials[0].double_sided, true);
    } else {
      EXPECT_EQ(read_file(resolved_texture(b, 0)), kRedPng) << ext;
    }
  }
}

TEST(ExportRoundTrip, PlyKeepsMaterialNamesAndTextures) {
  // PLY has no materials of its own: names and texture URIs travel in the header comments
  // `comment material M NAME` / `comment texture M URI`, which the importer must read back.
  std::string dir = temp_dir();
  Mesh a = make_full_mesh(dir + "/src");
  fs::create_directories(dir + "/out");
  export_mesh(a, dir + "/out/full.ply");
  Mesh b = import_mesh(dir + "/out/full.ply");
  ASSERT_EQ(b.materials.size(), 2u);
  EXPECT_EQ(b.materials[0].name, "skin A");
  EXPECT_EQ(b.materials[1].name, "metal");
  EXPECT_EQ(b.materials[0].texture_uri, "full_tex0.png");
  EXPECT_EQ(resolved_texture(b, 1), resolved_texture(a, 1));
}

TEST(ExportRoundTrip, SpotKeepsItsTexture) {
  std::string dir = temp_dir();
  Mesh spot = import_mesh(test::data_path("spot.obj"));
  ASSERT_EQ(spot.materials.size(), 1u);
  if (spot.materials[0].texture_uri.empty()) spot.materials[0].texture_uri = "spot_texture.png";  // spot.obj has no .mtl
  const std::string texture = fs::weakly_canonical(test::data_path("spot_texture.png")).string();
  ASSERT_EQ(resolved_texture(spot, 0), texture);
  ExportOptions embed;
  embed.embed_textures = true;
  export_mesh(spot, dir + "/spot.obj");
  export_mesh(spot, dir + "/spot.gltf");
  export_mesh(spot, dir + "/spot.glb", embed);
  // By reference: the URI written is relative to the output and points at the original.
  for (const char* f : {"spot.obj", "spot.gltf"}) {
    Mesh b = import_mesh(dir + "/" + f);
    EXPECT_EQ(resolved_texture(b, 0), texture) << f;
    EXPECT_TRUE(fs::path(b.materials[0].texture_uri).is_relative()) << f;
  }
  json report;
  EXPECT_TRUE(ValidGltf(dir + "/spot.gltf", &report));
  EXPECT_EQ(report["info"]["hasTextures"], true);
  // Embedded: the GLB carries the PNG's bytes.
  Mesh b = import_mesh(dir + "/spot.glb");
  EXPECT_EQ(b.materials[0].texture_data, read_file(texture));
  EXPECT_EQ(b.materials[0].texture_mime, "image/png");
  EXPECT_TRUE(ValidGltf(dir + "/spot.glb"));
  expect_round_trip(spot, b, ".glb", "spot");
}

TEST(ExportRoundTrip, LodChainReimportsAsItsFirstLevel) {
  // The importer reads the scene's nodes only; MSFT_lod levels are reached through the
  // extension, so a re-import yields lods[0].
  std::string dir = temp_dir();
  Mesh cow = import_mesh(test::data_path("cow.obj"));
  std::vector<Mesh> lods = {cow, test::make_grid(4)};
  lods[1].materials = cow.materials;
  export_lod_chain(lods, {0.3f, 0.05f}, dir + "/cow_lods.glb");
  EXPECT_TRUE(ValidGltf(dir + "/cow_lods.glb"));
  expect_round_trip(cow, import_mesh(dir + "/cow_lods.glb"), ".glb", "cow LOD chain");
}

}  // namespace
}  // namespace semisimp
