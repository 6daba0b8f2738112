// The editor's action layer: every manipulation the window offers, as one C++ class that
// both the GUI (buttons, mouse, shortcuts) and the automation mode (--script) call, so a
// replayed session goes through exactly the code an artist's clicks do.
//
// The EditSession (authoring) is the source of truth: order list, positions, undo/redo and
// the journal. What is drawn and picked is a runtime Instance over a runtime Hierarchy made
// from the session's hierarchy (encoded to flat .lodh bytes in memory, then
// runtime::load_memory with the LOD-position tables, so the slider is a few writes per
// step). After an order edit the display is brought to the session's new cut by splitting
// and collapsing the differing nodes (the instance's hierarchy keeps the old order list, so
// the slider then walks the session's order with split/collapse) — a large change over a
// few frames, each within DisplayBudget and each showing a valid cut — and a fresh
// runtime hierarchy for the new order is made on a worker thread and swapped in when ready.
// The runtime's slider layout (LOD-position tables) makes slider steps a few writes, but its
// first split or collapse rebuilds the general layout, O(nodes + wedges + faces) (16–65 ms
// on 1.1M faces): so a second, "spare" instance over the same runtime hierarchy is kept by
// a thread of its own in the general layout at the display's cut once the slider rests
// (250 ms), and an order edit splits and collapses the spare and shows it (one full GPU
// upload of the cut) when it is ready, the display itself otherwise.
// A move (and its undo or redo) is shown at once by position overrides of the moved nodes
// on the displayed instance (runtime::Instance::set_position_overrides), and a runtime
// hierarchy with the new positions and bounds is made on the worker in the same way; the
// new instance needs no overrides. While the mouse drags a vertex, the move the drag would
// make is previewed the same way every frame (EditSession::preview_move) and committed as
// one move when the drag ends. A segment changes node ids, so the runtime hierarchy is
// made again before it returns.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <glm/glm.hpp>

#include "semisimp/authoring.h"
#include "semisimp/runtime.h"

namespace semisimp::editor {

namespace rt = semisimp::runtime;

/// A model as the editor opens it: a mesh (its hierarchy built with default options) or a
/// .lodh file (its stored hierarchy, order list and journal).
struct Model {
  std::string path;
  Mesh mesh;
  Hierarchy hierarchy;
  std::string journal;  ///< a .lodh file's stored journal, "" for none
};

/// Reads `path` (any mesh format authoring imports, or .lodh). Throws Error naming the file.
Model load_model(const std::string& path);

/// A runtime hierarchy and an instance over it showing one LOD position.
struct RuntimeCut {
  std::shared_ptr<const rt::Hierarchy> hierarchy;
  std::unique_ptr<rt::Instance> instance;
  double build_ms = 0;  ///< encode + load + instance + position, wall time
};

/// Encodes `mesh` + `h` as flat .lodh bytes in memory, loads them with the LOD-position
/// tables and makes an instance at LOD position `position` of h.order (refreshed, so its
/// first refresh() after this reports nothing). Throws Error{kInvalidData} on failure.
RuntimeCut make_runtime_cut(const Mesh& mesh, const Hierarchy& h, uint32_t position);
/// The two halves of make_runtime_cut: the encoding, which reads `mesh` and `h`, and the
/// load, which reads only the bytes (so a worker releases the session after the first).
std::vector<uint8_t> encode_for_runtime(const Mesh& mesh, const Hierarchy& h);
RuntimeCut load_runtime_cut(const std::vector<uint8_t>& bytes, const std::string& name, uint32_t position);

/// Where a pixel of the 3D view looks: the camera's matrices and the view's rectangle in
/// window pixels (y down from the window's top).
struct ScreenView {
  glm::mat4 view{1.0f}, projection{1.0f};
  float x = 0, y = 0, width = 1, height = 1;
  /// The world-space ray through window pixel (px, py): origin on the near plane.
  void ray(float px, float py, glm::vec3* origin, glm::vec3* direction) const;
  /// Window pixel of a world point; false when behind the camera.
  bool project(const glm::vec3& p, glm::vec2* pixel) const;
};

/// What the side-by-side view shows against the edited model.
enum class Reference : uint32_t { kNone, kOriginal, kAutomatic };

/// How a selection combines with the current one.
enum class SelectOp : uint32_t { kReplace, kAdd, kRemove };

/// One entry of the journal, for the panel.
struct JournalLine {
  std::string text;
};

/// Which kind of work the last call did, for the timing log.
/// How a large change of the displayed cut is spread over frames. An edit's display change
/// (or a slider step while the display walks a stale order) is a list of splits and
/// collapses in a legal order (parents split before their children, children collapsed
/// before their parents; by the tree's pre-order, so a chain stays within one batch); each
/// frame applies batches of `slice_ops` of it until `frame_ms` are spent, so every frame
/// shows a valid cut: a prefix of the list. An order edit (or undo, redo, slider step)
/// arriving meanwhile starts again from the cut shown; a pick finishes the change first.
struct DisplayBudget {
  /// Time (ms) a frame may spend on a pending display change; at least one batch is applied
  /// per frame, so a frame can exceed it by one batch. Infinity: every change at once.
  double frame_ms = 6.0;
  /// Operations per runtime batch (Instance::apply call): the granularity of the budget.
  uint32_t slice_ops = 256;
};

/// The last frame's part of a pending display change (advance_display, or the frame of the
/// edit itself).
struct DisplayProgress {
  uint32_t ops = 0;       ///< operations applied in the frame
  uint32_t ops_left = 0;  ///< still pending after it (0: the display shows the session's cut)
  uint32_t frames = 0;    ///< frames of the change so far, the edit's own included
  double ms = 0;          ///< the frame's runtime batches, wall time
  double cpu_ms = 0;      ///< the same as CPU time of the calling thread
  double latency_ms = 0;  ///< once done: from the change's start to the end of its last batch
};

struct ActionTiming {
  double edit_ms = 0;     ///< the session edit itself
  double display_ms = 0;  ///< bringing the display instance to the new cut (split/collapse or reload)
  double cut_ms = 0;      ///< of which: the split/collapse to the new cut (order edits)
  double first_op_ms = 0; ///< of cut_ms: the first split/collapse (a runtime layout switch after slider steps)
  double cut_cpu_ms = 0;  ///< the batch of cut_ms as CPU time of the main thread (not counting time others held the core)
  uint32_t ops = 0;       ///< splits + collapses to the new cut
  double highlight_ms = 0;  ///< of display_ms: the selection's highlight
  bool spare = false;       ///< the spare instance took the edit (see the file comment)
  uint32_t ops_left = 0;    ///< of ops: left for the following frames (DisplayBudget; advance_display)
};

class EditorActions {
 public:
  /// Takes the model; builds the session, the display (at position 0) and the reference
  /// (the automatic order of the model's hierarchy). Throws Error.
  explicit EditorActions(Model model);
  ~EditorActions();

