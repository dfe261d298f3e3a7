#!/usr/bin/env bash
# The Python package as a user gets it: a fresh venv under the build tree,
# `pip install SOURCE` (scikit-build-core and nanobind fetched from PyPI by
# pip, the library compiled from source into BUILD_DIR/python-wheel, which a
# rerun reuses), numpy, pytest and mcap from PyPI, then pytest on
# python/tests (the closed-loop example included). Exits 77 (ctest: skipped)
# with a message when python3 -m venv or PyPI is unavailable.
#   python_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1 src=$2
venv=$build/python-venv
rm -rf "$venv"
if ! python3 -m venv "$venv" >/dev/null 2>&1; then
  echo "python_test: SKIPPED: python3 -m venv is unavailable (install python3-venv)"
  exit 77
fi
if ! "$venv/bin/python" -m pip install -q numpy pytest mcap; then
  echo "python_test: SKIPPED: pip could not install numpy, pytest and mcap (no network to PyPI?)"
  exit 77
fi
export CMAKE_BUILD_PARALLEL_LEVEL=${JOBS:-2}
"$venv/bin/python" -m pip install -q "$src" -Cbuild-dir="$build/python-wheel" \
  -Ccmake.define.SENSORCL_WERROR="${SENSORCL_WERROR:-OFF}"
cd "$build"
"$venv/bin/python" -c "import sensorcl; print('sensorcl', sensorcl.version(), 'from', sensorcl.__file__)"
"$venv/bin/python" -m pytest -q -p no:cacheprovider "$src/python/tests"
