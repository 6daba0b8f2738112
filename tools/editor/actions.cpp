// EditorActions: the one path from a user's (or a script's) intent to the EditSession and
// back to the display. See actions.h for the display strategy. Invariants kept here:
//  * after every call the display instance shows the cut of the session's position
//    (display_position_ == session_.position()), either through its own order list
//    (display_order_current_) or by split/collapse along order_, the session's;
//  * the session is never mutated while the worker reads it (every edit first waits);
//  * the selection holds cut nodes of selection_position_, ascending, without repeats.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>

#include <glm/gtc/matrix_transform.hpp>

#include "actions.h"

namespace semisimp::editor {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

bool is_geometry_op(const std::string& op) { return op == "move" || op == "segment"; }

std::vector<NodeId> unique_sorted(std::vector<NodeId> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

glm::vec3 vertex_position(const rt::Instance& inst, uint32_t v) {
  const uint32_t stride = inst.hierarchy().vertex_stride();
  const float* p = inst.vertices().data() + size_t(v) * stride;
  return {p[0], p[1], p[2]};
}

float segment_distance(const glm::vec3& p, const glm::vec3& a, const glm::vec3& b) {
  const glm::vec3 ab = b - a;
  const float l2 = glm::dot(ab, ab);
  const float t = l2 > 0 ? std::clamp(glm::dot(p - a, ab) / l2, 0.0f, 1.0f) : 0.0f;
  return glm::length(p - (a + t * ab));
}

}  // namespace

void ScreenView::ray(float px, float py, glm::vec3* origin, glm::vec3* direction) const {
  const float nx = 2.0f * (px - x) / width - 1.0f, ny = 1.0f - 2.0f * (py - y) / height;
  const glm::mat4 inv = glm::inverse(projection * view);
  glm::vec4 n = inv * glm::vec4(nx, ny, -1.0f, 1.0f), f = inv * glm::vec4(nx, ny, 1.0f, 1.0f);
  const glm::vec3 a = glm::vec3(n) / n.w, b = glm::vec3(f) / f.w;
  *origin = a;
  *direction = glm::normalize(b - a);
}

bool ScreenView::project(const glm::vec3& p, glm::vec2* pixel) const {
  const glm::vec4 c = projection * view * glm::vec4(p, 1.0f);
  if (c.w <= 0) return false;
  pixel->x = x + (c.x / c.w * 0.5f + 0.5f) * width;
  pixel->y = y + (0.5f - c.y / c.w * 0.5f) * height;
  return true;
}

EditorActions::EditorActions(Model model)
    : path_(model.path), session_(std::move(model.mesh), std::move(model.hierarchy), model.journal) {
  display_ = make_runtime_cut(session_.mesh(), session_.hierarchy(), 0);
  order_ = session_.hierarchy().order;
  highlight_.assign(display_.hierarchy->node_count(), 0);
  rebuild_journal();
}

EditorActions::~EditorActions() {
  if (pending_.valid()) pending_.wait();
}

rt::Instance* EditorActions::reference_instance() {
  if (reference_kind_ == Reference::kNone || !reference_.instance) return nullptr;
  return reference_.instance.get();
}

// --- Navigation ---------------------------------------------------------------------------

void EditorActions::move_display_to(uint32_t k) {
  rt::Instance& inst = *display_.instance;
  if (display_order_current_) {
    inst.set_lod_position(k);
  } else {  // the instance's own order is stale: walk the session's
    for (uint32_t i = display_position_; i < k; ++i) inst.collapse(rt::NodeId(order_[i].value));
    for (uint32_t i = display_position_; i > k; --i) inst.split(rt::NodeId(order_[i - 1].value));
  }
  display_position_ = k;
}

void EditorActions::set_position(uint32_t k) {
  session_.set_position(k);
  move_display_to(session_.position());
  refresh_reference();
}

void EditorActions::set_reference(Reference r) {
  if (r != Reference::kNone && !reference_.instance) {
    Hierarchy automatic = session_.hierarchy();
    automatic.order = automatic_order(automatic);
    reference_faces_ = face_counts(automatic, automatic.order);
    reference_ = make_runtime_cut(session_.mesh(), automatic, 0);
  }
  if (r != reference_kind_) ++reference_generation_;
  reference_kind_ = r;
  refresh_reference();
}

void EditorActions::refresh_reference() {
  if (reference_kind_ == Reference::kNone || !reference_.instance) return;
  uint32_t k = 0;
  if (reference_kind_ == Reference::kAutomatic) {
    // Smallest position of the automatic order with at most the edited cut's face count.
    const uint32_t target = session_.face_count();
    auto it = std::lower_bound(reference_faces_.begin(), reference_faces_.end(), target, std::greater<uint32_t>());
    k = uint32_t(std::min<size_t>(it - reference_faces_.begin(), reference_faces_.size() - 1));
  }
  reference_.instance->set_lod_position(k);
}

// --- Selection ----------------------------------------------------------------------------

void EditorActions::clear_selection() {
  selection_.clear();
  selection_position_ = session_.position();
  rebuild_highlight();
}

void EditorActions::select_nodes(const std::vector<NodeId>& nodes, SelectOp op) {
  std::vector<NodeId> checked = session_.select_nodes(nodes);  // throws unless all are cut nodes
  // A selection belongs to one position: adding at another position starts a new one.
  if (op == SelectOp::kReplace || selection_position_ != session_.position()) {
    if (op == SelectOp::kRemove) checked.clear();
    selection_ = unique_sorted(std::move(checked));
  } else if (op == SelectOp::kAdd) {
    selection_.insert(selection_.end(), checked.begin(), checked.end());
    selection_ = unique_sorted(std::move(selection_));
  } else {
    std::vector<NodeId> kept;
    std::set_difference(selection_.begin(), selection_.end(), checked.begin(), checked.end(), std::back_inserter(kept));
    selection_ = std::move(kept);
  }
  selection_position_ = session_.position();
  rebuild_highlight();
}

uint32_t EditorActions::nearest_corner_node(const rt::PickHit& hit, const glm::vec3& origin, const glm::vec3& dir,
                                            uint32_t* edge_other) const {
  const rt::Instance& inst = *display_.instance;
  const glm::vec3 p = origin + hit.t * dir;
  const uint32_t* idx = inst.indices().data() + 3 * size_t(hit.face_slot);
  glm::vec3 c[3];
  for (int k = 0; k < 3; ++k) c[k] = vertex_position(inst, idx[k]);
  int best = 0;
  for (int k = 1; k < 3; ++k)
    if (glm::length(p - c[k]) < glm::length(p - c[best])) best = k;
  if (edge_other) {
    int e = 0;
    float d = 1e30f;
    for (int k = 0; k < 3; ++k) {
      const float dk = segment_distance(p, c[k], c[(k + 1) % 3]);
      if (dk < d) d = dk, e = k;
    }
    *edge_other = inst.vertex_nodes()[idx[(e + 1) % 3]];
    return inst.vertex_nodes()[idx[e]];
  }
  return inst.vertex_nodes()[idx[best]];
}

// The displayed cut under pixel (px, py): the eye ray (o, d) and what it hits.
rt::PickHit EditorActions::pick_at(const ScreenView& view, float px, float py, glm::vec3* o, glm::vec3* d) {
  view.ray(px, py, o, d);
  rt::PickHit hit;
  rt::Status st = display_.instance->pick(&o->x, &d->x, 1e30f, &hit);
  if (!st.ok()) throw Error(ErrorCode::kInvalidData, "pick: " + st.message());
  return hit;
}

bool EditorActions::select_click(const ScreenView& view, float px, float py, float radius, SelectOp op) {
  if (select_mode == SelectMode::kPatches) return select_brush(view, px, py, radius, op);
  glm::vec3 o, d;
  const rt::PickHit hit = pick_at(view, px, py, &o, &d);
  if (!hit.hit) return false;
  std::vector<NodeId> nodes;
  if (select_mode == SelectMode::kEdges) {
    uint32_t b = rt::kNone;
    const uint32_t a = nearest_corner_node(hit, o, d, &b);
    nodes = {NodeId(a), NodeId(b)};
  } else {
    nodes = {NodeId(nearest_corner_node(hit, o, d, nullptr))};
  }
  select_nodes(nodes, op);
  return true;
}

bool EditorActions::select_brush(const ScreenView& view, float px, float py, float radius, SelectOp op) {
  glm::vec3 o, d;
  const rt::PickHit hit = pick_at(view, px, py, &o, &d);
  if (!hit.hit) return false;
  const glm::vec3 p = o + hit.t * d;
  select_nodes(session_.select_sphere(&p.x, radius, select_mode), op);
  return true;
}

void EditorActions::select_screen_box(const ScreenView& view, float x0, float y0, float x1, float y1, SelectOp op) {
  const float lx = std::min(x0, x1), hx = std::max(x0, x1), ly = std::min(y0, y1), hy = std::max(y0, y1);
  auto inside = [&](const glm::vec3& p) {
    glm::vec2 s;
    return view.project(p, &s) && s.x >= lx && s.x <= hx && s.y >= ly && s.y <= hy;
  };
  const rt::Instance& inst = *display_.instance;
  std::vector<NodeId> nodes;
  if (select_mode == SelectMode::kPatches) {
    const Mesh& mesh = session_.mesh();
    for (uint32_t v = 0; v < mesh.vertex_count(); ++v)
      if (inside({mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]}))
        nodes.push_back(session_.cut_node_of(VertexId(v)));
  } else {
    std::vector<uint8_t> in(inst.vertex_count());
    for (uint32_t v = 0; v < inst.vertex_count(); ++v) in[v] = inside(vertex_position(inst, v));
    const auto idx = inst.indices();
    const auto vn = inst.vertex_nodes();
    if (select_mode == SelectMode::kVertices) {
      for (uint32_t v = 0; v < inst.vertex_count(); ++v)
        if (in[v]) nodes.push_back(NodeId(vn[v]));
    } else {
      for (size_t f = 0; f + 2 < idx.size(); f += 3)
        for (int k = 0; k < 3; ++k) {
          const uint32_t a = idx[f + k], b = idx[f + (k + 1) % 3];
          if (in[a] && in[b]) nodes.push_back(NodeId(vn[a])), nodes.push_back(NodeId(vn[b]));
        }
    }
  }
  select_nodes(unique_sorted(std::move(nodes)), op);
}

