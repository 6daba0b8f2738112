// Peer 2: OpenMesh 9's Decimater with ModQuadric (Garland-Heckbert quadrics, as ours), the
// module's error limit unset so only the face target stops it. OpenMesh decimates its own
// half-edge TriMesh in place, so the input is built into one first; add_face refuses
// faces that would make the mesh non-manifold, and those are simply absent from its run.
// The timed core is the decimation proper (decimater set-up, initialize, decimate,
// garbage collection): building the TriMesh is left out of the time, in the peer's favour,
// but counted in its memory, since OpenMesh cannot decimate without it.
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include "bench_support.h"

namespace semisimp::bench {
namespace {

using OMesh = OpenMesh::TriMesh_ArrayKernelT<>;

}  // namespace

Mesh openmesh_decimate_to(const BenchMesh& input, uint32_t target_faces, CoreStats* stats) {
  // add_face prints one line per refused face; the count is reported instead.
  omerr().disable();
  CoreScope scope(stats);
  OMesh om;
  const uint32_t nv = input.mesh.vertex_count();
  om.reserve(nv, 3 * size_t(input.faces()), input.faces());
  std::vector<OMesh::VertexHandle> handles(nv);
  const float* p = input.mesh.positions.data();
  for (uint32_t v = 0; v < nv; ++v) handles[v] = om.add_vertex(OMesh::Point(p[3 * v], p[3 * v + 1], p[3 * v + 2]));
  uint32_t refused = 0;
  for (uint32_t f = 0; f < input.faces(); ++f)
    refused += !om.add_face(handles[input.indices[3 * f]], handles[input.indices[3 * f + 1]],
                            handles[input.indices[3 * f + 2]]).is_valid();
  scope.restart_clock();

  OpenMesh::Decimater::DecimaterT<OMesh> decimater(om);
  OpenMesh::Decimater::ModQuadricT<OMesh>::Handle quadric;
  decimater.add(quadric);
  decimater.module(quadric).unset_max_err();
  decimater.initialize();
  decimater.decimate_to_faces(0, target_faces);
  om.garbage_collection();
  scope.finish();
  if (stats) stats->refused_faces = refused;

  std::vector<float> positions(3 * size_t(om.n_vertices()));
  for (auto v : om.vertices()) {
    const OMesh::Point& q = om.point(v);
    for (int c = 0; c < 3; ++c) positions[3 * size_t(v.idx()) + c] = q[c];
  }
  std::vector<uint32_t> indices;
  indices.reserve(3 * om.n_faces());
  for (auto f : om.faces())
    for (auto v : om.fv_range(f)) indices.push_back(uint32_t(v.idx()));
  return indexed_mesh(positions, indices);
}

}  // namespace semisimp::bench
