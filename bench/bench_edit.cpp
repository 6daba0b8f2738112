// Edit-session benchmark (issue 6 items 4 and 5, issue 7 item 6): the cost of one order edit on a hierarchy
// built once per model, and the paper's two order-manipulation cases, automatic against
// edited, region by region.
//
// Cases (Google Benchmark, CPU time of the calling thread; each edit is undone outside the
// timed region so every iteration starts from the automatic order):
//  * reorder: a refining reordering (a random node delayed by 10% of the order list) then a
//    simplifying one (a random node advanced by 10%), alternately;
//  * refine / simplify: local refinement or simplification of the cut nodes in a sphere of
//    5% of the diagonal around a random vertex, at the position of 10% of the faces;
//  * preserve: the same selection kept visible from 10% of the faces down to 1%;
//  * move-direct / move-attenuated: one cut node of that selection moved with full
//    propagation (neighbours within 3 edges, ancestors to the root, descendants direct or
//    attenuated; issue 7 item 6). The session's one-off vertex-face lists are built before;
//  * segment: the cut nodes in a sphere of 15% of the diagonal, at 10% of the faces, made a
//    patch and the hierarchy above the cut rebuilt (issue 8 item 5);
//  * segment-10k: a patch of about 10k cut faces (the "10k-face patch"): at the
//    position of max(30% of the faces, 20k faces), the cut nodes in the smallest sphere
//    around a fixed vertex (grown by 10% steps) whose cut faces number at least 10k.
//  Both segment cases report build_ms, the CPU time of the model's full build_hierarchy in
//  the same run, for the "no more than its full build time".
// Meshes: the cow, the Stanford bunny and bunny-loop2 (the bunny Loop-subdivided twice,
// 1.1M triangles; left out with --quick).
//
// Report (printed after the cases; --report-only skips them): for each script in
// bench/edits, the faces of the cut inside each selected sphere (face centroid inside) and
// the Metro Hausdorff distance restricted to the region (the larger of: original faces with
// centroid inside to the whole cut, cut faces with centroid inside to the whole original), automatic order against the edited order, at the script's
// final face count; plus the whole model's Hausdorff distance.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "bench_support.h"

