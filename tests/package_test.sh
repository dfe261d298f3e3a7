#!/usr/bin/env bash
# The `package` test (ctest label package): installs this build into a
# temporary prefix, checks the installed layout, then configures, builds and
# runs samples/downstream against it - a separate CMake project that knows
# only find_package(SensorCL 0.2) and SensorCL::sensorcl - once with the
# static and once with the shared library.
#   tests/package_test.sh BUILD_DIR SOURCE_DIR WORK_DIR
set -euo pipefail
build=$(realpath "$1") source=$(realpath "$2") work=$(realpath -m "$3")
rm -rf "$work" && mkdir -p "$work"
prefix=$work/prefix
fail() { echo "package test: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" >/dev/null

# Layout: every header under include/sensorcl/, both libraries, the CMake package, pkg-config,
# and the model importer import_asset runs (found from libsensorcl.so as ../libexec).
[ "$(ls "$prefix/include")" = sensorcl ] || fail "include/ holds more than sensorcl/: $(ls "$prefix/include")"
for f in lib/libsensorcl.a lib/libsensorcl.so lib/cmake/SensorCL/SensorCLConfig.cmake \
         lib/cmake/SensorCL/SensorCLConfigVersion.cmake lib/pkgconfig/sensorcl.pc \
         include/sensorcl/sensorcl.hpp include/sensorcl/opencl.hpp include/sensorcl/version.hpp \
         libexec/sensorcl-import; do
  [ -e "$prefix/$f" ] || fail "$f is not installed"
done
# No installed header includes a header that is not installed.
while IFS= read -r header; do
  dir=$(dirname "$header")
  { grep -ho '#include "[^"]*"' "$header" || true; } | sed 's/#include "\(.*\)"/\1/' | while IFS= read -r inc; do
    [ -e "$prefix/include/$inc" ] || [ -e "$dir/$inc" ] || fail "${header#$prefix/} includes $inc, which is not installed"
  done
done < <(find "$prefix/include" -name '*.hpp' -o -name '*.h')
# pkg-config agrees with the package.
if command -v pkg-config >/dev/null; then
  [ "$(PKG_CONFIG_PATH=$prefix/lib/pkgconfig pkg-config --modversion sensorcl)" = "$(sed -n 's/^#define SENSORCL_VERSION_STRING "\(.*\)"/\1/p' "$prefix/include/sensorcl/version.hpp")" ] \
    || fail "sensorcl.pc's version differs from version.hpp"
fi

for kind in static shared; do
  shared=OFF; [ $kind = shared ] && shared=ON
  app_build=$work/app-$kind
  cmake -S "$source/samples/downstream" -B "$app_build" -DCMAKE_PREFIX_PATH="$prefix" -DSENSORCL_SHARED=$shared \
        -DCMAKE_BUILD_TYPE=Release >"$work/configure-$kind.log" 2>&1 || { cat "$work/configure-$kind.log"; fail "configure ($kind)"; }
  cmake --build "$app_build" -j2 >"$work/build-$kind.log" 2>&1 || { cat "$work/build-$kind.log"; fail "build ($kind)"; }
  # Outputs are captured before grep -q reads them: with pipefail, a writer
  # cut off by grep's early exit (SIGPIPE) would fail the pipeline at random.
  deps=$(ldd "$app_build/app")
  if [ $kind = shared ]; then
    grep -q "libsensorcl.so" <<<"$deps" || fail "the shared app does not load libsensorcl.so: $deps"
  else
    ! grep -q "libsensorcl" <<<"$deps" || fail "the static app loads libsensorcl"
  fi
  help=$("$app_build/app" --help)
  grep -q "usage: app" <<<"$help" || fail "app --help ($kind)"
  set +e; "$app_build/app" --seconds nope >/dev/null 2>&1; rc=$?; set -e
  [ $rc = 2 ] || fail "app exits $rc, not 2, on a usage error ($kind)"
  "$app_build/app" --out "$work/out-$kind" --seconds 0.25 --seed 3 || fail "app run ($kind)"
  [ -s "$work/out-$kind/lidar/000000.pcd" ] || fail "no lidar frame ($kind)"
  [ -s "$work/out-$kind/camera/000000.png" ] || fail "no camera frame ($kind)"
done
# The same program gives the same files whichever library it links.
diff -r "$work/out-static" "$work/out-shared" >/dev/null || fail "static and shared runs differ"
echo "package test passed: $prefix"
