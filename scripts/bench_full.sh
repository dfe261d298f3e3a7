#!/usr/bin/env bash
# The benchmark results quoted in bench/README.md: every study, scaled to
# fit about 15 minutes on a 2-core machine (the scale of each is in its
# CSV's sim_seconds column and below). Writes bench/results/ by default.
#   bash scripts/bench_full.sh [OUT_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/bench/results}
bash "$root/scripts/build.sh" >/dev/null
bench="$root/build/bin/sensorcl-bench"
run() { echo "== sensorcl-bench $*" >&2; "$bench" "$@" --out "$out"; }
mkdir -p "$out"
run raycast
run lidar
run lockstep
run engine --sim-seconds 2
run devices --sim-seconds 2
run rig --sim-seconds 2
run lidar-rays
run lidar-count --sim-seconds 2
run camera-noise --sim-seconds 0.2
run camera-size --sim-seconds 0.5
run camera-supersample --sim-seconds 0.5
run camera-count --sim-seconds 0.1
