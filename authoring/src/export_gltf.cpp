// glTF 2.0 export (Khronos glTF 2.0 specification; MSFT_lod vendor extension for LOD
// chains), built as a tinygltf::Model, serialized in memory and written atomically.
//
// Layout: one glTF mesh per Mesh, one triangle primitive (mode 4) per material that has
// faces. Each primitive carries only the wedges its faces use, re-indexed in increasing
// wedge order, so no vertex data is unused. Attributes: POSITION (with the exact min/max
// the specification requires), NORMAL, TEXCOORD_0/1, COLOR_0 (float vec4),
// JOINTS_0 (uint16 vec4) + WEIGHTS_0 (float vec4, only when both are present). Indices are
// uint16 when the primitive has at most 65535 vertices (65535 itself is the restart value),
// else uint32. Every accessor has its own tightly packed, 4-byte aligned buffer view, so
// no byteStride is needed.
//
// Where the data model and glTF disagree, the writer repairs values only as far as the
// validator demands, keeping bit-exact values whenever they are already legal:
//  * normals not of unit length are renormalized; zero or non-finite ones become +Z;
//  * weights: negative ones become 0, a joint repeated with non-zero weight is merged into
//    its first slot, zero-weight slots get joint 0, and the sum is renormalized to 1 when
//    it is off by more than the validator's tolerance (2e-7 per non-zero weight, float
//    accumulation); all-zero weights become (1,0,0,0);
//  * glTF puts the UV origin at the top-left, the Mesh (like OBJ and PLY) at the
//    bottom-left: v is written as 1 - v;
//  * a textured material on a primitive without the UV set it samples gets a zero UV set,
//    since the texture must not be dropped and the validator rejects the binding otherwise.
//
// Containers: .glb holds one binary buffer (images embedded as buffer views). .gltf writes
// the buffer to NAME.bin beside it, or as a data URI when ExportOptions::embed_textures is
// set. Texture files are referenced by a URI relative to the output, or embedded (GLB
// buffer view, or data URI in .gltf) when embed_textures is set or no relative path
// exists; URLs are always referenced as given. Embedded texture bytes stay embedded, except
// in a .gltf without embed_textures, which gets them as NAME_texM.png/jpg. Only PNG and
// JPEG (recognized by their bytes) can be embedded: glTF core knows no other image type.
//
// export_lod_chain writes several Meshes as the MSFT_lod chain: node 0 (the only scene
// node) holds lods[0] and `extensions.MSFT_lod.ids` lists the nodes of lods[1..];
// `extras.MSFT_screencoverage` holds one decreasing threshold per LOD (a single LOD gets
// the extras but no extension). All LODs share the material and texture list of lods[0].
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include "export_internal.h"

namespace semisimp {

namespace {

using export_detail::OutputFile;
using export_detail::TextureSource;

enum class Container { kGlb, kGltfEmbedded, kGltfSeparate };

std::string base64(const uint8_t* p, size_t n) {
  static const char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  for (size_t i = 0; i < n; i += 3) {
    uint32_t b = uint32_t(p[i]) << 16;
    if (i + 1 < n) b |= uint32_t(p[i + 1]) << 8;
    if (i + 2 < n) b |= p[i + 2];
    out += kDigits[(b >> 18) & 63];
    out += kDigits[(b >> 12) & 63];
    out += i + 1 < n ? kDigits[(b >> 6) & 63] : '=';
    out += i + 2 < n ? kDigits[b & 63] : '=';
  }
  return out;
}

// The validator accepts |length - 1| up to 0.00674; anything clearly off is renormalized,
// anything already unit keeps its bits.
void fix_normal(float n[3]) {
  double len = std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]);
  if (!(len > 1e-30) || !std::isfinite(len)) {
    n[0] = 0, n[1] = 0, n[2] = 1;
  } else if (std::abs(len - 1.0) > 1e-5) {
    for (int k = 0; k < 3; ++k) n[k] = float(n[k] / len);
  }
}

// The validator's test, reproduced: a float32 running sum of the non-zero weights, within
// 2e-7 per non-zero weight of 1.
bool weights_normalized(const float w[4]) {
  float sum = 0;
  int nonzero = 0;
  for (int k = 0; k < 4; ++k)
    if (w[k] != 0) sum += w[k], ++nonzero;
  return std::abs(double(sum) - 1.0) <= 2e-7 * nonzero;
}

