// Runtime benchmark (issue 5 item 6): the cut operations of semisimp_runtime on a hierarchy
// built once per model, written to a temporary flat .lodh and memory-mapped (map_file), as
// an engine would use it.
//
//  (a) slider: set_lod_position sweeps from all leaves (position 0) to the roots and back,
//      with one refresh() per half sweep; counter Mops/s = million splits + collapses per
//      second. The hierarchy is mapped with LoadOptions::lod_position_tables (the slider
//      fast path); the report also prints the sweep dragged 64 positions per call with a
//      refresh() each, and one sweep of the general operations (mapped without tables).
//  (b) fly-through: a scripted camera (1920×1080, 60° vertical field of view) approaches the
//      model from 4 to 1.2 bounding radii, then orbits it once at 1.2–3.2 radii; per frame
//      select(camera, τ = 1 px) + refresh(). "incremental" keeps the cut from frame to frame
//      (skip_settled), "full-pass" too with a full pass every frame (auto_skip off), "auto"
//      with the default options (auto_skip: skipping in the frames where it pays);
//      "scratch" rebuilds it every frame in the same run (set_lod_position(roots), then
//      select). Per-frame times are taken inside the loop; mean and p99 are reported, with
//      the cut's faces and changes, the collapses refused for a fold-over ("refused"), and
//      the fold repairs ("forced": splits that undid a face turned against its original).
//      "cluster-cut" flies the same path with a ClusterCut (per-cluster prefix steps; the
//      report's line after the per-node ones).
//  (c) pick: rays per second against the cut of the middle frame of the fly-through (one
//      pick() per ray, and pick_many in batches of 1024; both toward random points of the
//      model's box, so incoherent), pick_pixels over the whole 1920×1080 viewport of the
//      path's nearest frame (primary rays, 4×4 packets; the model fills the view), and the Embree scene update (first pick after a cut
//      change, minus one ray) over 20 frames. All with the default PickOptions (a LOW build
//      after a cut change, rebuilt at MEDIUM / HIGH once enough rays hit one cut); the report
//      adds, per fixed build quality, the same pick() rays and the update, a 2M-ray
//      pick_many stream on one cut with the default options, upgrades included, and the
//      steady state: pick() on that cut once the default options made their last upgrade
//      (the figure the 5 M rays/s target is about; the first 200k rays run on the kLow scene),
//      the median of 5 passes alternated with bare rtcIntersect1 on a copy of the cut (the
//      peer: their ratio in one process survives the VM's drift between runs).
//  (d) memory: bytes per node of the shared hierarchy (mapped arrays + derived arrays) and of
//      one Instance (allocation counter around Instance::create) per node, per active face
//      and per active vertex, against Hoppe 1998 (48 B per vertex + 60 B per active vertex).
//      Measured on the hierarchy mapped without tables; the tables are printed apart.
//  (e) position overrides (the editor's drag): set_position_overrides for 100 and 10,000
//      random nodes plus refresh(), at the middle LOD position, in the slider layout and in
//      the general layout.
//
// All times are the calling thread's CPU time (CLOCK_THREAD_CPUTIME_ID): the runtime is
// single-threaded per instance and the machine is shared, so wall time includes waiting for
// a core. Wall-clock (steady_clock) per-frame figures are printed next to them.
//
// Flags (besides Google Benchmark's own): --quick runs the Stanford bunny only (the
// 1M-triangle mesh is left out); --frames=N fly-through length (default 300); --streaming-ids
// writes the file with LodhWriteOptions::renumber (format 2.0 streaming ids: interior nodes
// numbered by order-list place, wedges by node, faces by the collapse removing them);
// by default mesh and hierarchy are renumbered depth-first before writing (authoring's
// renumber_depth_first: what `semisimp build` writes; --dfs-ids, the default, still
// accepted); --build-order-ids writes the builder's ids instead (the default before
// session 7); --dfs-build-order the depth-first order with
// DepthFirstOptions::interior_post_order off (leaves, wedges, faces depth-first, interior
// nodes in build order); --streaming-ids skips the depth-first pass, as the CLI does;
// --visit-fraction=F runs the fly-through amortized (SelectOptions::visit_fraction; with
// --probe-pass, pass_changes then counts the operations the amortized frame left to a full pass);
// --no-screen turns SelectOptions::screen_full_pass off (fly-through and probe pass);
// --tau-audit counts, after each frame (untimed), the visible interior front nodes whose
// projected error is above tau (left by an amortized pass, or the frame's own lag; fold-over
// refusals did before session 9) and the largest, printed in the report's fly lines;
// --probe-pass times, after each fly-through frame, a second full-pass select() on the same
// camera (the pure cost of the pass; printed as pass_ms / pass_changes by the fly cases);
// --twin runs, beside the skipping ("incremental") fly-through, a second instance making the
// full pass on the same cameras in the same process, alternately before and after it, and
// prints twin_ratio = skipping CPU / full-pass CPU and twin_same (the cuts agree at the end);
// --cluster-leaves=S the clusters of the report's ClusterCut fly-through line (default 256;
// 0 leaves it out); --report-only
// skips the Google Benchmark cases and prints the fixed-format report only; --no-report
// runs the cases only (for profiling one case with --benchmark_filter).
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <time.h>
#include <unistd.h>  // isatty

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "bench_support.h"
#include "semisimp/runtime.h"

namespace {

using namespace semisimp;
using namespace semisimp::bench;
namespace rt = semisimp::runtime;

bool g_quick = false;
bool g_streaming_ids = false;  // --streaming-ids: the file is written renumbered (format 2.0 ids)
bool g_probe_pass = false;     // --probe-pass: time a second full-pass select after each frame
bool g_twin = false;           // --twin: the skipping fly-through timed against a full-pass twin instance
uint32_t g_cluster_leaves = 256;  // --cluster-leaves=S: ClusterCut's clusters (0: no ClusterCut run)
bool g_dfs_ids = true;         // mesh and hierarchy renumbered depth-first before writing (--build-order-ids: not)
bool g_dfs_build_order = false;  // --dfs-build-order: the same with interior nodes in build order
bool g_build_order_ids = false;  // --build-order-ids
uint32_t g_frames = 300;
bool g_no_screen = false;        // --no-screen: SelectOptions::screen_full_pass off (A/B of the screen)
bool g_tau_audit = false;        // --tau-audit: per frame (untimed), visible front nodes above tau
float g_visit_fraction = 1.0f;   // --visit-fraction=F: SelectOptions::visit_fraction of the fly-through
const char* kBigMesh = "bunny-loop2";

double thread_cpu() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}
double wall() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

std::string short_name(const std::string& file) { return file.substr(0, file.find('.')); }

