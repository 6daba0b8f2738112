// .lodh size and speed benchmark (issue 4, items 3 and 5): how many bits per input vertex
// the container takes, where they go, how fast it decodes, and how it compares with the
// single-rate coders Draco (gltf-transform draco) and meshopt (gltfpack -cc) run on the
// same mesh in the same run, and with the 47.5 bits/vertex Hoppe reports for progressive
// meshes (Hoppe 1996, "Progressive meshes", §5, a constant here).
//
// Per mesh (the bunny, the cow and the bunny Loop-subdivided twice, 1.1M triangles) the
// hierarchy is built with default BuildOptions and turned into the Asset write_lodh writes
// (the whole-file layouts with depth-first ids, as `semisimp build` writes them; the core
// metric, the renumbered and compact layouts from the builder's ids, which they renumber);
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
//  3. Entropy estimates (also alone with --estimates-only): what an entropy coder with
//     static per-context tables would make of the 2.0 position residuals, split order and
//     error bounds, computed from the values themselves (no file is written), and the core
//     file at 4 mantissa bits.
//
// Flags (besides Google Benchmark's own): --report-only skips part 1; --no-report skips
// part 2; --quick leaves the 1M-triangle mesh out; --no-peers skips the npm tools;
// --estimates-only prints only part 3 (entropy estimates: what an entropy coder with
// contexts would make of the 2.0 position residuals and error bounds); --compact-only
// prints only part 4.
//  4. The "compact" layout, as this build writes it (3.2; EncodeOptions::compact; also
//     alone with --compact-only):
//     the core metric at 8 and 4 mantissa bits beside 2.0, its parts by ablation, a check
//     that it decodes to exactly what the 2.0 file decodes to, and its decode time — for
//     hierarchies built with the default (optimal) placement and with endpoint placement
//     (BuildOptions::placement, half-edge collapses).
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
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
  format::Asset shipped;  // full with depth-first ids (what `semisimp build` writes)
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
  // The whole-file layouts as `semisimp build` writes them: depth-first ids (the build
  // order stored in a one-byte BORD section). The core metric and the renumbered and
  // compact layouts renumber again and start from the builder's ids, as before.
  {
    Mesh mesh = c->input->mesh;
    Hierarchy hd = h;
    renumber_depth_first(mesh, hd);
    c->shipped = make_asset(mesh, hd);
  }
  c->packed16 = encode_or_die(c->shipped, packed());
  c->exact = encode_or_die(c->shipped, packed_exact());
  c->flat = encode_or_die(c->shipped, flat());
  c->packed16r = encode_or_die(c->full, renumbered(packed()));
  c->exactr = encode_or_die(c->full, renumbered(packed_exact()));
  c->decoded = decoded_bytes(c->shipped);
  return *cache.emplace(mesh, std::move(c)).first->second;
}

