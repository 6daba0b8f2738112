// The automation mode (automation.h). Each step is timed as the frame it causes: the action,
// the GPU update and the draw, up to glFinish (so Mesa's software rasterizer's work counts).
// After an order edit the worker's runtime swap is waited for before the next step, so a
// replay is deterministic; its cost is logged apart ("sync_ms"), since the interactive
// editor keeps drawing meanwhile.
#include "automation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "gl.h"

#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STB_IMAGE_WRITE_STATIC
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#include <stb/stb_image_write.h>
#pragma GCC diagnostic pop

namespace semisimp::editor {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

struct StepError {
  std::string message;
};
[[noreturn]] void fail(const std::string& m) { throw StepError{m}; }

uint32_t as_u32(const json& v, const char* what) {
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<int64_t>() >= 0))
    fail(std::string(what) + " must be a non-negative integer");
  if (v.get<uint64_t>() >= 0xffffffffull) fail(std::string(what) + " is out of range");
  return uint32_t(v.get<uint64_t>());
}

float as_float(const json& v, const char* what) {
  if (!v.is_number()) fail(std::string(what) + " must be a number");
  const double x = v.get<double>();
  if (!std::isfinite(x)) fail(std::string(what) + " must be finite");
  return float(x);
}

std::vector<float> as_floats(const json& v, size_t n, const char* what) {
  if (!v.is_array() || v.size() != n) fail(std::string(what) + " must be an array of " + std::to_string(n) + " numbers");
  std::vector<float> out;
  for (const json& x : v) out.push_back(as_float(x, what));
  return out;
}

// {"position": K} or {"faces": N}, as in edit scripts.
LodTarget as_target(const json& v, const char* what) {
  if (v.is_object() && v.size() == 1 && v.contains("position")) return LodTarget::position(as_u32(v["position"], what));
  if (v.is_object() && v.size() == 1 && v.contains("faces")) return LodTarget::faces(as_u32(v["faces"], what));
  fail(std::string(what) + " must be {\"position\": K} or {\"faces\": N}");
}

SelectMode as_mode(const json& v) {
  if (v == "vertices") return SelectMode::kVertices;
  if (v == "edges") return SelectMode::kEdges;
  if (v == "patches") return SelectMode::kPatches;
  fail("mode must be \"vertices\", \"edges\" or \"patches\"");
}

SelectOp as_combine(const json& step) {
  const std::string c = step.value("combine", "replace");
  if (c == "replace") return SelectOp::kReplace;
  if (c == "add") return SelectOp::kAdd;
  if (c == "remove") return SelectOp::kRemove;
  fail("combine must be \"replace\", \"add\" or \"remove\"");
}

MoveOptions as_move_options(const json& step) {
  MoveOptions o;
  if (step.contains("radius")) o.radius = as_u32(step["radius"], "radius");
  if (step.contains("falloff")) {
    std::vector<float> f = as_floats(step["falloff"], 2, "falloff");
    o.falloff[0] = f[0], o.falloff[1] = f[1];
  }
  if (step.contains("ancestors")) {
    if (!step["ancestors"].is_boolean()) fail("ancestors must be true or false");
    o.ancestors = step["ancestors"].get<bool>();
  }
  const std::string d = step.value("descendants", "none");
  if (d == "none") o.descendants = MoveOptions::Descendants::kNone;
  else if (d == "direct") o.descendants = MoveOptions::Descendants::kDirect;
  else if (d == "attenuated") o.descendants = MoveOptions::Descendants::kAttenuated;
  else fail("descendants must be \"none\", \"direct\" or \"attenuated\"");
  return o;
}

struct Stats {
  std::vector<double> ms;
  void add(double x) { ms.push_back(x); }
  json summary() const {
    if (ms.empty()) return json::object();
    std::vector<double> s = ms;
    std::sort(s.begin(), s.end());
    double sum = 0;
    for (double x : s) sum += x;
    return {{"frames", s.size()}, {"mean_ms", sum / double(s.size())}, {"median_ms", s[s.size() / 2]},
            {"p95_ms", s[std::min(s.size() - 1, size_t(std::ceil(0.95 * double(s.size()))) - 1)]}, {"max_ms", s.back()}};
  }
};

