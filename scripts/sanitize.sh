#!/usr/bin/env bash
# Builds SensorCL with clang, AddressSanitizer and UndefinedBehaviorSanitizer
# (-fsanitize=address,undefined -fno-sanitize-recover=undefined: any UB report
# fails its test) into build-asan/ and runs the whole test suite there (ctest).
# PoCL runs under ASan with default options. scripts/asan.supp (LeakSanitizer)
# and scripts/ubsan.supp hold suppressions for reports lying entirely inside
# PoCL or LLVM, one reason per entry.
#
# Usage: scripts/sanitize.sh [ctest arguments...]   e.g. -R test_mesh_io
# JOBS=N sets build and ctest parallelism (default 2).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build-asan"
jobs=${JOBS:-2}
bash "$root/scripts/deps.sh" clang llvm libclang-rt-dev
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ "${launcher[@]}" -DSENSORCL_WERROR=ON \
  -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
cmake --build "$build" -j"$jobs"

symbolizer=$(ls /usr/lib/llvm-*/bin/llvm-symbolizer 2>/dev/null | sort -V | tail -n 1 || true)
[ -n "$symbolizer" ] && export ASAN_SYMBOLIZER_PATH="$symbolizer"
export ASAN_OPTIONS="abort_on_error=0:halt_on_error=1:detect_stack_use_after_return=0"
export LSAN_OPTIONS="suppressions=$root/scripts/asan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$root/scripts/ubsan.supp"
cd "$build"
# The package test builds samples/downstream, an uninstrumented program, against
# this instrumented library: it belongs to the Release suite (scripts/test.sh). So does
# assimp_models (154 model files; the readers are fuzzed instead, scripts/fuzz.sh).
ctest -j"$jobs" --output-on-failure --timeout 1800 -LE "package|rigs|python|assets" "$@"
echo "sanitize: the test suite passed under ASan and UBSan"