void fix_skin(uint16_t j[4], float w[4]) {
  for (int k = 0; k < 4; ++k)
    if (!(w[k] > 0)) w[k] = 0;
  for (int k = 1; k < 4; ++k)
    for (int i = 0; i < k; ++i)
      if (w[k] != 0 && w[i] != 0 && j[i] == j[k]) w[i] += w[k], w[k] = 0;
  if (w[0] == 0 && w[1] == 0 && w[2] == 0 && w[3] == 0) w[0] = 1;
  for (int k = 0; k < 4; ++k)
    if (w[k] == 0) j[k] = 0;
  if (weights_normalized(w)) return;
  double sum = double(w[0]) + w[1] + w[2] + w[3];
  for (int k = 0; k < 4; ++k) w[k] = float(w[k] / sum);
  if (weights_normalized(w)) return;
  // Rounding still leaves the float sum off: give the largest weight the remainder.
  int big = int(std::max_element(w, w + 4) - w);
  float rest = 0;
  for (int k = 0; k < 4; ++k)
    if (k != big) rest += w[k];
  w[big] = 1.0f - rest;
}

class GltfWriter {
 public:
  GltfWriter(const std::string& path, const ExportOptions& options) : path_(path), options_(options) {
    const bool glb = export_detail::lower_extension(path) == ".glb";
    container_ = glb ? Container::kGlb : options.embed_textures ? Container::kGltfEmbedded : Container::kGltfSeparate;
    model_.asset.version = "2.0";
    model_.asset.generator = "semisimp";
  }

  // Materials, textures and images of `mesh` (glTF material i = Mesh material i).
  void add_materials(const Mesh& mesh) {
    material_count_ = uint32_t(mesh.materials.size());
    texcoord_.assign(mesh.materials.size(), -1);
    for (uint32_t m = 0; m < mesh.materials.size(); ++m) {
      const Material& src = mesh.materials[m];
      tinygltf::Material mat;
      mat.name = src.name;
      mat.pbrMetallicRoughness.baseColorFactor.assign(src.base_color, src.base_color + 4);
      mat.pbrMetallicRoughness.metallicFactor = src.metallic;
      mat.pbrMetallicRoughness.roughnessFactor = src.roughness;
      mat.doubleSided = src.double_sided;
      if (src.base_color[3] < 1.0f) mat.alphaMode = "BLEND";
      int image = add_image(mesh, m);
      if (image >= 0) {
        tinygltf::Texture tex;
        tex.source = image;
        model_.textures.push_back(tex);
        // Sample a set the mesh has when the requested one is missing.
        int tc = src.texture_texcoord == 1 && (mesh.attributes & kAttrUV1) ? 1 : 0;
        mat.pbrMetallicRoughness.baseColorTexture.index = int(model_.textures.size()) - 1;
        mat.pbrMetallicRoughness.baseColorTexture.texCoord = tc;
        texcoord_[m] = tc;
      }
      model_.materials.push_back(std::move(mat));
    }
  }

  // One glTF mesh for `mesh` (whose face materials index the list given to add_materials).
  int add_mesh(const Mesh& mesh, const std::string& name) {
    const uint32_t nm = material_count_;
    tinygltf::Mesh out;
    out.name = name;
    // Faces by material, keeping their order (counting sort).
    std::vector<uint32_t> start(nm + 1, 0), order(mesh.face_count());
    for (MaterialId m : mesh.face_material) ++start[m.value + 1];
    for (uint32_t m = 1; m <= nm; ++m) start[m] += start[m - 1];
    {
      std::vector<uint32_t> next(start.begin(), start.end() - 1);
      for (uint32_t f = 0; f < mesh.face_count(); ++f) order[next[mesh.face_material[f].value]++] = f;
    }
    std::vector<uint32_t> local(mesh.wedge_count(), ~0u);
    for (uint32_t m = 0; m < nm; ++m) {
      if (start[m] == start[m + 1]) continue;
      std::vector<uint32_t> wedges;
      for (uint32_t i = start[m]; i < start[m + 1]; ++i)
        for (int k = 0; k < 3; ++k) {
          uint32_t w = mesh.corners[3 * order[i] + k].value;
          if (local[w] == ~0u) local[w] = 0, wedges.push_back(w);
        }
      std::sort(wedges.begin(), wedges.end());
      for (uint32_t i = 0; i < wedges.size(); ++i) local[wedges[i]] = i;
      std::vector<uint32_t> indices;
      indices.reserve(3 * size_t(start[m + 1] - start[m]));
      for (uint32_t i = start[m]; i < start[m + 1]; ++i)
        for (int k = 0; k < 3; ++k) indices.push_back(local[mesh.corners[3 * order[i] + k].value]);
      out.primitives.push_back(make_primitive(mesh, m, wedges, indices));
      for (uint32_t w : wedges) local[w] = ~0u;
    }
    model_.meshes.push_back(std::move(out));
    return int(model_.meshes.size()) - 1;
  }

