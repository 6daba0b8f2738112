// PLY reader (Greg Turk's polygon file format, as written by the Stanford scanning
// repository, VCG/MeshLab, Blender and libply): ascii, binary_little_endian and
// binary_big_endian bodies, all eight scalar types under both their names (char/int8 ...
// double/float64), list properties with any count and item type.
//  * vertex: x y z; nx ny nz; u v | s t | texture_u texture_v | texture_s texture_t;
//    red green blue [alpha] (also diffuse_*), integer colours scaled by their type's range;
//  * face: vertex_indices | vertex_index (polygons, fanned by the builder), an optional
//    scalar material_index (one material per distinct value, in ascending order) and an
//    optional per-corner texcoord list (MeshLab's wedge UVs);
//  * tristrips: vertex_indices with -1 restarts, alternate triangles flipped so that all
//    keep the strip's winding; triangles that repeat an index stitch strips and are skipped;
//  * header comments "comment material M NAME" / "comment texture M URI" (written by
//    semisimp's PLY exporter) name material M and give its texture;
//  * any other element or property, of any type, is read and ignored.
// The body is never trusted: every binary read is bounds-checked, each element's record
// count is checked against the bytes left before anything is reserved, list lengths are
// checked against the bytes left, and indices against the declared vertex count.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <map>

#include "mesh_builder.h"

namespace semisimp::detail {

namespace {

enum class Type : uint8_t { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

size_t size_of(Type t) {
  static const size_t sizes[] = {1, 1, 2, 2, 4, 4, 4, 8};
  return sizes[size_t(t)];
}

bool parse_type(std::string_view s, Type& t) {
  static const std::pair<const char*, Type> names[] = {
      {"char", Type::kInt8},     {"int8", Type::kInt8},     {"uchar", Type::kUint8},   {"uint8", Type::kUint8},
      {"short", Type::kInt16},   {"int16", Type::kInt16},   {"ushort", Type::kUint16}, {"uint16", Type::kUint16},
      {"int", Type::kInt32},     {"int32", Type::kInt32},   {"uint", Type::kUint32},   {"uint32", Type::kUint32},
      {"float", Type::kFloat32}, {"float32", Type::kFloat32}, {"double", Type::kFloat64}, {"float64", Type::kFloat64}};
  for (auto& [name, type] : names)
    if (s == name) {
      t = type;
      return true;
    }
  return false;
}

// Colour channels: integers are fractions of their type's range, floats are taken as is.
float color_scale(Type t) {
  switch (t) {
    case Type::kInt16:
    case Type::kUint16: return 1.0f / 65535.0f;
    case Type::kFloat32:
    case Type::kFloat64: return 1.0f;
    default: return 1.0f / 255.0f;
  }
}

// What a property means to us. Slots 0..11 are vertex scalars.
enum Role : int {
  kSkip = -1,
  kX = 0, kY, kZ, kNX, kNY, kNZ, kU, kV, kR, kG, kB, kA,
  kIndices = 100, kMaterialIndex, kTexcoords,
};

struct Property {
  std::string name;
  Type type = Type::kUint8;
  bool list = false;
  Type count_type = Type::kUint8;
  int role = kSkip;
};

enum class Kind { kOther, kVertex, kFace, kStrips };

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> props;
  Kind kind = Kind::kOther;
};

struct PlyData {
  uint32_t vertex_count = 0;
  std::vector<VertexId> vertices;
  bool has_normals = false, has_uv = false, has_color = false;
  std::vector<float> normals, uvs, colors;  // per vertex: 3, 2, 4
  std::vector<uint32_t> face_indices, face_offsets;  // polygon k: [offsets[k], offsets[k+1])
  std::vector<float> face_uvs;                        // 2 per face corner when has_face_uv
  std::vector<uint8_t> face_has_uv;                   // 1 per polygon
  bool has_face_uv = false, has_material = false, warned_texcoord = false;
  std::vector<int64_t> face_material;                 // per polygon when has_material
  std::vector<int64_t> strip_indices;                 // all strips, -1 between them
};

// ---- body inputs: the same element reader runs over ascii tokens or binary bytes ----

class BinaryInput {
 public:
  BinaryInput(const uint8_t* p, const uint8_t* end, bool big, MeshBuilder& b) : p_(p), end_(end), big_(big), b_(b) {}
  size_t remaining() const { return size_t(end_ - p_); }
  // Each record needs at least this many bytes, so the count cannot exceed what is left.
  void check_records(const Element& e) {
    size_t min = 0;
    for (const Property& p : e.props) min += p.list ? size_of(p.count_type) : size_of(p.type);
    if (min > 0 && e.count > remaining() / min)
      b_.fail(ErrorCode::kMalformed, "truncated: element '" + e.name + "' declares " + std::to_string(e.count) +
                                         " records of at least " + std::to_string(min) + " bytes, only " +
                                         std::to_string(remaining()) + " bytes left");
  }
  void check_list(uint64_t n, Type item, Where w) {
    if (n > remaining() / size_of(item)) b_.fail(ErrorCode::kMalformed, "truncated: list longer than the rest of the file", w);
  }
  double read(Type t, Where w) {
    size_t n = size_of(t);
    if (remaining() < n) b_.fail(ErrorCode::kMalformed, "truncated: unexpected end of file", w);
    const uint8_t* q = p_;
    p_ += n;
    switch (t) {
      case Type::kInt8: return double(int8_t(*q));
      case Type::kUint8: return double(*q);
      case Type::kInt16: return double(big_ ? load_be<int16_t>(q) : load_le<int16_t>(q));
      case Type::kUint16: return double(big_ ? load_be<uint16_t>(q) : load_le<uint16_t>(q));
      case Type::kInt32: return double(big_ ? load_be<int32_t>(q) : load_le<int32_t>(q));
      case Type::kUint32: return double(big_ ? load_be<uint32_t>(q) : load_le<uint32_t>(q));
      case Type::kFloat32: return double(big_ ? load_be<float>(q) : load_le<float>(q));
      case Type::kFloat64: return big_ ? load_be<double>(q) : load_le<double>(q);
    }
    return 0;
  }
  void finish() {
    if (remaining() > 0) b_.warn(std::to_string(remaining()) + " bytes after the last element were ignored");
  }