void EditorActions::select_sphere(const float center[3], float radius, SelectOp op) {
  select_nodes(session_.select_sphere(center, radius, select_mode), op);
}

void EditorActions::rebuild_highlight() {
  const rt::Hierarchy& h = *display_.hierarchy;
  highlight_.assign(h.node_count(), 0);
  const auto parent = h.parent();
  const auto children = h.children();
  std::vector<uint32_t> stack;
  for (NodeId n : selection_) {
    if (n.value >= highlight_.size()) continue;
    for (uint32_t p = parent[n.value]; p != rt::kNone && highlight_[p] == 0; p = parent[p]) highlight_[p] = 2;
    stack.assign(1, n.value);
    while (!stack.empty()) {  // the subtree: what the node becomes at finer positions
      const uint32_t m = stack.back();
      stack.pop_back();
      if (m >= h.leaf_count())
        for (int k = 0; k < 2; ++k)
          if (highlight_[children[2 * m + k]] == 0) highlight_[children[2 * m + k]] = 2, stack.push_back(children[2 * m + k]);
    }
  }
  for (NodeId n : selection_)
    if (n.value < highlight_.size()) highlight_[n.value] = 1;
  ++selection_generation_;
}

void EditorActions::require_selection(const char* action, bool at_current_position) const {
  if (selection_.empty()) throw Error(ErrorCode::kInvalidArgument, std::string(action) + ": nothing is selected");
  if (at_current_position && selection_position_ != session_.position())
    throw Error(ErrorCode::kInvalidArgument,
                std::string(action) + ": the selection was made at position " + std::to_string(selection_position_) +
                    ", the slider is at " + std::to_string(session_.position()) +
                    " (move the slider back or select again)");
}

