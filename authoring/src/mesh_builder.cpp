// The mesh builder shared by all importers (see mesh_builder.h). It turns raw corners into
// the wedge model of authoring.h:
//  * positions are welded when their bit patterns are equal (-0.0 folded into 0.0), so a
//    soup such as STL becomes one connected surface, but nothing is merged by distance;
//  * one wedge per distinct (vertex, material, attribute values) tuple, so UV seams,
//    normal creases and material borders survive as edges whose sides use different wedges;
//  * polygons are fanned from their first corner; a triangle with two equal welded vertices
//    or an exactly zero cross product is degenerate; a triangle with the same vertex set as
//    an earlier one (any winding) is a duplicate. Both are counted, and dropped unless the
//    options say otherwise;
//  * wedges are created only for kept triangles and vertices no triangle uses are removed
//    at the end, keeping the file's order, so every id of the result is referenced.
// Hash tables are open-addressed over the flat arrays themselves: no allocation per vertex.
#include "mesh_builder.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>

namespace semisimp::detail {

namespace {

constexpr float kProgressStep = 1.0f / 256.0f;

uint32_t float_bits(float f) {
  if (f == 0.0f) f = 0.0f;  // -0.0 and 0.0 weld
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}

bool zero_area(const float* a, const float* b, const float* c) {
  double ux = double(b[0]) - a[0], uy = double(b[1]) - a[1], uz = double(b[2]) - a[2];
  double vx = double(c[0]) - a[0], vy = double(c[1]) - a[1], vz = double(c[2]) - a[2];
  return uy * vz - uz * vy == 0.0 && uz * vx - ux * vz == 0.0 && ux * vy - uy * vx == 0.0;
}

// Checks and canonicalises the floats of one attribute: finite, -0.0 folded into 0.0.
bool sanitize(float* v, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
    if (v[i] == 0.0f) v[i] = 0.0f;
  }
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// FlatIndex
// ---------------------------------------------------------------------------------------

void FlatIndex::reserve(size_t items) {
  size_t want = 16;
  while (want < items * 2) want *= 2;
  if (want <= slots_.size()) return;
  std::vector<Slot> old = std::move(slots_);
  slots_.assign(want, Slot{});
  size_t mask = want - 1;
  for (const Slot& s : old) {
    if (s.item == ~0u) continue;
    size_t i = s.hash & mask;
    while (slots_[i].item != ~0u) i = (i + 1) & mask;
    slots_[i] = s;
  }
}

void FlatIndex::grow() { reserve(slots_.empty() ? 8 : slots_.size()); }

uint32_t hash_words(const uint32_t* words, size_t n) {
  uint32_t h = 0x9747b28cu ^ uint32_t(n);
  for (size_t i = 0; i < n; ++i) {
    uint32_t k = words[i] * 0xcc9e2d51u;
    k = (k << 15) | (k >> 17);
    h ^= k * 0x1b873593u;
    h = ((h << 13) | (h >> 19)) * 5u + 0xe6546b64u;
  }
  h ^= h >> 16;
  h *= 0x85ebca6bu;
  h ^= h >> 13;
  h *= 0xc2b2ae35u;
  h ^= h >> 16;
  return h;
}

// ---------------------------------------------------------------------------------------
// MeshBuilder
// ---------------------------------------------------------------------------------------

MeshBuilder::MeshBuilder(std::string file, const ImportOptions& options)
    : file_(std::move(file)), options_(options) {}

void MeshBuilder::fail(ErrorCode code, const std::string& problem, Where where) const {
  std::string message = file_ + ": " + problem;
  if (where.kind) message += std::string(" (") + where.kind + " " + std::to_string(where.index) + ")";
  throw Error(code, message);
}

void MeshBuilder::warn(const std::string& line) {
  // A file can repeat the same oddity thousands of times; keep the report readable.
  if (warnings_.size() < 64) warnings_.push_back(file_ + ": " + line);
}

void MeshBuilder::progress(float fraction) {
  if (!options_.progress) return;
  if (fraction < 1.0f && fraction - last_progress_ < kProgressStep) return;
  last_progress_ = fraction;
  if (!options_.progress(std::clamp(fraction, 0.0f, 1.0f))) fail(ErrorCode::kAborted, "import aborted");
}

void MeshBuilder::reserve(size_t positions, size_t faces) {
  positions_.reserve(positions * 3);
  vertex_last_wedge_.reserve(positions);
  position_index_.reserve(positions);
  wedges_.reserve(positions);
  wedge_index_.reserve(positions);
  corners_.reserve(faces * 3);
  face_material_.reserve(faces);
  face_keys_.reserve(faces * 3);
  face_index_.reserve(faces);
}

VertexId MeshBuilder::add_position(float x, float y, float z, Where where) {
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
    fail(ErrorCode::kInvalidData, "non-finite vertex coordinate (NaN or Inf)", where);
  ++input_vertices_;
  if (positions_.size() / 3 >= 0xfffffff0u) fail(ErrorCode::kUnsupported, "more than 2^32 vertices", where);
  uint32_t key[3] = {float_bits(x), float_bits(y), float_bits(z)};
  uint32_t next = uint32_t(positions_.size() / 3);
  uint32_t found = position_index_.find_or_insert(hash_words(key, 3), next, [&](uint32_t item) {
    return float_bits(positions_[3 * item]) == key[0] && float_bits(positions_[3 * item + 1]) == key[1] &&
           float_bits(positions_[3 * item + 2]) == key[2];
  });
  if (found == next) {
    positions_.insert(positions_.end(), {x == 0.0f ? 0.0f : x, y == 0.0f ? 0.0f : y, z == 0.0f ? 0.0f : z});
    vertex_last_wedge_.push_back(~0u);
  }
  return VertexId(found);
}

MaterialId MeshBuilder::add_material(Material material) {
  materials_.push_back(std::move(material));
  return MaterialId(uint32_t(materials_.size() - 1));
}

uint32_t MeshBuilder::wedge_for(const Corner& corner, MaterialId material, Where where) {
  static_assert(sizeof(WedgeRecord) == 8 + 15 * 4 + 4 * 2, "WedgeRecord must have no padding: it is hashed bytewise");
  WedgeRecord w{corner.vertex, material.value, CornerValues{}};
  const CornerValues& in = corner.values;
  uint32_t a = corner.attributes;
  auto copy = [&](uint32_t bit, const float* src, float* dst, int n, const char* name) {
    if (!(a & bit)) return;
    std::copy(src, src + n, dst);
    if (!sanitize(dst, n)) fail(ErrorCode::kInvalidData, std::string("non-finite ") + name + " (NaN or Inf)", where);
  };
  copy(kAttrNormal, in.normal, w.values.normal, 3, "normal");
  copy(kAttrUV0, in.uv0, w.values.uv0, 2, "texture coordinate");
  copy(kAttrUV1, in.uv1, w.values.uv1, 2, "texture coordinate");
  copy(kAttrColor, in.color, w.values.color, 4, "colour");
  copy(kAttrWeights, in.weights, w.values.weights, 4, "skinning weight");
  if (a & kAttrJoints) std::copy(in.joints, in.joints + 4, w.values.joints);
  wedge_attributes_ |= a;

  // Most corners repeat the latest wedge of their vertex (one wedge per vertex away from
  // seams): compare with it before hashing.
  uint32_t& last = vertex_last_wedge_[w.vertex.value];
  if (last != ~0u && std::memcmp(&wedges_[last], &w, sizeof(w)) == 0) return last;
  uint32_t words[sizeof(WedgeRecord) / 4];
  std::memcpy(words, &w, sizeof(w));
  uint32_t next = uint32_t(wedges_.size());
  uint32_t found = wedge_index_.find_or_insert(hash_words(words, sizeof(WedgeRecord) / 4), next, [&](uint32_t item) {
    return std::memcmp(&wedges_[item], &w, sizeof(w)) == 0;
  });
  if (found == next) wedges_.push_back(w);
  last = found;
  return found;
}

void MeshBuilder::add_polygon(const Corner* corners, uint32_t count, MaterialId material, Where where) {
  ++input_faces_;
  if (count < 3) fail(ErrorCode::kMalformed, "polygon with " + std::to_string(count) + " vertices (needs at least 3)", where);
  if (material.value >= materials_.size()) fail(ErrorCode::kInvalidData, "material index out of range", where);
  for (uint32_t k = 0; k < count; ++k)
    if (corners[k].vertex.value >= position_count()) fail(ErrorCode::kInvalidData, "vertex index out of range", where);
  if (count > 3) ++triangulated_;
  polygon_wedges_.assign(count, ~0u);

  for (uint32_t t = 1; t + 1 < count; ++t) {
    const uint32_t ks[3] = {0, t, t + 1};
    uint32_t v[3] = {corners[0].vertex.value, corners[t].vertex.value, corners[t + 1].vertex.value};
    bool degenerate = v[0] == v[1] || v[1] == v[2] || v[0] == v[2] ||
                      zero_area(&positions_[3 * v[0]], &positions_[3 * v[1]], &positions_[3 * v[2]]);
    if (degenerate) {
      ++degenerate_found_;
      if (options_.drop_degenerate) {
        ++degenerate_dropped_;
        continue;
      }
    }
    uint32_t key[3] = {v[0], v[1], v[2]};
    std::sort(key, key + 3);
    uint32_t next = uint32_t(face_material_.size());
    uint32_t found = face_index_.find_or_insert(hash_words(key, 3), next, [&](uint32_t item) {
      return std::equal(key, key + 3, &face_keys_[3 * item]);
    });
    if (found != next) {
      ++duplicate_found_;
      if (options_.drop_duplicates) {
        ++duplicate_dropped_;
        continue;
      }
    }
    // Keys stay aligned with faces so that FlatIndex items are face ids.
    face_keys_.insert(face_keys_.end(), key, key + 3);
    for (uint32_t k : ks) {
      if (polygon_wedges_[k] == ~0u) polygon_wedges_[k] = wedge_for(corners[k], material, where);
      corners_.push_back(WedgeId(polygon_wedges_[k]));
    }
    face_material_.push_back(material);
    if (face_material_.size() >= 0xfffffff0u) fail(ErrorCode::kUnsupported, "more than 2^32 faces", where);
  }
}

Mesh MeshBuilder::finish(ImportReport* report) {
  if (face_material_.empty()) {
    std::string why;
    if (degenerate_dropped_ + duplicate_dropped_ > 0)
      why = " (" + std::to_string(degenerate_dropped_) + " degenerate and " + std::to_string(duplicate_dropped_) +
            " duplicate faces dropped)";
    else if (input_faces_ == 0)
      why = " (the file lists no faces)";
    fail(ErrorCode::kInvalidData, "no triangles" + why);
  }
  if (degenerate_found_ > degenerate_dropped_)
    warn(std::to_string(degenerate_found_ - degenerate_dropped_) + " degenerate faces kept");
  if (duplicate_found_ > duplicate_dropped_)
    warn(std::to_string(duplicate_found_ - duplicate_dropped_) + " duplicate faces kept");

  Mesh mesh;
  mesh.source_path = file_;

  // Remove vertices no kept triangle uses, keeping the order of the file.
  uint32_t input_positions = position_count();
  std::vector<uint32_t> remap(input_positions, ~0u);
  for (const WedgeRecord& w : wedges_) remap[w.vertex.value] = 0;
  uint32_t used = 0;
  for (uint32_t v = 0; v < input_positions; ++v)
    if (remap[v] == 0) remap[v] = used++;
  if (used < input_positions)
    warn(std::to_string(input_positions - used) + " welded vertices used by no face were removed");
  mesh.positions.resize(size_t(used) * 3);
  for (uint32_t v = 0; v < input_positions; ++v)
    if (remap[v] != ~0u) std::copy_n(&positions_[3 * size_t(v)], 3, &mesh.positions[3 * size_t(remap[v])]);

  uint32_t a = wedge_attributes_;
  mesh.attributes = a;
  size_t n = wedges_.size();
  mesh.wedge_vertex.resize(n);
  if (a & kAttrNormal) mesh.normals.resize(n * 3);
  if (a & kAttrUV0) mesh.uv0.resize(n * 2);
  if (a & kAttrUV1) mesh.uv1.resize(n * 2);
  if (a & kAttrColor) mesh.colors.resize(n * 4);
  if (a & kAttrJoints) mesh.joints.resize(n * 4);
  if (a & kAttrWeights) mesh.weights.resize(n * 4);
  for (size_t i = 0; i < n; ++i) {
    const WedgeRecord& w = wedges_[i];
    mesh.wedge_vertex[i] = VertexId(remap[w.vertex.value]);
    if (a & kAttrNormal) std::copy_n(w.values.normal, 3, &mesh.normals[3 * i]);
    if (a & kAttrUV0) std::copy_n(w.values.uv0, 2, &mesh.uv0[2 * i]);
    if (a & kAttrUV1) std::copy_n(w.values.uv1, 2, &mesh.uv1[2 * i]);
    if (a & kAttrColor) std::copy_n(w.values.color, 4, &mesh.colors[4 * i]);
    if (a & kAttrJoints) std::copy_n(w.values.joints, 4, &mesh.joints[4 * i]);
    if (a & kAttrWeights) std::copy_n(w.values.weights, 4, &mesh.weights[4 * i]);
  }
  mesh.corners = std::move(corners_);
  mesh.face_material = std::move(face_material_);
  mesh.materials = std::move(materials_);

  if (report) {
    report->input_vertices = input_vertices_;
    report->input_faces = input_faces_;
    report->triangulated_polygons = triangulated_;
    report->degenerate_faces_dropped = degenerate_dropped_;
    report->duplicate_faces_dropped = duplicate_dropped_;
    report->warnings = std::move(warnings_);
  }
  validate_mesh(mesh, file_);
  progress(1.0f);
  return mesh;
}

// ---------------------------------------------------------------------------------------
// Text helpers
// ---------------------------------------------------------------------------------------

bool parse_float(std::string_view token, float& out) {
  const char* b = token.data();
  const char* e = b + token.size();
  if (b != e && *b == '+') ++b;
  if (b == e) return false;
  auto r = std::from_chars(b, e, out);
  if (r.ec == std::errc::result_out_of_range && r.ptr == e) {
    // Overflow or underflow: take what strtof would give (±inf or a denormal/zero) so the
    // finiteness checks see an overflow as Inf rather than as garbage.
    std::string copy(b, e);
    out = std::strtof(copy.c_str(), nullptr);
    return true;
  }
  return r.ec == std::errc() && r.ptr == e;
}

bool parse_int(std::string_view token, int64_t& out) {
  const char* b = token.data();
  const char* e = b + token.size();
  if (b != e && *b == '+') ++b;
  if (b == e) return false;
  auto r = std::from_chars(b, e, out);
  return r.ec == std::errc() && r.ptr == e;
}

void TextCursor::skip_blanks_and_comments(bool cross_lines) {
  while (p_ < end_) {
    char c = *p_;
    if (is_blank(c)) {
      ++p_;
    } else if (c == '\n') {
      if (!cross_lines) return;
      ++p_;
      ++line_;
    } else if (comment_ && c == comment_) {
      while (p_ < end_ && *p_ != '\n') ++p_;
    } else {
      return;
    }
  }
}

std::string_view TextCursor::token() {
  skip_blanks_and_comments(true);
  const char* start = p_;
  while (p_ < end_ && !is_blank(*p_) && *p_ != '\n' && !(comment_ && *p_ == comment_)) ++p_;
  token_line_ = line_;
  return std::string_view(start, size_t(p_ - start));
}

std::string_view TextCursor::token_in_line() {
  skip_blanks_and_comments(false);
  const char* start = p_;
  while (p_ < end_ && !is_blank(*p_) && *p_ != '\n' && !(comment_ && *p_ == comment_)) ++p_;
  if (p_ > start) token_line_ = line_;
  return std::string_view(start, size_t(p_ - start));
}

void TextCursor::skip_line() {
  while (p_ < end_ && *p_ != '\n') ++p_;
  if (p_ < end_) {
    ++p_;
    ++line_;
  }
}

std::string_view TextCursor::rest_of_line() {
  while (p_ < end_ && is_blank(*p_)) ++p_;
  const char* start = p_;
  while (p_ < end_ && *p_ != '\n') ++p_;
  const char* stop = p_;
  while (stop > start && is_blank(stop[-1])) --stop;
  token_line_ = line_;
  if (p_ < end_) {
    ++p_;
    ++line_;
  }
  return std::string_view(start, size_t(stop - start));
}

std::string lower_ascii(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
  return out;
}

std::string directory_of(const std::string& path) {
  size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

}  // namespace semisimp::detail
