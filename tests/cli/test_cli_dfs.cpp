// `semisimp build --dfs-ids`: the file holds the depth-first renumbering of what a plain
// build writes (renumber_depth_first), reads and renders like any other, and the
// combinations that would renumber again are refused.
#include "cli_test.h"

namespace semisimp::test {
namespace {

TEST(CliDfsIds, WritesTheDepthFirstRenumberingOfThePlainBuild) {
  const std::string dir = temp_dir();
  const std::string plain = dir + "/plain.lodh", dfs = dir + "/dfs.lodh";
  ASSERT_EQ(run(cli() + " build " + q(data_path("spot.obj")) + " -o " + q(plain) + " --exact").exit_code, 0);
  CommandResult r = run(cli() + " build " + q(data_path("spot.obj")) + " -o " + q(dfs) + " --exact --dfs-ids");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  Mesh ma, mb;
  Hierarchy ha, hb;
  read_lodh(plain, ma, ha);
  read_lodh(dfs, mb, hb);
  renumber_depth_first(ma, ha);
  EXPECT_EQ(hb.children, ha.children);
  EXPECT_EQ(hb.order, ha.order);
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

  // Used like any file: the same cut sizes through simplify, and it renders.
  for (const std::string* f : {&plain, &dfs})
    ASSERT_EQ(run(cli() + " simplify " + q(*f) + " -o " + q(*f + ".obj") + " --faces 500").exit_code, 0) << *f;
  EXPECT_EQ(info(plain + ".obj")["faces"], info(dfs + ".obj")["faces"]);
  EXPECT_EQ(info(plain + ".obj")["vertices"], info(dfs + ".obj")["vertices"]);
  r = run(cli() + " render " + q(dfs) + " --faces 500 --size 64x48 -o " + q(dir + "/dfs.png"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(file_exists(dir + "/dfs.png"));
  // Flat files (the runtime's mapped layout) take it too.
  r = run(cli() + " build " + q(data_path("spot.obj")) + " -o " + q(dir + "/flat.lodh") + " --flat --dfs-ids");
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST(CliDfsIds, RefusesTheLayoutsThatRenumberAgain) {
  const std::string dir = temp_dir();
  for (const char* bad : {" --dfs-ids --streaming-ids", " --dfs-ids --compact"}) {
    CommandResult r = run(cli() + " build " + q(data_path("cow.obj")) + " -o " + q(dir + "/x.lodh") + bad);
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_NE(r.err.find("--dfs-ids"), std::string::npos) << r.err;
    EXPECT_FALSE(file_exists(dir + "/x.lodh"));
  }
}

}  // namespace
}  // namespace semisimp::test