// --- Edits --------------------------------------------------------------------------------

void EditorActions::apply_session_cut(const std::vector<NodeId>& old_order, uint32_t old_position) {
  // The display shows the prefix [0, old_position) of old_order; the session's cut is the
  // prefix [0, position) of its new order. Both lists agree before their first difference
  // `lo`, so only old_order[lo, old_position) and new_order[lo, position) can change state:
  // O(window), plus one scan for `lo`. Splits go first, parents before children (descending
  // ids), then collapses, children first (ascending ids): every operation is then legal
  // (a node to split has no applied parent that stays; a node to collapse has both
  // children applied by then).
  rt::Instance& inst = *display_.instance;
  const std::vector<NodeId>& new_order = session_.hierarchy().order;
  const uint32_t new_position = session_.position();
  const size_t common = std::min(old_order.size(), new_order.size());
  const uint32_t lo = uint32_t(std::min<size_t>(
      std::min(old_position, new_position),
      std::mismatch(old_order.begin(), old_order.begin() + common, new_order.begin()).first - old_order.begin()));
  if (marks_.size() != highlight_.size()) marks_.assign(highlight_.size(), 0);
  for (uint32_t i = lo; i < old_position; ++i) marks_[old_order[i].value] |= 2;  // applied now
  for (uint32_t i = lo; i < new_position; ++i) marks_[new_order[i].value] |= 1;  // applied after
  splits_.clear();
  collapses_.clear();
  for (uint32_t i = lo; i < old_position; ++i)
    if (marks_[old_order[i].value] == 2) splits_.push_back(old_order[i].value);
  for (uint32_t i = lo; i < new_position; ++i)
    if (marks_[new_order[i].value] == 1) collapses_.push_back(new_order[i].value);
  for (uint32_t i = lo; i < old_position; ++i) marks_[old_order[i].value] = 0;
  for (uint32_t i = lo; i < new_position; ++i) marks_[new_order[i].value] = 0;
  std::sort(splits_.begin(), splits_.end(), std::greater<uint32_t>());
  std::sort(collapses_.begin(), collapses_.end());
  for (uint32_t n : splits_) inst.split(rt::NodeId(n));
  for (uint32_t n : collapses_) inst.collapse(rt::NodeId(n));
}

