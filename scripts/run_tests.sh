#!/usr/bin/env bash
# Set up (idempotent) and run the test-suite with Debian's /usr/bin/python3.
#   usage: scripts/run_tests.sh [extra pytest args...]
# pytest's exit code is propagated; "no tests collected" (pytest rc 5) is
# reported as a failure (rc 1).
set -uo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$REPO"

bash "$REPO/scripts/setup.sh" || { rc=$?; echo "ERROR [run_tests]: setup.sh failed (rc=$rc)" >&2; exit "$rc"; }

# The single-precision configuration is built here, as set-up, so its test
# times only what it checks. A failed build is left for that test to report.
echo "==> [run_tests] single-precision build (scripts/build_single_precision.sh)"
t=$SECONDS
if bash "$REPO/scripts/build_single_precision.sh" > "${ROCKSCOUR_BUILD_DIR:-$REPO/build}/single_precision_build.log" 2>&1; then
    echo "    [run_tests] single-precision build done in $((SECONDS - t)) s"
else
    echo "    [run_tests] single-precision build FAILED (see tests/test_single_precision.py)"
fi

# The CUDA configuration, double and single precision (compile and link only;
# no GPU needed), as set-up too:
# its test checks the result. Skipped where there is no nvcc.
echo "==> [run_tests] CUDA build (scripts/build_cuda.sh)"
t=$SECONDS
ROCKSCOUR_CUDA_PRECISIONS="double float" bash "$REPO/scripts/build_cuda.sh" \
    > "${ROCKSCOUR_BUILD_DIR:-$REPO/build}/cuda_build.log" 2>&1
case $? in
    0) echo "    [run_tests] CUDA build done in $((SECONDS - t)) s" ;;
    3) echo "    [run_tests] CUDA build skipped: no nvcc" ;;
    *) echo "    [run_tests] CUDA build FAILED (see tests/test_cuda_build.py)" ;;
esac

echo "==> [run_tests] /usr/bin/python3 -m pytest tests -v --durations=25 $*"
/usr/bin/python3 -m pytest tests -v --durations=25 "$@"
rc=$?
if [[ $rc -eq 5 ]]; then
    echo "ERROR [run_tests]: pytest collected no tests (rc 5) -> failing" >&2
    exit 1
fi
echo "==> [run_tests] pytest exit code $rc"
exit "$rc"
