// Automation mode: `semisimp-editor MODEL --script S.json --screenshot-dir D` replays a
// script through EditorActions, the layer the panel's buttons call, drawing a real frame
// after every step, and writes screenshots (glReadPixels, PNG by stb_image_write) and
// per-frame timings. The script is an edit script (docs/edit-script.md: its edits with a
// "select" or "nodes" go to EditSession::apply_script unchanged) plus editor steps that act
// on the editor's own selection, view and files; docs/editor.md lists them.
#pragma once

#include <string>

#include "app.h"

namespace semisimp::editor {

struct AutomationOptions {
  std::string script_path;
  std::string output_dir;    ///< screenshots and other relative output paths go here
  std::string timings_path;  ///< per-frame timings as JSON ("" for none)
};

/// Runs the script; throws Error naming the script and the step on any failure.
void run_automation(App& app, const AutomationOptions& options);

/// Writes RGB pixels (rows top first) as a PNG, atomically. Throws Error{kIo}.
void write_png(const std::string& path, const uint8_t* rgb, int width, int height);

}  // namespace semisimp::editor
