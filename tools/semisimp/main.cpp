// semisimp command-line tool (being built; see README).
#include <cstdio>
#include "semisimp/authoring.h"
int main() { return 0; }
