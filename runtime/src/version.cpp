// Version reporting of the runtime library.
#include "semisimp/format.h"
#include "semisimp/runtime.h"

namespace semisimp::runtime {
const char* version() { return "0.1.0"; }
uint32_t format_major_version() { return format::kVersionMajor; }
}  // namespace semisimp::runtime
