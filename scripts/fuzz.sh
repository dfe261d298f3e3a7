#!/usr/bin/env bash
# Fuzzes every file reader: builds the libFuzzer harnesses of tests/fuzz with
# clang (-fsanitize=fuzzer,address,undefined; SENSORCL_FUZZ=ON) into
# build-fuzz/, writes the seed corpus (fuzz_corpus, from the library's own
# writers) and runs each harness for SECONDS (default 30). Any crash, sanitizer
# report, exception other than sensorcl::Error, timeout (10 s per input) or
# memory blow-up (2 GB) fails the script; the input that did it is left in
# build-fuzz/artifacts/. The working corpus (build-fuzz/corpus/<harness>/)
# grows across runs. libFuzzer's seed is SENSORCL_FUZZ_SEED (default 1).
#
# Usage: scripts/fuzz.sh [SECONDS] [HARNESS...]
#   harnesses: obj ply stl off gltf glb dae fbx 3ds assetwire texture pcd plypoints exr scenario remote
# JOBS=N sets build parallelism (default 2).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build-fuzz"
seconds=${1:-30}
seed=${SENSORCL_FUZZ_SEED:-1}  # fixed, so a run that fails can be repeated
shift || true
harnesses=("$@")
bash "$root/scripts/deps.sh" clang llvm libclang-rt-dev assimp-testmodels
[ ${#harnesses[@]} -eq 0 ] && harnesses=(obj ply stl off gltf glb dae fbx 3ds assetwire texture pcd plypoints exr scenario remote)
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSENSORCL_FUZZ=ON \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ "${launcher[@]}" >/dev/null
targets=(fuzz_corpus sensorcl-import)  # import_asset runs sensorcl-import for the Assimp formats
for h in "${harnesses[@]}"; do targets+=("fuzz_$h"); done
cmake --build "$build" -j"${JOBS:-2}" --target "${targets[@]}"

rm -rf "$build/seeds"
"$build/bin/fuzz_corpus" "$build/seeds"
# Scenario seeds: the repository's scenario and rig files, as users write
# them, with a box for the reference scene (which fuzz_scenario skips) and
# the ground heights made plain z.
mkdir -p "$build/seeds/scenario"
i=0
for f in "$root"/scenarios/*.json "$root"/rigs/*.json "$root"/rigs/*/*.json; do
  sed -E -e 's/\{"reference": \{[^}]*\}\}/{"objects": [{"box": {"size_m": [1, 20, 5]}, "pose": {"xyz_m": [10, 0, 0]}}]}/' \
    -e 's/"xy_m": \[([^]]*)\], "z_above_ground_m": ([-0-9.]+)/"xyz_m": [\1, \2]/' \
    "$f" >"$build/seeds/scenario/$i-$(basename "$f")"
  i=$((i + 1))
done
# Model seeds: Debian's assimp-testmodels of each Assimp format, the self-contained ones
# under 64 KB (a harness writes one file: external buffers and textures are absent).
for ext in gltf glb dae fbx 3ds; do
  mkdir -p "$build/seeds/$ext"
  find /usr/share/assimp/models -type f -iname "*.$ext" -size -64k -print0 |
    while IFS= read -r -d '' f; do cp "$f" "$build/seeds/$ext/$(echo "$f" | md5sum | cut -c1-12).$ext"; done
done
# Importer output seeds: what sensorcl-import writes for a few of those models.
mkdir -p "$build/seeds/assetwire"
for f in "$build"/seeds/glb/* "$build"/seeds/dae/*; do
  "$build/bin/sensorcl-import" "$f" >"$build/seeds/assetwire/$(basename "$f").bin" 2>/dev/null || rm -f "$build/seeds/assetwire/$(basename "$f").bin"
done
mkdir -p "$build/artifacts"
symbolizer=$(ls /usr/lib/llvm-*/bin/llvm-symbolizer 2>/dev/null | sort -V | tail -n 1 || true)
[ -n "$symbolizer" ] && export ASAN_SYMBOLIZER_PATH="$symbolizer"
export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1"
export LSAN_OPTIONS="suppressions=$root/scripts/asan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
failed=()
for h in "${harnesses[@]}"; do
  mkdir -p "$build/corpus/$h"
  log="$build/fuzz_$h.log"
  echo "fuzz: $h for ${seconds} s"
  if ! "$build/bin/fuzz_$h" -seed="$seed" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$build/artifacts/$h-" "$build/corpus/$h" "$build/seeds/$h" >"$log" 2>&1; then
    echo "fuzz: $h FAILED; the end of $log:"
    tail -n 40 "$log"
    failed+=("$h")
  else
    grep -aE "stat::number_of_executed_units|stat::new_units_added" "$log" | sed "s/^/  /" || true
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: crashes in: ${failed[*]} (inputs in $build/artifacts/)"
  exit 1
fi
echo "fuzz: no crash in ${harnesses[*]}"