void EditorActions::after_order_edit(double edit_ms) {
  ++edit_serial_;
  const auto t0 = Clock::now();
  const auto c0 = Clock::now();
  apply_session_cut(order_, display_position_);
  const double cut_ms = ms_since(c0);
  order_ = session_.hierarchy().order;
  display_position_ = session_.position();
  display_order_current_ = false;
  refresh_reference();
  // The selection keeps the nodes that are still cut nodes where it was made.
  const auto parent = display_.hierarchy->parent();
  std::vector<NodeId> kept;
  for (NodeId n : selection_) {
    const bool applied = n.value < display_.hierarchy->leaf_count() || session_.order_index(n) < selection_position_;
    const uint32_t p = parent[n.value];
    if (applied && (p == rt::kNone || session_.order_index(NodeId(p)) >= selection_position_)) kept.push_back(n);
  }
  selection_ = std::move(kept);
  rebuild_highlight();
  rebuild_journal();
  last_timing_ = {edit_ms, ms_since(t0), cut_ms};
  start_background_sync();
}

void EditorActions::after_geometry_edit(double edit_ms) {
  ++edit_serial_;
  const auto t0 = Clock::now();
  reload_display_now();
  selection_.clear();
  selection_position_ = session_.position();
  rebuild_highlight();
  rebuild_journal();
  refresh_reference();
  last_timing_ = {edit_ms, ms_since(t0), 0.0};
}

void EditorActions::reload_display_now() {
  display_ = make_runtime_cut(session_.mesh(), session_.hierarchy(), session_.position());
  order_ = session_.hierarchy().order;
  display_order_current_ = true;
  display_position_ = session_.position();
  ++display_generation_;
}

void EditorActions::start_background_sync() {
  const Mesh& mesh = session_.mesh();
  const Hierarchy& h = session_.hierarchy();  // bounds made current here, on this thread
  const uint32_t k = session_.position();
  pending_ = std::async(std::launch::async, [&mesh, &h, k] { return make_runtime_cut(mesh, h, k); });
}