namespace {

using namespace semisimp;
using namespace semisimp::bench;

bool g_quick = false;

struct Model {
  Mesh mesh;
  Hierarchy h;
  std::unique_ptr<EditSession> session;
  float diagonal = 1;
  double build_cpu_ms = 0;  // the full build_hierarchy, process CPU time (for the segment cases)
};

Model& model(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Model>> cache;
  auto& slot = cache[name];
  if (!slot) {
    slot = std::make_unique<Model>();
    slot->mesh = bench_mesh(name).mesh;
    const std::clock_t t0 = std::clock();
    slot->h = build_hierarchy(slot->mesh);
    slot->build_cpu_ms = 1000.0 * double(std::clock() - t0) / CLOCKS_PER_SEC;
    slot->diagonal = compute_stats(slot->mesh).diagonal();
    slot->session = std::make_unique<EditSession>(slot->mesh, slot->h);
  }
  return *slot;
}

std::vector<std::string> meshes() {
  std::vector<std::string> v = {"cow.obj", "stanford-bunny.obj"};
  if (!g_quick) v.push_back("bunny-loop2");
  return v;
}

void BM_Reorder(benchmark::State& state, std::string name) {
  Model& m = model(name);
  EditSession& s = *m.session;
  std::mt19937 rng(1);
  const uint32_t n = s.max_position(), step = std::max<uint32_t>(1, n / 10);
  uint64_t ops = 0;
  for (auto _ : state) {
    NodeId node = s.hierarchy().order[rng() % n];
    uint32_t i = s.order_index(node);
    uint32_t k = (ops & 1) ? (i > step ? i - step : 0) : std::min(n - 1, i + step);
    benchmark::DoNotOptimize(s.reorder(node, k));
    state.PauseTiming();
    s.undo();
    state.ResumeTiming();
    ++ops;
  }
  state.counters["list"] = double(n);
  state.counters["window"] = double(step);
}

// A selection: the cut nodes in a sphere of 5% of the diagonal around a random vertex, at
// the position of 10% of the faces.
std::vector<NodeId> some_selection(Model& m, std::mt19937& rng, float radius = 0.05f) {
  EditSession& s = *m.session;
  s.set_position(s.resolve(LodTarget::faces(m.mesh.face_count() / 10)));
  uint32_t v = rng() % m.mesh.vertex_count();
  return s.select_sphere(&m.mesh.positions[3 * size_t(v)], radius * m.diagonal, SelectMode::kPatches);
}

enum class Op { kRefine, kSimplify, kPreserve, kMove, kMoveAttenuated, kSegment };

void BM_Edit(benchmark::State& state, std::string name, Op op) {
  Model& m = model(name);
  EditSession& s = *m.session;
  std::mt19937 rng(2);
  double selected = 0, iterations = 0;
  if (op == Op::kMove || op == Op::kMoveAttenuated) {  // the session's one-off set-up (adjacency)
    std::vector<NodeId> sel = some_selection(m, rng);
    const float zero[3] = {0, 0, 0};
    s.move(sel[0], zero);
    s.undo();
  }
  for (auto _ : state) {
    state.PauseTiming();
    std::vector<NodeId> sel = some_selection(m, rng, op == Op::kSegment ? 0.15f : 0.05f);
    selected += double(sel.size());
    iterations += 1;
    const size_t depth = s.undo_depth();
    state.ResumeTiming();
    switch (op) {
      case Op::kRefine: s.refine_locally(sel); break;
      case Op::kSimplify: s.simplify_locally(sel); break;
      case Op::kPreserve: s.preserve(sel, s.position(), LodTarget::faces(m.mesh.face_count() / 100)); break;
      case Op::kSegment: s.segment(sel); break;
      case Op::kMove:
      case Op::kMoveAttenuated: {
        // Full propagation: 3 edges of neighbours, ancestors to the root, descendants.
        MoveOptions o;
        o.radius = 3;
        o.descendants = op == Op::kMove ? MoveOptions::Descendants::kDirect : MoveOptions::Descendants::kAttenuated;
        const float delta[3] = {0.01f * m.diagonal, 0.02f * m.diagonal, 0.0f};
        s.move(sel[sel.size() / 2], delta, o);
        break;
      }
    }
    state.PauseTiming();
    if (s.undo_depth() > depth) s.undo();
    state.ResumeTiming();
  }
  state.counters["selected"] = iterations ? selected / iterations : 0;
  if (op == Op::kSegment) state.counters["build_ms"] = m.build_cpu_ms;
}

// ---- the paper's cases ------------------------------------------------------------------

struct Sphere {
  float c[3], r;
  bool inside(const float* p) const {
    float dx = p[0] - c[0], dy = p[1] - c[1], dz = p[2] - c[2];
    return dx * dx + dy * dy + dz * dz <= r * r;
  }
};

// The faces of `m` whose centroid lies in the sphere, as a positions-only mesh.
Mesh region_of(const Mesh& m, const Sphere& s) {
  std::vector<float> pos;
  std::vector<uint32_t> idx, remap(m.vertex_count(), ~0u);
  for (uint32_t f = 0; f < m.face_count(); ++f) {
    float c[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) c[a] += m.positions[3 * size_t(m.corner_vertex(FaceId(f), k).value) + a] / 3;
    if (!s.inside(c)) continue;
    for (int k = 0; k < 3; ++k) {
      uint32_t v = m.corner_vertex(FaceId(f), k).value;
      if (remap[v] == ~0u) {
        remap[v] = uint32_t(pos.size() / 3);
        for (int a = 0; a < 3; ++a) pos.push_back(m.positions[3 * size_t(v) + a]);
      }
      idx.push_back(remap[v]);
    }
  }
  return indexed_mesh(pos, idx);
}

void report_case(const std::string& model_file, const std::string& script_file) {
  const std::string path = std::string(SEMISIMP_SOURCE_DIR) + "/bench/edits/" + script_file;
  std::vector<uint8_t> bytes = read_file(path);
  const std::string text(bytes.begin(), bytes.end());
  nlohmann::json script = nlohmann::json::parse(text);
  Model& m = model(model_file);
  EditSession edited(m.mesh, m.h);
  edited.apply_script(text, path);
  const uint32_t target = script["edits"].back()["to"]["faces"].get<uint32_t>();
  const uint32_t k_auto = position_for_face_count(m.h, target);
  const uint32_t k_edit = edited.resolve(LodTarget::faces(target));
  Mesh cut_auto = extract_cut_at_position(m.h, m.mesh, k_auto);
  Mesh cut_edit = extract_cut_at_position(edited.hierarchy(), m.mesh, k_edit);
  MeasureOptions mo;
  std::printf("\n%s with bench/edits/%s, at %u faces (automatic: %u faces, edited: %u faces)\n", model_file.c_str(),
              script_file.c_str(), target, cut_auto.face_count(), cut_edit.face_count());
  std::printf("| region | op | faces inside: automatic / edited | Hausdorff (%% of diagonal): automatic / edited |\n");
  std::printf("|---|---|---|---|\n");
  for (const nlohmann::json& e : script["edits"]) {
    const nlohmann::json& sp = e["select"]["sphere"];
    Sphere s{{sp[0].get<float>(), sp[1].get<float>(), sp[2].get<float>()}, sp[3].get<float>()};
    Mesh orig = region_of(m.mesh, s), ra = region_of(cut_auto, s), re = region_of(cut_edit, s);
    // Hausdorff restricted to the region: from the original surface there to the whole cut,
    // and from the cut there to the whole original (so the region's border cuts nothing).
    auto hd = [&](const Mesh& region_orig, const Mesh& region_cut, const Mesh& cut) {
      return std::max(measure_distance(region_orig, cut, mo).a_to_b_max,
                      measure_distance(region_cut, m.mesh, mo).a_to_b_max);
    };
    double ha = hd(orig, ra, cut_auto), he = hd(orig, re, cut_edit);
    std::printf("| sphere (%.4g, %.4g, %.4g) r %.4g | %s | %u / %u | %.3f / %.3f |\n", s.c[0], s.c[1], s.c[2], s.r,
                e["op"].get<std::string>().c_str(), ra.face_count(), re.face_count(), 100 * ha / m.diagonal,
                100 * he / m.diagonal);
  }
  double wa = measure_distance(m.mesh, cut_auto, mo).hausdorff, we = measure_distance(m.mesh, cut_edit, mo).hausdorff;
  std::printf("| whole model | | %u / %u | %.3f / %.3f |\n", cut_auto.face_count(), cut_edit.face_count(),
              100 * wa / m.diagonal, 100 * we / m.diagonal);
  std::fflush(stdout);
}

}  // namespace

