// Hierarchy manipulation after Li & Watson, "Semiautomatic Simplification" (2001), §5.4:
// segmented resimplification of a user patch. The paper recreates the simplification
// state at the current cut (one queue entry per cut edge at its current error), removes the
// collapses crossing the patch border ("vertices on the patch boundary are assigned to the
// patch surround"), simplifies until the patch is one node, puts the removed collapses back
// and runs to completion. Here the cut's mesh is rebuilt by the builder with the patch and
// the surround as two partitions (BuildOptions::partition: collapses across labels wait until
// nothing else is left), and the new upper hierarchy is grafted (rebuild_above_cut).
// Partitions beyond the paper (several patches at once, by material, UV chart or skinning
// joint) rebuild the same way with each cut node labelled by the label most of its leaves
// carry. Either edit makes obsolete the edits whose effect lay wholly in what it replaced.
#include <algorithm>

#include "edit_internal.h"

namespace semisimp {
namespace {
std::string num(uint64_t x) { return std::to_string(x); }

const char* partition_name(PartitionBy by) {
  switch (by) {
    case PartitionBy::kMaterial: return "material";
    case PartitionBy::kUVChart: return "uv-chart";
    case PartitionBy::kSkin: return "skin";
  }
  return "?";
}
}  // namespace

// Edits made obsolete by a rebuild above the cut at P. The rebuild reads only the order
// list's first P entries and the nodes at or below the cut, so an edit whose every change
// lies above the cut (an order window starting at or after P, a move of nodes unapplied at
// P) can leave the journal, provided no edit kept after it read what it changed: a kept
// edit whose window, or the position it worked at, reaches beyond P might have. Walking
// from the newest edit back, the first kept edit that read beyond P ends all removals
// before it. Edits before an earlier segment name nodes of another numbering and stay.
void EditSession::Impl::find_obsolete(uint32_t P, std::vector<uint32_t>& out, std::vector<std::string>& why) const {
  bool read_above = false;
  for (size_t i = undo.size(); i-- > 0;) {
    const EditChange& e = undo[i];
    if (e.hierarchy) break;
    if (!e.obsolete_reason.empty()) continue;
    const std::string op = e.record.value("op", std::string("edit"));
    bool above = true, reads_above = e.position_before > P || e.position_after > P;
    std::string what;
    if (!e.pos_nodes.empty() || !e.quadric_nodes.empty()) {
      for (uint32_t n : e.pos_nodes) above = above && !applied(n, P);
      for (uint32_t n : e.quadric_nodes) above = above && !applied(n, P);
      what = "it changed only nodes above the cut at position " + num(P) + " (" + num(e.pos_nodes.size()) +
             " moved)";
    } else {
      const uint32_t end = e.start + uint32_t(e.after.size());
      above = e.start >= P;
      reads_above = reads_above || end > P;
      what = "it permuted only order indices " + num(e.start) + ".." + num(end) +
             ", all above the cut at position " + num(P);
    }
    if (above && !read_above) {
      out.push_back(uint32_t(i));
      why.push_back(op + ": " + what);
    } else if (reads_above) {
      read_above = true;
    }
  }
}

std::vector<ObsoleteEdit> EditSession::segment(const std::vector<NodeId>& patch) {
  Impl& s = *impl_;
  const uint32_t P = s.position;
  s.require_cut_nodes(patch, P, "segment");
  const uint32_t N = s.h.node_count();
  std::vector<uint32_t> label(N, 0);
  for (NodeId n : patch) label[n.value] = 1;
  // Border: patch nodes sharing a live face with the surround go to the surround.
  std::vector<uint32_t> map = s.cut_map(P);
  std::vector<uint32_t> border;
  for (uint32_t f = 0; f < s.mesh.face_count(); ++f) {
    uint32_t d = s.h.face_death[f].value;
    if (d == ~0u || s.applied(d, P)) continue;
    uint32_t c[3], in = 0;
    for (int k = 0; k < 3; ++k) {
      c[k] = map[s.mesh.corner_vertex(FaceId(f), k).value];
      in += label[c[k]];
    }
    if (in > 0 && in < 3)
      for (uint32_t x : c)
        if (label[x]) border.push_back(x);
  }
  for (uint32_t x : border) label[x] = 0;
  uint32_t inside = 0;
  for (NodeId n : patch) inside += label[n.value];
  if (inside == 0)
    throw Error(ErrorCode::kInvalidArgument, "segment: all " + num(patch.size()) +
                                                 " selected nodes lie on the patch border; select a larger patch");
  nlohmann::json nodes = nlohmann::json::array();
  for (NodeId n : patch) nodes.push_back(n.value);
  return s.rebuild_with_labels(
      std::move(label), {{"op", "segment"}, {"at", {{"position", P}}}, {"nodes", nodes}, {"patch_nodes", inside}});
}

std::vector<ObsoleteEdit> EditSession::Impl::rebuild_with_labels(std::vector<uint32_t> label, nlohmann::json record) {
  const uint32_t P = position;
  // The rebuild continues from the cut nodes' own quadrics (rebuild_above_cut seeds them).
  ensure_quadrics();
  if (bounds_dirty) {  // the rebuild copies the kept nodes' bounds
    compute_bounds(h, mesh);
    bounds_dirty = false;
  }
  BuildOptions o;
  o.partition = std::move(label);
  auto other = std::make_shared<Hierarchy>(detail::rebuild_above_valid_cut(h, mesh, P, o));

  EditChange c;
  find_obsolete(P, c.obsoleted, c.obsoleted_why);
  // The edit's index among the journal's edits once the obsolete ones have left.
  size_t journal_index = prior.size();
  for (const EditChange& e : undo) journal_index += e.obsolete_reason.empty();
  journal_index -= c.obsoleted.size();
  const std::string op = record["op"].get<std::string>();
  for (std::string& w : c.obsoleted_why) w += ", which the " + op + " (journal edit " + num(journal_index) + ") rebuilt";
  c.position_before = c.position_after = P;
  c.record = std::move(record);
  swap_hierarchy(*other);  // `other` now holds the hierarchy before, for undo
  c.hierarchy = std::move(other);
  const uint32_t index = uint32_t(undo.size());
  undo.push_back(std::move(c));
  redo.clear();
  mark_obsolete(undo.back(), index, true);
  debug_check();
  std::vector<ObsoleteEdit> out;
  const EditChange& made = undo.back();
  for (size_t i = made.obsoleted.size(); i-- > 0;)  // oldest first
    out.push_back({undo[made.obsoleted[i]].record.dump(), made.obsoleted_why[i]});
  return out;
}

std::vector<ObsoleteEdit> EditSession::partition(PartitionBy by) {
  Impl& s = *impl_;
  const uint32_t P = s.position, L = s.L();
  std::vector<uint32_t> vertex_label = partition_vertices(s.mesh, by);
  // Each cut node takes the label most of its leaves have (the lowest on a tie): sorting
  // (cut node, label) pairs makes each node's labels one run per label, in label order.
  std::vector<uint32_t> map = s.cut_map(P);
  std::vector<uint64_t> pairs(L);
  for (uint32_t v = 0; v < L; ++v) pairs[v] = (uint64_t(map[v]) << 32) | vertex_label[v];
  std::sort(pairs.begin(), pairs.end());
  std::vector<uint32_t> label(s.h.node_count(), 0), used;
  for (size_t i = 0; i < L;) {
    const uint32_t node = uint32_t(pairs[i] >> 32);
    size_t best = 0;
    while (i < L && uint32_t(pairs[i] >> 32) == node) {
      size_t k = i;
      while (k < L && pairs[k] == pairs[i]) ++k;
      if (k - i > best) best = k - i, label[node] = uint32_t(pairs[i]);
      i = k;
    }
    used.push_back(label[node]);
  }
  std::sort(used.begin(), used.end());
  const size_t labels = size_t(std::unique(used.begin(), used.end()) - used.begin());
  return s.rebuild_with_labels(std::move(label),
                               {{"op", "partition"}, {"at", {{"position", P}}}, {"by", partition_name(by)}, {"labels", labels}});
}

}  // namespace semisimp
