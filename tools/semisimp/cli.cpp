// Progress bar, import reporting and other plumbing shared by the subcommands.
#include "cli.h"

#include <cstdio>
#include <unistd.h>

namespace semisimp::cli {

ProgressBar::ProgressBar(const Globals& g, std::string label)
    : enabled_(!g.quiet && ::isatty(STDERR_FILENO)), label_(std::move(label)) {}

ProgressBar::~ProgressBar() { done(); }

ProgressFn ProgressBar::fn() {
  if (!enabled_) return {};
  return [this](float f) {
    int permille = int(f * 1000.0f);
    if (permille == last_permille_) return true;
    last_permille_ = permille;
    constexpr int kWidth = 30;
    int filled = int(f * kWidth + 0.5f);
    if (filled > kWidth) filled = kWidth;
    std::fprintf(stderr, "\r%-10s [%.*s%*s] %5.1f%%", label_.c_str(), filled,
                 "##############################", kWidth - filled, "", double(f) * 100.0);
    std::fflush(stderr);
    return true;
  };
}

void ProgressBar::done() {
  if (enabled_ && last_permille_ >= 0) {
    std::fprintf(stderr, "\r%*s\r", 60, "");
    std::fflush(stderr);
  }
  last_permille_ = -1;
}

void note(const Globals& g, const std::string& line) {
  if (!g.quiet) std::fprintf(stderr, "%s\n", line.c_str());
}

Mesh load_mesh(const Globals& g, const std::string& path, ImportReport* report) {
  ImportReport local;
  ImportReport& r = report ? *report : local;
  ProgressBar bar(g, "import");
  ImportOptions options;
  options.progress = bar.fn();
  Mesh mesh = import_mesh(path, options, &r);
  bar.done();
  if (r.degenerate_faces_dropped)
    note(g, path + ": dropped " + std::to_string(r.degenerate_faces_dropped) + " degenerate face(s)");
  if (r.duplicate_faces_dropped)
    note(g, path + ": dropped " + std::to_string(r.duplicate_faces_dropped) + " duplicate face(s)");
  for (const std::string& w : r.warnings) note(g, "warning: " + w);  // w names the file
  return mesh;
}

Input load_input(const Globals& g, const std::string& path) {
  Input in;
  in.path = path;
  if (is_lodh_path(path)) {
    Hierarchy h;
    read_lodh(path, in.mesh, h, &in.journal);
    in.hierarchy = std::move(h);
  } else {
    in.mesh = load_mesh(g, path);
  }
  return in;
}

const Hierarchy& hierarchy_of(const Globals& g, Input& input) {
  if (!input.hierarchy) {
    ProgressBar bar(g, "simplify");
    BuildOptions options;
    options.progress = bar.fn();
    input.hierarchy = build_hierarchy(input.mesh, options);
  }
  return *input.hierarchy;
}

}  // namespace semisimp::cli
