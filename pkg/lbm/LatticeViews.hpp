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
using CellIndexFlag = Kokkos::View<long long, MemSpace>;  // first diverged cell, or "none"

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
