#!/usr/bin/env bash
# Build the single-precision configuration (ROCKSCOUR_SINGLE_PRECISION=ON) in
# <build>/float: its module goes to <build>/float/python/rockscour, beside
# links to the Python files of plugin/rockscour. Incremental. scripts/run_tests.sh
# runs it before the suite (a build is set-up, not a test);
# tests/test_single_precision.py runs it too (a no-op then) and tests the result.
#   env: ROCKSCOUR_BUILD_DIR (default <repo>/build), ROCKSCOUR_JOBS (default 2)
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
MAIN_BUILD="${ROCKSCOUR_BUILD_DIR:-$REPO/build}"
FLOAT_BUILD="$MAIN_BUILD/float"
PACKAGE="$FLOAT_BUILD/python/rockscour"

args=(-S "$REPO" -B "$FLOAT_BUILD" -DROCKSCOUR_SINGLE_PRECISION=ON
      "-DROCKSCOUR_MODULE_DIR=$PACKAGE" -DROCKSCOUR_BUILD_TESTS=OFF)
tarball="$MAIN_BUILD/_deps/download/pykokkos-base-0.0.7.tar.gz"
if [[ -f "$tarball" ]]; then
    args+=("-DROCKSCOUR_KOKKOS_SDIST=$tarball")  # the main build's download
fi
cmake "${args[@]}"
cmake --build "$FLOAT_BUILD" -j "${ROCKSCOUR_JOBS:-2}" --target _core
for name in __init__.py fluid.py validation; do
    [[ -e "$PACKAGE/$name" || -L "$PACKAGE/$name" ]] || ln -s "$REPO/plugin/rockscour/$name" "$PACKAGE/$name"
done
