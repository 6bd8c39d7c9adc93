#!/usr/bin/env bash
# Set up (scripts/setup.sh: apt packages, build, Python path) and run the
# main example: a film flowing down an inclined plane, with ParaView output
# and its validation error against the analytic profile.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$REPO/scripts/setup.sh"
cd "$REPO"
exec /usr/bin/python3 examples/fluid_inclined_film.py "$@"
