// Simplification benchmark (issue 3): our full hierarchy build against meshoptimizer's
// meshopt_simplify and OpenMesh's Decimater with ModQuadric, all in the same run, on the
// same meshes and face targets.
//
// Two parts, both printed by this executable:
//  1. Google Benchmark cases, one per method × mesh (× target for the peers), timing the
//     algorithm proper (manual time, see CoreStats) with a rate counter Mtri/s = million
//     input triangles per second; then a throughput summary with our ratios to the peers.
//     Ours is timed building the whole hierarchy (every collapse, to one root per component),
//     which is more work than any single peer run to 10% or 1%.
//  2. A quality report, fixed format, one line per method × mesh × target: output faces,
//     Hausdorff and RMS (measure_distance, Metro-style, absolute and relative to the input's
//     bounding-box diagonal) and peak extra memory per input triangle (allocation counter,
//     see allocation_counter.cpp). Its figures are the same on every run.
//
// Flags (besides Google Benchmark's own): --threads=N caps TBB for the measured methods
// (default 1: the single-threaded figure the issue asks for); --report-only skips part 1;
// --no-report skips part 2; --quick leaves the generated 1M-triangle mesh out; --wall
// reports wall time even single-threaded (see reported_seconds).
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench_support.h"

namespace {

using namespace semisimp;
using namespace semisimp::bench;

uint32_t g_threads = 1;
bool g_quick = false;
bool g_wall = false;

/// The time a benchmark reports: single-threaded runs use the calling thread's CPU time
/// (the machine this runs on is shared, and wall time there includes waiting for a core);
/// multi-threaded runs, or --wall, use wall time.
double reported_seconds(const CoreStats& s) {
  return g_threads == 1 && !g_wall ? s.thread_cpu_seconds : s.seconds;
}

const char* kBigMesh = "bunny-loop2";  // the bunny Loop-subdivided twice: 1,111,216 triangles

std::unique_ptr<tbb::global_control> limit_threads() {
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, g_threads);
}

std::string short_name(const std::string& file) { return file.substr(0, file.find('.')); }

/// A face target: a fraction of the input's faces, or a fixed count.
struct Target {
  std::string label;
  double fraction = 0;
  uint32_t faces = 0;
  uint32_t for_mesh(const BenchMesh& m) const {
    return faces ? faces : std::max<uint32_t>(4, uint32_t(std::lround(m.faces() * fraction)));
  }
};
const std::vector<Target> kTargets = {{"10%", 0.10, 0}, {"1%", 0.01, 0}};

