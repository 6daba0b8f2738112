// .lodh size and speed benchmark (issue 4, items 3 and 5): how many bits per input vertex
// the container takes, where they go, how fast it decodes, and how it compares with the
// single-rate coders Draco (gltf-transform draco) and meshopt (gltfpack -cc) run on the
// same mesh in the same run, and with the 47.5 bits/vertex Hoppe reports for progressive
// meshes (Hoppe 1996, "Progressive meshes", §5, a constant here).
//
// Per mesh (the bunny, the cow and the bunny Loop-subdivided twice, 1.1M triangles) the
// hierarchy is built with default BuildOptions and turned into the Asset write_lodh writes;
// then, all printed by this executable:
//  1. Google Benchmark cases: decode() of the packed quantized (16-bit), packed exact and
//     flat files, and View::open of a memory-mapped flat file, single thread, with a rate
//     in bytes of decoded output per second (output = every array of the Asset at element
//     size, see decoded_bytes).
//  2. A fixed-format report. Sizes: whole files of each layout; the metric
//     "positions + connectivity + hierarchy + per-node errors", measured as the packed
//     file of the core asset (see core_asset: every other part replaced by constants that
//     encode to next to nothing); that metric's parts by ablation (one part removed at a
//     time) and by section and chunk stream; what spheres, cones and quadric errors add.
//     Speed: thread CPU time, the best of repeated runs (median beside it). Peers: the original mesh
//     exported as .glb, run through both tools at their default and at 16-bit positions.
//     Sizes are the same on every run; times vary with the machine.
//
// Flags (besides Google Benchmark's own): --report-only skips part 1; --no-report skips
// part 2; --quick leaves the 1M-triangle mesh out; --no-peers skips the npm tools.
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench_support.h"
#include "format_support.h"

namespace {

using namespace semisimp;
using namespace semisimp::bench;

bool g_quick = false;
bool g_peers = true;

constexpr double kHoppeBitsPerVertex = 47.5;  // Hoppe 1996 §5: PM representation, bits per vertex
constexpr double kTargetBitsPerVertex = 32.0;
constexpr double kTargetDecodeMBps = 500.0;

const char* kBigMesh = "bunny-loop2";

std::string short_name(const std::string& file) { return file.substr(0, file.find('.')); }

std::string tmp_dir() {
  std::filesystem::path p = std::filesystem::temp_directory_path() / "semisimp_bench_format";
  std::filesystem::create_directories(p);
  return p.string();
}

double cpu_now() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

std::vector<uint8_t> encode_or_die(const format::Asset& asset, const format::EncodeOptions& options) {
  std::vector<uint8_t> out;
  format::Status st = format::encode(asset, options, &out);
  if (!st.ok()) throw Error(ErrorCode::kInvalidData, "encode: " + st.to_string());
  return out;
}

format::EncodeOptions packed(uint32_t position_bits = 16) {
  format::EncodeOptions o;
  o.position_bits = position_bits;
  return o;
}
format::EncodeOptions packed_exact() {
  format::EncodeOptions o;
  o.quantize = false;
  return o;
}
/// EncodeOptions::renumber: ids in streaming order (the 2.0 "streaming ids" coding).
format::EncodeOptions renumbered(format::EncodeOptions o) {
  o.renumber = true;
  return o;
}
format::EncodeOptions flat() {
  format::EncodeOptions o;
  o.layout = format::Layout::kFlat;
  return o;
}

/// Everything measured about one mesh, built on first use and kept for the process.
struct FormatCase {
  std::string name;  // short
  const BenchMesh* input = nullptr;
  format::Asset full, core;
  std::vector<uint8_t> packed16, exact, flat;
  std::vector<uint8_t> packed16r, exactr;  // the same with EncodeOptions::renumber
  uint64_t decoded = 0;  // bytes of the decoded Asset (the same for the three layouts)
  uint32_t vertices() const { return input->mesh.vertex_count(); }
  double bpv(uint64_t bytes) const { return 8.0 * double(bytes) / double(vertices()); }
};

const FormatCase& format_case(const std::string& mesh) {
  static std::map<std::string, std::unique_ptr<FormatCase>> cache;
  auto it = cache.find(mesh);
  if (it != cache.end()) return *it->second;
  auto c = std::make_unique<FormatCase>();
  c->name = short_name(mesh);
  c->input = &bench_mesh(mesh);
  const Hierarchy h = build_hierarchy(c->input->mesh);
  c->full = make_asset(c->input->mesh, h);
  c->core = core_asset(c->full);
  c->packed16 = encode_or_die(c->full, packed());
  c->exact = encode_or_die(c->full, packed_exact());
  c->flat = encode_or_die(c->full, flat());
  c->packed16r = encode_or_die(c->full, renumbered(packed()));
  c->exactr = encode_or_die(c->full, renumbered(packed_exact()));
  c->decoded = decoded_bytes(c->full);
  return *cache.emplace(mesh, std::move(c)).first->second;
}

std::vector<std::string> meshes() {
  std::vector<std::string> m = {"stanford-bunny.obj", "cow.obj"};
  if (!g_quick) m.push_back(kBigMesh);
  return m;
}

/// A read-only private map of a whole file (the way a runtime would load a flat .lodh).
class MappedFile {
 public:
  explicit MappedFile(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY);
    if (fd < 0) throw Error(ErrorCode::kIo, path + ": cannot open");
    struct stat st {};
    if (fstat(fd, &st) == 0 && st.st_size > 0) {
      size_ = size_t(st.st_size);
      void* p = mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
      if (p != MAP_FAILED) data_ = static_cast<const uint8_t*>(p);
    }
    ::close(fd);
    if (!data_) throw Error(ErrorCode::kIo, path + ": cannot map");
  }
  ~MappedFile() { munmap(const_cast<uint8_t*>(data_), size_); }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  const uint8_t* data() const { return data_; }
  size_t size() const { return size_; }