// Segment of a patch of ~10k cut faces; the counters give the cut's and the patch's faces.
void BM_Segment10k(benchmark::State& state, std::string name) {
  Model& m = model(name);
  EditSession& s = *m.session;
  const uint32_t F = m.mesh.face_count();
  s.set_position(s.resolve(LodTarget::faces(std::min(F, std::max(F * 3 / 10, 20000u)))));
  const float* c = &m.mesh.positions[3 * size_t(m.mesh.vertex_count() / 3)];
  std::vector<NodeId> sel;
  uint32_t patch_faces = 0;
  CutMapping map;
  Mesh cut = extract_cut_at_position(s.hierarchy(), m.mesh, s.position(), &map);
  for (float r = 0.05f * m.diagonal; patch_faces < 10000 && r < 2 * m.diagonal; r *= 1.1f) {
    sel = s.select_sphere(c, r, SelectMode::kPatches);
    std::vector<uint8_t> in(s.hierarchy().node_count(), 0);
    for (NodeId n : sel) in[n.value] = 1;
    patch_faces = 0;
    for (uint32_t f = 0; f < cut.face_count(); ++f) {
      uint32_t k = 0;
      for (int j = 0; j < 3; ++j) k += in[map.vertex_node[cut.corner_vertex(FaceId(f), j).value].value];
      patch_faces += k == 3;
    }
  }
  for (auto _ : state) {
    s.segment(sel);
    state.PauseTiming();
    s.undo();
    state.ResumeTiming();
  }
  state.counters["cut_faces"] = double(cut.face_count());
  state.counters["patch_faces"] = double(patch_faces);
  state.counters["patch_nodes"] = double(sel.size());
  state.counters["build_ms"] = m.build_cpu_ms;
}

int main(int argc, char** argv) {
  bool report_only = false, no_report = false;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0)
      g_quick = true;
    else if (std::strcmp(argv[i], "--report-only") == 0)
      report_only = true;
    else if (std::strcmp(argv[i], "--no-report") == 0)
      no_report = true;
    else
      args.push_back(argv[i]);
  }
  int n = int(args.size());
  benchmark::Initialize(&n, args.data());
  if (!report_only) {
    for (const std::string& name : meshes()) {
      std::string s = name.substr(0, name.find('.'));
      benchmark::RegisterBenchmark(("reorder/" + s).c_str(), BM_Reorder, name)->Unit(benchmark::kMillisecond);
      benchmark::RegisterBenchmark(("refine/" + s).c_str(), BM_Edit, name, Op::kRefine)->Unit(benchmark::kMillisecond);
      benchmark::RegisterBenchmark(("simplify/" + s).c_str(), BM_Edit, name, Op::kSimplify)
          ->Unit(benchmark::kMillisecond);
      benchmark::RegisterBenchmark(("preserve/" + s).c_str(), BM_Edit, name, Op::kPreserve)
          ->Unit(benchmark::kMillisecond);
      benchmark::RegisterBenchmark(("segment/" + s).c_str(), BM_Edit, name, Op::kSegment)
          ->Unit(benchmark::kMillisecond)
          ->Iterations(name == "bunny-loop2" ? 3 : 10);
      if (name != "cow.obj")
        benchmark::RegisterBenchmark(("segment-10k/" + s).c_str(), BM_Segment10k, name)
            ->Unit(benchmark::kMillisecond)
            ->Iterations(name == "bunny-loop2" ? 3 : 10);
      benchmark::RegisterBenchmark(("move-direct/" + s).c_str(), BM_Edit, name, Op::kMove)
          ->Unit(benchmark::kMillisecond);
      benchmark::RegisterBenchmark(("move-attenuated/" + s).c_str(), BM_Edit, name, Op::kMoveAttenuated)
          ->Unit(benchmark::kMillisecond);
    }
    benchmark::RunSpecifiedBenchmarks();
  }
  if (!no_report) {
    report_case("cow.obj", "cow-head-588.json");
    report_case("stanford-bunny.obj", "bunny-head-for-leg.json");
  }
  benchmark::Shutdown();
  return 0;
}
