// Reading and writing .lodh files: converts the authoring library's Mesh and Hierarchy
// to and from format::Asset (the container's flat arrays, docs/format.md) and goes
// through the format library's encoder and validating decoder. The conversion is a
// relabelling of the same arrays (strong ids to plain uint32_t, the build order included),
// never a reinterpretation; the only derived field, faces_removed, is recomputed from
// face_death on read.
#include <algorithm>
#include <cctype>
#include <cstring>

#include "semisimp/authoring.h"
#include "semisimp/format.h"

#include "hierarchy_renumber.h"

namespace semisimp {

namespace {

template <class IdT>
std::vector<uint32_t> to_u32(const std::vector<IdT>& ids) {
  std::vector<uint32_t> out(ids.size());
  for (size_t i = 0; i < ids.size(); ++i) out[i] = ids[i].value;
  return out;
}

template <class IdT>
std::vector<IdT> from_u32(const std::vector<uint32_t>& ids) {
  std::vector<IdT> out(ids.size());
  for (size_t i = 0; i < ids.size(); ++i) out[i] = IdT(ids[i]);
  return out;
}

// Material and format::Material have the same fields: one copy for both directions.
template <class To, class From>
To copy_material(const From& m) {
  To f;
  f.name = m.name;
  std::memcpy(f.base_color, m.base_color, sizeof f.base_color);
  f.metallic = m.metallic;
  f.roughness = m.roughness;
  f.double_sided = m.double_sided;
  f.texture_uri = m.texture_uri;
  f.texture_data = m.texture_data;
  f.texture_mime = m.texture_mime;
  f.texture_texcoord = m.texture_texcoord;
  return f;
}
format::Material to_format(const Material& m) { return copy_material<format::Material>(m); }
Material from_format(const format::Material& f) { return copy_material<Material>(f); }

// Splits hierarchy wedge attributes [begin, end) into a format attribute block.
format::WedgeAttributes slice_attributes(const Hierarchy& h, size_t begin, size_t end) {
  format::WedgeAttributes a;
  auto cut = [&](const auto& src, size_t k, auto& dst) {
    if (!src.empty()) dst.assign(src.begin() + ptrdiff_t(begin * k), src.begin() + ptrdiff_t(end * k));
  };
  cut(h.normals, 3, a.normals);
  cut(h.uv0, 2, a.uv0);
  cut(h.uv1, 2, a.uv1);
  cut(h.colors, 4, a.colors);
  cut(h.joints, 4, a.joints);
  cut(h.weights, 4, a.weights);
  return a;
}

void append_attributes(const format::WedgeAttributes& a, Hierarchy& h) {
  h.normals.insert(h.normals.end(), a.normals.begin(), a.normals.end());
  h.uv0.insert(h.uv0.end(), a.uv0.begin(), a.uv0.end());
  h.uv1.insert(h.uv1.end(), a.uv1.begin(), a.uv1.end());
  h.colors.insert(h.colors.end(), a.colors.begin(), a.colors.end());
  h.joints.insert(h.joints.end(), a.joints.begin(), a.joints.end());
  h.weights.insert(h.weights.end(), a.weights.begin(), a.weights.end());
}

format::Asset to_asset(const Mesh& mesh, const Hierarchy& h, const LodhWriteOptions& options) {
  format::Asset asset;
  format::Mesh& m = asset.mesh;
  m.positions = mesh.positions;
  m.attributes = mesh.attributes;
  m.wedge_vertex = to_u32(mesh.wedge_vertex);
  m.wedges.normals = mesh.normals;
  m.wedges.uv0 = mesh.uv0;
  m.wedges.uv1 = mesh.uv1;
  m.wedges.colors = mesh.colors;
  m.wedges.joints = mesh.joints;
  m.wedges.weights = mesh.weights;
  m.corners = to_u32(mesh.corners);
  m.face_material = to_u32(mesh.face_material);
  for (const Material& mat : mesh.materials) m.materials.push_back(to_format(mat));

  format::Hierarchy& f = asset.hierarchy;
  f.leaf_count = h.leaf_count;
  f.node_count = h.node_count();
  f.children = to_u32(h.children);
  f.parent = to_u32(h.parent);
  f.positions = h.position;
  f.error_bound = h.error_bound;
  f.qslim_error = h.qslim_error;
  f.spheres = h.sphere;
  f.cones = h.cone;
  if (options.store_quadrics) f.quadrics = h.quadric;
  f.wedge_node = to_u32(h.wedge_node);
  f.wedge_parent = to_u32(h.wedge_parent);
  f.interior_wedges = slice_attributes(h, h.leaf_wedge_count, h.wedge_count());
  f.face_death = to_u32(h.face_death);
  f.order = to_u32(h.order);
  f.build_order = to_u32(h.build_order);

  asset.journal = options.journal_json;
  asset.metadata.source_name = mesh.source_path;
  asset.metadata.build_options = options.build_options_json;
  asset.metadata.tool_version = "semisimp 0.1.0";
  return asset;
}

// A file written with renumbering (format 2.0 streaming ids) numbers interior nodes coarse
// end first; the authoring Hierarchy numbers them children first (a parent's id above its
// children's, wedges likewise). Renumbers interior nodes by their place in the order list
// (a valid order puts children first) and interior wedges by their new node, keeping
// everything else. Leaves and leaf wedges are the mesh's and keep their ids.
void renumber_children_first(Hierarchy& h) {
  const uint32_t L = h.leaf_count, N = h.node_count(), LW = h.leaf_wedge_count, W = h.wedge_count();
  if (h.order.size() != size_t(N - L)) return;  // let check_hierarchy name the problem
  bool ok = true;
  for (uint32_t n = L; n < N && ok; ++n)
    for (int k = 0; k < 2; ++k) ok = ok && h.children[2 * size_t(n) + k].value < n;
  for (uint32_t w = 0; w < W && ok; ++w) ok = !h.wedge_parent[w].valid() || h.wedge_parent[w].value > w;
  if (ok) return;
  std::vector<uint32_t> nid(N);
  for (uint32_t n = 0; n < L; ++n) nid[n] = n;
  std::vector<uint8_t> seen(N, 0);
  for (uint32_t i = 0; i < h.order.size(); ++i) {
    uint32_t n = h.order[i].value;
    if (n < L || n >= N || seen[n]) return;  // not an order list: check_hierarchy reports it
    seen[n] = 1;
    nid[n] = L + i;
  }
  // Interior wedges by (new node, old id).
  std::vector<uint32_t> ws(W - LW);
  for (uint32_t i = 0; i < ws.size(); ++i) ws[i] = LW + i;
  std::stable_sort(ws.begin(), ws.end(), [&](uint32_t a, uint32_t b) {
    return nid[h.wedge_node[a].value] < nid[h.wedge_node[b].value];
  });
  std::vector<uint32_t> wid(W);
  for (uint32_t w = 0; w < LW; ++w) wid[w] = w;
  for (uint32_t i = 0; i < ws.size(); ++i) wid[ws[i]] = LW + i;
  detail::permute_hierarchy(h, nid, wid, {});
}

}  // namespace

void make_lodh_asset(const Mesh& mesh, const Hierarchy& hierarchy, const LodhWriteOptions& options,
                     format::Asset* out) {
  *out = to_asset(mesh, hierarchy, options);
}

bool is_lodh_path(const std::string& path) {
  if (path.size() < 5) return false;
  std::string ext = path.substr(path.size() - 5);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext == ".lodh";
}

void write_lodh(const std::string& path, const Mesh& mesh, const Hierarchy& hierarchy,
                const LodhWriteOptions& options) {
  if (hierarchy.leaf_count != mesh.vertex_count() || hierarchy.face_count != mesh.face_count() ||
      hierarchy.leaf_wedge_count != mesh.wedge_count())
    throw Error(ErrorCode::kInvalidData, path + ": the hierarchy was not built from this mesh");
  format::Asset asset = to_asset(mesh, hierarchy, options);
  format::EncodeOptions eo;
  eo.layout = options.flat ? format::Layout::kFlat : format::Layout::kPacked;
  eo.quantize = !options.flat && !options.exact;
  eo.position_bits = options.position_bits;
  eo.renumber = options.renumber;
  eo.compact = options.compact;
  eo.scalar_mantissa_bits = options.error_mantissa_bits;
  std::vector<uint8_t> bytes;
  format::Status st = format::encode(asset, eo, &bytes);
  if (!st.ok()) {
    ErrorCode code = st.code() == format::StatusCode::kInvalidArgument &&
                             (st.message().find("bits") != std::string::npos || st.message().find("journal") != std::string::npos)
                         ? ErrorCode::kInvalidArgument
                         : ErrorCode::kInvalidData;
    throw Error(code, path + ": cannot encode: " + st.message());
  }
  write_file_atomic(path, bytes.data(), bytes.size());
}

void read_lodh(const std::string& path, Mesh& mesh, Hierarchy& h, std::string* journal_json) {
  std::vector<uint8_t> bytes = read_file(path);
  format::StatusOr<format::Asset> decoded = format::decode(bytes.data(), bytes.size());
  if (!decoded.ok()) {
    const format::Status& st = decoded.status();
    ErrorCode code = st.code() == format::StatusCode::kUnsupportedVersion ? ErrorCode::kUnsupported
                     : st.code() == format::StatusCode::kInvalidData      ? ErrorCode::kInvalidData
                                                                          : ErrorCode::kMalformed;
    throw Error(code, path + ": " + st.message());
  }
  format::Asset asset = std::move(decoded).value();

  mesh = Mesh{};
  const format::Mesh& m = asset.mesh;
  mesh.positions = m.positions;
  mesh.attributes = m.attributes;
  mesh.wedge_vertex = from_u32<VertexId>(m.wedge_vertex);
  mesh.normals = m.wedges.normals;
  mesh.uv0 = m.wedges.uv0;
  mesh.uv1 = m.wedges.uv1;
  mesh.colors = m.wedges.colors;
  mesh.joints = m.wedges.joints;
  mesh.weights = m.wedges.weights;
  mesh.corners = from_u32<WedgeId>(m.corners);
  mesh.face_material = from_u32<MaterialId>(m.face_material);
  for (const format::Material& mat : m.materials) mesh.materials.push_back(from_format(mat));
  mesh.source_path = path;

  const format::Hierarchy& f = asset.hierarchy;
  h = Hierarchy{};
  h.leaf_count = f.leaf_count;
  h.leaf_wedge_count = mesh.wedge_count();
  h.face_count = mesh.face_count();
  h.attributes = mesh.attributes;
  h.children = from_u32<NodeId>(f.children);
  h.parent = from_u32<NodeId>(f.parent);
  h.position = f.positions;
  h.quadric = f.quadrics;
  h.qslim_error = f.qslim_error;
  h.error_bound = f.error_bound;
  h.sphere = f.spheres;
  h.cone = f.cones;
  h.face_death = from_u32<NodeId>(f.face_death);
  h.wedge_node = from_u32<NodeId>(f.wedge_node);
  h.wedge_parent = from_u32<WedgeId>(f.wedge_parent);
  // Leaf wedge attributes are the mesh's; interior ones follow.
  h.normals = mesh.normals;
  h.uv0 = mesh.uv0;
  h.uv1 = mesh.uv1;
  h.colors = mesh.colors;
  h.joints = mesh.joints;
  h.weights = mesh.weights;
  append_attributes(f.interior_wedges, h);
  h.order = from_u32<NodeId>(f.order);
  h.build_order = from_u32<NodeId>(f.build_order);
  renumber_children_first(h);  // maps the build order too (permute_hierarchy)
  h.faces_removed.assign(h.node_count(), 0);
  for (NodeId d : h.face_death)
    if (d.valid()) ++h.faces_removed[d.value];

  std::string problem = check_hierarchy(h);
  if (problem.empty()) problem = check_build_order(h);
  if (!problem.empty()) throw Error(ErrorCode::kInvalidData, path + ": " + problem);
  if (journal_json) *journal_json = asset.journal;
}

}  // namespace semisimp
