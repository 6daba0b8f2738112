// Our method behind the same adapter shape as the peers: the full simplification hierarchy
// is built once with default BuildOptions (that build is what the throughput figure
// times: every collapse, to one root per component), and each face target is then the cut
// cut_for_face_budget chooses in it for at most that many faces — what `semisimp simplify
// MESH --faces N` writes. This file is the only place the harness touches the hierarchy API.
#include "bench_support.h"

namespace semisimp::bench {
namespace {

class Built final : public OursHierarchy {
 public:
  Built(Hierarchy h, const Mesh& source) : h_(std::move(h)), source_(source) {}
  Mesh extract(uint32_t target_faces) const override {
    return extract_cut(h_, source_, cut_for_face_budget(h_, target_faces));
  }

 private:
  Hierarchy h_;
  const Mesh& source_;  // the BenchMesh's mesh, cached for the whole process
};

}  // namespace

bool ours_available() { return true; }

std::unique_ptr<OursHierarchy> ours_build(const BenchMesh& input, CoreStats* stats) {
  CoreScope scope(stats);
  Hierarchy h = build_hierarchy(input.mesh);
  scope.finish();
  return std::make_unique<Built>(std::move(h), input.mesh);
}

}  // namespace semisimp::bench