/// A model ready for the runtime: hierarchy built, written flat, mapped.
struct Model {
  std::string name;
  uint32_t mesh_faces = 0, mesh_vertices = 0;
  double build_seconds = 0;
  uint64_t file_bytes = 0;
  std::shared_ptr<const rt::Hierarchy> h;         // mapped, with the LOD-position tables
  std::shared_ptr<const rt::Hierarchy> h_plain;   // mapped, default LoadOptions (memory figures)
  std::shared_ptr<const rt::Hierarchy> h_cluster; // mapped, with ClusterCut's tables (--cluster-leaves)
  double cluster_tables_seconds = 0;              // load with them minus load without
  double tables_seconds = 0;                      // load with tables minus load without
  float center[3] = {0, 0, 0};
  float radius = 1;
};

const Model& model(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Model>> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return *it->second;
  const BenchMesh& m = bench_mesh(name);
  auto md = std::make_unique<Model>();
  md->name = short_name(name);
  md->mesh_faces = m.mesh.face_count();
  md->mesh_vertices = m.mesh.vertex_count();
  const double t0 = thread_cpu();
  Hierarchy built = build_hierarchy(m.mesh);
  md->build_seconds = thread_cpu() - t0;
  Mesh dfs_mesh;
  if (g_dfs_ids || g_dfs_build_order) {
    dfs_mesh = m.mesh;
    DepthFirstOptions dfo;
    dfo.interior_post_order = !g_dfs_build_order;
    renumber_depth_first(dfs_mesh, built, dfo);
  }
  const Mesh& source = g_dfs_ids || g_dfs_build_order ? dfs_mesh : m.mesh;
  LodhWriteOptions wo;
  wo.flat = true;
  wo.renumber = g_streaming_ids;
  const TempLodh file(source, built, "runtime_" + md->name, wo);
  const std::string& path = file.path;
  md->file_bytes = std::filesystem::file_size(path);
  rt::LoadOptions with_tables;
  with_tables.lod_position_tables = true;
  const double l0 = thread_cpu();
  rt::Status st = rt::map_file(path, &md->h_plain);
  const double l1 = thread_cpu();
  if (st.ok()) st = rt::map_file(path, &md->h, with_tables);
  md->tables_seconds = (thread_cpu() - l1) - (l1 - l0);
  if (st.ok() && g_cluster_leaves) {
    rt::LoadOptions with_clusters;
    with_clusters.cluster_max_leaves = g_cluster_leaves;
    const double l2 = thread_cpu();
    st = rt::map_file(path, &md->h_cluster, with_clusters);
    md->cluster_tables_seconds = (thread_cpu() - l2) - (l1 - l0);
  }
  if (!st.ok()) throw std::runtime_error(st.message());  // the mappings keep the file's pages past `file`
  fly_bounds(m.mesh, md->center, &md->radius);
  return *cache.emplace(name, std::move(md)).first->second;
}

std::unique_ptr<rt::Instance> new_instance(const Model& m, bool tables = true) {
  std::unique_ptr<rt::Instance> inst;
  rt::Status st = rt::Instance::create(tables ? m.h : m.h_plain, &inst);
  if (!st.ok()) throw std::runtime_error(st.message());
  return inst;
}

// ---- the camera path -------------------------------------------------------------------

/// Frame i of `frames` of the shared fly-through path (bench_support.h, fly_camera).
rt::Camera camera_at(const Model& m, uint32_t i, uint32_t frames, glm::vec3* eye_out = nullptr) {
  float eye[3];
  const rt::Camera cam = fly_camera(m.center, m.radius, i, frames, eye);
  if (eye_out) *eye_out = glm::vec3(eye[0], eye[1], eye[2]);
  return cam;
}

// ---- (a) slider ------------------------------------------------------------------------

struct SliderResult {
  uint64_t ops = 0;
  double cpu = 0, wall = 0, refresh_cpu = 0;
};

/// One full sweep roots → leaves → roots (the instance starts and ends at the roots).
SliderResult slider_sweep(rt::Instance& inst) {
  SliderResult r;
  const uint32_t I = inst.hierarchy().interior_count();
  const double c0 = thread_cpu(), w0 = wall();
  rt::SelectStats down = inst.set_lod_position(0);
  const double c1 = thread_cpu();
  (void)inst.refresh();
  const double c2 = thread_cpu();
  rt::SelectStats up = inst.set_lod_position(I);
  const double c3 = thread_cpu();
  (void)inst.refresh();
  const double c4 = thread_cpu();
  r.wall = wall() - w0;
  r.cpu = c4 - c0;
  r.refresh_cpu = (c2 - c1) + (c4 - c3);
  r.ops = uint64_t(down.splits) + down.collapses + up.splits + up.collapses;
  return r;
}

void bm_slider(benchmark::State& state, const std::string& mesh) {
  const Model& m = model(mesh);
  auto inst = new_instance(m);
  SliderResult last;
  for (auto _ : state) {
    last = slider_sweep(*inst);
    state.SetIterationTime(last.cpu);
  }
  state.counters["Mops/s"] = benchmark::Counter(double(last.ops) / 1e6, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["ops"] = double(last.ops);
}

// ---- (b) fly-through -------------------------------------------------------------------

struct FlyResult {
  std::vector<double> cpu_ms, wall_ms;  // per frame
  double faces = 0, vertices = 0, changes = 0, refused = 0, skipped = 0, front = 0;  // means per frame
  double checks = 0, remembered = 0;  // fold-over checks run, refusals answered from memory (per frame)
  double probe_ms = 0, probe_changes = 0;  // --probe-pass: the same camera again, full pass (means per frame)
  double screened = 0, probe_screened = 0;  // visits the full pass's screen passed over (per frame)
  double over_tau = 0, max_px = 0;  // --tau-audit: visible front nodes above tau (mean per frame), largest error
  double unresolved = 0;  // splits left refused (SelectStats::unresolved_splits; per frame)
  double forced = 0;      // fold repairs (SelectStats::forced_splits; per frame)
  double twin_ratio = 0;  // --twin: CPU of this run over the full-pass twin's in the same frames
  bool twin_same = false;  // --twin: the two cuts are equal at the end
  double mean(const std::vector<double>& v) const {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0 : s / double(v.size());
  }
  static double p99(std::vector<double> v) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, size_t(std::ceil(0.99 * double(v.size()))) - 1)];
  }
};

