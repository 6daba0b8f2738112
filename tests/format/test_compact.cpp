// The "compact" coding (EncodeOptions::compact, docs/format.md "Compact"; written as 3.2,
// 3.0 and 3.1 still read): its range coder on its own at both probability precisions (every kind
// of value back exactly; truncated, extended and corrupt streams refused by finish()), the
// cut tracker's leaf lookup, 3.2's ring frame and kept-end context on hand-built fans, and
// whole files: a compact file decodes to exactly what the
// 2.0 streaming-ids file of the same asset decodes to, on every synthetic variety; it is
// stamped 3.2 and a newer compact minor version is refused; options it cannot honour are
// refused; half-edge hierarchies (a parent at a child's position) cost one flag per
// collapse; crafted SKEL bytes are refused cleanly.
// (Truncation, byte changes and checksums: Safety.*, which runs every layout including
// this one; prefixes: Stream.*; golden files: Golden.*.)
#include <gtest/gtest.h>

#include <cstring>

#include "../../format/src/compact.h"
#include "../../format/src/range_coder.h"
#include "lodh_file.h"
#include "semisimp/format.h"
#include "synthetic.h"

namespace semisimp::format::test {
namespace {

using detail::BitModel;
using detail::RangeDecoder;
using detail::RangeEncoder;
using detail::UintModel;

/// A deterministic sequence of mixed values: adaptive bits, integers of every length,
/// signed values, uniform values up to 2^32 − 1.
struct Values {
  std::vector<uint32_t> bits, uints, uniform_n, uniform_v;
  std::vector<int64_t> sints;
};

Values make_values() {
  Values v;
  uint64_t s = 88172645463325252ull;
  auto next = [&] {
    s ^= s << 13, s ^= s >> 7, s ^= s << 17;
    return s;
  };
  for (int i = 0; i < 3000; ++i) {
    v.bits.push_back(next() % 10 == 0 ? 1 : 0);  // skewed: the model must learn it
    const uint32_t len = uint32_t(next() % 33);
    v.uints.push_back(len == 0 ? 0 : len == 32 ? uint32_t(next()) | 0x80000000u : uint32_t(next() & ((1ull << len) - 1)) | (1u << (len - 1)));
    const int64_t mag = int64_t(next() & 0xFFFFFFFFull);
    v.sints.push_back(i % 3 == 0 ? 0 : (next() & 1) ? -mag : mag);
    const uint32_t n = i % 5 == 0 ? 1 + uint32_t(next() % 7) : i % 5 == 1 ? 0xFFFFFFFFu : 1 + uint32_t(next() >> 32);
    v.uniform_n.push_back(n);
    v.uniform_v.push_back(uint32_t(next() % n));
  }
  return v;
}

std::vector<uint8_t> encode_values(const Values& v, uint32_t prob_bits = detail::kProbBits) {
  RangeEncoder e(prob_bits);
  BitModel bit;
  UintModel u, si;
  for (size_t i = 0; i < v.bits.size(); ++i) {
    e.bit(bit, v.bits[i]);
    e.uint(u, v.uints[i]);
    e.sint(si, v.sints[i]);
    e.uniform(v.uniform_v[i], v.uniform_n[i]);
  }
  return e.finish();
}

/// Decodes what encode_values wrote; true if every value matched.
bool decode_values(const Values& v, const std::vector<uint8_t>& bytes, bool* finished,
                   uint32_t prob_bits = detail::kProbBits) {
  RangeDecoder d(bytes.data(), bytes.size(), prob_bits);
  BitModel bit;
  UintModel u, si;
  bool same = true;
  for (size_t i = 0; i < v.bits.size(); ++i) {
    same = same && d.bit(bit) == v.bits[i];
    same = same && d.uint(u) == v.uints[i];
    same = same && d.sint(si) == v.sints[i];
    same = same && d.uniform(v.uniform_n[i]) == v.uniform_v[i];
  }
  *finished = d.finish();
  return same;
}

TEST(RangeCoder, EveryValueComesBackAndTheStreamIsConsumedExactly) {
  const Values v = make_values();
  const std::vector<uint8_t> bytes = encode_values(v);
  bool finished = false;
  EXPECT_TRUE(decode_values(v, bytes, &finished));
  EXPECT_TRUE(finished);
  // The skewed bits cost well under one bit each once learnt: the coder adapts.
  RangeEncoder e;
  BitModel m;
  for (uint32_t b : v.bits) e.bit(m, b);
  EXPECT_LT(e.finish().size() * 8, v.bits.size() * 6 / 10);
}

TEST(RangeCoder, FifteenBitProbabilitiesRoundTripAndMakeCertainBitsCheaper) {
  const Values v = make_values();
  const std::vector<uint8_t> bytes = encode_values(v, detail::kProbBits31);
  bool finished = false;
  EXPECT_TRUE(decode_values(v, bytes, &finished, detail::kProbBits31));
  EXPECT_TRUE(finished);
  // Read at the other precision, the same bytes do not give the same values back.
  EXPECT_FALSE(decode_values(v, bytes, &finished, detail::kProbBits) && finished);
  for (size_t n : {size_t(0), size_t(4), bytes.size() / 2, bytes.size() - 1}) {
    const std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + long(n));
    decode_values(v, cut, &finished, detail::kProbBits31);
    EXPECT_FALSE(finished) << "truncated to " << n;
  }
  // 100,000 zeros: at 11 bits each costs at least 1/46 bit (>= 271 bytes in all); at 15
  // bits about 1/735 bit, and the stream must stay above that bound too (decoders size
  // counts with it: max_adaptive_bits_per_byte).
  for (uint32_t bits : {detail::kProbBits, detail::kProbBits31}) {
    RangeEncoder e(bits);
    BitModel m;
    const uint32_t n = 100000;
    for (uint32_t i = 0; i < n; ++i) e.bit(m, 0);
    const std::vector<uint8_t> zeros = e.finish();
    EXPECT_GE(zeros.size() * detail::max_adaptive_bits_per_byte(bits), n) << bits;
    if (bits == detail::kProbBits) EXPECT_GT(zeros.size(), 270u);
    else EXPECT_LT(zeros.size(), 40u);
    RangeDecoder d(zeros.data(), zeros.size(), bits);
    BitModel dm;
    uint32_t ones = 0;
    for (uint32_t i = 0; i < n; ++i) ones += d.bit(dm);
    EXPECT_EQ(ones, 0u);
    EXPECT_TRUE(d.finish());
  }
}

TEST(RangeCoder, TruncatedExtendedAndCorruptStreamsAreRefused) {
  const Values v = make_values();
  const std::vector<uint8_t> bytes = encode_values(v);
  bool finished = true;
  for (size_t n : {size_t(0), size_t(1), size_t(4), bytes.size() / 2, bytes.size() - 1}) {
    const std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + long(n));
    decode_values(v, cut, &finished);
    EXPECT_FALSE(finished) << "truncated to " << n;
  }
  std::vector<uint8_t> longer = bytes;
  longer.push_back(0);
  decode_values(v, longer, &finished);
  EXPECT_FALSE(finished) << "a trailing byte";
  std::vector<uint8_t> first = bytes;
  first[0] = 1;  // the coder's first byte is always 0
  decode_values(v, first, &finished);
  EXPECT_FALSE(finished);
  // A uniform value beyond its range and a bit length above 32 mark the stream bad.
  const std::vector<uint8_t> top = {0, 0xFF, 0xFF, 0xFF, 0xFF};  // code = range: beyond any value
  RangeDecoder d(top.data(), top.size());
  EXPECT_EQ(d.uniform(3), 2u);
  EXPECT_FALSE(d.finish());
  UintModel u;
  std::vector<uint8_t> ones(64, 0xFF);
  ones[0] = 0;
  RangeDecoder d2(ones.data(), ones.size());
  EXPECT_EQ(d2.uint(u), 0u);  // length 63: refused
  EXPECT_FALSE(d2.finish());
}