 private:
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
};

std::string flat_path(const FormatCase& c) {
  const std::string path = tmp_dir() + "/" + c.name + ".flat.lodh";
  write_file_atomic(path, c.flat.data(), c.flat.size());
  return path;
}

// ---- part 1: Google Benchmark cases ------------------------------------------------------

void bm_decode(benchmark::State& state, const std::string& mesh, int layout) {
  const FormatCase& c = format_case(mesh);
  const std::vector<uint8_t>& file = layout == 0 ? c.packed16 : layout == 1 ? c.exact : layout == 2 ? c.flat : c.packed16r;
  for (auto _ : state) {
    auto decoded = format::decode(file.data(), file.size());
    if (!decoded.ok()) {
      state.SkipWithError(decoded.status().to_string().c_str());
      return;
    }
    benchmark::DoNotOptimize(decoded->hierarchy.positions.data());
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(c.decoded));
  state.counters["file_MB"] = double(file.size()) / 1e6;
}

void bm_view_open(benchmark::State& state, const std::string& mesh, bool checksums) {
  const FormatCase& c = format_case(mesh);
  MappedFile map(flat_path(c));
  format::DecodeOptions o;
  o.verify_checksums = checksums;
  for (auto _ : state) {
    auto view = format::View::open(map.data(), map.size(), o);
    if (!view.ok()) {
      state.SkipWithError(view.status().to_string().c_str());
      return;
    }
    benchmark::DoNotOptimize(view->positions().data());
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(map.size()));
}

void register_benchmarks() {
  static const char* const kLayouts[] = {"packed16", "exact", "flat", "packed16_renumbered"};
  for (const std::string& mesh : meshes()) {
    const std::string name = short_name(mesh);
    for (int layout = 0; layout < 4; ++layout)
      benchmark::RegisterBenchmark(("decode/" + name + "/" + kLayouts[layout]).c_str(),
                                   [mesh, layout](benchmark::State& s) { bm_decode(s, mesh, layout); })
          ->Unit(benchmark::kMillisecond);
    for (bool checksums : {true, false})
      benchmark::RegisterBenchmark(("view_open/" + name + (checksums ? "/crc" : "/no_crc")).c_str(),
                                   [mesh, checksums](benchmark::State& s) { bm_view_open(s, mesh, checksums); })
          ->Unit(benchmark::kMillisecond);
  }
}

