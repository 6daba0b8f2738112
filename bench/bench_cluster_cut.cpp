// Prototype measurement of a cluster-granular view-dependent cut (issue 5 item 6(b)): what the
// fly-through would cost if the cut moved by whole per-cluster LOD steps read from tables, as
// clustered progressive meshes do (Yoon et al. 2004, "Quick-VDR": a cluster hierarchy of
// progressive meshes; Sander & Mitchell 2005, "Progressive Buffers": per-cluster static vertex and
// index buffers), instead of the runtime's per-node splits and collapses. Not a runtime feature:
// the design, its figures and what is missing are in bench/RESULTS.md (session 9) and
// docs/runtime.md ("Not done").
//
// Clusters are the maximal subtrees of at most S leaves (with depth-first ids each is a leaf
// range). Within a cluster the cut is a prefix of its interior nodes sorted by error bound: the
// set {error_bound <= e} is downward closed because bounds are monotone, so a prefix is a valid
// cut of the cluster, and choosing it by the bound projected at the cluster root's sphere is the
// runtime's τ test with one scale per cluster. Nodes above the clusters stay split. Tables, built
// once: every face whose death node lies in a cluster has a fixed slot in the cluster's range,
// sorted so the faces alive at a prefix are a prefix of the range (faces dying above the clusters
// have their own range, always alive); every wedge has a fixed vertex slot (its own id); per
// step (one collapse of the cluster's sequence) the index entries it rewrites, with the new and
// the old wedge. A corner's cut wedge depends only on its own cluster's prefix, so the entries of
// dead faces are written too and every slot stays current. Per frame: each cluster's prefix is
// chosen (SelectOptions' τ and hysteresis; a culled cluster collapses fully) and the steps
// between the old and the new prefix are applied. At the end the index buffer is compared with a
// direct computation of every corner's cut wedge (validation; a mismatch fails the benchmark).
// Not modelled: fold-over checks of the faces between clusters, retired wedges' positions (their
// vertex follows the cut node above), dirty ranges, geomorphs, picking.
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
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

constexpr uint32_t kNone = ~0u;

// The model: the mesh and hierarchy (depth-first ids, what `semisimp build` writes) and the
// runtime's view of the same file, for its screen-space error and culling tests.
struct Model {
  Mesh mesh;
  Hierarchy h;
  std::shared_ptr<const rt::Hierarchy> rh;
  std::unique_ptr<rt::Instance> inst;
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
  rt::Status st = rt::map_file(TempLodh(m->mesh, m->h, "cluster", wo).path, &m->rh);
  if (st.ok()) st = rt::Instance::create(m->rh, &m->inst);
  if (!st.ok()) throw std::runtime_error(st.message());
  fly_bounds(m->mesh, m->center, &m->radius);
  return *cache.emplace(name, std::move(m)).first->second;
}

// One index entry a step rewrites: entry `pos` of the index buffer, its wedge after and before.
struct Rec {
  uint32_t pos, after, before;
};

struct Tables {
  uint32_t clusters = 0;
  std::vector<uint32_t> cluster_of;                   // per node: its cluster, kNone above them
  std::vector<uint32_t> root;                         // per cluster
  std::vector<uint32_t> seq_offset, seq;              // per cluster: interior nodes by error bound
  std::vector<uint32_t> place;                        // per node: its index in its cluster's seq
  std::vector<float> prefix_max;                      // per cluster, seq size + 1: largest bound of a prefix
  std::vector<uint32_t> alive_offset, alive;          // per cluster, seq size + 1: faces alive at a prefix
  std::vector<uint32_t> face_slot;                    // per face, kNone if never alive
  uint32_t top_faces = 0, slots = 0;
  std::vector<uint32_t> step_offset;                  // per step (seq entry), into recs
  std::vector<Rec> recs;
  double build_seconds = 0;
  uint32_t size(uint32_t c) const { return seq_offset[c + 1] - seq_offset[c]; }
};

