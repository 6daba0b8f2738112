// Opening a model and handing a hierarchy to the runtime. A mesh gets its hierarchy built
// with default options (as `semisimp build` does); a .lodh file brings its stored hierarchy,
// order list and journal. The runtime never reads authoring structures: the hierarchy is
// encoded as a flat .lodh in memory (exact floats, ids unchanged, so runtime node ids are
// the session's) and decoded by runtime::load_memory — the same path a shipped file takes.
#include <chrono>

#include "actions.h"
#include "semisimp/format.h"

namespace semisimp::editor {

Model load_model(const std::string& path) {
  Model m;
  m.path = path;
  if (is_lodh_path(path)) {
    read_lodh(path, m.mesh, m.hierarchy, &m.journal);
  } else {
    m.mesh = import_mesh(path);
    m.hierarchy = build_hierarchy(m.mesh);
    // The ids `semisimp build` writes (depth-first: faster runtime cuts); the builder's
    // order is kept in build_order, which automatic_order() and the journal's replay use.
    renumber_depth_first(m.mesh, m.hierarchy);
  }
  return m;
}

std::vector<uint8_t> encode_for_runtime(const Mesh& mesh, const Hierarchy& h) {
  LodhWriteOptions wo;
  wo.flat = true;
  format::Asset asset;
  make_lodh_asset(mesh, h, wo, &asset);
  format::EncodeOptions eo;
  eo.layout = format::Layout::kFlat;
  eo.quantize = false;
  std::vector<uint8_t> bytes;
  format::Status st = format::encode(asset, eo, &bytes);
  if (!st.ok()) throw Error(ErrorCode::kInvalidData, mesh.source_path + ": cannot encode for the runtime: " + st.message());
  return bytes;
}

RuntimeCut load_runtime_cut(const std::vector<uint8_t>& bytes, const std::string& name, uint32_t position) {
  RuntimeCut cut;
  rt::LoadOptions lo;
  lo.lod_position_tables = true;
  lo.verify_checksums = false;  // bytes made just now, never stored
  rt::Status rs = rt::load_memory(bytes.data(), bytes.size(), &cut.hierarchy, lo);
  if (!rs.ok()) throw Error(ErrorCode::kInvalidData, name + ": runtime load: " + rs.message());
  rs = rt::Instance::create(cut.hierarchy, &cut.instance);
  if (!rs.ok()) throw Error(ErrorCode::kInvalidData, name + ": runtime instance: " + rs.message());
  cut.instance->set_lod_position(position);
  (void)cut.instance->refresh();
  return cut;
}

RuntimeCut make_runtime_cut(const Mesh& mesh, const Hierarchy& h, uint32_t position) {
  const auto t0 = std::chrono::steady_clock::now();
  RuntimeCut cut = load_runtime_cut(encode_for_runtime(mesh, h), mesh.source_path, position);
  cut.build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return cut;
}

}  // namespace semisimp::editor