/// Runs the path once. The instance is first brought to the cut of frame 0 (not timed), so
/// the incremental figures are those of a running application.
/// `pass`: 1 skip_settled, 0 the full pass every call (auto_skip off), 2 the default options
/// (auto_skip: skipping only in the calls where it pays).
FlyResult fly(const Model& m, rt::Instance& inst, bool scratch, uint32_t frames, int pass = 1) {
  rt::SelectOptions opt;
  opt.tau_pixels = 1.0f;
  opt.skip_settled = pass == 1;
  opt.auto_skip = pass == 2;
  opt.visit_fraction = g_visit_fraction;
  opt.screen_full_pass = !g_no_screen;
  const uint32_t roots = inst.hierarchy().interior_count();
  inst.set_lod_position(roots);
  for (int k = 0; k < 4; ++k) inst.select(camera_at(m, 0, frames), opt);
  (void)inst.refresh();
  FlyResult r;
  r.cpu_ms.reserve(frames);
  r.wall_ms.reserve(frames);
  const rt::Counters before = inst.counters();
  // --twin: a second instance makes the full pass on the same cameras in the same process,
  // before this one on odd frames and after it on even ones (separate processes scatter by
  // ±10% on a shared machine; this ratio reproduces to about ±0.5%).
  const bool twin = g_twin && pass != 0 && !scratch;
  std::unique_ptr<rt::Instance> full;
  double twin_cpu = 0;
  rt::SelectOptions full_opt = opt;
  full_opt.skip_settled = false;
  full_opt.auto_skip = false;
  auto run_twin = [&](const rt::Camera& cam) {
    const double t0 = thread_cpu();
    (void)full->select(cam, full_opt);
    (void)full->refresh();
    twin_cpu += thread_cpu() - t0;
  };
  if (twin) {
    full = new_instance(m);
    full->set_lod_position(roots);
    for (int k = 0; k < 4; ++k) full->select(camera_at(m, 0, frames), full_opt);
    (void)full->refresh();
  }
  for (uint32_t i = 0; i < frames; ++i) {
    const rt::Camera cam = camera_at(m, i, frames);
    if (twin && (i & 1)) run_twin(cam);
    const double c0 = thread_cpu(), w0 = wall();
    uint64_t changes = 0;
    if (scratch) {
      rt::SelectStats reset = inst.set_lod_position(roots);
      changes += uint64_t(reset.splits) + reset.collapses;
    }
    const rt::SelectStats st = inst.select(cam, opt);
    const rt::BufferUpdate up = inst.refresh();
    benchmark::DoNotOptimize(up.index_count);
    r.cpu_ms.push_back(1e3 * (thread_cpu() - c0));
    if (twin && !(i & 1)) run_twin(cam);
    r.wall_ms.push_back(1e3 * (wall() - w0));
    changes += uint64_t(st.splits) + st.collapses;
    if (g_tau_audit) {  // what the cut leaves above tau (fold-over refusals, or an amortized pass)
      for (uint32_t n : inst.front()) {
        const rt::NodeView v = inst.view_of(cam, rt::NodeId(n), opt);
        if (!v.outside_frustum && !v.back_facing && v.error_pixels > opt.tau_pixels &&
            n >= inst.hierarchy().leaf_count()) {
          r.over_tau += 1;
          r.max_px = std::max(r.max_px, double(v.error_pixels));
        }
      }
    }
    if (g_probe_pass) {
      rt::SelectOptions full = opt;
      full.skip_settled = false;
      full.auto_skip = false;
      const double p0 = thread_cpu();
      const rt::SelectStats again = inst.select(cam, full);
      r.probe_ms += 1e3 * (thread_cpu() - p0);
      r.probe_changes += double(again.splits) + again.collapses;
      r.probe_screened += again.screened;
      (void)inst.refresh();
    }
    r.faces += st.faces;
    r.vertices += inst.vertex_count();
    r.changes += double(changes);
    r.refused += st.refused_foldovers;
    r.unresolved += st.unresolved_splits;
    r.forced += st.forced_splits;
    r.skipped += st.skipped;
    r.screened += st.screened;
    r.front += st.front_nodes;
  }
  if (twin) {
    r.twin_ratio = r.mean(r.cpu_ms) * frames / (1e3 * twin_cpu);
    r.twin_same = std::ranges::equal(full->front(), inst.front()) && std::ranges::equal(full->indices(), inst.indices());
  }
  r.faces /= frames;
  r.skipped /= frames;
  r.screened /= frames;
  r.over_tau /= frames;
  r.probe_screened /= frames;
  r.front /= frames;
  r.vertices /= frames;
  r.changes /= frames;
  r.refused /= frames;
  r.unresolved /= frames;
  r.forced /= frames;
  const rt::Counters after = inst.counters();
  r.checks = double(after.foldover_checks - before.foldover_checks) / frames;
  r.remembered = double(after.remembered_refusals - before.remembered_refusals) / frames;
  r.probe_ms /= frames;
  r.probe_changes /= frames;
  return r;
}

void set_fly_counters(benchmark::State& state, const FlyResult& r) {
  state.counters["mean_ms"] = r.mean(r.cpu_ms);
  state.counters["p99_ms"] = FlyResult::p99(r.cpu_ms);
  state.counters["faces"] = r.faces;
  state.counters["changes"] = r.changes;
  state.counters["refused"] = r.refused;
  state.counters["skipped"] = r.skipped;
  state.counters["screened"] = r.screened;
  if (g_tau_audit) {
    state.counters["over_tau"] = r.over_tau;
    state.counters["max_px"] = r.max_px;
  }
  state.counters["checks"] = r.checks;
  state.counters["unresolved"] = r.unresolved;
  state.counters["forced"] = r.forced;
  state.counters["remembered"] = r.remembered;
  if (r.twin_ratio > 0) {
    state.counters["twin_ratio"] = r.twin_ratio;
    state.counters["twin_same"] = r.twin_same;
  }
  if (g_probe_pass) {
    state.counters["pass_ms"] = r.probe_ms;
    state.counters["pass_changes"] = r.probe_changes;
    state.counters["pass_screened"] = r.probe_screened;
  }
}

/// The same path with a ClusterCut (runtime ClusterCut::select + refresh per frame), first
/// brought to frame 0's cut as fly() does. `changes` are prefix steps, `forced` steps made
/// to repair turned faces, `checks` fold tests.
struct ClusterFly {
  FlyResult r;
  double clusters_changed = 0, clusters = 0;
};
ClusterFly fly_cluster(const Model& m, uint32_t frames) {
  std::unique_ptr<rt::ClusterCut> cut;
  const rt::Status st = rt::ClusterCut::create(m.h_cluster, &cut);
  if (!st.ok()) throw std::runtime_error(st.message());
  rt::SelectOptions opt;
  opt.tau_pixels = 1.0f;
  for (int k = 0; k < 4; ++k) cut->select(camera_at(m, 0, frames), opt);
  (void)cut->refresh();
  ClusterFly out;
  FlyResult& r = out.r;
  for (uint32_t i = 0; i < frames; ++i) {
    const rt::Camera cam = camera_at(m, i, frames);
    const double c0 = thread_cpu(), w0 = wall();
    const rt::ClusterSelectStats cs = cut->select(cam, opt);
    (void)cut->refresh();
    r.cpu_ms.push_back(1e3 * (thread_cpu() - c0));
    r.wall_ms.push_back(1e3 * (wall() - w0));
    r.faces += cs.faces;
    r.changes += cs.refined_steps + cs.coarsened_steps;
    r.front += cs.front_nodes;
    r.forced += cs.forced_steps;
    r.checks += cs.fold_tests;
    out.clusters_changed += cs.clusters_changed;
  }
  const double n = frames;
  r.faces /= n, r.changes /= n, r.front /= n, r.forced /= n, r.checks /= n, out.clusters_changed /= n;
  out.clusters = cut->cluster_count();
  return out;
}

