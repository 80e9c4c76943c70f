#!/usr/bin/env bash
# Regenerates every golden image from tests/golden/cases.txt (one line per image: NAME and
# its op-haptics-cli snapshot options). Run after a change that is meant to alter what the
# app shows, look at the images, and commit them:
#   tests/golden/regenerate.sh [BUILD_DIR]        (default: build)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:-$here/../../build}"
cli="$build/op-haptics-cli"
[ -x "$cli" ] || { echo "regenerate: $cli not found: build op-haptics-cli first" >&2; exit 1; }
while read -r name args; do
  case "$name" in ''|'#'*) continue ;; esac
  # shellcheck disable=SC2086  # the options are words
  "$cli" snapshot $args --out "$here/$name.png"
done < "$here/cases.txt"
