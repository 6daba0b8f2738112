// The build order (Hierarchy::build_order) and its optional BORD section: stored only when a
// reader's assumption (the interior id order; the order list in a file with streaming ids)
// is wrong, as one byte when it is the order list, as compressed places
// otherwise; decoded to the same collapses in every layout; corrupt sections refused; files
// without the section read as before (what an older reader, which skips it, sees).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <functional>

#include "lodh_file.h"
#include "semisimp/format.h"
#include "synthetic.h"

namespace semisimp::format::test {
namespace {

// A random topological order of the interior nodes, as another build would collapse them.
std::vector<uint32_t> random_build_order(const Hierarchy& h, uint64_t seed) {
  return random_topological_order(h, seed * 0x9E3779B97F4A7C15ull + 1);
}

std::vector<uint32_t> id_order(const Hierarchy& h) {
  std::vector<uint32_t> o(h.node_count - h.leaf_count);
  for (uint32_t i = 0; i < o.size(); ++i) o[i] = h.leaf_count + i;
  return o;
}
std::vector<uint32_t> effective(const Hierarchy& h) { return h.build_order.empty() ? id_order(h) : h.build_order; }

// The build order as order-list places: what survives every renumbering.
std::vector<uint32_t> places(const Hierarchy& h) {
  std::vector<uint32_t> place(h.node_count, kNone), out;
  for (uint32_t i = 0; i < h.order.size(); ++i) place[h.order[i]] = i;
  for (uint32_t n : effective(h)) out.push_back(place[n]);
  return out;
}

Asset base_asset(bool shuffled) {
  SyntheticOptions so;
  so.nx = 7, so.ny = 6;
  so.shuffle_order = shuffled;
  Asset a = make_synthetic(so);
  a.journal.clear();  // streaming ids refuse a journal
  return a;
}

struct Layouts {
  const char* name;
  EncodeOptions o;
};
std::vector<Layouts> layouts() {
  EncodeOptions q, e, f, rq, re, c, fr;
  q.first_chunk_collapses = 3;
  e.quantize = false;
  f.layout = Layout::kFlat;
  rq = q, rq.renumber = true;
  re = e, re.renumber = true;
  c = rq, c.compact = true;
  fr = f, fr.renumber = true;
  return {{"packed quantized", q}, {"packed exact", e},      {"flat", f},
          {"streaming ids quantized", rq}, {"streaming ids exact", re}, {"compact", c},
          {"flat renumbered", fr}};
}

std::vector<uint8_t> encode_ok(const Asset& a, const EncodeOptions& o) {
  std::vector<uint8_t> bytes;
  Status s = encode(a, o, &bytes);
  EXPECT_TRUE(s.ok()) << s.to_string();
  return bytes;
}

Asset decode_ok(const std::vector<uint8_t>& bytes) {
  StatusOr<Asset> d = decode(bytes.data(), bytes.size());
  EXPECT_TRUE(d.ok()) << d.status().to_string();
  return d.ok() ? std::move(d).value() : Asset();
}

const RawSection* bord(const RawFile& raw) {
  for (const RawSection& s : raw.sections)
    if (s.type == fourcc("BORD")) return &s;
  return nullptr;
}

TEST(BuildOrder, EveryLayoutKeepsTheSameCollapsesAndStoresOnlyWhatAReaderCannotAssume) {
  // Three hierarchies: ids in build order with an edited order list (empty build_order),
  // an unedited order list under ids not in build order (build_order = order), and a build
  // order that is neither (another topological order).
  struct Kind {
    const char* name;
    Asset a;
  };
  std::vector<Kind> kinds;
  kinds.push_back({"edited order, build-order ids", base_asset(true)});
  kinds.push_back({"unedited order, other ids", base_asset(true)});
  kinds.back().a.hierarchy.build_order = kinds.back().a.hierarchy.order;
  kinds.push_back({"build order neither", base_asset(true)});
  kinds.back().a.hierarchy.build_order = random_build_order(kinds.back().a.hierarchy, 7);
  ASSERT_NE(kinds[2].a.hierarchy.build_order, kinds[2].a.hierarchy.order);
  ASSERT_NE(kinds[2].a.hierarchy.build_order, id_order(kinds[2].a.hierarchy));
  for (const Kind& k : kinds) {
    ASSERT_TRUE(validate(k.a).ok()) << k.name << ": " << validate(k.a).to_string();
    for (const Layouts& l : layouts()) {
      const std::vector<uint8_t> bytes = encode_ok(k.a, l.o);
      const Asset d = decode_ok(bytes);
      ASSERT_TRUE(validate(d).ok()) << k.name << ", " << l.name;
      // The same collapses in the same order whatever the numbering: the build order as
      // order-list places (the order list itself is kept by every layout, renumbered or not).
      EXPECT_EQ(places(d.hierarchy), places(k.a.hierarchy)) << k.name << ", " << l.name;
      const bool renumbers = l.o.renumber || l.o.compact;
      if (!renumbers) {
        EXPECT_EQ(effective(d.hierarchy), effective(k.a.hierarchy)) << k.name << ", " << l.name;
      }
      if (renumbers) {  // the decoder's ids are renumber_for_streaming's, build order included
        Asset r;
        ASSERT_TRUE(renumber_for_streaming(k.a, &r).ok());
        EXPECT_EQ(d.hierarchy.build_order, r.hierarchy.build_order) << k.name << ", " << l.name;
      }
      if (!l.o.quantize || l.o.layout == Layout::kFlat) {
        if (!renumbers) {
          Asset canonical = k.a;
          if (canonical.hierarchy.build_order == id_order(canonical.hierarchy)) canonical.hierarchy.build_order.clear();
          EXPECT_EQ(first_difference(d, canonical), "") << k.name << ", " << l.name;
        }
      }
      // The section: absent when the reader's assumption holds, one byte for "the order
      // list" (never needed with streaming ids, whose id order is the order list).
      const RawFile raw = split_file(bytes);
      const RawSection* s = bord(raw);
      // Renumbered files (streaming ids, or flat after renumber_for_streaming) number
      // interior nodes by order-list place: their id order is the order list.
      const std::vector<uint32_t> built = effective(k.a.hierarchy);
      const bool assumed = renumbers ? built == k.a.hierarchy.order : built == id_order(k.a.hierarchy);
      EXPECT_EQ(s == nullptr, assumed) << k.name << ", " << l.name;
      if (s && built == k.a.hierarchy.order) {
        EXPECT_EQ(s->bytes.size(), 1u) << k.name << ", " << l.name;
        EXPECT_EQ(s->flags, 0u);
      }
    }
  }
}

TEST(BuildOrder, AFileWithoutTheSectionReadsAsTheIdOrderAsAnOlderReaderSeesIt) {
  Asset a = base_asset(true);
  a.hierarchy.build_order = random_build_order(a.hierarchy, 3);
  for (const Layouts& l : layouts()) {
    if (l.o.renumber || l.o.compact) continue;
    RawFile raw = split_file(encode_ok(a, l.o));
    ASSERT_NE(bord(raw), nullptr) << l.name;
    raw.sections.erase(std::remove_if(raw.sections.begin(), raw.sections.end(),
                                      [](const RawSection& s) { return s.type == fourcc("BORD"); }),
                       raw.sections.end());
    const Asset d = decode_ok(join_file(raw));
    EXPECT_TRUE(d.hierarchy.build_order.empty()) << l.name;
    EXPECT_EQ(d.hierarchy.order, a.hierarchy.order) << l.name;
  }
}

TEST(BuildOrder, AStreamingLoadHasItOnceTheSectionHasArrived) {
  Asset a = base_asset(true);
  a.hierarchy.build_order = random_build_order(a.hierarchy, 11);
  const std::vector<uint8_t> file = encode_ok(a, {});
  const RawFile raw = split_file(file);
  ASSERT_NE(bord(raw), nullptr);
  // The section's offset: after STRM, so a prefix holding every chunk may still lack it.
  size_t bord_end = 0;
  for (uint32_t k = 0; k < raw.sections.size(); ++k)
    if (raw.sections[k].type == fourcc("BORD")) {
      uint64_t offset = 0, size = 0;
      std::memcpy(&offset, &file[64 + 32 * size_t(k) + 8], 8);
      std::memcpy(&size, &file[64 + 32 * size_t(k) + 16], 8);
      bord_end = size_t(offset + size);
    }
  ASSERT_GT(bord_end, 0u);
  StatusOr<Prefix> before = decode_prefix(file.data(), bord_end - 1);
  ASSERT_TRUE(before.ok()) << before.status().to_string();
  EXPECT_FALSE(before->complete);
  EXPECT_TRUE(before->asset.hierarchy.build_order.empty()) << "not arrived: the id order, as without the section";
  StatusOr<Prefix> all = decode_prefix(file.data(), file.size());
  ASSERT_TRUE(all.ok());
  EXPECT_TRUE(all->complete);
  EXPECT_EQ(all->asset.hierarchy.build_order, a.hierarchy.build_order);
}

TEST(BuildOrder, ValidateRefusesAnInvalidBuildOrderByName) {
  const Asset good = base_asset(false);
  const uint32_t L = good.hierarchy.leaf_count, I = good.hierarchy.node_count - L;
  ASSERT_GT(I, 3u);
  auto refused = [&](const std::function<void(std::vector<uint32_t>&)>& edit, const char* what) {
    Asset a = good;
    a.hierarchy.build_order = id_order(a.hierarchy);
    edit(a.hierarchy.build_order);
    Status s = validate(a);
    EXPECT_EQ(s.code(), StatusCode::kInvalidData) << what;
    EXPECT_NE(s.message().find("build order"), std::string::npos) << what << ": " << s.message();
    std::vector<uint8_t> bytes;
    EXPECT_EQ(encode(a, {}, &bytes).code(), StatusCode::kInvalidArgument) << what;
  };
  refused([](std::vector<uint32_t>& b) { b.pop_back(); }, "too short");
  refused([&](std::vector<uint32_t>& b) { b[0] = 0; }, "a leaf");
  refused([&](std::vector<uint32_t>& b) { b[1] = b[0]; }, "repeated");
  refused([&](std::vector<uint32_t>& b) { std::reverse(b.begin(), b.end()); }, "parents first");
}

// Rewrites the BORD payload of a file with one, raw (uncompressed).
std::vector<uint8_t> with_payload(const std::vector<uint8_t>& file, const std::vector<uint8_t>& payload) {
  RawFile raw = split_file(file);
  for (RawSection& s : raw.sections)
    if (s.type == fourcc("BORD")) {
      s.flags = 0;
      s.bytes = payload;
    }
  return join_file(raw);
}

TEST(BuildOrder, CorruptSectionsAreRefusedWithAClearError) {
  Asset a = base_asset(true);
  a.hierarchy.build_order = random_build_order(a.hierarchy, 5);
  const uint32_t I = a.hierarchy.node_count - a.hierarchy.leaf_count;
  EncodeOptions flat;
  flat.layout = Layout::kFlat;
  for (const EncodeOptions& o : {EncodeOptions{}, flat}) {
    const std::vector<uint8_t> file = encode_ok(a, o);
    const std::vector<uint8_t> good = payload(*bord(split_file(file)));
    ASSERT_EQ(good[0], 1);
    auto expect = [&](const std::vector<uint8_t>& p, StatusCode code, const char* what, const char* named = "BORD") {
      const std::vector<uint8_t> bad = with_payload(file, p);
      Status s = decode(bad.data(), bad.size()).status();
      EXPECT_EQ(s.code(), code) << what << ": " << s.to_string();
      EXPECT_NE(s.message().find(named), std::string::npos) << what << ": " << s.message();
      if (o.layout == Layout::kFlat) {
        StatusOr<View> v = View::open(bad.data(), bad.size());
        EXPECT_FALSE(v.ok()) << what;
      }
    };
    expect({}, StatusCode::kTruncated, "empty");
    expect({2}, StatusCode::kMalformed, "unknown kind");
    expect({0, 0}, StatusCode::kMalformed, "kind 0 with more bytes");
    expect(std::vector<uint8_t>(good.begin(), good.end() - 1), StatusCode::kTruncated, "one byte short");
    std::vector<uint8_t> longer = good;
    longer.push_back(0);
    expect(longer, StatusCode::kMalformed, "trailing byte");
    std::vector<uint8_t> places_p{1};  // every entry "the next place": places 0..I-1, but one repeated
    for (uint32_t i = 0; i < I; ++i) put_svarint(places_p, i == 3 ? -1 : 0);
    expect(places_p, StatusCode::kInvalidData, "repeated place");
    std::vector<uint8_t> far{1};
    for (uint32_t i = 0; i < I; ++i) put_svarint(far, i == 2 ? int64_t(I) + 5 : 0);
    expect(far, StatusCode::kInvalidData, "place out of range");
    std::vector<uint8_t> huge{1};
    for (uint32_t i = 0; i < I; ++i) put_svarint(huge, i == 1 ? INT64_MAX : 0);
    expect(huge, StatusCode::kInvalidData, "hostile delta");
    // A permutation of the places that puts parents first: the order list reversed.
    std::vector<uint8_t> reversed{1};
    int64_t prev = -1;
    for (uint32_t i = 0; i < I; ++i) {
      const int64_t p = int64_t(I) - 1 - i;
      put_svarint(reversed, p - prev - 1);
      prev = p;
    }
    expect(reversed, StatusCode::kInvalidData, "parents first", "build order");
  }
}

TEST(BuildOrder, TruncationsAndFlippedBytesOfTheSectionNeverCrash) {
  Asset a = base_asset(true);
  a.hierarchy.build_order = random_build_order(a.hierarchy, 9);
  EncodeOptions flat;
  flat.layout = Layout::kFlat;
  EncodeOptions compact;
  compact.compact = true;
  for (const EncodeOptions& o : {EncodeOptions{}, flat, compact}) {
    const std::vector<uint8_t> file = encode_ok(a, o);
    ASSERT_NE(bord(split_file(file)), nullptr);
    for (size_t n = 0; n < file.size(); ++n) {
      Status s = decode(file.data(), n).status();
      ASSERT_EQ(s.code(), StatusCode::kTruncated) << n;
    }
    // Every byte of the (raw) section changed, checksums off: an error or a valid asset.
    const std::vector<uint8_t> p = payload(*bord(split_file(file)));
    DecodeOptions unchecked;
    unchecked.verify_checksums = false;
    for (size_t i = 0; i < p.size(); ++i)
      for (int bit = 0; bit < 8; ++bit) {
        std::vector<uint8_t> q = p;
        q[i] ^= uint8_t(1u << bit);
        const std::vector<uint8_t> bad = with_payload(file, q);
        StatusOr<Asset> d = decode(bad.data(), bad.size(), unchecked);
        if (d.ok()) {
          EXPECT_TRUE(validate(*d).ok());
        }
      }
  }
}

}  // namespace
}  // namespace semisimp::format::test
