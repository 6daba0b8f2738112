// End-to-end tests of `semisimp render`: PNG size (read from the IHDR chunk), side-by-side
// panels, every cut selector (the per-node τ-cut and the cluster cut of --clusters), and
// refusals (usage errors exit 2, bad input exits 1; neither leaves a file).
#include <cstdlib>

#include "cli_test.h"

namespace semisimp::test {
namespace {

struct PngHeader {
  bool ok = false;
  uint32_t width = 0, height = 0;
  int bit_depth = 0, colour_type = 0;
};

PngHeader png_header(const std::string& path) {
  PngHeader h;
  const std::string b = read_text(path);
  static const char kSignature[] = "\x89PNG\r\n\x1a\n";
  if (b.size() < 33 || b.compare(0, 8, kSignature, 8) != 0 || b.compare(12, 4, "IHDR") != 0) return h;
  auto be32 = [&](size_t i) {
    return uint32_t(uint8_t(b[i])) << 24 | uint32_t(uint8_t(b[i + 1])) << 16 | uint32_t(uint8_t(b[i + 2])) << 8 |
           uint32_t(uint8_t(b[i + 3]));
  };
  h.ok = be32(8) == 13;
  h.width = be32(16);
  h.height = be32(20);
  h.bit_depth = uint8_t(b[24]);
  h.colour_type = uint8_t(b[25]);
  return h;
}

TEST(CliRender, WritesPngsOfTheRequestedSize) {
  const std::string dir = temp_dir();
  const std::string lodh = dir + "/cow.lodh";
  ASSERT_EQ(run(cli() + " build " + q(data_path("cow.obj")) + " -o " + q(lodh)).exit_code, 0);

  // A mesh input (hierarchy built on the fly), the default size.
  CommandResult r = run(cli() + " render " + q(data_path("cow.obj")) + " -o " + q(dir + "/a.png") + " --faces 588");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("800x800"), std::string::npos) << r.out;
  PngHeader h = png_header(dir + "/a.png");
  ASSERT_TRUE(h.ok);
  EXPECT_EQ(h.width, 800u);
  EXPECT_EQ(h.height, 800u);
  EXPECT_EQ(h.bit_depth, 8);
  EXPECT_EQ(h.colour_type, 2);  // RGB

  // Every selector, on the stored hierarchy, at a small size.
  for (const std::string& sel : {std::string(""), std::string("--ratio 0.25 --wireframe"),
                                 std::string("--error 0.01 --patches --supersample 1"),
                                 std::string("--tau 2 --camera 0.6,0.3,0.9,0,0,0,40")}) {
    const std::string out = dir + "/s.png";
    CommandResult s = run(cli() + " render " + q(lodh) + " -o " + q(out) + " --size 64x48 " + sel);
    ASSERT_EQ(s.exit_code, 0) << sel << ": " << s.err;
    h = png_header(out);
    EXPECT_TRUE(h.ok) << sel;
    EXPECT_EQ(h.width, 64u) << sel;
    EXPECT_EQ(h.height, 48u) << sel;
  }

  // --compare: the original and each cut, side by side.
  r = run(cli() + " render " + q(lodh) + " -o " + q(dir + "/c.png") + " --size 50x40 --compare 2000,588,150");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("5804, "), std::string::npos) << r.out;  // the original panel first
  h = png_header(dir + "/c.png");
  EXPECT_EQ(h.width, 4u * 50u);
  EXPECT_EQ(h.height, 40u);

  // The same command writes the same bytes.
  ASSERT_EQ(run(cli() + " render " + q(lodh) + " -o " + q(dir + "/d.png") + " --size 50x40 --compare 2000,588,150")
                .exit_code,
            0);
  EXPECT_TRUE(read_text(dir + "/c.png") == read_text(dir + "/d.png"));
}

TEST(CliRender, RefusesBadArgumentsAndMissingInput) {
  const std::string dir = temp_dir();
  const std::string out = dir + "/x.png";
  const std::string cow = q(data_path("cow.obj"));
  for (const char* bad : {"--size 0x10", "--size 64", "--size 64x48x2", "--faces 10 --tau 1", "--tau 0",
                          "--camera 1,2,3", "--camera 1,1,1,1,1,1", "--ratio 1.5", "--supersample 9",
                          "--compare", "--faces -3", "--bogus"}) {
    CommandResult r = run(cli() + " render " + cow + " -o " + q(out) + " " + bad);
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.err;
    EXPECT_FALSE(file_exists(out)) << bad;
  }
  EXPECT_EQ(run(cli() + " render " + cow).exit_code, 2);  // no -o
  CommandResult r = run(cli() + " render " + q(dir + "/missing.obj") + " -o " + q(out));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("missing.obj"), std::string::npos) << r.err;
  EXPECT_FALSE(file_exists(out));
  EXPECT_TRUE(list_dir(dir).empty());
}

