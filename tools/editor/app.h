// The editor's window: GLFW window and OpenGL 3.3 core context, Dear ImGui, the 3D views
// and one frame function that the interactive loop and the automation mode both run (the
// automation mode just skips the mouse and reads the pixels back before presenting).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "actions.h"
#include "camera.h"
#include "renderer.h"

struct GLFWwindow;

namespace semisimp::editor {

/// What the panel's controls hold between frames (tool choices, text fields, messages).
struct UiState {
  enum class Tool : uint32_t { kClick, kBox, kBrush, kMove };
  Tool tool = Tool::kClick;
  float brush_fraction = 0.05f;  ///< brush / patch-click radius, fraction of the model's radius
  MoveOptions move;
  float move_delta[3] = {0, 0, 0};
  int target_faces = 0;          ///< the "to" of preserve / eliminate when not the slider's
  std::string save_path, script_path, lod_path, lods_path, lods_faces;
  std::string message;           ///< last result or error, shown at the panel's foot
  bool message_is_error = false;
  // Mouse gestures in progress.
  bool dragging = false;
  float drag_x0 = 0, drag_y0 = 0;
  bool brushing = false;
};

struct ViewState {
  OrbitCamera camera;
  DrawStyle style;
  bool show_panel = true;
  float panel_width = 360;  ///< window pixels
};

class App {
 public:
  /// Opens a `width` × `height` window (hidden windows are not used: Xvfb gives a display
  /// to headless runs). Throws Error when GLFW or OpenGL 3.3 core is unavailable.
  App(EditorActions& actions, int width, int height, const std::string& title);
  ~App();

  bool should_close() const;
  /// One frame: events, pending runtime swap, panel (and mouse/keys and the next part of a
  /// pending display change when `interactive`; automation advances it itself, to time it),
  /// GPU updates, drawing. Does not present.
  void frame(bool interactive);
  void present();
  /// The window's pixels of the frame just drawn, RGB rows top first.
  std::vector<uint8_t> read_pixels(int* width, int* height) const;

  /// The edited model's 3D view (left half when a reference is shown), window pixels.
  ScreenView main_view() const;
  /// Reframes the camera on the model.
  void reset_camera();

  EditorActions& actions() { return actions_; }
  /// Where the last frame's CPU time went (ms): the panel, and the GPU buffer updates
  /// (instance refresh + glBufferSubData, synchronous copies with Mesa). Drawing is the rest.
  struct FrameTimes {
    double ui_ms = 0, upload_ms = 0;
  };
  const FrameTimes& last_frame_times() const { return times_; }
  ViewState view;
  UiState ui;

 private:
  void draw_panel();
  void handle_input();
  void update_gpu();
  void draw_views();
  void report(const std::string& message, bool error);
  template <class F>
  void run_action(const char* name, F&& f);

  EditorActions& actions_;
  GLFWwindow* window_ = nullptr;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<GpuMesh> display_gpu_, reference_gpu_;
  uint64_t display_gen_ = 0, reference_gen_ = 0, selection_gen_ = 0;
  glm::vec3 lo_{0.0f}, hi_{1.0f};
  FrameTimes times_;
};

}  // namespace semisimp::editor
