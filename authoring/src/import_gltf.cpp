// glTF 2.0 reader (Khronos glTF 2.0 specification; .gltf with external or data-URI
// buffers, .glb binary container), parsed by tinygltf from memory.
//  * Geometry: every triangle primitive (mode 4; strips 5 and fans 6 converted, points and
//    lines skipped with a warning) of every node of the default scene (scene 0 when none is
//    named; all root nodes when there are no scenes), with the node's world transform
//    (matrix, or T * R * S) applied in double precision. Normals use the inverse-transpose
//    and are renormalised; a negative determinant flips the winding so faces stay
//    counter-clockwise. An instanced mesh becomes one copy per node.
//  * Attributes: POSITION, NORMAL, TEXCOORD_0/1, COLOR_0 (vec3/vec4), JOINTS_0, WEIGHTS_0,
//    in every component type the specification (and KHR_mesh_quantization) allows,
//    normalised integers decoded by the spec's formulas. Others are skipped with a warning.
//    glTF's UV origin is the top-left, the Mesh's the bottom-left: v becomes 1 - v.
//  * Materials (per primitive, numbered in order of first use): name, baseColorFactor,
//    metallic/roughness factors, doubleSided, and the base-colour texture as its URI (as
//    written, relative to the file) or its embedded bytes and MIME type, with its texCoord.
// tinygltf parses the JSON and loads buffers but does not check that accessors and buffer
// views fit their buffers, so every accessor, view, index and image used here is checked
// before it is read, and the GLB chunk layout is checked before tinygltf sees it.
// Image bytes are never decoded: a custom image loader keeps data-URI bytes only.
// Sparse accessors and compressed geometry (Draco, meshopt) are reported as unsupported.
#include <algorithm>
#include <cmath>
#include <set>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_inverse.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <tiny_gltf.h>

#include "mesh_builder.h"

namespace semisimp::detail {

namespace {

namespace tg = tinygltf;

// Images in buffer views are extracted later with bounds checks (tinygltf hands the loader
// a pointer into the buffer it has not checked), external images stay URIs: only the
// bytes of data URIs are kept here. Nothing is decoded.
bool keep_image_bytes(tg::Image* image, const int, std::string*, std::string*, int, int, const unsigned char* bytes, int size,
                      void*) {
  if (image->bufferView == -1 && image->uri.empty() && bytes && size > 0) image->image.assign(bytes, bytes + size);
  return true;
}

std::string first_line(const std::string& s) {
  size_t b = s.find_first_not_of(" \n\r\t");
  if (b == std::string::npos) return "unknown error";
  size_t e = s.find_first_of("\r\n", b);
  return s.substr(b, e == std::string::npos ? std::string::npos : e - b);
}

// Checks the GLB container (spec section 4.4) so that tinygltf only sees chunks that fit.
size_t check_glb(const std::vector<uint8_t>& bytes, MeshBuilder& b) {
  size_t size = bytes.size();
  if (size < 12) b.fail(ErrorCode::kMalformed, "truncated: " + std::to_string(size) + " bytes is shorter than a GLB header (12)");
  if (std::memcmp(bytes.data(), "glTF", 4) != 0) b.fail(ErrorCode::kMalformed, "not a GLB file (no 'glTF' magic)");
  uint32_t version = load_le<uint32_t>(&bytes[4]);
  if (version != 2) b.fail(ErrorCode::kUnsupported, "GLB version " + std::to_string(version) + " (only 2 is supported)");
  uint64_t length = load_le<uint32_t>(&bytes[8]);
  if (length > size)
    b.fail(ErrorCode::kMalformed, "truncated: GLB header declares " + std::to_string(length) + " bytes, file has " + std::to_string(size));
  if (length < 20) b.fail(ErrorCode::kMalformed, "truncated: GLB has no JSON chunk");
  uint64_t json_length = load_le<uint32_t>(&bytes[12]);
  if (load_le<uint32_t>(&bytes[16]) != 0x4E4F534Au) b.fail(ErrorCode::kMalformed, "first GLB chunk is not JSON");
  if (json_length == 0 || 20 + json_length > length)
    b.fail(ErrorCode::kMalformed, "truncated: GLB JSON chunk of " + std::to_string(json_length) + " bytes does not fit in " +
                                      std::to_string(length) + " bytes");
  uint64_t at = 20 + json_length;
  if (at < length) {
    if (at + 8 > length) b.fail(ErrorCode::kMalformed, "truncated: GLB chunk header at byte " + std::to_string(at));
    uint64_t chunk = load_le<uint32_t>(&bytes[at]);
    if (at + 8 + chunk > length)
      b.fail(ErrorCode::kMalformed, "truncated: GLB chunk at byte " + std::to_string(at) + " declares " + std::to_string(chunk) +
                                        " bytes, only " + std::to_string(length - at - 8) + " left");
  }
  if (length < size) b.warn(std::to_string(size - length) + " bytes after the GLB were ignored");
  return size_t(length);
}

// A checked window onto an accessor's elements.
struct View {
  const uint8_t* data = nullptr;  // nullptr: no buffer view, every value is zero
  size_t stride = 0, count = 0, component_size = 0;
  int component_type = 0, components = 0;
  bool normalized = false;
};

class Reader {
 public:
  Reader(const tg::Model& model, MeshBuilder& b) : m_(model), b_(b) {}