Tables build_tables(const Mesh& mesh, const Hierarchy& h, uint32_t max_leaves) {
  const double t0 = thread_cpu();
  Tables t;
  const uint32_t N = h.node_count(), L = h.leaf_count, F = h.face_count, W = h.wedge_count();
  std::vector<uint32_t> leaves(N, 1);
  for (uint32_t n = L; n < N; ++n) leaves[n] = leaves[h.children[2 * size_t(n)].value] + leaves[h.children[2 * size_t(n) + 1].value];
  t.cluster_of.assign(N, kNone);
  for (uint32_t n = N; n-- > 0;) {  // parents have larger ids
    const uint32_t p = h.parent[n].value;
    if (p != kNone && t.cluster_of[p] != kNone) t.cluster_of[n] = t.cluster_of[p];
    else if (leaves[n] <= max_leaves) {
      t.cluster_of[n] = uint32_t(t.root.size());
      t.root.push_back(n);
    }
  }
  const uint32_t K = t.clusters = uint32_t(t.root.size());
  std::vector<std::vector<uint32_t>> seq(K);
  for (NodeId o : h.order)
    if (t.cluster_of[o.value] != kNone) seq[t.cluster_of[o.value]].push_back(o.value);
  t.place.assign(N, kNone);
  t.seq_offset.assign(1, 0);
  std::vector<uint32_t> prefix_offset(1, 0);
  for (uint32_t c = 0; c < K; ++c) {
    auto& s = seq[c];
    std::stable_sort(s.begin(), s.end(), [&](uint32_t a, uint32_t b) {
      return h.error_bound[a] < h.error_bound[b] || (h.error_bound[a] == h.error_bound[b] && a < b);
    });
    float m = 0;
    t.prefix_max.push_back(0);
    for (uint32_t k = 0; k < s.size(); ++k) {
      t.place[s[k]] = k;
      t.seq.push_back(s[k]);
      m = std::max(m, h.error_bound[s[k]]);
      t.prefix_max.push_back(m);
    }
    t.seq_offset.push_back(uint32_t(t.seq.size()));
  }
  // Face slots: per cluster by their death's place, latest first; then the faces above.
  std::vector<std::vector<uint32_t>> faces(K);
  std::vector<uint32_t> top;
  for (uint32_t f = 0; f < F; ++f) {
    const uint32_t d = h.face_death[f].value;
    if (d == kNone || d < L) continue;
    (t.cluster_of[d] == kNone ? top : faces[t.cluster_of[d]]).push_back(f);
  }
  t.face_slot.assign(F, kNone);
  t.alive_offset.assign(1, 0);
  for (uint32_t c = 0; c < K; ++c) {
    auto& v = faces[c];
    std::sort(v.begin(), v.end(),
              [&](uint32_t a, uint32_t b) { return t.place[h.face_death[a].value] > t.place[h.face_death[b].value]; });
    for (uint32_t f : v) t.face_slot[f] = t.slots++;
    const uint32_t m = t.size(c);
    std::vector<uint32_t> at(m + 1);
    size_t j = 0;
    for (uint32_t p = m + 1; p-- > 0;) {
      while (j < v.size() && t.place[h.face_death[v[j]].value] >= p) ++j;
      at[p] = uint32_t(j);
    }
    t.alive.insert(t.alive.end(), at.begin(), at.end());
    t.alive_offset.push_back(uint32_t(t.alive.size()));
  }
  t.top_faces = uint32_t(top.size());
  for (uint32_t f : top) t.face_slot[f] = t.slots++;
  // Steps: each cluster's sequence played once, corners moved from the children's wedges to
  // their parents (a retired wedge keeps its corners).
  std::vector<uint32_t> node_wedges_offset(size_t(N) + 1, 0), node_wedges(W);
  for (uint32_t w = 0; w < W; ++w) node_wedges_offset[h.wedge_node[w].value + 1]++;
  for (uint32_t n = 0; n < N; ++n) node_wedges_offset[n + 1] += node_wedges_offset[n];
  {
    std::vector<uint32_t> cur(node_wedges_offset.begin(), node_wedges_offset.end() - 1);
    for (uint32_t w = 0; w < W; ++w) node_wedges[cur[h.wedge_node[w].value]++] = w;
  }
  std::vector<std::vector<uint32_t>> corners_at(W);
  for (uint32_t f = 0; f < F; ++f)
    if (t.face_slot[f] != kNone)
      for (uint32_t k = 0; k < 3; ++k) corners_at[mesh.corners[3 * size_t(f) + k].value].push_back(3 * f + k);
  for (uint32_t n : t.seq) {
    t.step_offset.push_back(uint32_t(t.recs.size()));
    for (int ch = 0; ch < 2; ++ch) {
      const uint32_t x = h.children[2 * size_t(n) + ch].value;
      for (uint32_t i = node_wedges_offset[x]; i < node_wedges_offset[x + 1]; ++i) {
        const uint32_t w = node_wedges[i], p = h.wedge_parent[w].value;
        if (p == kNone) continue;
        for (uint32_t c : corners_at[w]) {
          t.recs.push_back({3 * t.face_slot[c / 3] + c % 3, p, w});
          corners_at[p].push_back(c);
        }
        std::vector<uint32_t>().swap(corners_at[w]);
      }
    }
  }
  t.step_offset.push_back(uint32_t(t.recs.size()));
  t.build_seconds = thread_cpu() - t0;
  return t;
}