  const EditSession& session() const { return session_; }
  const std::string& model_path() const { return path_; }

  // --- What is drawn ---------------------------------------------------------------------
  rt::Instance& display() { return *display_.instance; }
  /// The reference instance (original or automatic), or null when Reference::kNone.
  rt::Instance* reference_instance();
  /// Bumps whenever the display instance is replaced (the GPU buffers need a full upload).
  uint64_t display_generation() const { return display_generation_; }
  uint64_t reference_generation() const { return reference_generation_; }
  /// Bumps whenever the selection or its highlight changes.
  uint64_t selection_generation() const { return selection_generation_; }
  /// Per node of the display hierarchy: 1 for a selected node, 2 for an ancestor or a
  /// descendant of one (shown lighter), else 0.
  const std::vector<uint8_t>& highlight() const { return highlight_; }

  // --- A display change spread over frames (DisplayBudget) --------------------------------
  DisplayBudget display_budget;
  /// True while the display is on its way to the session's cut: it shows a valid cut between
  /// the previous one and the session's, and advance_display() goes on from it.
  bool display_pending() const { return pending_done_ < pending_splits_.size() + pending_collapses_.size(); }
  /// Applies the next part of a pending display change within display_budget (call once per
  /// frame before drawing; the window does). True when the display reached the session's cut
  /// in this call. What the frame did: last_progress().
  bool advance_display();
  /// Applies all of a pending display change at once.
  void finish_display();
  const DisplayProgress& last_progress() const { return progress_; }

  // --- Navigation (not edits) ------------------------------------------------------------
  void set_position(uint32_t k);
  void set_target(LodTarget t) { set_position(session_.resolve(t)); }
  void set_reference(Reference r);
  Reference reference() const { return reference_kind_; }