// ---- part 2: the report ------------------------------------------------------------------

/// Thread CPU seconds of `runs` calls of `fn`: the fastest (the figure reported: on a shared
/// machine the slower runs measure the neighbours) and the median (printed beside it).
struct Seconds {
  double best = 0, median = 0;
};
template <class Fn>
Seconds time_runs(int runs, Fn&& fn) {
  std::vector<double> t;
  for (int i = 0; i < runs; ++i) {
    const double start = cpu_now();
    fn();
    t.push_back(cpu_now() - start);
  }
  std::sort(t.begin(), t.end());
  return {t.front(), t[t.size() / 2]};
}

struct PeerSizes {
  uint64_t glb = 0, draco14 = 0, draco16 = 0, meshopt14 = 0, meshopt16 = 0;
};

/// The original mesh as .glb and through both peers; 0 for a tool that failed.
PeerSizes run_peers(const FormatCase& c) {
  PeerSizes p;
  const std::string dir = tmp_dir() + "/" + c.name;
  std::filesystem::create_directories(dir);
  const std::string glb = dir + "/original.glb";
  export_mesh(c.input->mesh, glb);
  p.glb = file_size(glb);
  if (!g_peers) return p;
  const std::string bin = std::string(SEMISIMP_SOURCE_DIR) + "/.tools/node_modules/.bin/";
  auto run = [&](const std::string& tool, const std::string& args, const std::string& out) -> uint64_t {
    std::filesystem::remove(out);
    if (run_quiet("'" + bin + tool + "' " + args) != 0) return 0;
    return file_size(out);
  };
  const std::string d14 = dir + "/draco14.glb", d16 = dir + "/draco16.glb";
  const std::string m14 = dir + "/meshopt14.glb", m16 = dir + "/meshopt16.glb";
  p.draco14 = run("gltf-transform", "draco '" + glb + "' '" + d14 + "'", d14);
  p.draco16 = run("gltf-transform", "draco --quantize-position 16 '" + glb + "' '" + d16 + "'", d16);
  p.meshopt14 = run("gltfpack", "-i '" + glb + "' -o '" + m14 + "' -cc", m14);
  p.meshopt16 = run("gltfpack", "-i '" + glb + "' -o '" + m16 + "' -cc -vp 16", m16);
  return p;
}

std::string met(bool yes) { return yes ? "met" : "NOT met"; }

