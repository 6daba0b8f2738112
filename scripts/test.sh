#!/usr/bin/env bash
# Installs what is needed, builds with warnings as errors, runs the whole test suite with
# ctest, then installs into a scratch prefix and builds a consumer project against it.
# Usage: bash scripts/test.sh        (from anywhere; BUILD_DIR overrides ./build-ci)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD_DIR:-$here/build-ci}"
jobs="${JOBS:-2}"

bash "$here/scripts/setup.sh"
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release -DSEMISIMP_WERROR=ON >/dev/null
cmake --build "$build" -j"$jobs"

# The consumer: install to a scratch prefix, build against it, run it.
prefix="$build/install-test"
rm -rf "$prefix" "$build/consumer"
cmake --install "$build" --prefix "$prefix" >/dev/null
cmake -S "$here/tests/consumer" -B "$build/consumer" -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$build/consumer" -j"$jobs" >/dev/null
"$build/consumer/consumer"

# The .lodh decoder under libFuzzer + ASan/UBSan, bounded in time.
bash "$here/scripts/fuzz.sh" "${FUZZ_SECONDS:-60}" 2>&1 | tail -n 15

cd "$build"
ctest --output-on-failure -j"$jobs"