struct FlyResult {
  double apply_ms = 0, choose_ms = 0, apply_p99 = 0, steps = 0, changed = 0, faces = 0;
  uint64_t wrong = 0, checked = 0;
};

FlyResult fly(const Model& m, const Tables& t, float tau, float hysteresis) {
  const uint32_t K = t.clusters;
  std::vector<uint32_t> index(3 * size_t(t.slots));
  for (uint32_t f = 0; f < m.h.face_count; ++f)
    if (t.face_slot[f] != kNone)
      for (uint32_t k = 0; k < 3; ++k) index[3 * size_t(t.face_slot[f]) + k] = m.mesh.corners[3 * size_t(f) + k].value;
  std::vector<uint32_t> p(K, 0), target(K, 0);
  auto move = [&](uint32_t c, uint32_t to) {
    uint32_t& at = p[c];
    const uint32_t base = t.seq_offset[c];
    uint32_t made = 0;
    for (; at < to; ++at, ++made)
      for (uint32_t r = t.step_offset[base + at]; r < t.step_offset[base + at + 1]; ++r) index[t.recs[r].pos] = t.recs[r].after;
    for (; at > to; --at, ++made)
      for (uint32_t r = t.step_offset[base + at - 1]; r < t.step_offset[base + at]; ++r) index[t.recs[r].pos] = t.recs[r].before;
    return made;
  };
  for (uint32_t c = 0; c < K; ++c) move(c, t.size(c));  // start at the roots of the clusters
  rt::SelectOptions opt;
  opt.tau_pixels = tau;
  opt.hysteresis = hysteresis;
  FlyResult r;
  std::vector<double> per(g_frames);
  for (uint32_t i = 0; i < g_frames; ++i) {
    const rt::Camera cam = fly_camera(m.center, m.radius, i, g_frames);
    const double t0 = thread_cpu();
    for (uint32_t c = 0; c < K; ++c) {
      const uint32_t size = t.size(c);
      const float* pm = &t.prefix_max[t.seq_offset[c] + c];  // size + 1 entries
      if (!size) continue;
      const rt::NodeView v = m.inst->view_of(cam, rt::NodeId(t.root[c]), opt);
      if (v.outside_frustum || v.back_facing) {
        target[c] = size;
        continue;
      }
      const float bound = m.h.error_bound[t.root[c]];
      const float scale = bound > 0 ? v.error_pixels / bound : 0;
      auto coarsest = [&](float limit) -> uint32_t {  // the largest prefix whose bound projects <= limit
        if (!(scale > 0)) return size;
        if (!std::isfinite(scale)) return uint32_t(std::upper_bound(pm, pm + size + 1, 0.0f) - pm) - 1;
        return uint32_t(std::upper_bound(pm, pm + size + 1, limit / scale) - pm) - 1;
      };
      const uint32_t fine = coarsest(tau);
      target[c] = p[c] > fine ? fine : std::max(p[c], coarsest(tau * (1 - hysteresis)));
    }
    const double t1 = thread_cpu();
    uint64_t steps = 0, changed = 0;
    for (uint32_t c = 0; c < K; ++c)
      if (target[c] != p[c]) {
        steps += move(c, target[c]);
        ++changed;
      }
    const double t2 = thread_cpu();
    r.choose_ms += 1e3 * (t1 - t0);
    per[i] = 1e3 * (t2 - t1);
    r.apply_ms += per[i];
    r.steps += double(steps);
    r.changed += double(changed);
    double faces = t.top_faces;
    for (uint32_t c = 0; c < K; ++c) faces += t.alive[t.alive_offset[c] + p[c]];
    r.faces += faces;
  }
  const double n = g_frames;
  r.apply_ms /= n, r.choose_ms /= n, r.steps /= n, r.changed /= n, r.faces /= n;
  std::sort(per.begin(), per.end());
  r.apply_p99 = per[size_t(0.99 * double(per.size() - 1))];
  // Validation: every entry is the corner's cut wedge (its chain climbed while the parent
  // wedge's node is applied in its cluster).
  auto applied = [&](uint32_t node) {
    const uint32_t c = t.cluster_of[node];
    return c != kNone && t.place[node] < p[c];
  };
  for (uint32_t f = 0; f < m.h.face_count; ++f) {
    if (t.face_slot[f] == kNone) continue;
    for (uint32_t k = 0; k < 3; ++k) {
      uint32_t w = m.mesh.corners[3 * size_t(f) + k].value;
      for (uint32_t up; (up = m.h.wedge_parent[w].value) != kNone && applied(m.h.wedge_node[up].value);) w = up;
      ++r.checked;
      r.wrong += index[3 * size_t(t.face_slot[f]) + k] != w;
    }
  }
  return r;
}

