// Wavefront OBJ + MTL export (the OBJ format as in the Wavefront "Advanced Visualizer"
// appendix B1, MTL per B1's companion; PBR fields Pr/Pm as in the common PBR extension
// to MTL).
//
// Layout: one `v` per welded vertex (so re-import welds to the same vertex set), one `vt`
// and one `vn` per wedge (so every wedge keeps its own values, seams stay seams), faces
// `f v/vt/vn` grouped into one `usemtl` block per material (faces keep their relative
// order inside a block). Numbers are printed as the shortest decimal that reads back as
// the same float, so import(export(mesh)) is bit-exact. OBJ holds one UV set (uv0, or
// uv1 when there is no uv0) and no skinning; those are left out. Colours go on the `v`
// line (`v x y z r g b [a]`, the MeshLab/Blender extension) when every vertex's wedges
// agree on one colour, since OBJ has no per-corner colour; otherwise they are left out.
//
// The .mtl beside the output holds newmtl, Kd, d, Pm, Pr and map_Kd. Material names are
// made OBJ-safe (no whitespace, unique, never empty) since `usemtl` is matched by name.
#include <algorithm>
#include <charconv>
#include <cstdio>
#include <set>

#include "export_internal.h"

namespace semisimp::export_detail {

namespace {

class TextBuffer {
 public:
  void text(const char* s) { out_ += s; }
  void text(const std::string& s) { out_ += s; }
  void number(float x) {
    char buf[32];
    auto r = std::to_chars(buf, buf + sizeof buf, x);
    out_.append(buf, r.ptr);
  }
  void number(uint32_t x) {
    char buf[16];
    auto r = std::to_chars(buf, buf + sizeof buf, x);
    out_.append(buf, r.ptr);
  }
  void floats(const char* tag, const float* v, int n) {
    out_ += tag;
    for (int i = 0; i < n; ++i) {
      out_ += ' ';
      number(v[i]);
    }
    out_ += '\n';
  }
  std::vector<uint8_t> bytes() const { return std::vector<uint8_t>(out_.begin(), out_.end()); }
  std::string out_;
};

// `usemtl` matches by name, so names must be non-empty, whitespace-free and distinct.
std::vector<std::string> obj_material_names(const Mesh& mesh) {
  std::vector<std::string> names;
  std::set<std::string> used;
  for (uint32_t m = 0; m < mesh.materials.size(); ++m) {
    std::string n = mesh.materials[m].name;
    for (char& c : n)
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n') c = '_';
    if (n.empty()) n = "material_" + std::to_string(m);
    std::string unique = n;
    for (uint32_t k = 1; used.count(unique); ++k) unique = n + "_" + std::to_string(k);
    used.insert(unique);
    names.push_back(unique);
  }
  return names;
}

// One RGBA per vertex when all wedges of each vertex share it; empty otherwise.
std::vector<float> vertex_colors(const Mesh& mesh) {
  std::vector<float> out(4 * size_t(mesh.vertex_count()), 1.0f);
  std::vector<bool> seen(mesh.vertex_count(), false);
  for (uint32_t w = 0; w < mesh.wedge_count(); ++w) {
    uint32_t v = mesh.wedge_vertex[w].value;
    const float* c = &mesh.colors[4 * size_t(w)];
    if (!seen[v]) {
      std::copy_n(c, 4, &out[4 * size_t(v)]);
      seen[v] = true;
    } else if (!std::equal(c, c + 4, &out[4 * size_t(v)])) {
      return {};
    }
  }
  return out;
}

}  // namespace

void export_obj(const Mesh& mesh, const std::string& path, const ExportOptions& options) {
  check_exportable(mesh, path);
  std::vector<OutputFile> outputs;

  // ---- the .mtl and any embedded texture images ----
  const std::vector<std::string> names = obj_material_names(mesh);
  const std::string mtl_name = file_stem(path) + ".mtl";
  {
    TextBuffer mtl;
    mtl.text("# semisimp export\n");
    for (uint32_t m = 0; m < mesh.materials.size(); ++m) {
      const Material& mat = mesh.materials[m];
      mtl.text("newmtl " + names[m] + "\n");
      mtl.floats("Kd", mat.base_color, 3);
      mtl.floats("d", mat.base_color + 3, 1);
      mtl.floats("Pm", &mat.metallic, 1);
      mtl.floats("Pr", &mat.roughness, 1);
      TextureSource t = resolve_texture(mesh, m, path);
      if (t.kind == TextureSource::Kind::kData) {
        std::string file = embedded_texture_name(path, m, image_extension(t.mime, *t.data));
        outputs.push_back({sibling_path(path, file), *t.data});
        mtl.text("map_Kd " + file + "\n");
      } else if (t.kind == TextureSource::Kind::kFile) {
        // A relative reference keeps the pair movable; absolute only when there is no
        // relative route.
        mtl.text("map_Kd " + (t.relative.empty() ? t.file : t.relative) + "\n");
      }
      mtl.text("\n");
    }
    outputs.push_back({sibling_path(path, mtl_name), mtl.bytes()});
  }

  // ---- the .obj ----
  const bool attrs = options.write_attributes;
  const std::vector<float>* uv = nullptr;
  if (attrs && (mesh.attributes & kAttrUV0)) uv = &mesh.uv0;
  else if (attrs && (mesh.attributes & kAttrUV1)) uv = &mesh.uv1;
  const bool normals = attrs && (mesh.attributes & kAttrNormal);

  TextBuffer obj;
  obj.out_.reserve(size_t(mesh.vertex_count()) * 40 + size_t(mesh.wedge_count()) * (uv ? 30 : 0) +
                   size_t(mesh.wedge_count()) * (normals ? 40 : 0) + size_t(mesh.face_count()) * 40);
  obj.text("# semisimp export: ");
  obj.number(mesh.vertex_count());
  obj.text(" vertices, ");
  obj.number(mesh.face_count());
  obj.text(" faces\nmtllib " + mtl_name + "\n");
  std::vector<float> colors;
  if (attrs && (mesh.attributes & kAttrColor)) colors = vertex_colors(mesh);
  bool alpha = false;
  for (size_t i = 3; i < colors.size(); i += 4) alpha |= colors[i] != 1.0f;
  for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
    if (colors.empty()) {
      obj.floats("v", &mesh.positions[3 * v], 3);
    } else {
      float xyzrgba[7];
      std::copy_n(&mesh.positions[3 * v], 3, xyzrgba);
      std::copy_n(&colors[4 * size_t(v)], 4, xyzrgba + 3);
      obj.floats("v", xyzrgba, alpha ? 7 : 6);
    }
  }
  if (uv)
    for (uint32_t w = 0; w < mesh.wedge_count(); ++w) obj.floats("vt", &(*uv)[2 * w], 2);
  if (normals)
    for (uint32_t w = 0; w < mesh.wedge_count(); ++w) obj.floats("vn", &mesh.normals[3 * w], 3);

