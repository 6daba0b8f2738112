// A bundled model with its hierarchy built once per test process (default BuildOptions),
// for the edit-session suites.
#pragma once

#include <map>
#include <memory>
#include <string>

#include "semisimp/authoring.h"
#include "test_support.h"

namespace semisimp::test {

struct BuiltModel {
  Mesh mesh;
  Hierarchy h;
};

/// tests/data/`file`, imported and built on first use.
inline const BuiltModel& built_model(const std::string& file) {
  static std::map<std::string, std::unique_ptr<BuiltModel>> cache;
  auto& slot = cache[file];
  if (!slot) {
    slot = std::make_unique<BuiltModel>();
    slot->mesh = import_mesh(data_path(file));
    slot->h = build_hierarchy(slot->mesh);
  }
  return *slot;
}

inline const BuiltModel& cow() { return built_model("cow.obj"); }

}  // namespace semisimp::test
