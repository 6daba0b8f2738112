// Shared plumbing of the semisimp command-line tool: the subcommand registry, the
// progress bar, and the mapping from errors to exit codes. No algorithms live in tools/:
// every subcommand is a thin shell over the libraries.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <optional>
#include <string>

#include "semisimp/authoring.h"

namespace semisimp::cli {

/// Exit codes of the tool (documented in README and --help).
enum ExitCode : int { kExitOk = 0, kExitBadInput = 1, kExitUsage = 2 };

/// Options every subcommand shares.
struct Globals {
  bool quiet = false;  ///< no progress bar, no informational lines on stderr
};

/// A subcommand's body; runs after parsing. Throwing semisimp::Error maps to an exit code.
using Action = std::function<int()>;

/// Registers each subcommand; `action` is set to the chosen subcommand's body.
void add_info_command(CLI::App& app, Globals& g, Action& action);
void add_convert_command(CLI::App& app, Globals& g, Action& action);
void add_measure_command(CLI::App& app, Globals& g, Action& action);
void add_simplify_command(CLI::App& app, Globals& g, Action& action);
void add_lods_command(CLI::App& app, Globals& g, Action& action);
void add_build_command(CLI::App& app, Globals& g, Action& action);
void add_render_command(CLI::App& app, Globals& g, Action& action);
void add_edit_command(CLI::App& app, Globals& g, Action& action);

/// A progress bar on stderr: drawn only when stderr is a terminal and not --quiet.
/// Returns an empty ProgressFn when disabled, so libraries skip reporting entirely.
class ProgressBar {
 public:
  ProgressBar(const Globals& g, std::string label);
  ~ProgressBar();
  ProgressFn fn();
  void done();

 private:
  bool enabled_ = false;
  std::string label_;
  int last_permille_ = -1;
};

/// Imports a mesh and prints the non-fatal findings (dropped faces, warnings) on stderr
/// unless quiet.
Mesh load_mesh(const Globals& g, const std::string& path, ImportReport* report = nullptr);

/// A command's input: a mesh file, or a .lodh file with its stored hierarchy.
struct Input {
  std::string path;
  Mesh mesh;                           ///< the original mesh (a .lodh file's leaves)
  std::optional<Hierarchy> hierarchy;  ///< set for .lodh inputs, or once built
  std::string journal;                 ///< a .lodh file's edit journal ("" for none)
};
/// Reads a mesh (any import format) or a .lodh file.
Input load_input(const Globals& g, const std::string& path);
/// The input's hierarchy: the stored one, or built now with default options (progress bar).
const Hierarchy& hierarchy_of(const Globals& g, Input& input);

/// Prints an informational line on stderr unless quiet.
void note(const Globals& g, const std::string& line);

}  // namespace semisimp::cli
