// The small sections both layouts share — INFO (counts), META (metadata strings), MATL
// (material parameters), TEXS (embedded texture bytes), PART (partitions), BORD (the build
// order, as places) — and the table of which section types each layout requires or allows,
// with which flags.
//
// Each reader consumes its section exactly: a short section is kTruncated, leftover
// bytes are kMalformed, and every length is checked against what remains before anything
// is allocated, so a hostile length can never cause a large allocation. Types missing from
// the table are a newer minor version's and are skipped.
#include "internal.h"

namespace semisimp::format::detail {
namespace {

Status finish(const ByteReader& r, const char* section) {
  if (r.failed()) return make_error(StatusCode::kTruncated, "section %s: ends early (at byte %zu)", section, r.offset());
  if (!r.at_end())
    return make_error(StatusCode::kMalformed, "section %s: %zu unexpected bytes after its content at byte %zu", section,
                      r.remaining(), r.offset());
  return Status::Ok();
}

}  // namespace

uint64_t Info::decoded_bytes() const {
  uint64_t attr_bytes = 0;
  for (int i = 0; i < 6; ++i)
    if (attributes & kAttributeBits[i]) attr_bytes += kAttributeComponents[i] * (i == 4 ? 2 : 4);
  return uint64_t(node_count) * (12 + 4 + 4 + 16 + 16 + 8 + 4 + 4) + uint64_t(leaf_count) * 12 +
         uint64_t(wedge_count) * (8 + attr_bytes) + uint64_t(mesh_wedge_count) * 4 + uint64_t(face_count) * 20 +
         uint64_t(material_count) * sizeof(Material);
}

Info info_of(const Asset& a) {
  Info i;
  i.leaf_count = a.hierarchy.leaf_count;
  i.node_count = a.hierarchy.node_count;
  i.mesh_wedge_count = a.mesh.wedge_count();
  i.wedge_count = a.hierarchy.wedge_count();
  i.face_count = a.mesh.face_count();
  i.material_count = uint32_t(a.mesh.materials.size());
  i.attributes = a.mesh.attributes;
  return i;
}

std::vector<uint8_t> write_info(const Info& i) {
  ByteWriter w;
  for (uint32_t v : {i.leaf_count, i.node_count, i.mesh_wedge_count, i.wedge_count, i.face_count, i.material_count,
                     i.attributes, 0u})
    w.u32(v);
  return std::move(w.bytes);
}

Status read_info_section(std::span<const uint8_t> bytes, Info* i) {
  ByteReader r(bytes.data(), bytes.size());
  i->leaf_count = r.u32();
  i->node_count = r.u32();
  i->mesh_wedge_count = r.u32();
  i->wedge_count = r.u32();
  i->face_count = r.u32();
  i->material_count = r.u32();
  i->attributes = r.u32();
  uint32_t reserved = r.u32();
  SEMISIMP_RETURN_IF_ERROR(finish(r, "INFO"));
  if (reserved != 0) return make_error(StatusCode::kMalformed, "section INFO: reserved word (byte 28) is %u, expected 0", reserved);
  if (i->attributes & ~uint32_t(kAttrAll))
    return make_error(StatusCode::kMalformed, "section INFO: attribute mask %08X has unknown bits", i->attributes);
  if (i->leaf_count > i->node_count)
    return make_error(StatusCode::kInvalidData, "section INFO: leaf count %u exceeds node count %u", i->leaf_count,
                      i->node_count);
  if (i->mesh_wedge_count > i->wedge_count)
    return make_error(StatusCode::kInvalidData, "section INFO: mesh wedge count %u exceeds wedge count %u",
                      i->mesh_wedge_count, i->wedge_count);
  return Status::Ok();
}

std::vector<uint8_t> write_meta(const Metadata& m) {
  ByteWriter w;
  w.string(m.source_name);
  w.string(m.build_options);
  w.string(m.tool_version);
  return std::move(w.bytes);
}

Status read_meta(std::span<const uint8_t> bytes, Metadata* m) {
  ByteReader r(bytes.data(), bytes.size());
  r.string(&m->source_name);
  r.string(&m->build_options);
  r.string(&m->tool_version);
  return finish(r, "META");
}

std::vector<uint8_t> write_materials(const std::vector<Material>& materials) {
  ByteWriter w;
  w.u32(uint32_t(materials.size()));
  for (const Material& m : materials) {
    w.string(m.name);
    for (float c : m.base_color) w.f32(c);
    w.f32(m.metallic);
    w.f32(m.roughness);
    w.u8(m.double_sided ? 1 : 0);
    w.u32(m.texture_texcoord);
    w.string(m.texture_uri);
    w.string(m.texture_mime);
    w.u64(m.texture_data.size());
  }
  return std::move(w.bytes);
}

Status read_materials(std::span<const uint8_t> bytes, uint32_t expected_count, std::vector<Material>* out,
                      std::vector<uint64_t>* texture_sizes) {
  ByteReader r(bytes.data(), bytes.size());
  uint32_t count = r.u32();
  if (r.failed()) return make_error(StatusCode::kTruncated, "section MATL: no material count");
  if (count != expected_count)
    return make_error(StatusCode::kInvalidData, "section MATL: %u materials, INFO declares %u", count, expected_count);
  // Each material takes at least 45 bytes, so the count is bounded by the section size.
  if (uint64_t(count) * 45 > r.remaining())
    return make_error(StatusCode::kTruncated, "section MATL: %u materials cannot fit in %zu bytes", count, r.remaining());
  out->assign(count, Material());
  texture_sizes->assign(count, 0);
  for (uint32_t i = 0; i < count; ++i) {
    Material& m = (*out)[i];
    r.string(&m.name);
    for (float& c : m.base_color) c = r.f32();
    m.metallic = r.f32();
    m.roughness = r.f32();
    uint8_t ds = r.u8();
    m.texture_texcoord = r.u32();
    r.string(&m.texture_uri);
    r.string(&m.texture_mime);
    (*texture_sizes)[i] = r.u64();
    if (r.failed()) return make_error(StatusCode::kTruncated, "section MATL: material %u ends early (byte %zu)", i, r.offset());
    if (ds > 1)
      return make_error(StatusCode::kMalformed, "section MATL: material %u: double_sided is %u, expected 0 or 1", i, ds);
    m.double_sided = ds == 1;
  }
  return finish(r, "MATL");
}

bool has_textures(const std::vector<Material>& materials) {
  for (const Material& m : materials)
    if (!m.texture_data.empty()) return true;
  return false;
}

std::vector<uint8_t> write_textures(const std::vector<Material>& materials) {
  ByteWriter w;
  for (const Material& m : materials) w.raw(m.texture_data.data(), m.texture_data.size());
  return std::move(w.bytes);
}

Status read_textures(std::span<const uint8_t> bytes, const std::vector<uint64_t>& sizes, std::vector<Material>* materials) {
  uint64_t total = 0;
  for (uint64_t s : sizes) {
    if (s > bytes.size() || total > bytes.size() - s)
      return make_error(StatusCode::kInvalidData, "section TEXS: the materials' texture sizes exceed its %zu bytes",
                        bytes.size());
    total += s;
  }
  if (total != bytes.size())
    return make_error(StatusCode::kInvalidData, "section TEXS: holds %zu bytes, the materials' textures total %llu",
                      bytes.size(), (unsigned long long)total);
  uint64_t at = 0;
  for (size_t i = 0; i < sizes.size(); ++i) {
    (*materials)[i].texture_data.assign(bytes.begin() + at, bytes.begin() + at + sizes[i]);
    at += sizes[i];
  }
  return Status::Ok();
}

std::vector<uint8_t> write_partitions(const std::vector<Partition>& partitions) {
  ByteWriter w;
  w.u32(uint32_t(partitions.size()));
  for (const Partition& p : partitions) {
    w.string(p.name);
    w.u32(p.kind);
    w.u32(uint32_t(p.ids.size()));
    int64_t prev = 0;
    for (uint32_t id : p.ids) {
      w.svarint(int64_t(id) - prev);
      prev = id;
    }
  }
  return std::move(w.bytes);
}

Status read_partitions(std::span<const uint8_t> bytes, std::vector<Partition>* out) {
  ByteReader r(bytes.data(), bytes.size());
  uint32_t count = r.u32();
  if (r.failed()) return make_error(StatusCode::kTruncated, "section PART: no partition count");
  if (uint64_t(count) * 12 > r.remaining())
    return make_error(StatusCode::kTruncated, "section PART: %u partitions cannot fit in %zu bytes", count, r.remaining());
  out->assign(count, Partition());
  for (uint32_t i = 0; i < count; ++i) {
    Partition& p = (*out)[i];
    r.string(&p.name);
    p.kind = r.u32();
    uint32_t n = r.u32();
    if (r.failed()) return make_error(StatusCode::kTruncated, "section PART: partition %u ends early", i);
    if (n > r.remaining())  // one byte at least per id
      return make_error(StatusCode::kTruncated, "section PART: partition %u declares %u ids in %zu bytes", i, n,
                        r.remaining());
    p.ids.resize(n);
    int64_t prev = 0;
    for (uint32_t k = 0; k < n; ++k) {
      int64_t id = prev + r.svarint();
      if (r.failed()) return make_error(StatusCode::kTruncated, "section PART: partition %u ends at id %u", i, k);
      if (id < 0 || id > int64_t(UINT32_MAX))
        return make_error(StatusCode::kMalformed, "section PART: partition %u id %u decodes to %lld, not a 32-bit id", i,
                          k, (long long)id);
      p.ids[k] = uint32_t(id);
      prev = id;
    }
  }
  return finish(r, "PART");
}

// BORD: u8 kind. Kind 0: the build order is the order list (nothing follows). Kind 1: I
// zigzag varints q[j] - q[j-1] - 1 (q[-1] = -1), q[j] the build-order place of the node at
// order-list place j. Places, not ids, so the section reads the same in every numbering (a
// file with streaming ids renumbers interior nodes by place). Indexed by order-list place:
// an order edit moves windows of the order list, which leaves runs of q ascending by one
// (zero bytes); the other direction (order-list place per build-order entry) measured 2.7x
// larger after zstd on an edited bunny (1,876 vs 702 bytes). Compressed when that is smaller.
enum : uint8_t { kBuildOrderIsOrder = 0, kBuildOrderPlaces = 1 };

void normalize_build_order(Hierarchy* h) {
  const uint32_t L = h->leaf_count;
  for (size_t i = 0; i < h->build_order.size(); ++i)
    if (h->build_order[i] != L + i) return;
  h->build_order.clear();
}

std::vector<uint8_t> write_build_order(const Hierarchy& h, bool stream_ids) {
  const uint32_t L = h.leaf_count, I = h.node_count - L;
  if (h.build_order.empty() && !stream_ids) return {};  // the id order: what a reader assumes
  auto built = [&](uint32_t i) { return h.build_order.empty() ? L + i : h.build_order[i]; };
  std::vector<uint32_t> built_place(I);  // per interior node: its place in the build order
  bool is_order = true, is_ids = true;
  for (uint32_t i = 0; i < I; ++i) {
    built_place[built(i) - L] = i;
    is_order = is_order && built(i) == h.order[i];
    is_ids = is_ids && built(i) == L + i;
  }
  if (stream_ids ? is_order : is_ids) return {};
  ByteWriter w;
  if (is_order) {
    w.u8(kBuildOrderIsOrder);
    return std::move(w.bytes);
  }
  w.u8(kBuildOrderPlaces);
  int64_t prev = -1;
  for (uint32_t j = 0; j < I; ++j) {
    const int64_t q = built_place[h.order[j] - L];
    w.svarint(q - prev - 1);
    prev = q;
  }
  return std::move(w.bytes);
}

Status add_build_order_section(const Hierarchy& h, bool stream_ids, int level, std::vector<SectionOut>* sections) {
  const std::vector<uint8_t> raw = write_build_order(h, stream_ids);
  if (raw.empty()) return Status::Ok();
  SectionOut z;
  SEMISIMP_RETURN_IF_ERROR(make_section(kSecBuildOrder, raw, true, level, &z));
  if (z.bytes.size() >= raw.size()) SEMISIMP_RETURN_IF_ERROR(make_section(kSecBuildOrder, raw, false, level, &z));
  sections->push_back(std::move(z));
  return Status::Ok();
}

Status read_build_order(std::span<const uint8_t> bytes, std::span<const uint32_t> order, std::vector<uint32_t>* out) {
  ByteReader r(bytes.data(), bytes.size());
  const uint8_t kind = r.u8();
  if (r.failed()) return make_error(StatusCode::kTruncated, "section BORD: empty (expected a kind byte)");
  const uint32_t I = uint32_t(order.size());
  out->clear();
  if (kind == kBuildOrderIsOrder) {
    SEMISIMP_RETURN_IF_ERROR(finish(r, "BORD"));
    out->assign(order.begin(), order.end());
  } else if (kind == kBuildOrderPlaces) {
    if (r.remaining() < I)  // one byte at least per entry
      return make_error(StatusCode::kTruncated, "section BORD: %u entries cannot fit in %zu bytes", I, r.remaining());
    std::vector<uint8_t> seen(I, 0);
    out->resize(I);
    int64_t prev = -1;
    for (uint32_t j = 0; j < I; ++j) {
      const int64_t d = r.svarint();
      if (r.failed()) return make_error(StatusCode::kTruncated, "section BORD: ends at entry %u of %u", j, I);
      if (d > int64_t(I) || d < -int64_t(I))  // also keeps prev + 1 + d from overflowing
        return make_error(StatusCode::kInvalidData, "section BORD: entry %u has a delta of %lld, beyond the %u places", j,
                          (long long)d, I);
      const int64_t q = prev + 1 + d;
      if (q < 0 || q >= int64_t(I))
        return make_error(StatusCode::kInvalidData, "section BORD: entry %u is build-order place %lld, expected [0, %u)", j,
                          (long long)q, I);
      if (seen[size_t(q)])
        return make_error(StatusCode::kInvalidData, "section BORD: entry %u repeats build-order place %lld (not a permutation)",
                          j, (long long)q);
      seen[size_t(q)] = 1;
      (*out)[size_t(q)] = order[j];
      prev = q;
    }
    SEMISIMP_RETURN_IF_ERROR(finish(r, "BORD"));
  } else {
    return make_error(StatusCode::kMalformed, "section BORD: kind %u, expected 0 (the order list) or 1 (places)", kind);
  }
  return Status::Ok();
}

}  // namespace semisimp::format::detail

