// Links semisimp::runtime from an installed tree and checks it answers.
#include <cstdio>
#include <cstring>

#include <semisimp/runtime.h>

int main() {
  const char* v = semisimp::runtime::version();
  if (!v || std::strlen(v) == 0) return 1;
  std::printf("semisimp runtime %s, reads .lodh major %u\n", v, semisimp::runtime::format_major_version());
  return semisimp::runtime::format_major_version() >= 1 ? 0 : 1;
}
