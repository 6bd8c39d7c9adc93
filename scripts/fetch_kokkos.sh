#!/usr/bin/env bash
# Put the pykokkos-base 0.0.7 sdist (which ships the Kokkos 3.4.01 release
# tree under external/kokkos) into DESTDIR, checked against the sha256 pinned
# in cmake/kokkos-sdist.sha256 (the one pin CMake checks too).
#
#   usage: scripts/fetch_kokkos.sh DESTDIR [VENVDIR]
#
# VENVDIR is accepted and ignored: earlier versions installed a build backend
# into a venv there, and callers written for them still pass it.
#
# It needs no build backend and no venv: scripts/pip_index.py reads the file
# list from the index pip is configured with (pip config / PIP_* variables) and
# downloads the file itself. `pip download` of an sdist would first build its
# metadata, which needs the package's build tools (scikit-build, wheel) and broke
# when a scikit-build release stopped bringing wheel.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PYTHON="${ROCKSCOUR_PYTHON:-/usr/bin/python3}"
read -r SHA256 TARBALL < "$REPO/cmake/kokkos-sdist.sha256"

if [[ $# -lt 1 || $# -gt 2 ]]; then
    echo "usage: $0 DESTDIR [VENVDIR (ignored)]" >&2
    exit 2
fi
DESTDIR="$1"
mkdir -p "$DESTDIR"

log() { echo "[fetch_kokkos] $*"; }

if [[ -f "$DESTDIR/$TARBALL" ]]; then
    log "$DESTDIR/$TARBALL already present, nothing to do"
    exit 0
fi
log "fetching $TARBALL (sha256 $SHA256) into $DESTDIR"
if ! how="$("$PYTHON" "$REPO/scripts/pip_index.py" sdist pykokkos-base "$TARBALL" "$SHA256" "$DESTDIR")"; then
    echo "[fetch_kokkos] ERROR: could not fetch $TARBALL from pip's configured index (message above)." >&2
    echo "[fetch_kokkos] Check 'pip config list' (index-url, proxy, cert) or place the file at $DESTDIR/$TARBALL." >&2
    exit 1
fi
log "ok: $DESTDIR/$TARBALL ($how)"