  int add_node(int mesh, const std::string& name) {
    tinygltf::Node node;
    node.mesh = mesh;
    node.name = name;
    model_.nodes.push_back(std::move(node));
    return int(model_.nodes.size()) - 1;
  }
  tinygltf::Model& model() { return model_; }

  // Serializes the model and writes the output (with any sidecars) atomically.
  void write() {
    while (bin_.size() % 4) bin_.push_back(0);
    const std::string bin_name = export_detail::file_stem(path_) + ".bin";
    tinygltf::Buffer buffer;
    if (container_ != Container::kGltfSeparate) buffer.data = bin_;
    model_.buffers.push_back(std::move(buffer));

    tinygltf::TinyGLTF writer;
    // Images already carry their final uri or buffer view: no re-encoding, no files.
    writer.SetImageWriter(nullptr, nullptr);
    std::ostringstream os;
    if (!writer.WriteGltfSceneToStream(&model_, os, true, container_ == Container::kGlb))
      throw Error(ErrorCode::kIo, path_ + ": glTF serialization failed");
    std::string text = os.str();
    if (container_ == Container::kGltfSeparate) {
      // tinygltf streams always inline buffers; point the buffer at the sidecar instead.
      nlohmann::json j = nlohmann::json::parse(text);
      j["buffers"][0] = {{"byteLength", bin_.size()}, {"uri", export_detail::uri_encode(bin_name)}};
      text = j.dump(2) + "\n";
      sidecars_.push_back({export_detail::sibling_path(path_, bin_name), std::move(bin_)});
    }
    std::vector<OutputFile> files = std::move(sidecars_);
    files.push_back({path_, std::vector<uint8_t>(text.begin(), text.end())});
    export_detail::write_outputs(files);
  }

 private:
  int add_view(const void* data, size_t size, int target) {
    while (bin_.size() % 4) bin_.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = bin_.size();
    view.byteLength = size;
    view.target = target;
    const uint8_t* p = static_cast<const uint8_t*>(data);
    bin_.insert(bin_.end(), p, p + size);
    model_.bufferViews.push_back(view);
    return int(model_.bufferViews.size()) - 1;
  }

  template <class T>
  int add_accessor(const std::vector<T>& values, int component, int type, int per, int target,
                   bool with_bounds = false) {
    tinygltf::Accessor acc;
    acc.bufferView = add_view(values.data(), values.size() * sizeof(T), target);
    acc.componentType = component;
    acc.type = type;
    acc.count = values.size() / size_t(per);
    if (with_bounds) {
      acc.minValues.assign(size_t(per), std::numeric_limits<double>::infinity());
      acc.maxValues.assign(size_t(per), -std::numeric_limits<double>::infinity());
      for (size_t i = 0; i < values.size(); ++i) {
        double& lo = acc.minValues[i % size_t(per)];
        double& hi = acc.maxValues[i % size_t(per)];
        lo = std::min(lo, double(values[i]));
        hi = std::max(hi, double(values[i]));
      }
    }
    model_.accessors.push_back(std::move(acc));
    return int(model_.accessors.size()) - 1;
  }

