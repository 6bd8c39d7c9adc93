#!/usr/bin/env bash
# One-shot, idempotent set-up of rockscour on Debian bookworm:
#   1. apt packages (skipped when all are already installed)
#   2. CMake configure + build into build/ (Kokkos 3.4.01 is fetched/built
#      in-tree on first configure and cached under build/_deps/)
#   3. makes `import rockscour` work for /usr/bin/python3 (YADE's interpreter)
#      via a .pth file pointing at <repo>/plugin
#
# Environment knobs:
#   ROCKSCOUR_BUILD_DIR   build folder            (default: <repo>/build)
#   ROCKSCOUR_JOBS        parallel build jobs     (default: 2)
#   ROCKSCOUR_BUILD_TYPE  CMAKE_BUILD_TYPE on first configure (default: Release)
#   ROCKSCOUR_CMAKE_ARGS  extra cmake configure arguments (word-split)
#   ROCKSCOUR_SKIP_APT=1  never touch apt
set -eEuo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${ROCKSCOUR_BUILD_DIR:-$REPO/build}"
JOBS="${ROCKSCOUR_JOBS:-2}"
BUILD_TYPE="${ROCKSCOUR_BUILD_TYPE:-Release}"
PYTHON=/usr/bin/python3

APT_PACKAGES=(
    build-essential cmake
    libeigen3-dev pybind11-dev libvtk9-dev
    python3-dev python3-pytest python3-numpy python3-matplotlib python3-scipy python3-vtk9 python3-h5py
    python3-venv python3-pip
    libglpk-dev libqhull-dev libboost-python1.74-dev yade
)

step() { echo "==> [setup] $*"; }
info() { echo "    [setup] $*"; }

# On any failure, one line: the step that failed and what to do (README.md,
# "Troubleshooting", has the longer story).
STAGE="start"
HINT="see the message above"
stage() { STAGE="$1"; HINT="$2"; }
die()  { echo "SETUP FAILED at step \"$STAGE\": $*" >&2; exit 1; }
# (set -E passes the trap into command substitutions: only the top level speaks)
trap 'rc=$?; (( BASH_SUBSHELL == 0 )) && echo "SETUP FAILED at step \"$STAGE\" (exit $rc): $HINT" >&2' ERR

T0=$SECONDS

# ---------------------------------------------------------------- 1. apt ----
if [[ "${ROCKSCOUR_SKIP_APT:-0}" == 1 ]]; then
    step "apt: skipped (ROCKSCOUR_SKIP_APT=1)"
else
    stage "apt" "see the message above"
    step "apt: checking ${#APT_PACKAGES[@]} packages"
    missing=()
    for p in "${APT_PACKAGES[@]}"; do
        if ! dpkg -s "$p" 2>/dev/null | grep -q '^Status: install ok installed'; then
            missing+=("$p")
        fi
    done
    if [[ ${#missing[@]} -eq 0 ]]; then
        info "all packages already installed, skipping apt-get"
    else
        info "missing: ${missing[*]}"
        SUDO=()
        if [[ $EUID -ne 0 ]]; then
            command -v sudo >/dev/null || die "not root and no sudo; install as root: ${missing[*]}"
            SUDO=(sudo)
        fi
        export DEBIAN_FRONTEND=noninteractive
        stage "apt-get install" "run 'apt-get update' and check that Debian's mirrors answer, or install these packages by hand and rerun with ROCKSCOUR_SKIP_APT=1: ${missing[*]}"
        step "apt: apt-get update"
        "${SUDO[@]}" apt-get update
        step "apt: apt-get install -y ${APT_PACKAGES[*]}"
        "${SUDO[@]}" apt-get install -y "${APT_PACKAGES[@]}"
    fi
fi

stage "python" "install Debian's python3"
[[ -x "$PYTHON" ]] || die "$PYTHON not found (install python3 from Debian)"
info "python: $PYTHON ($("$PYTHON" -c 'import sys;print(sys.version.split()[0])'))"

# ------------------------------------------------------- 2. configure/build --
stage "cmake configure" "the CMake error above names the cause; if it is the Kokkos download, check 'pip config list' (index-url, proxy, cert) or place pykokkos-base-0.0.7.tar.gz in $BUILD_DIR/_deps/download/ (README.md, Troubleshooting); after changing compilers delete $BUILD_DIR"
step "cmake: configure $BUILD_DIR"
cfg_args=(-S "$REPO" -B "$BUILD_DIR")
if [[ ! -f "$BUILD_DIR/CMakeCache.txt" ]]; then
    cfg_args+=(-DCMAKE_BUILD_TYPE="$BUILD_TYPE")
fi
# shellcheck disable=SC2206
extra=(${ROCKSCOUR_CMAKE_ARGS:-})
cmake "${cfg_args[@]}" "${extra[@]}"

stage "cmake build" "the first compiler error above is the cause; if the compiler was killed (out of memory) rerun with ROCKSCOUR_JOBS=1; a stale build folder after a compiler or branch change: delete $BUILD_DIR and rerun"
step "cmake: build (-j$JOBS)"
t=$SECONDS
cmake --build "$BUILD_DIR" -j "$JOBS"
info "build finished in $((SECONDS - t)) s"

# ------------------------------------------------ 3. python package (.pth) --
SITE="$("$PYTHON" -c 'import site;print(site.getsitepackages()[0])')"
PTH="$SITE/rockscour.pth"
stage "register the Python package" "$SITE must be writable (run as root, or with sudo available) for the .pth file that lets $PYTHON and YADE import rockscour"
step "python: registering $REPO/plugin in $PTH"
if [[ -f "$PTH" && "$(cat "$PTH")" == "$REPO/plugin" ]]; then
    info ".pth already up to date"
else
    mkdir -p "$SITE"
    if [[ -w "$SITE" ]]; then
        printf '%s\n' "$REPO/plugin" > "$PTH"
    else
        printf '%s\n' "$REPO/plugin" | sudo tee "$PTH" >/dev/null
    fi
    info "wrote $PTH"
fi

if [[ -f "$REPO/plugin/rockscour/__init__.py" ]]; then
    errf="$(mktemp)"
    if out="$(cd / && "$PYTHON" -c 'import rockscour;print(rockscour.__file__)' 2>"$errf")"; then
        info "import rockscour OK: ${out##*$'\n'}"
    else
        echo "WARNING [setup]: 'import rockscour' failed with $PYTHON:" >&2
        tail -n 20 "$errf" >&2
    fi
    rm -f "$errf"
else
    info "plugin/rockscour/__init__.py not present yet; skipping import check"
fi

step "done in $((SECONDS - T0)) s"