void bm_fly(benchmark::State& state, const std::string& mesh, bool scratch, int pass = 1) {
  const Model& m = model(mesh);
  auto inst = new_instance(m);
  FlyResult last;
  for (auto _ : state) {
    last = fly(m, *inst, scratch, g_frames, pass);
    double s = 0;
    for (double x : last.cpu_ms) s += x;
    state.SetIterationTime(1e-3 * s / g_frames);  // per frame
  }
  set_fly_counters(state, last);
}

// ---- (c) picking -----------------------------------------------------------------------

struct PickResult {
  uint64_t rays = 0, hits = 0;
  double cpu = 0;               // for `rays` rays, scene up to date, one pick() each
  double cpu_many = 0;          // the same rays through pick_many (batches of 1024)
  uint64_t hits_many = 0;
  uint64_t pixel_rays = 0, pixel_hits = 0;  // pick_pixels over the nearest frame's whole viewport
  uint32_t pixel_faces = 0;
  double cpu_pixels = 0;
  double update_ms = 0;         // mean over frames: first pick after a cut change minus one ray (scene built)
  double update_faces = 0;      // mean faces of those cuts
  double brute_ms = 0;          // the same with the default options (brute force, no build)
  rt::PickStats after_pick, after_many;  // the scene the pick() / pick_many rays ended on
};

/// Rays from the eye of frame `frame` toward uniform points of the model's bounding cube
/// scaled by 0.6 (fixed seed): most hit, some graze or miss.
void make_rays(const Model& m, uint32_t frame, uint32_t count, std::vector<float>* o, std::vector<float>* d) {
  glm::vec3 eye;
  (void)camera_at(m, frame, g_frames, &eye);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-0.6f, 0.6f);
  o->assign({eye.x, eye.y, eye.z});
  d->resize(3 * size_t(count));
  for (uint32_t i = 0; i < count; ++i)
    for (int k = 0; k < 3; ++k) (*d)[3 * size_t(i) + k] = m.center[k] + m.radius * u(rng) - eye[k];
}

PickResult pick_run(const Model& m, uint32_t rays) {
  PickResult r;
  auto inst = new_instance(m);
  rt::SelectOptions opt;
  const uint32_t mid = g_frames / 2;
  for (int k = 0; k < 4; ++k) inst->select(camera_at(m, mid, g_frames), opt);
  std::vector<float> o, d;
  make_rays(m, mid, rays, &o, &d);
  rt::PickHit hit;
  {  // builds the scene: one call of more rays than the default options trace by brute force
    std::vector<rt::PickHit> warm(rt::PickOptions{}.brute_force_rays + 1);
    if (!inst->pick_many(o.data(), 0, d.data(), warm.size(), 1e30f, warm.data()).ok())
      throw std::runtime_error("pick failed");
  }
  const double c0 = thread_cpu();
  for (uint32_t i = 0; i < rays; ++i) {
    (void)inst->pick(o.data(), &d[3 * size_t(i)], 1e30f, &hit);
    r.hits += hit.hit;
  }
  r.cpu = thread_cpu() - c0;
  r.rays = rays;
  r.after_pick = inst->pick_stats();
  {
    constexpr uint32_t kBatch = 1024;
    std::vector<rt::PickHit> hits(kBatch);
    const double c1 = thread_cpu();
    for (uint32_t b = 0; b < rays; b += kBatch) {
      const uint32_t n = std::min(kBatch, rays - b);
      (void)inst->pick_many(o.data(), 0, &d[3 * size_t(b)], n, 1e30f, hits.data());
      for (uint32_t i = 0; i < n; ++i) r.hits_many += hits[i].hit;
    }
    r.cpu_many = thread_cpu() - c1;
  }
  r.after_many = inst->pick_stats();
  const double per_ray = r.cpu / rays;
  // Scene update: the cut changes (next frames of the path), then one pick: with the scene
  // built at once (brute_force_rays 0: the Embree update), then with the default options (the
  // first rays after a change are traced against every face).
  const uint32_t updates = 20;
  const rt::PickOptions defaults;
  rt::PickOptions build = defaults;
  build.brute_force_rays = 0;
  if (!inst->set_pick_options(build).ok()) throw std::runtime_error("set_pick_options failed");
  for (uint32_t j = 1; j <= updates; ++j) {
    inst->select(camera_at(m, mid + j, g_frames), opt);
    const double t0 = thread_cpu();
    (void)inst->pick(o.data(), &d[0], 1e30f, &hit);
    r.update_ms += 1e3 * (thread_cpu() - t0 - per_ray);
    r.update_faces += inst->face_count();
  }
  if (!inst->set_pick_options(defaults).ok()) throw std::runtime_error("set_pick_options failed");
  for (uint32_t j = updates + 1; j <= 2 * updates; ++j) {
    inst->select(camera_at(m, mid + j, g_frames), opt);
    const double t0 = thread_cpu();
    (void)inst->pick(o.data(), &d[0], 1e30f, &hit);
    r.brute_ms += 1e3 * (thread_cpu() - t0);
  }
  r.update_ms /= updates;
  r.update_faces /= updates;
  r.brute_ms /= updates;
  {
    // Primary rays: the closest frame of the path (end of the approach, 1.2 radii, the
    // model fills the view), its cut selected, the scene brought up to date untimed.
    const uint32_t near_frame = g_frames / 3;
    const rt::Camera cam = camera_at(m, near_frame, g_frames);
    for (int k = 0; k < 4; ++k) inst->select(cam, opt);
    const uint32_t w = uint32_t(cam.viewport_width), hgt = uint32_t(cam.viewport_height);
    std::vector<rt::PickHit> hits(size_t(w) * hgt);
    (void)inst->pick_pixels(cam, 0, 0, 1, 1, hits.data());
    const double c1 = thread_cpu();
    if (!inst->pick_pixels(cam, 0, 0, w, hgt, hits.data()).ok()) throw std::runtime_error("pick_pixels failed");
    r.cpu_pixels = thread_cpu() - c1;
    r.pixel_rays = hits.size();
    r.pixel_faces = inst->face_count();
    for (const rt::PickHit& x : hits) r.pixel_hits += x.hit;
  }
  return r;
}

