// End-to-end tests of `semisimp edit` (edit scripts, journals in .lodh files).
#include "cli_test.h"

namespace semisimp::test {
namespace {

std::string script(const std::string& name) { return std::string(SEMISIMP_SOURCE_DIR) + "/bench/edits/" + name; }

TEST(CliEdit, ScriptEditsTheOrderAndTheJournalReplays) {
  std::string dir = temp_dir();
  std::string lodh = dir + "/cow.lodh", edited = dir + "/cow-edited.lodh";
  ASSERT_EQ(run(cli() + " build " + q(data_path("cow.obj")) + " -o " + q(lodh)).exit_code, 0);
  CommandResult r = run(cli() + " edit " + q(lodh) + " --script " + q(script("cow-head-588.json")) + " -o " +
                        q(edited) + " --verify");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("verified"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("journal of 1 edits"), std::string::npos) << r.out;
  EXPECT_EQ(info(lodh)["hierarchy"]["order"], "automatic");
  EXPECT_EQ(info(lodh)["hierarchy"]["journal_edits"], 0);
  EXPECT_EQ(info(edited)["hierarchy"]["order"], "edited");
  EXPECT_EQ(info(edited)["hierarchy"]["journal_edits"], 1);

  // Same face count at 588, different cut.
  ASSERT_EQ(run(cli() + " simplify " + q(lodh) + " -o " + q(dir + "/a.obj") + " --faces 588").exit_code, 0);
  ASSERT_EQ(run(cli() + " simplify " + q(edited) + " -o " + q(dir + "/b.obj") + " --faces 588").exit_code, 0);
  EXPECT_EQ(info(dir + "/a.obj")["faces"], info(dir + "/b.obj")["faces"]);
  EXPECT_NE(read_text(dir + "/a.obj"), read_text(dir + "/b.obj"));

  // The journal continues across files, and still replays.
  std::string more = dir + "/more.json";
  write_text(more, R"({"edits": [{"op": "refine", "at": {"faces": 2000}, "select": {"vertices": [0, 1, 2]}}]})");
  std::string twice = dir + "/twice.lodh", journal = dir + "/journal.json";
  r = run(cli() + " edit " + q(edited) + " --script " + q(more) + " -o " + q(twice) + " --verify --journal-out " +
          q(journal));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json j = nlohmann::json::parse(read_text(journal));
  ASSERT_EQ(j["edits"].size(), 2u);
  EXPECT_EQ(j["edits"][0]["op"], "preserve");
  EXPECT_EQ(j["edits"][1]["op"], "refine");
  EXPECT_EQ(j["format"], "semisimp-edit-script");

  // The exported journal applied to the unedited file gives the same order list.
  std::string again = dir + "/again.lodh";
  ASSERT_EQ(run(cli() + " edit " + q(lodh) + " --script " + q(journal) + " -o " + q(again)).exit_code, 0);
  std::string other = temp_dir();  // same file name, so the mtllib lines agree
  ASSERT_EQ(run(cli() + " simplify " + q(twice) + " -o " + q(dir + "/c.obj") + " --faces 700").exit_code, 0);
  ASSERT_EQ(run(cli() + " simplify " + q(again) + " -o " + q(other + "/c.obj") + " --faces 700").exit_code, 0);
  // The same cut: same faces over the same vertices (positions may differ in the last bits:
  // `twice` went through one more quantized write).
  auto faces = [](const std::string& text) {
    std::string out;
    for (size_t i = 0; i < text.size();) {
      size_t e = text.find('\n', i);
      if (e == std::string::npos) e = text.size();
      if (text.compare(i, 2, "f ") == 0) out += text.substr(i, e - i + 1);
      i = e + 1;
    }
    return out;
  };
  std::string fc = faces(read_text(dir + "/c.obj"));
  EXPECT_FALSE(fc.empty());
  EXPECT_TRUE(fc == faces(read_text(other + "/c.obj"))) << "replayed journal gives another cut";
}

TEST(CliEdit, VerifyReplaysSegmentsAndMovesFromTheInput) {
  std::string dir = temp_dir();
  std::string lodh = dir + "/bunny.lodh", seg = dir + "/seg.lodh", moved = dir + "/moved.lodh";
  ASSERT_EQ(run(cli() + " build " + q(data_path("stanford-bunny.obj")) + " -o " + q(lodh)).exit_code, 0);
  // A segment (a new upper hierarchy) followed by a move: both replay on the input.
  std::string s = dir + "/s.json";
  write_text(s, R"({"edits": [
    {"op": "segment", "at": {"faces": 8000}, "select": {"sphere": [-0.066, 0.125, 0.01, 0.045], "mode": "patches"}},
    {"op": "move", "at": {"faces": 3000}, "vertex": 100, "delta": [0, 0.002, 0], "radius": 3}]})");
  CommandResult r = run(cli() + " edit " + q(lodh) + " --script " + q(s) + " -o " + q(seg) + " --verify");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("verified"), std::string::npos) << r.out;
  // Continuing that file cannot be verified (its base hierarchy is gone): a clear refusal.
  std::string m = dir + "/m.json";
  write_text(m, R"({"edits": [{"op": "refine", "at": {"faces": 2000}, "select": {"vertices": [0, 1, 2]}}]})");
  r = run(cli() + " edit " + q(seg) + " --script " + q(m) + " -o " + q(moved) + " --verify");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("cannot verify"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("seg.lodh"), std::string::npos) << r.err;
  EXPECT_FALSE(file_exists(moved));
  // Without --verify it continues.
  r = run(cli() + " edit " + q(seg) + " --script " + q(m) + " -o " + q(moved));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(info(moved)["hierarchy"]["journal_edits"], 3);
}