  void run();

 private:
  [[noreturn]] void fail_accessor(ErrorCode code, int accessor, const std::string& role, const std::string& problem) const {
    b_.fail(code, "accessor " + std::to_string(accessor) + " (" + role + "): " + problem);
  }
  View view(int index, const std::string& role, std::initializer_list<int> types, std::initializer_list<int> component_types,
            bool need_data);
  float component(const View& v, size_t i, int c) const;
  uint32_t integer(const View& v, size_t i, int c) const;
  void read_floats(const View& v, int accessor, const char* name, const std::string& where, size_t i, float* out) const;
  void emit_mesh(int mesh_index, const glm::dmat4& world);
  MaterialId material(int index);
  std::vector<uint8_t> buffer_view_bytes(int index, const std::string& what);
  void warn_once(const std::string& message) {
    if (warned_.insert(message).second) b_.warn(message);
  }

  const tg::Model& m_;
  MeshBuilder& b_;
  std::vector<MaterialId> materials_;
  MaterialId default_material_;
  std::set<std::string> warned_;
  std::vector<Corner> corners_;
  std::vector<uint32_t> indices_;
};

View Reader::view(int index, const std::string& role, std::initializer_list<int> types,
                  std::initializer_list<int> component_types, bool need_data) {
  if (index < 0 || size_t(index) >= m_.accessors.size())
    b_.fail(ErrorCode::kMalformed, "accessor " + std::to_string(index) + " (" + role + ") does not exist (" +
                                       std::to_string(m_.accessors.size()) + " accessors)");
  const tg::Accessor& a = m_.accessors[size_t(index)];
  if (a.sparse.isSparse) fail_accessor(ErrorCode::kUnsupported, index, role, "sparse accessors are not supported");
  if (std::find(types.begin(), types.end(), a.type) == types.end())
    fail_accessor(ErrorCode::kMalformed, index, role, "unexpected type " + std::to_string(a.type));
  if (std::find(component_types.begin(), component_types.end(), a.componentType) == component_types.end())
    fail_accessor(ErrorCode::kMalformed, index, role, "unexpected component type " + std::to_string(a.componentType));
  View v;
  v.components = tg::GetNumComponentsInType(uint32_t(a.type));
  v.component_type = a.componentType;
  v.component_size = size_t(tg::GetComponentSizeInBytes(uint32_t(a.componentType)));
  v.normalized = a.normalized;
  v.count = a.count;
  size_t element = v.component_size * size_t(v.components);
  if (a.bufferView < 0) {
    // Allowed by the spec (all zeros), but a count with no bytes behind it is unbounded.
    if (need_data) fail_accessor(ErrorCode::kMalformed, index, role, "has no buffer view");
    return v;
  }
  if (size_t(a.bufferView) >= m_.bufferViews.size())
    fail_accessor(ErrorCode::kMalformed, index, role, "buffer view " + std::to_string(a.bufferView) + " does not exist");
  const tg::BufferView& bv = m_.bufferViews[size_t(a.bufferView)];
  if (bv.buffer < 0 || size_t(bv.buffer) >= m_.buffers.size())
    fail_accessor(ErrorCode::kMalformed, index, role, "buffer view " + std::to_string(a.bufferView) + " refers to missing buffer " + std::to_string(bv.buffer));
  const tg::Buffer& buf = m_.buffers[size_t(bv.buffer)];
  if (bv.byteOffset > buf.data.size() || bv.byteLength > buf.data.size() - bv.byteOffset)
    fail_accessor(ErrorCode::kMalformed, index, role, "buffer view " + std::to_string(a.bufferView) + " (bytes " +
                                                          std::to_string(bv.byteOffset) + " + " + std::to_string(bv.byteLength) +
                                                          ") exceeds buffer " + std::to_string(bv.buffer) + " (" +
                                                          std::to_string(buf.data.size()) + " bytes)");
  v.stride = bv.byteStride ? bv.byteStride : element;
  if (v.stride < element)
    fail_accessor(ErrorCode::kMalformed, index, role, "byteStride " + std::to_string(v.stride) + " is smaller than an element (" + std::to_string(element) + " bytes)");
  if (v.count > 0) {
    // offset + stride * (count - 1) + element <= byteLength, without overflow.
    bool fits = a.byteOffset <= bv.byteLength && element <= bv.byteLength - a.byteOffset &&
                (v.count - 1) <= (bv.byteLength - a.byteOffset - element) / v.stride;
    if (!fits)
      fail_accessor(ErrorCode::kMalformed, index, role, std::to_string(v.count) + " elements at offset " + std::to_string(a.byteOffset) +
                                                            " (stride " + std::to_string(v.stride) + ") exceed buffer view " +
                                                            std::to_string(a.bufferView) + " (" + std::to_string(bv.byteLength) + " bytes)");
  }
  if (v.count > 0) v.data = buf.data.data() + bv.byteOffset + a.byteOffset;
  return v;
}

float Reader::component(const View& v, size_t i, int c) const {
  if (!v.data) return 0.0f;
  const uint8_t* p = v.data + i * v.stride + size_t(c) * v.component_size;
  switch (v.component_type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return load_le<float>(p);
    case TINYGLTF_COMPONENT_TYPE_BYTE: return v.normalized ? std::max(float(int8_t(*p)) / 127.0f, -1.0f) : float(int8_t(*p));
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return v.normalized ? float(*p) / 255.0f : float(*p);
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      float x = float(load_le<int16_t>(p));
      return v.normalized ? std::max(x / 32767.0f, -1.0f) : x;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      float x = float(load_le<uint16_t>(p));
      return v.normalized ? x / 65535.0f : x;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return float(load_le<uint32_t>(p));
  }
  return 0.0f;
}

uint32_t Reader::integer(const View& v, size_t i, int c) const {
  if (!v.data) return 0;
  const uint8_t* p = v.data + i * v.stride + size_t(c) * v.component_size;
  switch (v.component_type) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return *p;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return load_le<uint16_t>(p);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return load_le<uint32_t>(p);
  }
  return 0;
}

void Reader::read_floats(const View& v, int accessor, const char* name, const std::string& where, size_t i, float* out) const {
  for (int c = 0; c < v.components; ++c) {
    out[c] = component(v, i, c);
    if (!std::isfinite(out[c]))
      fail_accessor(ErrorCode::kInvalidData, accessor, name + where, "non-finite value (NaN or Inf) in element " + std::to_string(i));
  }
}

std::vector<uint8_t> Reader::buffer_view_bytes(int index, const std::string& what) {
  if (index < 0 || size_t(index) >= m_.bufferViews.size())
    b_.fail(ErrorCode::kMalformed, what + ": buffer view " + std::to_string(index) + " does not exist");
  const tg::BufferView& bv = m_.bufferViews[size_t(index)];
  if (bv.buffer < 0 || size_t(bv.buffer) >= m_.buffers.size())
    b_.fail(ErrorCode::kMalformed, what + ": buffer view " + std::to_string(index) + " refers to a missing buffer");
  const tg::Buffer& buf = m_.buffers[size_t(bv.buffer)];
  if (bv.byteOffset > buf.data.size() || bv.byteLength > buf.data.size() - bv.byteOffset)
    b_.fail(ErrorCode::kMalformed, what + ": buffer view " + std::to_string(index) + " exceeds its buffer");
  const uint8_t* p = buf.data.data() + bv.byteOffset;
  return std::vector<uint8_t>(p, p + bv.byteLength);
}

MaterialId Reader::material(int index) {
  if (index < 0) {
    if (!default_material_.valid()) {
      Material d;
      d.name = "default";
      default_material_ = b_.add_material(std::move(d));
    }
    return default_material_;
  }
  if (size_t(index) >= m_.materials.size())
    b_.fail(ErrorCode::kMalformed, "material " + std::to_string(index) + " does not exist (" + std::to_string(m_.materials.size()) + " materials)");
  if (materials_.empty()) materials_.resize(m_.materials.size());
  if (materials_[size_t(index)].valid()) return materials_[size_t(index)];

  const tg::Material& g = m_.materials[size_t(index)];
  const std::string what = "material " + std::to_string(index);
  Material out;
  out.name = g.name.empty() ? "material_" + std::to_string(index) : g.name;
  const tg::PbrMetallicRoughness& pbr = g.pbrMetallicRoughness;
  if (pbr.baseColorFactor.size() == 4) {
    for (int k = 0; k < 4; ++k) out.base_color[k] = float(pbr.baseColorFactor[size_t(k)]);
  } else if (!pbr.baseColorFactor.empty()) {
    b_.warn(what + ": baseColorFactor does not have 4 values; using white");
  }
  for (float c : out.base_color)
    if (!std::isfinite(c)) b_.fail(ErrorCode::kInvalidData, what + ": non-finite baseColorFactor");
  out.metallic = float(pbr.metallicFactor);
  out.roughness = float(pbr.roughnessFactor);
  out.double_sided = g.doubleSided;
  const tg::TextureInfo& info = pbr.baseColorTexture;
  if (info.index >= 0) {
    if (size_t(info.index) >= m_.textures.size())
      b_.fail(ErrorCode::kMalformed, what + ": texture " + std::to_string(info.index) + " does not exist");
    int source = m_.textures[size_t(info.index)].source;
    if (source < 0) {
      b_.warn(what + ": base colour texture has no image source (extension images are not supported); dropped");
    } else {
      if (size_t(source) >= m_.images.size())
        b_.fail(ErrorCode::kMalformed, "texture " + std::to_string(info.index) + ": image " + std::to_string(source) + " does not exist");
      const tg::Image& image = m_.images[size_t(source)];
      if (!image.uri.empty()) {
        out.texture_uri = image.uri;
      } else if (image.bufferView >= 0) {
        out.texture_data = buffer_view_bytes(image.bufferView, "image " + std::to_string(source));
        out.texture_mime = image.mimeType;
      } else {
        out.texture_data = image.image;
        out.texture_mime = image.mimeType;
      }
    }
    if (info.texCoord == 0 || info.texCoord == 1) {
      out.texture_texcoord = uint32_t(info.texCoord);
    } else {
      b_.warn(what + ": base colour texture uses TEXCOORD_" + std::to_string(info.texCoord) + "; using TEXCOORD_0");
    }
  }
  return materials_[size_t(index)] = b_.add_material(std::move(out));
}

void Reader::emit_mesh(int mesh_index, const glm::dmat4& world) {
  if (mesh_index < 0 || size_t(mesh_index) >= m_.meshes.size())
    b_.fail(ErrorCode::kMalformed, "mesh " + std::to_string(mesh_index) + " does not exist (" + std::to_string(m_.meshes.size()) + " meshes)");
  const tg::Mesh& mesh = m_.meshes[size_t(mesh_index)];
  const double det = glm::determinant(glm::dmat3(world));
  // A zero scale (a hidden node) has no inverse; its triangles are all degenerate anyway.
  const glm::dmat3 normal_matrix = det != 0.0 ? glm::inverseTranspose(glm::dmat3(world)) : glm::dmat3(world);
  const bool flip = det < 0.0;

  const auto any_numeric = {TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                            TINYGLTF_COMPONENT_TYPE_SHORT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT};
  const auto unorm = {TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT};

  for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
    const tg::Primitive& prim = mesh.primitives[pi];
    const std::string where = " of mesh " + std::to_string(mesh_index) + " primitive " + std::to_string(pi);
    int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
    if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) {
      warn_once("primitives of mode " + std::to_string(mode) + " (points or lines) were skipped");
      continue;
    }
    auto pos_it = prim.attributes.find("POSITION");
    if (pos_it == prim.attributes.end()) {
      warn_once("primitives without POSITION were skipped");
      continue;
    }
    if (!prim.targets.empty()) warn_once("morph targets were ignored (the base shape is imported)");
    View pos = view(pos_it->second, "POSITION" + where, {TINYGLTF_TYPE_VEC3}, any_numeric, true);
    size_t n = pos.count;

