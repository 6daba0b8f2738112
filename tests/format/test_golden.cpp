// Golden files of format versions 1.0, 2.0, 3.0, 3.1 and 3.2 (tests/format/golden). Every
// later version must keep decoding them to the same assets: they are never regenerated once
// released; a new version adds its own files beside them (2.0: the streaming-ids files,
// v2.0_*; 3.0: the compact files, v3.0_*; 3.1: the second compact coding, v3.1_*; 3.2: the
// third, positions in the ring's frame, v3.2_*). The writer of a version replaced by a
// newer one is gone (the 3.0 and 3.1 compact codings), so its files only get checked, never
// written again.
//
// They were written by this test with (it writes those missing, then checks them all)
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
  uint16_t major = 1;  ///< the version the writer stamps on it
  uint16_t minor = 0;
  bool writable = true;  ///< false: written by a coding this build no longer writes (3.0, 3.1 compact)
};

/// The asset a golden file holds: the synthetic one, renumbered (and without its journal,
/// which renumbering refuses) for the 2.0 streaming-ids files — so, like make_synthetic,
/// renumber_for_streaming is frozen once 2.0 is released.
Asset golden_asset(const Golden& g) {
  Asset a = make_synthetic(g.asset);
  if (!g.options.renumber) return a;
  a.journal.clear();
  Asset r;
  EXPECT_TRUE(renumber_for_streaming(a, &r).ok());
  return r;
}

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
  EncodeOptions streaming = quantized, streaming_exact = exact;
  streaming.renumber = streaming_exact.renumber = true;
  EncodeOptions compact = streaming;
  compact.compact = true;
  return {{"v1.0_packed_quantized.lodh", full, quantized},
          {"v1.0_packed_exact.lodh", full, exact},
          {"v1.0_flat.lodh", full, flat},
          {"v1.0_partial_quantized.lodh", partial, quantized},
          {"v2.0_streaming_ids_quantized.lodh", full, streaming, 2},
          {"v2.0_streaming_ids_exact.lodh", full, streaming_exact, 2},
          {"v2.0_partial_streaming_ids_quantized.lodh", partial, streaming, 2},
          {"v3.0_compact.lodh", full, compact, 3, 0, false},
          {"v3.0_partial_compact.lodh", partial, compact, 3, 0, false},
          {"v3.1_compact.lodh", full, compact, 3, 1, false},
          {"v3.1_partial_compact.lodh", partial, compact, 3, 1, false},
          {"v3.2_compact.lodh", full, compact, 3, 2},
          {"v3.2_partial_compact.lodh", partial, compact, 3, 2}};
}

std::string golden_path(const char* name) { return std::string(SEMISIMP_SOURCE_DIR) + "/tests/format/golden/" + name; }

/// Writes the golden files that do not exist yet (a released one is never rewritten).
void regenerate_if_asked() {
  if (!std::getenv("SEMISIMP_REGENERATE_GOLDEN")) return;
  for (const Golden& g : goldens()) {
    if (!g.writable || std::filesystem::exists(golden_path(g.file))) continue;
    std::vector<uint8_t> bytes;
    Asset a = make_synthetic(g.asset);
    if (g.options.renumber) a.journal.clear();
    ASSERT_TRUE(encode(a, g.options, &bytes).ok());
    write_bytes(golden_path(g.file), bytes);
  }
}

TEST(Golden, FilesOfEveryVersionDecodeToTheirAssets) {
  regenerate_if_asked();
  for (const Golden& g : goldens()) {
    SCOPED_TRACE(g.file);
    const std::vector<uint8_t> bytes = read_bytes(golden_path(g.file));
    StatusOr<FileInfo> info = read_info(bytes.data(), bytes.size());
    ASSERT_TRUE(info.ok()) << info.status().to_string();
    EXPECT_EQ(info->version_major, g.major);
    EXPECT_EQ(info->version_minor, g.minor);
    StatusOr<Asset> d = decode(bytes.data(), bytes.size());
    ASSERT_TRUE(d.ok()) << d.status().to_string();
    const Asset expected = golden_asset(g);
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
