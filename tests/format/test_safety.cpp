// Hostile and corrupt files: every truncation length, every single-byte change of the
// header and section table, bad checksums, versions, trailing bytes, overflowing counts,
// cyclic and out-of-range references. Each must give a clear error and never a crash
// (the fuzzer, tests/fuzz, covers the rest under ASan/UBSan).
#include <gtest/gtest.h>

#include <cstring>
#include <functional>

#include "lodh_file.h"
#include "semisimp/format.h"
#include "synthetic.h"

namespace semisimp::format::test {
namespace {

struct Case {
  const char* name;
  EncodeOptions options;
};

std::vector<Case> layouts() {
  EncodeOptions q, e, f, rq, re, cq;
  q.first_chunk_collapses = 2;
  e.quantize = false;
  e.first_chunk_collapses = 5;
  f.layout = Layout::kFlat;
  // 2.0 streaming ids (EncodeOptions::renumber): the tree shape in SKEL, no face ids.
  rq = q;
  rq.renumber = true;
  re = e;
  re.renumber = true;
  // 3.0 compact (EncodeOptions::compact): range-coded core values, streaming ids.
  cq = rq;
  cq.compact = true;
  return {{"packed quantized", q}, {"packed exact", e}, {"flat", f},
          {"packed quantized, streaming ids", rq}, {"packed exact, streaming ids", re},
          {"packed compact (3.0)", cq}};
}

const Asset& small_asset() {
  static const Asset a = make_synthetic({.nx = 5, .ny = 4});
  return a;
}

std::vector<uint8_t> encoded(const EncodeOptions& o, const Asset& a = small_asset()) {
  std::vector<uint8_t> out;
  Asset without_journal;
  if (o.renumber) {  // renumbering refuses a journal (it names node ids)
    without_journal = a;
    without_journal.journal.clear();
  }
  Status s = encode(o.renumber ? without_journal : a, o, &out);
  EXPECT_TRUE(s.ok()) << s.to_string();
  return out;
}

Status decode_status(const std::vector<uint8_t>& bytes, const DecodeOptions& o = {}) {
  return decode(bytes.data(), bytes.size(), o).status();
}

TEST(Safety, EveryTruncationIsRefused) {
  for (const Case& c : layouts()) {
    const std::vector<uint8_t> file = encoded(c.options);
    ASSERT_TRUE(decode_status(file).ok());
    for (size_t n = 0; n < file.size(); ++n) {
      const std::vector<uint8_t> cut(file.begin(), file.begin() + long(n));  // exact-size buffer
      Status s = decode_status(cut);
      ASSERT_FALSE(s.ok()) << c.name << " length " << n;
      ASSERT_EQ(s.code(), StatusCode::kTruncated) << c.name << " length " << n << ": " << s.to_string();
      ASSERT_FALSE(s.message().empty());
      // The streaming loader accepts prefixes; it must never crash on one either.
      StatusOr<Prefix> p = decode_prefix(cut.data(), cut.size());
      if (p.ok()) {
        ASSERT_FALSE(p->complete) << c.name << " length " << n;
      }
    }
  }
}

TEST(Safety, EverySingleByteChangeOfHeaderAndTableIsRefused) {
  for (const Case& c : layouts()) {
    std::vector<uint8_t> file = encoded(c.options);
    const size_t end = table_end(file);
    ASSERT_GE(end, 64u + 32 * 8);
    for (size_t i = 0; i < end; ++i) {
      const uint8_t original = file[i];
      for (int v = 0; v < 256; ++v) {
        if (v == original) continue;
        file[i] = uint8_t(v);
        Status s = decode_status(file);
        if (s.ok()) {
          file[i] = original;
          FAIL() << c.name << ": byte " << i << " changed to " << v << " was accepted";
        }
      }
      file[i] = original;
    }
    EXPECT_TRUE(decode_status(file).ok());
  }
}

TEST(Safety, HeaderErrorsSayWhatIsWrong) {
  std::vector<uint8_t> file = encoded({});
  std::vector<uint8_t> f = file;
  f[1] = 'X';
  EXPECT_EQ(decode_status(f).code(), StatusCode::kNotLodh);
  f = file;
  f[50] ^= 1;
  Status s = decode_status(f);
  EXPECT_EQ(s.code(), StatusCode::kChecksumMismatch);
  EXPECT_NE(s.message().find("header"), std::string::npos) << s.message();
  f = file;
  f[64 + 8] ^= 1;  // first table entry's offset
  s = decode_status(f);
  EXPECT_EQ(s.code(), StatusCode::kChecksumMismatch);
  EXPECT_NE(s.message().find("section table"), std::string::npos) << s.message();
  const std::vector<uint8_t> nothing;
  EXPECT_FALSE(decode_status(nothing).ok());
}

TEST(Safety, EverySectionChecksumIsVerified) {
  for (const Case& c : layouts()) {
    const std::vector<uint8_t> file = encoded(c.options);
    const RawFile raw = split_file(file);
    for (size_t k = 0; k < raw.sections.size(); ++k) {
      if (raw.sections[k].bytes.empty()) continue;
      // Flip a byte in the middle of section k, leaving its table checksum alone.
      std::vector<uint8_t> f = file;
      uint64_t offset;
      std::memcpy(&offset, &f[64 + 32 * k + 8], 8);
      f[offset + raw.sections[k].bytes.size() / 2] ^= 0x10;
      Status s = decode_status(f);
      EXPECT_EQ(s.code(), StatusCode::kChecksumMismatch) << c.name << " section " << k << ": " << s.to_string();
    }
  }
}

TEST(Safety, CorruptBodiesWithoutChecksumsNeverCrash) {
  // With verification off every byte of every section is attacker-controlled.
  DecodeOptions o;
  o.verify_checksums = false;
  o.max_decoded_bytes = 64 << 20;
  for (const Case& c : layouts()) {
    std::vector<uint8_t> file = encoded(c.options);
    int accepted = 0;
    for (size_t i = table_end(file); i < file.size(); ++i) {
      for (uint8_t x : {uint8_t(0x5A)}) {
        file[i] ^= x;
        StatusOr<Asset> d = decode(file.data(), file.size(), o);
        if (d.ok()) {
          ++accepted;
          ASSERT_TRUE(validate(*d).ok()) << "an accepted file must decode to a valid asset";
        } else {
          ASSERT_FALSE(d.status().message().empty());
        }
        StatusOr<Prefix> p = decode_prefix(file.data(), file.size(), o);
        (void)p;
        file[i] ^= x;
      }
    }
    RecordProperty(std::string(c.name) + " accepted corruptions", accepted);
  }
}

TEST(Safety, NewerMajorVersionIsRefusedNewerMinorAccepted) {
  const std::vector<uint8_t> file = encoded({});
  RawFile raw = split_file(file);
  raw.major = kVersionMajor + 1;
  Status s = decode_status(join_file(raw));
  EXPECT_EQ(s.code(), StatusCode::kUnsupportedVersion);
  EXPECT_NE(s.message().find(std::to_string(kVersionMajor + 1) + ".0"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("newer semisimp"), std::string::npos) << s.message();
  raw.major = 0;
  EXPECT_EQ(decode_status(join_file(raw)).code(), StatusCode::kUnsupportedVersion);

  // A newer minor version may add sections: they are skipped.
  raw.major = 1;
  raw.minor = 7;
  raw.sections.insert(raw.sections.begin() + 2, RawSection{fourcc("ZNEW"), 0x5, {1, 2, 3, 4, 5}});
  raw.sections.push_back(RawSection{fourcc("ZEND"), 0, std::vector<uint8_t>(100, 0xAB)});
  const std::vector<uint8_t> newer = join_file(raw);
  StatusOr<Asset> d = decode(newer.data(), newer.size());
  ASSERT_TRUE(d.ok()) << d.status().to_string();
  EXPECT_EQ(first_difference(*decode(file.data(), file.size()), *d), "");
  StatusOr<FileInfo> info = read_info(newer.data(), newer.size());
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->version_minor, 7);
}

TEST(Safety, TrailingBytesAreRefused) {
  for (const Case& c : layouts()) {
    std::vector<uint8_t> file = encoded(c.options);
    file.push_back(0);
    Status s = decode_status(file);
    EXPECT_EQ(s.code(), StatusCode::kMalformed) << c.name;
    EXPECT_NE(s.message().find("trailing"), std::string::npos) << s.message();
  }
}

TEST(Safety, LayoutRulesAreEnforced) {
  const std::vector<uint8_t> file = encoded({});
  // Missing required section.
  RawFile raw = split_file(file);
  raw.sections.erase(raw.sections.begin() + 2);  // META
  EXPECT_EQ(decode_status(join_file(raw)).code(), StatusCode::kMalformed);
  // Duplicate section.
  raw = split_file(file);
  raw.sections.push_back(raw.sections[2]);
  EXPECT_EQ(decode_status(join_file(raw)).code(), StatusCode::kMalformed);
  // A section of the other layout.
  raw = split_file(file);
  raw.sections.push_back(RawSection{fourcc("NPOS"), 0, {}});
  Status s = decode_status(join_file(raw));
  EXPECT_EQ(s.code(), StatusCode::kMalformed);
  EXPECT_NE(s.message().find("flat layout"), std::string::npos) << s.message();
  // Unknown flags on a known section.
  raw = split_file(file);
  raw.sections[0].flags = 4;
  EXPECT_EQ(decode_status(join_file(raw)).code(), StatusCode::kMalformed);
  // Non-zero padding between sections (the table checksum does not cover it).
  std::vector<uint8_t> flat_file = encoded(layouts()[2].options);
  size_t padded = 0;  // a section preceded by padding
  for (size_t k = 1; k < split_file(flat_file).sections.size() && !padded; ++k) {
    uint64_t prev_offset, prev_size, offset;
    std::memcpy(&prev_offset, &flat_file[64 + 32 * (k - 1) + 8], 8);
    std::memcpy(&prev_size, &flat_file[64 + 32 * (k - 1) + 16], 8);
    std::memcpy(&offset, &flat_file[64 + 32 * k + 8], 8);
    if (offset > prev_offset + prev_size) padded = offset;
  }
  ASSERT_GT(padded, 0u);
  flat_file[padded - 1] = 1;
  s = decode_status(flat_file);
  EXPECT_EQ(s.code(), StatusCode::kMalformed);
  EXPECT_NE(s.message().find("padding"), std::string::npos) << s.message();
}

// ---- counts ---------------------------------------------------------------------------

TEST(Safety, OverflowingAndInconsistentCountsAreRefused) {
  for (const Case& c : layouts()) {
    const std::vector<uint8_t> file = encoded(c.options);
    for (size_t field = 0; field < 7; ++field)
      for (uint32_t value : {0xFFFFFFFFu, 0x80000000u, 0x40000001u, 12345u}) {
        RawFile raw = split_file(file);
        RawSection* info = find_section(raw, "INFO");
        std::vector<uint8_t> p = payload(*info);
        if (get_u32(p, 4 * field) == value) continue;
        put_u32(p, 4 * field, value);
        set_payload(*info, p);
        for (uint64_t limit : {uint64_t(4) << 30, ~uint64_t(0)}) {
          DecodeOptions o;
          o.max_decoded_bytes = limit;
          const std::vector<uint8_t> bad = join_file(raw);
          Status s = decode_status(bad, o);
          EXPECT_FALSE(s.ok()) << c.name << " INFO field " << field << " = " << value;
          StatusOr<Prefix> pre = decode_prefix(bad.data(), bad.size(), o);
          EXPECT_FALSE(pre.ok()) << c.name << " INFO field " << field << " = " << value;
        }
      }
  }
}

TEST(Safety, HugeInnerCountsAreRefusedBeforeAllocating) {
  const std::vector<uint8_t> file = encoded({});
  // Material count and a string length inside MATL.
  RawFile raw = split_file(file);
  std::vector<uint8_t> p = payload(*find_section(raw, "MATL"));
  put_u32(p, 0, 0xFFFFFFFFu);
  set_payload(*find_section(raw, "MATL"), p);
  EXPECT_EQ(decode_status(join_file(raw)).code(), StatusCode::kInvalidData);
  raw = split_file(file);
  p = payload(*find_section(raw, "MATL"));
  put_u32(p, 4, 0xFFFFFFF0u);  // first material's name length
  set_payload(*find_section(raw, "MATL"), p);
  EXPECT_EQ(decode_status(join_file(raw)).code(), StatusCode::kTruncated);
  // Partition count and id count.
  raw = split_file(file);
  p = payload(*find_section(raw, "PART"));
  put_u32(p, 0, 0x7FFFFFFFu);
  set_payload(*find_section(raw, "PART"), p);
  EXPECT_EQ(decode_status(join_file(raw)).code(), StatusCode::kTruncated);
  // A compressed section claiming a huge decompressed size.
  raw = split_file(file);
  RawSection* skel = find_section(raw, "SKEL");
  const uint64_t huge = uint64_t(1) << 40;
  std::memcpy(skel->bytes.data(), &huge, 8);
  Status s = decode_status(join_file(raw));
  EXPECT_TRUE(s.code() == StatusCode::kLimitExceeded || s.code() == StatusCode::kMalformed) << s.to_string();
  // The STRM directory: a chunk claiming a huge raw size, and a huge chunk count.
  raw = split_file(file);
  RawSection* strm = find_section(raw, "STRM");
  put_u32(strm->bytes, 4 + 8, 0xFFFFFFF0u);
  put_u32(strm->bytes, strm->bytes.size() > 0 ? 4 + 20 * get_u32(strm->bytes, 0) : 0,
          crc32c(strm->bytes.data(), 4 + 20 * size_t(get_u32(strm->bytes, 0))));
  s = decode_status(join_file(raw));
  EXPECT_EQ(s.code(), StatusCode::kMalformed) << s.to_string();
  raw = split_file(file);
  strm = find_section(raw, "STRM");
  put_u32(strm->bytes, 0, 0xFFFFFFFFu);
  EXPECT_EQ(decode_status(join_file(raw)).code(), StatusCode::kMalformed);
}

TEST(Safety, DecodedSizeLimitIsEnforced) {
  for (const Case& c : layouts()) {
    DecodeOptions o;
    o.max_decoded_bytes = 1000;
    const std::vector<uint8_t> file = encoded(c.options);
    Status s = decode_status(file, o);
    EXPECT_EQ(s.code(), StatusCode::kLimitExceeded) << c.name << ": " << s.to_string();
  }
}

// ---- references -------------------------------------------------------------------------

/// SKEL as docs/format.md describes it, parsed and rewritten by the test.
struct Skel {
  std::vector<uint32_t> order, children, wedge_node;  // children: 2 per interior node
  std::vector<uint64_t> wedge_parent_codes;
};
Skel parse_skel(const std::vector<uint8_t>& p, uint32_t L, uint32_t N, uint32_t W) {
  Skel s;
  size_t at = 0;
  int64_t prev = int64_t(L) - 1;
  for (uint32_t i = 0; i < N - L; ++i) {
    prev = prev + 1 + get_svarint(p, &at);
    s.order.push_back(uint32_t(prev));
  }
  for (uint32_t n = L; n < N; ++n) {
    const int64_t c0 = int64_t(n) - get_svarint(p, &at);
    const int64_t c1 = c0 + get_svarint(p, &at);
    s.children.push_back(uint32_t(c0));
    s.children.push_back(uint32_t(c1));
  }
  int64_t node = 0;
  for (uint32_t w = 0; w < W; ++w) {
    node += get_svarint(p, &at);
    s.wedge_node.push_back(uint32_t(node));
  }
  for (uint32_t w = 0; w < W; ++w) s.wedge_parent_codes.push_back(get_varint(p, &at));
  EXPECT_EQ(at, p.size());
  return s;
}
std::vector<uint8_t> write_skel(const Skel& s, uint32_t L) {
  std::vector<uint8_t> p;
  int64_t prev = int64_t(L) - 1;
  for (uint32_t n : s.order) {
    put_svarint(p, int64_t(n) - prev - 1);
    prev = n;
  }
  for (size_t i = 0; i < s.children.size(); i += 2) {
    const int64_t n = int64_t(L + i / 2);
    put_svarint(p, n - int64_t(s.children[i]));
    put_svarint(p, int64_t(s.children[i + 1]) - int64_t(s.children[i]));
  }
  int64_t node = 0;
  for (uint32_t w : s.wedge_node) {
    put_svarint(p, int64_t(w) - node);
    node = w;
  }
  for (uint64_t c : s.wedge_parent_codes) put_varint(p, c);
  return p;
}

TEST(Safety, SkeletonRewriteIsFaithful) {
  // The test's own SKEL writer reproduces the file: the crafted files below differ from a
  // valid one only where intended.
  const Asset& a = small_asset();
  const std::vector<uint8_t> file = encoded({});
  RawFile raw = split_file(file);
  RawSection* skel = find_section(raw, "SKEL");
  const std::vector<uint8_t> p = payload(*skel);
  const Skel s = parse_skel(p, a.hierarchy.leaf_count, a.hierarchy.node_count, a.hierarchy.wedge_count());
  EXPECT_EQ(s.order, a.hierarchy.order);
  EXPECT_EQ(write_skel(s, a.hierarchy.leaf_count), p);
  set_payload(*skel, write_skel(s, a.hierarchy.leaf_count));
  EXPECT_TRUE(decode_status(join_file(raw)).ok());
}

Status with_skel(const std::function<void(Skel&, const Asset&)>& edit, bool quantize = true) {
  const Asset& a = small_asset();
  EncodeOptions o;
  o.quantize = quantize;
  RawFile raw = split_file(encoded(o));
  RawSection* skel = find_section(raw, "SKEL");
  Skel s = parse_skel(payload(*skel), a.hierarchy.leaf_count, a.hierarchy.node_count, a.hierarchy.wedge_count());
  edit(s, a);
  set_payload(*skel, write_skel(s, a.hierarchy.leaf_count));
  return decode_status(join_file(raw));
}

TEST(Safety, CyclicAndOutOfRangeNodeReferencesInPackedFiles) {
  const uint32_t L = small_asset().hierarchy.leaf_count;
  auto child = [&](Skel& s, uint32_t n, int k) -> uint32_t& { return s.children[2 * (n - L) + size_t(k)]; };
  // A cycle: the root becomes a child of its own child.
  Status st = with_skel([&](Skel& s, const Asset&) {
    const uint32_t root = s.order.back(), c = child(s, root, 0) >= L ? child(s, root, 0) : child(s, root, 1);
    child(s, c, 0) = root;
  });
  EXPECT_EQ(st.code(), StatusCode::kInvalidData) << st.to_string();
  EXPECT_NE(st.message().find("cycle"), std::string::npos) << st.message();
  // A two-node cycle reachable from nowhere (both also out of the order's partial order).
  st = with_skel([&](Skel& s, const Asset&) {
    const uint32_t a = s.order[0], b = s.order[1];
    child(s, a, 0) = b;
    child(s, b, 0) = a;
  });
  EXPECT_EQ(st.code(), StatusCode::kInvalidData) << st.to_string();
  // Out of range child, order entry, wedge node, wedge parent.
  st = with_skel([&](Skel& s, const Asset& a) { child(s, L, 1) = a.hierarchy.node_count + 5; });
  EXPECT_EQ(st.code(), StatusCode::kInvalidData) << st.to_string();
  EXPECT_NE(st.message().find("SKEL"), std::string::npos) << st.message();
  st = with_skel([&](Skel& s, const Asset& a) { s.order[3] = a.hierarchy.node_count; });
  EXPECT_EQ(st.code(), StatusCode::kInvalidData) << st.to_string();
  st = with_skel([&](Skel& s, const Asset&) { s.order[3] = s.order[4]; });
  EXPECT_EQ(st.code(), StatusCode::kInvalidData) << st.to_string();
  st = with_skel([&](Skel& s, const Asset& a) { s.wedge_node[0] = a.hierarchy.node_count + 1; });
  EXPECT_EQ(st.code(), StatusCode::kInvalidData) << st.to_string();
  st = with_skel([&](Skel& s, const Asset&) { s.wedge_node[0] = L; });  // a mesh wedge on an interior node
  EXPECT_EQ(st.code(), StatusCode::kInvalidData) << st.to_string();
  st = with_skel([&](Skel& s, const Asset&) { s.wedge_parent_codes[0] = 9; });
  EXPECT_EQ(st.code(), StatusCode::kInvalidData) << st.to_string();
  st = with_skel([&](Skel& s, const Asset&) { s.wedge_parent_codes.back() = 1; });  // a root's wedge
  EXPECT_EQ(st.code(), StatusCode::kInvalidData) << st.to_string();
  st = with_skel([&](Skel& s, const Asset&) { child(s, L, 0) = child(s, L, 1); });  // twice the same child
  EXPECT_EQ(st.code(), StatusCode::kInvalidData) << st.to_string();
}

TEST(Safety, CyclicAndOutOfRangeReferencesInFlatFiles) {
  EncodeOptions o;
  o.layout = Layout::kFlat;
  const std::vector<uint8_t> file = encoded(o);
  const Asset& a = small_asset();
  const uint32_t L = a.hierarchy.leaf_count, N = a.hierarchy.node_count;
  auto edit = [&](const char* type, size_t index, uint32_t value) {
    RawFile raw = split_file(file);
    RawSection* s = find_section(raw, type);
    put_u32(s->bytes, 4 * index, value);
    const std::vector<uint8_t> bad = join_file(raw);
    Status st = decode_status(bad);
    EXPECT_EQ(st.code(), StatusCode::kInvalidData) << type << "[" << index << "] = " << value << ": " << st.to_string();
    StatusOr<View> v = View::open(bad.data(), bad.size());
    EXPECT_FALSE(v.ok()) << type;
    return st;
  };
  const uint32_t root = a.hierarchy.order.back();
  const uint32_t c = a.hierarchy.children[2 * root] >= L ? a.hierarchy.children[2 * root] : a.hierarchy.children[2 * root + 1];
  Status st = edit("NCHL", 2 * size_t(c), root);
  EXPECT_NE(st.message().find("cycle"), std::string::npos) << st.message();
  (void)edit("NCHL", 2 * size_t(L), N);
  (void)edit("NCHL", 0, 1);
  (void)edit("NPAR", 0, N + 1);
  (void)edit("ORDR", 0, a.hierarchy.order[1]);
  (void)edit("ORDR", 2, 0);
  (void)edit("WNOD", 0, N);
  (void)edit("WPAR", 0, 0);
  (void)edit("FCOR", 5, a.mesh.wedge_count());
  (void)edit("FMAT", 1, 99);
  (void)edit("FDTH", 1, 0);
  // A float that is not finite.
  RawFile raw = split_file(file);
  put_u32(find_section(raw, "NPOS")->bytes, 4 * 7, 0x7FC00000u);
  EXPECT_EQ(decode_status(join_file(raw)).code(), StatusCode::kInvalidData);
  // An array of the wrong size.
  raw = split_file(file);
  find_section(raw, "NERR")->bytes.resize(4);
  EXPECT_EQ(decode_status(join_file(raw)).code(), StatusCode::kInvalidData);
}

}  // namespace
}  // namespace semisimp::format::test
