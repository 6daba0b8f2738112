// Streaming: decode_prefix on every prefix of a packed file gives the coarse end of the
// hierarchy exactly — the roots and the children of the last collapses, the faces alive at
// that cut — so the cut drawn from a prefix equals the cut of the whole asset at the same
// LOD position.
#include <gtest/gtest.h>

#include <cstring>

#include "semisimp/format.h"
#include "synthetic.h"

namespace semisimp::format::test {
namespace {

/// The streaming order as docs/format.md defines it.
std::vector<uint32_t> intro_order(const Hierarchy& h) {
  std::vector<uint32_t> intro;
  for (uint32_t n = 0; n < h.node_count; ++n)
    if (h.parent[n] == kNone) intro.push_back(n);
  for (size_t i = h.order.size(); i-- > 0;) {
    intro.push_back(h.children[2 * h.order[i]]);
    intro.push_back(h.children[2 * h.order[i] + 1]);
  }
  return intro;
}

void check_prefix(const Asset& full, const Prefix& p) {
  const Hierarchy &hf = full.hierarchy, &hp = p.asset.hierarchy;
  // Ids are complete from the start.
  ASSERT_EQ(hf.children, hp.children);
  ASSERT_EQ(hf.parent, hp.parent);
  ASSERT_EQ(hf.order, hp.order);
  ASSERT_EQ(hf.wedge_node, hp.wedge_node);
  ASSERT_EQ(hf.wedge_parent, hp.wedge_parent);
  ASSERT_TRUE(full.mesh.materials.size() == p.asset.mesh.materials.size());
  const uint32_t k = p.collapses_loaded, I = hf.interior_count();
  ASSERT_LE(k, I);
  const std::vector<uint32_t> intro = intro_order(hf);
  ASSERT_EQ(p.nodes_loaded, intro.size() - 2 * size_t(I - k));
  std::vector<bool> loaded(hf.node_count, false);
  for (uint32_t t = 0; t < p.nodes_loaded; ++t) loaded[intro[t]] = true;
  for (uint32_t n = 0; n < hf.node_count; ++n) {
    for (int c = 0; c < 3; ++c) ASSERT_EQ(hp.positions[3 * n + c], loaded[n] ? hf.positions[3 * n + c] : 0.0f) << n;
    ASSERT_EQ(hp.error_bound[n], loaded[n] ? hf.error_bound[n] : 0.0f);
    for (int c = 0; c < 4; ++c) ASSERT_EQ(hp.spheres[4 * n + c], loaded[n] ? hf.spheres[4 * n + c] : 0.0f);
    for (int c = 0; c < 4; ++c) ASSERT_EQ(hp.cones[4 * n + c], loaded[n] ? hf.cones[4 * n + c] : 0.0f);
  }
  // Interior wedges of loaded nodes have their attributes.
  const uint32_t Wm = full.mesh.wedge_count();
  for (uint32_t w = Wm; w < hf.wedge_count(); ++w)
    if (loaded[hf.wedge_node[w]] && !hf.interior_wedges.normals.empty()) {
      ASSERT_EQ(0, std::memcmp(&hf.interior_wedges.normals[3 * (w - Wm)], &hp.interior_wedges.normals[3 * (w - Wm)], 12));
    }
  // Faces: exactly those alive at the cut (removed by no collapse or by one of the last k).
  std::vector<uint32_t> pos(hf.node_count, kNone);
  for (uint32_t i = 0; i < I; ++i) pos[hf.order[i]] = i;
  uint32_t faces = 0;
  for (uint32_t f = 0; f < full.mesh.face_count(); ++f) {
    const uint32_t d = hf.face_death[f];
    const bool alive = d == kNone || pos[d] >= I - k;
    if (alive) {
      ++faces;
      for (int c = 0; c < 3; ++c) ASSERT_EQ(p.asset.mesh.corners[3 * f + c], full.mesh.corners[3 * f + c]) << f;
      ASSERT_EQ(hp.face_death[f], d);
      ASSERT_EQ(p.asset.mesh.face_material[f], full.mesh.face_material[f]);
    } else {
      ASSERT_EQ(p.asset.mesh.corners[3 * f], kNone) << f;
    }
  }
  ASSERT_EQ(p.faces_loaded, faces);
  // And the cut a renderer would draw is the whole asset's cut at that LOD position.
  ASSERT_EQ(cut_faces(p.asset, p.lod_position()), cut_faces(full, p.lod_position()));
}

TEST(Stream, EveryPrefixGivesTheExactCoarseCut) {
  for (int mode : {0, 1, 2}) {  // quantized, exact, 3.0 compact
    SCOPED_TRACE(mode);
    SyntheticOptions so;
    so.nx = 8;
    so.ny = 6;
    so.shuffle_order = true;
    Asset a = make_synthetic(so);
    EncodeOptions o;
    o.quantize = mode != 1;
    o.compact = mode == 2;
    if (o.compact) a.journal.clear();  // compact files renumber, which refuses a journal
    o.first_chunk_collapses = 1;  // chunks of 1, 2, 4, ... collapses
    std::vector<uint8_t> file;
    ASSERT_TRUE(encode(a, o, &file).ok());
    const Asset full = *decode(file.data(), file.size());
    uint32_t last_k = 0;
    size_t first_ok = 0;
    for (size_t n = 0; n <= file.size(); ++n) {
      const std::vector<uint8_t> cut(file.begin(), file.begin() + long(n));
      StatusOr<Prefix> p = decode_prefix(cut.data(), cut.size());
      if (!p.ok()) {
        ASSERT_EQ(p.status().code(), StatusCode::kTruncated) << n << ": " << p.status().to_string();
        ASSERT_EQ(first_ok, 0u) << "a longer prefix failed after a shorter one decoded, at " << n;
        continue;
      }
      if (!first_ok) first_ok = n;
      ASSERT_GE(p->collapses_loaded, last_k);
      // Every prefix is decoded; the (slower) full check runs when the result changes.
      if (n == first_ok || p->collapses_loaded != last_k || p->complete) check_prefix(full, *p);
      last_k = p->collapses_loaded;
      ASSERT_EQ(p->complete, n == file.size());
      if (p->complete) {
        ASSERT_EQ(first_difference(full, p->asset), "");
        ASSERT_EQ(p->lod_position(), 0u);
      }
    }
    // The root cut needs only a small part of the file.
    ASSERT_GT(first_ok, 0u);
    EXPECT_LT(first_ok, file.size() * 3 / 4) << "first drawable prefix " << first_ok << " of " << file.size();
  }
}

TEST(Stream, PartialHierarchiesStreamTheirRootsAndImmortalFaces) {
  SyntheticOptions so;
  so.components = 2;
  so.max_collapses = 30;
  const Asset a = make_synthetic(so);
  EncodeOptions o;
  o.first_chunk_collapses = 4;
  std::vector<uint8_t> file;
  ASSERT_TRUE(encode(a, o, &file).ok());
  const Asset full = *decode(file.data(), file.size());
  uint32_t last_k = kNone;
  for (size_t n = 0; n <= file.size(); ++n) {
    StatusOr<Prefix> p = decode_prefix(file.data(), n);
    if (p.ok() && p->collapses_loaded != last_k) {
      check_prefix(full, *p);
      last_k = p->collapses_loaded;
    }
  }
  EXPECT_EQ(last_k, full.hierarchy.interior_count());
}

TEST(Stream, FlatFilesAreNotStreamable) {
  const Asset a = make_synthetic({});
  EncodeOptions o;
  o.layout = Layout::kFlat;
  std::vector<uint8_t> file;
  ASSERT_TRUE(encode(a, o, &file).ok());
  StatusOr<Prefix> p = decode_prefix(file.data(), file.size() - 1);
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.status().code(), StatusCode::kTruncated);
  EXPECT_NE(p.status().message().find("not streamable"), std::string::npos);
  p = decode_prefix(file.data(), file.size());
  ASSERT_TRUE(p.ok()) << p.status().to_string();
  EXPECT_TRUE(p->complete);
  EXPECT_EQ(first_difference(a, p->asset), "");
}

}  // namespace
}  // namespace semisimp::format::test