void run_report() {
  std::printf("\n== .lodh size and speed report (bits/V = 8 * bytes / input vertices) ==\n");
  struct Summary {
    std::string mesh;
    double core_bpv = 0, core_r_bpv = 0, packed_decode = 0, packed_r_decode = 0, flat_decode = 0;
    PeerSizes peers;
    uint64_t core_bytes = 0, core_r_bytes = 0;
  };
  std::vector<Summary> summaries;
  for (const std::string& mesh : meshes()) {
    const FormatCase& c = format_case(mesh);
    const BenchMesh& in = *c.input;
    Summary sum;
    sum.mesh = c.name;
    std::printf("\n-- %s: %u vertices, %u faces, %u nodes, %u wedges --\n", c.name.c_str(), c.vertices(),
                in.mesh.face_count(), c.full.hierarchy.node_count, c.full.hierarchy.wedge_count());

    // Whole files.
    std::printf("%-44s %12s %10s\n", "file", "bytes", "bits/V");
    auto line = [&](const char* what, uint64_t bytes) {
      std::printf("%-44s %12llu %10.2f\n", what, (unsigned long long)bytes, c.bpv(bytes));
    };
    line("full, packed quantized 16-bit", c.packed16.size());
    line("full, packed exact", c.exact.size());
    line("full, flat", c.flat.size());
    line("full, packed q16, renumbered (2.0)", c.packed16r.size());
    line("full, packed exact, renumbered (2.0)", c.exactr.size());

    // The metric and its parts.
    const std::vector<uint8_t> core16 = encode_or_die(c.core, packed());
    const std::vector<uint8_t> core14 = encode_or_die(c.core, packed(14));
    const std::vector<uint8_t> core_exact = encode_or_die(c.core, packed_exact());
    sum.core_bytes = core16.size();
    sum.core_bpv = c.bpv(core16.size());
    line("core (pos+conn+hier+errors), packed q16", core16.size());
    line("core, packed q14", core14.size());
    line("core, packed exact", core_exact.size());
    // The same with the writer allowed to renumber (EncodeOptions::renumber, as Draco and
    // gltfpack reorder): the decoded mesh is the same up to a permutation of ids.
    const std::vector<uint8_t> core16r = encode_or_die(c.core, renumbered(packed()));
    const std::vector<uint8_t> core14r = encode_or_die(c.core, renumbered(packed(14)));
    sum.core_r_bytes = core16r.size();
    sum.core_r_bpv = c.bpv(core16r.size());
    line("core, packed q16, renumbered (2.0)", core16r.size());
    line("core, packed q14, renumbered (2.0)", core14r.size());

    std::printf("%-44s %12s %10s\n", "core q16 ablation: part removed", "saves bytes", "bits/V");
    auto diff = [&](const char* what, const format::Asset& variant) {
      const std::vector<uint8_t> v = encode_or_die(variant, packed());
      const long long d = (long long)core16.size() - (long long)v.size();
      std::printf("%-44s %12lld %10.2f\n", what, d, 8.0 * double(d) / double(c.vertices()));
    };
    diff("  positions (all zero)", without_positions(c.core));
    diff("  faces (F = 0)", without_faces(c.core));
    diff("  per-node error bounds (all zero)", without_errors(c.core));
    diff("  hierarchy (N = L: the mesh alone)", without_hierarchy(c.core));
    std::printf("%-44s %12s %10s\n", "core q16 renumbered ablation: part removed", "saves bytes", "bits/V");
    auto diff_r = [&](const char* what, const format::Asset& variant) {
      const std::vector<uint8_t> v = encode_or_die(variant, renumbered(packed()));
      const long long d = (long long)core16r.size() - (long long)v.size();
      std::printf("%-44s %12lld %10.2f\n", what, d, 8.0 * double(d) / double(c.vertices()));
    };
    diff_r("  positions (all zero)", without_positions(c.core));
    diff_r("  faces (F = 0)", without_faces(c.core));
    diff_r("  per-node error bounds (all zero)", without_errors(c.core));
    diff_r("  hierarchy (N = L: the mesh alone)", without_hierarchy(c.core));
    std::printf("%-44s %12s %10s\n", "core q16 plus one part of the full file", "adds bytes", "bits/V");
    auto add = [&](const char* what, const format::Asset& variant) {
      const std::vector<uint8_t> v = encode_or_die(variant, packed());
      const long long d = (long long)v.size() - (long long)core16.size();
      std::printf("%-44s %12lld %10.2f\n", what, d, 8.0 * double(d) / double(c.vertices()));
    };
    add("  + spheres", with_spheres(c.core, c.full));
    add("  + normal cones", with_cones(c.core, c.full));
    add("  + quadric errors (qslim_error)", with_qslim_error(c.core, c.full));
    add("  + the builder's wedge hierarchy", with_wedges(c.core, c.full));

    auto sections = [&](const char* what, const std::vector<uint8_t>& file) {
      std::printf("%s sections:", what);
      for (const SectionSize& s : section_sizes(file))
        std::printf(" %s %llu (%.2f)", s.type.c_str(), (unsigned long long)s.stored, c.bpv(s.stored));
      std::printf("\n");
    };
    sections("core q16", core16);
    sections("core q16 renumbered", core16r);
    sections("full q16", c.packed16);
    sections("full q16 renumbered", c.packed16r);
    auto streams = [&](const char* what, const std::vector<uint8_t>& file) {
      const StreamSizes s = stream_sizes(file, format::EncodeOptions{}.zstd_level);
      std::printf("%s STRM: %u chunks, table %llu bytes, frames %llu bytes; per stream raw -> zstd alone (bits/V):\n",
                  what, s.chunks, (unsigned long long)s.chunk_table, (unsigned long long)s.frames);
      for (int k = 0; k < StreamSizes::kCount; ++k) {
        if (s.raw[k] == 0) continue;
        std::printf("  %-16s %12llu -> %10llu (%.2f)\n", StreamSizes::name(k), (unsigned long long)s.raw[k],
                    (unsigned long long)s.alone[k], c.bpv(s.alone[k]));
      }
    };
    streams("core q16", core16);
    streams("core q16 renumbered", core16r);
    streams("full q16", c.packed16);
    streams("full q16 renumbered", c.packed16r);

    // Speed.
    const int runs = in.mesh.face_count() > 500000 ? 7 : 21;
    std::printf("%-44s %12s %10s %10s %12s\n", "speed (single thread, CPU time, best of runs)", "ms", "MB out", "MB/s",
                "median MB/s");
    auto speed_line = [](const char* what, const Seconds& s, double mb) {
      std::printf("%-44s %12.2f %10.2f %10.0f %12.0f\n", what, 1e3 * s.best, mb, mb / s.best, mb / s.median);
      return mb / s.best;
    };
    auto decode_line = [&](const char* what, const std::vector<uint8_t>& file) {
      const Seconds s = time_runs(runs, [&] {
        auto a = format::decode(file.data(), file.size());
        if (!a.ok()) throw Error(ErrorCode::kInvalidData, std::string(what) + ": " + a.status().to_string());
      });
      return speed_line(what, s, double(c.decoded) / 1e6);
    };
    sum.packed_decode = decode_line("  decode packed quantized 16-bit", c.packed16);
    sum.packed_decode = std::min(sum.packed_decode, decode_line("  decode packed exact", c.exact));
    sum.packed_r_decode = decode_line("  decode packed q16, renumbered (2.0)", c.packed16r);
    sum.packed_r_decode = std::min(sum.packed_r_decode, decode_line("  decode packed exact, renumbered (2.0)", c.exactr));
    sum.flat_decode = decode_line("  decode flat", c.flat);
    // Where decode time goes: checksums off, and validate() alone (decode runs it too).
    {
      format::DecodeOptions no_crc;
      no_crc.verify_checksums = false;
      speed_line("  decode packed q16, no checksums", time_runs(runs, [&] {
                   auto a = format::decode(c.packed16.data(), c.packed16.size(), no_crc);
                   if (!a.ok()) throw Error(ErrorCode::kInvalidData, "decode: " + a.status().to_string());
                 }),
                 double(c.decoded) / 1e6);
      speed_line("  validate() alone (part of every decode)", time_runs(runs, [&] {
                   if (!format::validate(c.full).ok()) throw Error(ErrorCode::kInvalidData, "validate failed");
                 }),
                 double(c.decoded) / 1e6);
    }
    {
      MappedFile map(flat_path(c));
      for (bool crc : {true, false}) {
        format::DecodeOptions o;
        o.verify_checksums = crc;
        speed_line(crc ? "  View::open mmapped flat, checksums" : "  View::open mmapped flat, no checksums",
                   time_runs(runs, [&] {
                     auto v = format::View::open(map.data(), map.size(), o);
                     if (!v.ok()) throw Error(ErrorCode::kInvalidData, "View::open: " + v.status().to_string());
                   }),
                   double(map.size()) / 1e6);
      }
      auto v = format::View::open(map.data(), map.size());
      const uint8_t* lo = map.data();
      const uint8_t* hi = map.data() + map.size();
      auto inside = [&](const void* p) {
        const uint8_t* b = static_cast<const uint8_t*>(p);
        return b >= lo && b < hi;
      };
      const bool in_place = v.ok() && inside(v->positions().data()) && inside(v->children().data()) &&
                            inside(v->error_bound().data()) && inside(v->spheres().data()) &&
                            inside(v->cones().data()) && inside(v->order().data()) && inside(v->corners().data());
      std::printf("  View hot arrays point into the map (used in place): %s\n", in_place ? "yes" : "no");
    }

    // Peers.
    sum.peers = run_peers(c);
    const PeerSizes& p = sum.peers;
    std::printf("%-44s %12s %10s\n", "peers (same mesh, single-rate)", "bytes", "bits/V");
    line("  original .glb (export_mesh)", p.glb);
    line("  Draco, gltf-transform draco (14-bit)", p.draco14);
    line("  Draco, --quantize-position 16", p.draco16);
    line("  meshopt, gltfpack -cc (14-bit)", p.meshopt14);
    line("  meshopt, gltfpack -cc -vp 16", p.meshopt16);
    std::printf("%-44s %12s %10.2f\n", "  Hoppe 1996 progressive mesh (reported)", "-", kHoppeBitsPerVertex);
    summaries.push_back(sum);
  }

  std::printf("\n== summary: core q16 (positions + connectivity + hierarchy + per-node errors) ==\n");
  std::printf("%-15s %-10s %7s %8s %8s %8s %8s %7s %8s %7s %8s %7s %8s\n", "mesh", "ids", "bits/V", "/draco14",
              "/draco16", "/mopt14", "/mopt16", "/hoppe", "32 b/V", "packed", "500MB/s", "flat", "500MB/s");
  for (const Summary& s : summaries)
    for (bool r : {false, true}) {
      const uint64_t bytes = r ? s.core_r_bytes : s.core_bytes;
      const double bpv = r ? s.core_r_bpv : s.core_bpv, speed = r ? s.packed_r_decode : s.packed_decode;
      auto ratio = [&](uint64_t peer) { return peer ? double(bytes) / double(peer) : 0.0; };
      std::printf("%-15s %-10s %7.2f %8.2f %8.2f %8.2f %8.2f %7.2f %8s %7.0f %8s %7.0f %8s\n", s.mesh.c_str(),
                  r ? "renumbered" : "kept", bpv, ratio(s.peers.draco14), ratio(s.peers.draco16),
                  ratio(s.peers.meshopt14), ratio(s.peers.meshopt16), bpv / kHoppeBitsPerVertex,
                  met(bpv <= kTargetBitsPerVertex).c_str(), speed, met(speed >= kTargetDecodeMBps).c_str(),
                  s.flat_decode, met(s.flat_decode >= kTargetDecodeMBps).c_str());
    }
  std::printf("(ids kept: the default file; renumbered: EncodeOptions::renumber, the 2.0 streaming-ids coding, same\n"
              " mesh up to a permutation of ids. Ratios: our core q16 bytes / the peer's file bytes; packed: MB/s of\n"
              " decoded output of the slower of packed q16 and packed exact; flat: decode() of the flat file, copying;\n"
              " View::open is faster still)\n");
}

}  // namespace

int main(int argc, char** argv) {
  bool report = true, timing = true;
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--report-only") == 0) {
      timing = false;
    } else if (std::strcmp(argv[i], "--no-report") == 0) {
      report = false;
    } else if (std::strcmp(argv[i], "--quick") == 0) {
      g_quick = true;
    } else if (std::strcmp(argv[i], "--no-peers") == 0) {
      g_peers = false;
    } else {
      argv[kept++] = argv[i];
    }
  }
  argc = kept;
  register_benchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  try {
    if (timing) benchmark::RunSpecifiedBenchmarks();
    if (report) run_report();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semisimp_bench_format: %s\n", e.what());
    return 1;
  }
  benchmark::Shutdown();
  return 0;
}
