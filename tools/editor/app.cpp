// Window, context and frame composition (app.h). The panel and the mouse are in ui.cpp.
#include "app.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "gl.h"
#include "imgui.h"
#include "backends/imgui_impl_glfw.h"
#include "backends/imgui_impl_opengl3.h"

namespace semisimp::editor {
namespace {

std::string glfw_error_text;

void on_glfw_error(int code, const char* text) {
  glfw_error_text = "GLFW error " + std::to_string(code) + ": " + (text ? text : "");
}

const std::vector<uint8_t> kNoHighlight;

}  // namespace

App::App(EditorActions& actions, int width, int height, const std::string& title) : actions_(actions) {
  glfwSetErrorCallback(on_glfw_error);
  if (!glfwInit())
    throw Error(ErrorCode::kUnsupported, "cannot open a window (no display? run under xvfb-run): " + glfw_error_text);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_SAMPLES, 0);  // deterministic pixels for the screenshot tests
  window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  if (!window_) {
    glfwTerminate();
    throw Error(ErrorCode::kUnsupported, "cannot create an OpenGL 3.3 core window: " + glfw_error_text);
  }
  glfwMakeContextCurrent(window_);
  glfwSwapInterval(0);  // measured frames are the work, not the monitor's refresh
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini beside the user's files
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForOpenGL(window_, true);
  ImGui_ImplOpenGL3_Init("#version 330 core");
  renderer_ = std::make_unique<Renderer>();
  display_gpu_ = std::make_unique<GpuMesh>();
  reference_gpu_ = std::make_unique<GpuMesh>();
  const Mesh& mesh = actions_.session().mesh();
  lo_ = glm::vec3(1e30f);
  hi_ = glm::vec3(-1e30f);
  for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
    const glm::vec3 p(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]);
    lo_ = glm::min(lo_, p);
    hi_ = glm::max(hi_, p);
  }
  if (mesh.vertex_count() == 0) lo_ = glm::vec3(-1), hi_ = glm::vec3(1);
  reset_camera();
  ui.target_faces = int(actions_.session().mesh().face_count() / 10);
}

App::~App() {
  display_gpu_.reset();
  reference_gpu_.reset();
  renderer_.reset();
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(window_);
  glfwTerminate();
}

void App::reset_camera() { view.camera.frame(lo_, hi_); }

bool App::should_close() const { return glfwWindowShouldClose(window_); }

ScreenView App::main_view() const {
  int w = 0, h = 0;
  glfwGetWindowSize(window_, &w, &h);
  ScreenView s;
  s.x = view.show_panel ? std::min(view.panel_width, float(w) - 1.0f) : 0.0f;
  s.y = 0;
  s.width = std::max(float(w) - s.x, 1.0f);
  if (actions_.reference() != Reference::kNone) s.width = std::max(std::floor(s.width * 0.5f), 1.0f);
  s.height = std::max(float(h), 1.0f);
  s.view = view.camera.view();
  s.projection = view.camera.projection(s.width / s.height);
  return s;
}

void App::update_gpu() {
  rt::Instance& d = actions_.display();
  const bool full = display_gen_ != actions_.display_generation();
  display_gpu_->update(d, actions_.highlight(), full);
  if (!full && selection_gen_ != actions_.selection_generation()) display_gpu_->update_highlight(d, actions_.highlight());
  display_gen_ = actions_.display_generation();
  selection_gen_ = actions_.selection_generation();
  if (rt::Instance* r = actions_.reference_instance()) {
    reference_gpu_->update(*r, kNoHighlight, reference_gen_ != actions_.reference_generation());
    reference_gen_ = actions_.reference_generation();
  }
}

void App::draw_views() {
  int fw = 0, fh = 0, ww = 0, wh = 0;
  glfwGetFramebufferSize(window_, &fw, &fh);
  glfwGetWindowSize(window_, &ww, &wh);
  const float sx = ww > 0 ? float(fw) / float(ww) : 1.0f, sy = wh > 0 ? float(fh) / float(wh) : 1.0f;
  glViewport(0, 0, fw, fh);
  glClearColor(1.0f, 1.0f, 1.0f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  const ScreenView s = main_view();
  const glm::vec3 eye = glm::normalize(view.camera.eye() - view.camera.target);  // the headlight
  auto gl_rect = [&](float x, float w, int* gx, int* gy, int* gw, int* gh) {
    *gx = int(x * sx);
    *gw = int(w * sx);
    *gh = int(s.height * sy);
    *gy = fh - *gh;
  };
  int x, y, w, h;
  gl_rect(s.x, s.width, &x, &y, &w, &h);
  renderer_->draw(*display_gpu_, s.view, s.projection, eye, view.style, x, y, w, h);
  if (actions_.reference_instance()) {
    gl_rect(s.x + s.width, s.width, &x, &y, &w, &h);
    DrawStyle ref = view.style;
    ref.base_color = glm::vec3(0.70f, 0.68f, 0.62f);  // tells the reference apart
    renderer_->draw(*reference_gpu_, s.view, s.projection, eye, ref, x, y, w, h);
  }
  glViewport(0, 0, fw, fh);
}

void App::frame(bool interactive) {
  glfwPollEvents();
  try {
    actions_.poll_sync();
  } catch (const Error& e) {
    report(std::string("background sync failed: ") + e.what(), true);
  }
  // The next part of a large display change (DisplayBudget); automation times its own.
  if (interactive) actions_.advance_display();
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
  if (view.show_panel) draw_panel();
  if (interactive) handle_input();
  ImGui::Render();
  const auto t1 = Clock::now();
  update_gpu();
  const auto t2 = Clock::now();
  times_.ui_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  times_.upload_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
  draw_views();
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
}

void App::present() { glfwSwapBuffers(window_); }

std::vector<uint8_t> App::read_pixels(int* width, int* height) const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  std::vector<uint8_t> rows(size_t(w) * h * 3), out(rows.size());
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, rows.data());
  for (int r = 0; r < h; ++r)  // GL rows go bottom up, PNG rows top down
    std::copy_n(rows.data() + size_t(h - 1 - r) * w * 3, size_t(w) * 3, out.data() + size_t(r) * w * 3);
  *width = w;
  *height = h;
  return out;
}

}  // namespace semisimp::editor
