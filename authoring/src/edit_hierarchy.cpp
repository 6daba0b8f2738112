// Hierarchy manipulation after Li & Watson, "Semiautomatic Simplification" (2001), §5.4:
// segmented resimplification of a user patch. The paper recreates the simplification
// state at the current cut (one queue entry per cut edge at its current error), removes the
// collapses crossing the patch border ("vertices on the patch boundary are assigned to the
// patch surround"), simplifies until the patch is one node, puts the removed collapses back
// and runs to completion. Here the cut's mesh is rebuilt by the builder with the patch and
// the surround as two partitions (BuildOptions::partition: collapses across labels wait until
// nothing else is left), and the new upper hierarchy is grafted (rebuild_above_cut).
#include "edit_internal.h"

namespace semisimp {
namespace {
std::string num(uint64_t x) { return std::to_string(x); }
}  // namespace

void EditSession::segment(const std::vector<NodeId>& patch) {
  Impl& s = *impl_;
  const uint32_t P = s.position;
  s.require_cut_nodes(patch, P, "segment");
  const uint32_t N = s.h.node_count();
  std::vector<uint32_t> label(N, 0);
  for (NodeId n : patch) label[n.value] = 1;
  // Border: patch nodes sharing a live face with the surround go to the surround.
  std::vector<uint32_t> map = s.cut_map(P);
  std::vector<uint32_t> border;
  for (uint32_t f = 0; f < s.mesh.face_count(); ++f) {
    uint32_t d = s.h.face_death[f].value;
    if (d == ~0u || s.applied(d, P)) continue;
    uint32_t c[3], in = 0;
    for (int k = 0; k < 3; ++k) {
      c[k] = map[s.mesh.corner_vertex(FaceId(f), k).value];
      in += label[c[k]];
    }
    if (in > 0 && in < 3)
      for (uint32_t x : c)
        if (label[x]) border.push_back(x);
  }
  for (uint32_t x : border) label[x] = 0;
  uint32_t inside = 0;
  for (NodeId n : patch) inside += label[n.value];
  if (inside == 0)
    throw Error(ErrorCode::kInvalidArgument, "segment: all " + num(patch.size()) +
                                                 " selected nodes lie on the patch border; select a larger patch");
  BuildOptions o;
  o.partition = std::move(label);
  auto before = std::make_shared<const Hierarchy>(s.h);
  auto after = std::make_shared<const Hierarchy>(rebuild_above_cut(s.h, s.mesh, P, o));
  EditChange c;
  c.hierarchy_before = before;
  c.hierarchy_after = after;
  c.position_before = c.position_after = P;
  nlohmann::json nodes = nlohmann::json::array();
  for (NodeId n : patch) nodes.push_back(n.value);
  c.record = {{"op", "segment"}, {"at", {{"position", P}}}, {"nodes", nodes}, {"patch_nodes", inside}};
  s.replace_hierarchy(*after);
  s.undo.push_back(std::move(c));
  s.redo.clear();
  s.debug_check();
}

}  // namespace semisimp
