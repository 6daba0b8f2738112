// Version reporting of the .lodh layout.
#include "semisimp/format.h"


namespace semisimp::format {
const char* version_string() { return "3.1"; }
}  // namespace semisimp::format