/// The same middle-frame cut and rays as pick_run, per fixed build quality (PickOptions
/// with no upgrade): the first pick builds (untimed), then one pick() per ray, then the
/// update (first pick after a cut change, minus one ray) over the next 3 frames. And the
/// default options on a 2M-ray stream: pick_many in batches of 1024 over the rays 10 times,
/// the initial LOW build untimed, upgrades timed.
struct PickQualityResult {
  double mrays[3] = {}, update_ms[3] = {};
  uint32_t faces = 0;
  double stream_mrays = 0;
  uint64_t stream_rays = 0;
  rt::PickStats stream_end;
  // The target's figure: the same instance, default options, pick() one ray per call over
  // the rays again and again until the options' last upgrade (kHigh), then one more pass.
  uint64_t ramp_rays = 0;     // rays on the cut when it reached its last quality (stream's included)
  double ramp_mrays = 0;      // pick() rays/s over the ramp after the stream, rebuilds included
  double steady_mrays = 0;    // the passes after it: median
  rt::PickStats steady_end;
  // The peer: bare rtcIntersect1 (Embree's kHigh configuration, no wrapper) on a copy of the
  // cut, the same rays, passes alternated with pick()'s; median and the median paired ratio.
  static constexpr int kSteadyPasses = 5;
  double bare_mrays = 0, steady_over_bare = 0;
  uint64_t steady_hits = 0, bare_hits = 0;  // of the last pass: must agree
};

PickQualityResult pick_quality_run(const Model& m, uint32_t rays) {
  PickQualityResult r;
  rt::SelectOptions opt;
  const uint32_t mid = g_frames / 2;
  std::vector<float> o, d;
  make_rays(m, mid, rays, &o, &d);
  rt::PickHit hit;
  for (int q = 0; q < 3; ++q) {
    auto inst = new_instance(m);
    rt::PickOptions po;
    po.after_change = rt::PickQuality(q);
    po.medium_after_rays_per_face = po.high_after_rays_per_face = 0;
    po.brute_force_rays = 0;  // every ray on the scene of quality q
    if (!inst->set_pick_options(po).ok()) throw std::runtime_error("set_pick_options failed");
    for (int k = 0; k < 4; ++k) inst->select(camera_at(m, mid, g_frames), opt);
    r.faces = inst->face_count();
    if (!inst->pick(o.data(), &d[0], 1e30f, &hit).ok()) throw std::runtime_error("pick failed");
    const double c0 = thread_cpu();
    for (uint32_t i = 0; i < rays; ++i) (void)inst->pick(o.data(), &d[3 * size_t(i)], 1e30f, &hit);
    const double cpu = thread_cpu() - c0;
    r.mrays[q] = rays / cpu / 1e6;
    for (uint32_t j = 1; j <= 3; ++j) {
      inst->select(camera_at(m, mid + j, g_frames), opt);
      const double t0 = thread_cpu();
      (void)inst->pick(o.data(), &d[0], 1e30f, &hit);
      r.update_ms[q] += 1e3 * (thread_cpu() - t0 - cpu / rays) / 3;
    }
  }
  auto inst = new_instance(m);
  for (int k = 0; k < 4; ++k) inst->select(camera_at(m, mid, g_frames), opt);
  {  // the initial LOW build, untimed (the default options would trace this ray by brute force)
    rt::PickOptions build;
    build.brute_force_rays = 0;
    if (!inst->set_pick_options(build).ok()) throw std::runtime_error("set_pick_options failed");
    (void)inst->pick(o.data(), &d[0], 1e30f, &hit);
    if (!inst->set_pick_options(rt::PickOptions{}).ok()) throw std::runtime_error("set_pick_options failed");
  }
  constexpr uint32_t kBatch = 1024;
  std::vector<rt::PickHit> hits(kBatch);
  const double c1 = thread_cpu();
  for (int pass = 0; pass < 10; ++pass)
    for (uint32_t b = 0; b < rays; b += kBatch) {
      const uint32_t n = std::min(kBatch, rays - b);
      (void)inst->pick_many(o.data(), 0, &d[3 * size_t(b)], n, 1e30f, hits.data());
      r.stream_rays += n;
    }
  r.stream_mrays = r.stream_rays / (thread_cpu() - c1) / 1e6;
  r.stream_end = inst->pick_stats();
  {
    const rt::PickOptions def;  // the count at which the defaults make their last upgrade
    const uint64_t last = uint64_t(
        std::ceil(double(std::max(def.medium_after_rays_per_face, def.high_after_rays_per_face)) * r.faces));
    uint64_t ramp = 0;
    const double c2 = thread_cpu();
    while (inst->pick_stats().rays_on_cut < last) {
      for (uint32_t i = 0; i < rays; ++i) (void)inst->pick(o.data(), &d[3 * size_t(i)], 1e30f, &hit);
      ramp += rays;
    }
    r.ramp_mrays = ramp ? ramp / (thread_cpu() - c2) / 1e6 : 0;
    r.ramp_rays = inst->pick_stats().rays_on_cut;
    r.steady_end = inst->pick_stats();
    // The peer's scene: positions and indices copied, the device configuration and build
    // quality pick.cpp uses for kHigh (runtime/src/pick.cpp, kDeviceConfig[1]).
    RTCDevice dev = rtcNewDevice("threads=1,max_spatial_split_replications=2");
    if (!dev) throw std::runtime_error("rtcNewDevice failed");
    RTCScene scene = rtcNewScene(dev);
    rtcSetSceneFlags(scene, RTC_SCENE_FLAG_DYNAMIC);
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
    RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_HIGH);
    const uint32_t stride = inst->hierarchy().vertex_stride(), vc = inst->vertex_count();
    std::vector<float> xyz(3 * size_t(vc) + 1);  // + 1: Embree reads 16 bytes at the last vertex
    for (uint32_t v = 0; v < vc; ++v)
      for (int k = 0; k < 3; ++k) xyz[3 * size_t(v) + k] = inst->vertices()[size_t(v) * stride + k];
    const std::vector<uint32_t> idx(inst->indices().begin(), inst->indices().end());
    rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, xyz.data(), 0, 12, vc);
    rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, idx.data(), 0, 12, inst->face_count());
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(scene);
    std::vector<double> ours, bare, ratio;
    for (int pass = 0; pass < PickQualityResult::kSteadyPasses; ++pass) {
      double m[2] = {};
      for (int k = 0; k < 2; ++k) {
        const bool peer = (k == 0) == (pass % 2 == 1);  // both orders
        uint64_t hits = 0;
        const double c3 = thread_cpu();
        if (peer) {
          for (uint32_t i = 0; i < rays; ++i) {
            RTCIntersectContext ctx;
            rtcInitIntersectContext(&ctx);
            RTCRayHit rh;
            rh.ray.org_x = o[0], rh.ray.org_y = o[1], rh.ray.org_z = o[2];
            rh.ray.dir_x = d[3 * size_t(i)], rh.ray.dir_y = d[3 * size_t(i) + 1], rh.ray.dir_z = d[3 * size_t(i) + 2];
            rh.ray.tnear = 0, rh.ray.tfar = 1e30f, rh.ray.time = 0, rh.ray.mask = ~0u, rh.ray.id = 0, rh.ray.flags = 0;
            rh.hit.geomID = rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(scene, &ctx, &rh);
            hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
          }
        } else {
          for (uint32_t i = 0; i < rays; ++i) {
            (void)inst->pick(o.data(), &d[3 * size_t(i)], 1e30f, &hit);
            hits += hit.hit;
          }
        }
        m[peer] = rays / (thread_cpu() - c3) / 1e6;
        (peer ? r.bare_hits : r.steady_hits) = hits;
      }
      ours.push_back(m[0]);
      bare.push_back(m[1]);
      ratio.push_back(m[0] / m[1]);
    }
    rtcReleaseScene(scene);
    rtcReleaseDevice(dev);
    const auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    r.steady_mrays = median(ours);
    r.bare_mrays = median(bare);
    r.steady_over_bare = median(ratio);
  }
  return r;
}

