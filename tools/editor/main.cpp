// semisimp-editor: the interactive editor of Li & Watson's semiautomatic simplification
// (§5: a slider over the levels of detail, selection with the mouse, order, geometric and
// hierarchy manipulation) over the semisimp libraries; docs/editor.md is its manual.
//
//   semisimp-editor MODEL                         a window (mesh or .lodh)
//   semisimp-editor MODEL --script S.json --screenshot-dir D [--size WxH] [--timings T.json]
//                                                 replays S through the editor and exits
// Exit codes: 0 ok, 1 bad input or a failed step (one line on stderr), 2 usage.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "app.h"
#include "automation.h"
#include "gl.h"

namespace {

using namespace semisimp;
using namespace semisimp::editor;

bool parse_size(const std::string& text, int* w, int* h) {
  int x = 0, y = 0;
  char sep = 0, tail = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &x, &sep, &y, &tail) != 3 || (sep != 'x' && sep != 'X')) return false;
  if (x < 64 || y < 64 || x > 8192 || y > 8192) return false;
  *w = x;
  *h = y;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"semisimp-editor: edit the levels of detail of a model interactively (docs/editor.md)"};
  std::string model, size = "1280x800";
  AutomationOptions automation;
  cli.add_option("MODEL", model, "Mesh (.obj .ply .off .stl .gltf .glb) or .lodh file")->required();
  cli.add_option("--script", automation.script_path, "Replay this script through the editor, then exit");
  cli.add_option("--screenshot-dir", automation.output_dir, "Directory for the script's screenshots and files");
  cli.add_option("--size", size, "Window size in pixels, WxH");
  cli.add_option("--timings", automation.timings_path, "With --script: write per-frame timings (JSON)");
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e) == 0 ? 0 : 2;
  }
  int width = 0, height = 0;
  if (!parse_size(size, &width, &height)) {
    std::fprintf(stderr, "semisimp-editor: --size: expected WxH with each in [64, 8192], got \"%s\"\n", size.c_str());
    return 2;
  }
  if (automation.script_path.empty() && (!automation.output_dir.empty() || !automation.timings_path.empty())) {
    std::fprintf(stderr, "semisimp-editor: --screenshot-dir and --timings need --script\n");
    return 2;
  }
  try {
    EditorActions actions(load_model(model));
    App app(actions, width, height, "semisimp-editor — " + model);
    if (!automation.script_path.empty()) {
      run_automation(app, automation);
      return 0;
    }
    glfwSwapInterval(1);
    while (!app.should_close()) {
      app.frame(true);
      app.present();
    }
    return 0;
  } catch (const Error& e) {
    std::fprintf(stderr, "semisimp-editor: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semisimp-editor: %s: %s\n", model.c_str(), e.what());
    return 1;
  }
}
