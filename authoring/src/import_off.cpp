// OFF reader (Geomview's Object File Format, as used by the Princeton Shape Benchmark and
// CGAL): the header keyword [ST][C][N]OFF, then vertex, face and edge counts, then vertex
// records (x y z [nx ny nz] [r g b [a]] [s t]) and face records (n i0 .. in-1 followed by an
// optional face colour, ignored). '#' starts a comment anywhere. Polygons are fanned by the
// builder. Colours given as integers are 0..255, as decimals 0..1. The binary variant
// ("OFF BINARY"), 4D vertices (4OFF) and nOFF are reported as unsupported.
// The required numbers of a record may span lines; the optional trailing ones (colour,
// texture coordinates, face colour) are taken from the record's last line only, which is
// how every writer lays them out.
#include <cmath>

#include "mesh_builder.h"

namespace semisimp::detail {

namespace {

bool is_integer_token(std::string_view t) {
  return t.find_first_of(".eE") == std::string_view::npos;
}

}  // namespace

void read_off(const std::vector<uint8_t>& bytes, MeshBuilder& b) {
  const char* begin = reinterpret_cast<const char*>(bytes.data());
  const char* end = begin + bytes.size();
  TextCursor c(begin, end, '#');
  std::string_view head = c.token();
  std::string_view rest = head;
  bool st = false, color = false, normal = false;
  if (rest.substr(0, 2) == "ST") st = true, rest.remove_prefix(2);
  if (rest.substr(0, 1) == "C") color = true, rest.remove_prefix(1);
  if (rest.substr(0, 1) == "N") normal = true, rest.remove_prefix(1);
  if (rest.substr(0, 1) == "4" || rest.substr(0, 1) == "n")
    b.fail(ErrorCode::kUnsupported, "OFF variant '" + std::string(head) + "' (4D or n-dimensional) is not supported", {"line", c.line()});
  if (rest != "OFF") b.fail(ErrorCode::kMalformed, "not an OFF file (header '" + std::string(head.substr(0, 32)) + "')", {"line", c.line()});

  auto count = [&](std::string_view t, const char* what) {
    int64_t n;
    if (t == "BINARY") b.fail(ErrorCode::kUnsupported, "binary OFF is not supported", {"line", c.line()});
    if (!parse_int(t, n) || n < 0 || n > 0xfffffff0)
      b.fail(ErrorCode::kMalformed, std::string("bad ") + what + " count '" + std::string(t) + "'", {"line", c.line()});
    return uint64_t(n);
  };
  uint64_t nv = count(c.token(), "vertex");
  uint64_t nf = count(c.token(), "face");
  c.token_in_line();  // edge count, unused (and often omitted)
  c.skip_line();
  size_t left = size_t(end - c.position()) + 1;
  // A vertex needs at least 3 numbers, a face 4, each one character and a separator.
  if (nv > left / 6 || nf > left / 8)
    b.fail(ErrorCode::kMalformed, "truncated: header declares " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
                                      " faces, more than the " + std::to_string(left) + " bytes left can hold");
  b.reserve(size_t(nv), size_t(nf) * 2);

  auto number = [&](const char* what) {
    std::string_view t = c.token();
    float v;
    if (t.empty()) b.fail(ErrorCode::kMalformed, std::string("truncated: unexpected end of file reading ") + what, {"line", c.line()});
    if (!parse_float(t, v)) b.fail(ErrorCode::kMalformed, "bad number '" + std::string(t) + "'", {"line", c.line()});
    return v;
  };

  std::vector<VertexId> vertices(static_cast<size_t>(nv));
  std::vector<float> normals(normal ? size_t(nv) * 3 : 0), colors(color ? size_t(nv) * 4 : 0), uvs(st ? size_t(nv) * 2 : 0);
  for (uint64_t i = 0; i < nv; ++i) {
    if ((i & 0xffff) == 0) b.progress(0.4f * float(i) / float(nv));
    float p[3];
    for (float& x : p) x = number("a vertex");
    vertices[i] = b.add_position(p[0], p[1], p[2], {"line", c.line()});
    if (normal) {
      float n[3];
      for (float& x : n) x = number("a vertex normal");
      double len = std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]);
      for (int k = 0; k < 3; ++k) normals[3 * i + k] = std::isfinite(len) && len > 0 ? float(n[k] / len) : n[k];
    }
    std::string_view extra[8];
    int ne = 0;
    for (std::string_view t = c.token_in_line(); !t.empty() && ne < 8; t = c.token_in_line()) extra[ne++] = t;
    int colour_tokens = ne - (st ? 2 : 0);
    if (color) {
      float* out = &colors[4 * i];
      out[0] = out[1] = out[2] = out[3] = 1.0f;
      if (colour_tokens == 3 || colour_tokens == 4) {
        bool ints = true;
        for (int k = 0; k < colour_tokens; ++k) ints = ints && is_integer_token(extra[k]);
        for (int k = 0; k < colour_tokens; ++k) {
          if (!parse_float(extra[k], out[k])) b.fail(ErrorCode::kMalformed, "bad colour '" + std::string(extra[k]) + "'", {"line", c.line()});
          if (ints) out[k] /= 255.0f;
        }
      } else if (i == 0) {
        b.warn("COFF vertex colours that are not r g b [a] (e.g. colour-map indices) were ignored");
      }
    }
    if (st) {
      if (ne < 2) b.fail(ErrorCode::kMalformed, "STOFF vertex without texture coordinates", {"line", c.line()});
      for (int k = 0; k < 2; ++k)
        if (!parse_float(extra[ne - 2 + k], uvs[2 * i + k]))
          b.fail(ErrorCode::kMalformed, "bad texture coordinate '" + std::string(extra[ne - 2 + k]) + "'", {"line", c.line()});
    }
    c.skip_line();
  }

  Material m;
  m.name = "default";
  MaterialId material = b.add_material(std::move(m));
  std::vector<Corner> poly;
  for (uint64_t f = 0; f < nf; ++f) {
    if ((f & 0xffff) == 0) b.progress(0.4f + 0.5f * float(f) / float(nf));
    std::string_view t = c.token();
    int64_t n;
    if (t.empty()) b.fail(ErrorCode::kMalformed, "truncated: unexpected end of file reading face " + std::to_string(f));
    if (!parse_int(t, n) || n < 0 || n > 0x7fffffff) b.fail(ErrorCode::kMalformed, "bad face vertex count '" + std::string(t) + "'", {"line", c.line()});
    if (uint64_t(n) > left / 2) b.fail(ErrorCode::kMalformed, "truncated: face longer than the rest of the file", {"line", c.line()});
    poly.assign(size_t(n), Corner{});
    for (int64_t k = 0; k < n; ++k) {
      std::string_view it = c.token();
      int64_t v;
      if (it.empty()) b.fail(ErrorCode::kMalformed, "truncated: unexpected end of file in a face", {"line", c.line()});
      if (!parse_int(it, v)) b.fail(ErrorCode::kMalformed, "bad vertex index '" + std::string(it) + "'", {"line", c.line()});
      if (v < 0 || uint64_t(v) >= nv)
        b.fail(ErrorCode::kInvalidData, "vertex index " + std::to_string(v) + " out of range (" + std::to_string(nv) + " vertices)",
               {"line", c.line()});
      Corner& corner = poly[size_t(k)];
      corner.vertex = vertices[size_t(v)];
      if (normal) corner.attributes |= kAttrNormal, std::copy_n(&normals[3 * size_t(v)], 3, corner.values.normal);
      if (color) corner.attributes |= kAttrColor, std::copy_n(&colors[4 * size_t(v)], 4, corner.values.color);
      if (st) corner.attributes |= kAttrUV0, std::copy_n(&uvs[2 * size_t(v)], 2, corner.values.uv0);
    }
    uint64_t line = c.line();
    c.skip_line();  // optional face colour
    b.add_polygon(poly.data(), uint32_t(n), material, {"line", line});
  }
}

}  // namespace semisimp::detail