class Runner {
 public:
  Runner(App& app, const AutomationOptions& o) : app_(app), a_(app.actions()), o_(o) {}

  void run(const json& script) {
    if (!script.is_object() || !script.contains("edits") || !script["edits"].is_array())
      throw Error(ErrorCode::kInvalidData, o_.script_path + ": expected {\"edits\": [...]} (docs/editor.md)");
    const json& steps = script["edits"];
    timed_frame("first", {});  // the first upload of the whole model
    for (size_t i = 0; i < steps.size(); ++i) {
      const std::string where = o_.script_path + ": edits[" + std::to_string(i) + "]";
      try {
        step(steps[i], where);
      } catch (const StepError& e) {
        throw Error(ErrorCode::kInvalidData, where + ": " + steps[i].value("op", "?") + ": " + e.message);
      } catch (const Error& e) {
        throw Error(e.code(), where + ": " + steps[i].value("op", "?") + ": " + e.what());
      }
    }
    a_.wait_sync();
    if (!o_.timings_path.empty()) write_timings();
  }

 private:
  std::string out_path(const json& step) {
    if (!step.contains("file") || !step["file"].is_string() || step["file"].get<std::string>().empty())
      fail("missing \"file\"");
    std::filesystem::path p(step["file"].get<std::string>());
    if (p.is_relative() && !o_.output_dir.empty()) p = std::filesystem::path(o_.output_dir) / p;
    if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
    return p.string();
  }

  // Draws one frame and logs its time (action included when `kind` is an edit).
  double timed_frame(const std::string& kind, const json& extra, Clock::time_point t0 = Clock::now()) {
    app_.frame(false);
    glFinish();
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    stats_[kind].add(ms);
    const App::FrameTimes& ft = app_.last_frame_times();
    json f = {{"kind", kind}, {"ms", ms}, {"faces", a_.session().face_count()}, {"ui_ms", ft.ui_ms},
              {"upload_ms", ft.upload_ms}};
    upload_[kind].add(ft.upload_ms);
    if (extra.is_object()) f.update(extra);
    frames_.push_back(f);
    app_.present();
    return ms;
  }

  // A display change spread over frames (DisplayBudget): the frames that follow the edit's
  // until the display shows the session's cut, each logged as a frame of `kind` (its
  // runtime batches as the action: "display_ms" and "action_ms"). Returns how many.
  uint32_t settle(const std::string& kind, json extra) {
    uint32_t frames = 0;
    while (a_.display_pending()) {
      const auto t0 = Clock::now();
      a_.advance_display();
      const DisplayProgress& p = a_.last_progress();
      action_[kind].add(p.ms);
      extra.update({{"part", p.frames}, {"edit_ms", 0.0}, {"display_ms", p.ms}, {"action_ms", p.ms}, {"cut_ms", p.ms},
                    {"cut_cpu_ms", p.cpu_ms}, {"ops", p.ops}, {"ops_left", p.ops_left}});
      timed_frame(kind, extra, t0);
      ++frames;
    }
    return frames;
  }

  // `wait` false (a step's "sync": false) leaves the worker running, so the next steps see
  // what an artist sees right after an edit (the slider on the session's order list).
  // An edit whose display change is spread over frames logs each of them as an "edit"
  // frame ("part" 1..N of "parts"); the last carries "latency_ms", from the click to the end
  // of the frame that shows the session's cut.
  void after_edit(const std::string& op, Clock::time_point t0, bool wait) {
    const ActionTiming t = a_.last_timing();
    json extra = {{"op", op},           {"edit_ms", t.edit_ms},   {"display_ms", t.display_ms},
                  {"cut_ms", t.cut_ms}, {"first_op_ms", t.first_op_ms}, {"cut_cpu_ms", t.cut_cpu_ms}, {"ops", t.ops},
                  {"ops_left", t.ops_left}, {"highlight_ms", t.highlight_ms}, {"spare", t.spare}, {"part", 1}};
    action_["edit"].add(t.edit_ms + t.display_ms);
    const size_t first = frames_.size();
    timed_frame("edit", extra, t0);
    const uint32_t parts = 1 + settle("edit", {{"op", op}});
    for (size_t i = first; i < frames_.size(); ++i) frames_[i]["parts"] = parts;
    frames_.back()["latency_ms"] = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    if (wait && a_.syncing()) {
      const auto s0 = Clock::now();
      a_.wait_sync();
      const double wait_ms = std::chrono::duration<double, std::milli>(Clock::now() - s0).count();
      timed_frame("swap", {{"op", op}, {"sync_ms", a_.last_sync_ms()}, {"waited_ms", wait_ms}});
    }
  }