bool EditorActions::poll_sync() {
  if (!pending_.valid() || pending_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return false;
  RuntimeCut cut = pending_.get();  // a failure throws here; the stale display stays usable
  cut.instance->set_lod_position(display_position_);
  (void)cut.instance->refresh();
  last_sync_ms_ = cut.build_ms;
  display_ = std::move(cut);
  display_order_current_ = true;
  ++display_generation_;
  return true;
}

void EditorActions::wait_sync() {
  if (!pending_.valid()) return;
  pending_.wait();
  poll_sync();
}

void EditorActions::refine_locally() {
  require_selection("refine", true);
  wait_sync();
  std::vector<NodeId> next;  // the children replace the refined nodes in the selection
  const Hierarchy& h = session_.hierarchy();
  for (NodeId n : selection_)
    if (!h.is_leaf(n)) next.push_back(h.children[2 * n.value]), next.push_back(h.children[2 * n.value + 1]);
    else next.push_back(n);
  const auto t0 = Clock::now();
  session_.refine_locally(selection_);
  const double ms = ms_since(t0);
  selection_ = unique_sorted(std::move(next));
  selection_position_ = session_.position();
  edited(false, ms);
}

void EditorActions::simplify_locally() {
  require_selection("simplify", true);
  wait_sync();
  std::vector<NodeId> next;
  const Hierarchy& h = session_.hierarchy();
  for (NodeId n : selection_) next.push_back(h.parent[n.value].valid() ? h.parent[n.value] : n);
  const auto t0 = Clock::now();
  session_.simplify_locally(selection_);
  const double ms = ms_since(t0);
  selection_ = unique_sorted(std::move(next));
  selection_position_ = session_.position();
  edited(false, ms);
}

void EditorActions::preserve(LodTarget to) {
  require_selection("preserve", false);
  wait_sync();
  const auto t0 = Clock::now();
  session_.preserve(selection_, selection_position_, to);
  edited(false, ms_since(t0));
}

void EditorActions::eliminate(LodTarget to) {
  require_selection("eliminate", false);
  wait_sync();
  const auto t0 = Clock::now();
  session_.eliminate(selection_, selection_position_, to);
  edited(false, ms_since(t0));
}

void EditorActions::move(const float delta[3], const MoveOptions& options) {
  require_selection("move", true);
  if (selection_.size() != 1)
    throw Error(ErrorCode::kInvalidArgument,
                "move: select exactly one vertex (" + std::to_string(selection_.size()) + " are selected)");
  move_node(selection_[0], delta, options);
}

void EditorActions::move_node(NodeId node, const float delta[3], const MoveOptions& options) {
  wait_sync();
  const auto t0 = Clock::now();
  session_.move(node, delta, options);
  edited(true, ms_since(t0));
}

void EditorActions::segment() {
  require_selection("segment", true);
  wait_sync();
  const auto t0 = Clock::now();
  session_.segment(selection_);
  edited(true, ms_since(t0));
}

// After a new edit: its kind goes on the undo side (the redo side is gone) and the display
// follows (order edits incrementally, geometry edits by a reload).
void EditorActions::edited(bool geometry, double ms) {
  undo_geometry_.push_back(geometry);
  redo_geometry_.clear();
  if (geometry) after_geometry_edit(ms);
  else after_order_edit(ms);
}

bool EditorActions::undo() { return step(true); }
bool EditorActions::redo() { return step(false); }

// One history step either way: the session steps, and the flag of whether the edit changed
// positions or ids moves to the other stack and picks how the display follows.
bool EditorActions::step(bool back) {
  wait_sync();
  const auto t0 = Clock::now();
  if (!(back ? session_.undo() : session_.redo())) return false;
  const double ms = ms_since(t0);
  std::vector<bool>& from = back ? undo_geometry_ : redo_geometry_;
  std::vector<bool>& to = back ? redo_geometry_ : undo_geometry_;
  const bool geometry = !from.empty() && from.back();
  if (!from.empty()) from.pop_back();
  to.push_back(geometry);
  if (geometry) after_geometry_edit(ms);
  else after_order_edit(ms);
  return true;
}

void EditorActions::apply_edit_json(const std::string& edit_json, const std::string& what) {
  nlohmann::json edit = nlohmann::json::parse(edit_json, nullptr, false);
  if (edit.is_discarded() || !edit.is_object())
    throw Error(ErrorCode::kMalformed, what + ": an edit must be a JSON object");
  const std::string op = edit.value("op", "");
  wait_sync();
  nlohmann::json script = {{"format", "semisimp-edit-script"}, {"version", 1}, {"edits", nlohmann::json::array({edit})}};
  const size_t depth = session_.undo_depth();
  const auto t0 = Clock::now();
  session_.apply_script(script.dump(), what);
  const double ms = ms_since(t0);
  if (session_.undo_depth() == depth) {  // navigation ("position"): not an edit
    move_display_to(session_.position());
    refresh_reference();
    return;
  }
  edited(is_geometry_op(op), ms);
}

// --- Files --------------------------------------------------------------------------------

void EditorActions::save_lodh(const std::string& path) const {
  if (!is_lodh_path(path)) throw Error(ErrorCode::kInvalidArgument, path + ": a saved session must end in .lodh");
  LodhWriteOptions o;
  o.journal_json = session_.journal_json();
  o.store_quadrics = true;  // further geometric edits after reopening need them
  write_lodh(path, session_.mesh(), session_.hierarchy(), o);
}

void EditorActions::export_script(const std::string& path) const {
  const std::string text = nlohmann::json::parse(session_.journal_json()).dump(1) + "\n";
  write_file_atomic(path, text.data(), text.size());
}

void EditorActions::export_current_lod(const std::string& path) const {
  export_mesh(extract_cut_at_position(session_.hierarchy(), session_.mesh(), session_.position()), path);
}

void EditorActions::export_lods(const std::string& path, const std::vector<uint32_t>& faces, uint32_t viewport) const {
  if (faces.empty()) throw Error(ErrorCode::kInvalidArgument, "export LODs: give at least one face count");
  for (size_t i = 1; i < faces.size(); ++i)
    if (faces[i] >= faces[i - 1])
      throw Error(ErrorCode::kInvalidArgument, "export LODs: face counts must be strictly decreasing");
  const Hierarchy& h = session_.hierarchy();
  const Mesh& mesh = session_.mesh();
  const double diag = compute_stats(mesh).diagonal();
  std::vector<Mesh> lods;
  std::vector<double> errors;
  for (uint32_t target : faces) {
    lods.push_back(extract_cut_at_position(h, mesh, session_.resolve(LodTarget::faces(target))));
    MeasureOptions mo;
    mo.samples = 100000;  // interactive: a coarser estimate than `semisimp lods`
    const bool same = lods.back().face_count() == mesh.face_count() && lods.back().vertex_count() == mesh.vertex_count();
    errors.push_back(same ? 0.0 : measure_distance(mesh, lods.back(), mo).hausdorff);
  }
  // As `semisimp lods`: LOD i+1 takes over once its measured error projects to one pixel.
  const double H = double(viewport);
  std::vector<float> coverage(lods.size());
  for (size_t i = 0; i < lods.size(); ++i) {
    double c = 1.0 / (H * H);
    if (i + 1 < lods.size()) c = std::min(1.0, std::pow(diag / (std::max(errors[i + 1], 1e-12) * H), 2.0));
    if (i > 0) c = std::min(c, double(coverage[i - 1]) * 0.999);
    coverage[i] = float(c);
  }
  export_lod_chain(lods, coverage, path);
}

void EditorActions::rebuild_journal() {
  journal_lines_.clear();
  nlohmann::json j = nlohmann::json::parse(session_.journal_json(), nullptr, false);
  if (j.is_discarded() || !j.contains("edits")) return;
  size_t i = 0;
  for (const auto& e : j["edits"]) {
    std::string line = std::to_string(++i) + ". " + e.value("op", "?");
    if (e.contains("at") && e["at"].contains("position")) line += " at " + e["at"]["position"].dump();
    if (e.contains("nodes")) line += " (" + std::to_string(e["nodes"].size()) + " nodes)";
    if (e.contains("node")) line += " node " + e["node"].dump();
    if (e.contains("to") && e["to"].contains("faces")) line += " to " + e["to"]["faces"].dump() + " faces";
    journal_lines_.push_back({line});
  }
}

}  // namespace semisimp::editor
