// End-to-end tests of `semisimp simplify`, `lods` and `measure` on the bundled models.
#include "cli_test.h"

namespace semisimp::test {
namespace {

TEST(CliSimplify, CowAtThePapersFaceCount) {
  std::string out = temp_dir() + "/cow588.obj";
  CommandResult r = run(cli() + " simplify " + q(data_path("cow.obj")) + " -o " + q(out) + " --faces 588");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json j = info(out);
  EXPECT_LE(j["faces"].get<uint32_t>(), 588u);
  EXPECT_GE(j["faces"].get<uint32_t>(), 580u);  // a collapse removes at most a few faces
  EXPECT_EQ(j["components"].get<uint32_t>(), 1u);
  EXPECT_NE(r.out.find("588"), std::string::npos) << r.out;
}

TEST(CliSimplify, RatioAndErrorTargets) {
  std::string dir = temp_dir();
  CommandResult r = run(cli() + " simplify " + q(data_path("spot.obj")) + " -o " + q(dir + "/a.glb") + " --ratio 0.25");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  uint32_t in_faces = info(data_path("spot.obj"))["faces"].get<uint32_t>();
  uint32_t faces = info(dir + "/a.glb")["faces"].get<uint32_t>();
  EXPECT_LE(faces, (in_faces + 3) / 4);
  EXPECT_GE(faces, (in_faces + 3) / 4 - 4);
  EXPECT_EQ(validate_gltf(dir + "/a.glb")["issues"]["numErrors"], 0);

  // A tighter error bound keeps at least as many faces as a looser one.
  ASSERT_EQ(run(cli() + " simplify " + q(data_path("cow.obj")) + " -o " + q(dir + "/e1.ply") + " --error 0.001").exit_code, 0);
  ASSERT_EQ(run(cli() + " simplify " + q(data_path("cow.obj")) + " -o " + q(dir + "/e2.ply") + " --error 0.05").exit_code, 0);
  uint32_t f1 = info(dir + "/e1.ply")["faces"].get<uint32_t>(), f2 = info(dir + "/e2.ply")["faces"].get<uint32_t>();
  EXPECT_GT(f1, f2);
  EXPECT_LT(f2, 5804u);
  // --error 0: nothing with a positive bound may be applied; a curved cow keeps almost every face.
  ASSERT_EQ(run(cli() + " simplify " + q(data_path("cow.obj")) + " -o " + q(dir + "/e0.ply") + " --error 0").exit_code, 0);
  EXPECT_GE(info(dir + "/e0.ply")["faces"].get<uint32_t>(), f1);
}

TEST(CliSimplify, CutRuleBestForMeshesOrderForLodhFiles) {
  std::string dir = temp_dir();
  std::string in = q(data_path("suzanne.obj"));
  // Suzanne's order list jumps from 11 faces to 9: the best cut reaches 10, the order list not.
  CommandResult best = run(cli() + " simplify " + in + " -o " + q(dir + "/best.obj") + " --faces 10");
  ASSERT_EQ(best.exit_code, 0) << best.err;
  EXPECT_NE(best.out.find("best cut"), std::string::npos) << best.out;
  CommandResult order = run(cli() + " simplify " + in + " -o " + q(dir + "/order.obj") + " --faces 10 --cut order");
  ASSERT_EQ(order.exit_code, 0) << order.err;
  EXPECT_NE(order.out.find("LOD position"), std::string::npos) << order.out;
  uint32_t fb = info(dir + "/best.obj")["faces"].get<uint32_t>(), fo = info(dir + "/order.obj")["faces"].get<uint32_t>();
  EXPECT_EQ(fb, 10u);
  EXPECT_LT(fo, 10u);
  // A .lodh carries an order list an author may have edited: auto follows it.
  ASSERT_EQ(run(cli() + " build " + in + " -o " + q(dir + "/s.lodh")).exit_code, 0);
  CommandResult lodh = run(cli() + " simplify " + q(dir + "/s.lodh") + " -o " + q(dir + "/l.obj") + " --faces 10");
  ASSERT_EQ(lodh.exit_code, 0) << lodh.err;
  EXPECT_NE(lodh.out.find("LOD position"), std::string::npos) << lodh.out;
  EXPECT_EQ(info(dir + "/l.obj")["faces"].get<uint32_t>(), fo);
  CommandResult bad = run(cli() + " simplify " + in + " -o " + q(dir + "/x.obj") + " --faces 10 --cut nearest");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--cut"), std::string::npos) << bad.err;
  EXPECT_FALSE(file_exists(dir + "/x.obj"));
}

TEST(CliSimplify, TargetsAreExclusiveAndChecked) {
  std::string out = temp_dir() + "/x.obj";
  std::string in = q(data_path("cow.obj"));
  EXPECT_EQ(run(cli() + " simplify " + in + " -o " + q(out)).exit_code, 2);
  EXPECT_EQ(run(cli() + " simplify " + in + " -o " + q(out) + " --faces 10 --ratio 0.5").exit_code, 2);
  EXPECT_EQ(run(cli() + " simplify " + in + " -o " + q(out) + " --ratio 1.5").exit_code, 2);
  EXPECT_EQ(run(cli() + " simplify " + in + " -o " + q(out) + " --faces abc").exit_code, 2);
  EXPECT_FALSE(file_exists(out));
}

TEST(CliLods, ChainIsValidGltfWithMsftLod) {
  std::string dir = temp_dir();
  std::string out = dir + "/cow_lods.gltf";
  CommandResult r = run(cli() + " lods " + q(data_path("cow.obj")) + " -o " + q(out) + " --faces 5804,2000,588,150");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json report = validate_gltf(out);
  EXPECT_EQ(report["issues"]["numErrors"], 0) << report.dump(2);
  nlohmann::json gltf = nlohmann::json::parse(read_text(out));
  ASSERT_TRUE(gltf["nodes"][0].contains("extensions"));
  EXPECT_EQ(gltf["nodes"][0]["extensions"]["MSFT_lod"]["ids"].size(), 3u);
  nlohmann::json coverage = gltf["nodes"][0]["extras"]["MSFT_screencoverage"];
  ASSERT_EQ(coverage.size(), 4u);
  for (size_t i = 1; i < coverage.size(); ++i) EXPECT_LT(coverage[i].get<double>(), coverage[i - 1].get<double>());
  EXPECT_NE(std::find(gltf["extensionsUsed"].begin(), gltf["extensionsUsed"].end(), "MSFT_lod"),
            gltf["extensionsUsed"].end());

  std::string glb = dir + "/bunny.glb";
  r = run(cli() + " lods " + q(data_path("stanford-bunny.obj")) + " -o " + q(glb) + " --ratios 1,0.1,0.01");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(validate_gltf(glb)["issues"]["numErrors"], 0);
  EXPECT_EQ(run(cli() + " lods " + q(data_path("cow.obj")) + " -o " + q(dir + "/bad.glb") + " --faces 100,200").exit_code, 2);
  EXPECT_FALSE(file_exists(dir + "/bad.glb"));
}

TEST(CliMeasure, ZeroForIdenticalPositiveForSimplified) {
  std::string dir = temp_dir();
  CommandResult same = run(cli() + " measure --json " + q(data_path("cow.obj")) + " " + q(data_path("cow.obj")));
  ASSERT_EQ(same.exit_code, 0) << same.err;
  nlohmann::json j = nlohmann::json::parse(same.out);
  // float closest-point arithmetic: zero up to a few ulps of the model size
  EXPECT_LT(j["hausdorff"].get<double>(), 1e-6 * j["diagonal"].get<double>());
  ASSERT_EQ(run(cli() + " simplify " + q(data_path("cow.obj")) + " -o " + q(dir + "/c.obj") + " --faces 588").exit_code, 0);
  CommandResult r = run(cli() + " measure --json " + q(data_path("cow.obj")) + " " + q(dir + "/c.obj"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  double h = j["hausdorff"].get<double>(), rms = j["rms"].get<double>(), mean = j["mean"].get<double>();
  EXPECT_GT(h, 0.0);
  EXPECT_LE(rms, h);
  EXPECT_LE(mean, rms);
  EXPECT_NEAR(j["relative"]["hausdorff"].get<double>(), h / j["diagonal"].get<double>(), 1e-9);
  CommandResult text = run(cli() + " measure " + q(data_path("cow.obj")) + " " + q(dir + "/c.obj"));
  EXPECT_NE(text.out.find("hausdorff"), std::string::npos);
  EXPECT_EQ(run(cli() + " measure " + q(data_path("cow.obj")) + " " + q(dir + "/missing.obj")).exit_code, 1);
}

TEST(CliProgress, BarOnATerminalOnly) {
  // `script` gives the tool a pseudo-terminal, as an interactive user has (stdout and
  // stderr both land in the captured output).
  std::string dir = temp_dir();
  auto on_tty = [&](const std::string& flags, const std::string& out) {
    std::string cmd = cli() + flags + " simplify " + q(data_path("stanford-bunny.obj")) + " -o " + q(out) + " --ratio 0.1";
    return run("script -qec \"" + cmd + "\" /dev/null");
  };
  CommandResult tty = on_tty("", dir + "/b.obj");
  ASSERT_EQ(tty.exit_code, 0) << tty.err;
  EXPECT_NE(tty.out.find("simplify   ["), std::string::npos) << "no progress bar on a terminal: " << tty.out;
  CommandResult quiet = on_tty(" --quiet", dir + "/c.obj");
  ASSERT_EQ(quiet.exit_code, 0);
  EXPECT_EQ(quiet.out.find(" ["), std::string::npos) << quiet.out;
  EXPECT_NE(quiet.out.find("wrote"), std::string::npos);
}

}  // namespace
}  // namespace semisimp::test
