// End-to-end tests of `semisimp build` and of .lodh inputs to info, simplify, lods, measure.
#include "cli_test.h"

namespace semisimp::test {
namespace {

TEST(CliLodh, StreamingIdsAreSmallerAndLoadEverywhere) {
  std::string dir = temp_dir();
  std::string a = dir + "/cow.lodh", b = dir + "/cow2.lodh";
  ASSERT_EQ(run(cli() + " build " + q(data_path("cow.obj")) + " -o " + q(a)).exit_code, 0);
  CommandResult r = run(cli() + " build " + q(data_path("cow.obj")) + " -o " + q(b) + " --streaming-ids");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(info(b)["hierarchy"]["format_version"], "2.0");
  EXPECT_LT(read_text(b).size(), read_text(a).size());
  // Authoring (simplify) and the runtime (render) both read it; the cut has the same size.
  ASSERT_EQ(run(cli() + " simplify " + q(a) + " -o " + q(dir + "/a.obj") + " --faces 588").exit_code, 0);
  ASSERT_EQ(run(cli() + " simplify " + q(b) + " -o " + q(dir + "/b.obj") + " --faces 588").exit_code, 0);
  EXPECT_EQ(info(dir + "/a.obj")["faces"], info(dir + "/b.obj")["faces"]);
  EXPECT_EQ(info(dir + "/a.obj")["vertices"], info(dir + "/b.obj")["vertices"]);
  r = run(cli() + " render " + q(b) + " --faces 588 --size 64x48 -o " + q(dir + "/b.png"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(file_exists(dir + "/b.png"));
  EXPECT_EQ(run(cli() + " build " + q(data_path("cow.obj")) + " -o " + q(dir + "/c.lodh") + " --streaming-ids --flat")
                .exit_code,
            2);
}

TEST(CliLodh, BuildThenUseTheStoredHierarchy) {
  std::string dir = temp_dir();
  std::string lodh = dir + "/cow.lodh";
  CommandResult r = run(cli() + " build " + q(data_path("cow.obj")) + " -o " + q(lodh));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("2902 collapses"), std::string::npos) << r.out;  // one root: V-1 collapses

  nlohmann::json j = info(lodh);
  EXPECT_EQ(j["vertices"], 2903);
  EXPECT_EQ(j["faces"], 5804);
  EXPECT_EQ(j["hierarchy"]["roots"], 1);
  EXPECT_EQ(j["hierarchy"]["collapses"], 2902);
  EXPECT_EQ(j["hierarchy"]["format_version"], "1.0");

  // The stored hierarchy gives the same cut as building from the mesh (the default layout
  // quantizes positions, so compare counts, not coordinates). A .lodh input follows its
  // order list; a mesh input does with --cut order.
  ASSERT_EQ(run(cli() + " simplify " + q(lodh) + " -o " + q(dir + "/a.obj") + " --faces 588").exit_code, 0);
  ASSERT_EQ(run(cli() + " simplify " + q(data_path("cow.obj")) + " -o " + q(dir + "/b.obj") + " --faces 588 --cut order").exit_code, 0);
  EXPECT_EQ(info(dir + "/a.obj")["faces"], info(dir + "/b.obj")["faces"]);
  EXPECT_EQ(info(dir + "/a.obj")["vertices"], info(dir + "/b.obj")["vertices"]);

  // Exact layouts with the builder's ids reproduce the cut bit for bit (the default
  // depth-first ids list the same cut's vertices and faces in another order).
  for (const char* flag : {"--exact", "--flat"}) {
    std::string exact = dir + "/cow_exact.lodh";
    ASSERT_EQ(run(cli() + " build " + q(data_path("cow.obj")) + " -o " + q(exact) + " --build-order-ids " + flag).exit_code,
              0)
        << flag;
    std::string other = temp_dir();  // same file name, so the mtllib lines agree too
    ASSERT_EQ(run(cli() + " simplify " + q(exact) + " -o " + q(other + "/b.obj") + " --faces 588").exit_code, 0);
    EXPECT_TRUE(read_text(other + "/b.obj") == read_text(dir + "/b.obj")) << flag << ": cuts differ";
  }

  ASSERT_EQ(run(cli() + " lods " + q(lodh) + " -o " + q(dir + "/l.glb") + " --ratios 0.5,0.1").exit_code, 0);
  CommandResult m = run(cli() + " measure --json " + q(lodh) + " " + q(data_path("cow.obj")));
  ASSERT_EQ(m.exit_code, 0) << m.err;
  // The .lodh leaves are the original mesh, quantized to 16 bits per axis.
  double h = nlohmann::json::parse(m.out)["hausdorff"].get<double>();
  EXPECT_LT(h, 1e-4 * nlohmann::json::parse(m.out)["diagonal"].get<double>());
}

TEST(CliLodh, CorruptOrTruncatedFilesAreRefusedCleanly) {
  std::string dir = temp_dir();
  std::string lodh = dir + "/spot.lodh";
  ASSERT_EQ(run(cli() + " build " + q(data_path("spot.obj")) + " -o " + q(lodh)).exit_code, 0);
  std::string bytes = read_text(lodh);
  ASSERT_GT(bytes.size(), 200u);
  std::string truncated = dir + "/truncated.lodh", flipped = dir + "/flipped.lodh", junk = dir + "/junk.lodh";
  write_text(truncated, bytes.substr(0, bytes.size() / 2));
  std::string f = bytes;
  f[f.size() / 2] = char(f[f.size() / 2] ^ 0x5a);
  write_text(flipped, f);
  write_text(junk, "not a lodh file at all");
  for (const std::string& bad : {truncated, flipped, junk}) {
    for (const char* cmd : {" info ", " simplify --faces 10 -o /dev/null "}) {
      CommandResult r = run(cli() + cmd + q(bad));
      EXPECT_EQ(r.exit_code, 1) << bad << cmd << r.err;
      EXPECT_NE(r.err.find(bad), std::string::npos) << r.err;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    }
  }
  // Build refuses an output that is not .lodh before doing any work.
  EXPECT_EQ(run(cli() + " build " + q(data_path("spot.obj")) + " -o " + q(dir + "/x.obj")).exit_code, 2);
  EXPECT_FALSE(file_exists(dir + "/x.obj"));
}

// Format 3.x (compact; 3.2 since session 6): smaller than 2.0, smaller still with endpoint placement and 4
// mantissa bits; authoring and the runtime read it; bad combinations are refused.
TEST(CliLodh, CompactFilesAreSmallerStill) {
  std::string dir = temp_dir();
  std::string b = dir + "/cow2.lodh", c = dir + "/cow3.lodh", e = dir + "/cow3e.lodh";
  ASSERT_EQ(run(cli() + " build " + q(data_path("cow.obj")) + " -o " + q(b) + " --streaming-ids").exit_code, 0);
  CommandResult r = run(cli() + " build " + q(data_path("cow.obj")) + " -o " + q(c) + " --compact");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(info(c)["hierarchy"]["format_version"], "3.2");
  EXPECT_LT(read_text(c).size(), read_text(b).size());
  r = run(cli() + " build " + q(data_path("cow.obj")) + " -o " + q(e) + " --compact --placement endpoint --error-mantissa-bits 4");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LT(read_text(e).size(), read_text(c).size());
  // Authoring (simplify) and the runtime (render) both read it.
  ASSERT_EQ(run(cli() + " simplify " + q(e) + " -o " + q(dir + "/e.obj") + " --faces 588").exit_code, 0);
  r = run(cli() + " render " + q(e) + " --faces 588 --size 64x48 -o " + q(dir + "/e.png"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (const char* bad : {" --compact --flat", " --compact --exact", " --compact --error-mantissa-bits 3", " --placement middle"})
    EXPECT_EQ(run(cli() + " build " + q(data_path("cow.obj")) + " -o " + q(dir + "/x.lodh") + bad).exit_code, 2) << bad;
}

}  // namespace
}  // namespace semisimp::test
