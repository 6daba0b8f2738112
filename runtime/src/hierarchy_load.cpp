// Loading a .lodh hierarchy for the runtime: decode (file or memory) or map a flat file in
// place, then derive, once, the arrays the cut machinery needs and the file does not store.
//
// Derived arrays (all O(nodes + wedges + faces) to build, flat, 32-bit):
//  * per node, in CSR, the faces whose death node it is: exactly the faces a split of the
//    node adds to the cut and its collapse removes (docs/hierarchy.md, face_death);
//  * per wedge, in CSR, its child wedges, and per wedge the interval of leaf-wedge ranks
//    below it (a depth-first numbering), so "is leaf wedge l below wedge w" is one
//    subtraction and one comparison; likewise leaf intervals for nodes;
//  * per node the half-angle of its normal cone (for the culling hysteresis).
// Parents have greater ids than their children (checked by the decoder), so every sweep is
// a single pass in id order, whatever the depth of the trees.
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <new>

#include "internal.h"

namespace semisimp::runtime {

const char* error_code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::kOk: return "ok";
    case ErrorCode::kIo: return "io";
    case ErrorCode::kInvalidFile: return "invalid_file";
    case ErrorCode::kInvalidArgument: return "invalid_argument";
    case ErrorCode::kOutOfMemory: return "out_of_memory";
    case ErrorCode::kInternal: return "internal";
  }
  return "unknown";
}

HierarchyData::~HierarchyData() {
  if (map_base) munmap(map_base, map_size);
}

std::string derive(HierarchyData& d) {
  const uint32_t N = d.N, W = d.W, F = d.F, L = d.L;
  // Faces added by each node's split.
  d.added_offset.assign(size_t(N) + 1, 0);
  d.root_faces = d.leaf_dead_faces = 0;
  for (uint32_t f = 0; f < F; ++f) {
    uint32_t n = d.face_death[f];
    if (n == kNone) ++d.root_faces;
    else if (n < L) ++d.leaf_dead_faces;
    else ++d.added_offset[n + 1];
  }
  for (uint32_t n = 0; n < N; ++n) d.added_offset[n + 1] += d.added_offset[n];
  d.added_faces.resize(d.added_offset[N]);
  {
    std::vector<uint32_t> cursor(d.added_offset.begin(), d.added_offset.end() - 1);
    for (uint32_t f = 0; f < F; ++f) {
      uint32_t n = d.face_death[f];
      if (n != kNone && n >= L) d.added_faces[cursor[n]++] = f;
    }
  }
  // Wedge children.
  d.wchild_offset.assign(size_t(W) + 1, 0);
  for (uint32_t w = 0; w < W; ++w)
    if (d.wedge_parent[w] != kNone) ++d.wchild_offset[d.wedge_parent[w] + 1];
  for (uint32_t w = 0; w < W; ++w) d.wchild_offset[w + 1] += d.wchild_offset[w];
  d.wchild.resize(d.wchild_offset[W]);
  {
    std::vector<uint32_t> cursor(d.wchild_offset.begin(), d.wchild_offset.end() - 1);
    for (uint32_t w = 0; w < W; ++w)
      if (d.wedge_parent[w] != kNone) d.wchild[cursor[d.wedge_parent[w]]++] = w;
  }
  // Depth-first leaf intervals: sizes bottom-up (ascending ids), starts top-down.
  auto intervals = [](uint32_t count, uint32_t leaves, std::span<const uint32_t> parent, std::vector<uint32_t>& lo,
                      std::vector<uint32_t>& span) {
    span.assign(count, 0);
    lo.assign(count, 0);
    for (uint32_t i = 0; i < leaves; ++i) span[i] = 1;
    for (uint32_t i = 0; i < count; ++i)
      if (parent[i] != kNone) span[parent[i]] += span[i];
    std::vector<uint32_t> cursor(count, 0);
    uint32_t next = 0;
    for (uint32_t i = count; i-- > 0;) {
      uint32_t p = parent[i];
      if (p == kNone) {
        lo[i] = next;
        next += span[i];
      } else {
        lo[i] = lo[p] + cursor[p];
        cursor[p] += span[i];
      }
    }
  };
  intervals(W, d.LW, d.wedge_parent, d.wedge_lo, d.wedge_span);
  intervals(N, L, d.parent, d.node_lo, d.node_span);
  d.cone_angle.resize(N);
  for (uint32_t n = 0; n < N; ++n) d.cone_angle[n] = std::acos(std::clamp(d.cones[4 * size_t(n) + 3], -1.0f, 1.0f));
  // Original face normals (snorm8), the orientation fold-over prevention keeps.
  d.face_normal.assign(F, 0);
  for (uint32_t f = 0; f < F; ++f) {
    const float* p[3];
    for (int k = 0; k < 3; ++k) p[k] = &d.positions[3 * size_t(d.wedge_node[d.corners[3 * size_t(f) + k]])];
    d.face_normal[f] = pack_normal(p[0], p[1], p[2]);
  }
  // Every interior wedge must hold leaf wedges (the interval test relies on it).
  for (uint32_t w = d.LW; w < W; ++w)
    if (d.wedge_span[w] == 0) return "wedge " + std::to_string(w) + " has no leaf wedge below it";
  return "";
}

