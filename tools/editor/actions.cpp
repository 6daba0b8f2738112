// EditorActions: the one path from a user's (or a script's) intent to the EditSession and
// back to the display. See actions.h for the display strategy. Invariants kept here:
//  * after every call the display instance shows the cut of the session's position
//    (display_position_ == session_.position()), either through its own order list
//    (display_order_current_) or by split/collapse along order_, the session's — or, while
//    display_pending(), a valid cut on the way there: the prefix pending_done_ of a legal
//    list of operations that ends at it (only while the order is stale; a swap or reload
//    drops it, every change of target re-diffs from the cut shown);
//  * the session is never mutated while a worker reads it (every edit first waits for the
//    worker's encoding: release_session);
//  * the spare instance is touched by its thread only while that thread holds it (out of
//    spare_); the main thread takes it under spare_mutex_ only when it rests at the
//    displayed cut of the display's own hierarchy, with no position overrides pending;
//  * the selection holds cut nodes of selection_position_, ascending, without repeats.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <nlohmann/json.hpp>

#include <glm/gtc/matrix_transform.hpp>

#include "actions.h"

namespace semisimp::editor {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// CPU time of the calling thread (ms): on a loaded machine wall times also count the time
// other processes held the core; this does not.
double thread_cpu_ms() {
#if defined(CLOCK_THREAD_CPUTIME_ID)
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
#else
  return 0.0;
#endif
}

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
  session_.prepare_moves();  // the first move would build the vertex-face lists (O(faces))
  display_ = make_runtime_cut(session_.mesh(), session_.hierarchy(), 0);
  order_ = session_.hierarchy().order;
  highlight_.assign(display_.hierarchy->node_count(), 0);
  rank_nodes();
  rebuild_journal();
  spare_thread_ = std::thread([this] { spare_loop(); });
  follow_display(true);
}

EditorActions::~EditorActions() {
  if (pending_.valid()) pending_.wait();
  for (auto& f : superseded_) f.wait();
  {
    std::lock_guard<std::mutex> lock(spare_mutex_);
    spare_stop_ = true;
  }
  spare_cv_.notify_all();
  if (spare_thread_.joinable()) spare_thread_.join();
}

// --- The spare instance ---------------------------------------------------------------------

void EditorActions::spare_loop() {
  using namespace std::chrono_literals;
  std::unique_lock<std::mutex> lock(spare_mutex_);
  for (;;) {
    spare_cv_.wait(lock, [&] {
      return spare_stop_ || !retired_.empty() || (!spare_ && spare_want_) ||
             (spare_ && (&spare_->hierarchy() != spare_want_.get() || spare_position_ != spare_target_));
    });
    if (spare_stop_) return;
    if (!retired_.empty()) {  // free outside the lock: big buffers
      std::vector<RuntimeCut> old = std::move(retired_);
      retired_.clear();
      lock.unlock();
      old.clear();
      lock.lock();
      continue;
    }
    if (spare_ && &spare_->hierarchy() != spare_want_.get()) {
      std::unique_ptr<rt::Instance> old = std::move(spare_);
      spare_position_ = ~0u;
      lock.unlock();
      old.reset();
      lock.lock();
      continue;
    }
    if (!spare_want_) continue;
    // Only once the slider rests: a drag would keep this thread rebuilding layouts.
    const uint32_t target = spare_target_;
    if (spare_cv_.wait_for(lock, 250ms, [&] { return spare_stop_ || spare_target_ != target || !spare_want_; })) continue;
    std::shared_ptr<const rt::Hierarchy> h = spare_want_;
    std::unique_ptr<rt::Instance> inst = std::move(spare_);
    spare_position_ = ~0u;
    lock.unlock();
    if (!inst && !rt::Instance::create(h, &inst).ok()) inst.reset();
    if (inst) {
      // The cut of `target` through the tables, then one split and collapse back, which
      // make the runtime rebuild its general layout (same cut).
      inst->set_lod_position(target);
      const uint32_t I = h->interior_count();
      if (I > 0) {
        const rt::NodeId n(h->order()[target > 0 ? target - 1 : 0]);
        if (target > 0) inst->split(n), inst->collapse(n);
        else inst->collapse(n), inst->split(n);
      }
      (void)inst->refresh();
    }
    lock.lock();
    if (inst && spare_want_ == h) {
      spare_ = std::move(inst);
      spare_position_ = target;
      spare_cv_.notify_all();  // wait_spare
    } else if (inst) {
      lock.unlock();
      inst.reset();
      lock.lock();
    }
  }
}

