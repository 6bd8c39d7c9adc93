#!/usr/bin/env bash
# Build the CUDA configuration (issue 20: compile and link; no GPU needed) in
# <build>/cuda, from the pinned Kokkos 3.4.01 tree and a patch of our own:
#   1. the main build's Kokkos tree (<build>/_deps/kokkos-3.4.01-src, from the
#      pykokkos-base 0.0.7 sdist) is copied to <build>/cuda/kokkos-src and
#      patched with cmake/kokkos-3.4.01-cuda13.patch: Kokkos 3.4 knows no
#      Hopper (HOPPER90 is added: -arch=sm_90, its code and PTX, counted as an
#      Ampere for Kokkos' tuning), nvcc 13 refuses sm_35 (nvcc_wrapper's
#      default becomes sm_90), CUDA
#      13's cudaMemPrefetchAsync takes a cudaMemLocation, and Kokkos' CUDA
#      half_t does not build against CUDA 13's cuda_fp16.h (the generic one is
#      used; rockscour has no half precision);
#   2. Kokkos is built with CUDA (Hopper, sm_90), OpenMP (the host) and
#      Serial, PIC, and installed in <build>/cuda/kokkos;
#   3. rockscour is configured with it (-DROCKSCOUR_CUDA=ON) and Kokkos'
#      nvcc_wrapper, and its module built into <build>/cuda/python/rockscour
#      (and, with ROCKSCOUR_CUDA_PRECISIONS="double float", the single-precision
#      one into <build>/cuda/python-float/rockscour), with the GPU check's
#      runner <build>/cuda/rockscour[-float]/rockscour_device_check.
# Incremental (the Kokkos steps are skipped while the tree and the patch are
# unchanged). Exit code 3, and nothing built, without nvcc.
#   env: ROCKSCOUR_BUILD_DIR (default <repo>/build), ROCKSCOUR_JOBS (default 2),
#        ROCKSCOUR_CUDA_PRECISIONS (default double; 'double float' for both)
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
MAIN_BUILD="${ROCKSCOUR_BUILD_DIR:-$REPO/build}"
OUT="$MAIN_BUILD/cuda"
JOBS="${ROCKSCOUR_JOBS:-2}"
PATCH="$REPO/cmake/kokkos-3.4.01-cuda13.patch"

if ! command -v nvcc > /dev/null; then
    for d in /usr/local/cuda/bin /usr/local/cuda-13.0/bin; do [[ -x "$d/nvcc" ]] && PATH="$d:$PATH"; done
fi
if ! command -v nvcc > /dev/null; then
    echo "build_cuda.sh: nvcc not found (the CUDA 13 toolkit, e.g. /usr/local/cuda/bin): nothing built" >&2
    exit 3
fi
echo "==> [build_cuda] $(nvcc --version | tail -1)"

SRC="$MAIN_BUILD/_deps/kokkos-3.4.01-src"
if [[ ! -f "$SRC/CMakeLists.txt" ]]; then  # the main configure unpacks the pinned tree
    cmake -S "$REPO" -B "$MAIN_BUILD" > /dev/null
fi
KSRC="$OUT/kokkos-src"
stamp="$(sha256sum "$PATCH" | cut -d' ' -f1) $(cat "$SRC/.rockscour-sdist-sha256" 2>/dev/null || echo unstamped)"
if [[ ! -f "$OUT/kokkos/.rockscour-stamp" || "$(cat "$OUT/kokkos/.rockscour-stamp")" != "$stamp" ]]; then
    echo "==> [build_cuda] Kokkos 3.4.01 + $(basename "$PATCH"): CUDA, OpenMP, Serial"
    rm -rf "$KSRC" "$OUT/kokkos-build" "$OUT/kokkos"
    mkdir -p "$OUT"
    cp -r "$SRC" "$KSRC"
    patch -d "$KSRC" -p1 --batch --forward < "$PATCH"
    cmake -S "$KSRC" -B "$OUT/kokkos-build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_STANDARD=17 \
        -DCMAKE_CXX_COMPILER="$KSRC/bin/nvcc_wrapper" -DCMAKE_POSITION_INDEPENDENT_CODE=ON \
        -DKokkos_ENABLE_CUDA=ON -DKokkos_ENABLE_CUDA_LAMBDA=ON -DKokkos_ENABLE_OPENMP=ON -DKokkos_ENABLE_SERIAL=ON \
        -DKokkos_ARCH_HOPPER90=ON \
        -DKokkos_ENABLE_TESTS=OFF -DKokkos_ENABLE_EXAMPLES=OFF -DCMAKE_INSTALL_PREFIX="$OUT/kokkos"
    cmake --build "$OUT/kokkos-build" -j "$JOBS"
    cmake --install "$OUT/kokkos-build" > /dev/null
    echo "$stamp" > "$OUT/kokkos/.rockscour-stamp"
fi

# One module per precision asked for: double in <build>/cuda/python, single
# (-DROCKSCOUR_SINGLE_PRECISION=ON) in <build>/cuda/python-float.
for precision in ${ROCKSCOUR_CUDA_PRECISIONS:-double}; do
    case "$precision" in
        double) suffix=""; single=OFF ;;
        float) suffix="-float"; single=ON ;;
        *) echo "build_cuda.sh: ROCKSCOUR_CUDA_PRECISIONS holds '$precision': only 'double' and 'float'" >&2; exit 2 ;;
    esac
    PACKAGE="$OUT/python$suffix/rockscour"
    echo "==> [build_cuda] rockscour ($precision) with nvcc_wrapper"
    # Host code for any x86-64 with AVX2 (not -march=native): what is built
    # here runs on the GPU machine, whose processor is not this one.
    cmake -S "$REPO" -B "$OUT/rockscour$suffix" -DCMAKE_BUILD_TYPE=Release -DROCKSCOUR_CUDA=ON \
        -DROCKSCOUR_SINGLE_PRECISION="$single" -DROCKSCOUR_NATIVE=OFF -DCMAKE_CXX_FLAGS=-march=x86-64-v3 \
        -DKokkos_ROOT="$OUT/kokkos" -DCMAKE_CXX_COMPILER="$KSRC/bin/nvcc_wrapper" \
        -DROCKSCOUR_MODULE_DIR="$PACKAGE" -DROCKSCOUR_BUILD_TESTS=OFF
    cmake --build "$OUT/rockscour$suffix" -j "$JOBS" --target _core rockscour_device_check
    # The Python files as relative links: the tree still works when carried
    # to another machine's checkout (the device check).
    for path in "$REPO"/plugin/rockscour/*.py "$REPO/plugin/rockscour/validation"; do
        ln -sfn "$(realpath --relative-to="$PACKAGE" "$path")" "$PACKAGE/$(basename "$path")"
    done
    echo "==> [build_cuda] module ($precision): $(ls "$PACKAGE"/_core*.so)"
done
