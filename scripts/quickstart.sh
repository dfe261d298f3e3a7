#!/usr/bin/env bash
# The README's main job: set up, build, and run scenarios/quickstart.json
# with the sensorcl command line, writing the per-sensor files and run.mcap
# under out/quickstart (or the directory given with --out). Further
# arguments go to `sensorcl run` (--seconds S, --seed N, --devices N, --format ...).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/build.sh"
args=("$@")
[[ " $* " == *" --out "* ]] || args+=(--out "$root/out/quickstart")
"$root/build/bin/sensorcl" run "$root/scenarios/quickstart.json" "${args[@]}"
