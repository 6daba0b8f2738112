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
echo "== the whole simplification hierarchy as .lodh"
"$cli" build "$model" -o "$here/out/cow.lodh"
echo "== the paper's figure 9 level: the cow at 588 faces"
"$cli" simplify "$here/out/cow.lodh" -o "$here/out/cow_588.obj" --faces 588
echo "== semiautomatic: keep the cow's head at 588 faces (bench/edits/cow-head-588.json)"
"$cli" edit "$here/out/cow.lodh" --script "$here/bench/edits/cow-head-588.json" -o "$here/out/cow_head.lodh" --verify
"$cli" simplify "$here/out/cow_head.lodh" -o "$here/out/cow_588_head.obj" --faces 588
"$cli" render "$here/out/cow.lodh" --faces 588 --wireframe -o "$here/out/cow_588.png"
"$cli" render "$here/out/cow_head.lodh" --faces 588 --wireframe -o "$here/out/cow_588_head.png"
echo "== a discrete LOD chain in one glTF (MSFT_lod)"
"$cli" lods "$model" -o "$here/out/cow_lods.glb" --faces 5804,2000,588,150
echo "== how far the 588-face cows, automatic and edited, are from the original"
"$cli" measure "$model" "$here/out/cow_588.obj"
"$cli" measure "$model" "$here/out/cow_588_head.obj"
echo "== produced in $here/out:"
ls -l "$here/out"