  tinygltf::Primitive make_primitive(const Mesh& mesh, uint32_t material, const std::vector<uint32_t>& wedges,
                                     const std::vector<uint32_t>& indices) {
    const size_t n = wedges.size();
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.material = int(material);
    constexpr int kFloat = TINYGLTF_COMPONENT_TYPE_FLOAT;
    constexpr int kArray = TINYGLTF_TARGET_ARRAY_BUFFER;

    std::vector<float> pos(3 * n);
    for (size_t i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) pos[3 * i + k] = mesh.positions[3 * mesh.wedge_vertex[wedges[i]].value + k];
    prim.attributes["POSITION"] = add_accessor(pos, kFloat, TINYGLTF_TYPE_VEC3, 3, kArray, true);

    const bool attrs = options_.write_attributes;
    if (attrs && (mesh.attributes & kAttrNormal)) {
      std::vector<float> nrm(3 * n);
      for (size_t i = 0; i < n; ++i) {
        std::copy_n(&mesh.normals[3 * size_t(wedges[i])], 3, &nrm[3 * i]);
        fix_normal(&nrm[3 * i]);
      }
      prim.attributes["NORMAL"] = add_accessor(nrm, kFloat, TINYGLTF_TYPE_VEC3, 3, kArray);
    }
    const int needs_tc = texcoord_[material];
    for (int set = 0; set < 2; ++set) {
      const bool has = attrs && (mesh.attributes & (set == 0 ? kAttrUV0 : kAttrUV1));
      if (!has && needs_tc != set) continue;
      const std::vector<float>& src = set == 0 ? mesh.uv0 : mesh.uv1;
      std::vector<float> uv(2 * n, 0.0f);
      if (has)
        for (size_t i = 0; i < n; ++i) {
          uv[2 * i] = src[2 * size_t(wedges[i])];
          uv[2 * i + 1] = 1.0f - src[2 * size_t(wedges[i]) + 1];
        }
      prim.attributes[set == 0 ? "TEXCOORD_0" : "TEXCOORD_1"] = add_accessor(uv, kFloat, TINYGLTF_TYPE_VEC2, 2, kArray);
    }
    if (attrs && (mesh.attributes & kAttrColor)) {
      std::vector<float> col(4 * n);
      for (size_t i = 0; i < n; ++i) std::copy_n(&mesh.colors[4 * size_t(wedges[i])], 4, &col[4 * i]);
      prim.attributes["COLOR_0"] = add_accessor(col, kFloat, TINYGLTF_TYPE_VEC4, 4, kArray);
    }
    if (attrs && (mesh.attributes & kAttrJoints) && (mesh.attributes & kAttrWeights)) {
      std::vector<uint16_t> jnt(4 * n);
      std::vector<float> wgt(4 * n);
      for (size_t i = 0; i < n; ++i) {
        std::copy_n(&mesh.joints[4 * size_t(wedges[i])], 4, &jnt[4 * i]);
        std::copy_n(&mesh.weights[4 * size_t(wedges[i])], 4, &wgt[4 * i]);
        fix_skin(&jnt[4 * i], &wgt[4 * i]);
      }
      prim.attributes["JOINTS_0"] =
          add_accessor(jnt, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC4, 4, kArray);
      prim.attributes["WEIGHTS_0"] = add_accessor(wgt, kFloat, TINYGLTF_TYPE_VEC4, 4, kArray);
    }

    constexpr int kElements = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
    if (n <= 65535) {
      std::vector<uint16_t> idx(indices.begin(), indices.end());
      prim.indices = add_accessor(idx, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR, 1, kElements);
    } else {
      prim.indices = add_accessor(indices, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, 1, kElements);
    }
    return prim;
  }

  // The image of material m's texture, or -1 when it has none. Images are shared between
  // materials that name the same file.
  int add_image(const Mesh& mesh, uint32_t m) {
    using Kind = TextureSource::Kind;
    TextureSource t = export_detail::resolve_texture(mesh, m, path_);
    if (t.kind == Kind::kNone) return -1;
    if (t.kind == Kind::kFile) {
      auto it = file_images_.find(t.file);
      if (it != file_images_.end()) return it->second;
    }
    const std::string what = path_ + ": the texture of material '" + mesh.materials[m].name + "'";
    // A file is referenced unless embedding is asked for or no relative path reaches it;
    // a URL is always referenced. Embedded bytes stay embedded.
    const bool embed =
        t.kind == Kind::kData || (!t.verbatim && (options_.embed_textures || t.relative.empty()));
    std::vector<uint8_t> file_bytes;
    const std::vector<uint8_t>* bytes = t.data;
    if (t.kind == Kind::kFile && embed) {
      try {
        file_bytes = read_file(t.file);
      } catch (const Error& e) {
        throw Error(ErrorCode::kIo, what + " cannot be embedded: " + e.what());
      }
      bytes = &file_bytes;
      t.mime = export_detail::sniff_image_mime(file_bytes);
    }

    tinygltf::Image image;
    image.name = mesh.materials[m].name;
    if (!embed) {
      image.uri = t.verbatim ? t.relative : export_detail::uri_encode(t.relative);
    } else if (container_ == Container::kGltfSeparate && t.kind == Kind::kData) {
      // A .gltf that references files gets its embedded textures as image files too.
      std::string name = export_detail::embedded_texture_name(path_, m, export_detail::image_extension(t.mime, *bytes));
      sidecars_.push_back({export_detail::sibling_path(path_, name), *bytes});
      image.uri = export_detail::uri_encode(name);
    } else {
      if (t.mime != "image/png" && t.mime != "image/jpeg")
        throw Error(ErrorCode::kUnsupported, what + " is " + (t.mime.empty() ? "of an unknown format" : t.mime) +
                                                 "; glTF embeds only PNG and JPEG images");
      if (container_ == Container::kGlb) {
        image.bufferView = add_view(bytes->data(), bytes->size(), 0);
        image.mimeType = t.mime;
      } else {
        image.uri = "data:" + t.mime + ";base64," + base64(bytes->data(), bytes->size());
      }
    }
    model_.images.push_back(std::move(image));
    int index = int(model_.images.size()) - 1;
    if (t.kind == Kind::kFile) file_images_[t.file] = index;
    return index;
  }

