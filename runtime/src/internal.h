// Internal data of the runtime: the shared hierarchy arrays (spans into a decoded Asset or
// a file mapping) with the arrays derived at load, and the per-instance cut state.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "semisimp/format.h"
#include "semisimp/runtime.h"

namespace semisimp::runtime {

struct HierarchyData {
  // Storage: exactly one of `asset` (decoded) or `map_base` (mapped flat file) holds the
  // bytes the spans below point into.
  format::Asset asset;
  void* map_base = nullptr;
  size_t map_size = 0;
  std::vector<float> attr_store[5];  // decoded: mesh + interior wedge attributes, concatenated
  std::vector<uint16_t> joint_store;

  uint32_t L = 0, N = 0, W = 0, LW = 0, F = 0, attributes = 0, stride = 3;
  uint32_t attr_offset[6] = {kNone, kNone, kNone, kNone, kNone, kNone};

  std::span<const float> positions, error_bound, spheres, cones;
  std::span<const uint32_t> children, parent, order, wedge_node, wedge_parent;
  std::span<const float> normals, uv0, uv1, colors, weights;
  std::span<const uint16_t> joints;
  std::span<const uint32_t> corners, face_material, face_death;

  // Derived at load.
  std::vector<uint32_t> added_offset, added_faces;  // CSR per node: faces whose death it is
  std::vector<uint32_t> wchild_offset, wchild;      // CSR per wedge: child wedges
  std::vector<uint32_t> wedge_lo, wedge_span;       // leaf-wedge interval of every wedge
  std::vector<uint32_t> node_lo, node_span;         // leaf interval of every node
  std::vector<float> cone_angle;                    // per node: acos of the cone's cosine
  uint32_t root_faces = 0;  // faces alive at the roots (death kNone)
  uint32_t leaf_dead_faces = 0;  // faces never alive (death is a leaf)

  ~HierarchyData();

  uint32_t added_count(uint32_t n) const { return added_offset[n + 1] - added_offset[n]; }
  bool node_contains(uint32_t ancestor, uint32_t node) const {
    return node_lo[node] - node_lo[ancestor] < node_span[ancestor];
  }
  bool wedge_contains(uint32_t ancestor, uint32_t leaf_wedge) const {
    return wedge_lo[leaf_wedge] - wedge_lo[ancestor] < wedge_span[ancestor];
  }
};

/// Fills the derived arrays; returns "" or a message (out of memory is thrown).
std::string derive(HierarchyData& d);

struct InstanceData {
  std::shared_ptr<const Hierarchy> owner;
  const HierarchyData* h = nullptr;
  float model[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

  std::vector<uint8_t> applied;      // per node
  std::vector<uint32_t> front;       // cut nodes
  std::vector<uint32_t> front_pos;   // per node: index in front or kNone
  uint32_t position = 0;             // LOD position when `is_position`
  bool is_position = true;

  // Corners (3 per original face): the cut wedge of every corner of an alive face, and an
  // intrusive doubly-linked list of the corners using each wedge.
  std::vector<uint32_t> corner_wedge, corner_next, corner_prev;
  std::vector<uint32_t> wedge_head;  // per wedge: first corner using it
  std::vector<uint32_t> leaf_hint;   // per leaf wedge: the last cut wedge given to one of its corners
  // Wedges with a vertex slot, listed per cut node (intrusive list).
  std::vector<uint32_t> node_whead, wedge_wnext, wedge_wprev, wedge_cutnode;
  // Vertex slots.
  std::vector<uint32_t> wedge_slot, slot_wedge, slot_node;
  std::vector<float> vertices;
  uint32_t vertex_count = 0;
  // Face slots.
  std::vector<uint32_t> face_slot, slot_face, indices;
  uint32_t face_count = 0;
  // Dirty tracking.
  std::vector<uint8_t> vdirty, fdirty;
  std::vector<uint32_t> vdirty_list, fdirty_list;
  std::vector<Range> vranges, iranges;

  // Scratch for selection (reserved at create).
  std::vector<std::pair<float, uint32_t>> heap_a, heap_b;
  std::vector<float> morph;       // geomorph: 4 floats per vertex slot
  // select(): per node, the pass in which its collapse test failed on the camera alone
  // (error, frustum, cone), so its other child's visit need not evaluate it again.
  std::vector<uint32_t> kept_pass;
  uint32_t pass = 0;

  Counters counters;

  // Picking (pick.cpp): the Embree device and scene, and the cut version they show.
  std::shared_ptr<void> picker;
  uint64_t picker_version = ~uint64_t(0);
};

/// Operations of cut_update.cpp used by selection (cut_select.cpp).
bool op_split(InstanceData& s, uint32_t n, bool check_foldover) noexcept;
bool op_collapse(InstanceData& s, uint32_t n, bool check_foldover) noexcept;
bool in_front(const InstanceData& s, uint32_t n) noexcept;
void init_roots(InstanceData& s);

}  // namespace semisimp::runtime
