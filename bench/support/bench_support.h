// Shared machinery of the simplification benchmarks: the meshes they run on (test models
// and a Loop-subdivided bunny generated at run time), the allocation counter behind the
// peak-memory figures, and one adapter per simplifier so every method is driven the same
// way (input: a semisimp::Mesh; output: a semisimp::Mesh with `target` faces or close).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "semisimp/authoring.h"
#include "semisimp/runtime.h"

namespace semisimp::bench {

// ---- meshes ----------------------------------------------------------------------------

/// A benchmark input: the imported mesh plus the flat index buffer (3 welded vertex ids per
/// face) that the peers take.
struct BenchMesh {
  std::string name;
  Mesh mesh;
  std::vector<uint32_t> indices;
  uint32_t faces() const { return mesh.face_count(); }
};

/// Absolute path of a file in tests/data.
std::string data_path(const std::string& file);

/// The named benchmark mesh, loaded (or generated) on first use and cached for the process.
/// Names: the files of tests/data ("cow.obj", ...), and "bunny-loop2" (stanford-bunny.obj
/// Loop-subdivided twice, about 1.1M triangles).
const BenchMesh& bench_mesh(const std::string& name);

/// A mesh of positions and vertex-index triangles, one wedge per vertex, one material.
Mesh indexed_mesh(const std::vector<float>& positions, const std::vector<uint32_t>& indices);

/// Loop subdivision (Loop 1987, "Smooth subdivision surfaces based on triangles"), `levels`
/// times, of the mesh's positions and faces. Boundary edges and edges with more than two
/// faces are treated as creases (cubic B-spline rule); vertices on more than two crease
/// edges stay put. Attributes are dropped. Each level multiplies the face count by 4.
Mesh loop_subdivide(const Mesh& mesh, uint32_t levels);

// ---- allocation counting ---------------------------------------------------------------

/// Net bytes the calling thread has allocated through global operator new (and
/// meshoptimizer's allocator, which install_allocation_counting() routes here) minus what
/// it freed, in requested sizes. Per thread: see allocation_counter.cpp.
int64_t allocated_bytes();
/// Forgets the calling thread's running peak: from now on peak >= allocated_bytes().
void reset_peak();
int64_t peak_allocated_bytes();
/// Points meshoptimizer's allocator at the counter. Call once before any meshopt call.
void install_allocation_counting();

/// What an adapter measured about its own work, without converting its input or output.
struct CoreStats {
  /// Wall time of the algorithm proper (OpenMesh: without building its TriMesh).
  double seconds = 0;
  /// CPU time of the calling thread over the same region. With TBB capped at one thread
  /// all the work runs on the calling thread, so this is the single-threaded cost without
  /// the waits a shared, loaded machine adds to wall time.
  double thread_cpu_seconds = 0;
  /// Peak bytes allocated above the level at the start of the method's work, up to the
  /// end of its core: the method's working set plus its result, including the structures
  /// a peer needs to run at all (meshopt's destination index buffer, OpenMesh's TriMesh).
  int64_t peak_bytes = 0;
  /// Input faces the method could not take (OpenMesh refuses non-manifold ones).
  uint32_t refused_faces = 0;
};

/// Times a region and records its allocation peak into a CoreStats (when not null).
class CoreScope {
 public:
  explicit CoreScope(CoreStats* stats);
  /// Restarts the clock only (memory keeps counting): for set-up that is counted in memory
  /// but not in time.
  void restart_clock();
  /// Records seconds and peak bytes; later calls overwrite.
  void finish();

 private:
  CoreStats* stats_;
  int64_t base_;
  double start_, start_cpu_;
};

// ---- the runtime benchmarks' camera ---------------------------------------------------

/// Frame i of `frames` of the fly-through (1920×1080, 60° vertical field of view): the
/// first third approaches along +z from 4 to 1.2 radii, the rest orbits once around the
/// vertical axis at 1.2–3.2 radii with a gentle bob in elevation. `eye_out` (optional)
/// receives the eye.
runtime::Camera fly_camera(const float center[3], float radius, uint32_t i, uint32_t frames,
                           float eye_out[3] = nullptr);

/// The sphere fly_camera frames: the centre and half the diagonal of the mesh's bounding box.
void fly_bounds(const Mesh& mesh, float center[3], float* radius);

/// A .lodh file of `mesh` + `hierarchy` written to the temporary directory (write_lodh) for a
/// benchmark to map; removed when this goes out of scope (a mapping keeps its pages).
struct TempLodh {
  std::string path;
  TempLodh(const Mesh& mesh, const Hierarchy& hierarchy, const std::string& tag, const LodhWriteOptions& options);
  ~TempLodh();
  TempLodh(const TempLodh&) = delete;
  TempLodh& operator=(const TempLodh&) = delete;
};

// ---- the simplifiers -------------------------------------------------------------------

/// meshopt_simplify on the welded positions, no error limit, to `target_faces`.
Mesh meshopt_simplify_to(const BenchMesh& input, uint32_t target_faces, CoreStats* stats = nullptr);

/// OpenMesh's Decimater with ModQuadric (no error limit) to `target_faces`.
Mesh openmesh_decimate_to(const BenchMesh& input, uint32_t target_faces, CoreStats* stats = nullptr);

/// Our hierarchy, built once, from which any face count is extracted. Hidden behind an
/// adapter so that the harness depends on the hierarchy API in one place only.
class OursHierarchy {
 public:
  virtual ~OursHierarchy() = default;
  /// The cut at the first LOD position with at most `target_faces` faces, extracted.
  virtual Mesh extract(uint32_t target_faces) const = 0;
};
/// Whether the hierarchy builder is part of the library (the harness prints "n/a" rows
/// for our method otherwise).
bool ours_available();
/// semisimp::build_hierarchy run to completion on the input.
std::unique_ptr<OursHierarchy> ours_build(const BenchMesh& input, CoreStats* stats = nullptr);

}  // namespace semisimp::bench
