// Round trips: exact layouts reproduce the asset bit for bit; the quantized layout keeps
// every id and every unquantized value exactly and each quantized value within the bound
// docs/format.md states (bounds conservative where they must be: errors, spheres, cones).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "semisimp/format.h"
#include "synthetic.h"

namespace semisimp::format::test {
namespace {

std::vector<uint8_t> encode_or_die(const Asset& a, const EncodeOptions& o) {
  std::vector<uint8_t> bytes;
  Status s = encode(a, o, &bytes);
  EXPECT_TRUE(s.ok()) << s.to_string();
  return bytes;
}

Asset decode_or_die(const std::vector<uint8_t>& bytes) {
  StatusOr<Asset> d = decode(bytes.data(), bytes.size());
  EXPECT_TRUE(d.ok()) << d.status().to_string();
  return d.ok() ? std::move(d).value() : Asset();
}

EncodeOptions packed(bool quantize) {
  EncodeOptions o;
  o.layout = Layout::kPacked;
  o.quantize = quantize;
  return o;
}
EncodeOptions flat() {
  EncodeOptions o;
  o.layout = Layout::kFlat;
  return o;
}

TEST(RoundTrip, SyntheticAssetsAreValid) {
  for (const SyntheticOptions& so : synthetic_variety()) {
    Status s = validate(make_synthetic(so));
    EXPECT_TRUE(s.ok()) << s.to_string();
  }
}

TEST(RoundTrip, FlatIsBitExact) {
  for (const SyntheticOptions& so : synthetic_variety()) {
    const Asset a = make_synthetic(so);
    const Asset d = decode_or_die(encode_or_die(a, flat()));
    EXPECT_EQ(first_difference(a, d), "");
  }
}

TEST(RoundTrip, PackedExactIsBitExact) {
  for (const SyntheticOptions& so : synthetic_variety()) {
    const Asset a = make_synthetic(so);
    EncodeOptions o = packed(false);
    o.first_chunk_collapses = 3;  // many chunks
    const Asset d = decode_or_die(encode_or_die(a, o));
    EXPECT_EQ(first_difference(a, d), "");
  }
}

TEST(RoundTrip, EmptyAssetInEveryLayout) {
  Asset a;
  for (const EncodeOptions& o : {flat(), packed(false), packed(true)}) {
    const Asset d = decode_or_die(encode_or_die(a, o));
    EXPECT_EQ(first_difference(a, d), "");
    EXPECT_EQ(d.hierarchy.node_count, 0u);
  }
}

TEST(RoundTrip, SpecialFloatBitsSurviveExactLayouts) {
  Asset a = make_synthetic({});
  a.hierarchy.qslim_error[a.hierarchy.leaf_count] = -0.0f;
  a.mesh.wedges.uv0[0] = 1e-40f;  // denormal
  a.hierarchy.interior_wedges.colors[1] = -3.0e38f;
  for (const EncodeOptions& o : {flat(), packed(false)}) {
    const Asset d = decode_or_die(encode_or_die(a, o));
    EXPECT_EQ(first_difference(a, d), "");
  }
}

TEST(RoundTrip, EncodingIsDeterministic) {
  const Asset a = make_synthetic({});
  for (const EncodeOptions& o : {flat(), packed(false), packed(true)}) EXPECT_EQ(encode_or_die(a, o), encode_or_die(a, o));
}

// ---- quantized bounds (check_within_bounds in synthetic.cpp) ------------------------------

TEST(RoundTrip, QuantizedStaysWithinStatedBounds) {
  for (const SyntheticOptions& so : synthetic_variety()) {
    const Asset a = make_synthetic(so);
    EncodeOptions o = packed(true);
    o.first_chunk_collapses = 4;
    const Asset d = decode_or_die(encode_or_die(a, o));
    EXPECT_EQ(check_within_bounds(a, d, o), "");
  }
}

TEST(RoundTrip, BoundCheckerCatchesViolations) {
  // The checker itself must be able to fail, or the tests above prove nothing.
  const Asset a = make_synthetic({});
  const EncodeOptions o = packed(true);
  const Asset d = decode_or_die(encode_or_die(a, o));
  ASSERT_EQ(check_within_bounds(a, d, o), "");
  const uint32_t n = a.hierarchy.order.back();
  Asset t = d;
  t.hierarchy.spheres[4 * n + 3] = a.hierarchy.spheres[4 * n + 3] * 0.999f;
  EXPECT_NE(check_within_bounds(a, t, o).find("sphere radius"), std::string::npos);
  t = d;
  t.hierarchy.error_bound[n] = a.hierarchy.error_bound[n] * 0.999f;
  EXPECT_NE(check_within_bounds(a, t, o).find("error bound"), std::string::npos);
  t = d;
  t.hierarchy.cones[4 * n + 3] = std::min(1.0f, a.hierarchy.cones[4 * n + 3] + 0.01f);
  EXPECT_NE(check_within_bounds(a, t, o).find("cone"), std::string::npos);
  t = d;
  t.hierarchy.positions[3 * n] += 0.01f;
  EXPECT_NE(check_within_bounds(a, t, o).find("position"), std::string::npos);
  t = d;
  t.mesh.wedges.normals[0] = -t.mesh.wedges.normals[0] + 0.1f;
  EXPECT_NE(check_within_bounds(a, t, o).find("normal"), std::string::npos);
  t = d;
  t.mesh.wedges.uv0[1] += 0.01f;
  EXPECT_NE(check_within_bounds(a, t, o).find("uv0"), std::string::npos);
  t = d;
  t.mesh.corners[0] = t.mesh.corners[1];
  EXPECT_NE(check_within_bounds(a, t, o).find("exact part"), std::string::npos);
}

TEST(RoundTrip, QuantizedBoundsHoldAtOtherBitDepths) {
  const Asset a = make_synthetic({.nx = 12, .ny = 10, .shuffle_order = true});
  for (uint32_t bits : {8u, 11u, 20u, 24u}) {
    EncodeOptions o = packed(true);
    o.position_bits = bits;
    o.uv_bits = std::max(8u, bits);
    o.normal_bits = std::min(16u, std::max(6u, bits - 2));
    o.cone_bits = std::min(16u, std::max(6u, bits - 4));
    o.scalar_mantissa_bits = std::min(23u, std::max(4u, bits - 6));
    const Asset d = decode_or_die(encode_or_die(a, o));
    EXPECT_EQ(check_within_bounds(a, d, o), "");
  }
}

TEST(RoundTrip, QuantizedDecodeKeepsErrorBoundsMonotone) {
  const Asset a = make_synthetic({.nx = 16, .ny = 16});
  EncodeOptions o = packed(true);
  o.scalar_mantissa_bits = 4;  // coarse rounding: monotone only because it rounds up
  const Asset d = decode_or_die(encode_or_die(a, o));
  EXPECT_TRUE(validate(d).ok());
  const Hierarchy& h = d.hierarchy;
  for (uint32_t n = h.leaf_count; n < h.node_count; ++n)
    for (int k = 0; k < 2; ++k) EXPECT_GE(h.error_bound[n], h.error_bound[h.children[2 * n + k]]);
}

double angle(const float* a, const float* b) { return vector_angle(a, b); }

TEST(RoundTrip, OctahedralNormalErrorBound) {
  // The bound docs/format.md states for normals: 1.5 × 2/(2^bits − 1) radians.
  uint64_t x = 12345;
  for (uint32_t bits : {6u, 8u, 12u, 16u}) {
    Asset a;
    a.mesh.attributes = kAttrNormal;
    a.mesh.materials.resize(1);
    const uint32_t count = 4000;
    for (uint32_t v = 0; v < count; ++v) {
      float n[3];
      double len = 0;
      do {
        for (float& c : n) {
          x = x * 6364136223846793005ull + 1442695040888963407ull;
          c = float(double(x >> 11) / double(1ull << 53) * 2 - 1);
        }
        len = std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]);
      } while (len < 0.1 || len > 1);
      for (float& c : n) c = float(c / len);
      a.mesh.positions.insert(a.mesh.positions.end(), {float(v), 0, 0});
      a.mesh.wedge_vertex.push_back(v);
      a.mesh.wedges.normals.insert(a.mesh.wedges.normals.end(), n, n + 3);
      a.hierarchy.children.insert(a.hierarchy.children.end(), {kNone, kNone});
      a.hierarchy.parent.push_back(kNone);
      a.hierarchy.positions.insert(a.hierarchy.positions.end(), {float(v), 0, 0});
      a.hierarchy.error_bound.push_back(0);
      a.hierarchy.qslim_error.push_back(0);
      a.hierarchy.spheres.insert(a.hierarchy.spheres.end(), {float(v), 0, 0, 0});
      a.hierarchy.cones.insert(a.hierarchy.cones.end(), {n[0], n[1], n[2], 0.5f});
      a.hierarchy.wedge_node.push_back(v);
      a.hierarchy.wedge_parent.push_back(kNone);
    }
    a.hierarchy.leaf_count = a.hierarchy.node_count = count;
    EncodeOptions o = packed(true);
    o.normal_bits = bits;
    o.cone_bits = bits;
    const Asset d = decode_or_die(encode_or_die(a, o));
    double worst = 0;
    for (uint32_t v = 0; v < count; ++v) worst = std::max(worst, angle(&a.mesh.wedges.normals[3 * v], &d.mesh.wedges.normals[3 * v]));
    EXPECT_LE(worst, 1.5 * 2.0 / double((1u << bits) - 1)) << bits << " bits";
    EXPECT_EQ(check_within_bounds(a, d, o), "");
  }
}