  void step(const json& s, const std::string& where) {
    if (!s.is_object()) fail("a step must be an object");
    const std::string op = s.value("op", "");
    const bool explicit_selection = s.contains("select") || s.contains("nodes");
    if (op == "screenshot") return screenshot(out_path(s));
    if (op == "view") return set_view(s);
    if (op == "frames") {
      const uint32_t n = s.contains("count") ? as_u32(s["count"], "count") : 1;
      for (uint32_t i = 0; i < n; ++i) timed_frame("idle", {});
      return;
    }
    if (op == "slider") return slider(s);
    if (op == "drag") return drag(s);
    if (op == "position" && s.contains("at")) {
      a_.set_target(as_target(s["at"], "at"));
      timed_frame("slider", {});
      settle("slider", json::object());
      return;
    }
    if (op == "select") return select(s);
    // A user's pause before the edit (not timed): the spare instance may settle meanwhile.
    if (s.contains("rest_ms")) a_.wait_spare(as_float(s["rest_ms"], "rest_ms"));
    const auto t0 = Clock::now();
    if (explicit_selection || op == "reorder" || (op == "move" && (s.contains("node") || s.contains("vertex")))) {
      // A plain edit-script edit: the session's own parser resolves it.
      a_.apply_edit_json(s.dump(), where);
    } else if (op == "refine") {
      a_.refine_locally();
    } else if (op == "simplify") {
      a_.simplify_locally();
    } else if (op == "segment") {
      a_.segment();
    } else if (op == "preserve" || op == "eliminate") {
      if (!s.contains("to")) fail("missing \"to\"");
      const LodTarget to = as_target(s["to"], "to");
      op == "preserve" ? a_.preserve(to) : a_.eliminate(to);
    } else if (op == "move") {
      if (!s.contains("delta")) fail("missing \"delta\"");
      std::vector<float> d = as_floats(s["delta"], 3, "delta");
      a_.move(d.data(), as_move_options(s));
    } else if (op == "undo" || op == "redo") {
      const uint32_t n = s.contains("count") ? as_u32(s["count"], "count") : 1;
      for (uint32_t i = 0; i < n; ++i)
        if (!(op == "undo" ? a_.undo() : a_.redo())) fail("nothing to " + op);
    } else if (op == "save") {
      a_.save_lodh(out_path(s));
      return;
    } else if (op == "export_script") {
      a_.export_script(out_path(s));
      return;
    } else if (op == "export_lod") {
      a_.export_current_lod(out_path(s));
      return;
    } else if (op == "export_lods") {
      if (!s.contains("faces") || !s["faces"].is_array()) fail("missing \"faces\": [N1, N2, ...]");
      std::vector<uint32_t> faces;
      for (const json& f : s["faces"]) faces.push_back(as_u32(f, "faces[]"));
      a_.export_lods(out_path(s), faces);
      return;
    } else {
      fail("unknown step \"" + op + "\" (docs/editor.md lists the steps)");
    }
    if (s.contains("sync") && !s["sync"].is_boolean()) fail("sync must be true or false");
    after_edit(op, t0, s.value("sync", true));
  }

