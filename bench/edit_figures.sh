#!/usr/bin/env bash
# Renders of the paper's order-manipulation cases (issue 6 item 5) into docs/images/:
# automatic against edited, same face count, for the scripts in bench/edits.
# Usage: bash bench/edit_figures.sh [BUILD_DIR]   (default ./build; needs the semisimp tool)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
tool="${1:-$here/build}/tools/semisimp"
[ -x "$tool" ] || tool="$(find "${1:-$here/build}" -name semisimp -type f -perm -u+x | head -n 1)"
out="$here/docs/images"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir -p "$out"
s() { "$tool" -q "$@"; }

s build "$here/tests/data/cow.obj" -o "$work/cow.lodh"
s build "$here/tests/data/stanford-bunny.obj" -o "$work/bunny.lodh"

# Figure 9: the cow's head kept at 588 faces.
s edit "$work/cow.lodh" --script "$here/bench/edits/cow-head-588.json" -o "$work/cow-head.lodh"
s render "$work/cow.lodh" --faces 588 --wireframe --size 640x400 -o "$out/edit_cow588_automatic.png"
s render "$work/cow-head.lodh" --faces 588 --wireframe --size 640x400 -o "$out/edit_cow588_edited.png"

# Figure 3: local simplification of the cow's head at 1800 faces.
s edit "$work/cow.lodh" --script "$here/bench/edits/cow-head-simplify.json" -o "$work/cow-simp.lodh"
s render "$work/cow.lodh" --faces 1800 --wireframe --size 640x400 -o "$out/edit_cow1800_automatic.png"
pos=$("$tool" edit "$work/cow.lodh" --script "$here/bench/edits/cow-head-simplify.json" --verify 2>&1 >/dev/null |
      sed -n 's/.*, \([0-9]*\) faces$/\1/p')
s render "$work/cow-simp.lodh" --faces "$pos" --wireframe --size 640x400 -o "$out/edit_cow1800_simplified.png"

# Figure 4 and the §5.2 trade: the bunny's front leg for its head at 1500 faces.
s edit "$work/bunny.lodh" --script "$here/bench/edits/bunny-head-for-leg.json" -o "$work/bunny-head.lodh"
s render "$work/bunny.lodh" --faces 1500 --wireframe --size 560x480 -o "$out/edit_bunny1500_automatic.png"
s render "$work/bunny-head.lodh" --faces 1500 --wireframe --size 560x480 -o "$out/edit_bunny1500_edited.png"
# Figures 5 and 6: one move at 800 faces and its effect on coarser (300) and finer (2500)
# levels of detail, with direct and with attenuated descendant propagation.
s edit "$work/cow.lodh" --script "$here/bench/edits/cow-nose-move.json" -o "$work/cow-move.lodh"
s edit "$work/cow.lodh" --script "$here/bench/edits/cow-nose-move-attenuated.json" -o "$work/cow-move-att.lodh"
for f in 300 800 2500; do
  s render "$work/cow.lodh" --faces $f --wireframe --size 480x320 -o "$out/edit_move_${f}_before.png"
  s render "$work/cow-move.lodh" --faces $f --wireframe --size 480x320 -o "$out/edit_move_${f}_direct.png"
  s render "$work/cow-move-att.lodh" --faces $f --wireframe --size 480x320 -o "$out/edit_move_${f}_attenuated.png"
done
# Figure 7: the bunny's head segmented at 8000 faces; the neck at 400 faces before and after.
s edit "$work/bunny.lodh" --script "$here/bench/edits/bunny-head-segment.json" -o "$work/bunny-seg.lodh"
neck=""
s render "$work/bunny.lodh" --faces 400 --wireframe $neck --size 480x400 -o "$out/edit_segment_400_before.png"
s render "$work/bunny-seg.lodh" --faces 400 --wireframe $neck --size 480x400 -o "$out/edit_segment_400_after.png"
ls -l "$out"/edit_*.png