TEST(RangeCoder, FenwickFindsTheKthSplittableNode) {
  detail::Fenwick f(13);
  const uint32_t ones[] = {0, 3, 4, 9, 12};
  for (uint32_t i : ones) f.add(i, 1);
  for (uint32_t k = 0; k < 5; ++k) {
    EXPECT_EQ(f.find(k), ones[k]);
    EXPECT_EQ(f.prefix(ones[k]), k);
  }
  f.add(4, -1);
  EXPECT_EQ(f.find(2), 9u);
}

TEST(CutTracker, CornerLeavesAreTheNodesLeavesSharingAFaceWithTheOthers) {
  // Five cut nodes; node 0 holds leaves 5 and 7 (depth-first indices), faces
  // A (0:5, 1:1, 2:2), B (0:7, 1:1, 3:3), C (0:5, 3:3, 4:4).
  detail::CutTracker t;
  t.init(5, 3);
  for (uint32_t n = 0; n < 5; ++n) t.add_root(n);
  const uint32_t dfs[3][3] = {{5, 1, 2}, {7, 1, 3}, {5, 3, 4}}, node[3][3] = {{0, 1, 2}, {0, 1, 3}, {0, 3, 4}};
  for (uint32_t f = 0; f < 3; ++f) t.add_face(f, dfs[f], node[f]);
  std::vector<uint32_t> out;
  auto leaves = [&](uint32_t n, uint32_t o1, uint32_t o2) {
    t.corner_leaves(n, o1, o2, &out);
    return out;
  };
  EXPECT_EQ(leaves(0, 2, kNone), (std::vector<uint32_t>{5}));
  EXPECT_EQ(leaves(0, 3, kNone), (std::vector<uint32_t>{5, 7}));  // ascending, each once
  EXPECT_EQ(leaves(0, 4, 2), (std::vector<uint32_t>{5}));
  EXPECT_EQ(leaves(0, 1, 4), (std::vector<uint32_t>{5, 7}));
  EXPECT_EQ(leaves(3, 0, kNone), (std::vector<uint32_t>{3}));
  EXPECT_TRUE(leaves(0, kNone, kNone).empty());
  EXPECT_TRUE(leaves(2, 4, kNone).empty());
  // follows(n, w): a face with n's corner followed by w's (corner k + 1).
  EXPECT_TRUE(t.follows(0, 1));   // A: 0 -> 1
  EXPECT_FALSE(t.follows(1, 0));  // nowhere 1 -> 0
  EXPECT_TRUE(t.follows(3, 4));   // C: 3 -> 4
  EXPECT_TRUE(t.follows(4, 0));   // C: 4 -> 0 (the last corner is followed by the first)
  EXPECT_FALSE(t.follows(0, 4));
}

