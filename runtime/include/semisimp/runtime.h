// semisimp/runtime.h — the runtime an engine links: load a .lodh hierarchy, keep
// per-instance cuts, select view-dependent cuts, pick with Embree. Never depends on the
// authoring library. No exception crosses this API.
// (View-dependent selection is issue 5; this header currently exposes versioning.)
#pragma once

#include <cstdint>

namespace semisimp::runtime {

/// Library version as "MAJOR.MINOR.PATCH". Never null.
const char* version();

/// The .lodh major version this runtime reads.
uint32_t format_major_version();

}  // namespace semisimp::runtime
