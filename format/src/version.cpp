// Version reporting of the .lodh layout.
#include "semisimp/format.h"


namespace semisimp::format {
const char* version_string() { return "3.2"; }
}  // namespace semisimp::format