Asset without_journal(Asset a) {
  a.journal.clear();
  return a;
}

std::vector<uint8_t> encode_or_fail(const Asset& a, const EncodeOptions& o) {
  std::vector<uint8_t> out;
  const Status s = encode(a, o, &out);
  EXPECT_TRUE(s.ok()) << s.to_string();
  return out;
}

TEST(RingFrame, TheMajorAxisIsTheNormalsLargestAndItsPredictionLiesOnTheParentsPlane) {
  detail::RingFrame f;
  const int64_t zero[3] = {0, 0, 0};
  EXPECT_FALSE(detail::make_frame(zero, &f));  // no normal: the 3.1 per-axis coding
  const int64_t n[3] = {3, -7, 2};
  ASSERT_TRUE(detail::make_frame(n, &f));
  EXPECT_EQ(f.d, 1);
  EXPECT_EQ(f.t1, 2);
  EXPECT_EQ(f.t2, 0);
  // A large area vector is halved below 2^20 per component, keeping its major axis.
  const int64_t big[3] = {int64_t(3) << 40, -(int64_t(5) << 40), int64_t(1) << 30};
  ASSERT_TRUE(detail::make_frame(big, &f));
  EXPECT_EQ(f.d, 1);
  EXPECT_LT(std::abs(f.normal[1]), detail::kFrameNormalLimit);
  EXPECT_GE(std::abs(f.normal[1]), detail::kFrameNormalLimit / 2);
  EXPECT_EQ(f.normal[0] * 5, -f.normal[1] * 3);
  // The plane x + 2z = 30 through the parent (10, 10, 10): z is the major axis; a child at
  // x = 14 lies on it at z = 8 (y does not matter); x = 13 gives 8.5, rounded up to 9.
  const int64_t tilted[3] = {1, 0, 2};
  ASSERT_TRUE(detail::make_frame(tilted, &f));
  ASSERT_EQ(f.d, 2);
  const uint32_t parent[3] = {10, 10, 10};
  const int64_t on[3] = {14, 123, -1}, half[3] = {13, 0, -1};
  EXPECT_EQ(detail::frame_major_prediction(f, parent, on), 8);
  EXPECT_EQ(detail::frame_major_prediction(f, parent, half), 9);
  // The same plane with the normal reversed predicts the same points.
  const int64_t reversed[3] = {-1, 0, -2};
  ASSERT_TRUE(detail::make_frame(reversed, &f));
  EXPECT_EQ(detail::frame_major_prediction(f, parent, on), 8);
  EXPECT_EQ(detail::round_div(-7, 2), -3);  // halves round up on both signs
  EXPECT_EQ(detail::round_div(7, -2), -3);
  EXPECT_EQ(detail::round_div(-5, 3), -2);
}