  void select(const json& s) {
    if (s.contains("mode")) a_.select_mode = as_mode(s["mode"]);
    if (s.contains("at")) {
      a_.set_target(as_target(s["at"], "at"));
      timed_frame("slider", {});
      settle("slider", json::object());
    }
    const SelectOp op = as_combine(s);
    const ScreenView view = app_.main_view();
    const float radius = s.contains("radius") ? as_float(s["radius"], "radius")
                                              : app_.ui.brush_fraction * app_.view.camera.scene_radius;
    const auto t0 = Clock::now();
    if (s.contains("sphere")) {
      std::vector<float> b = as_floats(s["sphere"], 4, "sphere");
      a_.select_sphere(b.data(), b[3], op);
    } else if (s.contains("click")) {
      std::vector<float> p = as_floats(s["click"], 2, "click");
      if (!a_.select_click(view, p[0], p[1], radius, op)) fail("the click hits nothing");
    } else if (s.contains("screen_box")) {
      std::vector<float> b = as_floats(s["screen_box"], 4, "screen_box");
      a_.select_screen_box(view, b[0], b[1], b[2], b[3], op);
    } else if (s.contains("brush")) {
      if (!s["brush"].is_array()) fail("brush must be an array of [x, y] pixels");
      bool first = true;
      for (const json& p : s["brush"]) {
        std::vector<float> xy = as_floats(p, 2, "brush[]");
        a_.select_brush(view, xy[0], xy[1], radius, first ? op : SelectOp::kAdd);
        first = false;
      }
    } else if (s.contains("select_nodes")) {
      std::vector<NodeId> nodes;
      for (const json& n : s["select_nodes"]) nodes.push_back(NodeId(as_u32(n, "select_nodes[]")));
      a_.select_nodes(nodes, op);
    } else if (s.value("clear", false)) {
      a_.clear_selection();
    } else {
      fail("give sphere, click, screen_box, brush, select_nodes or \"clear\": true");
    }
    if (s.contains("expect_min") && a_.selection().size() < as_u32(s["expect_min"], "expect_min"))
      fail("selected " + std::to_string(a_.selection().size()) + " nodes, expected at least " +
           s["expect_min"].dump());
    timed_frame("select", {{"selected", a_.selection().size()}}, t0);
  }

  void slider(const json& s) {
    if (!s.contains("to")) fail("missing \"to\"");
    const uint32_t from = a_.session().position();
    const uint32_t to = a_.session().resolve(as_target(s["to"], "to"));
    const uint32_t frames = std::max<uint32_t>(1, s.contains("frames") ? as_u32(s["frames"], "frames") : 1);
    for (uint32_t i = 1; i <= frames; ++i) {
      const auto t0 = Clock::now();
      const double k = double(from) + (double(to) - double(from)) * double(i) / double(frames);
      a_.set_position(uint32_t(std::llround(k)));
      const double action_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      action_["slider"].add(action_ms);
      timed_frame("slider", {{"position", a_.session().position()}, {"action_ms", action_ms}}, t0);
    }
    settle("slider", {{"position", a_.session().position()}});
  }

  // A mouse drag of one vertex: `frames` previews along the way to `delta` (each a frame,
  // "drag"), then the one move edit of the release. The vertex: "vertex" (an original
  // vertex: its cut node) or the selection (one node).
  void drag(const json& s) {
    if (!s.contains("delta")) fail("missing \"delta\"");
    const std::vector<float> d = as_floats(s["delta"], 3, "delta");
    const MoveOptions mo = as_move_options(s);
    const uint32_t frames = std::max<uint32_t>(1, s.contains("frames") ? as_u32(s["frames"], "frames") : 1);
    if (s.contains("vertex")) {
      const uint32_t v = as_u32(s["vertex"], "vertex");
      if (v >= a_.session().mesh().vertex_count()) fail("vertex " + std::to_string(v) + " out of range");
      a_.select_nodes({a_.session().cut_node_of(VertexId(v))}, SelectOp::kReplace);
    }
    for (uint32_t i = 1; i < frames; ++i) {
      const auto t0 = Clock::now();
      const float f = float(i) / float(frames);
      const float step[3] = {f * d[0], f * d[1], f * d[2]};
      a_.preview_move(step, mo);
      const double action_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      action_["drag"].add(action_ms);
      timed_frame("drag", {{"action_ms", action_ms}}, t0);
    }
    const auto t0 = Clock::now();
    a_.move(d.data(), mo);
    after_edit("move", t0, s.value("sync", true));
  }