bool EditorActions::wait_spare(double ms) {
  std::unique_lock<std::mutex> lock(spare_mutex_);
  return spare_cv_.wait_for(lock, std::chrono::duration<double, std::milli>(ms), [&] {
    return spare_ && &spare_->hierarchy() == display_.hierarchy.get() && spare_position_ == display_position_;
  });
}

std::unique_ptr<rt::Instance> EditorActions::take_spare() {
  std::lock_guard<std::mutex> lock(spare_mutex_);
  if (!spare_ || &spare_->hierarchy() != display_.hierarchy.get() || spare_position_ != display_position_ ||
      !display_order_current_ || display_.instance->position_override_count() != 0)
    return nullptr;
  spare_position_ = ~0u;
  return std::move(spare_);
}

void EditorActions::follow_display(bool hierarchy_changed) {
  {
    std::lock_guard<std::mutex> lock(spare_mutex_);
    if (hierarchy_changed) spare_want_ = display_order_current_ ? display_.hierarchy : nullptr;
    spare_target_ = display_position_;
  }
  spare_cv_.notify_all();
}

void EditorActions::retire(RuntimeCut cut) {
  {
    std::lock_guard<std::mutex> lock(spare_mutex_);
    retired_.push_back(std::move(cut));
  }
  spare_cv_.notify_all();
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
  } else if (display_pending()) {  // between two cuts: from the one shown
    apply_session_cut(order_, display_position_);
  } else {  // the instance's own order is stale: walk the session's
    // Consecutive order entries often collapse in chains: batches, not single calls. The
    // walk is a legal order as it is; a long one is spread over frames like an edit.
    splits_.clear();
    collapses_.clear();
    for (uint32_t i = display_position_; i < k; ++i) collapses_.push_back(order_[i].value);
    for (uint32_t i = display_position_; i > k; --i) splits_.push_back(order_[i - 1].value);
    inst.apply({}, {});  // the general layout (the walk's batches need it anyway)
    start_display_change();
  }
  display_position_ = k;
}

