#!/usr/bin/env bash
# Regenerates every committed mesh asset from its source:
#   assets/meshes/bunny.obj      from the npm package "bunny" 1.0.1 (bunny_from_npm.mjs)
#   assets/meshes/bunny-458.obj  bunny.obj simplified to 458 vertices (oph-simplify-mesh)
#   assets/meshes/box.obj        the 2 cm box, 4 cells per edge (oph-make-box)
#
#   assets/tools/regenerate.sh [BUILD_DIR]     (default: build, relative to the repository root)
#
# Needs node + npm (registry access for the one package) and a configured CMake build dir;
# the two C++ tools are built in it. Run from anywhere.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
build="${1:-build}"

if [ ! -f "$build/CMakeCache.txt" ]; then
  echo "regenerate: configuring $build"
  cmake -S . -B "$build" -DOPH_BUILD_BENCHMARKS=OFF
fi
cmake --build "$build" -j"$(nproc 2>/dev/null || echo 2)" --target oph-simplify-mesh oph-make-box

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
echo "regenerate: installing bunny@1.0.1 into $tmp"
npm install --prefix "$tmp" --no-save --no-audit --no-fund --ignore-scripts bunny@1.0.1 >/dev/null

mkdir -p assets/meshes
# Relative paths on purpose: the tools write them into the files' header comments.
node assets/tools/bunny_from_npm.mjs "$tmp/node_modules/bunny" assets/meshes/bunny.obj
"$build/oph-simplify-mesh" assets/meshes/bunny.obj assets/meshes/bunny-458.obj --vertices 458
"$build/oph-make-box" assets/meshes/box.obj --size 0.02 --cells 4

echo "regenerate: done; compare with git diff assets/meshes"
