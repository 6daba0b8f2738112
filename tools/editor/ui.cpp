// The panel (Dear ImGui) and the mouse and keyboard in the 3D view. Every control calls
// EditorActions; nothing here touches the session directly. Errors from an action are
// shown at the panel's foot and leave the session as it was (EditSession's guarantee).
//
// Mouse: right drag orbits, middle drag (or Shift + right drag) pans, the wheel zooms; the
// left button uses the chosen tool (click, box, brush, move: the selected vertex follows the
// drag, previewed every frame, and the move is one edit on release). Shift adds to the selection,
// Ctrl removes from it. Keys: Ctrl+Z undo, Ctrl+Y (or Ctrl+Shift+Z) redo, W wireframe,
// P patches, F frame the model, [ and ] step the slider.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "app.h"
#include "gl.h"
#include "imgui.h"
#include "imgui_stdlib.h"

namespace semisimp::editor {
namespace {

// The move falloff B(t): cubic Bézier with control values 1, c1, c2, 0 (MoveOptions).
float falloff(float t, const float c[2]) {
  const float u = 1.0f - t;
  return u * u * u + 3.0f * u * u * t * c[0] + 3.0f * u * t * t * c[1];
}

std::vector<uint32_t> parse_face_list(const std::string& text) {
  std::vector<uint32_t> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const size_t b = item.find_first_not_of(" \t"), e = item.find_last_not_of(" \t");
    if (b == std::string::npos) continue;
    item = item.substr(b, e - b + 1);
    char* end = nullptr;
    const unsigned long v = std::strtoul(item.c_str(), &end, 10);
    if (end == item.c_str() || *end != 0 || v == 0 || v > 0xffffffffu)
      throw Error(ErrorCode::kInvalidArgument, "export LODs: \"" + item + "\" is not a face count");
    out.push_back(uint32_t(v));
  }
  return out;
}

// A titled divider (ImGui 1.86 has no SeparatorText).
void section(const char* title) {
  ImGui::Spacing();
  ImGui::Separator();
  ImGui::TextDisabled("%s", title);
}

}  // namespace

void App::report(const std::string& message, bool error) {
  ui.message = message;
  ui.message_is_error = error;
  if (error) std::fprintf(stderr, "semisimp-editor: %s\n", message.c_str());
}

template <class F>
void App::run_action(const char* name, F&& f) {
  try {
    const size_t undo = actions_.session().undo_depth(), redo = actions_.session().redo_depth();
    f();
    // Timings only when the action changed the history (an edit, undo or redo).
    const bool edited = actions_.session().undo_depth() != undo || actions_.session().redo_depth() != redo;
    const ActionTiming& t = actions_.last_timing();
    char buf[160];
    if (edited) std::snprintf(buf, sizeof(buf), "%s: done (edit %.1f ms, display %.1f ms)", name, t.edit_ms, t.display_ms);
    else std::snprintf(buf, sizeof(buf), "%s: done", name);
    report(buf, false);
  } catch (const Error& e) {
    report(e.what(), true);
  }
}