TEST(RingFrame, RingSumsAndTheKeptEndContextOnAHandBuiltFan) {
  // Cut nodes 0 (a) and 1 (b) and a ring 2..5 around them, codes on the plane z = 100:
  // a at the parent's position (20, 20, 100), b at (40, 20, 100); faces counter-clockwise
  // seen from +z: a-b-2 and b-a-3 (the split's), a-4-3, a-2-4 (a's) and b-3-5, b-5-2 (b's).
  const uint32_t codes[6][3] = {{20, 20, 100}, {40, 20, 100}, {30, 40, 100}, {30, 0, 100}, {0, 10, 100}, {50, 20, 100}};
  const uint32_t faces[6][3] = {{0, 1, 2}, {1, 0, 3}, {0, 4, 3}, {0, 2, 4}, {1, 3, 5}, {1, 5, 2}};
  detail::CutTracker t;
  t.init(6, 6);
  for (uint32_t n = 0; n < 6; ++n) t.add_root(n);
  for (uint32_t f = 0; f < 6; ++f) t.add_face(f, faces[f], faces[f]);
  auto code = [&](uint32_t n) { return codes[n]; };
  const uint32_t* parent = codes[0];
  detail::RingSums a;
  const uint32_t ctx = t.kept_end_context(0, 1, code, parent, &a);
  // a's ring without b: 2, 3, 4, twice each.
  EXPECT_EQ(a.count, 6u);
  EXPECT_EQ(a.sum[0], 2 * (30 + 30 + 0));
  EXPECT_EQ(a.sum[1], 2 * (40 + 0 + 10));
  EXPECT_EQ(a.spread[0], 2 * (10u + 10u + 20u));
  EXPECT_EQ(a.spread[2], 0u);
  // Only the faces without b give the normal: (4 - a) x (3 - a) + (2 - a) x (4 - a), along +z.
  EXPECT_EQ(a.normal[0], 0);
  EXPECT_EQ(a.normal[1], 0);
  EXPECT_EQ(a.normal[2], (-20 * -20 - -10 * 10) + (10 * -10 - 20 * -20));
  // The means' L1 distances from the parent, rounded down: a's ring (20, 16.7) 3, b's
  // without a (36.7, 20) 16: a's is more than 4x nearer (0); the other way round, 6.
  EXPECT_EQ(ctx, 0u);
  EXPECT_EQ(t.kept_end_context(1, 0, code, parent, &a), 6u);
  detail::RingSums b;
  t.ring_sums(1, ~0u, code, parent, &b);  // nothing skipped: a is in b's ring
  EXPECT_EQ(b.count, 8u);
  EXPECT_EQ(b.sum[0], 30 + 20 + 20 + 30 + 30 + 50 + 50 + 30);
  EXPECT_EQ(b.normal[2], 600 + 600);  // the faces with a add nothing about a's position
  // The frame of b's fan: the plane z = 100, major axis z, every ring corner on it.
  detail::RingFrame f;
  ASSERT_TRUE(detail::make_frame(b.normal, &f));
  EXPECT_EQ(f.d, 2);
  EXPECT_EQ(t.height_bucket(1, ~0u, code, parent, f), 0u);
  const int64_t on[3] = {7, 9, 0};
  EXPECT_EQ(detail::frame_major_prediction(f, parent, on), 100);
  // Lift node 5 by 8 above the plane: b's ring mean height is 2 * 8 / 8 = 2, bucket 2.
  const uint32_t lifted[6][3] = {{20, 20, 100}, {40, 20, 100}, {30, 40, 100}, {30, 0, 100}, {0, 10, 100}, {50, 20, 108}};
  auto lifted_code = [&](uint32_t n) { return lifted[n]; };
  EXPECT_EQ(t.height_bucket(1, ~0u, lifted_code, parent, f), 2u);
}

