// The editor's action layer: every manipulation the window offers, as one C++ class that
// both the GUI (buttons, mouse, shortcuts) and the automation mode (--script) call, so a
// replayed session goes through exactly the code an artist's clicks do.
//
// The EditSession (authoring) is the source of truth: order list, positions, undo/redo and
// the journal. What is drawn and picked is a runtime Instance over a runtime Hierarchy made
// from the session's hierarchy (encoded to flat .lodh bytes in memory, then
// runtime::load_memory with the LOD-position tables, so the slider is a few writes per
// step). After an order edit the display is brought to the session's new cut at once by
// splitting and collapsing the differing nodes (the instance's hierarchy keeps the old order
// list, so the slider then walks the session's order with split/collapse), and a fresh
// runtime hierarchy for the new order is made on a worker thread and swapped in when ready.
// A move or a segment changes positions or node ids, so the runtime hierarchy is made again
// before the edit returns.
#pragma once

#include <cstdint>
#include <future>
#include <memory>
#include <string>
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
struct ActionTiming {
  double edit_ms = 0;     ///< the session edit itself
  double display_ms = 0;  ///< bringing the display instance to the new cut (split/collapse or reload)
  double cut_ms = 0;      ///< of which: the split/collapse to the new cut (order edits)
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
  /// A box drag between window pixels (x0, y0) and (x1, y1), seen through `view` (no
  /// occlusion test: what is behind is selected too). Vertices: cut vertices projecting
  /// inside; edges: cut edges with both ends inside; patches: cut nodes with an original
  /// vertex projecting inside.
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

  /// True while a runtime hierarchy for the current order is being made on the worker.
  bool syncing() const { return pending_.valid(); }
  /// Swaps in the worker's result when it is ready (call once per frame). True if swapped.
  bool poll_sync();
  /// Waits for the worker and swaps its result in (automation, before the next step).
  void wait_sync();
  double last_sync_ms() const { return last_sync_ms_; }

 private:
  void after_order_edit(double edit_ms);
  void after_geometry_edit(double edit_ms);
  void reload_display_now();
  void start_background_sync();
  void apply_session_cut(const std::vector<NodeId>& old_order, uint32_t old_position);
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
  uint64_t selection_generation_ = 1;

  // Scratch of apply_session_cut, kept to avoid allocating per edit.
  std::vector<uint8_t> marks_;
  std::vector<uint32_t> splits_, collapses_;

  std::vector<JournalLine> journal_lines_;
  ActionTiming last_timing_;
  // Per undoable edit of this session: whether it changed positions or ids (move,
  // segment), which needs a display reload when undone or redone.
  std::vector<bool> undo_geometry_, redo_geometry_;
  bool step(bool back);  // undo (back) or redo
  rt::PickHit pick_at(const ScreenView& view, float px, float py, glm::vec3* o, glm::vec3* d);
  void edited(bool geometry, double ms);  // bookkeeping after a new edit
};

}  // namespace semisimp::editor
