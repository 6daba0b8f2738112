// Wavefront OBJ reader (with MTL materials), following the OBJ/MTL descriptions of the
// Wavefront Advanced Visualizer manual as commonly implemented:
//  * v x y z [w] | v x y z r g b [a] (vertex colours, an extension written by MeshLab,
//    Blender and ZBrush), vt u [v [w]], vn x y z (normalised on import);
//  * f with v, v/vt, v//vn, v/vt/vn corners, 1-based or negative (relative to the vertices
//    listed so far) indices; positive indices may point forward, so they are range-checked
//    once the whole file is read; polygons are fanned by the builder;
//  * mtllib + usemtl: newmtl, Kd -> base_color, d (or 1 - Tr) -> alpha, Pm/Pr -> metallic /
//    roughness, map_Kd (options skipped) -> texture_uri, relative to the OBJ's directory.
//    A missing .mtl or an unknown material name is a warning; faces before any usemtl use a
//    material named "default". Materials are numbered in order of first use by a face.
//  * o, g and s are ignored (wedges come from the vt/vn indices, not smoothing groups);
//    l, p and free-form statements are skipped with a warning.
// Positions are welded as they are read (so NaN/Inf errors carry their line number);
// faces are stored as index triples and built once the whole file is known.
#include <cmath>
#include <cstdio>
#include <string_view>
#include <unordered_map>
#include <unordered_set>

#include "mesh_builder.h"

