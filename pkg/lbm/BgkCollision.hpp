#pragma once
// Single-relaxation-time (BGK) collision: every non-equilibrium moment relaxes
// with the shear rate omega = 1/tau. Reference model beside MrtSuga.
#include "pkg/common/Pack.hpp"
#include "pkg/common/Unroll.hpp"
#include "pkg/lbm/D3Q27.hpp"

namespace rockscour::lbm {

template <class Real>
struct BgkCollision {
  static constexpr const char* name = "BGK";
  static constexpr bool relaxesInMomentSpace = false;  // (1 - omega) h needs no transform
  // CPU cell pack: one vector register. (Two AVX2 registers per value ran
  // 9-11 % faster while packs were arrays the loop vectoriser spilled; with
  // native vector packs one register ran about 2x faster in cache and
  // 1.2x at 128^3, AMD EPYC, docs/benchmarks.md.)
  static constexpr int packBytes = kVectorBytes;
  struct Rates {};  // BGK has no rates besides the shear one

  // h holds f - feq (+ Fbar/2); on return it holds (1 - omega) h, the
  // non-equilibrium part that survives the collision. T is Real or a Pack.
  template <class T>
  KOKKOS_FORCEINLINE_FUNCTION static void relax(T h[d3q27::Q], const T& omegaShear, const Rates&) {
    const T keep = ScalarOfT<T>(1) - omegaShear;
    ROCKSCOUR_UNROLL
    for (int q = 0; q < d3q27::Q; ++q) h[q] *= keep;
  }
};

}  // namespace rockscour::lbm
