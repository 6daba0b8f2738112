// The cluster-granular cut (runtime ClusterCut, issue 5 item 6(b)) on the fly-through of
// bench_runtime (both cuts first brought to frame 0's, untimed): per-frame select() cost, faces, steps, clusters changed and forced steps
// for clusters of 64, 256, 512 and 1024 leaves, beside Instance::select (the per-node cut) on the
// same cameras in the same process; table build time and bytes. Every 25th frame and the
// last, the cut is validated and the benchmark fails on any mismatch: each drawn index is
// the corner's cut wedge (its leaf wedge climbed while the parent wedge's node is applied),
// no drawn face faces against its original face, and every front node of a visible cluster
// projects to at most τ.
//
//   semisimp_bench_cluster_cut [--frames=N] [--benchmark_filter=...]
// Environment, for experiments: NOFOLD=1 turns SelectOptions::prevent_foldovers off (the
// validation then fails on turned faces), NOBACK=1 / NOFRUSTUM=1 the back-face / frustum culling.
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench_support.h"
#include "semisimp/runtime.h"

namespace rt = semisimp::runtime;
using namespace semisimp;
using namespace semisimp::bench;

namespace {

uint32_t g_frames = 300;  // --frames=N

double thread_cpu() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// The model: the mesh and hierarchy (depth-first ids, what `semisimp build` writes) in a
// temporary flat file, mapped per cluster size.
struct Model {
  Mesh mesh;
  Hierarchy h;
  std::unique_ptr<TempLodh> file;
  float center[3] = {0, 0, 0};
  float radius = 1;
};

const Model& model(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Model>> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return *it->second;
  auto m = std::make_unique<Model>();
  m->mesh = bench_mesh(name).mesh;
  m->h = build_hierarchy(m->mesh);
  renumber_depth_first(m->mesh, m->h, DepthFirstOptions{});
  LodhWriteOptions wo;
  wo.flat = true;
  m->file = std::make_unique<TempLodh>(m->mesh, m->h, "cluster", wo);
  fly_bounds(m->mesh, m->center, &m->radius);
  return *cache.emplace(name, std::move(m)).first->second;
}

struct Check {
  uint64_t wrong = 0, checked = 0, turned = 0, above_tau = 0;
  float worst = 0;
};

// The validation of the head comment, at one camera.
void validate(const Model& m, const rt::ClusterCut& cut, const rt::Instance& probe, const rt::Camera& cam,
              const rt::SelectOptions& opt, Check* out) {
  const auto applied = cut.applied();
  const auto idx = cut.indices();
  const auto ids = cut.face_ids();
  for (const rt::DrawRange& r : cut.draws())
    for (uint32_t e = r.first; e < r.first + r.count; ++e) {
      uint32_t w = m.mesh.corners[3 * size_t(ids[e / 3]) + e % 3].value;
      for (uint32_t up; (up = m.h.wedge_parent[w].value) != rt::kNone && applied[m.h.wedge_node[up].value];) w = up;
      ++out->checked;
      out->wrong += cut.vertex_wedges()[idx[e]] != w;
    }
  out->turned += cut.count_turned_faces();
  const auto clusters = cut.node_clusters();
  const auto culled = cut.culled();
  const uint32_t L = m.h.leaf_count, N = m.h.node_count();
  for (uint32_t n = L; n < N; ++n) {
    const uint32_t p = m.h.parent[n].value;
    if (!applied[n] || (p != rt::kNone && applied[p]) || culled[clusters[n]]) continue;
    const float e = probe.view_of(cam, rt::NodeId(n), opt).error_pixels;
    out->worst = std::max(out->worst, e);
    out->above_tau += e > opt.tau_pixels * (1 + 1e-5f);
  }
}

void bm_cluster_cut(benchmark::State& state, const std::string& mesh) {
  const Model& m = model(mesh);
  const uint32_t S = uint32_t(state.range(0));
  rt::LoadOptions lo;
  lo.cluster_max_leaves = S;
  std::shared_ptr<const rt::Hierarchy> plain, clustered;
  double t0 = thread_cpu();
  rt::Status st = rt::map_file(m.file->path, &plain);
  const double plain_s = thread_cpu() - t0;
  t0 = thread_cpu();
  if (st.ok()) st = rt::map_file(m.file->path, &clustered, lo);
  const double tables_s = thread_cpu() - t0 - plain_s;
  std::unique_ptr<rt::ClusterCut> cut;
  std::unique_ptr<rt::Instance> inst, probe;
  if (st.ok()) st = rt::ClusterCut::create(clustered, &cut);
  if (st.ok()) st = rt::Instance::create(plain, &inst);
  if (st.ok()) st = rt::Instance::create(plain, &probe);
  if (!st.ok()) {
    state.SkipWithError(st.message().c_str());
    return;
  }
  const double table_mb = double(clustered->memory_bytes() - plain->memory_bytes()) / 1e6;
  rt::SelectOptions opt;
  opt.prevent_foldovers = std::getenv("NOFOLD") == nullptr;
  opt.backface_cull = std::getenv("NOBACK") == nullptr;
  opt.frustum_cull = std::getenv("NOFRUSTUM") == nullptr;
  std::vector<double> per(g_frames), per_inst(g_frames);
  double tests = 0, faces = 0, steps = 0, changed = 0, forced = 0, culled = 0, inst_faces = 0, inst_changes = 0;
  Check check;
  // Both cuts are first brought to frame 0's (not timed), as bench_runtime does: the figures
  // are those of a running application, not of the first refinement from the roots.
  {
    const rt::Camera cam0 = fly_camera(m.center, m.radius, 0, g_frames);
    for (int k = 0; k < 4; ++k) {
      cut->select(cam0, opt);
      inst->select(cam0, opt);
    }
    cut->refresh();
    inst->refresh();
  }
  for (auto _ : state) {
    for (uint32_t i = 0; i < g_frames; ++i) {
      const rt::Camera cam = fly_camera(m.center, m.radius, i, g_frames);
      double a = thread_cpu();
      const rt::ClusterSelectStats cs = cut->select(cam, opt);
      cut->refresh();
      double b = thread_cpu();
      per[i] = 1e3 * (b - a);
      a = thread_cpu();
      const rt::SelectStats is = inst->select(cam, opt);
      inst->refresh();
      b = thread_cpu();
      per_inst[i] = 1e3 * (b - a);
      faces += cs.faces;
      steps += cs.refined_steps + cs.coarsened_steps;
      changed += cs.clusters_changed;
      forced += cs.forced_steps;
      tests += cs.fold_tests;
      culled += cs.clusters_culled;
      inst_faces += is.faces;
      inst_changes += is.splits + is.collapses;
      if (i % 25 == 0 || i + 1 == g_frames) validate(m, *cut, *probe, cam, opt, &check);
    }
    double total = 0;
    for (double x : per) total += x;
    state.SetIterationTime(total * 1e-3);
  }
  const double n = g_frames;
  auto mean = [&](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / double(v.size());
  };
  auto p99 = [&](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[size_t(0.99 * double(v.size() - 1))];
  };
  if (check.wrong || check.turned || check.above_tau) state.SkipWithError("the cluster cut failed its validation");
  state.counters["ms"] = mean(per);
  state.counters["p99_ms"] = p99(per);
  state.counters["instance_ms"] = mean(per_inst);
  state.counters["faces"] = faces / n;
  state.counters["steps"] = steps / n;
  state.counters["clusters"] = cut->cluster_count();
  state.counters["table_MB"] = table_mb;
  std::printf("cluster cut %s S %u: %u clusters, tables %.2f s, %.1f MB; per frame (%u frames): select+refresh %.3f ms "
              "(p99 %.3f), faces %.0f, steps %.1f, clusters changed %.1f, culled %.0f, forced steps %.2f, fold tests %.0f | "
              "Instance::select %.3f ms (p99 %.3f), faces %.0f, changes %.0f | ratio %.1fx faster, %.2fx faces | "
              "validated: wrong corners %llu of %llu, turned faces %llu, front nodes above tau %llu (worst %.3f px)\n",
              mesh.c_str(), S, cut->cluster_count(), tables_s, table_mb, g_frames, mean(per), p99(per), faces / n,
              steps / n, changed / n, culled / n, forced / n, tests / n, mean(per_inst), p99(per_inst), inst_faces / n,
              inst_changes / n, mean(per_inst) / mean(per), faces / std::max(1.0, inst_faces),
              (unsigned long long)check.wrong, (unsigned long long)check.checked, (unsigned long long)check.turned,
              (unsigned long long)check.above_tau, check.worst);
}

}  // namespace

int main(int argc, char** argv) {
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--frames=", 9) == 0) g_frames = uint32_t(std::max(10, std::atoi(argv[i] + 9)));
    else argv[kept++] = argv[i];
  }
  argc = kept;
  for (const char* mesh : {"stanford-bunny.obj", "bunny-loop2"})
    benchmark::RegisterBenchmark((std::string("cluster_cut/") + mesh).c_str(), bm_cluster_cut, std::string(mesh))
        ->Arg(64)
        ->Arg(256)
        ->Arg(512)
        ->Arg(1024)
        ->Iterations(1)
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
