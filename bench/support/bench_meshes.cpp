// The benchmark inputs: test models imported with semisimp::import_mesh, the generated
// million-triangle mesh, and the conversion to the flat arrays the peers take. Loaded
// lazily so that a filtered run only pays for the meshes it uses.
#include <map>
#include <memory>

#include "bench_support.h"

namespace semisimp::bench {

std::string data_path(const std::string& file) { return std::string(SEMISIMP_SOURCE_DIR) + "/tests/data/" + file; }

Mesh indexed_mesh(const std::vector<float>& positions, const std::vector<uint32_t>& indices) {
  Mesh m;
  m.positions = positions;
  m.wedge_vertex.resize(positions.size() / 3);
  for (uint32_t v = 0; v < m.wedge_vertex.size(); ++v) m.wedge_vertex[v] = VertexId(v);
  m.corners.resize(indices.size());
  for (size_t i = 0; i < indices.size(); ++i) m.corners[i] = WedgeId(indices[i]);
  m.face_material.assign(indices.size() / 3, MaterialId(0));
  m.materials.push_back(Material{});
  m.materials[0].name = "default";
  return m;
}

const BenchMesh& bench_mesh(const std::string& name) {
  static std::map<std::string, std::unique_ptr<BenchMesh>> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return *it->second;
  auto b = std::make_unique<BenchMesh>();
  b->name = name;
  if (name == "bunny-loop2")
    b->mesh = loop_subdivide(bench_mesh("stanford-bunny.obj").mesh, 2);
  else
    b->mesh = import_mesh(data_path(name));
  b->indices.resize(3 * size_t(b->mesh.face_count()));
  for (uint32_t f = 0; f < b->mesh.face_count(); ++f)
    for (uint32_t k = 0; k < 3; ++k) b->indices[3 * size_t(f) + k] = b->mesh.corner_vertex(FaceId(f), k).value;
  return *cache.emplace(name, std::move(b)).first->second;
}

}  // namespace semisimp::bench
