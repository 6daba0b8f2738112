#!/usr/bin/env bash
# The main job on the bundled default model (the paper's cow, tests/data/cow.obj):
# installs what is needed, builds, and runs semisimp on it. Outputs go to ./out/.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD_DIR:-$here/build}"
bash "$here/scripts/setup.sh"
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j"${JOBS:-2}" --target semisimp
mkdir -p "$here/out"
cli="$build/tools/semisimp"
model="$here/tests/data/cow.obj"
echo "== semisimp info $model"
"$cli" info "$model"
"$cli" convert "$model" -o "$here/out/cow.glb"
echo "== produced:"
ls -l "$here/out"