void App::draw_panel() {
  EditorActions& a = actions_;
  const EditSession& s = a.session();
  int ww = 0, wh = 0;
  glfwGetWindowSize(window_, &ww, &wh);
  ImGui::SetNextWindowPos(ImVec2(0, 0));
  ImGui::SetNextWindowSize(ImVec2(view.panel_width, float(wh)));
  ImGui::Begin("semisimp-editor", nullptr,
               ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse);
  ImGui::TextWrapped("%s", a.model_path().c_str());
  ImGui::Text("%u vertices, %u faces, %u collapses", s.mesh().vertex_count(), s.mesh().face_count(), s.max_position());

  // --- LOD slider -------------------------------------------------------------------------
  section("Level of detail");
  int k = int(s.position());
  char label[64];
  std::snprintf(label, sizeof(label), "%u faces", s.face_count());
  ImGui::SetNextItemWidth(-1);
  if (ImGui::SliderInt("##position", &k, 0, int(s.max_position()), label)) a.set_position(uint32_t(k));
  ImGui::Text("position %u of %u", s.position(), s.max_position());
  if (a.display_pending())
    ImGui::TextDisabled("(showing the change: %u operations left)", a.last_progress().ops_left);
  if (a.syncing()) ImGui::TextDisabled("(preparing the slider tables for the new order...)");

  // --- View -------------------------------------------------------------------------------
  section("View");
  ImGui::Checkbox("wireframe", &view.style.wireframe);
  ImGui::SameLine();
  ImGui::Checkbox("patches", &view.style.patches);
  ImGui::SameLine();
  if (ImGui::Button("frame")) reset_camera();
  int ref = int(a.reference());
  const char* refs[] = {"no comparison", "beside the original", "beside the automatic result"};
  ImGui::SetNextItemWidth(-1);
  if (ImGui::Combo("##reference", &ref, refs, 3)) run_action("compare", [&] { a.set_reference(Reference(ref)); });

  // --- Selection --------------------------------------------------------------------------
  section("Selection");
  int mode = int(a.select_mode);
  ImGui::RadioButton("vertices", &mode, int(SelectMode::kVertices));
  ImGui::SameLine();
  ImGui::RadioButton("edges", &mode, int(SelectMode::kEdges));
  ImGui::SameLine();
  ImGui::RadioButton("patches##mode", &mode, int(SelectMode::kPatches));
  a.select_mode = SelectMode(mode);
  int tool = int(ui.tool);
  ImGui::RadioButton("click", &tool, int(UiState::Tool::kClick));
  ImGui::SameLine();
  ImGui::RadioButton("box", &tool, int(UiState::Tool::kBox));
  ImGui::SameLine();
  ImGui::RadioButton("brush", &tool, int(UiState::Tool::kBrush));
  ImGui::SameLine();
  ImGui::RadioButton("move", &tool, int(UiState::Tool::kMove));
  ui.tool = UiState::Tool(tool);
  ImGui::SliderFloat("brush", &ui.brush_fraction, 0.005f, 0.5f, "%.3f of size", ImGuiSliderFlags_Logarithmic);
  ImGui::Text("%zu selected at position %u", a.selection().size(), a.selection_position());
  ImGui::SameLine();
  if (ImGui::SmallButton("clear")) a.clear_selection();

  // --- Edits ------------------------------------------------------------------------------
  section("Edit");
  if (ImGui::Button("refine")) run_action("refine", [&] { a.refine_locally(); });
  ImGui::SameLine();
  if (ImGui::Button("simplify")) run_action("simplify", [&] { a.simplify_locally(); });
  ImGui::SameLine();
  if (ImGui::Button("segment")) run_action("segment", [&] { a.segment(); });
  ImGui::TextWrapped("Select at one position, move the slider, then:");
  if (ImGui::Button("preserve down to here"))
    run_action("preserve", [&] { a.preserve(LodTarget::faces(s.face_count())); });
  ImGui::SameLine();
  if (ImGui::Button("eliminate up to here"))
    run_action("eliminate", [&] { a.eliminate(LodTarget::faces(s.face_count())); });
  ImGui::InputInt("to faces", &ui.target_faces);
  if (ImGui::Button("preserve to faces"))
    run_action("preserve", [&] { a.preserve(LodTarget::faces(uint32_t(std::max(ui.target_faces, 0)))); });
  ImGui::SameLine();
  if (ImGui::Button("eliminate to faces"))
    run_action("eliminate", [&] { a.eliminate(LodTarget::faces(uint32_t(std::max(ui.target_faces, 0)))); });

  if (ImGui::TreeNode("Move (geometric manipulation)")) {
    ImGui::DragFloat3("delta", ui.move_delta, 0.001f * view.camera.scene_radius);
    int radius = int(ui.move.radius);
    ImGui::SliderInt("radius (edges)", &radius, 0, 16);
    ui.move.radius = uint32_t(radius);
    ImGui::SliderFloat2("falloff", ui.move.falloff, -0.5f, 1.5f);
    // The falloff curve B(i / radius) as the move will use it.
    float curve[64];
    for (int i = 0; i < 64; ++i) curve[i] = falloff(float(i) / 63.0f, ui.move.falloff);
    ImGui::PlotLines("##falloff", curve, 64, 0, "B(t)", -0.25f, 1.25f, ImVec2(-1, 60));
    if (ImGui::SmallButton("smooth")) ui.move.falloff[0] = 1.0f, ui.move.falloff[1] = 0.0f;
    ImGui::SameLine();
    if (ImGui::SmallButton("linear")) ui.move.falloff[0] = 2.0f / 3.0f, ui.move.falloff[1] = 1.0f / 3.0f;
    ImGui::Checkbox("ancestors", &ui.move.ancestors);
    int desc = int(ui.move.descendants);
    const char* descs[] = {"descendants stay", "descendants direct", "descendants attenuated"};
    ImGui::Combo("##descendants", &desc, descs, 3);
    ui.move.descendants = MoveOptions::Descendants(desc);
    if (ImGui::Button("apply move")) run_action("move", [&] { a.move(ui.move_delta, ui.move); });
    ImGui::TreePop();
  }

  // --- History ----------------------------------------------------------------------------
  section("History");
  if (ImGui::Button("undo")) run_action("undo", [&] { a.undo(); });
  ImGui::SameLine();
  if (ImGui::Button("redo")) run_action("redo", [&] { a.redo(); });
  ImGui::SameLine();
  ImGui::Text("%zu / %zu", s.undo_depth(), s.redo_depth());
  ImGui::BeginChild("journal", ImVec2(0, 110), true);
  for (const JournalLine& line : a.journal()) ImGui::TextUnformatted(line.text.c_str());
  ImGui::EndChild();

  // --- Files ------------------------------------------------------------------------------
  section("Files");
  ImGui::InputText("##save", &ui.save_path);
  ImGui::SameLine();
  if (ImGui::Button("save .lodh")) run_action("save", [&] { a.save_lodh(ui.save_path); });
  ImGui::InputText("##script", &ui.script_path);
  ImGui::SameLine();
  if (ImGui::Button("export script")) run_action("export script", [&] { a.export_script(ui.script_path); });
  ImGui::InputText("##lod", &ui.lod_path);
  ImGui::SameLine();
  if (ImGui::Button("export this LOD")) run_action("export LOD", [&] { a.export_current_lod(ui.lod_path); });
  ImGui::InputText("faces", &ui.lods_faces);
  ImGui::InputText("##lods", &ui.lods_path);
  ImGui::SameLine();
  if (ImGui::Button("export MSFT_lod"))
    run_action("export LODs", [&] { a.export_lods(ui.lods_path, parse_face_list(ui.lods_faces)); });

  if (!ui.message.empty()) {
    ImGui::Separator();
    if (ui.message_is_error) ImGui::PushStyleColor(ImGuiCol_Text, IM_COL32(255, 110, 90, 255));
    ImGui::TextWrapped("%s", ui.message.c_str());
    if (ui.message_is_error) ImGui::PopStyleColor();
  }
  ImGui::End();
}

