// Cuts chosen by the hierarchy's own error measures instead of by the order list.
//
// A simplification hierarchy holds many cuts of any given size; the order list names one per
// LOD position, the prefix that greedy edge collapse happened to take (Li & Watson §5.1).
// For a face budget, cut_for_face_budget refines top-down instead, the way budget-driven
// hierarchical LOD selects a representation (Funkhouser & Séquin 1993; Luebke & Erikson 1997,
// "triangle-budget simplification"): starting at the roots, it repeatedly splits the front node
// whose collapse cost (qslim_error, the quadric error that ordered the collapse) is largest
// among those whose split still fits the budget. Because a collapse's cost is not monotone
// up the tree, this is not the order list reversed: a costly collapse below a cheap one is
// undone as soon as its parent is, and a split that would overshoot is passed over for smaller
// ones, so it stops only when no split of its front fits. cut_for_error returns the
// coarsest cut whose every cut node has error_bound at most the given bound: since the bound
// is monotone, "applied = bound <= E" is downward closed, and no valid cut with that guarantee
// has fewer faces (the order-list prefix of position_for_error is one such cut).
//
// Both ignore the order list, so they are for automatically built hierarchies; an edited order
// list is the author's choice of LODs and is followed through LOD positions instead.
#include <queue>
#include <utility>

#include "semisimp/authoring.h"

namespace semisimp {

AppliedSet cut_for_face_budget(const Hierarchy& h, uint32_t max_faces) {
  const uint32_t L = h.leaf_count, N = h.node_count();
  AppliedSet a(N, 1);
  // Faces of the roots' cut: those that die at a leaf never appear; every other face appears
  // once its death node is split, so the root cut has none and each split adds faces_removed.
  using Entry = std::pair<float, uint32_t>;  // (cost, node): largest cost first, then largest id
  std::vector<Entry> storage;
  storage.reserve(1024);
  std::priority_queue<Entry, std::vector<Entry>> q(std::less<Entry>(), std::move(storage));
  for (uint32_t n = L; n < N; ++n)
    if (!h.parent[n].valid()) q.push({h.qslim_error[n], n});
  uint64_t faces = 0;
  while (!q.empty()) {
    const uint32_t n = q.top().second;
    q.pop();
    if (faces + h.faces_removed[n] > max_faces) continue;  // a smaller split may still fit
    a[n] = 0;
    faces += h.faces_removed[n];
    for (int k = 0; k < 2; ++k) {
      const uint32_t c = h.children[2 * size_t(n) + k].value;
      if (c >= L) q.push({h.qslim_error[c], c});
    }
  }
  return a;
}

AppliedSet cut_for_error(const Hierarchy& h, float max_error) {
  AppliedSet a(h.node_count(), 1);
  for (uint32_t n = h.leaf_count; n < h.node_count(); ++n) a[n] = h.error_bound[n] <= max_error ? 1 : 0;
  return a;
}

}  // namespace semisimp
