#!/usr/bin/env bash
# Installs every Debian package and npm tool semisimp needs. Idempotent; run as root
# (or with sudo available) on a fresh Debian 12 machine.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config git
  libembree-dev libopenmesh-dev libglm-dev libtinygltf-dev nlohmann-json3-dev libstb-dev
  libbenchmark-dev libgtest-dev libgmock-dev
  libmeshoptimizer-dev libzstd-dev libcli11-dev libtbb-dev
  clang libclang-rt-dev   # the .lodh decoder fuzzer (libFuzzer + ASan/UBSan)
  bsdutils                # `script`, for the CLI's progress-bar test on a pseudo-terminal
  libglfw3-dev libimgui-dev libgl-dev libgl1-mesa-dri  # semisimp-editor (GLFW, Dear ImGui, Mesa GL)
  xvfb xauth              # the editor's headless test (xvfb-run)
)
# Node.js and npm come from Debian only when the machine has none: some images ship a
# newer Node.js whose package conflicts with Debian's npm.
if ! command -v npm >/dev/null 2>&1; then PACKAGES+=(nodejs npm); fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# npm tools used by the tests (glTF validation). Installed into the repository's
# .tools/ so nothing global changes; skipped when already present.
here="$(cd "$(dirname "$0")/.." && pwd)"
# The format benchmark's peers (bench_format: Draco through gltf-transform, meshopt through
# gltfpack) come from the same install, pinned to the versions its figures were measured with.
if [ ! -f "$here/.tools/node_modules/gltf-validator/package.json" ] ||
   [ ! -f "$here/.tools/node_modules/@gltf-transform/cli/package.json" ] ||
   [ ! -f "$here/.tools/node_modules/gltfpack/package.json" ]; then
  mkdir -p "$here/.tools"
  # Only pre-release 2.0.0-dev versions are published; pin the one the tests were written against.
  (cd "$here/.tools" && npm install --no-audit --no-fund --loglevel=error gltf-validator@2.0.0-dev.3.10 \
    @gltf-transform/cli@4.5.1 gltfpack@1.3.0 >/dev/null)
fi
echo "setup: ok" >&2
