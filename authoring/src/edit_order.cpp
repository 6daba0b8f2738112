// Order manipulation after Li & Watson, "Semiautomatic Simplification" (2001), §5.2:
// refining and simplifying reordering, local refinement and simplification, feature
// preservation and elimination.
//
// Each edit is a stable partition of one window of the order list into two or three runs,
// chosen so that the partial order (a node after both children) survives:
//  * refining reordering of c from index i to k > i: scanning up from i+1, entries whose
//    child is c or an already met ancestor are ancestors (O(1) each, by marks); the first
//    k - i others come first, then c (now at k), then the ancestors met, in order;
//  * simplifying reordering of p from k to i < k: scanning down from k-1, entries whose
//    parent is p or a met descendant are descendants; the descendants met come first, then p
//    (at i), then the k - i others;
//  * local refinement at position P moves the selected cut nodes to the end of the applied
//    prefix (nothing after them in the prefix is their ancestor: a cut node's ancestors are
//    unapplied), local simplification moves the parents and their unapplied descendants to
//    the start of the unapplied suffix;
//  * preservation scans forward from the selection's position applying every collapse that
//    is not an ancestor of the selection until the face-count target is met, and defers the
//    ancestors behind them; elimination scans backward un-applying every collapse that is
//    not a descendant of the selection until the target is met.
// A window of w entries costs O(w) plus O(selection × depth) for marking ancestors; face
// counts are updated inside the window only (edit_session.cpp).
#include <algorithm>

#include "edit_internal.h"

