#!/usr/bin/env bash
# The README's main job: set up, build, run a short simulation writing sensor
# outputs under out/quickstart (or the directory given with --out).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/build.sh"
args=("$@")
[[ " $* " == *" --out "* ]] || args+=(--out "$root/out/quickstart")
"$root/build/bin/quickstart" "${args[@]}"
