#include "test_support.h"

#include <array>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>

namespace semisimp::test {

namespace fs = std::filesystem;

std::string data_path(const std::string& name) { return std::string(SEMISIMP_TEST_DATA_DIR) + "/" + name; }

std::string temp_dir() {
  static std::atomic<int> counter{0};
  fs::path p = fs::temp_directory_path() /
               ("semisimp_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

bool file_exists(const std::string& path) { return fs::exists(path); }

std::vector<std::string> list_dir(const std::string& dir) {
  std::vector<std::string> names;
  for (auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

CommandResult run(const std::string& command_line) {
  std::string dir = temp_dir();
  std::string out = dir + "/stdout", err = dir + "/stderr";
  std::string cmd = command_line + " >" + out + " 2>" + err + " </dev/null";
  int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(out);
  r.err = read_text(err);
  fs::remove_all(dir);
  return r;
}

Mesh make_grid(uint32_t n) {
  Mesh m;
  m.attributes = kAttrNormal | kAttrUV0;
  for (uint32_t j = 0; j <= n; ++j)
    for (uint32_t i = 0; i <= n; ++i) {
      float x = float(i) / float(n), y = float(j) / float(n);
      m.positions.insert(m.positions.end(), {x, y, 0.0f});
      m.wedge_vertex.push_back(VertexId(j * (n + 1) + i));
      m.normals.insert(m.normals.end(), {0, 0, 1});
      m.uv0.insert(m.uv0.end(), {x, y});
    }
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i) {
      uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      for (uint32_t w : {a, b, d, a, d, c}) m.corners.push_back(WedgeId(w));
      m.face_material.push_back(MaterialId(0));
      m.face_material.push_back(MaterialId(0));
    }
  m.materials.push_back(Material{});
  m.materials[0].name = "grid";
  return m;
}

Mesh make_cube(bool uv_seams) {
  Mesh m;
  for (int v = 0; v < 8; ++v)
    m.positions.insert(m.positions.end(), {float(v & 1), float((v >> 1) & 1), float((v >> 2) & 1)});
  // Six sides as quads (outward, counter-clockwise).
  const std::array<std::array<uint32_t, 4>, 6> sides = {{
      {0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}}};
  if (uv_seams) m.attributes = kAttrUV0;
  for (uint32_t s = 0; s < 6; ++s) {
    std::array<uint32_t, 4> w{};
    for (int k = 0; k < 4; ++k) {
      if (uv_seams) {
        w[k] = m.wedge_count();
        m.wedge_vertex.push_back(VertexId(sides[s][k]));
        const float uv[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
        // Each side is its own chart: offset charts so no two share UVs.
        m.uv0.insert(m.uv0.end(), {uv[k][0] + 2.0f * float(s), uv[k][1]});
      } else {
        w[k] = sides[s][k];
      }
    }
    for (uint32_t c : {w[0], w[1], w[2], w[0], w[2], w[3]}) m.corners.push_back(WedgeId(c));
    m.face_material.push_back(MaterialId(0));
    m.face_material.push_back(MaterialId(0));
  }
  if (!uv_seams)
    for (uint32_t v = 0; v < 8; ++v) m.wedge_vertex.push_back(VertexId(v));
  m.materials.push_back(Material{});
  m.materials[0].name = "cube";
  return m;
}

}  // namespace semisimp::test