namespace semisimp {
namespace {

std::string num(uint64_t x) { return std::to_string(x); }

nlohmann::json node_list(const std::vector<NodeId>& nodes) {
  nlohmann::json a = nlohmann::json::array();
  for (NodeId n : nodes) a.push_back(n.value);
  return a;
}

std::vector<NodeId> sorted_unique(std::vector<NodeId> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

// The face count a preservation/elimination target stands for, in the order before the edit.
uint32_t target_faces(const EditSession::Impl& s, LodTarget to) {
  return to.kind == LodTarget::kFaces ? to.value : s.counts[std::min(to.value, s.size())];
}

}  // namespace

uint32_t EditSession::reorder(NodeId n, uint32_t k) {
  Impl& s = *impl_;
  if (n.value >= s.h.node_count() || n.value < s.L())
    throw Error(ErrorCode::kInvalidArgument, "reorder: node " + num(n.value) + " is not an interior node");
  if (s.size() == 0) return 0;
  k = std::min(k, s.size() - 1);
  const uint32_t i = s.index[n.value];
  if (k == i) return i;
  const uint32_t mark = s.new_epoch();
  s.stamp[n.value] = mark;
  std::vector<NodeId> window;
  uint32_t start, landed;
  if (k > i) {  // refining: n later, ancestors met follow it
    std::vector<NodeId> others, ancestors;
    uint32_t j = i + 1;
    for (; j < s.size() && others.size() < k - i; ++j) {
      NodeId x = s.h.order[j];
      NodeId a = s.child(x.value, 0), b = s.child(x.value, 1);
      if ((a.valid() && s.stamp[a.value] == mark) || (b.valid() && s.stamp[b.value] == mark)) {
        s.stamp[x.value] = mark;
        ancestors.push_back(x);
      } else {
        others.push_back(x);
      }
    }
    start = i;
    landed = i + uint32_t(others.size());
    window = std::move(others);
    window.push_back(n);
    window.insert(window.end(), ancestors.begin(), ancestors.end());
  } else {  // simplifying: n earlier, descendants met precede it
    std::vector<NodeId> others, descendants;  // both collected in descending index order
    int64_t j = int64_t(i) - 1;
    for (; j >= 0 && others.size() < i - k; --j) {
      NodeId x = s.h.order[size_t(j)];
      NodeId p = s.h.parent[x.value];
      if (p.valid() && s.stamp[p.value] == mark) {
        s.stamp[x.value] = mark;
        descendants.push_back(x);
      } else {
        others.push_back(x);
      }
    }
    start = uint32_t(j + 1);
    landed = start + uint32_t(descendants.size());
    window.assign(descendants.rbegin(), descendants.rend());
    window.push_back(n);
    window.insert(window.end(), others.rbegin(), others.rend());
  }
  s.commit(start, std::move(window), s.position, {{"op", "reorder"}, {"node", n.value}, {"index", k}});
  return landed;
}

void EditSession::refine_locally(const std::vector<NodeId>& cut_nodes) {
  Impl& s = *impl_;
  const uint32_t P = s.position;
  s.require_cut_nodes(cut_nodes, P, "refine");
  std::vector<NodeId> sel;
  for (NodeId n : sorted_unique(cut_nodes))
    if (n.value >= s.L()) sel.push_back(n);  // leaves have nothing to refine
  if (sel.empty()) return;
  const uint32_t mark = s.new_epoch();
  uint32_t start = P;
  for (NodeId n : sel) {
    s.stamp[n.value] = mark;
    start = std::min(start, s.index[n.value]);
  }
  std::vector<NodeId> window, moved;
  window.reserve(P - start);
  for (uint32_t j = start; j < P; ++j) {
    NodeId x = s.h.order[j];
    (s.stamp[x.value] == mark ? moved : window).push_back(x);
  }
  window.insert(window.end(), moved.begin(), moved.end());
  s.commit(start, std::move(window), P - uint32_t(moved.size()),
           {{"op", "refine"}, {"at", {{"position", P}}}, {"nodes", node_list(sel)}});
}

void EditSession::simplify_locally(const std::vector<NodeId>& cut_nodes) {
  Impl& s = *impl_;
  const uint32_t P = s.position;
  s.require_cut_nodes(cut_nodes, P, "simplify");
  std::vector<NodeId> sel = sorted_unique(cut_nodes);
  const uint32_t mark = s.new_epoch();
  // The parents, and every unapplied node below them (depth-first through unapplied
  // interior children), must be applied.
  std::vector<uint32_t> stack;
  uint32_t end = P;
  for (NodeId n : sel) {
    uint32_t p = s.h.parent[n.value].value;
    if (p == ~0u || s.stamp[p] == mark) continue;  // a root, or a parent already taken
    s.stamp[p] = mark;
    stack.push_back(p);
  }
  if (stack.empty()) return;
  while (!stack.empty()) {
    uint32_t x = stack.back();
    stack.pop_back();
    end = std::max(end, s.index[x] + 1);
    for (int k = 0; k < 2; ++k) {
      uint32_t c = s.child(x, k).value;
      if (c >= s.L() && s.index[c] >= P && s.stamp[c] != mark) {
        s.stamp[c] = mark;
        stack.push_back(c);
      }
    }
  }
  std::vector<NodeId> window, rest;
  window.reserve(end - P);
  for (uint32_t j = P; j < end; ++j) {
    NodeId x = s.h.order[j];
    (s.stamp[x.value] == mark ? window : rest).push_back(x);
  }
  const uint32_t applied_now = uint32_t(window.size());
  window.insert(window.end(), rest.begin(), rest.end());
  s.commit(P, std::move(window), P + applied_now,
           {{"op", "simplify"}, {"at", {{"position", P}}}, {"nodes", node_list(sel)}});
}

void EditSession::preserve(const std::vector<NodeId>& nodes, uint32_t at, LodTarget to) {
  Impl& s = *impl_;
  at = std::min(at, s.size());
  s.require_cut_nodes(nodes, at, "preserve");
  const uint32_t F = target_faces(s, to);
  if (F >= s.counts[at])
    throw Error(ErrorCode::kInvalidArgument, "preserve: the target (" + num(F) + " faces) is not coarser than position " +
                                                 num(at) + " (" + num(s.counts[at]) + " faces)");
  std::vector<NodeId> sel = sorted_unique(nodes);
  const uint32_t mark = s.new_epoch();
  for (NodeId n : sel)  // every ancestor of the selection, each marked once
    for (uint32_t p = s.h.parent[n.value].value; p != ~0u && s.stamp[p] != mark; p = s.h.parent[p].value)
      s.stamp[p] = mark;
  std::vector<NodeId> window, deferred;
  uint32_t count = s.counts[at], j = at;
  for (; j < s.size() && count > F; ++j) {
    NodeId x = s.h.order[j];
    if (s.stamp[x.value] == mark) {
      deferred.push_back(x);
    } else {
      window.push_back(x);
      count -= s.h.faces_removed[x.value];
    }
  }
  const uint32_t new_position = at + uint32_t(window.size());
  window.insert(window.end(), deferred.begin(), deferred.end());
  s.commit(at, std::move(window), new_position,
           {{"op", "preserve"}, {"at", {{"position", at}}}, {"nodes", node_list(sel)}, {"to", {{"faces", F}}}});
}

void EditSession::eliminate(const std::vector<NodeId>& nodes, uint32_t at, LodTarget to) {
  Impl& s = *impl_;
  at = std::min(at, s.size());
  s.require_cut_nodes(nodes, at, "eliminate");
  const uint32_t F = target_faces(s, to);
  if (F <= s.counts[at])
    throw Error(ErrorCode::kInvalidArgument, "eliminate: the target (" + num(F) + " faces) is not finer than position " +
                                                 num(at) + " (" + num(s.counts[at]) + " faces)");
  std::vector<NodeId> sel = sorted_unique(nodes);
  const uint32_t mark = s.new_epoch();
  for (NodeId n : sel) s.stamp[n.value] = mark;
  std::vector<NodeId> kept, undone;  // both in descending index order
  uint32_t count = s.counts[at];
  int64_t j = int64_t(at) - 1;
  for (; j >= 0 && count < F; --j) {
    NodeId x = s.h.order[size_t(j)];
    NodeId p = s.h.parent[x.value];
    if (s.stamp[x.value] == mark || (p.valid() && s.stamp[p.value] == mark)) {
      s.stamp[x.value] = mark;  // a descendant of the selection: stays applied
      kept.push_back(x);
    } else {
      undone.push_back(x);
      count += s.h.faces_removed[x.value];
    }
  }
  const uint32_t start = uint32_t(j + 1);
  std::vector<NodeId> window(kept.rbegin(), kept.rend());
  window.insert(window.end(), undone.rbegin(), undone.rend());
  s.commit(start, std::move(window), start + uint32_t(kept.size()),
           {{"op", "eliminate"}, {"at", {{"position", at}}}, {"nodes", node_list(sel)}, {"to", {{"faces", F}}}});
}

}  // namespace semisimp
