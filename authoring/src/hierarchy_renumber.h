// hierarchy_renumber.h — internal to the authoring library: the one place that knows every
// per-node, per-wedge and per-face array of a Hierarchy, for the renumberings
// (renumber_depth_first in hierarchy_renumber.cpp, children-first ids on .lodh read).
#pragma once

#include <cstdint>
#include <vector>

#include "semisimp/authoring.h"

namespace semisimp::detail {

// Moves h's arrays to the new ids (old → new maps nid, wid, fid; an empty fid keeps face ids)
// and maps the ids stored in them; ids out of range are left for check_hierarchy to name.
void permute_hierarchy(Hierarchy& h, const std::vector<uint32_t>& nid, const std::vector<uint32_t>& wid,
                       const std::vector<uint32_t>& fid);

// Clears h.build_order when it is the interior id order (its canonical, empty form).
void clear_build_order_if_id_order(Hierarchy& h);

}  // namespace semisimp::detail