const char* quality_name(rt::PickQuality q) {
  return q == rt::PickQuality::kHigh ? "HIGH" : q == rt::PickQuality::kMedium ? "MEDIUM" : "LOW";
}

void bm_pick(benchmark::State& state, const std::string& mesh) {
  const Model& m = model(mesh);
  PickResult last;
  for (auto _ : state) {
    last = pick_run(m, 200000);
    state.SetIterationTime(last.cpu);
  }
  state.counters["Mrays/s"] = benchmark::Counter(double(last.rays) / 1e6, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["hit%"] = 100.0 * double(last.hits) / double(last.rays);
  state.counters["many_Mrays/s"] = double(last.rays) / last.cpu_many / 1e6;
  state.counters["pixel_Mrays/s"] = double(last.pixel_rays) / last.cpu_pixels / 1e6;
  state.counters["update_ms"] = last.update_ms;
  state.counters["faces"] = last.update_faces;
}

// ---- (d) memory ------------------------------------------------------------------------

struct MemoryResult {
  uint64_t mapped_arrays = 0, derived = 0, instance = 0;
  uint64_t tables = 0;  // LoadOptions::lod_position_tables, not in `derived`
};

/// The arrays a flat file holds and the runtime reads in place (docs/format.md), computed
/// from the counts; `file_bytes` adds the header, the section table and the padding.
uint64_t mapped_array_bytes(const rt::Hierarchy& h) {
  const uint64_t N = h.node_count(), W = h.wedge_count(), F = h.face_count(), I = h.interior_count();
  const uint64_t attr_floats = h.vertex_stride() - 3;
  uint64_t b = 0;
  b += N * (3 + 1 + 4 + 4) * 4;  // positions, error_bound, sphere, cone
  b += N * (2 + 1) * 4 + I * 4;  // children, parent, order
  b += W * (1 + 1) * 4;          // wedge_node, wedge_parent
  b += W * attr_floats * 4;      // wedge attributes (joints are 16-bit: an upper bound)
  b += F * (3 + 1 + 1) * 4;      // corners, face_material, face_death
  return b;
}

MemoryResult memory_of(const Model& m) {
  MemoryResult r;
  r.mapped_arrays = mapped_array_bytes(*m.h_plain);
  r.derived = m.h_plain->memory_bytes();  // mapped: derived arrays only
  r.tables = m.h->memory_bytes() - r.derived;
  const int64_t before = allocated_bytes();
  {
    auto inst = new_instance(m, false);
    r.instance = uint64_t(allocated_bytes() - before);
  }
  return r;
}

void bm_instance_create(benchmark::State& state, const std::string& mesh) {
  const Model& m = model(mesh);
  for (auto _ : state) {
    const double c0 = thread_cpu();
    auto inst = new_instance(m);
    state.SetIterationTime(thread_cpu() - c0);
    benchmark::DoNotOptimize(inst.get());
  }
  const MemoryResult mem = memory_of(m);
  state.counters["B/node_shared"] = double(mem.mapped_arrays + mem.derived) / m.h->node_count();
  state.counters["B/node_inst"] = double(mem.instance) / m.h->node_count();
}

// ---- registration and report -----------------------------------------------------------

std::vector<std::string> meshes() {
  std::vector<std::string> v = {"stanford-bunny.obj"};
  if (!g_quick) v.push_back(kBigMesh);
  return v;
}

void register_benchmarks() {
  for (const std::string& mesh : meshes()) {
    const std::string name = short_name(mesh);
    const bool big = mesh == kBigMesh;
    auto* b = benchmark::RegisterBenchmark(("slider/" + name).c_str(), [mesh](benchmark::State& s) { bm_slider(s, mesh); });
    b->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(big ? 2 : 5);
    b = benchmark::RegisterBenchmark(("fly/" + name + "/incremental").c_str(),
                                     [mesh](benchmark::State& s) { bm_fly(s, mesh, false); });
    b->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(big ? 1 : 3);
    b = benchmark::RegisterBenchmark(("fly/" + name + "/incremental_full_pass").c_str(),
                                     [mesh](benchmark::State& s) { bm_fly(s, mesh, false, 0); });
    b->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(1);
    b = benchmark::RegisterBenchmark(("fly/" + name + "/incremental_auto").c_str(),
                                     [mesh](benchmark::State& s) { bm_fly(s, mesh, false, 2); });
    b->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(1);
    b = benchmark::RegisterBenchmark(("fly/" + name + "/scratch").c_str(),
                                     [mesh](benchmark::State& s) { bm_fly(s, mesh, true); });
    b->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(1);
    b = benchmark::RegisterBenchmark(("pick/" + name).c_str(), [mesh](benchmark::State& s) { bm_pick(s, mesh); });
    b->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(big ? 1 : 3);
    b = benchmark::RegisterBenchmark(("instance_create/" + name).c_str(),
                                     [mesh](benchmark::State& s) { bm_instance_create(s, mesh); });
    b->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(big ? 2 : 5);
  }
}

void run_report() {
  std::printf("\nruntime report (single thread; times are thread CPU unless marked wall; frames=%u, "
              "1920x1080, fov 60 deg, tau 1 px, hysteresis 0.25; ids %s)\n",
              g_frames,
              g_dfs_ids           ? "depth-first"
              : g_dfs_build_order ? "depth-first, interior nodes in build order"
              : g_streaming_ids   ? "streaming"
                                  : "build order");
  for (const std::string& mesh : meshes()) {
    const Model& m = model(mesh);
    const rt::Hierarchy& h = *m.h;
    std::printf("\nmodel %-14s faces %8u vertices %8u nodes %8u leaves %8u interior %8u wedges %8u stride %u "
                "build %.2f s  file %llu B  mapped %s\n",
                m.name.c_str(), m.mesh_faces, m.mesh_vertices, h.node_count(), h.leaf_count(), h.interior_count(),
                h.wedge_count(), h.vertex_stride(), m.build_seconds, (unsigned long long)m.file_bytes,
                h.mapped() ? "yes" : "no");

    auto inst = new_instance(m);
    SliderResult best;
    for (int k = 0; k < 3; ++k) {
      SliderResult s = slider_sweep(*inst);
      if (k == 0 || s.cpu < best.cpu) best = s;
    }
    const double mops = best.ops / best.cpu / 1e6;
    std::printf("(a) slider      ops %9llu  cpu %8.2f ms  wall %8.2f ms  refresh %6.2f ms  %6.3f Mops/s  "
                "(best of 3; target 10: %.3fx %s)\n",
                (unsigned long long)best.ops, 1e3 * best.cpu, 1e3 * best.wall, 1e3 * best.refresh_cpu, mops,
                mops / 10.0, mops >= 10 ? "met" : "NOT met");
    {
      // The same sweep as an editor drags it: 64 positions per call, refresh() after each.
      const uint32_t I = h.interior_count();
      inst->set_lod_position(I);
      (void)inst->refresh();
      uint64_t ops = 0;
      const double c0 = thread_cpu();
      for (int dir = 0; dir < 2; ++dir)
        for (uint32_t k = 0; k < I;) {
          k = std::min(I, k + 64);
          const rt::SelectStats st = inst->set_lod_position(dir == 0 ? I - k : k);
          ops += uint64_t(st.splits) + st.collapses;
          (void)inst->refresh();
        }
      const double cpu = thread_cpu() - c0;
      // And the general operations (a hierarchy loaded without the tables), one sweep.
      auto plain = new_instance(m, false);
      const SliderResult g = slider_sweep(*plain);
      std::printf("(a) slider drag ops %9llu  cpu %8.2f ms  %6.3f Mops/s (64 positions + refresh per call);  "
                  "without tables %6.3f Mops/s (one sweep)\n",
                  (unsigned long long)ops, 1e3 * cpu, double(ops) / cpu / 1e6, double(g.ops) / g.cpu / 1e6);
    }
    {
      // An editor's drag (Instance::set_position_overrides): at the middle LOD position, a
      // new override for `count` random nodes, then refresh(), 20 times each; in the slider
      // layout (right after set_lod_position with tables: one pass over the vertex slots)
      // and in the general layout (after one split: per-node vertex lists).
      const uint32_t I = h.interior_count();
      std::mt19937 rng(9);
      std::printf("(e) overrides  ");
      for (int layout = 0; layout < 2; ++layout)
        for (uint32_t count : {100u, 10000u}) {
          inst->set_lod_position(I / 2);
          if (layout == 1) (void)inst->split(rt::NodeId(inst->front()[0]));
          (void)inst->refresh();
          std::vector<uint32_t> nodes(count);
          std::vector<float> xyz(3 * size_t(count));
          double cpu = 0;
          for (int rep = 0; rep < 20; ++rep) {
            for (uint32_t i = 0; i < count; ++i) {
              nodes[i] = uint32_t(rng() % h.node_count());
              for (int k = 0; k < 3; ++k) xyz[3 * size_t(i) + k] = m.center[k] + 1e-3f * m.radius * float(rng() % 100);
            }
            const double c0 = thread_cpu();
            if (!inst->set_position_overrides(nodes, xyz)) throw std::runtime_error("set_position_overrides failed");
            (void)inst->refresh();
            cpu += thread_cpu() - c0;
          }
          inst->clear_position_overrides();
          std::printf("%s %5u nodes %7.3f ms  ", layout == 0 ? "slider layout" : "general layout", count,
                      1e3 * cpu / 20);
        }
      std::printf("(set + refresh, mean of 20)\n");
      inst->set_lod_position(I);
      (void)inst->refresh();
    }

    double auto_mean = 0;
    for (int mode = 0; mode < 4; ++mode) {
      // 0: incremental (settled nodes skipped), 1: incremental with the full pass, 2: the
      // default options (auto_skip), 3: scratch.
      const bool scratch = mode == 3;
      FlyResult r = fly(m, *inst, scratch, g_frames, mode == 1 ? 0 : mode == 2 ? 2 : 1);
      const double mean = r.mean(r.cpu_ms);
      std::printf("(b) fly %-11s mean %7.3f ms  p99 %7.3f ms  (wall mean %7.3f p99 %7.3f)  faces %9.0f  "
                  "vertices %9.0f  changes %8.1f  refused %6.1f  front %8.0f  skipped %8.0f  screened %8.0f /frame",
                  mode == 0 ? "incremental" : mode == 1 ? "full-pass" : mode == 2 ? "auto" : "scratch", mean, FlyResult::p99(r.cpu_ms),
                  r.mean(r.wall_ms), FlyResult::p99(r.wall_ms), r.faces, r.vertices, r.changes, r.refused, r.front,
                  r.skipped, r.screened);
      std::printf("  fold checks %7.1f  remembered %6.1f  unresolved %6.1f  forced %6.1f", r.checks, r.remembered,
                  r.unresolved, r.forced);
      if (g_tau_audit) std::printf("  above tau %6.1f (max %.1f px)", r.over_tau, r.max_px);
      if (mode == 0) std::printf("  (target 1 ms: %.3fx %s)", mean / 1.0, mean <= 1.0 ? "met" : "NOT met");
      std::printf("\n");
      if (mode == 2) auto_mean = mean;
    }
    if (m.h_cluster) {
      const ClusterFly c = fly_cluster(m, g_frames);
      const double mean = c.r.mean(c.r.cpu_ms);
      std::printf("(b) fly cluster-cut S %u: mean %7.3f ms  p99 %7.3f ms  (wall mean %7.3f p99 %7.3f)  faces %9.0f  "
                  "steps %8.1f  clusters changed %7.1f of %.0f  front %8.0f  forced steps %6.1f  fold tests %8.1f /frame; "
                  "tables %.2f s at load; %.2fx faster than the per-node auto cut above  (target 1 ms: %.3fx %s)\n",
                  g_cluster_leaves, mean, FlyResult::p99(c.r.cpu_ms), c.r.mean(c.r.wall_ms), FlyResult::p99(c.r.wall_ms),
                  c.r.faces, c.r.changes, c.clusters_changed, c.clusters, c.r.front, c.r.forced, c.r.checks,
                  m.cluster_tables_seconds, auto_mean / mean, mean, mean <= 1.0 ? "met" : "NOT met");
    }

    const PickResult p = pick_run(m, 200000);
    const double mrays = p.rays / p.cpu / 1e6;
    const double mrays_many = p.rays / p.cpu_many / 1e6;
    const double mrays_pixels = p.pixel_rays / p.cpu_pixels / 1e6;
    std::printf("(c) pick        rays %8llu  hit %5.1f%%  pick %6.3f Mrays/s  pick_many %6.3f Mrays/s (hit %5.1f%%)  "
                "embree update %7.3f ms at %.0f faces; first pick after a cut change with the default options "
                "(brute force) %7.3f ms\n",
                (unsigned long long)p.rays, 100.0 * double(p.hits) / double(p.rays), mrays, mrays_many,
                100.0 * double(p.hits_many) / double(p.rays), p.update_ms, p.update_faces, p.brute_ms);
    std::printf("(c) pick scene  default options: pick() rays on %s (%llu upgrades), pick_many on %s (%llu upgrades); "
                "update = %s build\n",
                quality_name(p.after_pick.quality), (unsigned long long)p.after_pick.upgrades,
                quality_name(p.after_many.quality), (unsigned long long)p.after_many.upgrades,
                quality_name(rt::PickOptions{}.after_change));
    const PickQualityResult pq = pick_quality_run(m, 200000);
    std::printf("(c) pick quality at %u faces, pick() Mrays/s / update ms: LOW %6.3f / %7.2f  MEDIUM %6.3f / %7.2f  "
                "HIGH %6.3f / %7.2f  (target 5 Mrays/s: best %.3fx)\n",
                pq.faces, pq.mrays[0], pq.update_ms[0], pq.mrays[1], pq.update_ms[1], pq.mrays[2], pq.update_ms[2],
                std::max({pq.mrays[0], pq.mrays[1], pq.mrays[2]}) / 5.0);
    std::printf("(c) pick stream %llu rays, pick_many x1024 on one cut, default options: %6.3f Mrays/s incl. %llu "
                "upgrades, ends on %s\n",
                (unsigned long long)pq.stream_rays, pq.stream_mrays, (unsigned long long)pq.stream_end.upgrades,
                quality_name(pq.stream_end.quality));
    const double steady = pq.steady_mrays;
    std::printf("(c) pick steady %llu rays on one cut (%.0f per face) until the default options reached %s (%llu "
                "upgrades; %6.3f Mrays/s over them after the stream, rebuilds included), then pick() %6.3f Mrays/s  "
                "(the target's figure; target 5 Mrays/s: %.3fx %s)  median of %d passes; bare rtcIntersect1 on a copy "
                "%6.3f Mrays/s, pick() / bare %5.3f (hits %llu / %llu)\n",
                (unsigned long long)pq.ramp_rays, double(pq.ramp_rays) / pq.faces, quality_name(pq.steady_end.quality),
                (unsigned long long)pq.steady_end.upgrades, pq.ramp_mrays, steady, steady / 5.0,
                steady >= 5 ? "met" : "NOT met", PickQualityResult::kSteadyPasses, pq.bare_mrays, pq.steady_over_bare,
                (unsigned long long)pq.steady_hits, (unsigned long long)pq.bare_hits);
    std::printf("(c) pick_pixels rays %8llu  hit %5.1f%%  %6.3f Mrays/s at %u faces (whole 1920x1080 viewport of frame "
                "%u, 1.2 radii; 4x4 packets)  (target 5 Mrays/s: %.3fx %s)\n",
                (unsigned long long)p.pixel_rays, 100.0 * double(p.pixel_hits) / double(p.pixel_rays), mrays_pixels,
                p.pixel_faces, g_frames / 3,
                mrays_pixels / 5.0, mrays_pixels >= 5 ? "met" : "NOT met");

    const MemoryResult mem = memory_of(m);
    // Active figures at the mean cut of the incremental fly-through.
    FlyResult r = fly(m, *inst, false, std::min<uint32_t>(g_frames, 60));
    const double shared = double(mem.mapped_arrays + mem.derived);
    std::printf("(d) memory      shared %llu B (mapped arrays %llu + derived %llu) = %.1f B/node, %.1f B/leaf  "
                "instance %llu B = %.1f B/node, %.1f B/original face; at %.0f active faces / %.0f active vertices: "
                "%.1f B/active face, %.1f B/active vertex  (Hoppe 1998: 48 B/vertex + 60 B/active vertex)\n",
                (unsigned long long)(mem.mapped_arrays + mem.derived), (unsigned long long)mem.mapped_arrays,
                (unsigned long long)mem.derived, shared / h.node_count(), shared / h.leaf_count(),
                (unsigned long long)mem.instance, double(mem.instance) / h.node_count(),
                double(mem.instance) / h.face_count(), r.faces, r.vertices, double(mem.instance) / r.faces,
                double(mem.instance) / r.vertices);
    std::printf("(d) slider tables %llu B = %.1f B/node, %.1f B/interior node, built in %.3f s at load "
                "(LoadOptions::lod_position_tables; not in the figures above)\n",
                (unsigned long long)mem.tables, double(mem.tables) / h.node_count(),
                double(mem.tables) / h.interior_count(), m.tables_seconds);
    std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  bool timing = true, report = true;
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0) {
      g_quick = true;
    } else if (std::strncmp(argv[i], "--frames=", 9) == 0) {
      g_frames = uint32_t(std::max(10, std::atoi(argv[i] + 9)));
    } else if (std::strncmp(argv[i], "--cluster-leaves=", 17) == 0) {
      g_cluster_leaves = uint32_t(std::max(0, std::atoi(argv[i] + 17)));
    } else if (std::strcmp(argv[i], "--dfs-ids") == 0) {
      g_dfs_ids = true;
    } else if (std::strcmp(argv[i], "--build-order-ids") == 0) {
      g_build_order_ids = true;
    } else if (std::strcmp(argv[i], "--no-screen") == 0) {
      g_no_screen = true;
    } else if (std::strcmp(argv[i], "--tau-audit") == 0) {
      g_tau_audit = true;
    } else if (std::strncmp(argv[i], "--visit-fraction=", 17) == 0) {
      g_visit_fraction = float(std::atof(argv[i] + 17));
    } else if (std::strcmp(argv[i], "--dfs-build-order") == 0) {
      g_dfs_build_order = true;
    } else if (std::strcmp(argv[i], "--twin") == 0) {
      g_twin = true;
    } else if (std::strcmp(argv[i], "--probe-pass") == 0) {
      g_probe_pass = true;
    } else if (std::strcmp(argv[i], "--streaming-ids") == 0) {
      g_streaming_ids = true;
    } else if (std::strcmp(argv[i], "--report-only") == 0) {
      timing = false;
    } else if (std::strcmp(argv[i], "--no-report") == 0) {
      report = false;
    } else {
      argv[kept++] = argv[i];
    }
  }
  argc = kept;
  // --build-order-ids and --streaming-ids (which renumbers again) skip the depth-first pass;
  // --dfs-build-order replaces it.
  if (g_build_order_ids || g_streaming_ids || g_dfs_build_order) g_dfs_ids = false;
  install_allocation_counting();
  register_benchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  try {
    if (timing) {
      benchmark::ConsoleReporter reporter(isatty(fileno(stdout)) ? benchmark::ConsoleReporter::OO_ColorTabular
                                                                 : benchmark::ConsoleReporter::OO_Tabular);
      benchmark::RunSpecifiedBenchmarks(&reporter);
    }
    if (report) run_report();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semisimp_bench_runtime: %s\n", e.what());
    return 1;
  }
  benchmark::Shutdown();
  return 0;
}
