// Peer 1: meshoptimizer's simplifier (Kapoulkine, libmeshoptimizer 0.18), quadric edge
// collapse on an index buffer, driven the way a user of the library would drive it:
// welded positions, no error limit (FLT_MAX; 0.18 measures error relative to the mesh
// extent), default options (borders may move, as ours and OpenMesh's may).
#include <cfloat>

#include <meshoptimizer.h>

#include "bench_support.h"

namespace semisimp::bench {

Mesh meshopt_simplify_to(const BenchMesh& input, uint32_t target_faces, CoreStats* stats) {
  CoreScope scope(stats);
  std::vector<uint32_t> out(input.indices.size());
  float result_error = 0;
  size_t n = meshopt_simplify(out.data(), input.indices.data(), input.indices.size(), input.mesh.positions.data(),
                              input.mesh.vertex_count(), 3 * sizeof(float), 3 * size_t(target_faces), FLT_MAX, 0,
                              &result_error);
  scope.finish();
  out.resize(n);
  return indexed_mesh(input.mesh.positions, out);
}

}  // namespace semisimp::bench
