#!/usr/bin/env bash
# The MPI mode of `sensorcl run` (sensors/scenario/cli/mpi_ranks.hpp), ctest label mpi.
#   identity  mpirun -np 1, 2 and 3 (--oversubscribe) give the same files, byte
#             for byte, as the run without MPI (all but plan.txt, the device plan),
#             for the quick-start scenario and the street (moving cars: motion
#             top levels cross ranks); the plan really used the other ranks.
#   kill      rank 1 killed with SIGKILL mid-run: the job ends, non-zero, within
#             seconds, and the message names rank 1.
#   hang      rank 1 stopped with SIGSTOP: rank 0 fails the run with an error
#             naming rank 1 after --rank-timeout, and the frames delivered
#             before are in the manifest.
#   idle      ranks the plan gives nothing (one sensor, three ranks) stay in
#             touch by heartbeats: a run ten times --rank-timeout long succeeds.
# Usage: mpi_test.sh BIN_DIR SOURCE_DIR WORK_DIR [identity|faults]
# Exit 77 (skipped) without mpirun.
set -euo pipefail
bin=$1 src=$2 work=$3 part=${4:-all}
if ! command -v mpirun >/dev/null; then
  echo "mpi_test: skipped: no mpirun on PATH (apt-get install openmpi-bin libopenmpi-dev)"
  exit 77
fi
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1  # CI containers run as root
export OMPI_MCA_rmaps_base_oversubscribe=1 POCL_DEVICES=pthread POCL_MAX_PTHREAD_COUNT=1
# Under AddressSanitizer (scripts/sanitize.sh): Open MPI's plugins, unloaded at
# MPI_Finalize, leave allocations LeakSanitizer cannot name to suppress them.
# Memory errors and undefined behaviour are still checked; leaks are checked
# by every other test.
[ -n "${ASAN_OPTIONS:-}" ] && export ASAN_OPTIONS="$ASAN_OPTIONS:detect_leaks=0"
rm -rf "$work" && mkdir -p "$work"
fail() { echo "mpi_test: $*" >&2; exit 1; }

identity() {
  local name=$1 scenario=$2 seconds=$3
  "$bin/sensorcl" run "$scenario" --seconds "$seconds" --out "$work/$name-single" --no-progress >/dev/null
  for np in 1 2 3; do
    local out="$work/$name-np$np"
    mpirun -np "$np" "$bin/sensorcl" run "$scenario" --seconds "$seconds" --out "$out" --no-progress \
      >"$work/$name-np$np.txt" 2>&1 || { cat "$work/$name-np$np.txt" >&2; fail "$name: mpirun -np $np failed"; }
    diff -r --exclude=plan.txt "$work/$name-single" "$out" >&2 || fail "$name: -np $np differs from one process"
    if [ "$np" -gt 1 ]; then
      grep -q "^  rank $((np - 1)) device 0.* [1-9][0-9]* frames rendered" "$work/$name-np$np.txt" ||
        { cat "$work/$name-np$np.txt" >&2; fail "$name: -np $np: rank $((np - 1)) rendered nothing"; }
    fi
    echo "mpi_test: $name: -np $np byte-identical ($(find "$out" -type f | wc -l) files)"
  done
}

# Starts a long run in the background; waits until frames are being written.
start_long_run() {
  local out=$1
  mpirun -np 2 "$bin/sensorcl" run "$src/scenarios/quickstart.json" --seconds 60 --out "$out" --no-progress \
    --rank-timeout 3 >"$out.txt" 2>&1 &
  job=$!
  for _ in $(seq 600); do
    [ -f "$out/manifest.csv" ] && [ "$(wc -l <"$out/manifest.csv")" -gt 20 ] && return 0
    kill -0 "$job" 2>/dev/null || { cat "$out.txt" >&2; fail "the run ended before the fault"; }
    sleep 0.1
  done
  fail "no frames after 60 s"
}

# The pid of rank 1 among the processes of the run writing to $1.
rank1_pid() {
  for p in $(pgrep -f -- "--out $1 "); do
    grep -qz '^OMPI_COMM_WORLD_RANK=1$' "/proc/$p/environ" 2>/dev/null && { echo "$p"; return 0; }
  done
  fail "rank 1 not found"
}

# Waits for the job; fails unless it ends within `limit` seconds, non-zero.
expect_failure_within() {
  local limit=$1 what=$2 start=$SECONDS
  while kill -0 "$job" 2>/dev/null; do
    [ $((SECONDS - start)) -gt "$limit" ] && { kill -9 "$job"; pkill -9 -f -- "--out $work/" || true; fail "$what: still running after $limit s"; }
    sleep 0.2
  done
  if wait "$job"; then fail "$what: the run exited 0"; fi
  echo "mpi_test: $what: ended in $((SECONDS - start)) s"
}

faults() {
  local rig="$work/one-lidar.json"
  printf '%s\n' '{"sensorcl": 1, "sensors": [{"name": "lidar", "preset": "VLP-16", "mount": {"body": "car", "xyz_m": [0, 0, 1.9]}}]}' >"$rig"
  local start=$SECONDS
  mpirun -np 3 "$bin/sensorcl" run "$src/scenarios/quickstart.json" --rig "$rig" --seconds 60 --format files \
    --out "$work/idle" --no-progress --rank-timeout 2 >"$work/idle.txt" 2>&1 ||
    { cat "$work/idle.txt" >&2; fail "idle ranks: the run failed"; }
  local wall=$((SECONDS - start))
  [ "$wall" -ge 6 ] || fail "idle ranks: the run took $wall s, less than 3 x --rank-timeout: make it longer"
  grep -q "^  rank 2 device 0.*: 0 frames rendered" "$work/idle.txt" || { cat "$work/idle.txt" >&2; fail "idle ranks: rank 2 had work"; }
  echo "mpi_test: idle ranks: a $wall s run with --rank-timeout 2 and two idle ranks succeeded"
  start_long_run "$work/kill"
  kill -9 "$(rank1_pid "$work/kill")"
  expect_failure_within 20 "rank 1 killed"
  grep -qi "rank 1" "$work/kill.txt" || { cat "$work/kill.txt" >&2; fail "the message does not name rank 1"; }

  start_long_run "$work/hang"
  local stopped
  stopped=$(rank1_pid "$work/hang")
  kill -STOP "$stopped"
  expect_failure_within 20 "rank 1 stopped"
  kill -9 "$stopped" 2>/dev/null || true
  grep -q "rank 1.*sent nothing for 3 s\|sent nothing for 3 s.*rank 1" "$work/hang.txt" ||
    { cat "$work/hang.txt" >&2; fail "the error does not name rank 1"; }
  [ "$(wc -l <"$work/hang/manifest.csv")" -gt 20 ] || fail "the frames delivered before the hang were lost"
  echo "mpi_test: $(grep -m1 'sent nothing' "$work/hang.txt")"
  echo "mpi_test: $(($(wc -l <"$work/hang/manifest.csv") - 1)) frames written before the hang were kept"
}

if [ "$part" = all ] || [ "$part" = identity ]; then
  identity quickstart "$src/scenarios/quickstart.json" 0.5
  identity street "$src/scenarios/street.json" 0.3
fi
if [ "$part" = all ] || [ "$part" = faults ]; then faults; fi
[ -n "${KEEP:-}" ] || rm -rf "$work"
