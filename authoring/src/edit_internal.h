// Internal state of an EditSession, shared by edit_session.cpp (positions, history,
// invariants), edit_order.cpp (the §5.2 reorderings), edit_select.cpp (selection) and
// edit_script.cpp (edit scripts and the journal).
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "semisimp/authoring.h"

namespace semisimp {

/// One edit as the history keeps it: the window of the order list it permuted, before and
/// after, the positions around it, and its journal record (an edit-script entry with the
/// selection resolved to nodes).
struct EditChange {
  // Order edits: the window [start, start + after.size()).
  uint32_t start = 0;
  std::vector<NodeId> before, after;
  uint32_t position_before = 0, position_after = 0;
  // Geometric edits: the nodes whose position (3 floats each) or quadric (10 doubles each)
  // changed, with the values before and after.
  std::vector<uint32_t> pos_nodes, quadric_nodes;
  std::vector<float> pos_before, pos_after;
  std::vector<double> quadric_before, quadric_after;
  // And the nodes whose bounds the move recomputed (edit_geometry.cpp), 9 floats each
  // (error bound, sphere, cone) before and after, so undo and redo restore them bit for bit.
  std::vector<uint32_t> bound_nodes;
  std::vector<float> bounds_before, bounds_after;
  // Hierarchy edits (segment, partition): the hierarchy not in effect — the one before
  // while the edit is applied, the one after while it is undone; undo and redo swap it
  // with the session's, so a hierarchy edit costs one stored hierarchy and no copy. And the
  // edits of the undo history it made obsolete (their indices there, and why).
  std::shared_ptr<Hierarchy> hierarchy;
  std::vector<uint32_t> obsoleted;
  std::vector<std::string> obsoleted_why;
  // Set while a later segment (undo-history index obsolete_by) has made this edit
  // obsolete: it is then listed in the journal's "obsolete" list, not in its edits.
  std::string obsolete_reason;
  uint32_t obsolete_by = ~0u;
  nlohmann::json record;
};

struct EditSession::Impl {
  Mesh mesh;
  Hierarchy h;
  std::vector<uint32_t> index;   // per node: its index in h.order; ~0u for leaves
  std::vector<uint32_t> counts;  // face count at every LOD position (order size + 1)
  uint32_t position = 0;
  std::vector<EditChange> undo, redo;
  nlohmann::json prior = nlohmann::json::array();  // edits of the prior journal
  nlohmann::json prior_obsolete = nlohmann::json::array();  // its "obsolete" list
  bool bounds_dirty = false;     // positions moved since compute_bounds last ran
  double grid = 0;               // placement rounding step of ancestor re-minimization
  // Vertex -> original faces (CSR), built by the first geometric edit.
  std::vector<uint32_t> vf_start, vf_faces;
  // The nodes whose positions the last move, undo or redo changed (ascending).
  std::vector<NodeId> last_moved;

  // Scratch marks, one per node, reset in O(1) by bumping the epoch.
  mutable std::vector<uint32_t> stamp;
  mutable uint32_t epoch = 0;
  uint32_t new_epoch() const {
    if (++epoch == 0) {
      std::fill(stamp.begin(), stamp.end(), 0u);
      epoch = 1;
    }
    return epoch;
  }

  uint32_t L() const { return h.leaf_count; }
  uint32_t size() const { return uint32_t(h.order.size()); }
  bool applied(uint32_t n, uint32_t k) const { return n < h.leaf_count || index[n] < k; }
  bool cut_node(uint32_t n, uint32_t k) const {
    if (!applied(n, k)) return false;
    uint32_t p = h.parent[n].value;
    return p == ~0u || !applied(p, k);
  }
  NodeId child(uint32_t n, int k) const { return h.children[2 * size_t(n) + k]; }

  /// Per node: its cut node at position k (nodes above the cut map to themselves' ~0u).
  std::vector<uint32_t> cut_map(uint32_t k) const;
  /// Throws Error{kInvalidArgument} unless every node is a cut node at position k.
  void require_cut_nodes(const std::vector<NodeId>& nodes, uint32_t k, const char* op) const;

  /// Replaces h.order[start, start + after.size()) by `after` (a permutation of it that
  /// keeps the partial order), sets the position, records the change for undo and the
  /// journal, and clears the redo history.
  void commit(uint32_t start, std::vector<NodeId> after, uint32_t new_position, nlohmann::json record);
  /// Writes a window into the order list and updates indices and face counts there.
  void write_window(uint32_t start, const std::vector<NodeId>& window);
  void debug_check() const;

  /// Undo (forward = false) or redo: the newest change of `from`, applied, goes to `to`.
  bool step(std::vector<EditChange>& from, std::vector<EditChange>& to, bool forward);
  /// Applies the position, quadric and bound values of a geometric change (after or before).
  void apply_geometry(const EditChange& c, bool after);
  /// The §5.3 move itself: validates, then changes positions (and quadrics) and returns the
  /// change with their values before and after; bounds and history are left to the caller.
  EditChange apply_move(NodeId node, const float delta[3], const MoveOptions& o);
  /// Recomputes the bounds the positions of c.pos_nodes affect (their ancestors', and the
  /// cones of leaves around moved leaves) and records them in c. O(moved + ancestors).
  void update_bounds(EditChange& c);
  void leaf_bounds(uint32_t v);      // as compute_bounds
  void interior_bounds(uint32_t n);  // from the children's stored bounds
  void ensure_adjacency();
  /// Swaps the session's hierarchy with `other` (a segment, its undo or redo) and rebuilds
  /// indices, face counts and scratch.
  void swap_hierarchy(Hierarchy& other);
  /// The undo-history edits (indices, newest first) a rebuild above the cut at position P
  /// makes obsolete, with why (edit_hierarchy.cpp).
  void find_obsolete(uint32_t P, std::vector<uint32_t>& out, std::vector<std::string>& why) const;
  /// Rebuilds the hierarchy above the cut at `position` with one partition label per node
  /// (segment, partition), records the change and the edits it makes obsolete.
  std::vector<ObsoleteEdit> rebuild_with_labels(std::vector<uint32_t> label, nlohmann::json record);
  /// Marks (obsolete = true) or clears the obsolete edits a segment change lists.
  void mark_obsolete(const EditChange& segment, uint32_t segment_index, bool obsolete);
  void ensure_quadrics();
};

std::string check_session(const EditSession::Impl& s);

namespace detail {
/// rebuild_above_cut for a hierarchy known to be valid (a session's): neither the input
/// nor the result is run through check_hierarchy in release builds (O(model) each; debug
/// builds assert the result). hierarchy_graft.cpp.
Hierarchy rebuild_above_valid_cut(const Hierarchy& h, const Mesh& mesh, uint32_t position, const BuildOptions& options,
                                  std::vector<NodeId>* node_map = nullptr);
}  // namespace detail

}  // namespace semisimp