  std::string path_;
  ExportOptions options_;
  Container container_;
  tinygltf::Model model_;
  std::vector<uint8_t> bin_;
  std::vector<OutputFile> sidecars_;
  uint32_t material_count_ = 0;
  std::vector<int> texcoord_;  ///< per material: the UV set its texture samples, -1 if none
  std::map<std::string, int> file_images_;
};

}  // namespace

namespace export_detail {

void export_gltf(const Mesh& mesh, const std::string& path, const ExportOptions& options) {
  check_exportable(mesh, path);
  GltfWriter w(path, options);
  w.add_materials(mesh);
  int node = w.add_node(w.add_mesh(mesh, file_stem(path)), file_stem(path));
  tinygltf::Scene scene;
  scene.nodes.push_back(node);
  w.model().scenes.push_back(scene);
  w.model().defaultScene = 0;
  w.write();
}

}  // namespace export_detail

void export_lod_chain(const std::vector<Mesh>& lods, const std::vector<float>& screen_coverage,
                      const std::string& path, const ExportOptions& options) {
  const std::string ext = export_detail::lower_extension(path);
  if (ext != ".gltf" && ext != ".glb")
    throw Error(ErrorCode::kUnsupported,
                path + ": unsupported LOD chain format '" + ext + "' (expected .gltf or .glb)");
  if (lods.empty()) throw Error(ErrorCode::kInvalidArgument, "lods: the LOD chain is empty");
  if (screen_coverage.size() != lods.size())
    throw Error(ErrorCode::kInvalidArgument, "screen_coverage: " + std::to_string(screen_coverage.size()) +
                                                 " values for " + std::to_string(lods.size()) + " LODs");
  for (size_t i = 0; i < screen_coverage.size(); ++i) {
    float c = screen_coverage[i];
    if (!std::isfinite(c) || c < 0 || (i > 0 && !(c < screen_coverage[i - 1])))
      throw Error(ErrorCode::kInvalidArgument, "screen_coverage[" + std::to_string(i) +
                                                   "]: thresholds must be finite, >= 0 and strictly decreasing");
  }
  for (size_t i = 0; i < lods.size(); ++i) {
    export_detail::check_exportable(lods[i], path + " (lods[" + std::to_string(i) + "])");
    if (lods[i].materials.size() != lods[0].materials.size())
      throw Error(ErrorCode::kInvalidArgument, "lods[" + std::to_string(i) + "]: has " +
                                                   std::to_string(lods[i].materials.size()) + " materials, lods[0] has " +
                                                   std::to_string(lods[0].materials.size()) +
                                                   " (the chain shares one material list)");
  }

  GltfWriter w(path, options);
  w.add_materials(lods[0]);
  tinygltf::Value::Array ids, coverage;
  for (size_t i = 0; i < lods.size(); ++i) {
    std::string name = "LOD" + std::to_string(i);
    int node = w.add_node(w.add_mesh(lods[i], name), name);
    if (i > 0) ids.push_back(tinygltf::Value(node));
    coverage.push_back(tinygltf::Value(double(screen_coverage[i])));
  }
  tinygltf::Node& top = w.model().nodes[0];
  // A single LOD is a plain mesh: MSFT_lod with no ids would be an empty extension.
  if (lods.size() > 1) {
    top.extensions["MSFT_lod"] = tinygltf::Value(tinygltf::Value::Object{{"ids", tinygltf::Value(std::move(ids))}});
    w.model().extensionsUsed.push_back("MSFT_lod");
  }
  top.extras = tinygltf::Value(tinygltf::Value::Object{{"MSFT_screencoverage", tinygltf::Value(std::move(coverage))}});
  tinygltf::Scene scene;
  scene.nodes.push_back(0);  // the other LOD nodes are reached through MSFT_lod only
  w.model().scenes.push_back(scene);
  w.model().defaultScene = 0;
  w.write();
}

}  // namespace semisimp
