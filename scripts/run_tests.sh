#!/usr/bin/env bash
# Set up (idempotent) and run the test-suite with Debian's /usr/bin/python3.
#   usage: scripts/run_tests.sh [extra pytest args...]
# pytest's exit code is propagated; "no tests collected" (pytest rc 5) is
# reported as a failure (rc 1).
set -uo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$REPO"

bash "$REPO/scripts/setup.sh" || { rc=$?; echo "ERROR [run_tests]: setup.sh failed (rc=$rc)" >&2; exit "$rc"; }

echo "==> [run_tests] /usr/bin/python3 -m pytest tests -v $*"
/usr/bin/python3 -m pytest tests -v "$@"
rc=$?
if [[ $rc -eq 5 ]]; then
    echo "ERROR [run_tests]: pytest collected no tests (rc 5) -> failing" >&2
    exit 1
fi
echo "==> [run_tests] pytest exit code $rc"
exit "$rc"