    struct Attr {
      const char* name;
      uint32_t bit;
      View v;
      int accessor = -1;
    };
    Attr attrs[6] = {{"NORMAL", kAttrNormal, {}}, {"TEXCOORD_0", kAttrUV0, {}}, {"TEXCOORD_1", kAttrUV1, {}},
                     {"COLOR_0", kAttrColor, {}},  {"JOINTS_0", kAttrJoints, {}}, {"WEIGHTS_0", kAttrWeights, {}}};
    for (const auto& [name, accessor] : prim.attributes) {
      if (name == "POSITION") continue;
      Attr* a = nullptr;
      for (Attr& x : attrs)
        if (name == x.name) a = &x;
      if (!a) {
        warn_once("attribute " + name + " is not supported and was skipped");
        continue;
      }
      std::string role = name + where;
      a->accessor = accessor;
      if (a->bit == kAttrNormal) a->v = view(accessor, role, {TINYGLTF_TYPE_VEC3}, {TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_BYTE, TINYGLTF_COMPONENT_TYPE_SHORT}, false);
      else if (a->bit == kAttrUV0 || a->bit == kAttrUV1) a->v = view(accessor, role, {TINYGLTF_TYPE_VEC2}, any_numeric, false);
      else if (a->bit == kAttrColor) a->v = view(accessor, role, {TINYGLTF_TYPE_VEC3, TINYGLTF_TYPE_VEC4}, unorm, false);
      else if (a->bit == kAttrJoints) a->v = view(accessor, role, {TINYGLTF_TYPE_VEC4}, {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT}, false);
      else a->v = view(accessor, role, {TINYGLTF_TYPE_VEC4}, unorm, false);
      // Integer colours and weights are always normalised (spec 3.7.2.1), flag or not.
      if ((a->bit == kAttrColor || a->bit == kAttrWeights) && a->v.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT) a->v.normalized = true;
      if (a->v.count != n)
        fail_accessor(ErrorCode::kMalformed, accessor, role, std::to_string(a->v.count) + " elements, POSITION has " + std::to_string(n));
    }

