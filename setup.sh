#!/usr/bin/env bash
# Installs every Debian package the build, the tests and the benchmarks need.
# Idempotent: when everything is present it only checks (well under a second).
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev          # Eigen 3.4: the solver's linear algebra (double precision)
  libassimp-dev          # mesh import: OBJ, PLY, STL, glTF, ...
  libmeshoptimizer-dev   # assets/tools/simplify_mesh.cpp (the 458-vertex bunny)
  libtomlplusplus-dev    # scene files
  libglfw3-dev           # the interactive app's window
  libimgui-dev           # the app's tuning panel (backends ship as sources)
  libosmesa6-dev         # offscreen GL 4.5 core through llvmpipe, for snapshots
  xvfb xauth             # a virtual X display: the app's window test (and xvfb-run)
  libstb-dev             # PNG reading and writing (stb_image, stb_image_write)
  libgtest-dev           # GoogleTest
  libbenchmark-dev       # Google Benchmark
  libcli11-dev           # CLI11: both programs' command lines (subcommands, checked options, --help)
  nlohmann-json3-dev     # nlohmann-json: the commands' JSON output, and the tests that parse it
  zlib1g-dev             # gzip: the merged study table of 'trials analyze'
  clang-14 libclang-rt-14-dev  # libFuzzer and the sanitizers: .ci/fuzz (docs/fuzzing.md) and .ci/sanitize (OPH_SANITIZE)
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup: done"
