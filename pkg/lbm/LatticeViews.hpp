#pragma once
// Memory layout of the fluid fields. Populations are structure-of-arrays:
// f(q, cell) with the cell index fastest (LayoutRight), so a kernel walking
// cells reads 27 unit-stride streams on CPUs and coalesced ones on GPUs.
#include <cstdint>

#include <Kokkos_Core.hpp>

#include "pkg/common/Real.hpp"

namespace rockscour::lbm {

using ExecSpace = Kokkos::DefaultExecutionSpace;
using MemSpace = ExecSpace::memory_space;

template <class Real>
using PopulationView = Kokkos::View<Real**, Kokkos::LayoutRight, MemSpace>;  // (27, cells)
template <class Real>
using VectorFieldView = Kokkos::View<Real**, Kokkos::LayoutRight, MemSpace>;  // (3, cells)
template <class Real>
using ScalarFieldView = Kokkos::View<Real*, MemSpace>;
using CellKindView = Kokkos::View<std::uint8_t*, MemSpace>;
using CellIndexFlag = Kokkos::View<long long, MemSpace>;  // first diverged (step, cell), or "none"
// The fields live where the host reads them without a copy (CPU builds); on a
// GPU every read of a flag waits for the device.
inline constexpr bool kFieldsOnHost = Kokkos::SpaceAccessibility<Kokkos::HostSpace, MemSpace>::accessible;

// Elements per population row f(q, .): the cell count, padded so that row q
// starts 3q cache lines past a multiple of 4 KiB. With unpadded rows a
// power-of-two grid (n = 2^k per axis) puts the same cell of all 27 rows in
// one L1 and L2 cache set: the kernel's 54 streams then evict each other
// (measured on AMD EPYC, AVX2: D3Q27 BGK at 32^3 ran at half the speed of
// 30^3 or 33^3). 3 is odd, so 27 rows take 27 distinct sets of the 64.
// Cells past cells() are allocated and never read or written by the kernels.
inline long long populationRowLength(long long cells, int realBytes) {
  constexpr long long page = 4096, offset = 3 * 64;
  const long long bytes = cells * realBytes;
  const long long pad = ((offset - bytes % page) % page + page) % page;
  return cells + pad / realBytes;
}

// Host-side loops (OpenMP, Serial) walk whole x-lines per work item so the
// inner loop is unit-stride; device spaces take one cell per work item.
constexpr bool lineWiseLoops =
    Kokkos::SpaceAccessibility<Kokkos::HostSpace, MemSpace>::accessible;

struct LatticeShape {
  int nx = 1, ny = 1, nz = 1;
  KOKKOS_INLINE_FUNCTION long long cells() const { return (long long)nx * ny * nz; }
  KOKKOS_INLINE_FUNCTION long long index(int x, int y, int z) const {
    return x + (long long)nx * (y + (long long)ny * z);
  }
  KOKKOS_INLINE_FUNCTION int extent(int axis) const {
    return axis == 0 ? nx : (axis == 1 ? ny : nz);
  }
  // Number of parallel work items and the x-range of item `item`.
  long long workItems() const { return lineWiseLoops ? (long long)ny * nz : cells(); }
  KOKKOS_INLINE_FUNCTION void decompose(long long item, int& x0, int& x1, int& y, int& z) const {
    if (lineWiseLoops) {
      x0 = 0;
      x1 = nx;
      y = int(item % ny);
      z = int(item / ny);
    } else {
      x0 = int(item % nx);
      x1 = x0 + 1;
      y = int((item / nx) % ny);
      z = int(item / ((long long)nx * ny));
    }
  }
};

}  // namespace rockscour::lbm