void set_counters(benchmark::State& state, const BenchMesh& m, uint32_t out_faces) {
  state.counters["Mtri/s"] = benchmark::Counter(m.faces() / 1e6, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["in_faces"] = m.faces();
  state.counters["out_faces"] = out_faces;
}

void bm_ours_build(benchmark::State& state, const std::string& mesh) {
  if (!ours_available()) {
    state.SkipWithError("the hierarchy builder is not in the library yet");
    return;
  }
  const BenchMesh& m = bench_mesh(mesh);
  auto limit = limit_threads();
  for (auto _ : state) {
    CoreStats s;
    auto h = ours_build(m, &s);
    state.SetIterationTime(reported_seconds(s));
    benchmark::DoNotOptimize(h.get());
  }
  set_counters(state, m, 0);
}

void bm_meshopt(benchmark::State& state, const std::string& mesh, const Target& target) {
  const BenchMesh& m = bench_mesh(mesh);
  auto limit = limit_threads();
  uint32_t out_faces = 0;
  for (auto _ : state) {
    CoreStats s;
    out_faces = meshopt_simplify_to(m, target.for_mesh(m), &s).face_count();
    state.SetIterationTime(reported_seconds(s));
  }
  set_counters(state, m, out_faces);
}

void bm_openmesh(benchmark::State& state, const std::string& mesh, const Target& target) {
  const BenchMesh& m = bench_mesh(mesh);
  auto limit = limit_threads();
  uint32_t out_faces = 0;
  for (auto _ : state) {
    CoreStats s;
    out_faces = openmesh_decimate_to(m, target.for_mesh(m), &s).face_count();
    state.SetIterationTime(reported_seconds(s));
  }
  set_counters(state, m, out_faces);
}

void register_benchmarks() {
  std::vector<std::string> meshes = {"stanford-bunny.obj"};
  if (!g_quick) meshes.push_back(kBigMesh);
  for (const std::string& mesh : meshes) {
    // The 1M mesh runs a fixed, small number of times: OpenMesh alone takes tens of seconds.
    const bool big = mesh == kBigMesh;
    const std::string name = short_name(mesh);
    auto* b = benchmark::RegisterBenchmark(("ours_build/" + name).c_str(),
                                           [mesh](benchmark::State& s) { bm_ours_build(s, mesh); });
    b->UseManualTime()->Unit(benchmark::kMillisecond);
    if (big) b->Iterations(2);
    for (const Target& t : kTargets) {
      b = benchmark::RegisterBenchmark(("meshopt/" + name + "/" + t.label).c_str(),
                                       [mesh, t](benchmark::State& s) { bm_meshopt(s, mesh, t); });
      b->UseManualTime()->Unit(benchmark::kMillisecond);
      if (big) b->Iterations(2);
      b = benchmark::RegisterBenchmark(("openmesh/" + name + "/" + t.label).c_str(),
                                       [mesh, t](benchmark::State& s) { bm_openmesh(s, mesh, t); });
      b->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(1);
    }
  }
}

/// Console output as usual, plus each run's Mtri/s kept for the summary.
class RecordingReporter : public benchmark::ConsoleReporter {
 public:
  // A reporter passed in is not configured by --benchmark_color: colour only on a terminal,
  // so that redirected output diffs cleanly.
  RecordingReporter() : ConsoleReporter(isatty(fileno(stdout)) ? OO_ColorTabular : OO_Tabular) {}
  std::map<std::string, double> rate;  // by registered name
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      auto it = r.counters.find("Mtri/s");
      if (!r.error_occurred && it != r.counters.end()) rate[r.run_name.function_name] = it->second.value;
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

void print_throughput_summary(const RecordingReporter& rep) {
  std::printf("\nthroughput summary (Mtri/s of input, threads=%u, %s time; ours = full hierarchy build)\n", g_threads,
              g_threads == 1 && !g_wall ? "thread CPU" : "wall");
  std::printf("%-15s %10s %12s %11s %13s %12s %14s %14s\n", "mesh", "ours_build", "meshopt/10%", "meshopt/1%",
              "openmesh/10%", "openmesh/1%", "ours/meshopt", "ours/openmesh");
  for (const auto& [name, ours] : rep.rate) {
    if (name.rfind("ours_build/", 0) != 0) continue;
    const std::string mesh = name.substr(std::strlen("ours_build/"));
    auto get = [&](const std::string& key) {
      auto it = rep.rate.find(key);
      return it == rep.rate.end() ? 0.0 : it->second;
    };
    double mo10 = get("meshopt/" + mesh + "/10%"), mo1 = get("meshopt/" + mesh + "/1%");
    double om10 = get("openmesh/" + mesh + "/10%"), om1 = get("openmesh/" + mesh + "/1%");
    // Against the peer's faster run, so the ratio never flatters us.
    double mo = std::max(mo10, mo1), om = std::max(om10, om1);
    std::printf("%-15s %10.3f %12.3f %11.3f %13.3f %12.3f %14.3f %14.3f\n", mesh.c_str(), ours, mo10, mo1, om10, om1,
                mo > 0 ? ours / mo : 0.0, om > 0 ? ours / om : 0.0);
  }
  std::printf("targets on %s: ours/meshopt >= 0.5, ours/openmesh >= 10\n", short_name(kBigMesh).c_str());
}

// ---- quality report ------------------------------------------------------------------

struct Row {
  std::string method, mesh, target;
  uint32_t in_faces = 0, target_faces = 0, out_faces = 0;
  SurfaceDistance d;
  double bytes_per_tri = 0;
  uint32_t refused = 0;
};

void print_row(const Row& r) {
  std::printf("%-8s %-15s %-4s %8u %7u %8u %12.6e %10.3e %12.6e %10.3e %8.1f %7u\n", r.method.c_str(),
              r.mesh.c_str(), r.target.c_str(), r.in_faces, r.target_faces, r.out_faces, r.d.hausdorff,
              r.d.diagonal > 0 ? r.d.hausdorff / r.d.diagonal : 0.0, r.d.rms,
              r.d.diagonal > 0 ? r.d.rms / r.d.diagonal : 0.0, r.bytes_per_tri, r.refused);
  std::fflush(stdout);
}

Row make_row(const char* method, const BenchMesh& m, const Target& t, const Mesh& out, const CoreStats& s) {
  Row r;
  r.method = method;
  r.mesh = short_name(m.name);
  r.target = t.label;
  r.in_faces = m.faces();
  r.target_faces = t.for_mesh(m);
  r.out_faces = out.face_count();
  // Measured with every core: measure_distance is deterministic whatever the thread count.
  r.d = measure_distance(m.mesh, out);
  r.bytes_per_tri = double(s.peak_bytes) / m.faces();
  r.refused = s.refused_faces;
  return r;
}

void run_quality_report() {
  std::vector<std::string> meshes = {"cow.obj",   "stanford-bunny.obj", "horse.ply",  "spot.obj",
                                     "fandisk.obj", "teapot.obj",       "suzanne.obj"};
  if (!g_quick) meshes.push_back(kBigMesh);

  std::printf("\nquality report (threads=%u; distances by measure_distance, default options, seed 1)\n", g_threads);
  std::printf("%-8s %-15s %-4s %8s %7s %8s %12s %10s %12s %10s %8s %7s\n", "method", "mesh", "tgt", "in_faces",
              "target", "out_fc", "hausdorff", "hd/diag", "rms", "rms/diag", "B/tri", "refused");
  std::vector<Row> rows;
  for (const std::string& name : meshes) {
    const BenchMesh& m = bench_mesh(name);
    std::vector<Target> targets = kTargets;
    if (name == "cow.obj") targets.push_back({"588", 0, 588});  // the paper's figure 9

    if (ours_available()) {
      // "ours" gets the model as imported (attributes weigh in the collapse cost, as they
      // do for a user); "ours-pos" gets what the peers get, positions only, so the two rows
      // separate the price of attribute preservation from the geometric quality. The
      // verdict below uses "ours".
      BenchMesh positions_only{m.name, indexed_mesh(m.mesh.positions, m.indices), m.indices};
      const bool has_attributes = m.mesh.attributes != 0 || m.mesh.wedge_count() != m.mesh.vertex_count();
      for (const BenchMesh* input : {&m, static_cast<const BenchMesh*>(&positions_only)}) {
        if (input == &positions_only && !has_attributes) break;
        CoreStats s;
        std::unique_ptr<OursHierarchy> h;
        {
          auto limit = limit_threads();
          h = ours_build(*input, &s);
        }
        for (const Target& t : targets) {
          rows.push_back(make_row(input == &m ? "ours" : "ours-pos", m, t, h->extract(t.for_mesh(m)), s));
          print_row(rows.back());
        }
      }
    } else {
      std::printf("%-8s %-15s n/a: the hierarchy builder is not in the library yet\n", "ours", short_name(name).c_str());
    }
    for (const Target& t : targets) {
      CoreStats s;
      Mesh out;
      {
        auto limit = limit_threads();
        out = meshopt_simplify_to(m, t.for_mesh(m), &s);
      }
      rows.push_back(make_row("meshopt", m, t, out, s));
      print_row(rows.back());
    }
    for (const Target& t : targets) {
      CoreStats s;
      Mesh out;
      {
        auto limit = limit_threads();
        out = openmesh_decimate_to(m, t.for_mesh(m), &s);
      }
      rows.push_back(make_row("openmesh", m, t, out, s));
      print_row(rows.back());
    }
  }

  // Verdict per mesh and target: ours against the better peer on each figure.
  std::printf("\nerror target: ours <= best peer (Hausdorff and RMS separately)\n");
  std::printf("%-15s %-4s %12s %-8s %12s %-4s %12s %-8s %12s %-4s\n", "mesh", "tgt", "best_hd", "by", "ours_hd", "met",
              "best_rms", "by", "ours_rms", "met");
  uint32_t met = 0, checked = 0;
  for (const Row& a : rows) {
    if (a.method != "meshopt") continue;
    const Row* peer_hd = &a;
    const Row* peer_rms = &a;
    const Row* ours = nullptr;
    for (const Row& b : rows) {
      if (b.mesh != a.mesh || b.target != a.target) continue;
      if (b.method == "ours") ours = &b;
      if (b.method == "openmesh") {
        if (b.d.hausdorff < peer_hd->d.hausdorff) peer_hd = &b;
        if (b.d.rms < peer_rms->d.rms) peer_rms = &b;
      }
    }
    auto verdict = [&](bool ok) {
      if (!ours) return "n/a";
      ++checked;
      met += ok;
      return ok ? "yes" : "NO";
    };
    const char* hd_met = verdict(ours && ours->d.hausdorff <= peer_hd->d.hausdorff);
    const char* rms_met = verdict(ours && ours->d.rms <= peer_rms->d.rms);
    auto figure = [&](double v) {
      char text[32];
      std::snprintf(text, sizeof text, "%12.6e", v);
      return ours ? std::string(text) : std::string(12 - 1, ' ') + "-";
    };
    std::printf("%-15s %-4s %12.6e %-8s %s %-4s %12.6e %-8s %s %-4s\n", a.mesh.c_str(), a.target.c_str(),
                peer_hd->d.hausdorff, peer_hd->method.c_str(), figure(ours ? ours->d.hausdorff : 0).c_str(), hd_met,
                peer_rms->d.rms, peer_rms->method.c_str(), figure(ours ? ours->d.rms : 0).c_str(), rms_met);
  }
  std::printf("error targets met: %u of %u\n", met, checked);
}

}  // namespace

int main(int argc, char** argv) {
  bool report = true, timing = true;
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--threads=", 10) == 0) {
      g_threads = uint32_t(std::max(1, std::atoi(argv[i] + 10)));
    } else if (std::strcmp(argv[i], "--report-only") == 0) {
      timing = false;
    } else if (std::strcmp(argv[i], "--no-report") == 0) {
      report = false;
    } else if (std::strcmp(argv[i], "--wall") == 0) {
      g_wall = true;
    } else if (std::strcmp(argv[i], "--quick") == 0) {
      g_quick = true;
    } else {
      argv[kept++] = argv[i];
    }
  }
  argc = kept;
  install_allocation_counting();
  register_benchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  try {
    if (timing) {
      RecordingReporter reporter;
      benchmark::RunSpecifiedBenchmarks(&reporter);
      print_throughput_summary(reporter);
    }
    if (report) run_quality_report();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semisimp_bench_simplify: %s\n", e.what());
    return 1;
  }
  benchmark::Shutdown();
  return 0;
}
