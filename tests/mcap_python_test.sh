#!/usr/bin/env bash
# The official MCAP reader on SensorCL recordings: a venv with mcap and
# mcap-ros2-support (made once under the build directory, reused); a short
# run recorded by mcap_record_sample (uncompressed and zstd), and one second
# of the quick start's own scenario through `sensorcl run`; every message
# decoded and checked by mcap_read_test.py, counts against the recorder's. Exits 77 (ctest: skipped) with a message when python3
# -m venv or the packages cannot be had.
#   mcap_python_test.sh BIN_DIR BUILD_DIR SOURCE_DIR
set -euo pipefail
bin=$1 build=$2 src=$3
venv=$build/mcap-venv
if [ ! -f "$venv/.sensorcl-ready" ]; then
  rm -rf "$venv"
  if ! python3 -m venv "$venv" >/dev/null 2>&1; then
    echo "mcap_python_test: SKIPPED: python3 -m venv is unavailable (install python3-venv)"
    rm -rf "$venv"
    exit 77
  fi
  if ! "$venv/bin/python" -m pip install -q mcap mcap-ros2-support; then
    echo "mcap_python_test: SKIPPED: pip could not install mcap and mcap-ros2-support (no network to PyPI?)"
    rm -rf "$venv"
    exit 77
  fi
  touch "$venv/.sensorcl-ready"
fi
out=$build/mcap-python-test
rm -rf "$out"
for compression in none zstd; do
  "$bin/mcap_record_sample" --out "$out/$compression" --seed 1 --compression "$compression"
  "$venv/bin/python" "$src/tests/mcap_read_test.py" "$out/$compression"
done
mkdir -p "$out/quickstart"
"$bin/sensorcl" run "$src/scenarios/quickstart.json" --out "$out/quickstart" --seconds 1 --format mcap,files \
  --no-progress >"$out/quickstart/summary.txt"
"$venv/bin/python" "$src/tests/mcap_read_test.py" "$out/quickstart"
