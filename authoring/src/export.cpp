// Mesh export: the entry point that picks a writer by extension (.obj, .ply, .gltf, .glb),
// plus what every writer shares: a structural check of the mesh, texture resolution and
// writing a set of output files all-or-nothing.
//
// Texture rule, the same for every format: a material's texture is never dropped. Embedded
// bytes (Material::texture_data) are embedded again where the format can (glTF) or written
// as an image file beside the output (NAME_texM.png/jpg). A texture_uri is resolved against
// the directory of Mesh::source_path and referenced again relative to the output's
// directory, so moving a mesh between directories keeps its texture reachable.
//
// Atomicity: each file goes through write_file_atomic (temporary file + rename); a
// multi-file output (OBJ + MTL + images, glTF + BIN) writes its sidecars first and the
// main file last, and removes what it already wrote when a later write fails.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <system_error>

#include "export_internal.h"

namespace semisimp {

namespace fs = std::filesystem;

namespace export_detail {

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

std::string file_stem(const std::string& path) { return fs::path(path).stem().string(); }

std::string sibling_path(const std::string& path, const std::string& name) {
  return (fs::path(path).parent_path() / name).string();
}

std::string uri_encode(const std::string& relative_path) {
  static const char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : relative_path) {
    if (std::isalnum(c) || c == '-' || c == '.' || c == '_' || c == '~' || c == '/') {
      out += char(c);
    } else {
      out += '%';
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}

std::string sniff_image_mime(const std::vector<uint8_t>& b) {
  if (b.size() >= 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') return "image/png";
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return "image/jpeg";
  return "";
}

std::string image_extension(const std::string& mime, const std::vector<uint8_t>& bytes) {
  std::string m = mime.empty() ? sniff_image_mime(bytes) : mime;
  if (m == "image/png") return "png";
  if (m == "image/jpeg") return "jpg";
  return "bin";
}

std::string embedded_texture_name(const std::string& output_path, uint32_t material,
                                  const std::string& extension) {
  return file_stem(output_path) + "_tex" + std::to_string(material) + "." + extension;
}

TextureSource resolve_texture(const Mesh& mesh, uint32_t m, const std::string& output_path) {
  const Material& mat = mesh.materials[m];
  TextureSource t;
  if (!mat.texture_data.empty()) {
    t.kind = TextureSource::Kind::kData;
    t.data = &mat.texture_data;
    // The bytes decide (a validator checks them against the declared type).
    t.mime = sniff_image_mime(mat.texture_data);
    if (t.mime.empty()) t.mime = mat.texture_mime;
    return t;
  }
  if (mat.texture_uri.empty()) return t;
  t.kind = TextureSource::Kind::kFile;
  // A URL ("https://...") is not a path: it is passed through unchanged and never read.
  if (mat.texture_uri.find("://") != std::string::npos) {
    t.file = t.relative = mat.texture_uri;
    t.verbatim = true;
    return t;
  }
  std::error_code ec_src, ec_out;
  fs::path src(mat.texture_uri);
  if (src.is_relative()) src = fs::path(mesh.source_path).parent_path() / src;
  src = fs::absolute(src, ec_src).lexically_normal();
  t.file = src.string();
  // Compare canonical forms so symlinked directories (/tmp -> /private/tmp) do not
  // produce a wrong "../../" chain; weakly_canonical tolerates missing files.
  fs::path from = fs::weakly_canonical(fs::absolute(fs::path(output_path), ec_out).parent_path(), ec_out);
  fs::path to = fs::weakly_canonical(src, ec_src);
  if (!ec_src && !ec_out) t.relative = to.lexically_relative(from).string();
  std::string ext = lower_extension(t.file);
  if (ext == ".png") t.mime = "image/png";
  if (ext == ".jpg" || ext == ".jpeg") t.mime = "image/jpeg";
  return t;
}

void write_outputs(const std::vector<OutputFile>& files) {
  size_t written = 0;
  try {
    for (; written < files.size(); ++written)
      write_file_atomic(files[written].path, files[written].bytes.data(), files[written].bytes.size());
  } catch (...) {
    for (size_t i = 0; i < written; ++i) {
      std::error_code ec;
      fs::remove(files[i].path, ec);
    }
    throw;
  }
}

void check_exportable(const Mesh& mesh, const std::string& path) {
  auto fail = [&](const std::string& what) {
    throw Error(ErrorCode::kInvalidData, path + ": cannot export: " + what);
  };
  const size_t nv = mesh.vertex_count(), nw = mesh.wedge_count(), nf = mesh.face_count();
  if (mesh.positions.size() != 3 * nv) fail("positions size is not a multiple of 3");
  if (mesh.corners.size() != 3 * nf) fail("corners size is not a multiple of 3");
  if (nf == 0) fail("the mesh has no faces");
  if (mesh.face_material.size() != nf) fail("face_material has " + std::to_string(mesh.face_material.size()) +
                                            " entries for " + std::to_string(nf) + " faces");
  if (mesh.materials.empty()) fail("the mesh has faces but no materials");
  struct Arr {
    uint32_t bit;
    size_t size, per;
    const char* name;
  };
  const Arr arrays[] = {{kAttrNormal, mesh.normals.size(), 3, "normals"},
                        {kAttrUV0, mesh.uv0.size(), 2, "uv0"},
                        {kAttrUV1, mesh.uv1.size(), 2, "uv1"},
                        {kAttrColor, mesh.colors.size(), 4, "colors"},
                        {kAttrJoints, mesh.joints.size(), 4, "joints"},
                        {kAttrWeights, mesh.weights.size(), 4, "weights"}};
  for (const Arr& a : arrays) {
    size_t want = (mesh.attributes & a.bit) ? a.per * nw : 0;
    if (a.size != want)
      fail(std::string(a.name) + " has " + std::to_string(a.size) + " values, expected " + std::to_string(want));
  }
  for (size_t i = 0; i < mesh.positions.size(); ++i)
    if (!std::isfinite(mesh.positions[i])) fail("position of vertex " + std::to_string(i / 3) + " is not finite");
  for (uint32_t w = 0; w < nw; ++w)
    if (mesh.wedge_vertex[w].value >= nv) fail("wedge " + std::to_string(w) + " names vertex out of range");
  for (size_t c = 0; c < mesh.corners.size(); ++c)
    if (mesh.corners[c].value >= nw) fail("face " + std::to_string(c / 3) + " names a wedge out of range");
  for (uint32_t f = 0; f < nf; ++f)
    if (mesh.face_material[f].value >= mesh.materials.size())
      fail("face " + std::to_string(f) + " names material out of range");
  for (const std::vector<float>* a : {&mesh.normals, &mesh.uv0, &mesh.uv1, &mesh.colors, &mesh.weights})
    if (!std::all_of(a->begin(), a->end(), [](float x) { return std::isfinite(x); }))
      fail("a wedge attribute value is not finite");
}

}  // namespace export_detail

void export_mesh(const Mesh& mesh, const std::string& path, const ExportOptions& options) {
  const std::string ext = export_detail::lower_extension(path);
  if (ext == ".obj") {
    export_detail::export_obj(mesh, path, options);
  } else if (ext == ".ply") {
    export_detail::export_ply(mesh, path, options);
  } else if (ext == ".gltf" || ext == ".glb") {
    export_detail::export_gltf(mesh, path, options);
  } else {
    throw Error(ErrorCode::kUnsupported, path + ": unsupported export format '" + ext +
                                             "' (expected .obj, .ply, .gltf or .glb)");
  }
}

}  // namespace semisimp
