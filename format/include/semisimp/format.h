// semisimp/format.h — the .lodh binary container: layout, encode, decode, validation.
// Depends on nothing else of semisimp; the runtime and the authoring library both use it.
// (The codec itself is issue 4; this header currently fixes the version constants.)
#pragma once

#include <cstdint>

namespace semisimp::format {

/// Version of the .lodh layout this build writes. Readers refuse a newer major version.
inline constexpr uint16_t kVersionMajor = 1;
inline constexpr uint16_t kVersionMinor = 0;

/// "MAJOR.MINOR" of the layout, for tools and diagnostics. Never null.
const char* version_string();

}  // namespace semisimp::format