namespace {

void set_layout(HierarchyData& d) {
  static const uint32_t widths[6] = {3, 2, 2, 4, 4, 4};
  d.stride = 3;
  for (int i = 0; i < 6; ++i) {
    if (d.attributes & (1u << i)) {
      d.attr_offset[i] = d.stride;
      d.stride += widths[i];
    } else {
      d.attr_offset[i] = kNone;
    }
  }
}

format::DecodeOptions decode_options(const LoadOptions& o) {
  format::DecodeOptions d;
  d.verify_checksums = o.verify_checksums;
  d.max_decoded_bytes = o.max_decoded_bytes;
  return d;
}

Status finish(std::unique_ptr<HierarchyData> d, const std::string& what, const LoadOptions& options,
              std::shared_ptr<const Hierarchy>* out) {
  set_layout(*d);
  std::string e = derive(*d);
  if (!e.empty()) return Status(ErrorCode::kInvalidFile, what + ": " + e);
  if (options.lod_position_tables) build_position_tables(*d);
  if (options.cluster_max_leaves) build_cluster_tables(*d, options.cluster_max_leaves);
  *out = std::make_shared<const Hierarchy>(std::move(d));
  return Status();
}

Status from_asset(format::Asset asset, const std::string& what, const LoadOptions& options,
                  std::shared_ptr<const Hierarchy>* out) {
  auto d = std::make_unique<HierarchyData>();
  d->asset = std::move(asset);
  const format::Mesh& m = d->asset.mesh;
  const format::Hierarchy& h = d->asset.hierarchy;
  d->L = h.leaf_count;
  d->N = h.node_count;
  d->W = h.wedge_count();
  d->LW = m.wedge_count();
  d->F = m.face_count();
  d->attributes = m.attributes;
  d->positions = h.positions;
  d->error_bound = h.error_bound;
  d->spheres = h.spheres;
  d->cones = h.cones;
  d->children = h.children;
  d->parent = h.parent;
  d->order = h.order;
  d->wedge_node = h.wedge_node;
  d->wedge_parent = h.wedge_parent;
  d->corners = m.corners;
  d->face_material = m.face_material;
  d->face_death = h.face_death;
  const std::vector<float>* mesh_attr[5] = {&m.wedges.normals, &m.wedges.uv0, &m.wedges.uv1, &m.wedges.colors,
                                            &m.wedges.weights};
  const std::vector<float>* int_attr[5] = {&h.interior_wedges.normals, &h.interior_wedges.uv0,
                                           &h.interior_wedges.uv1, &h.interior_wedges.colors,
                                           &h.interior_wedges.weights};
  for (int i = 0; i < 5; ++i) {
    d->attr_store[i] = *mesh_attr[i];
    d->attr_store[i].insert(d->attr_store[i].end(), int_attr[i]->begin(), int_attr[i]->end());
  }
  d->joint_store = m.wedges.joints;
  d->joint_store.insert(d->joint_store.end(), h.interior_wedges.joints.begin(), h.interior_wedges.joints.end());
  d->normals = d->attr_store[0];
  d->uv0 = d->attr_store[1];
  d->uv1 = d->attr_store[2];
  d->colors = d->attr_store[3];
  d->weights = d->attr_store[4];
  d->joints = d->joint_store;
  return finish(std::move(d), what, options, out);
}

Status decode_bytes(const uint8_t* data, size_t size, const std::string& what, const LoadOptions& options,
                    std::shared_ptr<const Hierarchy>* out) {
  format::StatusOr<format::Asset> asset = format::decode(data, size, decode_options(options));
  if (!asset.ok()) {
    const format::Status& s = asset.status();
    if (s.code() == format::StatusCode::kLimitExceeded)
      return Status(ErrorCode::kOutOfMemory, what + ": " + s.to_string());
    return Status(ErrorCode::kInvalidFile, what + ": " + s.to_string());
  }
  return from_asset(std::move(asset).value(), what, options, out);
}

template <class F>
Status guarded(const std::string& what, std::shared_ptr<const Hierarchy>* out, F&& body) {
  if (!out) return Status(ErrorCode::kInvalidArgument, what + ": null output pointer");
  out->reset();
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::kOutOfMemory, what + ": out of memory");
  } catch (const std::exception& e) {
    return Status(ErrorCode::kInternal, what + ": unexpected exception: " + e.what());
  } catch (...) {
    return Status(ErrorCode::kInternal, what + ": unexpected exception");
  }
}

