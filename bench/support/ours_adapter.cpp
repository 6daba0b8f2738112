// Our method behind the same adapter shape as the peers: the full simplification hierarchy
// is built once (that build is what the throughput figure times), and each face target is
// then a cut extracted at an LOD position. This file is the only place the harness touches
// the hierarchy API.
//
// The hierarchy builder is not yet part of authoring.h; until it is, ours_available() is
// false and the harness prints "n/a" rows for our method.
#include <stdexcept>

#include "bench_support.h"

namespace semisimp::bench {

bool ours_available() { return false; }

std::unique_ptr<OursHierarchy> ours_build(const BenchMesh&, double*) {
  throw std::logic_error("ours_build: the hierarchy builder is not in the library yet");
}

}  // namespace semisimp::bench