TEST(Compact, DecodesToExactlyWhatTheStreamingIdsFileDecodesTo) {
  for (const SyntheticOptions& so : synthetic_variety()) {
    const Asset a = without_journal(make_synthetic(so));
    SCOPED_TRACE(testing::Message() << "nx " << so.nx << " ny " << so.ny << " components " << so.components << " max "
                                    << so.max_collapses << " greedy " << so.greedy_ids << " seed " << so.seed);
    for (uint32_t mantissa : {4u, 8u}) {
      EncodeOptions v2;
      v2.renumber = true;
      v2.scalar_mantissa_bits = mantissa;
      v2.first_chunk_collapses = 3;
      EncodeOptions v3 = v2;
      v3.compact = true;
      const std::vector<uint8_t> f2 = encode_or_fail(a, v2), f3 = encode_or_fail(a, v3);
      StatusOr<Asset> d2 = decode(f2.data(), f2.size()), d3 = decode(f3.data(), f3.size());
      ASSERT_TRUE(d2.ok()) << d2.status().to_string();
      ASSERT_TRUE(d3.ok()) << d3.status().to_string();
      ASSERT_EQ(first_difference(*d2, *d3), "");
      Asset r;
      ASSERT_TRUE(renumber_for_streaming(a, &r).ok());
      ASSERT_EQ(check_within_bounds(r, *d3, v3), "");
      StatusOr<FileInfo> info = read_info(f3.data(), f3.size());
      ASSERT_TRUE(info.ok());
      EXPECT_EQ(info->version_major, 3);
      EXPECT_EQ(info->version_minor, 2);
      // Writing the decoded asset again gives it back (re-saving does not drift).
      const std::vector<uint8_t> again = encode_or_fail(*d3, v3);
      StatusOr<Asset> d4 = decode(again.data(), again.size());
      ASSERT_TRUE(d4.ok()) << d4.status().to_string();
      ASSERT_EQ(first_difference(*d3, *d4), "");
    }
  }
}

