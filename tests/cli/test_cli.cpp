// End-to-end tests of the semisimp command-line tool: exit codes, messages, outputs.
#include "cli_test.h"

namespace semisimp::test {
namespace {

TEST(Cli, HelpListsSubcommandsAndExitsZero) {
  CommandResult r = run(cli() + " --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("info"), std::string::npos);
  EXPECT_NE(r.out.find("convert"), std::string::npos);
  EXPECT_NE(r.out.find("Exit codes"), std::string::npos);
}

TEST(Cli, UsageErrorsExitTwo) {
  EXPECT_EQ(run(cli()).exit_code, 2);
  EXPECT_EQ(run(cli() + " frobnicate").exit_code, 2);
  EXPECT_EQ(run(cli() + " info").exit_code, 2);
  EXPECT_EQ(run(cli() + " info --no-such-flag " + q(data_path("cow.obj"))).exit_code, 2);
  EXPECT_EQ(run(cli() + " convert " + q(data_path("cow.obj"))).exit_code, 2);  // no -o
}

TEST(Cli, InfoTextOnCow) {
  CommandResult r = run(cli() + " info " + q(data_path("cow.obj")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("vertices           2903"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("faces              5804"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("components"), std::string::npos);
  EXPECT_NE(r.out.find("bounding box"), std::string::npos);
}

TEST(Cli, InfoJsonMatchesLibraryStats) {
  CommandResult r = run(cli() + " info --json " + q(data_path("spot.obj")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json j = nlohmann::json::parse(r.out);
  MeshStats s = compute_stats(import_mesh(data_path("spot.obj")));
  EXPECT_EQ(j["vertices"].get<uint32_t>(), s.vertices);
  EXPECT_EQ(j["faces"].get<uint32_t>(), s.faces);
  EXPECT_EQ(j["wedges"].get<uint32_t>(), s.wedges);
  EXPECT_EQ(j["seam_edges"].get<uint32_t>(), s.seam_edges);
  EXPECT_EQ(j["boundary_edges"].get<uint32_t>(), s.boundary_edges);
  EXPECT_EQ(j["non_manifold_edges"].get<uint32_t>(), s.non_manifold_edges);
  EXPECT_EQ(j["components"].get<uint32_t>(), s.components);
  EXPECT_GT(j["wedges"].get<uint32_t>(), j["vertices"].get<uint32_t>());  // UV seams
  EXPECT_GT(j["seam_edges"].get<uint32_t>(), 0u);
  EXPECT_EQ(j["bbox_min"].size(), 3u);
}

TEST(Cli, ConvertRoundTripKeepsCounts) {
  std::string dir = temp_dir();
  for (const char* ext : {".glb", ".gltf", ".obj", ".ply"}) {
    std::string out = dir + "/spot" + ext;
    CommandResult r = run(cli() + " convert " + q(data_path("spot.obj")) + " -o " + q(out));
    ASSERT_EQ(r.exit_code, 0) << ext << ": " << r.err;
    CommandResult a = run(cli() + " info --json " + q(data_path("spot.obj")));
    CommandResult b = run(cli() + " info --json " + q(out));
    ASSERT_EQ(b.exit_code, 0) << ext << ": " << b.err;
    nlohmann::json ja = nlohmann::json::parse(a.out), jb = nlohmann::json::parse(b.out);
    for (const char* key : {"vertices", "faces", "wedges", "seam_edges", "boundary_edges"})
      EXPECT_EQ(ja[key], jb[key]) << ext << " " << key;
  }
}

TEST(Cli, BadInputIsOneLineNamingTheFileExitOneNothingWritten) {
  std::string dir = temp_dir();
  std::string bad = dir + "/broken.obj";
  write_text(bad, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  std::string missing = dir + "/missing.obj";
  std::string unknown = dir + "/model.xyz";
  write_text(unknown, "hello");
  for (const std::string& in : {bad, missing, unknown}) {
    std::string out = dir + "/out.glb";
    CommandResult r = run(cli() + " convert " + q(in) + " -o " + q(out));
    EXPECT_EQ(r.exit_code, 1) << in;
    EXPECT_NE(r.err.find(in), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(file_exists(out)) << in;
  }
  // Only the inputs remain: no temporary or partial outputs.
  EXPECT_EQ(list_dir(dir).size(), 2u);
}

TEST(Cli, QuietAndNonTerminalStderrShowNoProgress) {
  std::string dir = temp_dir();
  CommandResult r = run(cli() + " --quiet convert " + q(data_path("cow.obj")) + " -o " + q(dir + "/c.ply"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  // stderr is a file here, not a terminal: no carriage-return progress bar either.
  CommandResult r2 = run(cli() + " convert " + q(data_path("cow.obj")) + " -o " + q(dir + "/c2.ply"));
  ASSERT_EQ(r2.exit_code, 0);
  EXPECT_EQ(r2.err.find('\r'), std::string::npos);
}

}  // namespace
}  // namespace semisimp::test
