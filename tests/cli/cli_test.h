// Helpers shared by the end-to-end CLI tests: the tool's path, shell quoting, and
// `semisimp info --json` / glTF-Validator runs parsed as JSON.
#pragma once

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "test_support.h"

namespace semisimp::test {

inline std::string cli() { return std::string(SEMISIMP_CLI); }
inline std::string q(const std::string& s) { return "'" + s + "'"; }

/// `semisimp info --json PATH`, parsed; a failed run fails the calling test.
inline nlohmann::json info(const std::string& path) {
  CommandResult r = run(cli() + " info --json " + q(path));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return nlohmann::json::parse(r.out.empty() ? "{}" : r.out);
}

/// The Khronos glTF-Validator's report on PATH; a validator that cannot run fails the test.
inline nlohmann::json validate_gltf(const std::string& path) {
  CommandResult r = run("node " + q(std::string(SEMISIMP_SOURCE_DIR) + "/tests/tools/validate_gltf.mjs") + " " +
                        q(SEMISIMP_GLTF_VALIDATOR_DIR) + " " + q(path));
  EXPECT_NE(r.exit_code, 127) << "node is not installed";
  EXPECT_NE(r.exit_code, 2) << "validator did not run: " << r.err;
  return nlohmann::json::parse(r.out.empty() ? "{}" : r.out);
}

}  // namespace semisimp::test