 private:
  const uint8_t* p_;
  const uint8_t* end_;
  bool big_;
  MeshBuilder& b_;
};

class AsciiInput {
 public:
  AsciiInput(const char* p, const char* end, MeshBuilder& b) : c_(p, end), end_(end), b_(b) {}
  // Each value is at least one character and one separator.
  void check_records(const Element& e) {
    size_t left = size_t(end_ - c_.position()) + 1;
    if (!e.props.empty() && e.count > left / (2 * e.props.size()))
      b_.fail(ErrorCode::kMalformed, "truncated: element '" + e.name + "' declares " + std::to_string(e.count) +
                                         " records but only " + std::to_string(left) + " bytes are left");
  }
  void check_list(uint64_t n, Type, Where w) {
    if (n > (size_t(end_ - c_.position()) + 1) / 2)
      b_.fail(ErrorCode::kMalformed, "truncated: list longer than the rest of the file", w);
  }
  double read(Type, Where w) {
    std::string_view t = c_.token();
    if (t.empty()) b_.fail(ErrorCode::kMalformed, "truncated: unexpected end of file", w);
    const char* s = t.data();
    const char* e = s + t.size();
    if (*s == '+') ++s;
    double v = 0;
    auto r = std::from_chars(s, e, v);
    if (r.ptr != e || (r.ec != std::errc() && r.ec != std::errc::result_out_of_range))
      b_.fail(ErrorCode::kMalformed, "bad number '" + std::string(t) + "' on line " + std::to_string(c_.line()), w);
    if (r.ec == std::errc::result_out_of_range) v = std::strtod(std::string(t).c_str(), nullptr);
    return v;
  }
  void finish() {
    if (!c_.token().empty()) b_.warn("text after the last element was ignored (line " + std::to_string(c_.line()) + ")");
  }