namespace semisimp::format::detail {
namespace {

enum : uint32_t { kPacked = 1, kFlat = 2, kBoth = 3 };
struct Rule {
  uint32_t type;
  uint32_t layouts;
  uint32_t packed_flags;  // flags a section may carry in a packed file
  uint32_t flat_flags;    // ... in a flat file
  bool required;          // required in every file of its layouts (attributes: by mask)
};
constexpr uint32_t C = kSectionCompressed;
constexpr Rule kRules[] = {
    {kSecInfo, kBoth, 0, 0, true},          {kSecMeta, kBoth, C, C, true},
    {kSecMaterials, kBoth, C, C, true},     {kSecTextures, kBoth, C, C, false},
    {kSecPartitions, kBoth, C, C, false},   {kSecJournal, kBoth, C, C, false},
    {kSecQuadrics, kBoth, C, 0, false},     {kSecBuildOrder, kBoth, C, C, false},
    {kSecQuant, kPacked, 0, 0, false},
    {kSecSkeleton, kPacked, C, 0, true},    {kSecStream, kPacked, 0, 0, true},
    {kSecPositions, kFlat, 0, 0, true},     {kSecChildren, kFlat, 0, 0, true},
    {kSecParent, kFlat, 0, 0, true},        {kSecErrorBound, kFlat, 0, 0, true},
    {kSecQslim, kFlat, 0, 0, true},         {kSecSpheres, kFlat, 0, 0, true},
    {kSecCones, kFlat, 0, 0, true},         {kSecOrder, kFlat, 0, 0, true},
    {kSecWedgeNode, kFlat, 0, 0, true},     {kSecWedgeParent, kFlat, 0, 0, true},
    {kSecNormals, kFlat, 0, 0, false},      {kSecUV0, kFlat, 0, 0, false},
    {kSecUV1, kFlat, 0, 0, false},          {kSecColors, kFlat, 0, 0, false},
    {kSecJoints, kFlat, 0, 0, false},       {kSecWeights, kFlat, 0, 0, false},
    {kSecCorners, kFlat, 0, 0, true},       {kSecFaceMaterial, kFlat, 0, 0, true},
    {kSecFaceDeath, kFlat, 0, 0, true},
};
constexpr uint32_t kAttributeSections[6] = {kSecNormals, kSecUV0, kSecUV1, kSecColors, kSecJoints, kSecWeights};

}  // namespace

bool is_known_section(uint32_t type) {
  for (const Rule& r : kRules)
    if (r.type == type) return true;
  return false;
}

Status check_sections(const Container& c, bool flat, bool quantized, uint32_t attributes) {
  const uint32_t layout = flat ? kFlat : kPacked;
  const char* layout_name = flat ? "flat" : "packed";
  for (const SectionRef& s : c.sections) {
    const Rule* rule = nullptr;
    for (const Rule& r : kRules)
      if (r.type == s.type) rule = &r;
    if (!rule) continue;  // unknown: skipped (a newer minor version's section)
    const std::string name = type_name(s.type);
    if (!(rule->layouts & layout))
      return make_error(StatusCode::kMalformed, "section %s at byte %llu belongs to the %s layout, this file is %s",
                        name.c_str(), (unsigned long long)s.offset, flat ? "packed" : "flat", layout_name);
    const uint32_t allowed = flat ? rule->flat_flags : rule->packed_flags;
    if (s.flags & ~allowed)
      return make_error(StatusCode::kMalformed, "section %s at byte %llu: flags %08X not allowed (allowed: %08X)",
                        name.c_str(), (unsigned long long)s.offset, s.flags, allowed);
  }
  for (const Rule& r : kRules)
    if ((r.layouts & layout) && r.required && !c.find(r.type))
      return make_error(StatusCode::kMalformed, "%s file lacks its %s section", layout_name, type_name(r.type).c_str());
  if (!flat && quantized != (c.find(kSecQuant) != nullptr))
    return make_error(StatusCode::kMalformed, quantized ? "quantized file lacks its QUAN section"
                                                        : "exact (unquantized) file has a QUAN section");
  if (flat)
    for (int a = 0; a < 6; ++a) {
      const bool on = (attributes & kAttributeBits[a]) != 0;
      if (on != (c.find(kAttributeSections[a]) != nullptr))
        return make_error(StatusCode::kMalformed, on ? "flat file lacks section %s for its %s" : "flat file has section %s but no %s",
                          type_name(kAttributeSections[a]).c_str(), kAttributeNames[a]);
    }
  return Status::Ok();
}

}  // namespace semisimp::format::detail

