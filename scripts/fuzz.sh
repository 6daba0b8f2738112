#!/usr/bin/env bash
# Builds the .lodh decoder fuzzer (tests/fuzz) with clang, libFuzzer, AddressSanitizer and
# UndefinedBehaviorSanitizer, and runs it for a bounded time over the golden files and
# tests/fuzz/seeds.
# Usage: bash scripts/fuzz.sh [SECONDS]      (default 60; FUZZ_BUILD_DIR, JOBS, CXX_FUZZ override)
# Exit status is non-zero if the fuzzer finds a crash, a leak or a sanitizer report; the
# failing input is written into the build directory (crash-*, leak-*, timeout-*).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
seconds="${1:-60}"
build="${FUZZ_BUILD_DIR:-$here/build-fuzz}"
cxx="${CXX_FUZZ:-$(command -v clang++ || command -v clang++-14 || true)}"
if [ -z "$cxx" ]; then
  echo "fuzz: clang++ not found (apt-get install clang)" >&2
  exit 2
fi
cmake -S "$here/tests/fuzz" -B "$build" -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" -j"${JOBS:-2}" --target semisimp_fuzz_decode
# Work on a copy: the fuzzer adds the inputs it finds interesting to its corpus.
corpus="$(mktemp -d)"
trap 'rm -rf "$corpus"' EXIT
cp "$here"/tests/format/golden/*.lodh "$corpus"/
# Seeds with the sections no golden has (BORD, the build order: a file of each kind).
cp "$here"/tests/fuzz/seeds/*.lodh "$corpus"/
"$build/semisimp_fuzz_decode" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 \
  -print_final_stats=1 -artifact_prefix="$build/" "$corpus"