/// EncodeOptions::compact: the compact coding (3.2; the report prints the version it writes).
format::EncodeOptions compact(uint32_t mantissa_bits = 8) {
  format::EncodeOptions o;
  o.compact = true;
  o.scalar_mantissa_bits = mantissa_bits;
  return o;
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

void entropy_estimates(const FormatCase& c);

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
    entropy_estimates(c);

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
                   if (!format::validate(c.shipped).ok()) throw Error(ErrorCode::kInvalidData, "validate failed");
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

// ---- part 3: what entropy coding would give (estimates from the data, not a file) --------

/// Costs of values coded as (bit length, then the bits below the leading one raw), the bit
/// length with a static per-context frequency table: the practical form of an adaptive or
/// static rANS coder over Elias-gamma-like buckets. Reports the ideal cost of the bucket
/// symbols (their empirical entropy per context) plus the raw bits, plus 8 bits per table
/// entry used.
class BucketCost {
 public:
  explicit BucketCost(size_t contexts) : counts_(contexts, std::vector<uint64_t>(65, 0)) {}
  void add(size_t context, uint64_t value) {
    const int len = value == 0 ? 0 : 64 - __builtin_clzll(value);
    ++counts_[context][size_t(len)];
    raw_bits_ += len > 1 ? uint64_t(len - 1) : 0;
  }
  double bits() const {
    double b = double(raw_bits_);
    for (const std::vector<uint64_t>& h : counts_) {
      uint64_t total = 0;
      for (uint64_t c : h) total += c;
      for (uint64_t c : h)
        if (c) b += double(c) * std::log2(double(total) / double(c)) + 8;
    }
    return b;
  }

 private:
  std::vector<std::vector<uint64_t>> counts_;
  uint64_t raw_bits_ = 0;
};

uint64_t zigzag(int64_t v) { return (uint64_t(v) << 1) ^ uint64_t(v >> 63); }

void entropy_estimates(const FormatCase& c) {
  format::Asset r;
  if (!format::renumber_for_streaming(c.core, &r).ok()) return;
  const format::Hierarchy& h = r.hierarchy;
  const uint32_t N = h.node_count, L = h.leaf_count;
  // The encoder's 16-bit grid (make_grid): box of positions (core spheres are centred on them).
  std::vector<int64_t> q(3 * size_t(N));
  double steps[3];
  for (int k = 0; k < 3; ++k) {
    float lo = INFINITY, hi = -INFINITY;
    for (uint32_t n = 0; n < N; ++n) {
      lo = std::min(lo, h.positions[3 * size_t(n) + size_t(k)]);
      hi = std::max(hi, h.positions[3 * size_t(n) + size_t(k)]);
    }
    float step = float((double(hi) - double(lo)) / 65535.0);
    while (double(step) * 65535.0 < double(hi) - double(lo)) step = std::nextafter(step, INFINITY);
    steps[k] = step > 0 ? double(step) : 1.0;
    for (uint32_t n = 0; n < N; ++n)
      q[3 * size_t(n) + size_t(k)] = int64_t(std::floor((double(h.positions[3 * size_t(n) + size_t(k)]) - double(lo)) / steps[k] + 0.5));
  }
  // Depth from the roots (children-first ids: parents have greater ids).
  std::vector<uint32_t> depth(N, 0);
  for (uint32_t n = N; n-- > L;)
    for (int j = 0; j < 2; ++j) depth[h.children[2 * size_t(n) + size_t(j)]] = depth[n] + 1;
  auto log_bucket = [](double v) { return v < 1 ? 0u : std::min(15u, uint32_t(std::log2(v)) + 1); };
  // Position residuals of the file's prediction (first child: parent; second: mirror).
  BucketCost none(1), kind(4), kind_depth(4 * 32), kind_error(4 * 16), kind_sibling(4 * 16);
  uint64_t root_bits = 0;
  for (uint32_t n = 0; n < N; ++n)
    if (h.parent[n] == format::kNone) root_bits += 3 * 16;
  for (uint32_t x = L; x < N; ++x) {
    const uint32_t a = h.children[2 * size_t(x)], b = h.children[2 * size_t(x) + 1];
    int64_t ra_mag = 0;
    for (int k = 0; k < 3; ++k) {
      const int64_t qx = q[3 * size_t(x) + size_t(k)], qa = q[3 * size_t(a) + size_t(k)], qb = q[3 * size_t(b) + size_t(k)];
      const uint64_t za = zigzag(qa - qx), zb = zigzag(qb - (2 * qx - qa));
      ra_mag = std::max<int64_t>(ra_mag, std::llabs(qa - qx));
      const uint32_t eb = log_bucket(double(h.error_bound[x]) / steps[k]);
      for (int j = 0; j < 2; ++j) {
        const uint32_t child = j ? b : a;
        const uint64_t z = j ? zb : za;
        const size_t ctx = size_t(j) * 2 + (child < L ? 1 : 0);
        none.add(0, z);
        kind.add(ctx, z);
        kind_depth.add(ctx * 32 + std::min<uint32_t>(depth[x], 31), z);
        kind_error.add(ctx * 16 + eb, z);
        // The second child's residual, given the first child's (already decoded) offset.
        kind_sibling.add(ctx * 16 + (j ? log_bucket(double(std::llabs(qa - qx))) : eb), z);
      }
    }
  }
  // A predictor that knows the cut: the two wing vertices of the split (the third corners
  // of the faces it adds, at their ancestors in the cut before the split, which a decoder
  // that keeps the cut's adjacency has) give a local frame — the child sits off the parent
  // across the wing axis e, in the surface (normal n = (w1 − x) × (w2 − x)), so along
  // t = n × e — and the scale (|e| is about an edge). The first child's offset is costed
  // in that frame (components rounded to grid units, context: component × |e| bucket);
  // the second child keeps the mirror rule. An estimate of what such a layout would pay.
  BucketCost framed(3 * 16), second(2 * 16), fallback(4), ratio_symbols(1), along(2 * 16);
  uint64_t framed_count = 0;
  {
    const uint32_t I = N - L;
    auto step_of = [&](uint32_t n) { return int64_t(I) - 1 - int64_t(n - L); };  // children-first ids
    auto intro_step = [&](uint32_t y) { return h.parent[y] == format::kNone ? int64_t(-1) : step_of(h.parent[y]); };
    std::vector<std::vector<uint32_t>> faces_of(N);
    for (uint32_t f = 0; f < r.mesh.face_count(); ++f)
      if (h.face_death[f] != format::kNone) faces_of[h.face_death[f]].push_back(f);
    auto below = [&](uint32_t leaf, uint32_t n) {
      for (uint32_t y = leaf; y != format::kNone; y = h.parent[y])
        if (y == n) return true;
      return false;
    };
    for (uint32_t x = L; x < N; ++x) {
      const uint32_t a = h.children[2 * size_t(x)], b = h.children[2 * size_t(x) + 1];
      const int64_t s = step_of(x);
      std::vector<uint32_t> wings;
      for (uint32_t f : faces_of[x])
        for (int k = 0; k < 3; ++k) {
          uint32_t y = r.mesh.wedge_vertex[r.mesh.corners[3 * size_t(f) + size_t(k)]];
          if (below(y, a) || below(y, b)) continue;
          while (intro_step(y) >= s) y = h.parent[y];
          wings.push_back(y);
        }
      const bool leaf_a = a < L, leaf_b = b < L;
      double d[3], e[3], u[3], v[3];
      for (int k = 0; k < 3; ++k) d[k] = double(q[3 * size_t(a) + size_t(k)] - q[3 * size_t(x) + size_t(k)]) * steps[k];
      uint32_t scale = 0;
      if (wings.size() == 2 && wings[0] != wings[1]) {
        for (int k = 0; k < 3; ++k) {
          const double px = double(q[3 * size_t(x) + size_t(k)]) * steps[k];
          u[k] = double(q[3 * size_t(wings[0]) + size_t(k)]) * steps[k] - px;
          v[k] = double(q[3 * size_t(wings[1]) + size_t(k)]) * steps[k] - px;
          e[k] = u[k] - v[k];
        }
        double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
        double t[3] = {n[1] * e[2] - n[2] * e[1], n[2] * e[0] - n[0] * e[2], n[0] * e[1] - n[1] * e[0]};
        auto len = [](const double* w) { return std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]); };
        const double ln = len(n), lt = len(t), le = len(e);
        if (ln > 0 && lt > 0 && le > 0) {
          const double step = std::min({steps[0], steps[1], steps[2]});
          scale = log_bucket(le / step);
          const double* frame[3] = {t, e, n};
          const double lens[3] = {lt, le, ln};
          for (int j = 0; j < 3; ++j) {
            const double comp = (d[0] * frame[j][0] + d[1] * frame[j][1] + d[2] * frame[j][2]) / lens[j] / step;
            framed.add(size_t(j) * 16 + scale, zigzag(int64_t(std::llround(comp))));
          }
          ++framed_count;
        } else {
          wings.clear();
        }
      }
      if (!(wings.size() == 2 && wings[0] != wings[1]))
        for (int k = 0; k < 3; ++k)
          fallback.add(leaf_a ? 1 : 0, zigzag(q[3 * size_t(a) + size_t(k)] - q[3 * size_t(x) + size_t(k)]));
      for (int k = 0; k < 3; ++k) {
        const int64_t qx = q[3 * size_t(x) + size_t(k)], qa = q[3 * size_t(a) + size_t(k)], qb = q[3 * size_t(b) + size_t(k)];
        second.add((leaf_b ? 1 : 0) * 16 + log_bucket(double(std::llabs(qa - qx))), zigzag(qb - (2 * qx - qa)));
      }
      // The second child along the line through the first child and the parent, at a
      // coded ratio k (b − x ≈ −k (a − x), log2 k in quarter steps, clamped to ±4): the
      // quadric optimum is on or near the collapsed edge but rarely at its middle.
      {
        int64_t va[3], vb[3];
        double dot = 0, aa = 0;
        for (int k = 0; k < 3; ++k) {
          va[k] = q[3 * size_t(a) + size_t(k)] - q[3 * size_t(x) + size_t(k)];
          vb[k] = q[3 * size_t(b) + size_t(k)] - q[3 * size_t(x) + size_t(k)];
          dot += double(va[k]) * double(vb[k]);
          aa += double(va[k]) * double(va[k]);
        }
        const double ratio = aa > 0 ? std::max(1.0 / 16, -dot / aa) : 1.0;
        const int64_t level = std::clamp<int64_t>(std::llround(4 * std::log2(ratio)), -16, 16);
        const double kq = std::exp2(double(level) / 4);
        ratio_symbols.add(0, zigzag(level));
        for (int k = 0; k < 3; ++k)
          along.add((leaf_b ? 1 : 0) * 16 + log_bucket(double(std::llabs(va[k]))),
                    zigzag(vb[k] + std::llround(kq * double(va[k]))));
      }
    }
  }
  const double V = double(c.vertices());
  std::printf("  positions with the cut's wing frame for the first child (%.1f %% of splits have 2 wings): "
              "first %.2f + fallback %.2f + second %.2f = %.2f\n",
              100.0 * double(framed_count) / double(std::max<uint32_t>(1, N - L)), framed.bits() / V,
              fallback.bits() / V, second.bits() / V, (framed.bits() + fallback.bits() + second.bits()) / V);
  std::printf("  second child along the first child's line at a coded ratio: ratio %.2f + residual %.2f = %.2f "
              "(mirror rule %.2f)\n",
              ratio_symbols.bits() / V, along.bits() / V, (ratio_symbols.bits() + along.bits()) / V, second.bits() / V);
  // The one lever the format already has: error bounds with 4 mantissa bits (bounds up to
  // 6.25 % looser instead of 0.4 %, still conservative: rounded up).
  {
    format::EncodeOptions m4 = renumbered(packed());
    m4.scalar_mantissa_bits = 4;
    const std::vector<uint8_t> file = encode_or_die(c.core, m4);
    std::printf("core, packed q16, renumbered (2.0), 4 mantissa bits: %zu bytes, %.2f bits/V\n", file.size(),
                c.bpv(file.size()));
  }
  std::printf("entropy estimates, core q16, 2.0 numbering (bits/V; bucket + raw bits, static tables per context):\n");
  std::printf("  positions: one context %.2f; child kind (first/second x leaf/interior) %.2f; kind x depth %.2f;\n"
              "             kind x parent error / step %.2f; kind x (first: error, second: first's offset) %.2f;\n"
              "             roots raw %.2f\n",
              none.bits() / V, kind.bits() / V, kind_depth.bits() / V, kind_error.bits() / V, kind_sibling.bits() / V,
              double(root_bits) / V);
  // Split order: the rank of each step's split node among the splittable nodes (the
  // front), sorted by error bound, largest first — what a coder that read the error bounds
  // of the front before each split would pay (a greedy builder collapses by cost, so the
  // coarse-first order is close to "largest error first").
  {
    const uint32_t I = N - L;
    std::vector<uint32_t> by_error(I);
    for (uint32_t i = 0; i < I; ++i) by_error[i] = L + i;
    std::stable_sort(by_error.begin(), by_error.end(),
                     [&](uint32_t x, uint32_t y) { return h.error_bound[x] > h.error_bound[y]; });
    std::vector<uint32_t> place(N, 0);
    for (uint32_t i = 0; i < I; ++i) place[by_error[i]] = i;
    std::vector<uint32_t> fenwick(size_t(I) + 1, 0);
    auto add = [&](uint32_t i, int d) {
      for (++i; i <= I; i += i & (~i + 1)) fenwick[i] = uint32_t(int(fenwick[i]) + d);
    };
    auto before = [&](uint32_t i) {  // front nodes with a larger error (an earlier place)
      uint32_t c = 0;
      for (; i > 0; i -= i & (~i + 1)) c += fenwick[i];
      return c;
    };
    for (uint32_t n = L; n < N; ++n)
      if (h.parent[n] == format::kNone) add(place[n], 1);
    BucketCost rank(1);
    uint64_t front_log = 0;
    uint32_t front = 0;
    for (uint32_t n = L; n < N; ++n) front += h.parent[n] == format::kNone ? 1 : 0;
    for (uint32_t s = 0; s < I; ++s) {
      const uint32_t x = L + I - 1 - s;
      rank.add(0, before(place[x]));
      front_log += front > 1 ? uint64_t(std::ceil(std::log2(double(front)))) : 0;
      add(place[x], -1);
      --front;
      for (int j = 0; j < 2; ++j)
        if (const uint32_t ch = h.children[2 * size_t(x) + size_t(j)]; ch >= L) {
          add(place[ch], 1);
          ++front;
        }
    }
    std::printf("  split order: rank in the front by error bound %.2f; log2(front size) per split %.2f\n",
                rank.bits() / double(c.vertices()), double(front_log) / double(c.vertices()));
  }
  // Error bounds: interior children as a delta of codes from the parent's, leaves raw.
  for (uint32_t mb : {8u, 4u}) {
    auto code = [&](float v) {
      const uint32_t bits = std::bit_cast<uint32_t>(v) & 0x7FFFFFFFu, shift = 23 - mb;
      return int64_t(((uint64_t(bits) + ((uint64_t(1) << shift) - 1)) >> shift) << 1);
    };
    BucketCost e_none(2), e_depth(2 * 32);
    for (uint32_t n = 0; n < N; ++n) {
      const uint32_t p = h.parent[n];
      const bool leaf = n < L;
      const uint64_t z = p == format::kNone || leaf ? uint64_t(code(h.error_bound[n])) : zigzag(code(h.error_bound[n]) - code(h.error_bound[p]));
      e_none.add(leaf ? 1 : 0, z);
      e_depth.add((leaf ? 1 : 0) * 32 + std::min<uint32_t>(depth[n], 31), z);
    }
    std::printf("  error bounds, %u mantissa bits: leaf/interior %.2f; x depth %.2f\n", mb, e_none.bits() / V, e_depth.bits() / V);
  }
}

