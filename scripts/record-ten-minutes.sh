#!/usr/bin/env bash
# Reproduces docs/recording.md's ring figure: a real-time tick log of SECONDS (default 600)
# of bunny presses beside the physics thread, and how many ticks the ring dropped.
#   scripts/record-ten-minutes.sh [BUILD_DIR] [SECONDS]     (default: build, 600)
# One scripted press is logged in lockstep; its reading columns, repeated, become a long
# trajectory CSV (time_s,x_m,y_m,z_m), which simulate --realtime plays and records.
set -euo pipefail
build="${1:-build}"
seconds="${2:-600}"
cli="$build/op-haptics-cli"
[ -x "$cli" ] || { echo "record-ten-minutes: $cli not found: build first" >&2; exit 1; }
out="$(mktemp -d)"
"$cli" simulate --scene bunny --trajectory press --record "$out/one.csv" > /dev/null 2>&1
# reading_x_m, reading_y_m, reading_z_m are columns 3-5 of a tick log (docs/recording.md)
awk -F, -v total="$seconds" 'BEGIN { n = 0 } NR == 1 { next } { x[n] = $3; y[n] = $4; z[n] = $5; n++ }
  END { print "time_s,x_m,y_m,z_m"; k = 0
        while (k < (total + 5) * 1000) { i = k % n; printf "%.3f,%s,%s,%s\n", k / 1000, x[i], y[i], z[i]; k++ } }' \
  "$out/one.csv" > "$out/long-press.csv"
steps=$((seconds * 100))  # the bunny's physics at 100 Hz
"$cli" simulate --scene bunny --realtime --trajectory "$out/long-press.csv" --steps "$steps" \
  --record "$out/long.csv" 2>&1 | grep -E "haptic loop|tick log"
rm -rf "$out"
