// Per-instance position overrides: an editor shows a vertex drag (Li & Watson §5.3: a node
// moved, with its ancestors and descendants by the propagation rule) on the instance it
// already has, without encoding and loading a new Hierarchy.
//
// Method. An override replaces the position of a node for this instance only. Every vertex
// the instance writes takes its position from node_position() (internal.h): the override of
// the vertex's cut node if it has one, else the hierarchy's. That covers the general
// operations (cut_update.cpp: new vertices, retired wedges redrawn at a new cut node), the
// slider's precomputed records (lod_tables.cpp, whose stored positions are replaced by the
// override of the record's node), geomorph coarse positions and the fold-over check, so the
// buffers after any sequence of operations equal those of a hierarchy whose positions were
// moved — without its recomputed error bounds, spheres and cones, which stay the loaded
// hierarchy's. Setting or clearing overrides rewrites at once the vertex slots drawn at
// the listed nodes: in the general layout through the per-node wedge lists (O(vertices at
// those nodes)), in the slider layout, which keeps no such lists, by one pass over the
// vertex slots. The faces around the rewritten vertices are stamped (cut_update.cpp), so a
// remembered fold-over refusal near them is checked again; picking rebuilds its scene at
// the next pick (geometry_serial is part of its version).
//
// Cost when unused: one test of an empty vector per vertex written. Storage, allocated at
// the first override: 8 bytes per node plus 16 per overridden node.
#include <algorithm>
#include <cmath>
#include <new>

#include "internal.h"

namespace semisimp::runtime {
namespace {

// Rewrites the position of every vertex slot whose cut node was listed by the current
// set/clear (ovr_touch == ovr_serial) and stamps the faces around them.
void rewrite_touched(InstanceData& s, std::span<const uint32_t> nodes) {
  bool any = false;
  if (s.slider) {  // no per-node lists: one pass over the slots
    for (uint32_t v = 0; v < s.vertex_count; ++v)
      if (s.ovr_touch[s.slot_node[v]] == s.ovr_serial) {
        write_vertex(s, v);
        any = true;
      }
    // Refusals are forgotten when the general layout is rebuilt (ensure_general).
  } else {
    next_serial(s);
    for (uint32_t n : nodes) {
      if (!in_front(s, n)) continue;
      for (uint32_t w = s.node_whead[n]; w != kNone; w = s.wedge_wnext[w]) {
        write_vertex(s, s.wedge_slot[w]);
        any = true;
      }
      stamp_faces_at(s, n);
    }
  }
  if (any) s.geometry_serial++;
}

uint32_t next_touch_serial(InstanceData& s) {
  if (++s.ovr_serial == 0) {  // wrapped: old marks could collide
    std::fill(s.ovr_touch.begin(), s.ovr_touch.end(), 0u);
    s.ovr_serial = 1;
  }
  return s.ovr_serial;
}

}  // namespace

bool Instance::set_position_overrides(std::span<const uint32_t> nodes, std::span<const float> xyz) noexcept {
  InstanceData& s = *d_;
  const HierarchyData& h = *s.h;
  if (xyz.size() != 3 * nodes.size()) return false;
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i] >= h.N) return false;
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(xyz[3 * i + k])) return false;
  }
  if (nodes.empty()) return true;
  try {
    if (s.ovr_index.empty()) {
      s.ovr_index.assign(h.N, kNone);
      s.ovr_touch.assign(h.N, 0u);
    }
    // Reserve first so that nothing changes when memory runs out.
    s.ovr_xyz.reserve(s.ovr_xyz.size() + xyz.size());
    s.ovr_nodes.reserve(s.ovr_nodes.size() + nodes.size());
  } catch (const std::bad_alloc&) {
    return false;
  }
  const uint32_t serial = next_touch_serial(s);
  for (size_t i = 0; i < nodes.size(); ++i) {
    const uint32_t n = nodes[i];
    uint32_t& at = s.ovr_index[n];
    if (at == kNone) {
      at = uint32_t(s.ovr_nodes.size());
      s.ovr_nodes.push_back(n);
      s.ovr_xyz.insert(s.ovr_xyz.end(), {0.0f, 0.0f, 0.0f});
    }
    for (int k = 0; k < 3; ++k) s.ovr_xyz[3 * size_t(at) + k] = xyz[3 * i + k];
    s.ovr_touch[n] = serial;
  }
  rewrite_touched(s, nodes);
  return true;
}

void Instance::clear_position_overrides() noexcept {
  InstanceData& s = *d_;
  if (s.ovr_nodes.empty()) return;
  const uint32_t serial = next_touch_serial(s);
  for (uint32_t n : s.ovr_nodes) {
    s.ovr_index[n] = kNone;
    s.ovr_touch[n] = serial;
  }
  // The listed nodes now read the hierarchy's positions: ovr_nodes must be empty before the
  // rewrite, but its ids are still needed, so swap them out and back (no allocation).
  std::vector<uint32_t> listed;
  listed.swap(s.ovr_nodes);
  s.ovr_xyz.clear();
  rewrite_touched(s, listed);
  listed.clear();
  listed.swap(s.ovr_nodes);  // keeps the capacity for the next drag
}

uint32_t Instance::position_override_count() const noexcept { return uint32_t(d_->ovr_nodes.size()); }

}  // namespace semisimp::runtime
