#!/usr/bin/env bash
# The lidar-only navigation experiment (samples/track_navigation.cpp, issue
# 18): unseen tracks (seeds FIRST..LAST, default 1..20) in six
# configurations, a markdown table of the share of laps completed without
# touching a cone and the mean least clearance.
#
#   scripts/track_experiment.sh [--out DIR] [--seeds A..B]
#
# Needs build/bin/track_navigation (scripts/build.sh). Writes DIR/laps.txt
# (every lap line, tagged with its configuration) and DIR/experiment.md.
set -euo pipefail
out=out/track_experiment
seeds=1..20
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    -h|--help) sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "track_experiment.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
first=${seeds%..*}
last=${seeds#*..}
[[ "$first" =~ ^[0-9]+$ && "$last" =~ ^[0-9]+$ && "$last" -ge "$first" ]] ||
  { echo "track_experiment.sh: --seeds: expected A..B, got '$seeds'" >&2; exit 2; }
bin="$(dirname "$0")/../build/bin/track_navigation"
[ -x "$bin" ] || { echo "track_experiment.sh: $bin not built (scripts/build.sh)" >&2; exit 1; }
mkdir -p "$out"
configs=(
  "1 sample per beam|--lidar-samples 1"
  "9 samples per beam|--lidar-samples 9"
  "range noise 0.10 m|--lidar-samples 1 --noise 0.10"
  "range noise 0.30 m|--lidar-samples 1 --noise 0.30"
  "fog, 50 m visibility|--lidar-samples 1 --fog-mor 50"
  "fog, 20 m visibility|--lidar-samples 1 --fog-mor 20"
)
: > "$out/laps.txt"
for c in "${configs[@]}"; do
  name=${c%%|*}
  args=${c#*|}
  for seed in $(seq "$first" "$last"); do
    # Exit 3: the run worked, the lap did not; anything else non-zero is a failure.
    set +e
    line=$("$bin" --out "$out/runs/seed$seed" --seed "$seed" --no-images $args)
    rc=$?
    set -e
    [ $rc -eq 0 ] || [ $rc -eq 3 ] || { echo "track_experiment.sh: seed $seed ($name) failed, exit $rc" >&2; exit 1; }
    echo "$name|$line" | tee -a "$out/laps.txt"
  done
done
{
  echo "| configuration | tracks | completed, no cone touched | mean least clearance (m) | mean lap time (s) |"
  echo "|---|---|---|---|---|"
  awk -F'|' '{
      split($2, f, " ");
      n[$1]++;
      ok = (f[6] == "yes" && f[10] == 0);
      good[$1] += ok;
      clear[$1] += f[8];
      t[$1] += f[12];
      if (!($1 in order)) { order[$1] = ++k; names[k] = $1 }
    }
    END { for (i = 1; i <= k; i++) { c = names[i];
      printf "| %s | %d | %d (%.0f %%) | %.2f | %.1f |\n", c, n[c], good[c], 100 * good[c] / n[c], clear[c] / n[c], t[c] / n[c] } }' \
    "$out/laps.txt"
} > "$out/experiment.md"
cat "$out/experiment.md"