    // Corners of every vertex, in world space.
    corners_.assign(n, Corner{});
    uint32_t mask = 0;
    for (const Attr& a : attrs)
      if (a.accessor >= 0) mask |= a.bit;
    for (size_t i = 0; i < n; ++i) {
      if ((i & 0xffff) == 0) b_.progress(0.9f * float(i) / float(n));
      float p[3];
      read_floats(pos, pos_it->second, "POSITION", where, i, p);
      glm::dvec4 w = world * glm::dvec4(p[0], p[1], p[2], 1.0);
      Corner& c = corners_[i];
      c.vertex = b_.add_position(float(w.x), float(w.y), float(w.z), {"accessor", uint64_t(pos_it->second)});
      c.attributes = mask;
      for (const Attr& a : attrs) {
        if (a.accessor < 0) continue;
        switch (a.bit) {
          case kAttrNormal: {
            float nv[3];
            read_floats(a.v, a.accessor, a.name, where, i, nv);
            glm::dvec3 t = normal_matrix * glm::dvec3(nv[0], nv[1], nv[2]);
            double len = glm::length(t);
            if (len > 0 && std::isfinite(len)) t /= len;
            c.values.normal[0] = float(t.x), c.values.normal[1] = float(t.y), c.values.normal[2] = float(t.z);
            break;
          }
          case kAttrUV0:
            read_floats(a.v, a.accessor, a.name, where, i, c.values.uv0);
            c.values.uv0[1] = 1.0f - c.values.uv0[1];
            break;
          case kAttrUV1:
            read_floats(a.v, a.accessor, a.name, where, i, c.values.uv1);
            c.values.uv1[1] = 1.0f - c.values.uv1[1];
            break;
          case kAttrColor: read_floats(a.v, a.accessor, a.name, where, i, c.values.color); break;
          case kAttrWeights: read_floats(a.v, a.accessor, a.name, where, i, c.values.weights); break;
          case kAttrJoints:
            for (int k = 0; k < 4; ++k) {
              uint32_t j = integer(a.v, i, k);
              c.values.joints[k] = uint16_t(j);  // ubyte or ushort: always fits
            }
            break;
        }
      }
    }

