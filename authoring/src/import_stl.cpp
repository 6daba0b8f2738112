// STL reader (3D Systems' StereoLithography format): binary (80-byte header, uint32
// triangle count, 50 bytes per triangle: normal, three vertices, attribute word) and ascii
// (solid / facet normal / outer loop / vertex x3+ / endloop / endfacet / endsolid, several
// solids per file allowed, loops of more than three vertices fanned).
// A file is binary when its size is exactly 84 + 50 * count, unless it also starts with
// "solid" and ends with an "endsolid" line (some binary writers start their header with
// "solid", and an ascii file can have the binary size by chance). Otherwise a file that
// starts with "solid" and has no control bytes in its first 512 is ascii; anything else is
// a binary file of the wrong size (truncated).
// STL is a triangle soup: welding bit-equal positions is what makes it a connected surface.
// Facet normals are ignored, so the result is smooth and has a single wedge per vertex.
#include <algorithm>
#include <cstring>

#include "mesh_builder.h"

namespace semisimp::detail {

namespace {

bool starts_with_solid(const std::vector<uint8_t>& bytes) {
  size_t i = 0;
  while (i < bytes.size() && is_blank(char(bytes[i]))) ++i;
  return bytes.size() - i >= 5 && std::memcmp(&bytes[i], "solid", 5) == 0;
}

bool looks_textual(const std::vector<uint8_t>& bytes) {
  size_t n = std::min<size_t>(bytes.size(), 512);
  for (size_t i = 0; i < n; ++i)
    if (bytes[i] < 9 || (bytes[i] > 13 && bytes[i] < 32)) return false;
  return true;
}

bool ends_with_endsolid(const std::vector<uint8_t>& bytes) {
  size_t tail = std::min<size_t>(bytes.size(), 512);
  std::string_view s(reinterpret_cast<const char*>(bytes.data() + bytes.size() - tail), tail);
  return s.find("endsolid") != std::string_view::npos;
}

MaterialId default_material(MeshBuilder& b) {
  Material m;
  m.name = "default";
  return b.add_material(std::move(m));
}

void read_binary(const std::vector<uint8_t>& bytes, uint64_t count, MeshBuilder& b) {
  b.reserve(size_t(count) / 2, size_t(count));
  MaterialId material = default_material(b);
  for (uint64_t t = 0; t < count; ++t) {
    if ((t & 0xffff) == 0) b.progress(0.9f * float(t) / float(count));
    const uint8_t* p = bytes.data() + 84 + 50 * t + 12;  // skip the facet normal
    Corner tri[3];
    for (int k = 0; k < 3; ++k, p += 12)
      tri[k].vertex = b.add_position(load_le<float>(p), load_le<float>(p + 4), load_le<float>(p + 8), {"triangle", t});
    b.add_polygon(tri, 3, material, {"triangle", t});
  }
}

void read_ascii(const std::vector<uint8_t>& bytes, MeshBuilder& b) {
  const char* begin = reinterpret_cast<const char*>(bytes.data());
  TextCursor c(begin, begin + bytes.size());
  MaterialId material = default_material(b);
  auto expect = [&](std::string_view want) {
    std::string_view t = c.token();
    if (t != want)
      b.fail(ErrorCode::kMalformed, "expected '" + std::string(want) + "', found '" + std::string(t.substr(0, 32)) + "'" +
                                        (t.empty() ? " (end of file)" : ""),
             {"line", c.line()});
  };
  auto number = [&] {
    std::string_view t = c.token();
    float v;
    if (!parse_float(t, v)) b.fail(ErrorCode::kMalformed, "bad number '" + std::string(t.substr(0, 32)) + "'", {"line", c.line()});
    return v;
  };
  std::vector<Corner> loop;
  uint64_t solids = 0;
  for (std::string_view t = c.token(); !t.empty(); t = c.token()) {
    if (t != "solid") b.fail(ErrorCode::kMalformed, "expected 'solid', found '" + std::string(t.substr(0, 32)) + "'", {"line", c.line()});
    ++solids;
    c.rest_of_line();  // the solid's name
    for (;;) {
      std::string_view k = c.token();
      if (k == "endsolid") {
        c.rest_of_line();
        break;
      }
      if (k != "facet")
        b.fail(ErrorCode::kMalformed, "expected 'facet' or 'endsolid', found '" + std::string(k.substr(0, 32)) + "'" +
                                          (k.empty() ? " (end of file)" : ""),
               {"line", c.line()});
      expect("normal");
      for (int i = 0; i < 3; ++i) number();
      uint64_t facet_line = c.line();
      expect("outer");
      expect("loop");
      loop.clear();
      for (;;) {
        std::string_view v = c.token();
        if (v == "endloop") break;
        if (v != "vertex")
          b.fail(ErrorCode::kMalformed, "expected 'vertex' or 'endloop', found '" + std::string(v.substr(0, 32)) + "'", {"line", c.line()});
        float x = number(), y = number(), z = number();
        Corner corner;
        corner.vertex = b.add_position(x, y, z, {"line", c.line()});
        loop.push_back(corner);
      }
      expect("endfacet");
      b.add_polygon(loop.data(), uint32_t(loop.size()), material, {"line", facet_line});
    }
    b.progress(0.9f * float(c.position() - begin) / float(bytes.size()));
  }
  if (solids == 0) b.fail(ErrorCode::kMalformed, "empty ascii STL");
}

}  // namespace

void read_stl(const std::vector<uint8_t>& bytes, MeshBuilder& b) {
  bool solid = starts_with_solid(bytes);
  if (bytes.size() >= 84) {
    uint64_t count = load_le<uint32_t>(&bytes[80]);
    if (84 + 50 * count == bytes.size() && !(solid && ends_with_endsolid(bytes))) {
      read_binary(bytes, count, b);
      return;
    }
  }
  if (solid && looks_textual(bytes)) {
    read_ascii(bytes, b);
    return;
  }
  if (bytes.size() < 84)
    b.fail(ErrorCode::kMalformed, "truncated: " + std::to_string(bytes.size()) + " bytes is shorter than a binary STL header (84)");
  uint64_t count = load_le<uint32_t>(&bytes[80]);
  b.fail(ErrorCode::kMalformed, "truncated or padded binary STL: header declares " + std::to_string(count) + " triangles (" +
                                    std::to_string(84 + 50 * count) + " bytes), file has " + std::to_string(bytes.size()) + " bytes");
}

}  // namespace semisimp::detail