namespace semisimp::format::detail {

Status read_common_sections(const Container& c, const DecodeOptions& o, uint32_t material_count, Asset* a) {
  std::vector<uint8_t> scratch;
  std::span<const uint8_t> p;
  SEMISIMP_RETURN_IF_ERROR(section_payload(*c.find(kSecMeta), o.max_decoded_bytes, &scratch, &p));
  SEMISIMP_RETURN_IF_ERROR(read_meta(p, &a->metadata));
  std::vector<uint64_t> texture_sizes;
  SEMISIMP_RETURN_IF_ERROR(section_payload(*c.find(kSecMaterials), o.max_decoded_bytes, &scratch, &p));
  SEMISIMP_RETURN_IF_ERROR(read_materials(p, material_count, &a->mesh.materials, &texture_sizes));
  if (const SectionRef* t = c.find(kSecTextures)) {
    SEMISIMP_RETURN_IF_ERROR(section_payload(*t, o.max_decoded_bytes, &scratch, &p));
    SEMISIMP_RETURN_IF_ERROR(read_textures(p, texture_sizes, &a->mesh.materials));
  } else {
    for (uint64_t s : texture_sizes)
      if (s) return make_error(StatusCode::kMalformed, "section MATL: materials declare texture bytes but there is no TEXS section");
  }
  if (const SectionRef* s = c.find(kSecPartitions)) {
    SEMISIMP_RETURN_IF_ERROR(section_payload(*s, o.max_decoded_bytes, &scratch, &p));
    SEMISIMP_RETURN_IF_ERROR(read_partitions(p, &a->partitions));
  }
  if (const SectionRef* s = c.find(kSecJournal)) {
    SEMISIMP_RETURN_IF_ERROR(section_payload(*s, o.max_decoded_bytes, &scratch, &p));
    a->journal.assign(reinterpret_cast<const char*>(p.data()), p.size());
  }
  return Status::Ok();
}

}  // namespace semisimp::format::detail