    // Index list (or 0..n-1), range-checked.
    indices_.clear();
    if (prim.indices >= 0) {
      View iv = view(prim.indices, "indices" + where, {TINYGLTF_TYPE_SCALAR},
                     {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT}, true);
      indices_.resize(iv.count);
      for (size_t i = 0; i < iv.count; ++i) {
        uint32_t x = integer(iv, i, 0);
        if (x >= n)
          fail_accessor(ErrorCode::kInvalidData, prim.indices, "indices" + where,
                        "index " + std::to_string(x) + " at element " + std::to_string(i) + " out of range (" + std::to_string(n) + " vertices)");
        indices_[i] = x;
      }
    } else {
      indices_.resize(n);
      for (size_t i = 0; i < n; ++i) indices_[i] = uint32_t(i);
    }

    MaterialId mat = material(prim.material);
    Where w{"primitive", pi};
    auto emit = [&](uint32_t a, uint32_t b, uint32_t c) {
      Corner tri[3] = {corners_[a], corners_[b], corners_[c]};
      if (flip) std::swap(tri[1], tri[2]);
      b_.add_polygon(tri, 3, mat, w);
    };
    size_t count = indices_.size();
    if (mode == TINYGLTF_MODE_TRIANGLES) {
      if (count % 3 != 0) warn_once("a triangle list whose index count is not a multiple of 3 lost its last indices");
      for (size_t t = 0; t + 2 < count; t += 3) emit(indices_[t], indices_[t + 1], indices_[t + 2]);
    } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
      for (size_t t = 0; t + 2 < count; ++t) {
        uint32_t a = indices_[t], bb = indices_[t + 1], c = indices_[t + 2];
        if (a == bb || bb == c || a == c) continue;  // stitching triangle, not a face
        if (t % 2 == 0) emit(a, bb, c);
        else emit(bb, a, c);
      }
    } else {
      for (size_t t = 1; t + 1 < count; ++t) emit(indices_[0], indices_[t], indices_[t + 1]);
    }
  }
}