// ---- encode refuses what validate refuses --------------------------------------------

TEST(Encode, RefusesInvalidAssetsAndOptions) {
  const Asset good = make_synthetic({});
  std::vector<uint8_t> out;
  Asset bad = good;
  bad.hierarchy.children[2 * bad.hierarchy.leaf_count] = 100000;
  Status s = encode(bad, {}, &out);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("out of range"), std::string::npos) << s.message();

  EncodeOptions o;
  o.position_bits = 30;
  EXPECT_EQ(encode(good, o, &out).code(), StatusCode::kInvalidArgument);
  o = {};
  o.zstd_level = 0;
  EXPECT_EQ(encode(good, o, &out).code(), StatusCode::kInvalidArgument);
  o = {};
  o.first_chunk_collapses = 0;
  EXPECT_EQ(encode(good, o, &out).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(encode(good, {}, nullptr).code(), StatusCode::kInvalidArgument);
}

// ---- validate ------------------------------------------------------------------------

struct Breakage {
  const char* name;
  void (*apply)(Asset&);
  const char* expect_in_message;
};

TEST(Validate, NamesEachViolation) {
  const Asset good = make_synthetic({});
  const uint32_t L = good.hierarchy.leaf_count;
  ASSERT_TRUE(validate(good).ok());
  const Breakage cases[] = {
      {"child out of range", [](Asset& a) { a.hierarchy.children[2 * a.hierarchy.leaf_count + 1] = a.hierarchy.node_count; }, "out of range"},
      {"self child", [](Asset& a) { a.hierarchy.children[2 * a.hierarchy.leaf_count] = a.hierarchy.leaf_count; }, "own child"},
      {"cycle", [](Asset& a) {
         // Root r adopts its own child's child slot: r -> c -> r.
         Hierarchy& h = a.hierarchy;
         const uint32_t r = h.order.back(), c = h.children[2 * r];
         h.children[2 * c] = r;
       }, "cycle"},
      {"two parents", [](Asset& a) { Hierarchy& h = a.hierarchy; h.children[2 * h.order[1]] = h.children[2 * h.order[0]]; }, "child of both"},
      {"leaf with children", [](Asset& a) { a.hierarchy.children[0] = 1; }, "leaf 0 has children"},
      {"order repeats", [](Asset& a) { a.hierarchy.order[1] = a.hierarchy.order[0]; }, "repeats"},
      {"order violation", [](Asset& a) { std::swap(a.hierarchy.order.front(), a.hierarchy.order.back()); }, "children must come first"},
      {"order has a leaf", [](Asset& a) { a.hierarchy.order[0] = 0; }, "not an interior node"},
      {"parent mismatch", [](Asset& a) { a.hierarchy.parent[0] = kNone; }, "parent of node 0"},
      {"wedge parent of wrong node", [](Asset& a) {
         Hierarchy& h = a.hierarchy;
         h.wedge_parent[0] = uint32_t(h.wedge_node.size() - 1);
       }, "expected a wedge of node"},
      {"corner not a mesh wedge", [](Asset& a) { a.mesh.corners[4] = a.mesh.wedge_count(); }, "expected a mesh wedge"},
      {"face dies at a leaf", [](Asset& a) { a.hierarchy.face_death[2] = 0; }, "dies at node 0"},
      {"material out of range", [](Asset& a) { a.mesh.face_material[0] = 2; }, "material 2"},
      {"NaN position", [](Asset& a) { a.hierarchy.positions[3 * a.hierarchy.leaf_count] = NAN; }, "not finite"},
      {"leaf position differs", [](Asset& a) { a.hierarchy.positions[4] += 1; }, "differs from the mesh vertex"},
      {"negative radius", [](Asset& a) { a.hierarchy.spheres[4 * a.hierarchy.leaf_count + 3] = -1; }, "radius"},
      {"cone cosine > 1", [](Asset& a) { a.hierarchy.cones[3] = 1.5f; }, "cone cosine"},
      {"error not monotone", [](Asset& a) { a.hierarchy.error_bound[a.hierarchy.order[0]] = 0; a.hierarchy.error_bound[0] = 1; }, "not monotone"},
      {"negative error", [](Asset& a) { a.hierarchy.error_bound[0] = -1; }, ">= 0"},
      {"attribute size", [](Asset& a) { a.mesh.wedges.uv0.pop_back(); }, "uv0"},
      {"mask bit without data", [](Asset& a) { a.mesh.attributes |= 64; }, "unknown bits"},
      {"bad UTF-8 journal", [](Asset& a) { a.journal = "{\"x\":\"\xC3\x28\"}"; }, "UTF-8"},
      {"partition face id", [](Asset& a) { a.partitions[0].ids.push_back(a.mesh.face_count()); }, "partition 0"},
      {"partition node id", [](Asset& a) { a.partitions[1].ids.push_back(a.hierarchy.node_count); }, "partition 1"},
      {"texcoord 2", [](Asset& a) { a.mesh.materials[0].texture_texcoord = 2; }, "texcoord"},
      {"quadric size", [](Asset& a) { a.hierarchy.quadrics.pop_back(); }, "quadrics"},
      {"leaf count", [](Asset& a) { a.hierarchy.leaf_count += 1; }, "leaf_count"},
  };
  (void)L;
  for (const Breakage& b : cases) {
    Asset a = good;
    b.apply(a);
    Status s = validate(a);
    EXPECT_EQ(s.code(), StatusCode::kInvalidData) << b.name << ": " << s.to_string();
    EXPECT_NE(s.message().find(b.expect_in_message), std::string::npos) << b.name << ": " << s.message();
  }
}

