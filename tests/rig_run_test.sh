#!/usr/bin/env bash
# Runs one rig file for one simulated second on scenarios/table-1.1.json's
# car (sensorcl run --rig), recording MCAP, and checks that it exits 0 and
# that every sensor of the rig delivered frames (the run's summary).
# Usage: rig_run_test.sh BIN_DIR SOURCE_DIR RIG.json WORK_DIR
set -euo pipefail
bin=$1 src=$2 rig=$3 work=$4
rm -rf "$work" && mkdir -p "$work"
trap 'rm -rf "$work"' EXIT
"$bin/sensorcl" run "$src/scenarios/table-1.1.json" --rig "$rig" --seconds 1 --format mcap --out "$work" \
  --no-progress >"$work/summary.txt"
names=$(python3 -c 'import json,sys; print("\n".join(s["name"] for s in json.load(open(sys.argv[1]))["sensors"]))' "$rig")
summary=$(cat "$work/summary.txt")
for n in $names; do
  line=$(grep -E "^  $n +" <<<"$summary" || true)
  frames=$(awk '{print $(NF-1)}' <<<"$line")
  if [ -z "$line" ] || [ "${frames:-0}" -lt 1 ]; then
    echo "rig_run_test: sensor $n of $rig delivered no frame" >&2
    cat "$work/summary.txt" >&2
    exit 1
  fi
done
test -s "$work/run.mcap"
echo "rig_run_test: $(basename "$rig"): $(wc -w <<<"$names") sensors, all delivered frames"
