// The edit session (Li & Watson §5.2): a hierarchy, its current order list, a LOD position,
// undo/redo and the journal.
//
// Every edit permutes one window [start, end) of the order list and keeps the partial order,
// so the multiset of collapses before `end` is unchanged and the face counts (prefix sums of
// faces_removed along the order) change only inside the window. The history therefore keeps,
// per edit, the window before and after and the positions around it; undo and redo rewrite
// the window in O(window), restoring the order list, the indices and the face counts bit for
// bit. The journal is the records of the undo history, behind those of the prior journal.
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "edit_internal.h"

namespace semisimp {
namespace {
std::string num(uint64_t x) { return std::to_string(x); }
}  // namespace

std::vector<NodeId> automatic_order(const Hierarchy& h) {
  if (!h.build_order.empty()) return h.build_order;
  std::vector<NodeId> order(h.interior_count());
  for (uint32_t i = 0; i < h.interior_count(); ++i) order[i] = NodeId(h.leaf_count + i);
  return order;
}

std::string check_build_order(const Hierarchy& h) {
  if (h.build_order.empty()) return "";
  if (h.parent.size() < h.leaf_count || h.children.size() != 2 * size_t(h.node_count()))
    return "build_order: the hierarchy's arrays are broken";
  const std::string e = check_order(h, h.build_order);
  return e.empty() ? "" : "build_order: " + e;
}

EditSession::EditSession(Mesh mesh, Hierarchy hierarchy, const std::string& prior_journal_json)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  std::string problem = check_hierarchy(hierarchy);
  if (problem.empty()) problem = check_build_order(hierarchy);
  if (problem.empty() && (hierarchy.leaf_count != mesh.vertex_count() || hierarchy.face_count != mesh.face_count() ||
                          hierarchy.face_death.size() != mesh.face_count()))
    problem = "the hierarchy was not built from this mesh (vertex or face counts differ)";
  if (!problem.empty()) throw Error(ErrorCode::kInvalidData, "edit session: " + problem);
  s.mesh = std::move(mesh);
  s.h = std::move(hierarchy);
  const uint32_t N = s.h.node_count();
  s.index.assign(N, ~0u);
  for (uint32_t i = 0; i < s.size(); ++i) s.index[s.h.order[i].value] = i;
  s.counts = face_counts(s.h, s.h.order);
  s.stamp.assign(N, 0u);
  MeshStats st = compute_stats(s.mesh);
  s.grid = std::ldexp(1.0, std::ilogb(std::max(double(st.diagonal()), 1e-30)) - 40);
  if (!prior_journal_json.empty()) {
    nlohmann::json j = nlohmann::json::parse(prior_journal_json, nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("edits") || !j["edits"].is_array())
      throw Error(ErrorCode::kInvalidData, "edit session: the prior journal is not an edit script");
    s.prior = j["edits"];
    if (j.contains("obsolete")) {
      if (!j["obsolete"].is_array())
        throw Error(ErrorCode::kInvalidData, "edit session: the prior journal's \"obsolete\" is not an array");
      s.prior_obsolete = j["obsolete"];
    }
  }
}

EditSession::~EditSession() = default;
EditSession::EditSession(EditSession&&) noexcept = default;
EditSession& EditSession::operator=(EditSession&&) noexcept = default;

const Mesh& EditSession::mesh() const { return impl_->mesh; }
const Hierarchy& EditSession::hierarchy() const {
  Impl& s = *impl_;
  if (s.bounds_dirty) {  // geometric edits moved nodes: bounds follow lazily
    compute_bounds(s.h, s.mesh);
    s.bounds_dirty = false;
  }
  return s.h;
}
uint32_t EditSession::position() const { return impl_->position; }
uint32_t EditSession::max_position() const { return impl_->size(); }
void EditSession::set_position(uint32_t k) { impl_->position = std::min(k, impl_->size()); }
uint32_t EditSession::face_count() const { return impl_->counts[impl_->position]; }
uint32_t EditSession::face_count_at(uint32_t k) const { return impl_->counts[std::min(k, impl_->size())]; }

uint32_t EditSession::resolve(LodTarget t) const {
  const Impl& s = *impl_;
  if (t.kind == LodTarget::kPosition) return std::min(t.value, s.size());
  // counts is non-increasing: the first position at or below the target.
  auto it = std::lower_bound(s.counts.begin(), s.counts.end(), t.value, std::greater<uint32_t>());
  return it == s.counts.end() ? s.size() : uint32_t(it - s.counts.begin());
}

uint32_t EditSession::order_index(NodeId n) const {
  return n.value < impl_->index.size() ? impl_->index[n.value] : ~0u;
}
bool EditSession::is_applied(NodeId n) const {
  return n.value < impl_->index.size() && impl_->applied(n.value, impl_->position);
}
bool EditSession::is_cut_node(NodeId n) const {
  return n.value < impl_->index.size() && impl_->cut_node(n.value, impl_->position);
}
NodeId EditSession::cut_node_of(VertexId leaf) const {
  const Impl& s = *impl_;
  if (leaf.value >= s.L()) return NodeId();
  uint32_t n = leaf.value;
  for (uint32_t p = s.h.parent[n].value; p != ~0u && s.applied(p, s.position); p = s.h.parent[p].value) n = p;
  return NodeId(n);
}

std::vector<NodeId> EditSession::cut_nodes() const {
  const Impl& s = *impl_;
  std::vector<NodeId> out;
  for (uint32_t n = 0; n < s.h.node_count(); ++n)
    if (s.cut_node(n, s.position)) out.push_back(NodeId(n));
  return out;
}