TEST(CliEdit, BuildWithPartitions) {
  std::string dir = temp_dir();
  CommandResult r = run(cli() + " build " + q(data_path("spot.obj")) + " -o " + q(dir + "/spot.lodh") +
                        " --partition uv-chart");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json j = info(dir + "/spot.lodh");
  EXPECT_EQ(j["hierarchy"]["roots"], j["components"]) << "partitions merge in the end";
  r = run(cli() + " build " + q(data_path("cow.obj")) + " -o " + q(dir + "/c.lodh") + " --partition skin");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no joints"), std::string::npos) << r.err;
  EXPECT_EQ(run(cli() + " build " + q(data_path("cow.obj")) + " -o " + q(dir + "/c.lodh") + " --partition x").exit_code, 2);
  EXPECT_FALSE(file_exists(dir + "/c.lodh"));
}

TEST(CliEdit, BadScriptsFailCleanlyAndWriteNothing) {
  std::string dir = temp_dir();
  std::string lodh = dir + "/cow.lodh", out = dir + "/out.lodh";
  ASSERT_EQ(run(cli() + " build " + q(data_path("cow.obj")) + " -o " + q(lodh)).exit_code, 0);
  std::string bad = dir + "/bad.json";
  write_text(bad, R"({"edits": [{"op": "refine", "at": {"position": 0}, "nodes": [5802]}]})");
  CommandResult r = run(cli() + " edit " + q(lodh) + " --script " + q(bad) + " -o " + q(out));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("bad.json: edits[0]: select: node 5802 is not in the cut at position 0"), std::string::npos)
      << r.err;
  EXPECT_FALSE(file_exists(out));
  write_text(bad, "{ not json");
  r = run(cli() + " edit " + q(lodh) + " --script " + q(bad) + " -o " + q(out));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("bad.json: not valid JSON"), std::string::npos) << r.err;
  r = run(cli() + " edit " + q(lodh) + " --script " + q(dir + "/missing.json") + " -o " + q(out));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("missing.json"), std::string::npos) << r.err;
  EXPECT_FALSE(file_exists(out));
  EXPECT_EQ(run(cli() + " edit " + q(lodh)).exit_code, 2);  // nothing to do
  EXPECT_EQ(run(cli() + " edit " + q(lodh) + " -o " + q(dir + "/x.obj")).exit_code, 2);
  EXPECT_EQ(list_dir(dir), (std::vector<std::string>{"bad.json", "cow.lodh"}));
}

}  // namespace
}  // namespace semisimp::test
