#!/usr/bin/env bash
# Builds the tests with ThreadSanitizer into build-tsan/ and runs the engine
# suites (manager, workers, access points) on one and on four PoCL devices,
# the remote-render loopback, and the MPI mode of sensorcl run
# (tests/mpi_test.sh: its communication thread beside the manager's).
# PoCL's own worker threads are not instrumented; scripts/tsan.supp silences
# reports that lie entirely inside libpocl.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/deps.sh"
cmake -S "$root" -B "$root/build-tsan" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS="-fsanitize=thread -fno-omit-frame-pointer" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=thread" >/dev/null
cmake --build "$root/build-tsan" -j"${JOBS:-2}" --target sensorcl-tests sensorcl-cli
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$root/scripts/tsan.supp"
tests="$root/build-tsan/bin/sensorcl-tests"
"$tests" --source-file='*test_engine.cpp' --test-suite-exclude=multi-device
POCL_DEVICES="pthread pthread pthread pthread" POCL_MAX_PTHREAD_COUNT=1 \
  "$tests" --source-file='*test_engine.cpp' --test-suite=multi-device
"$tests" --source-file='*test_remote_render.cpp'
if command -v mpirun >/dev/null; then
  bash "$root/tests/mpi_test.sh" "$root/build-tsan/bin" "$root" "$root/build-tsan/mpi-test" all
fi
echo "tsan: no data race reported"