// The face count `render` prints for a single panel of the given size ("... WxH, N faces").
long printed_faces(const std::string& out, const std::string& size) {
  const size_t at = out.find(size + ", ");
  if (at == std::string::npos) return -1;
  return std::strtol(out.c_str() + at + size.size() + 2, nullptr, 10);
}

TEST(CliRender, ClustersDrawTheClusterCut) {
  const std::string dir = temp_dir();
  const std::string lodh = dir + "/cow.lodh";
  ASSERT_EQ(run(cli() + " build " + q(data_path("cow.obj")) + " -o " + q(lodh)).exit_code, 0);
  const std::string view = " --size 96x64 --tau 2 --camera 0.6,0.3,0.9,0,0,0,40";

  // The per-node τ-cut, then the cluster cut on the same camera: a picture of the asked size
  // and another face count (clusters refine per cluster, conservatively).
  CommandResult node = run(cli() + " render " + q(lodh) + " -o " + q(dir + "/node.png") + view);
  ASSERT_EQ(node.exit_code, 0) << node.err;
  const long node_faces = printed_faces(node.out, "96x64");
  EXPECT_GT(node_faces, 0) << node.out;
  for (const std::string& extra : {std::string(""), std::string(" --patches --wireframe")}) {
    const std::string out = dir + "/clusters.png";
    CommandResult r = run(cli() + " render " + q(lodh) + " -o " + q(out) + view + " --clusters 64" + extra);
    ASSERT_EQ(r.exit_code, 0) << extra << ": " << r.err;
    EXPECT_NE(r.out.find("clusters of at most 64 leaves"), std::string::npos) << r.out;
    const long faces = printed_faces(r.out, "96x64");
    EXPECT_GT(faces, 0) << r.out;
    EXPECT_NE(faces, node_faces) << r.out;
    const PngHeader h = png_header(out);
    ASSERT_TRUE(h.ok) << extra;
    EXPECT_EQ(h.width, 96u);
    EXPECT_EQ(h.height, 64u);
    EXPECT_FALSE(read_text(out) == read_text(dir + "/node.png")) << extra;
  }
  // Per-cluster patch colours differ from the per-node ones of the same cut's picture.
  ASSERT_EQ(run(cli() + " render " + q(lodh) + " -o " + q(dir + "/p16.png") + view + " --clusters 16 --patches")
                .exit_code,
            0);
  ASSERT_EQ(run(cli() + " render " + q(lodh) + " -o " + q(dir + "/p64.png") + view + " --clusters 64 --patches")
                .exit_code,
            0);
  EXPECT_FALSE(read_text(dir + "/p16.png") == read_text(dir + "/p64.png"));
  // A mesh input (the hierarchy built now) works too, and the command is deterministic.
  CommandResult m = run(cli() + " render " + q(data_path("cow.obj")) + " -o " + q(dir + "/m.png") + view +
                        " --clusters 64 --patches");
  ASSERT_EQ(m.exit_code, 0) << m.err;
  EXPECT_GT(printed_faces(m.out, "96x64"), 0) << m.out;
  ASSERT_EQ(run(cli() + " render " + q(lodh) + " -o " + q(dir + "/again.png") + view + " --clusters 64 --patches")
                .exit_code,
            0);
  EXPECT_TRUE(read_text(dir + "/again.png") == read_text(dir + "/p64.png"));
}

TEST(CliRender, ClustersRefusesBadValuesByName) {
  const std::string dir = temp_dir();
  const std::string out = dir + "/x.png";
  const std::string cow = q(data_path("cow.obj"));
  for (const char* bad : {"--clusters 0 --tau 1", "--clusters 64", "--clusters 64 --faces 100", "--clusters -4 --tau 1",
                          "--clusters abc --tau 1", "--clusters 64 --compare 100,50"}) {
    CommandResult r = run(cli() + " render " + cow + " -o " + q(out) + " --size 32x32 " + bad);
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("--clusters"), std::string::npos) << bad << ": " << r.err;
    EXPECT_FALSE(file_exists(out)) << bad;
  }
  EXPECT_TRUE(list_dir(dir).empty());
}

}  // namespace
}  // namespace semisimp::test
