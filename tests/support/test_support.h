// Shared helpers of the test suites: where the bundled data lives, scratch directories,
// running the CLI, and tiny hand-built meshes with known topology.
#pragma once

#include <string>
#include <vector>

#include "semisimp/authoring.h"

namespace semisimp::test {

/// Absolute path of a file in tests/data.
std::string data_path(const std::string& name);

/// A fresh empty directory under the system temp dir, unique per call.
std::string temp_dir();

/// Writes text to a file (non-atomic; for building bad inputs in tests).
void write_text(const std::string& path, const std::string& text);
std::string read_text(const std::string& path);
bool file_exists(const std::string& path);
/// Names of the entries of a directory (not . and ..), sorted.
std::vector<std::string> list_dir(const std::string& dir);

struct CommandResult {
  int exit_code = -1;
  std::string out, err;
};
/// Runs a shell command line, capturing stdout and stderr separately.
CommandResult run(const std::string& command_line);

/// A planar n×n-quad grid in z=0 over [0,1]², with UVs = xy and normals +z.
Mesh make_grid(uint32_t n);
/// A unit cube [0,1]³ with 8 vertices and 12 faces; with `uv_seams` each face side gets
/// its own UV chart (24 wedges), otherwise 8 wedges and no attributes.
Mesh make_cube(bool uv_seams);

}  // namespace semisimp::test
