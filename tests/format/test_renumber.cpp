// Streaming renumbering (EncodeOptions::renumber, renumber_for_streaming) and the 2.0
// "streaming ids" packed coding it enables: the renumbering is a permutation of the same
// asset and a fixed point; files written with it decode to exactly the renumbered asset
// (within the quantization bounds when quantized), stream like any packed file, are
// stamped 2.0 (other files stay 1.0); and a crafted 2.0 SKEL — bad root counts, splits of
// nodes not introduced yet or split twice, bad shapes, too many or too few nodes — is
// refused with a clear error. Truncation, byte flips and counts for this layout are in
// test_safety.cpp (its layouts() include it).
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>

#include "lodh_file.h"
#include "semisimp/format.h"
#include "synthetic.h"

namespace semisimp::format::test {
namespace {

Asset synthetic_without_journal(const SyntheticOptions& so) {
  Asset a = make_synthetic(so);
  a.journal.clear();
  return a;
}

Asset renumbered(const Asset& a, Renumbering* map = nullptr) {
  Asset r;
  Status s = renumber_for_streaming(a, &r, map);
  EXPECT_TRUE(s.ok()) << s.to_string();
  return r;
}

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

EncodeOptions renumbering(bool quantize, Layout layout = Layout::kPacked) {
  EncodeOptions o;
  o.layout = layout;
  o.quantize = quantize;
  o.renumber = true;
  o.first_chunk_collapses = 3;
  return o;
}

TEST(Renumber, IsAPermutationOfTheSameAsset) {
  for (const SyntheticOptions& so : synthetic_variety()) {
    const Asset a = synthetic_without_journal(so);
    Renumbering map;
    const Asset r = renumbered(a, &map);
    ASSERT_TRUE(validate(r).ok()) << validate(r).to_string();
    const Hierarchy &h = a.hierarchy, &g = r.hierarchy;
    ASSERT_EQ(map.node.size(), h.node_count);
    ASSERT_EQ(map.wedge.size(), h.wedge_count());
    ASSERT_EQ(map.face.size(), a.mesh.face_count());
    for (const std::vector<uint32_t>* m : {&map.node, &map.wedge, &map.face}) {
      std::vector<uint32_t> sorted = *m;
      std::sort(sorted.begin(), sorted.end());
      for (uint32_t i = 0; i < sorted.size(); ++i) ASSERT_EQ(sorted[i], i);
    }
    auto node = [&](uint32_t n) { return n == kNone ? kNone : map.node[n]; };
    for (uint32_t n = 0; n < h.node_count; ++n) {
      ASSERT_EQ(n < h.leaf_count, map.node[n] < h.leaf_count);
      for (int k = 0; k < 3; ++k) ASSERT_EQ(g.positions[3 * map.node[n] + k], h.positions[3 * n + k]);
      ASSERT_EQ(g.error_bound[map.node[n]], h.error_bound[n]);
      ASSERT_EQ(g.children[2 * map.node[n]], node(h.children[2 * n]));
      ASSERT_EQ(g.children[2 * map.node[n] + 1], node(h.children[2 * n + 1]));
      if (!h.quadrics.empty()) {
        ASSERT_EQ(g.quadrics[10 * map.node[n] + 9], h.quadrics[10 * n + 9]);
      }
    }
    for (uint32_t i = 0; i < h.order.size(); ++i) ASSERT_EQ(g.order[i], map.node[h.order[i]]);
    for (uint32_t w = 0; w < h.wedge_count(); ++w) {
      ASSERT_EQ(g.wedge_node[map.wedge[w]], map.node[h.wedge_node[w]]);
      if (!a.mesh.wedges.uv1.empty() && w < a.mesh.wedge_count()) {
        ASSERT_EQ(r.mesh.wedges.uv1[2 * map.wedge[w] + 1], a.mesh.wedges.uv1[2 * w + 1]);
      }
    }
    for (uint32_t f = 0; f < a.mesh.face_count(); ++f) {
      ASSERT_LT(map.face_rotation[f], 3);
      for (int k = 0; k < 3; ++k)
        ASSERT_EQ(r.mesh.corners[3 * map.face[f] + k], map.wedge[a.mesh.corners[3 * f + (k + map.face_rotation[f]) % 3]]);
      ASSERT_EQ(r.mesh.face_material[map.face[f]], a.mesh.face_material[f]);
      ASSERT_EQ(g.face_death[map.face[f]], node(h.face_death[f]));
    }
    for (size_t p = 0; p < a.partitions.size(); ++p)
      for (size_t i = 0; i < a.partitions[p].ids.size(); ++i) {
        const uint32_t id = a.partitions[p].ids[i];
        const uint32_t expected = a.partitions[p].kind == kPartitionFaces ? map.face[id]
                                  : a.partitions[p].kind == kPartitionNodes ? map.node[id]
                                                                            : id;
        ASSERT_EQ(r.partitions[p].ids[i], expected);
      }
    // A fixed point: what the decoder rebuilds from a 2.0 file is this same numbering.
    EXPECT_EQ(first_difference(r, renumbered(r)), "");
  }
}

/// "" if every interior node's children have smaller ids, the order list is L, L+1, ...,
/// and every wedge's parent has a greater id: what the runtime's single-pass sweeps need.
std::string children_first_problem(const Asset& a) {
  const Hierarchy& h = a.hierarchy;
  const uint32_t L = h.leaf_count;
  for (uint32_t n = L; n < h.node_count; ++n)
    for (int k = 0; k < 2; ++k)
      if (h.children[2 * size_t(n) + size_t(k)] >= n) return "node " + std::to_string(n) + " has a child with a greater id";
  for (uint32_t i = 0; i < h.order.size(); ++i)
    if (h.order[i] != L + i) return "order entry " + std::to_string(i) + " is not L + " + std::to_string(i);
  for (uint32_t w = 0; w < h.wedge_count(); ++w)
    if (h.wedge_parent[w] != kNone && h.wedge_parent[w] <= w) return "wedge " + std::to_string(w) + " has a smaller parent id";
  for (uint32_t w = 1; w < h.wedge_count(); ++w)
    if (h.wedge_node[w] < h.wedge_node[w - 1]) return "wedge " + std::to_string(w) + " is not sorted by node";
  return "";
}

TEST(Renumber, IdsAreChildrenFirstInTheAssetAndInDecodedFiles) {
  for (const SyntheticOptions& so : synthetic_variety()) {
    const Asset a = synthetic_without_journal(so);
    const Asset r = renumbered(a);
    EXPECT_EQ(children_first_problem(r), "");
    for (bool quantize : {true, false}) {
      const std::vector<uint8_t> file = encode_or_die(a, renumbering(quantize));
      const Asset d = decode_or_die(file);
      EXPECT_EQ(children_first_problem(d), "");
      if (!quantize) {
        EXPECT_EQ(first_difference(r, d), "");
      }
      // Writing the caller's (children-first) numbering again gives the same file content.
      EXPECT_EQ(first_difference(d, decode_or_die(encode_or_die(d, renumbering(quantize)))), "");
      // Every prefix has the complete id structure in the same numbering.
      StatusOr<Prefix> p = decode_prefix(file.data(), file.size() * 3 / 4);
      if (p.ok()) {
        EXPECT_EQ(p->asset.hierarchy.children, d.hierarchy.children);
        EXPECT_EQ(p->asset.hierarchy.wedge_parent, d.hierarchy.wedge_parent);
      }
    }
  }
}

TEST(Renumber, RefusesAJournalAndInvalidAssets) {
  const Asset a = make_synthetic({});
  ASSERT_FALSE(a.journal.empty());
  Asset r;
  Status s = renumber_for_streaming(a, &r);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("journal"), std::string::npos) << s.message();
  std::vector<uint8_t> bytes;
  EXPECT_EQ(encode(a, renumbering(true), &bytes).code(), StatusCode::kInvalidArgument);
  Asset bad = synthetic_without_journal({});
  bad.hierarchy.children[2 * bad.hierarchy.leaf_count] = kNone;
  EXPECT_EQ(renumber_for_streaming(bad, &r).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(renumber_for_streaming(a, nullptr).code(), StatusCode::kInvalidArgument);
}

TEST(Renumber, PackedExactFilesDecodeToTheRenumberedAssetBitForBit) {
  for (const SyntheticOptions& so : synthetic_variety()) {
    const Asset a = synthetic_without_journal(so);
    const std::vector<uint8_t> file = encode_or_die(a, renumbering(false));
    EXPECT_EQ(first_difference(renumbered(a), decode_or_die(file)), "");
    StatusOr<FileInfo> info = read_info(file.data(), file.size());
    ASSERT_TRUE(info.ok());
    EXPECT_EQ(info->version_major, 2);
    EXPECT_EQ(info->version_minor, 0);
  }
}

TEST(Renumber, QuantizedFilesStayWithinTheStatedBounds) {
  for (const SyntheticOptions& so : synthetic_variety()) {
    const Asset a = synthetic_without_journal(so);
    const EncodeOptions o = renumbering(true);
    EXPECT_EQ(check_within_bounds(renumbered(a), decode_or_die(encode_or_die(a, o)), o), "");
  }
}

TEST(Renumber, FlatFilesAreRenumberedAndStayVersion1) {
  const Asset a = synthetic_without_journal({});
  const std::vector<uint8_t> file = encode_or_die(a, renumbering(false, Layout::kFlat));
  EXPECT_EQ(first_difference(renumbered(a), decode_or_die(file)), "");
  EXPECT_EQ(read_info(file.data(), file.size())->version_major, 1);
  // And files that do not renumber are 1.0, readable by a 1.0 reader.
  const std::vector<uint8_t> plain = encode_or_die(a, EncodeOptions{});
  EXPECT_EQ(read_info(plain.data(), plain.size())->version_major, 1);
}

TEST(Renumber, StreamingIdsAreSmallerAndStreamTheSameCuts) {
  SyntheticOptions so;
  so.nx = 12;
  so.ny = 10;
  so.greedy_ids = true;
  const Asset a = synthetic_without_journal(so);
  EncodeOptions plain;
  plain.first_chunk_collapses = 2;
  EncodeOptions o = plain;
  o.renumber = true;
  const std::vector<uint8_t> file = encode_or_die(a, o);
  EXPECT_LT(file.size(), encode_or_die(a, plain).size());
  const Asset full = decode_or_die(file);
  uint32_t last_k = kNone;
  for (size_t n = 0; n <= file.size(); ++n) {
    StatusOr<Prefix> p = decode_prefix(file.data(), n);
    if (!p.ok()) {
      ASSERT_EQ(p.status().code(), StatusCode::kTruncated) << n << ": " << p.status().to_string();
      continue;
    }
    if (p->collapses_loaded == last_k) continue;
    last_k = p->collapses_loaded;
    ASSERT_EQ(p->asset.hierarchy.children, full.hierarchy.children);
    ASSERT_EQ(p->asset.hierarchy.order, full.hierarchy.order);
    // Faces arrive in id order: the loaded ones are exactly the first faces_loaded.
    for (uint32_t f = 0; f < full.mesh.face_count(); ++f)
      ASSERT_EQ(p->asset.mesh.corners[3 * size_t(f)] != kNone, f < p->faces_loaded) << f;
    ASSERT_EQ(cut_faces(p->asset, p->lod_position()), cut_faces(full, p->lod_position()));
    if (p->complete) {
      EXPECT_EQ(first_difference(full, p->asset), "");
    }
  }
  EXPECT_EQ(last_k, full.hierarchy.interior_count());
}

TEST(Renumber, Version2FlagIsRefusedInVersion1Files) {
  const Asset a = synthetic_without_journal({.nx = 4, .ny = 3});
  RawFile raw = split_file(encode_or_die(a, renumbering(true)));
  ASSERT_EQ(raw.major, 2);
  ASSERT_TRUE(raw.flags & 4u);
  raw.major = 1;  // a 1.0 file may not carry the streaming-ids flag
  const std::vector<uint8_t> bad = join_file(raw);
  Status s = decode(bad.data(), bad.size()).status();
  EXPECT_EQ(s.code(), StatusCode::kMalformed) << s.to_string();
  EXPECT_NE(s.message().find("flags"), std::string::npos) << s.message();
  raw.major = 2;
  raw.flags |= 1u;  // flat files store ids
  const std::vector<uint8_t> flat = join_file(raw);
  EXPECT_EQ(decode(flat.data(), flat.size()).status().code(), StatusCode::kMalformed);
}

// ---- crafted 2.0 SKEL sections ------------------------------------------------------------

/// The 2.0 SKEL as docs/format.md describes it, parsed and rewritten by the test.
struct ShapeSkel {
  uint64_t leaf_roots = 0, interior_roots = 0;
  std::vector<uint8_t> shapes;
  std::vector<int64_t> split_deltas;
  std::vector<uint8_t> rest;  // the wedge part, unchanged
};

ShapeSkel parse_shape_skel(const std::vector<uint8_t>& p, uint32_t I) {
  ShapeSkel s;
  size_t at = 0;
  s.leaf_roots = get_varint(p, &at);
  s.interior_roots = get_varint(p, &at);
  s.shapes.assign(p.begin() + long(at), p.begin() + long(at + I));
  at += I;
  const size_t lows = at;
  at += I;
  for (uint32_t i = 0; i < I; ++i) {
    const uint64_t z = p[lows + i] | get_varint(p, &at) << 8;
    s.split_deltas.push_back(int64_t(z >> 1) ^ -int64_t(z & 1));
  }
  s.rest.assign(p.begin() + long(at), p.end());
  return s;
}

std::vector<uint8_t> write_shape_skel(const ShapeSkel& s) {
  std::vector<uint8_t> p;
  put_varint(p, s.leaf_roots);
  put_varint(p, s.interior_roots);
  p.insert(p.end(), s.shapes.begin(), s.shapes.end());
  std::vector<uint8_t> high;
  for (int64_t d : s.split_deltas) {
    const uint64_t z = (uint64_t(d) << 1) ^ uint64_t(d >> 63);
    p.push_back(uint8_t(z & 0xFF));
    put_varint(high, z >> 8);
  }
  p.insert(p.end(), high.begin(), high.end());
  p.insert(p.end(), s.rest.begin(), s.rest.end());
  return p;
}

const Asset& small_renumbered() {
  static const Asset a = renumbered(synthetic_without_journal({.nx = 5, .ny = 4, .max_collapses = 14}));
  return a;
}

Status with_shape_skel(const std::function<void(ShapeSkel&)>& edit) {
  const Asset& a = small_renumbered();
  EncodeOptions o = renumbering(true);
  RawFile raw = split_file(encode_or_die(a, o));
  RawSection* skel = find_section(raw, "SKEL");
  ShapeSkel s = parse_shape_skel(payload(*skel), a.hierarchy.interior_count());
  edit(s);
  set_payload(*skel, write_shape_skel(s));
  const std::vector<uint8_t> file = join_file(raw);
  StatusOr<Prefix> p = decode_prefix(file.data(), file.size());  // must not crash either
  (void)p;
  return decode(file.data(), file.size()).status();
}

TEST(Renumber, ShapeSkeletonRewriteIsFaithful) {
  const Asset& a = small_renumbered();
  ASSERT_GT(a.hierarchy.leaf_count - a.hierarchy.interior_count(), 1u);  // several roots
  RawFile raw = split_file(encode_or_die(a, renumbering(true)));
  const std::vector<uint8_t> p = payload(*find_section(raw, "SKEL"));
  const ShapeSkel s = parse_shape_skel(p, a.hierarchy.interior_count());
  EXPECT_EQ(write_shape_skel(s), p);
  EXPECT_EQ(s.leaf_roots + s.interior_roots, a.hierarchy.leaf_count - a.hierarchy.interior_count());
  EXPECT_TRUE(with_shape_skel([](ShapeSkel&) {}).ok());
}

TEST(Renumber, CraftedShapeSkeletonsAreRefused) {
  const uint32_t L = small_renumbered().hierarchy.leaf_count, I = small_renumbered().hierarchy.interior_count();
  auto expect = [](Status st, StatusCode code, const char* word) {
    EXPECT_EQ(st.code(), code) << st.to_string();
    EXPECT_NE(st.message().find("SKEL"), std::string::npos) << st.message();
    EXPECT_NE(st.message().find(word), std::string::npos) << st.message();
  };
  // Root counts beyond the node counts, or that leave nodes out.
  expect(with_shape_skel([&](ShapeSkel& s) { s.leaf_roots = L + 1; }), StatusCode::kInvalidData, "roots");
  expect(with_shape_skel([&](ShapeSkel& s) { s.interior_roots = uint64_t(1) << 40; }), StatusCode::kInvalidData, "roots");
  expect(with_shape_skel([&](ShapeSkel& s) { s.interior_roots -= 1; }), StatusCode::kInvalidData, "");
  // A split of a node not introduced yet, of a leaf, of a node already split.
  expect(with_shape_skel([&](ShapeSkel& s) { s.split_deltas[0] += 1000; }), StatusCode::kInvalidData, "introduced");
  expect(with_shape_skel([&](ShapeSkel& s) { s.split_deltas[0] = -1; }), StatusCode::kInvalidData, "introduced");
  expect(with_shape_skel([&](ShapeSkel& s) { s.split_deltas[1] = -1; }), StatusCode::kInvalidData, "second time");
  // A shape out of range; shapes that introduce too many interior nodes or leaves.
  expect(with_shape_skel([&](ShapeSkel& s) { s.shapes[2] = 7; }), StatusCode::kMalformed, "shape");
  expect(with_shape_skel([&](ShapeSkel& s) { std::fill(s.shapes.begin(), s.shapes.end(), 3); }), StatusCode::kInvalidData,
         "interior");
  expect(with_shape_skel([&](ShapeSkel& s) { std::fill(s.shapes.begin(), s.shapes.end(), 0); }), StatusCode::kInvalidData,
         "");
  // Truncated inside the shapes and inside the splits (the wedge part removed).
  expect(with_shape_skel([&](ShapeSkel& s) {
           s.shapes.resize(I / 2);
           s.split_deltas.clear();
           s.rest.clear();
         }),
         StatusCode::kMalformed, "");
  expect(with_shape_skel([&](ShapeSkel& s) {
           s.split_deltas.resize(I / 2);
           s.rest.clear();
         }),
         StatusCode::kMalformed, "");
}

}  // namespace
}  // namespace semisimp::format::test