  // Faces grouped per material, by a counting sort that keeps their order in each group.
  std::vector<uint32_t> start(mesh.materials.size() + 1, 0), order(mesh.face_count());
  for (MaterialId m : mesh.face_material) ++start[m.value + 1];
  for (size_t m = 1; m < start.size(); ++m) start[m] += start[m - 1];
  {
    std::vector<uint32_t> next(start.begin(), start.end() - 1);
    for (uint32_t f = 0; f < mesh.face_count(); ++f) order[next[mesh.face_material[f].value]++] = f;
  }
  for (uint32_t m = 0; m < mesh.materials.size(); ++m) {
    if (start[m] == start[m + 1]) continue;
    obj.text("usemtl " + names[m] + "\n");
    for (uint32_t i = start[m]; i < start[m + 1]; ++i) {
      uint32_t f = order[i];
      obj.text("f");
      for (int k = 0; k < 3; ++k) {
        uint32_t w = mesh.corners[3 * f + k].value;
        obj.text(" ");
        obj.number(mesh.wedge_vertex[w].value + 1);
        if (uv || normals) {
          obj.text("/");
          if (uv) obj.number(w + 1);
          if (normals) {
            obj.text("/");
            obj.number(w + 1);
          }
        }
      }
      obj.text("\n");
    }
  }
  outputs.push_back({path, obj.bytes()});
  write_outputs(outputs);
}

}  // namespace semisimp::export_detail