void bm_cluster_cut(benchmark::State& state, const std::string& mesh) {
  const Model& m = model(mesh);
  const Tables t = build_tables(m.mesh, m.h, uint32_t(state.range(0)));
  FlyResult r;
  for (auto _ : state) {
    r = fly(m, t, 1.0f, 0.25f);
    state.SetIterationTime((r.apply_ms + r.choose_ms) * 1e-3);
  }
  if (r.wrong) state.SkipWithError("the index buffer differs from the cut's corners");
  state.counters["apply_ms"] = r.apply_ms;
  state.counters["apply_p99_ms"] = r.apply_p99;
  state.counters["choose_ms"] = r.choose_ms;
  state.counters["steps"] = r.steps;
  state.counters["clusters_changed"] = r.changed;
  state.counters["faces"] = r.faces;
  state.counters["clusters"] = t.clusters;
  state.counters["record_MB"] = double(t.recs.size() * sizeof(Rec)) / 1e6;
  std::printf("cluster cut %s S %lld: %u clusters, tables %.2f s (%.0f MB of records); per frame (%u frames): "
              "apply %.3f ms (p99 %.3f), choose %.3f ms (view_of per cluster), steps %.1f, clusters changed %.1f, "
              "faces %.0f; corners wrong %llu of %llu\n",
              mesh.c_str(), (long long)state.range(0), t.clusters, t.build_seconds,
              double(t.recs.size() * sizeof(Rec)) / 1e6, g_frames, r.apply_ms, r.apply_p99, r.choose_ms, r.steps,
              r.changed, r.faces, (unsigned long long)r.wrong, (unsigned long long)r.checked);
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
