// End-to-end test of semisimp-editor under Xvfb (Mesa's software OpenGL): one automation run
// drives the editor the way a user would — open the cow, select its head at 1800 faces,
// drag the slider to 588 faces, preserve the head, screenshot before and after, export the
// journal and save — and the test reads the results back. The pictures are wireframes, so
// more detail shows as more edge pixels: the head's screen box (found from the camera the
// editor writes beside each screenshot) must gain edges and the rest of the cow must not.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cmath>
#include <nlohmann/json.hpp>

#include "semisimp/authoring.h"
#include "test_support.h"

#define STB_IMAGE_IMPLEMENTATION
#define STB_IMAGE_STATIC
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wunused-but-set-variable"
#include <stb/stb_image.h>
#pragma GCC diagnostic pop

namespace semisimp {
namespace {

using nlohmann::json;

// The cow's head (bench/edits/cow-head-588.json): a ball in model units of tests/data/cow.obj.
constexpr float kHead[4] = {4.7f, 1.5f, 0.0f, 1.7f};

std::string editor_command(const std::string& args) {
  return std::string(SEMISIMP_XVFB_RUN) + " -a -s \"-screen 0 1024x768x24\" " + SEMISIMP_EDITOR + " " + args;
}

struct Picture {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
  json camera;
};

Picture load_picture(const std::string& path) {
  Picture p;
  int channels = 0;
  uint8_t* data = stbi_load(path.c_str(), &p.width, &p.height, &channels, 3);
  if (!data) return p;
  p.rgb.assign(data, data + size_t(p.width) * p.height * 3);
  stbi_image_free(data);
  p.camera = json::parse(test::read_text(path + ".json"));
  return p;
}

// The screen box of the cube of half-side `half` around the head's centre, from the camera
// beside the picture.
std::array<int, 4> head_box(const Picture& p, float half = kHead[3]) {
  const json& c = p.camera;
  float view[16], proj[16];
  for (int i = 0; i < 16; ++i) view[i] = c["view"][i].get<float>(), proj[i] = c["projection"][i].get<float>();
  const float rx = c["view_rect"][0].get<float>(), ry = c["view_rect"][1].get<float>();
  const float rw = c["view_rect"][2].get<float>(), rh = c["view_rect"][3].get<float>();
  float lo[2] = {1e30f, 1e30f}, hi[2] = {-1e30f, -1e30f};
  for (int corner = 0; corner < 8; ++corner) {
    float p4[4] = {kHead[0] + ((corner & 1) ? half : -half), kHead[1] + ((corner & 2) ? half : -half),
                   kHead[2] + ((corner & 4) ? half : -half), 1.0f};
    float e[4] = {0, 0, 0, 0}, clip[4] = {0, 0, 0, 0};
    for (int r = 0; r < 4; ++r)
      for (int k = 0; k < 4; ++k) e[r] += view[4 * k + r] * p4[k];
    for (int r = 0; r < 4; ++r)
      for (int k = 0; k < 4; ++k) clip[r] += proj[4 * k + r] * e[k];
    const float sx = rx + (clip[0] / clip[3] * 0.5f + 0.5f) * rw, sy = ry + (0.5f - clip[1] / clip[3] * 0.5f) * rh;
    lo[0] = std::min(lo[0], sx), lo[1] = std::min(lo[1], sy);
    hi[0] = std::max(hi[0], sx), hi[1] = std::max(hi[1], sy);
  }
  auto clampi = [](float v, int n) { return std::max(0, std::min(n, int(std::lround(v)))); };
  return {clampi(lo[0], p.width), clampi(lo[1], p.height), clampi(hi[0], p.width), clampi(hi[1], p.height)};
}

// Edge pixels (the wireframe's near-black), inside and outside a box; and all non-background.
struct Counts {
  size_t wire_in = 0, wire_out = 0, drawn = 0;
};
Counts count(const Picture& p, const std::array<int, 4>& box) {
  Counts c;
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x) {
      const uint8_t* px = p.rgb.data() + (size_t(y) * p.width + x) * 3;
      if (px[0] < 250 || px[1] < 250 || px[2] < 250) ++c.drawn;
      if (px[0] < 15 && px[1] < 15 && px[2] < 15) {
        const bool in = x >= box[0] && x < box[2] && y >= box[1] && y < box[3];
        ++(in ? c.wire_in : c.wire_out);
      }
    }
  return c;
}

class EditorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(test::temp_dir());
    // A close-up in which the head's triangles are large enough for their edges to stay apart.
    const json head_view = {{"op", "view"}, {"target", {kHead[0], kHead[1], kHead[2]}}, {"distance", 4.5 * kHead[3]}};
    const json full_view = {{"op", "view"}, {"frame", true}};
    const json script = {
        {"edits",
         {{{"op", "view"}, {"wireframe", true}, {"panel", false}},
          {{"op", "slider"}, {"to", {{"faces", 1800}}}, {"frames", 5}},
          {{"op", "select"}, {"sphere", {kHead[0], kHead[1], kHead[2], kHead[3]}}, {"mode", "patches"}, {"expect_min", 20}},
          {{"op", "slider"}, {"to", {{"faces", 588}}}, {"frames", 5}},
          {{"op", "screenshot"}, {"file", "before.png"}},
          head_view, {{"op", "screenshot"}, {"file", "before-head.png"}}, full_view,
          {{"op", "preserve"}, {"to", {{"faces", 588}}}},
          {{"op", "screenshot"}, {"file", "after.png"}},
          head_view, {{"op", "screenshot"}, {"file", "after-head.png"}}, full_view,
          {{"op", "export_script"}, {"file", "journal.json"}},
          {{"op", "save"}, {"file", "cow-edited.lodh"}}}}};
    test::write_text(*dir_ + "/session.json", script.dump(1));
    result_ = new test::CommandResult(test::run(editor_command(test::data_path("cow.obj") + " --script " + *dir_ +
                                                               "/session.json --screenshot-dir " + *dir_ +
                                                               " --size 800x600 --timings " + *dir_ + "/timings.json")));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete dir_;
  }
  static std::string* dir_;
  static test::CommandResult* result_;
};
std::string* EditorTest::dir_ = nullptr;
test::CommandResult* EditorTest::result_ = nullptr;

