// Golden files of format version 1.0 (tests/format/golden). Every later version must keep
// decoding them to the same assets: they are never regenerated once released; a new
// version adds its own files beside them.
//
// They were written by this test with (it rewrites them, then checks them)
//   SEMISIMP_REGENERATE_GOLDEN=1 build/tests/semisimp_format_tests --gtest_filter='Golden.*'
// from make_synthetic() — so the synthetic generator's existing options and defaults are
// frozen too (add options; never change what existing ones produce).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "lodh_file.h"
#include "semisimp/format.h"
#include "synthetic.h"

namespace semisimp::format::test {
namespace {

struct Golden {
  const char* file;
  SyntheticOptions asset;
  EncodeOptions options;
};

std::vector<Golden> goldens() {
  SyntheticOptions full;
  full.nx = 6;
  full.ny = 5;
  full.components = 2;
  full.shuffle_order = true;
  SyntheticOptions partial;
  partial.nx = 7;
  partial.ny = 4;
  partial.max_collapses = 12;
  partial.greedy_ids = true;
  partial.quadrics = false;
  partial.attributes = kAttrNormal | kAttrUV0;
  EncodeOptions quantized;
  quantized.first_chunk_collapses = 2;
  EncodeOptions exact = quantized;
  exact.quantize = false;
  EncodeOptions flat;
  flat.layout = Layout::kFlat;
  return {{"v1.0_packed_quantized.lodh", full, quantized},
          {"v1.0_packed_exact.lodh", full, exact},
          {"v1.0_flat.lodh", full, flat},
          {"v1.0_partial_quantized.lodh", partial, quantized}};
}

std::string golden_path(const char* name) { return std::string(SEMISIMP_SOURCE_DIR) + "/tests/format/golden/" + name; }

void regenerate_if_asked() {
  if (!std::getenv("SEMISIMP_REGENERATE_GOLDEN")) return;
  for (const Golden& g : goldens()) {
    std::vector<uint8_t> bytes;
    ASSERT_TRUE(encode(make_synthetic(g.asset), g.options, &bytes).ok());
    write_bytes(golden_path(g.file), bytes);
  }
}

TEST(Golden, Version1FilesDecodeToTheirAssets) {
  regenerate_if_asked();
  for (const Golden& g : goldens()) {
    SCOPED_TRACE(g.file);
    const std::vector<uint8_t> bytes = read_bytes(golden_path(g.file));
    StatusOr<FileInfo> info = read_info(bytes.data(), bytes.size());
    ASSERT_TRUE(info.ok()) << info.status().to_string();
    EXPECT_EQ(info->version_major, 1);
    EXPECT_EQ(info->version_minor, 0);
    StatusOr<Asset> d = decode(bytes.data(), bytes.size());
    ASSERT_TRUE(d.ok()) << d.status().to_string();
    const Asset expected = make_synthetic(g.asset);
    if (g.options.layout == Layout::kPacked && g.options.quantize) {
      EXPECT_EQ(check_within_bounds(expected, *d, g.options), "");
    } else {
      EXPECT_EQ(first_difference(expected, *d), "");
    }
    if (g.options.layout == Layout::kFlat) {
      StatusOr<View> v = View::open(bytes.data(), bytes.size());
      EXPECT_TRUE(v.ok()) << v.status().to_string();
    } else {
      StatusOr<Prefix> p = decode_prefix(bytes.data(), bytes.size() / 2);
      EXPECT_TRUE(p.ok() || p.status().code() == StatusCode::kTruncated) << p.status().to_string();
    }
  }
}

TEST(Golden, QuantizedAndExactGoldensAgree) {
  // The exact packed file and the flat file hold the same bits; the quantized one is within
  // bounds of them. This holds even if make_synthetic ever had to change.
  const std::vector<uint8_t> flat = read_bytes(golden_path("v1.0_flat.lodh"));
  const std::vector<uint8_t> exact = read_bytes(golden_path("v1.0_packed_exact.lodh"));
  const std::vector<uint8_t> quant = read_bytes(golden_path("v1.0_packed_quantized.lodh"));
  const Asset f = *decode(flat.data(), flat.size());
  EXPECT_EQ(first_difference(f, *decode(exact.data(), exact.size())), "");
  EXPECT_EQ(check_within_bounds(f, *decode(quant.data(), quant.size()), goldens()[0].options), "");
}

}  // namespace
}  // namespace semisimp::format::test