namespace semisimp::detail {

namespace {

struct FaceRecord {
  uint32_t first;     // into ObjData::corners (3 ints per corner)
  uint32_t count;     // corners
  uint32_t slot;      // material slot (usemtl name) or ~0u for the default material
  uint32_t line;
};

struct ObjData {
  std::vector<VertexId> vertices;  // welded vertex of each v line
  bool has_colors = false;
  std::vector<float> colors;       // 4 per v line once any v line had a colour
  std::vector<float> uvs;          // 2 per vt
  std::vector<float> normals;      // 3 per vn
  std::vector<int32_t> corners;    // (v, vt, vn) 0-based, -1 when absent
  std::vector<FaceRecord> faces;
  std::vector<std::string> slot_names;
  std::unordered_map<std::string, Material> library;  // from the .mtl files
};

std::string_view next_token(const char*& p, const char* e) {
  while (p < e && is_blank(*p)) ++p;
  const char* s = p;
  while (p < e && !is_blank(*p)) ++p;
  return std::string_view(s, size_t(p - s));
}

std::string_view trimmed(const char* p, const char* e) {
  while (p < e && is_blank(*p)) ++p;
  while (e > p && is_blank(e[-1])) --e;
  return std::string_view(p, size_t(e - p));
}

// Reads up to `max` floats from the rest of a line; returns how many, fails on garbage.
int read_floats(const char*& p, const char* e, float* out, int max, MeshBuilder& b, uint64_t line) {
  int n = 0;
  for (;;) {
    std::string_view t = next_token(p, e);
    if (t.empty()) return n;
    if (n == max) b.fail(ErrorCode::kMalformed, "too many numbers", {"line", line});
    if (!parse_float(t, out[n])) b.fail(ErrorCode::kMalformed, "bad number '" + std::string(t) + "'", {"line", line});
    ++n;
  }
}

// Texture map statement: skips the options (-s 1 1 1, -clamp on, ...) and returns the file.
std::string_view map_file(const char* p, const char* e) {
  for (;;) {
    const char* save = p;
    std::string_view opt = next_token(p, e);
    if (opt.size() < 2 || opt[0] != '-') return trimmed(save, e);
    int args = 1;
    bool numeric_tail = false;  // -o/-s/-t take 1 to 3 numbers
    if (opt == "-mm") args = 2;
    else if (opt == "-o" || opt == "-s" || opt == "-t") numeric_tail = true;
    if (numeric_tail) {
      for (int k = 0; k < 3; ++k) {
        const char* q = p;
        float f;
        if (!parse_float(next_token(q, e), f)) break;
        p = q;
      }
    } else {
      for (int k = 0; k < args; ++k) next_token(p, e);
    }
  }
}

void read_mtl(const std::string& obj_path, const std::string& name, ObjData& obj, MeshBuilder& b) {
  std::string rel_dir = directory_of(name);
  std::string mtl_path = name.size() && name[0] == '/' ? name : directory_of(obj_path) + name;
  std::vector<uint8_t> bytes;
  try {
    bytes = read_file(mtl_path);
  } catch (const Error&) {
    b.warn("material library '" + name + "' not found; using default materials");
    return;
  }
  const char* p = reinterpret_cast<const char*>(bytes.data());
  const char* end = p + bytes.size();
  Material* cur = nullptr;
  bool has_d = false;
  uint64_t line = 0;
  while (p < end) {
    const char* e = static_cast<const char*>(std::memchr(p, '\n', size_t(end - p)));
    if (!e) e = end;
    ++line;
    const char* q = p;
    p = e < end ? e + 1 : end;
    std::string_view key = next_token(q, e);
    if (key.empty() || key[0] == '#') continue;
    if (key == "newmtl") {
      std::string n(trimmed(q, e));
      cur = &obj.library[n];
      *cur = Material{};
      cur->name = n;
      has_d = false;
      continue;
    }
    if (!cur) continue;
    float v[4] = {0, 0, 0, 0};
    auto numbers = [&](int max) {
      int n = 0;
      for (; n < max; ++n)
        if (!parse_float(next_token(q, e), v[n]) || !std::isfinite(v[n])) break;
      return n;
    };
    if (key == "Kd") {
      // "Kd spectral file" and "Kd xyz x y z" are not RGB: keep the default colour.
      if (numbers(3) == 3) std::copy(v, v + 3, cur->base_color);
    } else if (key == "d") {
      if (numbers(1) == 1) cur->base_color[3] = v[0], has_d = true;
    } else if (key == "Tr") {
      if (numbers(1) == 1 && !has_d) cur->base_color[3] = 1.0f - v[0];
    } else if (key == "Pm") {
      if (numbers(1) == 1) cur->metallic = v[0];
    } else if (key == "Pr") {
      if (numbers(1) == 1) cur->roughness = v[0];
    } else if (key == "map_Kd") {
      std::string_view file = map_file(q, e);
      if (!file.empty()) cur->texture_uri = file[0] == '/' ? std::string(file) : rel_dir + std::string(file);
    }
  }
}

// "12/5/7", "12//7", "12/5", "12" -> three 0-based indices (-1 when absent).
void parse_corner(std::string_view t, const ObjData& obj, int32_t out[3], MeshBuilder& b, uint64_t line) {
  const size_t counts[3] = {obj.vertices.size(), obj.uvs.size() / 2, obj.normals.size() / 3};
  size_t start = 0;
  for (int k = 0; k < 3; ++k) {
    out[k] = -1;
    if (start > t.size()) continue;
    size_t slash = t.find('/', start);
    std::string_view part = t.substr(start, slash == std::string_view::npos ? std::string_view::npos : slash - start);
    start = slash == std::string_view::npos ? t.size() + 1 : slash + 1;
    if (part.empty()) {
      if (k == 0) b.fail(ErrorCode::kMalformed, "face corner '" + std::string(t) + "' has no vertex index", {"line", line});
      continue;
    }
    int64_t i;
    if (!parse_int(part, i)) b.fail(ErrorCode::kMalformed, "bad face index '" + std::string(t) + "'", {"line", line});
    static const char* kinds[3] = {"vertex", "texture coordinate", "normal"};
    if (i == 0) b.fail(ErrorCode::kInvalidData, std::string(kinds[k]) + " index 0 (OBJ indices start at 1)", {"line", line});
    // Negative indices count back from the elements listed so far; positive ones are
    // checked after the whole file is read because they may refer forward.
    int64_t resolved = i > 0 ? i - 1 : int64_t(counts[k]) + i;
    if (resolved < 0 || resolved > INT32_MAX)
      b.fail(ErrorCode::kInvalidData,
             std::string(kinds[k]) + " index " + std::to_string(i) + " out of range (" + std::to_string(counts[k]) + " listed so far)",
             {"line", line});
    out[k] = int32_t(resolved);
  }
  if (start <= t.size()) b.fail(ErrorCode::kMalformed, "bad face corner '" + std::string(t) + "'", {"line", line});
}

}  // namespace

void read_obj(const std::vector<uint8_t>& bytes, MeshBuilder& b) {
  ObjData obj;
  const char* begin = reinterpret_cast<const char*>(bytes.data());
  const char* end = begin + bytes.size();
  // Rough upper bounds (bytes per statement) so that big files do not reallocate much.
  b.reserve(bytes.size() / 40, bytes.size() / 30);
  std::unordered_map<std::string, uint32_t> slot_of;
  std::unordered_set<std::string> warned;
  uint32_t slot = ~0u;
  uint64_t line = 0;
  const char* p = begin;
  while (p < end) {
    const char* e = static_cast<const char*>(std::memchr(p, '\n', size_t(end - p)));
    if (!e) e = end;
    ++line;
    const char* q = p;
    p = e < end ? e + 1 : end;
    if ((line & 0xffff) == 0) b.progress(0.6f * float(p - begin) / float(end - begin));
    std::string_view key = next_token(q, e);
    if (key.empty() || key[0] == '#') continue;
    if (key == "v") {
      float v[7];
      int n = read_floats(q, e, v, 7, b, line);
      if (n != 3 && n != 4 && n != 6 && n != 7)
        b.fail(ErrorCode::kMalformed, "vertex with " + std::to_string(n) + " numbers (expected x y z [w] or x y z r g b [a])",
               {"line", line});
      obj.vertices.push_back(b.add_position(v[0], v[1], v[2], {"line", line}));
      if (n >= 6 && !obj.has_colors) obj.colors.assign((obj.vertices.size() - 1) * 4, 1.0f), obj.has_colors = true;
      if (obj.has_colors) obj.colors.insert(obj.colors.end(), {n >= 6 ? v[3] : 1.0f, n >= 6 ? v[4] : 1.0f, n >= 6 ? v[5] : 1.0f, n == 7 ? v[6] : 1.0f});
    } else if (key == "vt") {
      float v[3] = {0, 0, 0};
      if (read_floats(q, e, v, 3, b, line) < 1) b.fail(ErrorCode::kMalformed, "texture coordinate without numbers", {"line", line});
      obj.uvs.insert(obj.uvs.end(), {v[0], v[1]});
    } else if (key == "vn") {
      float v[3];
      if (read_floats(q, e, v, 3, b, line) != 3) b.fail(ErrorCode::kMalformed, "normal needs 3 numbers", {"line", line});
      double len = std::sqrt(double(v[0]) * v[0] + double(v[1]) * v[1] + double(v[2]) * v[2]);
      if (std::isfinite(len) && len > 0)
        for (float& c : v) c = float(c / len);
      obj.normals.insert(obj.normals.end(), v, v + 3);
    } else if (key == "f") {
      FaceRecord face{uint32_t(obj.corners.size()), 0, slot, uint32_t(std::min<uint64_t>(line, UINT32_MAX))};
      for (;;) {
        std::string_view t = next_token(q, e);
        if (t.empty()) break;
        int32_t c[3];
        parse_corner(t, obj, c, b, line);
        obj.corners.insert(obj.corners.end(), c, c + 3);
        ++face.count;
      }
      if (face.count < 3)
        b.fail(ErrorCode::kMalformed, "face with " + std::to_string(face.count) + " vertices (needs at least 3)", {"line", line});
      if (obj.corners.size() > 0x7fffffffu) b.fail(ErrorCode::kUnsupported, "too many face corners", {"line", line});
      obj.faces.push_back(face);
    } else if (key == "usemtl") {
      std::string name(trimmed(q, e));
      auto it = slot_of.try_emplace(name, uint32_t(obj.slot_names.size())).first;
      if (it->second == obj.slot_names.size()) obj.slot_names.push_back(name);
      slot = it->second;
    } else if (key == "mtllib") {
      std::string_view rest = trimmed(q, e);
      if (rest.empty()) continue;
      std::string whole(rest);
      // One name with spaces, or several names separated by spaces.
      FILE* probe = std::fopen((whole[0] == '/' ? whole : directory_of(b.file()) + whole).c_str(), "rb");
      if (probe) {
        std::fclose(probe);
        read_mtl(b.file(), whole, obj, b);
      } else {
        const char* r = rest.data();
        const char* re = r + rest.size();
        for (std::string_view n = next_token(r, re); !n.empty(); n = next_token(r, re)) read_mtl(b.file(), std::string(n), obj, b);
      }
    } else if (key == "o" || key == "g" || key == "s") {
      // Grouping and smoothing groups do not change the mesh.
    } else if (warned.insert(std::string(key)).second) {
      b.warn("OBJ statement '" + std::string(key) + "' is not supported and was skipped (line " + std::to_string(line) + ")");
    }
  }

  // Materials in order of first use; usemtl names no .mtl defines still get a material.
  std::vector<MaterialId> slot_material(obj.slot_names.size());
  MaterialId default_material;
  auto material_of = [&](uint32_t s) {
    if (s == ~0u) {
      if (!default_material.valid()) {
        Material m;
        m.name = "default";
        default_material = b.add_material(std::move(m));
      }
      return default_material;
    }
    if (!slot_material[s].valid()) {
      auto it = obj.library.find(obj.slot_names[s]);
      Material m;
      if (it != obj.library.end()) {
        m = it->second;
      } else {
        m.name = obj.slot_names[s];
        b.warn("material '" + m.name + "' is not defined in any material library");
      }
      slot_material[s] = b.add_material(std::move(m));
    }
    return slot_material[s];
  };

  const size_t counts[3] = {obj.vertices.size(), obj.uvs.size() / 2, obj.normals.size() / 3};
  static const char* kinds[3] = {"vertex", "texture coordinate", "normal"};
  const bool colors = obj.has_colors;
  std::vector<Corner> poly;
  for (size_t fi = 0; fi < obj.faces.size(); ++fi) {
    const FaceRecord& f = obj.faces[fi];
    if ((fi & 0xffff) == 0) b.progress(0.6f + 0.3f * float(fi) / float(obj.faces.size()));
    poly.assign(f.count, Corner{});
    for (uint32_t k = 0; k < f.count; ++k) {
      const int32_t* c = &obj.corners[f.first + 3 * size_t(k)];
      for (int a = 0; a < 3; ++a)
        if (c[a] >= 0 && size_t(c[a]) >= counts[a])
          b.fail(ErrorCode::kInvalidData,
                 std::string(kinds[a]) + " index " + std::to_string(c[a] + 1) + " out of range (" + std::to_string(counts[a]) + " in the file)",
                 {"line", f.line});
      Corner& corner = poly[k];
      corner.vertex = obj.vertices[size_t(c[0])];
      if (c[1] >= 0) {
        corner.attributes |= kAttrUV0;
        std::copy_n(&obj.uvs[2 * size_t(c[1])], 2, corner.values.uv0);
      }
      if (c[2] >= 0) {
        corner.attributes |= kAttrNormal;
        std::copy_n(&obj.normals[3 * size_t(c[2])], 3, corner.values.normal);
      }
      if (colors) {
        corner.attributes |= kAttrColor;
        std::copy_n(&obj.colors[4 * size_t(c[0])], 4, corner.values.color);
      }
    }
    b.add_polygon(poly.data(), f.count, material_of(f.slot), {"line", f.line});
  }
}

}  // namespace semisimp::detail