  // --- Selection (of cut nodes at the position where it was made) ------------------------
  SelectMode select_mode = SelectMode::kVertices;
  const std::vector<NodeId>& selection() const { return selection_; }
  uint32_t selection_position() const { return selection_position_; }
  void clear_selection();
  void select_nodes(const std::vector<NodeId>& nodes, SelectOp op);
  /// A click: the ray through window pixel (px, py) of `view` is picked against the display
  /// cut (Embree). Vertices mode: the cut node of the hit face's nearest corner; edges: both
  /// ends of the nearest edge; patches: the cut nodes whose patch has an original vertex in
  /// the ball of `radius` around the hit point. Returns false when nothing is hit.
  bool select_click(const ScreenView& view, float px, float py, float radius, SelectOp op);
  /// A brush stroke sample: the ball of `radius` (model units) around the picked point,
  /// selected in select_mode. Returns false when nothing is hit.
  bool select_brush(const ScreenView& view, float px, float py, float radius, SelectOp op);
  /// A box drag between window pixels (x0, y0) and (x1, y1), seen through `view`, of what
  /// is visible: vertices: cut vertices projecting inside; edges: cut edges with both ends
  /// inside; patches: cut nodes with an original vertex projecting inside — each only when
  /// visible at its pixel: the box's pixels are ray-cast against the displayed cut
  /// (Instance::pick_pixels) and a vertex counts when a pixel within one of its own shows a
  /// face around its cut node (so what is hidden behind the surface is not selected).
  void select_screen_box(const ScreenView& view, float x0, float y0, float x1, float y1, SelectOp op);
  /// A ball in model space (the edit scripts' "sphere").
  void select_sphere(const float center[3], float radius, SelectOp op);

  // --- Edits (each undoable and journaled; throw Error with a one-line message) ----------
  void refine_locally();
  void simplify_locally();
  /// Feature preservation: the selection (made at selection_position()) stays visible down
  /// to `to`, which must be coarser.
  void preserve(LodTarget to);
  /// Feature elimination: the selection becomes visible already at `to` (finer).
  void eliminate(LodTarget to);
  /// Moves one selected cut node (the selection must be exactly one node at the current
  /// position) by `delta` in model units.
  void move(const float delta[3], const MoveOptions& options);
  void move_node(NodeId node, const float delta[3], const MoveOptions& options);
  /// The drag preview of move(delta, options): the display shows the positions that move
  /// would give (position overrides), the session does not change. Call every frame of a
  /// drag with the delta so far, then move() with the final delta (which shows the same
  /// positions) or cancel_move_preview(). Same requirements and errors as move().
  void preview_move(const float delta[3], const MoveOptions& options);
  void cancel_move_preview();
  bool previewing() const { return !preview_nodes_.empty(); }
  void segment();
  bool undo();
  bool redo();
  /// One edit of an edit script (docs/edit-script.md), as JSON text: applied through
  /// EditSession::apply_script, then the display follows. `what` names it in errors.
  void apply_edit_json(const std::string& edit_json, const std::string& what);

  // --- Files (atomic writes) -------------------------------------------------------------
  void save_lodh(const std::string& path) const;
  void export_script(const std::string& path) const;
  /// The cut at the current position as a mesh (any export_mesh format).
  void export_current_lod(const std::string& path) const;
  /// A glTF MSFT_lod chain of the cuts with these face counts (strictly decreasing);
  /// screen coverages as `semisimp lods` computes them for a `viewport`-pixel-high view.
  void export_lods(const std::string& path, const std::vector<uint32_t>& faces, uint32_t viewport = 1080) const;

  const std::vector<JournalLine>& journal() const { return journal_lines_; }
  const ActionTiming& last_timing() const { return last_timing_; }

  /// True while a runtime hierarchy for the current order is being made on the worker. An
  /// edit waits only for the worker's encoding of the session (a few hundred ms on 1.1M
  /// faces), not for the load that follows; a newer edit's sync supersedes the older one.
  bool syncing() const { return pending_.valid(); }
  /// Swaps in the worker's result when it is ready (call once per frame). True if swapped.
  bool poll_sync();
  /// Waits for the worker and swaps its result in (automation, before the next step).
  void wait_sync();
  double last_sync_ms() const { return last_sync_ms_; }
  /// Waits up to `ms` milliseconds for the spare instance to rest at the displayed cut (the
  /// pause of a user between letting the slider go and clicking an edit gives it that time).
  /// True when it is ready, so the next order edit does not pay the runtime's layout switch.
  bool wait_spare(double ms);

