// Depth-first ids, the default of `semisimp build` (and of `edit` on a mesh input): the file
// holds the depth-first renumbering of what `--build-order-ids` writes
// (renumber_depth_first), reads and renders like any other, still reads as "automatic" (the
// build order is stored), and its journals verify; the layouts that renumber again
// (--streaming-ids, --compact) skip the pass.
#include "cli_test.h"
#include "semisimp/format.h"

namespace semisimp::test {
namespace {

// The build options recorded in a .lodh file's metadata.
nlohmann::json build_metadata(const std::string& path) {
  const std::vector<uint8_t> bytes = read_file(path);
  format::StatusOr<format::Asset> a = format::decode(bytes.data(), bytes.size());
  EXPECT_TRUE(a.ok()) << a.status().to_string();
  return a.ok() ? nlohmann::json::parse(a->metadata.build_options) : nlohmann::json();
}

TEST(CliDfsIds, AreTheDefaultAndTheDepthFirstRenumberingOfTheBuildOrderIds) {
  const std::string dir = temp_dir();
  const std::string plain = dir + "/plain.lodh", dfs = dir + "/dfs.lodh", flag = dir + "/flag.lodh";
  const std::string in = q(data_path("spot.obj"));
  ASSERT_EQ(run(cli() + " build " + in + " -o " + q(plain) + " --exact --build-order-ids").exit_code, 0);
  CommandResult r = run(cli() + " build " + in + " -o " + q(dfs) + " --exact");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(run(cli() + " build " + in + " -o " + q(flag) + " --exact --dfs-ids").exit_code, 0);
  EXPECT_TRUE(read_file(flag) == read_file(dfs)) << "--dfs-ids is the default";
  EXPECT_EQ(build_metadata(dfs)["ids"], "depth-first");
  EXPECT_EQ(build_metadata(plain)["ids"], "build-order");
  Mesh ma, mb;
  Hierarchy ha, hb;
  read_lodh(plain, ma, ha);
  read_lodh(dfs, mb, hb);
  renumber_depth_first(ma, ha);
  EXPECT_EQ(hb.children, ha.children);
  EXPECT_EQ(hb.order, ha.order);
  EXPECT_EQ(hb.build_order, ha.build_order);
  EXPECT_EQ(hb.face_death, ha.face_death);
  EXPECT_EQ(hb.wedge_parent, ha.wedge_parent);
  EXPECT_EQ(hb.position, ha.position);
  EXPECT_EQ(mb.corners, ma.corners);
  EXPECT_EQ(mb.uv0, ma.uv0);
  {
    Mesh m0;
    Hierarchy h0;
    read_lodh(plain, m0, h0);
    EXPECT_NE(hb.children, h0.children) << "the ids did change";
  }
  // Post-order ids are no build order, but the file says which order the builder used.
  EXPECT_FALSE(hb.build_order.empty());
  EXPECT_EQ(info(dfs)["hierarchy"]["order"], "automatic");
  EXPECT_EQ(info(plain)["hierarchy"]["order"], "automatic");

  // Used like any file: the same cut sizes through simplify, and it renders.
  for (const std::string* f : {&plain, &dfs})
    ASSERT_EQ(run(cli() + " simplify " + q(*f) + " -o " + q(*f + ".obj") + " --faces 500").exit_code, 0) << *f;
  EXPECT_EQ(info(plain + ".obj")["faces"], info(dfs + ".obj")["faces"]);
  EXPECT_EQ(info(plain + ".obj")["vertices"], info(dfs + ".obj")["vertices"]);
  r = run(cli() + " render " + q(dfs) + " --faces 500 --size 64x48 -o " + q(dir + "/dfs.png"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(file_exists(dir + "/dfs.png"));
  // Flat files (the runtime's mapped layout) get them too.
  r = run(cli() + " build " + in + " -o " + q(dir + "/flat.lodh") + " --flat");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(info(dir + "/flat.lodh")["hierarchy"]["order"], "automatic");
  EXPECT_EQ(build_metadata(dir + "/flat.lodh")["ids"], "depth-first");
}

TEST(CliDfsIds, TheLayoutsThatRenumberAgainSkipThePass) {
  const std::string dir = temp_dir();
  const std::string in = q(data_path("cow.obj"));
  for (const char* layout : {" --streaming-ids", " --compact"}) {
    const std::string a = dir + "/a.lodh", b = dir + "/b.lodh";
    CommandResult r = run(cli() + " build " + in + " -o " + q(a) + layout);
    ASSERT_EQ(r.exit_code, 0) << layout << ": " << r.err;
    r = run(cli() + " build " + in + " -o " + q(b) + layout + " --dfs-ids");
    ASSERT_EQ(r.exit_code, 0) << layout << ": " << r.err;
    EXPECT_NE(r.err.find("--dfs-ids skipped"), std::string::npos) << r.err;
    EXPECT_TRUE(read_file(a) == read_file(b)) << layout << ": the pass is skipped";
    EXPECT_EQ(build_metadata(a)["ids"], "streaming");
    EXPECT_EQ(info(a)["hierarchy"]["order"], "automatic") << layout;
  }
  CommandResult r = run(cli() + " build " + in + " -o " + q(dir + "/x.lodh") + " --dfs-ids --build-order-ids");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--build-order-ids"), std::string::npos) << r.err;
  EXPECT_FALSE(file_exists(dir + "/x.lodh"));
}

TEST(CliDfsIds, EditVerifiesADepthFirstFileWithAnEarlierJournal) {
  const std::string dir = temp_dir();
  const std::string lodh = dir + "/cow.lodh", once = dir + "/once.lodh", twice = dir + "/twice.lodh";
  const std::string script = std::string(SEMISIMP_SOURCE_DIR) + "/bench/edits/cow-head-588.json";
  ASSERT_EQ(run(cli() + " build " + q(data_path("cow.obj")) + " -o " + q(lodh)).exit_code, 0);
  ASSERT_EQ(build_metadata(lodh)["ids"], "depth-first");
  CommandResult r = run(cli() + " edit " + q(lodh) + " --script " + q(script) + " -o " + q(once) + " --verify");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(info(once)["hierarchy"]["order"], "edited");
  // The second edit's --verify replays the whole journal from the stored build order (the
  // id order of a depth-first file is not it).
  const std::string more = dir + "/more.json";
  write_text(more, R"({"edits": [{"op": "refine", "at": {"faces": 2000}, "select": {"vertices": [0, 1, 2]}}]})");
  r = run(cli() + " edit " + q(once) + " --script " + q(more) + " -o " + q(twice) + " --verify");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("verified: the journal's 2 edits"), std::string::npos) << r.out;
  EXPECT_EQ(info(twice)["hierarchy"]["journal_edits"], 2);

  // `edit` on the mesh itself builds it with the same (depth-first) ids as `build` (the
  // order lists may differ: the script selects on exact positions there, quantized here).
  const std::string direct = dir + "/direct.lodh";
  r = run(cli() + " edit " + q(data_path("cow.obj")) + " --script " + q(script) + " -o " + q(direct));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  Mesh m1, m2;
  Hierarchy h1, h2;
  read_lodh(once, m1, h1);
  read_lodh(direct, m2, h2);
  EXPECT_EQ(h1.children, h2.children);
  EXPECT_EQ(h1.build_order, h2.build_order);
  EXPECT_FALSE(h2.build_order.empty());
  EXPECT_EQ(m1.corners, m2.corners);
}

}  // namespace
}  // namespace semisimp::test
