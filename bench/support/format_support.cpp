// The Asset of a mesh and its hierarchy, its stripped variants, and the byte layout of an
// encoded file read back from the section table and the STRM chunks (docs/format.md §1 and
// "Packed layout sections"). Everything here only reads files the format library wrote and
// already decoded, so the parsing checks nothing beyond staying inside the buffer.
#include "format_support.h"

#include <zstd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

namespace semisimp::bench {

namespace {

template <class T>
uint64_t bytes_of(const std::vector<T>& v) {
  return uint64_t(v.size()) * sizeof(T);
}

uint64_t bytes_of(const format::WedgeAttributes& a) {
  return bytes_of(a.normals) + bytes_of(a.uv0) + bytes_of(a.uv1) + bytes_of(a.colors) + bytes_of(a.joints) +
         bytes_of(a.weights);
}

template <class T>
T read_le(const std::vector<uint8_t>& b, uint64_t at) {
  T v{};
  if (at + sizeof(T) <= b.size()) std::memcpy(&v, b.data() + at, sizeof(T));
  return v;
}

}  // namespace

format::Asset make_asset(const Mesh& mesh, const Hierarchy& h) {
  format::Asset asset;
  make_lodh_asset(mesh, h, LodhWriteOptions{}, &asset);
  return asset;
}

uint64_t decoded_bytes(const format::Asset& a) {
  const format::Mesh& m = a.mesh;
  const format::Hierarchy& h = a.hierarchy;
  uint64_t n = bytes_of(m.positions) + bytes_of(m.wedge_vertex) + bytes_of(m.wedges) + bytes_of(m.corners) +
               bytes_of(m.face_material);
  for (const format::Material& mat : m.materials)
    n += sizeof mat.base_color + 2 * sizeof(float) + 1 + sizeof(uint32_t) + mat.name.size() + mat.texture_uri.size() +
         mat.texture_mime.size() + mat.texture_data.size();
  n += bytes_of(h.children) + bytes_of(h.parent) + bytes_of(h.positions) + bytes_of(h.error_bound) +
       bytes_of(h.qslim_error) + bytes_of(h.spheres) + bytes_of(h.cones) + bytes_of(h.quadrics) +
       bytes_of(h.wedge_node) + bytes_of(h.wedge_parent) + bytes_of(h.interior_wedges) + bytes_of(h.face_death) +
       bytes_of(h.order);
  for (const format::Partition& p : a.partitions) n += p.name.size() + sizeof p.kind + bytes_of(p.ids);
  n += a.journal.size() + a.metadata.source_name.size() + a.metadata.build_options.size() +
       a.metadata.tool_version.size();
  return n;
}

format::Asset core_asset(const format::Asset& full) {
  format::Asset a;
  const uint32_t leaves = full.hierarchy.leaf_count, nodes = full.hierarchy.node_count;
  a.mesh.positions = full.mesh.positions;
  a.mesh.wedge_vertex.resize(leaves);
  for (uint32_t v = 0; v < leaves; ++v) a.mesh.wedge_vertex[v] = v;
  a.mesh.corners.resize(full.mesh.corners.size());
  for (size_t c = 0; c < a.mesh.corners.size(); ++c) a.mesh.corners[c] = full.mesh.wedge_vertex[full.mesh.corners[c]];
  a.mesh.face_material.assign(full.mesh.face_material.size(), 0);
  a.mesh.materials.resize(1);

  format::Hierarchy& h = a.hierarchy;
  const format::Hierarchy& fh = full.hierarchy;
  h.leaf_count = leaves;
  h.node_count = nodes;
  h.children = fh.children;
  h.parent = fh.parent;
  h.positions = fh.positions;
  h.error_bound = fh.error_bound;
  h.qslim_error.assign(nodes, 0.0f);
  h.spheres.resize(4 * size_t(nodes));
  h.cones.resize(4 * size_t(nodes));
  for (size_t n = 0; n < nodes; ++n) {
    for (int k = 0; k < 3; ++k) h.spheres[4 * n + k] = fh.positions[3 * n + k];
    h.spheres[4 * n + 3] = 0.0f;
    h.cones[4 * n + 0] = 0.0f;
    h.cones[4 * n + 1] = 0.0f;
    h.cones[4 * n + 2] = 1.0f;
    h.cones[4 * n + 3] = -1.0f;
  }
  h.wedge_node.resize(nodes);
  for (uint32_t n = 0; n < nodes; ++n) h.wedge_node[n] = n;
  h.wedge_parent = fh.parent;
  h.face_death = fh.face_death;
  h.order = fh.order;
  return a;
}

format::Asset without_errors(const format::Asset& core) {
  format::Asset a = core;
  std::fill(a.hierarchy.error_bound.begin(), a.hierarchy.error_bound.end(), 0.0f);
  return a;
}

format::Asset without_positions(const format::Asset& core) {
  format::Asset a = core;
  std::fill(a.mesh.positions.begin(), a.mesh.positions.end(), 0.0f);
  std::fill(a.hierarchy.positions.begin(), a.hierarchy.positions.end(), 0.0f);
  for (size_t i = 0; i < a.hierarchy.spheres.size(); i += 4)
    for (int k = 0; k < 3; ++k) a.hierarchy.spheres[i + k] = 0.0f;
  return a;
}

format::Asset without_faces(const format::Asset& core) {
  format::Asset a = core;
  a.mesh.corners.clear();
  a.mesh.face_material.clear();
  a.hierarchy.face_death.clear();
  return a;
}

format::Asset without_hierarchy(const format::Asset& core) {
  format::Asset a = core;
  format::Hierarchy& h = a.hierarchy;
  const uint32_t leaves = h.leaf_count;
  h.node_count = leaves;
  h.children.assign(2 * size_t(leaves), format::kNone);
  h.parent.assign(leaves, format::kNone);
  h.positions.resize(3 * size_t(leaves));
  h.error_bound.resize(leaves);
  h.qslim_error.resize(leaves);
  h.spheres.resize(4 * size_t(leaves));
  h.cones.resize(4 * size_t(leaves));
  h.wedge_node.resize(leaves);
  h.wedge_parent.assign(leaves, format::kNone);
  h.face_death.assign(h.face_death.size(), format::kNone);
  h.order.clear();
  return a;
}

format::Asset with_spheres(const format::Asset& core, const format::Asset& full) {
  format::Asset a = core;
  a.hierarchy.spheres = full.hierarchy.spheres;
  return a;
}

format::Asset with_cones(const format::Asset& core, const format::Asset& full) {
  format::Asset a = core;
  a.hierarchy.cones = full.hierarchy.cones;
  return a;
}

format::Asset with_qslim_error(const format::Asset& core, const format::Asset& full) {
  format::Asset a = core;
  a.hierarchy.qslim_error = full.hierarchy.qslim_error;
  return a;
}

format::Asset with_wedges(const format::Asset& core, const format::Asset& full) {
  format::Asset a = core;
  a.mesh.wedge_vertex = full.mesh.wedge_vertex;
  a.mesh.corners = full.mesh.corners;
  a.hierarchy.wedge_node = full.hierarchy.wedge_node;
  a.hierarchy.wedge_parent = full.hierarchy.wedge_parent;
  return a;
}

std::vector<SectionSize> section_sizes(const std::vector<uint8_t>& file) {
  std::vector<SectionSize> out;
  const uint32_t count = read_le<uint32_t>(file, 20);
  const uint64_t table = read_le<uint64_t>(file, 24);
  for (uint32_t i = 0; i < count; ++i) {
    const uint64_t e = table + 32 * uint64_t(i);
    if (e + 32 > file.size()) break;
    SectionSize s;
    s.type.assign(reinterpret_cast<const char*>(file.data() + e), 4);
    s.stored = read_le<uint64_t>(file, e + 16);
    out.push_back(std::move(s));
  }
  return out;
}

const char* StreamSizes::name(int stream) {
  static const char* const kNames[kCount] = {
      "positions",  "error bounds", "qslim errors", "spheres",     "cones",        "normals",
      "uv0",        "uv1",          "colors",       "joints",      "weights",      "face groups",
      "face ids",   "face symbols", "face corners", "face materials", "position high", "interior errors",
      "corner ranks", "corner deltas", "compact"};
  return stream >= 0 && stream < kCount ? kNames[stream] : "?";
}

StreamSizes stream_sizes(const std::vector<uint8_t>& file, int zstd_level) {
  StreamSizes out;
  const uint32_t count = read_le<uint32_t>(file, 20);
  const uint64_t table = read_le<uint64_t>(file, 24);
  uint64_t at = 0, size = 0;
  for (uint32_t i = 0; i < count; ++i) {
    const uint64_t e = table + 32 * uint64_t(i);
    if (e + 32 <= file.size() && std::memcmp(file.data() + e, "STRM", 4) == 0) {
      at = read_le<uint64_t>(file, e + 8);
      size = read_le<uint64_t>(file, e + 16);
    }
  }
  if (size == 0 || at + size > file.size()) return out;
  // File flag bit 3: compact (21 streams); bit 2: streaming ids (20).
  const uint32_t flags = read_le<uint32_t>(file, 16);
  const int streams = (flags & 8u) ? 21 : (flags & 4u) ? 20 : 16;
  out.chunks = read_le<uint32_t>(file, at);
  out.chunk_table = 4 + 20 * uint64_t(out.chunks) + 4;
  uint64_t frame = at + out.chunk_table;
  std::vector<uint8_t> raw, packed;
  for (uint32_t c = 0; c < out.chunks; ++c) {
    const uint64_t entry = at + 4 + 20 * uint64_t(c);
    const uint32_t raw_size = read_le<uint32_t>(file, entry + 8);
    const uint32_t stored = read_le<uint32_t>(file, entry + 12);
    if (frame + stored > at + size) break;
    raw.resize(raw_size);
    const size_t got = ZSTD_decompress(raw.data(), raw.size(), file.data() + frame, stored);
    frame += stored;
    out.frames += stored;
    if (ZSTD_isError(got) || got != raw_size || raw_size < 4 * uint64_t(streams)) continue;
    uint64_t offset = 4 * uint64_t(streams);
    for (int s = 0; s < streams; ++s) {
      uint32_t n = 0;
      std::memcpy(&n, raw.data() + 4 * s, 4);
      if (offset + n > raw.size()) break;
      out.raw[s] += n;
      if (n > 0) {
        packed.resize(ZSTD_compressBound(n));
        const size_t z = ZSTD_compress(packed.data(), packed.size(), raw.data() + offset, n, zstd_level);
        if (!ZSTD_isError(z)) out.alone[s] += z;
      }
      offset += n;
    }
  }
  return out;
}

int run_quiet(const std::string& command) {
  const int status = std::system((command + " >/dev/null 2>&1").c_str());
  return status;
}

uint64_t file_size(const std::string& path) {
  std::error_code ec;
  const auto n = std::filesystem::file_size(path, ec);
  return ec ? 0 : uint64_t(n);
}

}  // namespace semisimp::bench
