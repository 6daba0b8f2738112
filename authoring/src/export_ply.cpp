// PLY export, binary little-endian (Greg Turk's PLY format, version 1.0).
//
// PLY has no corner attributes, so each wedge becomes one PLY vertex (x y z, then nx ny nz,
// s t, red green blue alpha as present) and faces index wedges; the importer welds equal
// positions again, which restores the vertex/wedge split exactly. When no attribute is
// written the PLY vertices are the welded vertices themselves. Every value is stored as a
// 32-bit float, so colours and UVs round-trip bit-exactly (uchar colours would quantize).
// Faces are `list uchar int vertex_indices`, plus an `int material_index` property when
// there is more than one material. Materials travel in header comments:
//   comment material M NAME        (one per material, in order)
//   comment texture M URI          (materials with a texture; URI relative to the .ply)
// Embedded texture bytes are written beside the output as NAME_texM.png/jpg. PLY holds one
// UV set (uv0, or uv1 when there is no uv0) and no skinning; those are left out.
#include <bit>
#include <cstring>

#include "export_internal.h"

namespace semisimp::export_detail {

namespace {

static_assert(std::endian::native == std::endian::little,
              "the PLY writer stores native floats as little-endian");

// Header comments are single lines.
std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\r' || c == '\n') c = ' ';
  return s;
}

template <class T>
void put(std::vector<uint8_t>& out, T value) {
  size_t at = out.size();
  out.resize(at + sizeof(T));
  std::memcpy(out.data() + at, &value, sizeof(T));
}

}  // namespace

void export_ply(const Mesh& mesh, const std::string& path, const ExportOptions& options) {
  check_exportable(mesh, path);
  std::vector<OutputFile> outputs;

  const bool attrs = options.write_attributes;
  const bool normals = attrs && (mesh.attributes & kAttrNormal);
  const std::vector<float>* uv = nullptr;
  if (attrs && (mesh.attributes & kAttrUV0)) uv = &mesh.uv0;
  else if (attrs && (mesh.attributes & kAttrUV1)) uv = &mesh.uv1;
  const bool colors = attrs && (mesh.attributes & kAttrColor);
  const bool per_wedge = normals || uv || colors;
  const bool material_index = mesh.materials.size() > 1;
  const uint32_t ply_vertices = per_wedge ? mesh.wedge_count() : mesh.vertex_count();

  std::string header = "ply\nformat binary_little_endian 1.0\ncomment semisimp export\n";
  for (uint32_t m = 0; m < mesh.materials.size(); ++m) {
    header += "comment material " + std::to_string(m) + " " + one_line(mesh.materials[m].name) + "\n";
    TextureSource t = resolve_texture(mesh, m, path);
    std::string uri;
    if (t.kind == TextureSource::Kind::kData) {
      uri = embedded_texture_name(path, m, image_extension(t.mime, *t.data));
      outputs.push_back({sibling_path(path, uri), *t.data});
    } else if (t.kind == TextureSource::Kind::kFile) {
      uri = t.relative.empty() ? t.file : t.relative;
    }
    if (!uri.empty()) header += "comment texture " + std::to_string(m) + " " + one_line(uri) + "\n";
  }
  header += "element vertex " + std::to_string(ply_vertices) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  if (normals) header += "property float nx\nproperty float ny\nproperty float nz\n";
  if (uv) header += "property float s\nproperty float t\n";
  if (colors) header += "property float red\nproperty float green\nproperty float blue\nproperty float alpha\n";
  header += "element face " + std::to_string(mesh.face_count()) + "\n";
  header += "property list uchar int vertex_indices\n";
  if (material_index) header += "property int material_index\n";
  header += "end_header\n";

  std::vector<uint8_t> out(header.begin(), header.end());
  const size_t vertex_bytes = 4 * (3 + (normals ? 3 : 0) + (uv ? 2 : 0) + (colors ? 4 : 0));
  out.reserve(out.size() + ply_vertices * vertex_bytes + mesh.face_count() * (13 + (material_index ? 4 : 0)));
  for (uint32_t i = 0; i < ply_vertices; ++i) {
    uint32_t v = per_wedge ? mesh.wedge_vertex[i].value : i;
    for (int k = 0; k < 3; ++k) put(out, mesh.positions[3 * v + k]);
    if (normals)
      for (int k = 0; k < 3; ++k) put(out, mesh.normals[3 * i + k]);
    if (uv)
      for (int k = 0; k < 2; ++k) put(out, (*uv)[2 * i + k]);
    if (colors)
      for (int k = 0; k < 4; ++k) put(out, mesh.colors[4 * i + k]);
  }
  for (uint32_t f = 0; f < mesh.face_count(); ++f) {
    put(out, uint8_t(3));
    for (int k = 0; k < 3; ++k) {
      uint32_t w = mesh.corners[3 * f + k].value;
      put(out, int32_t(per_wedge ? w : mesh.wedge_vertex[w].value));
    }
    if (material_index) put(out, int32_t(mesh.face_material[f].value));
  }
  outputs.push_back({path, std::move(out)});
  write_outputs(outputs);
}

}  // namespace semisimp::export_detail
