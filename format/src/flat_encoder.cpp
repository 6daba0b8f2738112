// Flat layout writer: every array of the Asset as its own raw little-endian section, each
// aligned to 64 bytes, so that a memory-mapped file can be used in place (View) and the
// hot arrays start on cache lines. Exact: bytes are the Asset's bytes. Wedge attributes of
// mesh and interior wedges are concatenated into one array per attribute, indexed by
// wedge id, as a runtime wants them. The parent array is stored (unlike in the packed
// layout) because a runtime reading in place cannot recompute it without allocating.
#include "internal.h"

namespace semisimp::format::detail {
namespace {

template <class T>
SectionOut raw_section(uint32_t type, const std::vector<T>& a, const std::vector<T>* b = nullptr) {
  SectionOut s;
  s.type = type;
  const size_t bytes_a = a.size() * sizeof(T), bytes_b = b ? b->size() * sizeof(T) : 0;
  s.bytes.resize(bytes_a + bytes_b);
  if (bytes_a) std::memcpy(s.bytes.data(), a.data(), bytes_a);
  if (bytes_b) std::memcpy(s.bytes.data() + bytes_a, b->data(), bytes_b);
  return s;
}

SectionOut blob(uint32_t type, std::vector<uint8_t> bytes) {
  SectionOut s;
  s.type = type;
  s.bytes = std::move(bytes);
  return s;
}

}  // namespace

Status encode_flat(const Asset& a, std::vector<uint8_t>* out) {
  const Hierarchy& h = a.hierarchy;
  const WedgeAttributes &mw = a.mesh.wedges, &iw = h.interior_wedges;
  std::vector<SectionOut> s;
  s.push_back(blob(kSecInfo, write_info(info_of(a))));
  s.push_back(blob(kSecMeta, write_meta(a.metadata)));
  s.push_back(blob(kSecMaterials, write_materials(a.mesh.materials)));
  // Hot arrays first: a runtime touches these on every cut update.
  s.push_back(raw_section(kSecPositions, h.positions));
  s.push_back(raw_section(kSecChildren, h.children));
  s.push_back(raw_section(kSecParent, h.parent));
  s.push_back(raw_section(kSecErrorBound, h.error_bound));
  s.push_back(raw_section(kSecSpheres, h.spheres));
  s.push_back(raw_section(kSecCones, h.cones));
  s.push_back(raw_section(kSecOrder, h.order));
  s.push_back(raw_section(kSecQslim, h.qslim_error));
  s.push_back(raw_section(kSecWedgeNode, h.wedge_node));
  s.push_back(raw_section(kSecWedgeParent, h.wedge_parent));
  const uint32_t m = a.mesh.attributes;
  if (m & kAttrNormal) s.push_back(raw_section(kSecNormals, mw.normals, &iw.normals));
  if (m & kAttrUV0) s.push_back(raw_section(kSecUV0, mw.uv0, &iw.uv0));
  if (m & kAttrUV1) s.push_back(raw_section(kSecUV1, mw.uv1, &iw.uv1));
  if (m & kAttrColor) s.push_back(raw_section(kSecColors, mw.colors, &iw.colors));
  if (m & kAttrJoints) s.push_back(raw_section(kSecJoints, mw.joints, &iw.joints));
  if (m & kAttrWeights) s.push_back(raw_section(kSecWeights, mw.weights, &iw.weights));
  s.push_back(raw_section(kSecCorners, a.mesh.corners));
  s.push_back(raw_section(kSecFaceMaterial, a.mesh.face_material));
  s.push_back(raw_section(kSecFaceDeath, h.face_death));
  if (!h.quadrics.empty()) s.push_back(raw_section(kSecQuadrics, h.quadrics));
  SEMISIMP_RETURN_IF_ERROR(add_build_order_section(h, false, 9, &s));
  if (!a.partitions.empty()) s.push_back(blob(kSecPartitions, write_partitions(a.partitions)));
  if (!a.journal.empty()) s.push_back(blob(kSecJournal, std::vector<uint8_t>(a.journal.begin(), a.journal.end())));
  if (has_textures(a.mesh.materials)) s.push_back(blob(kSecTextures, write_textures(a.mesh.materials)));
  write_container(kFileFlat, s, kFlatAlignment, out);
  return Status::Ok();
}

}  // namespace semisimp::format::detail