// Writing a decoded quantized file again (what re-saving a .lodh does) must give back the
// same values bit for bit: the grids are recognised (their top moved by float rounding),
// sphere radii are not grown again when their centres are already on the grid, and cones
// already on the code grid are not widened again. Also for a box far from the origin,
// where the grid step is close to the float spacing.
TEST(RoundTrip, RequantizingADecodedFileGivesItBack) {
  for (float offset : {0.0f, 1000.0f})
    for (const SyntheticOptions& so : synthetic_variety()) {
      Asset a = make_synthetic(so);
      a.journal.clear();  // renumbering refuses journals
      Hierarchy& h = a.hierarchy;
      for (float& v : a.mesh.positions) v += offset;
      for (float& v : h.positions) v += offset;
      for (size_t i = 0; i < h.spheres.size(); ++i)
        if (i % 4 != 3) h.spheres[i] += offset;
      // Axes and normals next to the octahedron's fold edges (z < 0, a tiny negative
      // component): their codes decode to a signed zero there, and the same point has a
      // mirror code that decodes an ulp away, as builders' cones of flat regions do.
      const float folds[6][3] = {{-0.8f, -1e-6f, -0.6f}, {-0.8f, 1e-6f, -0.6f}, {0.6f, -1e-6f, -0.8f},
                                 {-1e-6f, 0.6f, -0.8f}, {1e-6f, -0.8f, -0.6f}, {-1e-6f, -1e-6f, -1.0f}};
      for (uint32_t i = 0; i < 6 && i < h.node_count; ++i) std::memcpy(&h.cones[4 * size_t(i)], folds[i], 12);
      if (!a.mesh.wedges.normals.empty())
        for (uint32_t i = 0; i < 6 && i < a.mesh.wedge_count(); ++i) std::memcpy(&a.mesh.wedges.normals[3 * size_t(i)], folds[i], 12);
      for (uint32_t bits : {8u, 12u, 16u, 24u})
        for (bool renumber : {false, true}) {
          SCOPED_TRACE(testing::Message() << "bits " << bits << (renumber ? " renumbered" : "") << " offset " << offset);
          EncodeOptions o = packed(true);
          o.position_bits = o.uv_bits = bits;
          o.renumber = renumber;
          const Asset once = decode_or_die(encode_or_die(a, o));
          if (!renumber) {
            ASSERT_EQ(check_within_bounds(a, once, o), "");
          }
          const Asset twice = decode_or_die(encode_or_die(once, o));
          ASSERT_EQ(first_difference(once, twice), "");
        }
    }
}

TEST(Validate, AcceptsUserPartitionKindsUnchecked) {
  Asset a = make_synthetic({});
  a.partitions.push_back({"anything", 42, {0xFFFFFFF0u}});
  EXPECT_TRUE(validate(a).ok());
}

}  // namespace
}  // namespace semisimp::format::test