// ---- part 4: the compact layout (3.2) -------------------------------------------------------

void compact_report(const std::string& mesh) {
  const BenchMesh& input = bench_mesh(mesh);
  const double V = double(input.mesh.vertex_count());
  auto bpv = [&](size_t bytes) { return 8.0 * double(bytes) / V; };
  for (int endpoint = 0; endpoint < 2; ++endpoint) {
    BuildOptions bo;
    if (endpoint) bo.placement = Placement::kEndpoint;
    const double t0 = cpu_now();
    const Hierarchy h = build_hierarchy(input.mesh, bo);
    const double build_s = cpu_now() - t0;
    const format::Asset core = core_asset(make_asset(input.mesh, h));
    const std::vector<uint8_t> v2 = encode_or_die(core, renumbered(packed()));
    const std::vector<uint8_t> v2m4 = encode_or_die(core, [] { auto o = renumbered(packed()); o.scalar_mantissa_bits = 4; return o; }());
    const double e0 = cpu_now();
    const std::vector<uint8_t> v3 = encode_or_die(core, compact());
    const double encode_s = cpu_now() - e0;
    const std::vector<uint8_t> v3m4 = encode_or_die(core, compact(4));
    const char* placement = endpoint ? "endpoint" : "optimal";
    // The version label from the file itself, so the report names what this build writes.
    const format::StatusOr<format::FileInfo> info = format::read_info(v3.data(), v3.size());
    if (!info.ok()) throw Error(ErrorCode::kInvalidData, "read_info: " + info.status().to_string());
    const std::string ver = std::to_string(info->version_major) + "." + std::to_string(info->version_minor);
    const char* v = ver.c_str();
    std::printf("%s, %s placement (build %.2f s CPU): core q16 bits/V: 2.0 %.2f, 2.0 m4 %.2f, %s compact %.2f, "
                "%s compact m4 %.2f (%zu bytes)\n",
                short_name(mesh).c_str(), placement, build_s, bpv(v2.size()), bpv(v2m4.size()), v, bpv(v3.size()), v,
                bpv(v3m4.size()), v3m4.size());
    // The compact file must decode to exactly what the 2.0 file decodes to (same
    // quantization, same numbering): the coding changed, not the content.
    auto decode_or_die = [](const std::vector<uint8_t>& f) {
      format::StatusOr<format::Asset> a = format::decode(f.data(), f.size());
      if (!a.ok()) throw Error(ErrorCode::kInvalidData, "decode: " + a.status().to_string());
      return std::move(*a);
    };
    const format::Asset a2 = decode_or_die(v2);
    double best = 1e30;
    for (int run = 0; run < 3; ++run) {
      const double d0 = cpu_now();
      const format::Asset a3 = decode_or_die(v3);
      best = std::min(best, cpu_now() - d0);
      if (run == 0 && !(a3 == a2)) throw Error(ErrorCode::kInvalidData, "compact file does not decode to the 2.0 asset");
    }
    std::printf("  %s decodes to the 2.0 asset: yes; encode %.3f s CPU, decode %.3f s CPU (best of 3, %.0f MB/s of output)\n", v,
                encode_s, best, double(decoded_bytes(a2)) / best / 1e6);
    auto part = [&](const char* what, const format::Asset& variant) {
      const std::vector<uint8_t> v = encode_or_die(variant, compact(4));
      std::printf("  %s m4 ablation, %-36s %8.2f bits/V\n", ver.c_str(), what, bpv(v3m4.size()) - bpv(v.size()));
    };
    part("positions (all zero)", without_positions(core));
    part("faces (F = 0)", without_faces(core));
    part("per-node error bounds (all zero)", without_errors(core));
    part("hierarchy (N = L: the mesh alone)", without_hierarchy(core));
    std::printf("  %s m4 sections:", v);
    for (const SectionSize& sec : section_sizes(v3m4))
      std::printf(" %s %llu (%.2f)", sec.type.c_str(), (unsigned long long)sec.stored, bpv(size_t(sec.stored)));
    std::printf("\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  bool report = true, timing = true, estimates = false, compact_only = false;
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
    } else if (std::strcmp(argv[i], "--estimates-only") == 0) {
      estimates = true;
    } else if (std::strcmp(argv[i], "--compact-only") == 0) {
      compact_only = true;
    } else {
      argv[kept++] = argv[i];
    }
  }
  argc = kept;
  register_benchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  try {
    if (compact_only) {
      for (const std::string& mesh : meshes()) compact_report(mesh);
      return 0;
    }
    if (estimates) {
      for (const std::string& mesh : meshes()) {
        std::printf("-- %s --\n", short_name(mesh).c_str());
        entropy_estimates(format_case(mesh));
      }
      return 0;
    }
    if (timing) benchmark::RunSpecifiedBenchmarks();
    if (report) run_report();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semisimp_bench_format: %s\n", e.what());
    return 1;
  }
  benchmark::Shutdown();
  return 0;
}