 private:
  TextCursor c_;
  const char* end_;
  MeshBuilder& b_;
};

int64_t to_index(double v, MeshBuilder& b, Where w) {
  if (!(v == std::floor(v)) || v < -1.0 || v > 4294967295.0)
    b.fail(ErrorCode::kInvalidData, "vertex index " + std::to_string(v) + " is not a valid index", w);
  return int64_t(v);
}

template <class In>
void read_element(In& in, const Element& e, PlyData& d, MeshBuilder& b, float progress_begin, float progress_span) {
  in.check_records(e);
  const char* kind = e.kind == Kind::kVertex ? "vertex" : e.kind == Kind::kFace ? "face" : e.kind == Kind::kStrips ? "tristrips" : e.name.c_str();
  if (e.kind == Kind::kVertex) {
    b.reserve(size_t(e.count), size_t(e.count) * 2);  // closed meshes have about 2 faces per vertex
    d.vertices.reserve(size_t(e.count));
    if (d.has_normals) d.normals.reserve(size_t(e.count) * 3);
    if (d.has_uv) d.uvs.reserve(size_t(e.count) * 2);
    if (d.has_color) d.colors.reserve(size_t(e.count) * 4);
  }
  for (uint64_t i = 0; i < e.count; ++i) {
    Where w{kind, i};
    if ((i & 0x3fff) == 0) b.progress(progress_begin + progress_span * float(i) / float(e.count));
    float slot[12] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1};
    size_t face_first = d.face_indices.size(), uv_first = d.face_uvs.size();
    for (const Property& p : e.props) {
      if (p.list) {
        double nd = in.read(p.count_type, w);
        if (!(nd >= 0 && nd == std::floor(nd) && nd < 4294967296.0))
          b.fail(ErrorCode::kMalformed, "bad list length " + std::to_string(nd) + " of property '" + p.name + "'", w);
        uint64_t n = uint64_t(nd);
        in.check_list(n, p.type, w);
        if (p.role == kIndices && e.kind == Kind::kFace) {
          for (uint64_t k = 0; k < n; ++k) {
            int64_t v = to_index(in.read(p.type, w), b, w);
            if (v < 0 || v >= int64_t(d.vertex_count))
              b.fail(ErrorCode::kInvalidData, "vertex index " + std::to_string(v) + " out of range (" + std::to_string(d.vertex_count) + " vertices)", w);
            d.face_indices.push_back(uint32_t(v));
          }
        } else if (p.role == kIndices && e.kind == Kind::kStrips) {
          for (uint64_t k = 0; k < n; ++k) {
            int64_t v = to_index(in.read(p.type, w), b, w);
            if (v >= int64_t(d.vertex_count))
              b.fail(ErrorCode::kInvalidData, "vertex index " + std::to_string(v) + " out of range (" + std::to_string(d.vertex_count) + " vertices)", w);
            d.strip_indices.push_back(v);
          }
          d.strip_indices.push_back(-1);
        } else if (p.role == kTexcoords) {
          for (uint64_t k = 0; k < n; ++k) d.face_uvs.push_back(float(in.read(p.type, w)));
        } else {
          for (uint64_t k = 0; k < n; ++k) in.read(p.type, w);
        }
      } else {
        double v = in.read(p.type, w);
        if (p.role >= 0 && p.role < 12) {
          slot[p.role] = float(v);
          if (p.role >= kR) slot[p.role] *= color_scale(p.type);
        } else if (p.role == kMaterialIndex) {
          if (!(v == std::floor(v)) || std::fabs(v) > 2147483647.0)
            b.fail(ErrorCode::kInvalidData, "material_index " + std::to_string(v) + " is not an integer", w);
          d.face_material.push_back(int64_t(v));
        }
      }
    }
    if (e.kind == Kind::kVertex) {
      d.vertices.push_back(b.add_position(slot[kX], slot[kY], slot[kZ], w));
      if (d.has_normals) d.normals.insert(d.normals.end(), {slot[kNX], slot[kNY], slot[kNZ]});
      if (d.has_uv) d.uvs.insert(d.uvs.end(), {slot[kU], slot[kV]});
      if (d.has_color) d.colors.insert(d.colors.end(), {slot[kR], slot[kG], slot[kB], slot[kA]});
    } else if (e.kind == Kind::kFace) {
      d.face_offsets.push_back(uint32_t(d.face_indices.size()));
      if (d.has_face_uv) {
        // Kept only with two values per corner (the property may precede the indices);
        // face_uvs stays aligned with face_indices either way.
        size_t corners = d.face_indices.size() - face_first;
        bool ok = d.face_uvs.size() - uv_first == 2 * corners;
        if (!ok) {
          d.face_uvs.resize(uv_first);
          d.face_uvs.resize(uv_first + 2 * corners, 0.0f);
          if (!d.warned_texcoord) b.warn("face texcoord lists that do not hold 2 values per corner were ignored");
          d.warned_texcoord = true;
        }
        d.face_has_uv.push_back(ok ? 1 : 0);
      }
      if (d.face_indices.size() > 0xfffffff0u) b.fail(ErrorCode::kUnsupported, "too many face corners", w);
    }
  }
}

}  // namespace

