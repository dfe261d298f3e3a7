#!/usr/bin/env bash
# Installs dependencies, configures (Release) and builds everything into build/.
# SENSORCL_WERROR=ON in the environment makes every warning an error (CI).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/deps.sh"
jobs=${JOBS:-2}
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release -DSENSORCL_WERROR="${SENSORCL_WERROR:-OFF}" >/dev/null
cmake --build "$root/build" -j"$jobs"