glm::dmat4 local_matrix(const tg::Node& node, size_t index, MeshBuilder& b) {
  const std::string what = "node " + std::to_string(index);
  glm::dmat4 m(1.0);
  if (!node.matrix.empty()) {
    if (node.matrix.size() != 16) b.fail(ErrorCode::kMalformed, what + ": matrix has " + std::to_string(node.matrix.size()) + " values (expected 16)");
    m = glm::make_mat4(node.matrix.data());  // both column-major
  } else {
    if (!node.translation.empty() && node.translation.size() != 3) b.fail(ErrorCode::kMalformed, what + ": translation does not have 3 values");
    if (!node.rotation.empty() && node.rotation.size() != 4) b.fail(ErrorCode::kMalformed, what + ": rotation does not have 4 values");
    if (!node.scale.empty() && node.scale.size() != 3) b.fail(ErrorCode::kMalformed, what + ": scale does not have 3 values");
    glm::dmat4 t(1.0), r(1.0), s(1.0);
    if (!node.translation.empty()) t[3] = glm::dvec4(node.translation[0], node.translation[1], node.translation[2], 1.0);
    if (!node.rotation.empty()) {
      glm::dquat q(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);  // glTF stores x y z w
      double len = glm::length(q);
      if (len > 0) q /= len;
      r = glm::mat4_cast(q);
    }
    if (!node.scale.empty()) s = glm::scale(glm::dmat4(1.0), glm::dvec3(node.scale[0], node.scale[1], node.scale[2]));
    m = t * r * s;
  }
  for (int c = 0; c < 4; ++c)
    for (int k = 0; k < 4; ++k)
      if (!std::isfinite(m[c][k])) b.fail(ErrorCode::kInvalidData, what + ": non-finite transform");
  return m;
}