AppliedSet EditSession::applied() const {
  const Impl& s = *impl_;
  AppliedSet a(s.h.node_count(), 0);
  for (uint32_t n = 0; n < s.h.node_count(); ++n) a[n] = s.applied(n, s.position) ? 1 : 0;
  return a;
}

std::vector<uint32_t> EditSession::Impl::cut_map(uint32_t k) const {
  const uint32_t N = h.node_count();
  std::vector<uint32_t> map(N, ~0u);
  // Parents have greater ids than their children: one sweep down gives every applied node
  // its cut node (its own id, or its applied parent's cut node).
  for (uint32_t n = N; n-- > 0;) {
    if (!applied(n, k)) continue;
    uint32_t p = h.parent[n].value;
    map[n] = (p != ~0u && applied(p, k)) ? map[p] : n;
  }
  return map;
}

void EditSession::Impl::require_cut_nodes(const std::vector<NodeId>& nodes, uint32_t k, const char* op) const {
  for (NodeId n : nodes) {
    if (n.value >= h.node_count())
      throw Error(ErrorCode::kInvalidArgument, std::string(op) + ": node " + num(n.value) + " out of range (" +
                                                   num(h.node_count()) + " nodes)");
    if (!cut_node(n.value, k))
      throw Error(ErrorCode::kInvalidArgument,
                  std::string(op) + ": node " + num(n.value) + " is not in the cut at position " + num(k));
  }
}

void EditSession::Impl::swap_hierarchy(Hierarchy& other) {
  if (bounds_dirty) {  // the hierarchy put aside must not carry stale bounds
    compute_bounds(h, mesh);
    bounds_dirty = false;
  }
  std::swap(h, other);
  const uint32_t N = h.node_count();
  index.assign(N, ~0u);
  for (uint32_t i = 0; i < size(); ++i) index[h.order[i].value] = i;
  counts = face_counts(h, h.order);
  stamp.assign(N, 0u);
  epoch = 0;
}

void EditSession::Impl::write_window(uint32_t start, const std::vector<NodeId>& window) {
  for (size_t i = 0; i < window.size(); ++i) {
    h.order[start + i] = window[i];
    index[window[i].value] = uint32_t(start + i);
  }
  for (size_t i = 0; i < window.size(); ++i)
    counts[start + i + 1] = counts[start + i] - h.faces_removed[window[i].value];
}

void EditSession::Impl::commit(uint32_t start, std::vector<NodeId> after, uint32_t new_position,
                               nlohmann::json record) {
  EditChange c;
  c.start = start;
  c.before.assign(h.order.begin() + start, h.order.begin() + start + after.size());
  c.after = std::move(after);
  c.position_before = position;
  c.position_after = new_position;
  c.record = std::move(record);
  write_window(start, c.after);
  position = new_position;
  last_moved.clear();
  undo.push_back(std::move(c));
  redo.clear();
  debug_check();
}

void EditSession::Impl::debug_check() const {
#ifndef NDEBUG
  std::string problem = check_session(*this);
  if (!problem.empty()) {
    std::fprintf(stderr, "semisimp: edit session invariant broken: %s\n", problem.c_str());
    std::abort();
  }
#endif
}

// Moves the newest change of `from` onto `to`, applying its state after (forward) or before.
bool EditSession::Impl::step(std::vector<EditChange>& from, std::vector<EditChange>& to, bool forward) {
  if (from.empty()) return false;
  EditChange c = std::move(from.back());
  from.pop_back();
  if (c.hierarchy) swap_hierarchy(*c.hierarchy);
  // A segment sits on top of the edits it made obsolete: its index is the undo depth below it.
  if (!c.obsoleted.empty()) mark_obsolete(c, uint32_t(forward ? to.size() : from.size()), forward);
  write_window(c.start, forward ? c.after : c.before);
  apply_geometry(c, forward);
  last_moved.clear();
  for (uint32_t n : c.pos_nodes) last_moved.push_back(NodeId(n));
  std::sort(last_moved.begin(), last_moved.end());
  position = forward ? c.position_after : c.position_before;
  to.push_back(std::move(c));
  debug_check();
  return true;
}

void EditSession::Impl::mark_obsolete(const EditChange& seg, uint32_t segment_index, bool obsolete) {
  for (size_t i = 0; i < seg.obsoleted.size(); ++i) {
    EditChange& e = undo[seg.obsoleted[i]];
    e.obsolete_reason = obsolete ? seg.obsoleted_why[i] : std::string();
    e.obsolete_by = obsolete ? segment_index : ~0u;
  }
}

bool EditSession::undo() { return impl_->step(impl_->undo, impl_->redo, false); }
bool EditSession::redo() { return impl_->step(impl_->redo, impl_->undo, true); }

size_t EditSession::undo_depth() const { return impl_->undo.size(); }
size_t EditSession::redo_depth() const { return impl_->redo.size(); }

std::string check_session(const EditSession::Impl& s) {
  std::string e = check_order(s.h, s.h.order);
  if (e.empty()) e = check_build_order(s.h);
  if (!e.empty()) return e;
  for (uint32_t i = 0; i < s.size(); ++i)
    if (s.index[s.h.order[i].value] != i) return "index of node " + num(s.h.order[i].value) + " is stale";
  std::vector<uint32_t> counts = face_counts(s.h, s.h.order);
  if (counts != s.counts) return "face counts are stale";
  if (s.position > s.size()) return "position beyond the order list";
  return "";
}

std::string EditSession::check() const { return check_session(*impl_); }

}  // namespace semisimp