void EditorActions::set_position(uint32_t k) {
  session_.set_position(k);
  move_display_to(session_.position());
  if (display_order_current_) follow_display(false);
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
  finish_display();  // what is picked must be a cut node of the session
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
  finish_display();  // what is selected must be cut nodes of the session
  rt::Instance& inst = *display_.instance;
  // What the box's pixels show (one pixel more each side, for vertices on its edge): one
  // primary ray per pixel against the displayed cut, as coherent packets.
  const int vw = std::max(1, int(std::lround(view.width))), vh = std::max(1, int(std::lround(view.height)));
  const int bx0 = std::clamp(int(std::floor(lx - view.x)) - 1, 0, vw), bx1 = std::clamp(int(std::ceil(hx - view.x)) + 2, 0, vw);
  const int by0 = std::clamp(int(std::floor(ly - view.y)) - 1, 0, vh), by1 = std::clamp(int(std::ceil(hy - view.y)) + 2, 0, vh);
  if (bx1 <= bx0 || by1 <= by0) return select_nodes({}, op);
  const uint32_t bw = uint32_t(bx1 - bx0), bh = uint32_t(by1 - by0);
  rt::Camera cam;
  std::copy_n(&view.view[0][0], 16, cam.view);
  std::copy_n(&view.projection[0][0], 16, cam.projection);
  cam.viewport_width = float(vw);
  cam.viewport_height = float(vh);
  std::vector<rt::PickHit> hits(size_t(bw) * bh);
  const rt::Status st = inst.pick_pixels(cam, uint32_t(bx0), uint32_t(by0), bw, bh, hits.data());
  if (!st.ok()) throw Error(ErrorCode::kInvalidData, "box select: " + st.message());
  const auto idx = inst.indices();
  const auto vn = inst.vertex_nodes();
  // A point projecting inside the box counts when, at its pixel or one next to it, the first
  // surface is not nearer than the point by more than about two pixels' width there plus
  // `slack` (what the surface hides is selected by none of them). An original vertex is
  // drawn within its cut node's error bound of where it is: that is its slack.
  const glm::mat4 inv = glm::inverse(view.projection * view.view);
  const bool perspective = view.projection[3][3] == 0.0f;
  auto visible = [&](const glm::vec3& p, float slack) {
    glm::vec2 s;
    if (!view.project(p, &s) || s.x < lx || s.x > hx || s.y < ly || s.y > hy) return false;
    const int px = int(std::floor(s.x - view.x)), py = int(std::floor(s.y - view.y));
    const float depth = -(view.view * glm::vec4(p, 1.0f)).z;
    const float pixel = 2.0f * (perspective ? depth : 1.0f) / (view.projection[1][1] * float(vh));
    const float tolerance = 2.0f * pixel + 1e-5f * std::fabs(depth) + slack;
    // Its own pixel decides when it shows the surface; next to the outline, where the
    // pixel's ray may just miss, the pixels around it.
    static constexpr int kAround[9][2] = {{0, 0}, {-1, -1}, {0, -1}, {1, -1}, {-1, 0}, {1, 0}, {-1, 1}, {0, 1}, {1, 1}};
    for (int i = 0; i < 9; ++i) {
      const int x = px + kAround[i][0], y = py + kAround[i][1];
      if (x < bx0 || x >= bx1 || y < by0 || y >= by1) continue;
      const rt::PickHit& hit = hits[size_t(y - by0) * bw + size_t(x - bx0)];
      if (!hit.hit) continue;
      // The pixel's ray as pick_pixels casts it: from the near plane through its centre.
      const float nx = 2.0f * (float(x) + 0.5f) / float(vw) - 1.0f, ny = 1.0f - 2.0f * (float(y) + 0.5f) / float(vh);
      const glm::vec4 n4 = inv * glm::vec4(nx, ny, -1.0f, 1.0f), f4 = inv * glm::vec4(nx, ny, 1.0f, 1.0f);
      const glm::vec3 o = glm::vec3(n4) / n4.w, dir = glm::normalize(glm::vec3(f4) / f4.w - o);
      if (hit.t >= glm::dot(p - o, dir) - tolerance) return true;
      if (i == 0) return false;
    }
    return false;
  };
  std::vector<NodeId> nodes;
  if (select_mode == SelectMode::kPatches) {
    const Mesh& mesh = session_.mesh();
    const std::vector<float>& bound = session_.hierarchy().error_bound;
    for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
      const NodeId n = session_.cut_node_of(VertexId(v));
      if (visible({mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]}, bound[n.value]))
        nodes.push_back(n);
    }
  } else {
    std::vector<uint8_t> in(inst.vertex_count());
    for (uint32_t v = 0; v < inst.vertex_count(); ++v) in[v] = visible(vertex_position(inst, v), 0.0f);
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

// The highlight of the selection: 1 on the selected nodes, 2 on their ancestors and their
// subtrees (what a selected node becomes at finer positions). below_[n] says that n's whole
// subtree is marked. When the marked set can only grow — each previously selected node is
// still selected, has both children selected (a local refinement) or lies below a selected
// node (a local simplification) — the previous marks are kept and only what is new is
// visited; otherwise the previous marks are cleared (by their list, not O(nodes)).
void EditorActions::rebuild_highlight() {
  const rt::Hierarchy& h = *display_.hierarchy;
  const auto parent = h.parent();
  const auto children = h.children();
  const uint32_t L = h.leaf_count();
  auto selected = [&](uint32_t n) { return std::binary_search(selection_.begin(), selection_.end(), NodeId(n)); };
  bool grow = highlight_.size() == h.node_count() && below_.size() == h.node_count();
  for (size_t i = 0; grow && i < highlight_of_.size(); ++i) {
    const uint32_t n = highlight_of_[i].value;
    if (n >= h.node_count()) grow = false;
    else if (selected(n) || (n >= L && selected(children[2 * n]) && selected(children[2 * n + 1]))) continue;
    else {
      uint32_t p = parent[n];
      while (p != rt::kNone && !selected(p)) p = parent[p];
      grow = p != rt::kNone;
    }
  }
  if (!grow) {
    if (highlight_.size() != h.node_count() || below_.size() != h.node_count())
      highlight_.assign(h.node_count(), 0), below_.assign(h.node_count(), 0), highlighted_.clear();
    for (uint32_t n : highlighted_) highlight_[n] = 0, below_[n] = 0;
    highlighted_.clear();
  } else {
    for (NodeId n : highlight_of_)  // no longer selected: an ancestor or below one now
      if (!selected(n.value)) highlight_[n.value] = 2;
  }
  auto mark = [&](uint32_t n, uint8_t value) {
    if (highlight_[n] == 0) highlighted_.push_back(n);
    highlight_[n] = value;
  };
  for (NodeId n : selection_) {
    if (n.value >= highlight_.size()) continue;
    for (uint32_t p = parent[n.value]; p != rt::kNone && highlight_[p] == 0; p = parent[p]) mark(p, 2);
    if (below_[n.value]) continue;
    below_[n.value] = 1;
    if (highlight_[n.value] == 0) mark(n.value, 2);
    highlight_stack_.assign(1, n.value);
    while (!highlight_stack_.empty()) {
      const uint32_t m = highlight_stack_.back();
      highlight_stack_.pop_back();
      if (m < L) continue;
      for (int k = 0; k < 2; ++k) {
        const uint32_t c = children[2 * m + k];
        if (below_[c]) continue;
        below_[c] = 1;
        if (highlight_[c] == 0) mark(c, 2);
        highlight_stack_.push_back(c);
      }
    }
  }
  for (NodeId n : selection_)
    if (n.value < highlight_.size()) mark(n.value, 1);
  highlight_of_ = selection_;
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
  // The display heads for the prefix [0, old_position) of old_order, less the part of a
  // pending change not yet applied; the session's cut is the prefix [0, position) of its new
  // order. Both lists agree before their first difference `lo`, so only old_order[lo,
  // old_position), new_order[lo, position) and the pending operations can differ between
  // the cut shown and the session's: O(window + pending), plus one scan for `lo`. Each such
  // node is compared as the display has it (Instance::applied) with the session; splits go
  // parents first and collapses children first (by pre-order rank), so every prefix of the
  // list is legal and leaves a valid cut.
  rt::Instance& inst = *display_.instance;
  const std::vector<NodeId>& new_order = session_.hierarchy().order;
  const uint32_t new_position = session_.position();
  const size_t common = std::min(old_order.size(), new_order.size());
  const uint32_t lo = uint32_t(std::min<size_t>(
      std::min(old_position, new_position),
      std::mismatch(old_order.begin(), old_order.begin() + common, new_order.begin()).first - old_order.begin()));
  // The first operation after slider steps makes the runtime leave its slider layout
  // (O(nodes + wedges + faces)): timed apart, by an empty batch.
  const auto t0 = Clock::now();
  inst.apply({}, {});
  last_timing_.first_op_ms = ms_since(t0);
  if (marks_.size() != highlight_.size()) marks_.assign(highlight_.size(), 0);
  candidates_.clear();
  auto consider = [&](uint32_t n) {
    if (!marks_[n]) marks_[n] = 1, candidates_.push_back(n);
  };
  for (uint32_t i = lo; i < old_position; ++i) consider(old_order[i].value);
  for (uint32_t i = lo; i < new_position; ++i) consider(new_order[i].value);
  const size_t S = pending_splits_.size();
  for (size_t i = pending_done_; i < S + pending_collapses_.size(); ++i)
    consider(i < S ? pending_splits_[i] : pending_collapses_[i - S]);
  const auto applied = inst.applied();
  splits_.clear();
  collapses_.clear();
  for (uint32_t n : candidates_) {
    marks_[n] = 0;
    const bool want = session_.order_index(NodeId(n)) < new_position;
    if (applied[n] && !want) splits_.push_back(n);
    else if (!applied[n] && want) collapses_.push_back(n);
  }
  std::sort(splits_.begin(), splits_.end(), [&](uint32_t a, uint32_t b) { return preorder_[a] < preorder_[b]; });
  std::sort(collapses_.begin(), collapses_.end(), [&](uint32_t a, uint32_t b) { return preorder_[a] > preorder_[b]; });
  start_display_change();
}

void EditorActions::start_display_change() {
  pending_splits_.swap(splits_);
  pending_collapses_.swap(collapses_);
  pending_done_ = 0;
  pending_start_ = Clock::now();
  progress_ = {};
  const uint32_t total = uint32_t(pending_splits_.size() + pending_collapses_.size());
  const double cpu0 = thread_cpu_ms();
  apply_display_slices(display_budget.frame_ms);
  last_timing_.cut_cpu_ms = thread_cpu_ms() - cpu0;
  last_timing_.ops = total;
  last_timing_.ops_left = progress_.ops_left;
}

void EditorActions::apply_display_slices(double budget_ms) {
  rt::Instance& inst = *display_.instance;
  const auto t0 = Clock::now();
  const double cpu0 = thread_cpu_ms();
  const size_t S = pending_splits_.size(), total = S + pending_collapses_.size();
  const size_t slice = std::max<uint32_t>(1, display_budget.slice_ops);
  uint32_t ops = 0;
  double slowest = 0;  // the longest batch so far: the next one is not started unless it fits too
  while (pending_done_ < total) {
    const double before = ms_since(t0);
    if (slowest > 0 && before + slowest > budget_ms) break;
    const size_t end = std::min(total, pending_done_ + slice);
    std::span<const uint32_t> sp, cp;
    if (pending_done_ < S) sp = {pending_splits_.data() + pending_done_, std::min(end, S) - pending_done_};
    if (end > S) {
      const size_t from = std::max(pending_done_, S);
      cp = {pending_collapses_.data() + (from - S), end - from};
    }
    ops += inst.apply(sp, cp);
    pending_done_ = end;
    slowest = std::max(slowest, ms_since(t0) - before);
  }
  progress_.ops = ops;
  progress_.ops_left = uint32_t(total - pending_done_);
  progress_.frames++;
  progress_.ms = ms_since(t0);
  progress_.cpu_ms = thread_cpu_ms() - cpu0;
  if (pending_done_ == total) {
    progress_.latency_ms = ms_since(pending_start_);
    pending_splits_.clear();
    pending_collapses_.clear();
    pending_done_ = 0;
  }
}

bool EditorActions::advance_display() {
  if (!display_pending()) return false;
  apply_display_slices(display_budget.frame_ms);
  return !display_pending();
}

void EditorActions::finish_display() {
  if (display_pending()) apply_display_slices(std::numeric_limits<double>::infinity());
}

// The display was replaced by an instance at the session's cut: nothing is pending.
void EditorActions::drop_pending_change() {
  pending_splits_.clear();
  pending_collapses_.clear();
  pending_done_ = 0;
}

void EditorActions::rank_nodes() {
  const rt::Hierarchy& h = *display_.hierarchy;
  const auto parent = h.parent();
  const auto children = h.children();
  const uint32_t N = h.node_count(), L = h.leaf_count();
  preorder_.assign(N, 0);
  uint32_t next = 0;
  for (uint32_t r = N; r-- > 0;) {
    if (parent[r] != rt::kNone) continue;
    rank_stack_.assign(1, r);
    while (!rank_stack_.empty()) {
      const uint32_t n = rank_stack_.back();
      rank_stack_.pop_back();
      preorder_[n] = next++;
      if (n >= L) rank_stack_.push_back(children[2 * size_t(n) + 1]), rank_stack_.push_back(children[2 * size_t(n)]);
    }
  }
}

void EditorActions::after_order_edit(double edit_ms) {
  ++edit_serial_;
  const auto t0 = Clock::now();
  const auto c0 = Clock::now();
  last_timing_ = {};
  // The spare, already in the general layout, takes the edit when it rests at this cut.
  if (std::unique_ptr<rt::Instance> spare = take_spare()) {
    RuntimeCut shown{display_.hierarchy, std::move(spare), 0.0};
    std::swap(display_.instance, shown.instance);
    retire(std::move(shown));  // the instance in the slider layout
    ++display_generation_;
    last_timing_.spare = true;
  }
  apply_session_cut(order_, display_position_);
  const double cut_ms = ms_since(c0);
  order_ = session_.hierarchy().order;
  display_position_ = session_.position();
  display_order_current_ = false;
  follow_display(true);  // no spare while the display's order is stale
  refresh_reference();
  // The selection keeps the nodes that are still cut nodes where it was made.
  const auto parent = display_.hierarchy->parent();
  std::vector<NodeId> kept;
  for (NodeId n : selection_) {
    const bool applied = n.value < display_.hierarchy->leaf_count() || session_.order_index(n) < selection_position_;
    const uint32_t p = parent[n.value];
    if (applied && (p == rt::kNone || session_.order_index(NodeId(p)) >= selection_position_)) kept.push_back(n);
  }
  const auto h0 = Clock::now();
  selection_ = std::move(kept);
  if (selection_ != highlight_of_) rebuild_highlight();  // preserve, eliminate, undo, redo keep it
  const double highlight_ms = ms_since(h0);
  rebuild_journal();
  last_timing_.edit_ms = edit_ms;
  last_timing_.display_ms = ms_since(t0);
  last_timing_.cut_ms = cut_ms;
  last_timing_.highlight_ms = highlight_ms;
  start_background_sync();
}

// A move, or the undo or redo of one: the display shows the session's new positions of
// the moved nodes at once (overrides; ids, order and cut are unchanged, so the selection
// stays), and a runtime hierarchy with the new positions and bounds is made on the worker.
void EditorActions::after_move_edit(double edit_ms) {
  ++edit_serial_;
  const auto t0 = Clock::now();
  if (!preview_nodes_.empty()) show_session_positions(preview_nodes_);  // a committed move replaces its preview
  preview_nodes_.clear();
  show_session_positions(session_.last_moved_nodes());
  rebuild_journal();
  last_timing_ = {edit_ms, ms_since(t0), 0.0};
  start_background_sync();
}

void EditorActions::show_session_positions(const std::vector<NodeId>& nodes) {
  const std::vector<float>& pos = session_.hierarchy().position;
  override_ids_.resize(nodes.size());
  override_xyz_.resize(3 * nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) {
    override_ids_[i] = nodes[i].value;
    std::copy_n(&pos[3 * size_t(nodes[i].value)], 3, &override_xyz_[3 * i]);
  }
  if (!display_.instance->set_position_overrides(override_ids_, override_xyz_))
    throw Error(ErrorCode::kInvalidData, "move: the display refused the moved positions");
}

void EditorActions::preview_move(const float delta[3], const MoveOptions& options) {
  require_selection("move", true);
  if (selection_.size() != 1)
    throw Error(ErrorCode::kInvalidArgument,
                "move: select exactly one vertex (" + std::to_string(selection_.size()) + " are selected)");
  release_session();  // the session's positions change for the length of the call
  session_.preview_move(selection_[0], delta, options, &preview_next_, &preview_xyz_);
  // Nodes the previous frame's preview moved and this one does not go back to the session's
  // positions; one call sets both.
  override_ids_.clear();
  override_xyz_.clear();
  const std::vector<float>& pos = session_.hierarchy().position;
  std::vector<NodeId> gone;
  std::set_difference(preview_nodes_.begin(), preview_nodes_.end(), preview_next_.begin(), preview_next_.end(),
                      std::back_inserter(gone));
  for (NodeId n : gone) {
    override_ids_.push_back(n.value);
    override_xyz_.insert(override_xyz_.end(), &pos[3 * size_t(n.value)], &pos[3 * size_t(n.value)] + 3);
  }
  for (size_t i = 0; i < preview_next_.size(); ++i) {
    override_ids_.push_back(preview_next_[i].value);
    override_xyz_.insert(override_xyz_.end(), &preview_xyz_[3 * i], &preview_xyz_[3 * i] + 3);
  }
  if (!display_.instance->set_position_overrides(override_ids_, override_xyz_))
    throw Error(ErrorCode::kInvalidData, "move: the display refused the previewed positions");
  preview_nodes_.swap(preview_next_);
}

void EditorActions::cancel_move_preview() {
  if (preview_nodes_.empty()) return;
  show_session_positions(preview_nodes_);
  preview_nodes_.clear();
}

void EditorActions::after_hierarchy_edit(double edit_ms) {
  ++edit_serial_;
  const auto t0 = Clock::now();
  supersede_pending();  // made for the ids before the edit
  preview_nodes_.clear();
  reload_display_now();
  selection_.clear();
  selection_position_ = session_.position();
  rebuild_highlight();
  rebuild_journal();
  refresh_reference();
  last_timing_ = {edit_ms, ms_since(t0), 0.0};
}

void EditorActions::reload_display_now() {
  RuntimeCut cut = make_runtime_cut(session_.mesh(), session_.hierarchy(), session_.position());
  drop_pending_change();
  std::swap(display_, cut);
  retire(std::move(cut));
  rank_nodes();  // a segment renumbers nodes
  order_ = session_.hierarchy().order;
  display_order_current_ = true;
  display_position_ = session_.position();
  ++display_generation_;
  follow_display(true);
}

void EditorActions::start_background_sync() {
  supersede_pending();
  const Mesh& mesh = session_.mesh();
  const Hierarchy& h = session_.hierarchy();  // bounds made current here, on this thread
  const uint32_t k = session_.position();
  auto encoded = std::make_shared<std::promise<void>>();
  encoded_ = encoded->get_future().share();
  pending_ = std::async(std::launch::async, [&mesh, &h, k, encoded, name = mesh.source_path] {
    const auto t0 = Clock::now();
    std::vector<uint8_t> bytes;
    try {
      bytes = encode_for_runtime(mesh, h);
    } catch (...) {
      encoded->set_value();
      throw;
    }
    encoded->set_value();  // from here on the session may change
    RuntimeCut cut = load_runtime_cut(bytes, name, k);
    cut.build_ms = ms_since(t0);
    return cut;
  });
}

void EditorActions::release_session() {
  if (pending_.valid()) encoded_.wait();
}

// The pending sync is for a session state an edit is about to replace: its result, when it
// comes, is dropped (the future is kept, since a std::async future's destructor waits).
void EditorActions::supersede_pending() {
  if (!pending_.valid()) return;
  release_session();
  superseded_.push_back(std::move(pending_));
}

bool EditorActions::poll_sync() {
  for (size_t i = 0; i < superseded_.size();) {
    if (superseded_[i].wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
      ++i;
      continue;
    }
    try {
      retire(superseded_[i].get());
    } catch (const Error&) {  // an older state that failed to load: nothing to show anyway
    }
    superseded_.erase(superseded_.begin() + ptrdiff_t(i));
  }
  if (!pending_.valid() || pending_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return false;
  RuntimeCut cut = pending_.get();  // a failure throws here; the stale display stays usable
  cut.instance->set_lod_position(display_position_);
  (void)cut.instance->refresh();
  last_sync_ms_ = cut.build_ms;
  drop_pending_change();  // the new instance is at the session's cut
  std::swap(display_, cut);
  retire(std::move(cut));  // freed on the spare thread
  display_order_current_ = true;
  ++display_generation_;
  follow_display(true);
  return true;
}

void EditorActions::wait_sync() {
  if (!pending_.valid()) return;
  pending_.wait();
  poll_sync();
}

void EditorActions::refine_locally() {
  require_selection("refine", true);
  release_session();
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
  edited(EditKind::kOrder, ms);
}

void EditorActions::simplify_locally() {
  require_selection("simplify", true);
  release_session();
  std::vector<NodeId> next;
  const Hierarchy& h = session_.hierarchy();
  for (NodeId n : selection_) next.push_back(h.parent[n.value].valid() ? h.parent[n.value] : n);
  const auto t0 = Clock::now();
  session_.simplify_locally(selection_);
  const double ms = ms_since(t0);
  selection_ = unique_sorted(std::move(next));
  selection_position_ = session_.position();
  edited(EditKind::kOrder, ms);
}

void EditorActions::preserve(LodTarget to) {
  require_selection("preserve", false);
  release_session();
  const auto t0 = Clock::now();
  session_.preserve(selection_, selection_position_, to);
  edited(EditKind::kOrder, ms_since(t0));
}

void EditorActions::eliminate(LodTarget to) {
  require_selection("eliminate", false);
  release_session();
  const auto t0 = Clock::now();
  session_.eliminate(selection_, selection_position_, to);
  edited(EditKind::kOrder, ms_since(t0));
}

void EditorActions::move(const float delta[3], const MoveOptions& options) {
  require_selection("move", true);
  if (selection_.size() != 1)
    throw Error(ErrorCode::kInvalidArgument,
                "move: select exactly one vertex (" + std::to_string(selection_.size()) + " are selected)");
  move_node(selection_[0], delta, options);
}

void EditorActions::move_node(NodeId node, const float delta[3], const MoveOptions& options) {
  release_session();
  const auto t0 = Clock::now();
  session_.move(node, delta, options);
  edited(EditKind::kMove, ms_since(t0));
}

void EditorActions::segment() {
  require_selection("segment", true);
  release_session();
  const auto t0 = Clock::now();
  session_.segment(selection_);
  edited(EditKind::kHierarchy, ms_since(t0));
}

// After a new edit: its kind goes on the undo side (the redo side is gone) and the display
// follows (order edits by split/collapse, moves by overrides, segments by a reload).
void EditorActions::edited(EditKind kind, double ms) {
  undo_kind_.push_back(kind);
  redo_kind_.clear();
  if (kind == EditKind::kHierarchy) after_hierarchy_edit(ms);
  else if (kind == EditKind::kMove) after_move_edit(ms);
  else after_order_edit(ms);
}

bool EditorActions::undo() { return step(true); }
bool EditorActions::redo() { return step(false); }

// One history step either way: the session steps, and the edit's kind moves to the other
// stack and picks how the display follows.
bool EditorActions::step(bool back) {
  release_session();
  cancel_move_preview();
  const auto t0 = Clock::now();
  if (!(back ? session_.undo() : session_.redo())) return false;
  const double ms = ms_since(t0);
  std::vector<EditKind>& from = back ? undo_kind_ : redo_kind_;
  std::vector<EditKind>& to = back ? redo_kind_ : undo_kind_;
  // Every session step is one of this session's edits (a prior file's are not undoable).
  const EditKind kind = from.empty() ? EditKind::kHierarchy : from.back();
  if (!from.empty()) from.pop_back();
  to.push_back(kind);
  if (kind == EditKind::kHierarchy) after_hierarchy_edit(ms);
  else if (kind == EditKind::kMove) after_move_edit(ms);
  else after_order_edit(ms);
  return true;
}

void EditorActions::apply_edit_json(const std::string& edit_json, const std::string& what) {
  nlohmann::json edit = nlohmann::json::parse(edit_json, nullptr, false);
  if (edit.is_discarded() || !edit.is_object())
    throw Error(ErrorCode::kMalformed, what + ": an edit must be a JSON object");
  const std::string op = edit.value("op", "");
  release_session();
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
  edited(op == "move" ? EditKind::kMove : op == "segment" || op == "partition" ? EditKind::kHierarchy : EditKind::kOrder,
         ms);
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
