// Partitions of a mesh's vertices for segmented simplification (Li & Watson §5.4 and its
// §1 animation case): by material, by UV chart, or by dominant skinning joint. A partition
// label per vertex is what BuildOptions::partition takes; border vertices join the side
// with the lowest label ("vertices on the patch boundary are assigned to the patch
// surround"), so every collapse within a label stays on one side of every border.
//
// UV charts are the connected components of faces under "shares an edge with the same
// wedge at both ends" (union-find over a sorted list of wedge-pair edges). O(faces log faces).
#include <algorithm>
#include <numeric>

#include "semisimp/authoring.h"

namespace semisimp {
namespace {

uint32_t find(std::vector<uint32_t>& uf, uint32_t x) {
  while (uf[x] != x) x = uf[x] = uf[uf[x]];
  return x;
}

}  // namespace

std::vector<uint32_t> partition_vertices(const Mesh& mesh, PartitionBy by) {
  validate_mesh(mesh);
  const uint32_t V = mesh.vertex_count(), F = mesh.face_count();
  std::vector<uint32_t> label(V, ~0u);
  auto assign_from_faces = [&](const std::vector<uint32_t>& face_label) {
    for (uint32_t f = 0; f < F; ++f)
      for (int k = 0; k < 3; ++k) {
        uint32_t v = mesh.corner_vertex(FaceId(f), k).value;
        label[v] = std::min(label[v], face_label[f]);
      }
  };
  switch (by) {
    case PartitionBy::kMaterial: {
      std::vector<uint32_t> fl(F);
      for (uint32_t f = 0; f < F; ++f) fl[f] = mesh.face_material[f].value;
      assign_from_faces(fl);
      break;
    }
    case PartitionBy::kUVChart: {
      // Edges keyed by their (sorted) wedge pair: faces sharing a key are UV-continuous.
      std::vector<std::pair<uint64_t, uint32_t>> edges;
      edges.reserve(3 * size_t(F));
      for (uint32_t f = 0; f < F; ++f)
        for (int k = 0; k < 3; ++k) {
          uint32_t a = mesh.corners[3 * size_t(f) + k].value, b = mesh.corners[3 * size_t(f) + (k + 1) % 3].value;
          edges.emplace_back(uint64_t(std::min(a, b)) << 32 | std::max(a, b), f);
        }
      std::sort(edges.begin(), edges.end());
      std::vector<uint32_t> uf(F);
      std::iota(uf.begin(), uf.end(), 0u);
      for (size_t i = 1; i < edges.size(); ++i)
        if (edges[i].first == edges[i - 1].first) {
          uint32_t a = find(uf, edges[i].second), b = find(uf, edges[i - 1].second);
          if (a != b) uf[std::max(a, b)] = std::min(a, b);
        }
      // Charts numbered by their lowest face, in face order.
      std::vector<uint32_t> chart(F, ~0u), fl(F);
      uint32_t charts = 0;
      for (uint32_t f = 0; f < F; ++f) {
        uint32_t root = find(uf, f);
        if (chart[root] == ~0u) chart[root] = charts++;
        fl[f] = chart[root];
      }
      assign_from_faces(fl);
      break;
    }
    case PartitionBy::kSkin: {
      if ((mesh.attributes & (kAttrJoints | kAttrWeights)) != (kAttrJoints | kAttrWeights))
        throw Error(ErrorCode::kInvalidArgument, "partition by skin: the mesh has no joints and weights");
      // Per vertex, the joint with the largest summed weight over its wedges (lowest joint on ties).
      std::vector<std::vector<std::pair<uint16_t, float>>> acc(V);
      for (uint32_t w = 0; w < mesh.wedge_count(); ++w) {
        auto& a = acc[mesh.wedge_vertex[w].value];
        for (int k = 0; k < 4; ++k) {
          uint16_t j = mesh.joints[4 * size_t(w) + k];
          float wt = mesh.weights[4 * size_t(w) + k];
          if (!(wt > 0)) continue;
          auto it = std::find_if(a.begin(), a.end(), [&](const auto& e) { return e.first == j; });
          if (it == a.end())
            a.emplace_back(j, wt);
          else
            it->second += wt;
        }
      }
      for (uint32_t v = 0; v < V; ++v) {
        float best = -1;
        uint32_t joint = 0;
        for (auto [j, wt] : acc[v])
          if (wt > best || (wt == best && j < joint)) best = wt, joint = j;
        label[v] = joint;
      }
      break;
    }
  }
  for (uint32_t& l : label)
    if (l == ~0u) l = 0;
  return label;
}

}  // namespace semisimp