TEST(Compact, ANewerCompactCodingIsRefusedByName) {
  const Asset a = without_journal(make_synthetic({.nx = 5, .ny = 4}));
  EncodeOptions o;
  o.compact = true;
  const std::vector<uint8_t> file = encode_or_fail(a, o);
  StatusOr<Asset> good = decode(file.data(), file.size());
  ASSERT_TRUE(good.ok()) << good.status().to_string();
  RawFile raw = split_file(file);
  ASSERT_EQ(raw.major, 3);
  ASSERT_EQ(raw.minor, 2);
  raw.minor = 3;
  const std::vector<uint8_t> newer = join_file(raw);
  const Status st = decode(newer.data(), newer.size()).status();
  EXPECT_EQ(st.code(), StatusCode::kUnsupportedVersion) << st.to_string();
  EXPECT_NE(st.message().find("3.3"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("newer semisimp"), std::string::npos) << st.message();
  // Stamped 3.0 or 3.1, the same bytes are read with that version's coding: they do not
  // decode to the asset.
  for (uint16_t minor : {0, 1}) {
    raw.minor = minor;
    const std::vector<uint8_t> older = join_file(raw);
    StatusOr<Asset> d = decode(older.data(), older.size());
    EXPECT_FALSE(d.ok() && first_difference(*d, *good) == "") << "3." << minor;
  }
}

TEST(Compact, RefusesWhatItCannotHold) {
  const Asset a = make_synthetic({.nx = 4, .ny = 3});
  std::vector<uint8_t> out;
  EncodeOptions o;
  o.compact = true;
  o.quantize = false;
  EXPECT_EQ(encode(without_journal(a), o, &out).code(), StatusCode::kInvalidArgument);
  o.quantize = true;
  o.layout = Layout::kFlat;
  EXPECT_EQ(encode(without_journal(a), o, &out).code(), StatusCode::kInvalidArgument);
  o.layout = Layout::kPacked;
  EXPECT_EQ(encode(a, o, &out).code(), StatusCode::kInvalidArgument) << "a journal names node ids";
  EXPECT_TRUE(encode(without_journal(a), o, &out).ok());
  // The compact flag in a 2.0 file is an unknown flag there.
  std::vector<uint8_t> f = out;
  const uint16_t two = 2;
  std::memcpy(f.data() + 8, &two, 2);
  const uint32_t crc = crc32c(f.data(), 60);
  std::memcpy(f.data() + 60, &crc, 4);
  const Status s = decode(f.data(), f.size()).status();
  EXPECT_EQ(s.code(), StatusCode::kMalformed);
  EXPECT_NE(s.message().find("unknown file flags"), std::string::npos) << s.message();
}

TEST(Compact, AParentAtAChildsPositionCostsAFlag) {
  // The same hierarchy with every interior node moved onto one child's position (what
  // BuildOptions::placement = kEndpoint builds): the compact file shrinks by far more
  // than the 2.0 file, since each such position is one adaptive flag.
  SyntheticOptions so;
  so.nx = 24;
  so.ny = 20;
  so.attributes = 0;
  so.extras = false;
  so.quadrics = false;
  Asset a = make_synthetic(so);
  // Spheres centred on their nodes in both assets, so that only the positions differ.
  auto centre_spheres = [](Asset* x) {
    Hierarchy& h = x->hierarchy;
    for (uint32_t n = 0; n < h.node_count; ++n)
      for (int k = 0; k < 3; ++k) h.spheres[4 * size_t(n) + k] = h.positions[3 * size_t(n) + k];
  };
  Asset half = a;
  Hierarchy& h = half.hierarchy;
  // Children before parents (the order list), so a parent copies its child's final position.
  for (uint32_t n : h.order) {
    const uint32_t c = h.children[2 * size_t(n) + (n % 2)];
    for (int k = 0; k < 3; ++k) h.positions[3 * size_t(n) + k] = h.positions[3 * size_t(c) + k];
  }
  centre_spheres(&a);
  centre_spheres(&half);
  ASSERT_TRUE(validate(half).ok()) << validate(half).to_string();
  EncodeOptions v2, v3;
  v2.renumber = true;
  v3.compact = true;
  const size_t full2 = encode_or_fail(a, v2).size(), half2 = encode_or_fail(half, v2).size();
  const std::vector<uint8_t> f3 = encode_or_fail(half, v3);
  const size_t full3 = encode_or_fail(a, v3).size();
  const uint32_t I = h.node_count - h.leaf_count;
  EXPECT_LT(f3.size(), full3) << "2.0: " << full2 << " -> " << half2;
  // About one position in two is gone: at least a third of the positions' bytes (10+ bits each).
  EXPECT_GT(full3 - f3.size(), size_t(I) * 10 / 8);
  StatusOr<Asset> d = decode(f3.data(), f3.size());
  ASSERT_TRUE(d.ok()) << d.status().to_string();
  Asset r;
  ASSERT_TRUE(renumber_for_streaming(half, &r).ok());
  EXPECT_EQ(check_within_bounds(r, *d, v3), "");
  // And the decoded parents sit exactly on a child.
  const Hierarchy& dh = d->hierarchy;
  for (uint32_t n = dh.leaf_count; n < dh.node_count; ++n) {
    const float* p = &dh.positions[3 * size_t(n)];
    const float* c0 = &dh.positions[3 * size_t(dh.children[2 * size_t(n)])];
    const float* c1 = &dh.positions[3 * size_t(dh.children[2 * size_t(n) + 1])];
    ASSERT_TRUE(std::memcmp(p, c0, 12) == 0 || std::memcmp(p, c1, 12) == 0) << n;
  }
}

TEST(Compact, EmptyAndLeafOnlyAssets) {
  for (uint32_t collapses : {0u, 1u}) {
    SyntheticOptions so;
    so.nx = 2;
    so.ny = 2;
    so.max_collapses = collapses;
    const Asset a = without_journal(make_synthetic(so));
    EncodeOptions o;
    o.compact = true;
    const std::vector<uint8_t> f = encode_or_fail(a, o);
    StatusOr<Asset> d = decode(f.data(), f.size());
    ASSERT_TRUE(d.ok()) << d.status().to_string();
    Asset r;
    ASSERT_TRUE(renumber_for_streaming(a, &r).ok());
    EXPECT_EQ(check_within_bounds(r, *d, o), "");
  }
  EncodeOptions o;
  o.compact = true;
  const std::vector<uint8_t> f = encode_or_fail(Asset(), o);
  EXPECT_TRUE(decode(f.data(), f.size()).ok());
}

/// Offset and size of a section's stored bytes.
bool find_section(const std::vector<uint8_t>& f, const char* type, uint64_t* at, uint64_t* size) {
  uint32_t count;
  std::memcpy(&count, f.data() + 20, 4);
  for (uint32_t i = 0; i < count; ++i) {
    const uint8_t* e = f.data() + 64 + 32 * size_t(i);
    if (std::memcmp(e, type, 4) != 0) continue;
    std::memcpy(at, e + 8, 8);
    std::memcpy(size, e + 16, 8);
    return true;
  }
  return false;
}

TEST(Compact, CorruptStreamsAreRefusedCleanlyWithChecksumsOff) {
  // Every byte of SKEL and STRM changed in turn, checksums not verified: each decode ends
  // in a valid asset or a clear error, never a crash or an invalid asset (ASan/UBSan in the
  // fuzz target cover the same code).
  const Asset a = without_journal(make_synthetic({.nx = 6, .ny = 5}));
  EncodeOptions o;
  o.compact = true;
  o.first_chunk_collapses = 2;
  const std::vector<uint8_t> f = encode_or_fail(a, o);
  DecodeOptions unchecked;
  unchecked.verify_checksums = false;
  uint32_t refused = 0, total = 0;
  for (const char* type : {"SKEL", "STRM"}) {
    uint64_t at = 0, size = 0;
    ASSERT_TRUE(find_section(f, type, &at, &size)) << type;
    for (uint64_t i = at; i < at + size; ++i)
      for (uint8_t x : {uint8_t(0x01), uint8_t(0x80), uint8_t(0xFF)}) {
        std::vector<uint8_t> g = f;
        g[size_t(i)] ^= x;
        StatusOr<Asset> d = decode(g.data(), g.size(), unchecked);
        ++total;
        if (!d.ok()) {
          ++refused;
          EXPECT_FALSE(d.status().message().empty());
        } else {
          EXPECT_TRUE(validate(*d).ok());
        }
      }
  }
  EXPECT_GT(refused, total / 2) << "most changes of coded bytes must be caught without checksums";
}

TEST(Compact, CountsBeyondWhatTheCodedBytesHoldAreRefusedBeforeAllocating) {
  const Asset a = without_journal(make_synthetic({.nx = 6, .ny = 5}));
  EncodeOptions o;
  o.compact = true;
  const std::vector<uint8_t> file = encode_or_fail(a, o);
  // INFO (8 × u32: L, N, Wm, W, F, M, mask, 0) claiming many more nodes or faces; the
  // section checksums are rewritten by join_file, so only the count checks can refuse.
  for (uint32_t field : {1u, 4u})
    for (uint32_t extra : {100000u, 10000000u, 0x7FFFFFFFu}) {
      RawFile raw = split_file(file);
      std::vector<uint8_t> info = payload(*find_section(raw, "INFO"));
      const uint64_t v = uint64_t(get_u32(info, 4 * field)) + extra;
      put_u32(info, 4 * field, uint32_t(std::min<uint64_t>(v, 0xFFFFFFFFu)));
      set_payload(*find_section(raw, "INFO"), info);
      const std::vector<uint8_t> bad = join_file(raw);
      const Status st = decode(bad.data(), bad.size()).status();
      EXPECT_FALSE(st.ok()) << field << " +" << extra;
      EXPECT_NE(st.code(), StatusCode::kOk);
    }
  // SKEL whose coded-shape length runs past the section.
  RawFile raw = split_file(file);
  std::vector<uint8_t> skel = payload(*find_section(raw, "SKEL"));
  size_t at = 0;
  get_varint(skel, &at);  // leaf roots
  get_varint(skel, &at);  // interior roots
  std::vector<uint8_t> patched(skel.begin(), skel.begin() + long(at));
  put_varint(patched, skel.size());  // more than is left
  size_t rest = at;
  get_varint(skel, &rest);
  patched.insert(patched.end(), skel.begin() + long(rest), skel.end());
  set_payload(*find_section(raw, "SKEL"), patched);
  const std::vector<uint8_t> bad = join_file(raw);
  const Status st = decode(bad.data(), bad.size()).status();
  EXPECT_EQ(st.code(), StatusCode::kMalformed) << st.to_string();
  EXPECT_NE(st.message().find("SKEL"), std::string::npos) << st.message();
}

}  // namespace
}  // namespace semisimp::format::test