TEST_F(EditorTest, SessionRunsAndWritesEverything) {
  ASSERT_EQ(result_->exit_code, 0) << result_->err;
  for (const char* f : {"before.png", "after.png", "before-head.png", "after-head.png", "journal.json", "cow-edited.lodh", "timings.json"})
    EXPECT_TRUE(test::file_exists(*dir_ + "/" + f)) << f;
}

TEST_F(EditorTest, CloseUpOfThePreservedHeadShowsMoreEdges) {
  ASSERT_EQ(result_->exit_code, 0) << result_->err;
  const Picture before = load_picture(*dir_ + "/before-head.png"), after = load_picture(*dir_ + "/after-head.png");
  ASSERT_EQ(before.width, 800);
  ASSERT_EQ(after.width, 800);
  // The inner part of the head (face and horns), away from the neck, which the selection's
  // border leaves coarse.
  const std::array<int, 4> box = head_box(before, 0.5f * kHead[3]);
  const Counts b = count(before, box), a = count(after, box);
  const size_t pixels = size_t(before.width) * before.height;
  EXPECT_GT(b.drawn, pixels / 4) << "the head does not fill the close-up";
  EXPECT_GT(a.drawn, pixels / 4) << "the head does not fill the close-up";
  // Measured 8584 -> 13451 with Mesa 22.3 llvmpipe: edges merge where triangles get small,
  // so edge pixels grow slower than the face count.
  EXPECT_GT(double(a.wire_in), 1.3 * double(b.wire_in)) << "head edges before " << b.wire_in << ", after " << a.wire_in;
  std::printf("head close-up: %zu edge pixels before the preserve, %zu after\n", b.wire_in, a.wire_in);
}

TEST_F(EditorTest, WholeCowKeepsItsBudgetAndLosesEdgesElsewhere) {
  ASSERT_EQ(result_->exit_code, 0) << result_->err;
  const Picture before = load_picture(*dir_ + "/before.png"), after = load_picture(*dir_ + "/after.png");
  ASSERT_EQ(before.width, 800);
  ASSERT_EQ(before.height, 600);
  ASSERT_EQ(after.width, 800);
  // Both pictures show the same number of faces: the edit moved detail, not the budget.
  EXPECT_NEAR(before.camera["faces"].get<double>(), 588.0, 6.0);
  EXPECT_NEAR(after.camera["faces"].get<double>(), 588.0, 30.0);
  const std::array<int, 4> box = head_box(before);
  ASSERT_GT(box[2] - box[0], 40);  // the head is on screen
  ASSERT_GT(box[3] - box[1], 40);
  const Counts b = count(before, box), a = count(after, box);
  const size_t pixels = size_t(before.width) * before.height;
  EXPECT_GT(b.drawn, pixels / 20) << "the 'before' picture is (nearly) blank";
  EXPECT_GT(a.drawn, pixels / 20) << "the 'after' picture is (nearly) blank";
  EXPECT_GT(a.wire_in, b.wire_in) << "head edges before " << b.wire_in << ", after " << a.wire_in;
  EXPECT_LT(a.wire_out, b.wire_out) << "edges elsewhere before " << b.wire_out << ", after " << a.wire_out;
}

TEST_F(EditorTest, JournalAndSavedFileHoldThePreserve) {
  ASSERT_EQ(result_->exit_code, 0) << result_->err;
  const json journal = json::parse(test::read_text(*dir_ + "/journal.json"));
  ASSERT_EQ(journal["edits"].size(), 1u);
  EXPECT_EQ(journal["edits"][0]["op"], "preserve");
  EXPECT_GE(journal["edits"][0]["nodes"].size(), 20u);
  Mesh mesh;
  Hierarchy h;
  std::string stored;
  read_lodh(*dir_ + "/cow-edited.lodh", mesh, h, &stored);
  EXPECT_EQ(json::parse(stored), journal);
  // Replaying the journal on the automatic order gives the saved order list.
  Hierarchy base = h;
  base.order = automatic_order(base);
  EditSession replay(mesh, std::move(base));
  replay.apply_script(stored, "journal");
  EXPECT_EQ(replay.hierarchy().order, h.order);
}

TEST(EditorErrors, BadStepNamesTheScriptAndTheStep) {
  const std::string dir = test::temp_dir();
  test::write_text(dir + "/bad.json", R"({"edits": [{"op": "view"}, {"op": "preserve", "to": {"faces": 100}}]})");
  const test::CommandResult r =
      test::run(editor_command(test::data_path("cow.obj") + " --script " + dir + "/bad.json --size 320x240"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("bad.json: edits[1]: preserve: preserve: nothing is selected"), std::string::npos) << r.err;
}

TEST(EditorErrors, MissingModelIsNamed) {
  const test::CommandResult r = test::run(editor_command("/nonexistent/cow.obj --script x.json"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/nonexistent/cow.obj"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace semisimp