std::string errno_text() { return std::strerror(errno); }

}  // namespace

Status load_memory(const uint8_t* data, size_t size, std::shared_ptr<const Hierarchy>* out,
                   const LoadOptions& options) {
  return guarded("load_memory", out, [&]() -> Status {
    if (!data && size) return Status(ErrorCode::kInvalidArgument, "load_memory: null data with a non-zero size");
    static const uint8_t empty = 0;
    return decode_bytes(data ? data : &empty, size, "load_memory", options, out);
  });
}

Status load_file(const std::string& path, std::shared_ptr<const Hierarchy>* out, const LoadOptions& options) {
  const std::string what = "load_file '" + path + "'";
  return guarded(what, out, [&]() -> Status {
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return Status(ErrorCode::kIo, what + ": cannot open: " + errno_text());
    std::vector<uint8_t> bytes;
    uint8_t buf[1 << 16];
    size_t got;
    while ((got = std::fread(buf, 1, sizeof buf, f)) > 0) bytes.insert(bytes.end(), buf, buf + got);
    bool failed = std::ferror(f) != 0;
    std::fclose(f);
    if (failed) return Status(ErrorCode::kIo, what + ": read error");
    return decode_bytes(bytes.data(), bytes.size(), what, options, out);
  });
}

Status map_file(const std::string& path, std::shared_ptr<const Hierarchy>* out, const LoadOptions& options) {
  const std::string what = "map_file '" + path + "'";
  return guarded(what, out, [&]() -> Status {
    int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return Status(ErrorCode::kIo, what + ": cannot open: " + errno_text());
    struct stat st {};
    if (fstat(fd, &st) != 0) {
      ::close(fd);
      return Status(ErrorCode::kIo, what + ": cannot stat: " + errno_text());
    }
    size_t size = size_t(st.st_size);
    if (size == 0) {
      ::close(fd);
      return Status(ErrorCode::kInvalidFile, what + ": truncated: the file is empty");
    }
    void* base = mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
    ::close(fd);
    if (base == MAP_FAILED) return Status(ErrorCode::kIo, what + ": cannot map: " + errno_text());
    auto d = std::make_unique<HierarchyData>();
    d->map_base = base;  // unmapped by ~HierarchyData on every path below
    d->map_size = size;
    const uint8_t* bytes = static_cast<const uint8_t*>(base);
    format::StatusOr<format::FileInfo> info = format::read_info(bytes, size);
    if (!info.ok()) return Status(ErrorCode::kInvalidFile, what + ": " + info.status().to_string());
    if (info->layout != format::Layout::kFlat) {
      Status s = decode_bytes(bytes, size, what, options, out);
      return s;  // d (and the mapping) released here
    }
    format::StatusOr<format::View> view = format::View::open(bytes, size, decode_options(options));
    if (!view.ok()) return Status(ErrorCode::kInvalidFile, what + ": " + view.status().to_string());
    const format::View& v = *view;
    d->L = v.leaf_count();
    d->N = v.node_count();
    d->W = v.wedge_count();
    d->LW = v.mesh_wedge_count();
    d->F = v.face_count();
    d->attributes = v.attributes();
    d->positions = v.positions();
    d->error_bound = v.error_bound();
    d->spheres = v.spheres();
    d->cones = v.cones();
    d->children = v.children();
    d->parent = v.parent();
    d->order = v.order();
    d->wedge_node = v.wedge_node();
    d->wedge_parent = v.wedge_parent();
    d->corners = v.corners();
    d->face_material = v.face_material();
    d->face_death = v.face_death();
    d->normals = v.normals();
    d->uv0 = v.uv0();
    d->uv1 = v.uv1();
    d->colors = v.colors();
    d->weights = v.weights();
    d->joints = v.joints();
    return finish(std::move(d), what, options, out);
  });
}