void App::handle_input() {
  ImGuiIO& io = ImGui::GetIO();
  EditorActions& a = actions_;
  if (!io.WantCaptureKeyboard) {
    auto pressed = [](int key) { return ImGui::IsKeyPressed(key, false); };
    if (io.KeyCtrl && pressed(GLFW_KEY_Z) && !io.KeyShift) run_action("undo", [&] { a.undo(); });
    if (io.KeyCtrl && (pressed(GLFW_KEY_Y) || (io.KeyShift && pressed(GLFW_KEY_Z)))) run_action("redo", [&] { a.redo(); });
    if (!io.KeyCtrl) {
      if (pressed(GLFW_KEY_W)) view.style.wireframe = !view.style.wireframe;
      if (pressed(GLFW_KEY_P)) view.style.patches = !view.style.patches;
      if (pressed(GLFW_KEY_F)) reset_camera();
      const uint32_t k = a.session().position();
      if (ImGui::IsKeyPressed(GLFW_KEY_LEFT_BRACKET) && k > 0) a.set_position(k - 1);
      if (ImGui::IsKeyPressed(GLFW_KEY_RIGHT_BRACKET)) a.set_position(k + 1);
    }
  }
  const ScreenView sv = main_view();
  const float mx = io.MousePos.x, my = io.MousePos.y;
  const bool in_view = mx >= sv.x && mx < sv.x + 2 * sv.width && my >= sv.y && my < sv.y + sv.height;
  ImDrawList* overlay = ImGui::GetForegroundDrawList();
  const float brush = ui.brush_fraction * view.camera.scene_radius;
  const SelectOp op = io.KeyShift ? SelectOp::kAdd : io.KeyCtrl ? SelectOp::kRemove : SelectOp::kReplace;

  if (!io.WantCaptureMouse && in_view) {
    if (io.MouseWheel != 0) view.camera.zoom(io.MouseWheel);
    if (ImGui::IsMouseDragging(ImGuiMouseButton_Right) && !io.KeyShift) view.camera.orbit(io.MouseDelta.x, io.MouseDelta.y);
    if (ImGui::IsMouseDragging(ImGuiMouseButton_Middle) ||
        (ImGui::IsMouseDragging(ImGuiMouseButton_Right) && io.KeyShift))
      view.camera.pan(io.MouseDelta.x, io.MouseDelta.y, sv.height);
    // The tools pick in the edited model's view only (the reference half is for looking).
    if (ImGui::IsMouseClicked(ImGuiMouseButton_Left) && mx < sv.x + sv.width) {
      ui.dragging = true;
      ui.drag_x0 = mx, ui.drag_y0 = my;
      ui.brushing = ui.tool == UiState::Tool::kBrush;
      if (ui.brushing) run_action("brush", [&] { a.select_brush(sv, mx, my, brush, op); });
    }
  }
  // A move drag becomes a delta in the view plane at the selected node's depth.
  auto drag_delta = [&]() {
    if (a.selection().size() != 1) throw Error(ErrorCode::kInvalidArgument, "move: select exactly one vertex first");
    const Hierarchy& h = a.session().hierarchy();
    const NodeId n = a.selection()[0];
    const glm::vec3 p(h.position[3 * n.value], h.position[3 * n.value + 1], h.position[3 * n.value + 2]);
    glm::vec2 s0;
    if (!sv.project(p, &s0)) throw Error(ErrorCode::kInvalidArgument, "move: the vertex is behind the camera");
    glm::vec3 o0, d0, o1, d1;
    sv.ray(s0.x, s0.y, &o0, &d0);
    sv.ray(s0.x + (mx - ui.drag_x0), s0.y + (my - ui.drag_y0), &o1, &d1);
    const glm::vec3 fwd = glm::normalize(view.camera.target - view.camera.eye());
    const float depth = glm::dot(p - o0, fwd);
    const glm::vec3 q = o1 + d1 * (depth / glm::dot(d1, fwd));
    return q - p;
  };
  if (ui.dragging) {
    const bool moved = std::fabs(mx - ui.drag_x0) + std::fabs(my - ui.drag_y0) > 3.0f;
    if (ui.tool == UiState::Tool::kBox && moved)
      overlay->AddRect(ImVec2(std::min(ui.drag_x0, mx), std::min(ui.drag_y0, my)),
                       ImVec2(std::max(ui.drag_x0, mx), std::max(ui.drag_y0, my)), IM_COL32(255, 120, 20, 255));
    if (ui.tool == UiState::Tool::kMove && moved) {
      overlay->AddLine(ImVec2(ui.drag_x0, ui.drag_y0), ImVec2(mx, my), IM_COL32(255, 120, 20, 255), 2.0f);
      // The preview: every frame the mouse moved, the positions the move would give.
      if ((io.MouseDelta.x != 0 || io.MouseDelta.y != 0) && !ImGui::IsMouseReleased(ImGuiMouseButton_Left))
        run_action("move", [&] {
          const glm::vec3 delta = drag_delta();
          a.preview_move(&delta.x, ui.move);
        });
    }
    if (ui.brushing && (io.MouseDelta.x != 0 || io.MouseDelta.y != 0))
      run_action("brush", [&] { a.select_brush(sv, mx, my, brush, op == SelectOp::kRemove ? op : SelectOp::kAdd); });
    if (ImGui::IsMouseReleased(ImGuiMouseButton_Left)) {
      ui.dragging = false;
      ui.brushing = false;
      if (ui.tool == UiState::Tool::kClick && !moved)
        run_action("select", [&] { a.select_click(sv, mx, my, brush, op); });
      if (ui.tool == UiState::Tool::kBox && moved)
        run_action("box select", [&] { a.select_screen_box(sv, ui.drag_x0, ui.drag_y0, mx, my, op); });
      if (ui.tool == UiState::Tool::kMove && moved) {
        run_action("move", [&] {  // one edit for the whole drag
          const glm::vec3 delta = drag_delta();
          a.move(&delta.x, ui.move);
        });
      }
      run_action("move", [&] { a.cancel_move_preview(); });  // no-op after a move; undoes a refused one's preview
    }
  }
  if (ui.tool == UiState::Tool::kBrush && in_view && !io.WantCaptureMouse) {
    // The brush's radius on screen at the target's depth.
    const float px = brush / (2.0f * view.camera.distance * std::tan(glm::radians(0.5f * view.camera.fovy_deg))) * sv.height;
    overlay->AddCircle(ImVec2(mx, my), std::max(px, 2.0f), IM_COL32(255, 120, 20, 200), 32, 1.5f);
  }
}

}  // namespace semisimp::editor
