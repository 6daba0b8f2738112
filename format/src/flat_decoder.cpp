// Flat layout reader: decode (copy into an Asset) and View (spans into the buffer).
//
// Both locate every array the same way — the section must exist (per the INFO counts and
// attribute mask) and hold exactly count × components × element bytes — and then run the
// shared validators, so a View is as trustworthy as a decoded Asset. decode() copies with
// memcpy and so accepts any buffer alignment; View needs an 8-aligned buffer (the
// container aligns every section to 8 bytes in the file, 64 when written by this library),
// which makes every span properly aligned for its element type.
#include "internal.h"

namespace semisimp::format {

namespace detail {
namespace {

struct Located {
  const uint8_t* data = nullptr;
  uint64_t count = 0;  // elements of type T
};

template <class T>
Status locate(const Container& c, uint32_t type, uint64_t count, Located* out) {
  const SectionRef* s = c.find(type);
  if (!s) {
    if (count == 0) { *out = Located(); return Status::Ok(); }
    return make_error(StatusCode::kMalformed, "flat file lacks its %s section", type_name(type).c_str());
  }
  if (s->size != count * sizeof(T))
    return make_error(StatusCode::kInvalidData, "section %s at byte %llu: %llu bytes, expected %llu (%llu × %zu)",
                      type_name(type).c_str(), (unsigned long long)s->offset, (unsigned long long)s->size,
                      (unsigned long long)(count * sizeof(T)), (unsigned long long)count, sizeof(T));
  out->data = s->data;
  out->count = count;
  return Status::Ok();
}

struct FlatFile {
  Container container;
  Info info;
  Located positions, children, parent, error_bound, qslim, spheres, cones, order, wedge_node, wedge_parent;
  Located attr[6], quadrics, corners, face_material, face_death;
};

constexpr uint32_t kAttributeSections[6] = {kSecNormals, kSecUV0, kSecUV1, kSecColors, kSecJoints, kSecWeights};

Status open_flat(const uint8_t* data, size_t size, const DecodeOptions& o, FlatFile* f) {
  SEMISIMP_RETURN_IF_ERROR(parse_container(data, size, false, &f->container));
  const Container& c = f->container;
  if (!(c.file_flags & kFileFlat))
    return make_error(StatusCode::kInvalidArgument, "file is in the packed layout; a View needs a flat file (decode it instead)");
  if (o.verify_checksums)
    for (const SectionRef& s : c.sections) SEMISIMP_RETURN_IF_ERROR(verify_section(s));
  const SectionRef* info = c.find(kSecInfo);
  if (!info) return make_error(StatusCode::kMalformed, "flat file lacks its INFO section");
  if (info->flags != 0) return make_error(StatusCode::kMalformed, "section INFO: flags %08X, expected 0", info->flags);
  SEMISIMP_RETURN_IF_ERROR(read_info_section(std::span<const uint8_t>(info->data, size_t(info->size)), &f->info));
  SEMISIMP_RETURN_IF_ERROR(check_sections(c, true, false, f->info.attributes));
  const Info& i = f->info;
  const uint64_t N = i.node_count, W = i.wedge_count, F = i.face_count;
  SEMISIMP_RETURN_IF_ERROR(locate<float>(c, kSecPositions, 3 * N, &f->positions));
  SEMISIMP_RETURN_IF_ERROR(locate<uint32_t>(c, kSecChildren, 2 * N, &f->children));
  SEMISIMP_RETURN_IF_ERROR(locate<uint32_t>(c, kSecParent, N, &f->parent));
  SEMISIMP_RETURN_IF_ERROR(locate<float>(c, kSecErrorBound, N, &f->error_bound));
  SEMISIMP_RETURN_IF_ERROR(locate<float>(c, kSecQslim, N, &f->qslim));
  SEMISIMP_RETURN_IF_ERROR(locate<float>(c, kSecSpheres, 4 * N, &f->spheres));
  SEMISIMP_RETURN_IF_ERROR(locate<float>(c, kSecCones, 4 * N, &f->cones));
  SEMISIMP_RETURN_IF_ERROR(locate<uint32_t>(c, kSecOrder, N - i.leaf_count, &f->order));
  SEMISIMP_RETURN_IF_ERROR(locate<uint32_t>(c, kSecWedgeNode, W, &f->wedge_node));
  SEMISIMP_RETURN_IF_ERROR(locate<uint32_t>(c, kSecWedgeParent, W, &f->wedge_parent));
  for (int a = 0; a < 6; ++a)
    if (i.attributes & kAttributeBits[a]) {
      if (a == 4) SEMISIMP_RETURN_IF_ERROR(locate<uint16_t>(c, kAttributeSections[a], W * 4, &f->attr[a]));
      else SEMISIMP_RETURN_IF_ERROR(locate<float>(c, kAttributeSections[a], W * kAttributeComponents[a], &f->attr[a]));
    }
  if (c.find(kSecQuadrics)) SEMISIMP_RETURN_IF_ERROR(locate<double>(c, kSecQuadrics, 10 * N, &f->quadrics));
  SEMISIMP_RETURN_IF_ERROR(locate<uint32_t>(c, kSecCorners, 3 * F, &f->corners));
  SEMISIMP_RETURN_IF_ERROR(locate<uint32_t>(c, kSecFaceMaterial, F, &f->face_material));
  SEMISIMP_RETURN_IF_ERROR(locate<uint32_t>(c, kSecFaceDeath, F, &f->face_death));
  return Status::Ok();
}

template <class T>
void copy_out(const Located& l, std::vector<T>* out, uint64_t first = 0, uint64_t count = ~uint64_t(0)) {
  if (count == ~uint64_t(0)) count = l.count - first;
  out->resize(size_t(count));
  if (count) std::memcpy(out->data(), l.data + first * sizeof(T), size_t(count * sizeof(T)));
}

template <class T>
std::span<const T> span_of(const Located& l) {
  return std::span<const T>(reinterpret_cast<const T*>(l.data), size_t(l.count));
}

/// BORD, when present, into *out (checksum verified by open_flat).
Status read_flat_build_order(const FlatFile& f, const DecodeOptions& o, std::vector<uint32_t>* out) {
  out->clear();
  const SectionRef* s = f.container.find(kSecBuildOrder);
  if (!s) return Status::Ok();
  std::vector<uint8_t> scratch;
  std::span<const uint8_t> p;
  SEMISIMP_RETURN_IF_ERROR(section_payload(*s, o.max_decoded_bytes, &scratch, &p));
  return read_build_order(p, span_of<uint32_t>(f.order), out);
}

}  // namespace


Status decode_flat(const uint8_t* data, size_t size, const DecodeOptions& o, Asset* a) {
  FlatFile f;
  SEMISIMP_RETURN_IF_ERROR(open_flat(data, size, o, &f));
  const Info& i = f.info;
  uint64_t need = i.decoded_bytes() + f.quadrics.count * 8;
  if (need > o.max_decoded_bytes)
    return make_error(StatusCode::kLimitExceeded, "decoded asset would take %llu bytes, the limit is %llu",
                      (unsigned long long)need, (unsigned long long)o.max_decoded_bytes);
  Hierarchy& h = a->hierarchy;
  Mesh& m = a->mesh;
  h.leaf_count = i.leaf_count;
  h.node_count = i.node_count;
  m.attributes = i.attributes;
  copy_out(f.positions, &h.positions);
  copy_out(f.positions, &m.positions, 0, 3 * uint64_t(i.leaf_count));
  copy_out(f.children, &h.children);
  copy_out(f.parent, &h.parent);
  copy_out(f.error_bound, &h.error_bound);
  copy_out(f.qslim, &h.qslim_error);
  copy_out(f.spheres, &h.spheres);
  copy_out(f.cones, &h.cones);
  copy_out(f.order, &h.order);
  copy_out(f.wedge_node, &h.wedge_node);
  copy_out(f.wedge_node, &m.wedge_vertex, 0, i.mesh_wedge_count);
  copy_out(f.wedge_parent, &h.wedge_parent);
  if (f.quadrics.count) copy_out(f.quadrics, &h.quadrics);
  copy_out(f.corners, &m.corners);
  copy_out(f.face_material, &m.face_material);
  copy_out(f.face_death, &h.face_death);
  std::vector<float>* mesh_attr[6] = {&m.wedges.normals, &m.wedges.uv0, &m.wedges.uv1, &m.wedges.colors, nullptr, &m.wedges.weights};
  std::vector<float>* int_attr[6] = {&h.interior_wedges.normals, &h.interior_wedges.uv0, &h.interior_wedges.uv1,
                                     &h.interior_wedges.colors, nullptr, &h.interior_wedges.weights};
  for (int k = 0; k < 6; ++k) {
    if (!(i.attributes & kAttributeBits[k])) continue;
    const uint64_t split = uint64_t(i.mesh_wedge_count) * kAttributeComponents[k];
    if (k == 4) {
      copy_out(f.attr[k], &m.wedges.joints, 0, split);
      copy_out(f.attr[k], &h.interior_wedges.joints, split);
    } else {
      copy_out(f.attr[k], mesh_attr[k], 0, split);
      copy_out(f.attr[k], int_attr[k], split);
    }
  }
  SEMISIMP_RETURN_IF_ERROR(read_common_sections(f.container, o, i.material_count, a));
  SEMISIMP_RETURN_IF_ERROR(read_flat_build_order(f, o, &h.build_order));
  normalize_build_order(&h);
  return validate(*a);
}

}  // namespace detail

struct ViewAccess {
  static Status open(const uint8_t* data, size_t size, const DecodeOptions& o, View* v) {
    using namespace detail;
    if (reinterpret_cast<uintptr_t>(data) % 8 != 0)
      return make_error(StatusCode::kInvalidArgument, "View needs an 8-byte aligned buffer (got address %% 8 == %u)",
                        unsigned(reinterpret_cast<uintptr_t>(data) % 8));
    FlatFile f;
    SEMISIMP_RETURN_IF_ERROR(open_flat(data, size, o, &f));
    const Info& i = f.info;
    v->leaf_count_ = i.leaf_count;
    v->node_count_ = i.node_count;
    v->mesh_wedge_count_ = i.mesh_wedge_count;
    v->wedge_count_ = i.wedge_count;
    v->face_count_ = i.face_count;
    v->material_count_ = i.material_count;
    v->attributes_ = i.attributes;
    v->positions_ = span_of<float>(f.positions);
    v->children_ = span_of<uint32_t>(f.children);
    v->parent_ = span_of<uint32_t>(f.parent);
    v->error_bound_ = span_of<float>(f.error_bound);
    v->qslim_error_ = span_of<float>(f.qslim);
    v->spheres_ = span_of<float>(f.spheres);
    v->cones_ = span_of<float>(f.cones);
    v->order_ = span_of<uint32_t>(f.order);
    v->wedge_node_ = span_of<uint32_t>(f.wedge_node);
    v->wedge_parent_ = span_of<uint32_t>(f.wedge_parent);
    v->quadrics_ = span_of<double>(f.quadrics);
    v->normals_ = span_of<float>(f.attr[0]);
    v->uv0_ = span_of<float>(f.attr[1]);
    v->uv1_ = span_of<float>(f.attr[2]);
    v->colors_ = span_of<float>(f.attr[3]);
    v->joints_ = span_of<uint16_t>(f.attr[4]);
    v->weights_ = span_of<float>(f.attr[5]);
    v->corners_ = span_of<uint32_t>(f.corners);
    v->face_material_ = span_of<uint32_t>(f.face_material);
    v->face_death_ = span_of<uint32_t>(f.face_death);

    Core core;
    core.leaf_count = i.leaf_count;
    core.node_count = i.node_count;
    core.mesh_wedge_count = i.mesh_wedge_count;
    core.wedge_count = i.wedge_count;
    core.face_count = i.face_count;
    core.material_count = i.material_count;
    core.attributes = i.attributes;
    core.children = v->children_;
    core.parent = v->parent_;
    core.order = v->order_;
    core.wedge_node = v->wedge_node_;
    core.wedge_parent = v->wedge_parent_;
    core.corners = v->corners_;
    core.face_material = v->face_material_;
    core.face_death = v->face_death_;
    core.positions = v->positions_;
    core.error_bound = v->error_bound_;
    core.qslim_error = v->qslim_error_;
    core.spheres = v->spheres_;
    core.cones = v->cones_;
    core.quadrics = v->quadrics_;
    core.attr_f[0][0] = v->normals_;
    core.attr_f[1][0] = v->uv0_;
    core.attr_f[2][0] = v->uv1_;
    core.attr_f[3][0] = v->colors_;
    core.attr_f[5][0] = v->weights_;
    core.joints[0] = v->joints_;
    SEMISIMP_RETURN_IF_ERROR(validate_structure(core));
    SEMISIMP_RETURN_IF_ERROR(validate_values(core));
    // The small sections are not exposed, but must be as valid as decode() requires.
    Asset blobs;
    SEMISIMP_RETURN_IF_ERROR(read_common_sections(f.container, o, i.material_count, &blobs));
    SEMISIMP_RETURN_IF_ERROR(validate_materials(blobs.mesh.materials));
    SEMISIMP_RETURN_IF_ERROR(validate_partitions(blobs.partitions, i.face_count, i.node_count));
    SEMISIMP_RETURN_IF_ERROR(validate_utf8(blobs.journal, "journal"));
    SEMISIMP_RETURN_IF_ERROR(validate_utf8(blobs.metadata.build_options, "build options"));
    std::vector<uint32_t> build_order;  // not exposed either (tools decode), but checked
    SEMISIMP_RETURN_IF_ERROR(read_flat_build_order(f, o, &build_order));
    SEMISIMP_RETURN_IF_ERROR(validate_build_order(i.leaf_count, i.node_count, v->children_, build_order));
    return Status::Ok();
  }
};

StatusOr<View> View::open(const uint8_t* data, size_t size, const DecodeOptions& options) {
  View v;
  try {
    Status s = ViewAccess::open(data, size, options, &v);
    if (!s.ok()) return s;
  } catch (const std::bad_alloc&) {
    return detail::make_error(StatusCode::kLimitExceeded, "out of memory while opening a View");
  }
  return v;
}

}  // namespace semisimp::format