// ---------------------------------------------------------------------------------------
// Hierarchy accessors
// ---------------------------------------------------------------------------------------

Hierarchy::Hierarchy(std::unique_ptr<HierarchyData> d) : d_(std::move(d)) {}
Hierarchy::~Hierarchy() = default;
uint32_t Hierarchy::leaf_count() const { return d_->L; }
uint32_t Hierarchy::node_count() const { return d_->N; }
uint32_t Hierarchy::interior_count() const { return d_->N - d_->L; }
uint32_t Hierarchy::face_count() const { return d_->F; }
uint32_t Hierarchy::wedge_count() const { return d_->W; }
uint32_t Hierarchy::leaf_wedge_count() const { return d_->LW; }
uint32_t Hierarchy::attributes() const { return d_->attributes; }
bool Hierarchy::mapped() const { return d_->map_base != nullptr; }
uint32_t Hierarchy::vertex_stride() const { return d_->stride; }
uint32_t Hierarchy::attribute_offset(Attribute a) const {
  for (int i = 0; i < 6; ++i)
    if (uint32_t(a) == (1u << i)) return d_->attr_offset[i];
  return kNone;
}
std::span<const uint32_t> Hierarchy::order() const { return d_->order; }
std::span<const uint32_t> Hierarchy::parent() const { return d_->parent; }
std::span<const uint32_t> Hierarchy::children() const { return d_->children; }
std::span<const float> Hierarchy::error_bound() const { return d_->error_bound; }
std::span<const uint32_t> Hierarchy::face_material() const { return d_->face_material; }

uint32_t Hierarchy::faces_at_position(uint32_t k) const {
  const HierarchyData& d = *d_;
  uint32_t faces = d.F - d.leaf_dead_faces;
  k = std::min<uint32_t>(k, uint32_t(d.order.size()));
  for (uint32_t i = 0; i < k; ++i) faces -= d.added_count(d.order[i]);
  return faces;
}

size_t Hierarchy::memory_bytes() const {
  const HierarchyData& d = *d_;
  size_t b = 0;
  auto add = [&](const auto& v) { b += v.size() * sizeof(v[0]); };
  if (!d.map_base) {
    b += (d.positions.size() + d.error_bound.size() + d.spheres.size() + d.cones.size()) * 4;
    b += (d.children.size() + d.parent.size() + d.order.size() + d.wedge_node.size() + d.wedge_parent.size()) * 4;
    b += (d.corners.size() + d.face_material.size() + d.face_death.size()) * 4;
    for (const auto& v : d.attr_store) add(v);
    add(d.joint_store);
  }
  add(d.added_offset);
  add(d.added_faces);
  add(d.wchild_offset);
  add(d.wchild);
  add(d.wedge_lo);
  add(d.wedge_span);
  add(d.node_lo);
  add(d.node_span);
  add(d.cone_angle);
  add(d.face_normal);
  b += position_tables_bytes(d);
  b += cluster_tables_bytes(d);
  return b;
}

}  // namespace semisimp::runtime
