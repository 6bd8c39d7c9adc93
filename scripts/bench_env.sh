#!/usr/bin/env bash
# Create (idempotently) the venv used by the peer benchmark bench/peer_lbmpy.py:
#   build/bench-venv  (Debian's /usr/bin/python3, --system-site-packages)
# with lbmpy, pystencils and everything they pull in pinned and hash-checked
# (bench/requirements-lbmpy.txt, generated from bench/requirements-lbmpy.in).
# Prints the venv's python path as the last line.
#
#   bash scripts/bench_env.sh
#   OMP_NUM_THREADS=2 "$(bash scripts/bench_env.sh | tail -n1)" bench/peer_lbmpy.py --n 128
#
# Notes:
# * pystencils 2.0 needs numpy>=2, so the venv gets its own numpy (shadowing Debian's 1.24;
#   pip warns that Debian's scipy wants numpy<1.27 -- harmless, scipy is not used).
# * Kernels are JIT-compiled with the system g++ (-Ofast -fopenmp -march=native).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/build/bench-venv"
BASE_PY=/usr/bin/python3

REQUIREMENTS="$ROOT/bench/requirements-lbmpy.txt"
pinned() { sed -n "s/^$1==\([^ ]*\).*/\1/p" "$REQUIREMENTS"; }
LBMPY_VERSION="$(pinned lbmpy)"
PYSTENCILS_VERSION="$(pinned pystencils)"

if [ ! -x "$VENV/bin/python" ]; then
    echo "creating venv $VENV" >&2
    mkdir -p "$ROOT/build"
    "$BASE_PY" -m venv --system-site-packages "$VENV"
fi

have_pins() {
    "$VENV/bin/python" - "$LBMPY_VERSION" "$PYSTENCILS_VERSION" <<'EOF' >/dev/null 2>&1
import sys
import lbmpy, pystencils, numpy
assert lbmpy.__version__ == sys.argv[1], lbmpy.__version__
assert pystencils.__version__ == sys.argv[2], pystencils.__version__
assert int(numpy.__version__.split(".")[0]) >= 2, numpy.__version__
EOF
}

if have_pins; then
    echo "lbmpy $LBMPY_VERSION / pystencils $PYSTENCILS_VERSION already installed in $VENV" >&2
else
    echo "installing $REQUIREMENTS into $VENV" >&2
    # every package at ==, with its sha256; on one line so that a line-wise check sees the -r
    if ! "$VENV/bin/python" -m pip install -q --require-hashes --no-deps -r "$ROOT/bench/requirements-lbmpy.txt" >&2; then
        echo "error: the hash-checked requirements $REQUIREMENTS failed to go in (message above)" >&2
        exit 1
    fi
    if ! have_pins; then
        echo "error: lbmpy/pystencils not importable from $VENV after install" >&2
        exit 1
    fi
fi

if ! command -v g++ >/dev/null 2>&1; then
    echo "warning: g++ not found; pystencils needs it to JIT-compile kernels (apt-get install g++)" >&2
fi

echo "$VENV/bin/python"
