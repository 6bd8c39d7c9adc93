#!/usr/bin/env bash
# Download the pykokkos-base 0.0.7 sdist (which ships the Kokkos 3.4.01 release
# tree under external/kokkos) into DESTDIR.
#
#   usage: scripts/fetch_kokkos.sh DESTDIR [VENVDIR]
#
# A private venv (built from Debian's /usr/bin/python3) is created in VENVDIR
# (default: DESTDIR/../fetch-venv) and scikit-build is installed into it;
# `pip download` of this sdist stalls under build isolation, so it is run with
# --no-build-isolation once scikit-build is present.
set -euo pipefail

PKG_SPEC="pykokkos-base==0.0.7"
TARBALL="pykokkos-base-0.0.7.tar.gz"
PYTHON="${ROCKSCOUR_PYTHON:-/usr/bin/python3}"

if [[ $# -lt 1 ]]; then
    echo "usage: $0 DESTDIR [VENVDIR]" >&2
    exit 2
fi
DESTDIR="$1"
mkdir -p "$DESTDIR"
DESTDIR="$(cd "$DESTDIR" && pwd)"
VENVDIR="${2:-$(dirname "$DESTDIR")/fetch-venv}"

log() { echo "[fetch_kokkos] $*"; }

if [[ -f "$DESTDIR/$TARBALL" ]]; then
    log "$DESTDIR/$TARBALL already present, nothing to do"
    exit 0
fi

if [[ ! -x "$VENVDIR/bin/python" ]]; then
    log "creating venv $VENVDIR (from $PYTHON)"
    rm -rf "$VENVDIR"
    "$PYTHON" -m venv "$VENVDIR"
fi
VPY="$VENVDIR/bin/python"

if ! "$VPY" -c 'import skbuild' >/dev/null 2>&1; then
    log "installing scikit-build into $VENVDIR"
    "$VPY" -m pip install --disable-pip-version-check -q scikit-build
fi

log "downloading $PKG_SPEC sdist into $DESTDIR"
TMPD="$(mktemp -d "$DESTDIR/.dl.XXXXXX")"
trap 'rm -rf "$TMPD"' EXIT
"$VPY" -m pip download --disable-pip-version-check --no-deps \
    --no-binary :all: --no-build-isolation "$PKG_SPEC" -d "$TMPD"

f="$(ls "$TMPD"/pykokkos[-_]base-0.0.7.tar.gz 2>/dev/null | head -n1 || true)"
if [[ -z "$f" ]]; then
    echo "[fetch_kokkos] ERROR: pip did not produce a pykokkos-base-0.0.7 sdist in $TMPD:" >&2
    ls -la "$TMPD" >&2
    exit 1
fi
mv "$f" "$DESTDIR/$TARBALL"
log "ok: $DESTDIR/$TARBALL"