void read_ply(const std::vector<uint8_t>& bytes, MeshBuilder& b) {
  const char* begin = reinterpret_cast<const char*>(bytes.data());
  const char* end = begin + bytes.size();
  TextCursor header(begin, end);
  if (header.token_in_line() != "ply") b.fail(ErrorCode::kMalformed, "not a PLY file (no 'ply' magic)", {"line", 1});
  header.skip_line();

  enum class Format { kNone, kAscii, kLittle, kBig } format = Format::kNone;
  std::vector<Element> elements;
  std::map<int64_t, std::string> comment_names, comment_uris;
  bool ended = false;
  while (!header.at_end()) {
    std::string_view key = header.token_in_line();
    Where w{"line", header.line()};
    if (key == "comment") {
      // semisimp's own exporter records materials as "comment material M NAME" and
      // "comment texture M URI"; other comments are ignored.
      std::string_view what = header.token_in_line();
      int64_t m = -1;
      if ((what == "material" || what == "texture") && parse_int(header.token_in_line(), m) && m >= 0) {
        std::string value(header.rest_of_line());
        (what == "material" ? comment_names : comment_uris)[m] = value;
      } else {
        header.skip_line();
      }
      continue;
    }
    if (key.empty() || key == "obj_info") {
      header.skip_line();
      continue;
    }
    if (key == "end_header") {
      header.skip_line();
      ended = true;
      break;
    }
    if (key == "format") {
      std::string_view f = header.token_in_line();
      if (f == "ascii") format = Format::kAscii;
      else if (f == "binary_little_endian") format = Format::kLittle;
      else if (f == "binary_big_endian") format = Format::kBig;
      else b.fail(ErrorCode::kUnsupported, "unknown PLY format '" + std::string(f) + "'", w);
    } else if (key == "element") {
      Element e;
      e.name = std::string(header.token_in_line());
      int64_t count = -1;
      if (e.name.empty() || !parse_int(header.token_in_line(), count) || count < 0)
        b.fail(ErrorCode::kMalformed, "bad element declaration", w);
      e.count = uint64_t(count);
      elements.push_back(std::move(e));
    } else if (key == "property") {
      if (elements.empty()) b.fail(ErrorCode::kMalformed, "property before any element", w);
      Property p;
      std::string_view t = header.token_in_line();
      if (t == "list") {
        p.list = true;
        std::string_view ct = header.token_in_line();
        if (!parse_type(ct, p.count_type)) b.fail(ErrorCode::kMalformed, "unknown list count type '" + std::string(ct) + "'", w);
        if (p.count_type == Type::kFloat32 || p.count_type == Type::kFloat64)
          b.fail(ErrorCode::kMalformed, "list count type must be an integer type", w);
        t = header.token_in_line();
      }
      if (!parse_type(t, p.type)) b.fail(ErrorCode::kMalformed, "unknown property type '" + std::string(t) + "'", w);
      p.name = std::string(header.token_in_line());
      if (p.name.empty()) b.fail(ErrorCode::kMalformed, "property without a name", w);
      elements.back().props.push_back(std::move(p));
    } else {
      b.fail(ErrorCode::kMalformed, "unknown header keyword '" + std::string(key) + "'", w);
    }
    header.skip_line();
  }
  if (!ended) b.fail(ErrorCode::kMalformed, "header has no end_header line");
  if (format == Format::kNone) b.fail(ErrorCode::kMalformed, "header has no format line");

  // Assign roles. Only the first element of each known kind is interpreted.
  PlyData d;
  bool seen_vertex = false, seen_face = false, seen_strips = false;
  for (Element& e : elements) {
    if (e.name == "vertex" && !seen_vertex) {
      seen_vertex = true;
      e.kind = Kind::kVertex;
      static const std::pair<const char*, int> names[] = {
          {"x", kX}, {"y", kY}, {"z", kZ}, {"nx", kNX}, {"ny", kNY}, {"nz", kNZ},
          {"u", kU}, {"v", kV}, {"s", kU}, {"t", kV}, {"texture_u", kU}, {"texture_v", kV},
          {"texture_s", kU}, {"texture_t", kV}, {"red", kR}, {"green", kG}, {"blue", kB}, {"alpha", kA},
          {"diffuse_red", kR}, {"diffuse_green", kG}, {"diffuse_blue", kB}, {"diffuse_alpha", kA}};
      int found = 0;
      for (Property& p : e.props) {
        if (p.list) continue;
        for (auto& [name, role] : names)
          if (p.name == name && !(found & (1 << role))) {
            p.role = role;
            found |= 1 << role;
            break;
          }
      }
      if ((found & 7) != 7) b.fail(ErrorCode::kMalformed, "vertex element lacks one of the properties x, y, z");
      d.has_normals = (found & (7 << kNX)) == (7 << kNX);
      d.has_uv = (found & (3 << kU)) == (3 << kU);
      d.has_color = (found & (7 << kR)) == (7 << kR);
      // Incomplete groups (only nx and ny, say) are not attributes.
      for (Property& p : e.props) {
        if ((p.role >= kNX && p.role <= kNZ && !d.has_normals) || ((p.role == kU || p.role == kV) && !d.has_uv) ||
            (p.role >= kR && !d.has_color))
          p.role = kSkip;
      }
      if (e.count > 0xfffffff0u) b.fail(ErrorCode::kUnsupported, "more than 2^32 vertices");
      d.vertex_count = uint32_t(e.count);
    } else if (e.name == "face" && !seen_face) {
      seen_face = true;
      e.kind = Kind::kFace;
      bool indices = false;
      for (Property& p : e.props) {
        if (p.list && !indices && (p.name == "vertex_indices" || p.name == "vertex_index")) p.role = kIndices, indices = true;
        else if (!p.list && p.name == "material_index" && !d.has_material) p.role = kMaterialIndex, d.has_material = true;
        else if (p.list && p.name == "texcoord" && !d.has_face_uv) p.role = kTexcoords, d.has_face_uv = true;
      }
      if (!indices) b.fail(ErrorCode::kMalformed, "face element has no vertex_indices list");
    } else if (e.name == "tristrips" && !seen_strips) {
      seen_strips = true;
      e.kind = Kind::kStrips;
      bool indices = false;
      for (Property& p : e.props)
        if (p.list && !indices && (p.name == "vertex_indices" || p.name == "vertex_index")) p.role = kIndices, indices = true;
      if (!indices) b.fail(ErrorCode::kMalformed, "tristrips element has no vertex_indices list");
    }
  }
  if (!seen_vertex) b.fail(ErrorCode::kMalformed, "no vertex element");
  d.face_offsets.push_back(0);

  const uint8_t* body = bytes.data() + (header.position() - begin);
  auto run = [&](auto& in) {
    for (size_t k = 0; k < elements.size(); ++k)
      read_element(in, elements[k], d, b, 0.7f * float(k) / float(elements.size()), 0.7f / float(elements.size()));
    in.finish();
  };
  if (format == Format::kAscii) {
    AsciiInput in(header.position(), end, b);
    run(in);
  } else {
    BinaryInput in(body, bytes.data() + bytes.size(), format == Format::kBig, b);
    run(in);
  }

  // Materials: one per distinct material_index value and per material comment,
  // ascending (so an exported mesh keeps its material ids); else one default, which takes
  // the name and texture of comment material 0 when there is one.
  std::map<int64_t, MaterialId> material_of;
  MaterialId default_material;
  auto make_material = [&](int64_t index, const char* fallback) {
    Material m;
    auto name = comment_names.find(index);
    m.name = name != comment_names.end() ? name->second : fallback ? std::string(fallback) : "material_" + std::to_string(index);
    auto uri = comment_uris.find(index);
    if (uri != comment_uris.end()) m.texture_uri = uri->second;
    return b.add_material(std::move(m));
  };
  if (d.has_material && !d.face_material.empty()) {
    for (int64_t m : d.face_material) material_of.emplace(m, MaterialId());
    for (auto& [index, name] : comment_names) material_of.emplace(index, MaterialId());
    for (auto& [index, id] : material_of) id = make_material(index, nullptr);
  }
  if (material_of.empty() || !d.strip_indices.empty()) default_material = make_material(material_of.empty() ? 0 : -1, "default");

  auto corner_of = [&](uint32_t v) {
    Corner c;
    c.vertex = d.vertices[v];
    if (d.has_normals) {
      c.attributes |= kAttrNormal;
      float* n = c.values.normal;
      std::copy_n(&d.normals[3 * size_t(v)], 3, n);
      double len = std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]);
      if (std::isfinite(len) && len > 0)
        for (int k = 0; k < 3; ++k) n[k] = float(n[k] / len);
    }
    if (d.has_uv) {
      c.attributes |= kAttrUV0;
      std::copy_n(&d.uvs[2 * size_t(v)], 2, c.values.uv0);
    }
    if (d.has_color) {
      c.attributes |= kAttrColor;
      std::copy_n(&d.colors[4 * size_t(v)], 4, c.values.color);
    }
    return c;
  };

  std::vector<Corner> poly;
  size_t faces = d.face_offsets.size() - 1;
  for (size_t f = 0; f < faces; ++f) {
    if ((f & 0xffff) == 0) b.progress(0.7f + 0.2f * float(f) / float(faces));
    uint32_t first = d.face_offsets[f], n = d.face_offsets[f + 1] - first;
    poly.clear();
    for (uint32_t k = 0; k < n; ++k) {
      poly.push_back(corner_of(d.face_indices[first + k]));
      if (d.has_face_uv && d.face_has_uv[f]) {
        poly.back().attributes |= kAttrUV0;
        std::copy_n(&d.face_uvs[2 * size_t(first + k)], 2, poly.back().values.uv0);
      }
    }
    MaterialId m = d.has_material && f < d.face_material.size() ? material_of[d.face_material[f]] : default_material;
    b.add_polygon(poly.data(), n, m, {"face", f});
  }

  // Triangle strips: triangle j of a run is (r[j], r[j+1], r[j+2]), odd ones flipped.
  uint64_t strip = 0;
  for (size_t i = 0; i < d.strip_indices.size();) {
    size_t j = i;
    while (d.strip_indices[j] >= 0) ++j;  // each strip ends with a -1 sentinel
    for (size_t t = i; t + 2 < j; ++t) {
      uint32_t a = uint32_t(d.strip_indices[t]), c1 = uint32_t(d.strip_indices[t + 1]), c2 = uint32_t(d.strip_indices[t + 2]);
      if (a == c1 || c1 == c2 || a == c2) continue;  // stitching triangle, not a face
      if ((t - i) % 2 == 1) std::swap(a, c1);
      Corner tri[3] = {corner_of(a), corner_of(c1), corner_of(c2)};
      b.add_polygon(tri, 3, default_material, {"tristrips", strip});
    }
    i = j + 1;
    ++strip;
  }
}

}  // namespace semisimp::detail