 private:
  // What an edit changed, which picks how the display follows it.
  enum class EditKind : uint8_t { kOrder, kMove, kHierarchy };
  void after_order_edit(double edit_ms);
  // The spare instance (see the file comment). Its thread owns it while busy; the rest is
  // guarded by spare_mutex_.
  void spare_loop();
  /// The spare at the display's cut, taken out of the spare thread's hands, or null.
  std::unique_ptr<rt::Instance> take_spare();
  /// What the spare thread should follow: the display's hierarchy (null: none, as while the
  /// display's order is stale) and position.
  void follow_display(bool hierarchy_changed);
  /// Hands a no longer needed instance or hierarchy to the spare thread to free.
  void retire(RuntimeCut cut);
  void after_move_edit(double edit_ms);
  void after_hierarchy_edit(double edit_ms);
  /// Overrides the display's positions of `nodes` with the session's.
  void show_session_positions(const std::vector<NodeId>& nodes);
  void reload_display_now();
  void start_background_sync();
  /// Queues the change from the displayed cut (the prefix old_position of old_order, less
  /// what is still pending) to the session's, and applies its first part.
  void apply_session_cut(const std::vector<NodeId>& old_order, uint32_t old_position);
  /// Makes splits_ / collapses_ (a legal order) the pending change and applies its first part.
  void start_display_change();
  /// Applies batches of the pending change until `budget_ms` are spent (at least one).
  void apply_display_slices(double budget_ms);
  void drop_pending_change();
  /// Per node of the display hierarchy: its rank in the tree's pre-order (roots by
  /// descending id). Ids and tree change only with a segment.
  void rank_nodes();
  void move_display_to(uint32_t k);
  void refresh_reference();
  void rebuild_highlight();
  void rebuild_journal();
  void require_selection(const char* action, bool at_current_position) const;
  uint32_t nearest_corner_node(const rt::PickHit& hit, const glm::vec3& origin, const glm::vec3& dir,
                               uint32_t* edge_other) const;

  std::string path_;
  EditSession session_;
  // Display: its hierarchy's order equals session order iff display_order_current_.
  RuntimeCut display_;
  bool display_order_current_ = true;
  std::vector<NodeId> order_;         ///< copy of the session's order list (for the stale-order slider)
  uint32_t display_position_ = 0;     ///< the session position the display instance shows
  uint64_t display_generation_ = 1;
  std::future<RuntimeCut> pending_;   ///< the worker's runtime hierarchy for the current order
  std::shared_future<void> encoded_;  ///< ready once pending_'s worker no longer reads the session
  std::vector<std::future<RuntimeCut>> superseded_;  ///< older workers still loading; discarded
  /// Waits until no worker reads the session (the encoding half of a sync): what an edit
  /// needs before it changes the session. The load half goes on meanwhile.
  void release_session();
  void supersede_pending();
  uint64_t pending_edit_serial_ = 0;
  uint64_t edit_serial_ = 0;
  double last_sync_ms_ = 0;

  // Reference: the model's automatic order, loaded once.
  RuntimeCut reference_;
  std::vector<uint32_t> reference_faces_;  ///< face count per position of the automatic order
  Reference reference_kind_ = Reference::kNone;
  uint64_t reference_generation_ = 1;

  std::vector<NodeId> selection_;
  uint32_t selection_position_ = 0;
  std::vector<uint8_t> highlight_;
  std::vector<uint8_t> below_;                           ///< per node: its whole subtree is highlighted
  std::vector<uint32_t> highlighted_, highlight_stack_;  ///< the nonzero entries of highlight_; scratch
  std::vector<NodeId> highlight_of_;                     ///< the selection highlight_ shows
  uint64_t selection_generation_ = 1;

  // Scratch of apply_session_cut, kept to avoid allocating per edit.
  std::vector<uint8_t> marks_;
  std::vector<uint32_t> splits_, collapses_, candidates_;
  // The pending display change: pending_splits_ then pending_collapses_, applied up to
  // pending_done_ (an index into both, splits first).
  std::vector<uint32_t> pending_splits_, pending_collapses_;
  size_t pending_done_ = 0;
  std::chrono::steady_clock::time_point pending_start_;
  DisplayProgress progress_;
  std::vector<uint32_t> preorder_, rank_stack_;

  std::vector<JournalLine> journal_lines_;
  ActionTiming last_timing_;
  // Per undoable edit of this session: its kind, which says how the display follows when
  // it is undone or redone.
  std::vector<EditKind> undo_kind_, redo_kind_;
  bool step(bool back);  // undo (back) or redo
  rt::PickHit pick_at(const ScreenView& view, float px, float py, glm::vec3* o, glm::vec3* d);
  void edited(EditKind kind, double ms);  // bookkeeping after a new edit
  // The drag preview's nodes (ascending) and scratch for the overrides.
  std::vector<NodeId> preview_nodes_, preview_next_;
  std::vector<float> preview_xyz_;
  std::vector<uint32_t> override_ids_;
  std::vector<float> override_xyz_;

  std::mutex spare_mutex_;
  std::condition_variable spare_cv_;
  std::shared_ptr<const rt::Hierarchy> spare_want_;  ///< the hierarchy to keep a spare for, or null
  uint32_t spare_target_ = 0;                         ///< the position to keep it at
  std::unique_ptr<rt::Instance> spare_;               ///< ready: general layout at spare_position_
  uint32_t spare_position_ = ~0u;
  std::vector<RuntimeCut> retired_;                   ///< freed by the spare thread
  bool spare_stop_ = false;
  std::thread spare_thread_;
};

}  // namespace semisimp::editor