void Reader::run() {
  for (const std::string& ext : m_.extensionsRequired) {
    if (ext.find("compression") != std::string::npos)
      b_.fail(ErrorCode::kUnsupported, "requires extension " + ext + " (compressed geometry is not supported)");
    b_.warn("required extension " + ext + " is ignored");
  }

  std::vector<int> roots;
  if (!m_.scenes.empty()) {
    int scene = m_.defaultScene >= 0 ? m_.defaultScene : 0;
    if (size_t(scene) >= m_.scenes.size()) b_.fail(ErrorCode::kMalformed, "default scene " + std::to_string(scene) + " does not exist");
    roots = m_.scenes[size_t(scene)].nodes;
  } else {
    std::vector<uint8_t> child(m_.nodes.size(), 0);
    for (const tg::Node& n : m_.nodes)
      for (int c : n.children)
        if (c >= 0 && size_t(c) < child.size()) child[size_t(c)] = 1;
    for (size_t i = 0; i < m_.nodes.size(); ++i)
      if (!child[i]) roots.push_back(int(i));
  }

  // Depth-first in document order with an explicit stack; glTF node graphs are forests,
  // so a node reached twice is an error (and a cycle could not otherwise terminate).
  std::vector<uint8_t> visited(m_.nodes.size(), 0);
  std::vector<std::pair<int, glm::dmat4>> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, glm::dmat4(1.0));
  while (!stack.empty()) {
    auto [index, parent] = stack.back();
    stack.pop_back();
    if (index < 0 || size_t(index) >= m_.nodes.size())
      b_.fail(ErrorCode::kMalformed, "node " + std::to_string(index) + " does not exist (" + std::to_string(m_.nodes.size()) + " nodes)");
    if (visited[size_t(index)]) b_.fail(ErrorCode::kMalformed, "node " + std::to_string(index) + " is reached twice (node graph is not a forest)");
    visited[size_t(index)] = 1;
    const tg::Node& node = m_.nodes[size_t(index)];
    glm::dmat4 world = parent * local_matrix(node, size_t(index), b_);
    if (node.mesh >= 0) emit_mesh(node.mesh, world);
    for (auto c = node.children.rbegin(); c != node.children.rend(); ++c) stack.emplace_back(*c, world);
  }
}

}  // namespace

void read_gltf(const std::vector<uint8_t>& bytes, bool binary, MeshBuilder& b) {
  if (bytes.size() > 0xffffffffu) b.fail(ErrorCode::kUnsupported, "glTF files of 4 GiB or more are not supported");
  size_t length = binary ? check_glb(bytes, b) : bytes.size();
  tg::TinyGLTF loader;
  loader.SetImageLoader(keep_image_bytes, nullptr);
  tg::Model model;
  std::string err, warn;
  std::string base_dir = directory_of(b.file());
  bool ok = false;
  try {
    ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), unsigned(length), base_dir)
                : loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes.data()), unsigned(length), base_dir);
  } catch (const std::exception& e) {
    b.fail(ErrorCode::kMalformed, std::string("glTF: ") + e.what());
  }
  if (!ok) {
    std::string line = first_line(err);
    b.fail(line.find("not found") != std::string::npos ? ErrorCode::kIo : ErrorCode::kMalformed, "glTF: " + line);
  }
  for (size_t s = 0, e; s < warn.size(); s = e + 1) {
    e = warn.find('\n', s);
    if (e == std::string::npos) e = warn.size();
    if (e > s) b.warn("glTF: " + warn.substr(s, e - s));
  }
  Reader(model, b).run();
}

}  // namespace semisimp::detail