  void set_view(const json& s) {
    ViewState& v = app_.view;
    auto flag = [&](const char* key, bool* out) {
      if (!s.contains(key)) return;
      if (!s[key].is_boolean()) fail(std::string(key) + " must be true or false");
      *out = s[key].get<bool>();
    };
    flag("wireframe", &v.style.wireframe);
    flag("patches", &v.style.patches);
    flag("panel", &v.show_panel);
    if (s.value("frame", false)) app_.reset_camera();
    if (s.contains("yaw")) v.camera.yaw_deg = as_float(s["yaw"], "yaw");
    if (s.contains("pitch")) v.camera.pitch_deg = std::clamp(as_float(s["pitch"], "pitch"), -89.0f, 89.0f);
    if (s.contains("target")) {
      std::vector<float> t = as_floats(s["target"], 3, "target");
      v.camera.target = glm::vec3(t[0], t[1], t[2]);
    }
    if (s.contains("distance")) {
      const float d = as_float(s["distance"], "distance");
      if (!(d > 0)) fail("distance must be > 0");
      v.camera.distance = d;
    }
    if (s.contains("zoom")) v.camera.zoom(as_float(s["zoom"], "zoom"));
    if (s.contains("compare")) {
      const std::string c = s["compare"].is_string() ? s["compare"].get<std::string>() : "";
      if (c == "none") a_.set_reference(Reference::kNone);
      else if (c == "original") a_.set_reference(Reference::kOriginal);
      else if (c == "automatic") a_.set_reference(Reference::kAutomatic);
      else fail("compare must be \"none\", \"original\" or \"automatic\"");
    }
    timed_frame("view", {});
  }

  void screenshot(const std::string& path) {
    app_.frame(false);
    glFinish();
    int w = 0, h = 0;
    std::vector<uint8_t> rgb = app_.read_pixels(&w, &h);
    app_.present();
    write_png(path, rgb.data(), w, h);
    // The camera beside the picture, so a test can find a model-space region in it.
    const ScreenView v = app_.main_view();
    json cam = {{"width", w}, {"height", h}, {"view_rect", {v.x, v.y, v.width, v.height}},
                {"faces", a_.session().face_count()}, {"position", a_.session().position()}};
    json view = json::array(), proj = json::array();
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) view.push_back(v.view[c][r]), proj.push_back(v.projection[c][r]);
    cam["view"] = view;
    cam["projection"] = proj;
    const std::string text = cam.dump(1) + "\n";
    write_file_atomic(path + ".json", text.data(), text.size());
  }

  void write_timings() {
    json sum = json::object();
    // Per kind: whole frames (action + panel + upload + draw up to glFinish), and apart the
    // editor's own CPU work (the action: slider step or edit with its display update; the
    // GPU buffer upload), which does not depend on the rasterizer.
    for (const auto& [kind, st] : stats_) {
      sum[kind] = st.summary();
      if (upload_.count(kind)) sum[kind]["upload"] = upload_[kind].summary();
      if (action_.count(kind)) sum[kind]["action"] = action_[kind].summary();
    }
    const rt::Hierarchy& h = a_.display().hierarchy();
    json out = {{"model", a_.model_path()}, {"faces", h.face_count()}, {"nodes", h.node_count()},
                {"summary", sum}, {"frames", frames_}};
    const std::string text = out.dump(1) + "\n";
    write_file_atomic(o_.timings_path, text.data(), text.size());
  }

  App& app_;
  EditorActions& a_;
  const AutomationOptions& o_;
  std::map<std::string, Stats> stats_, upload_, action_;
  json frames_ = json::array();
};

}  // namespace

void write_png(const std::string& path, const uint8_t* rgb, int width, int height) {
  std::vector<uint8_t> png;
  auto sink = [](void* ctx, void* data, int size) {
    auto* out = static_cast<std::vector<uint8_t>*>(ctx);
    out->insert(out->end(), static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
  };
  if (!stbi_write_png_to_func(sink, &png, width, height, 3, rgb, width * 3))
    throw Error(ErrorCode::kIo, path + ": cannot encode the PNG");
  write_file_atomic(path, png.data(), png.size());
}

void run_automation(App& app, const AutomationOptions& options) {
  std::vector<uint8_t> bytes = read_file(options.script_path);
  json script = json::parse(bytes.begin(), bytes.end(), nullptr, false);
  if (script.is_discarded()) throw Error(ErrorCode::kMalformed, options.script_path + ": not valid JSON");
  if (!options.output_dir.empty()) std::filesystem::create_directories(options.output_dir);
  Runner(app, options).run(script);
}

}  // namespace semisimp::editor
