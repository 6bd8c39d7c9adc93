#pragma once
// Single-relaxation-time (BGK) collision: every non-equilibrium moment relaxes
// with the shear rate omega = 1/tau. Reference model beside MrtSuga.
#include "pkg/lbm/D3Q27.hpp"

namespace rockscour::lbm {

template <class Real>
struct BgkCollision {
  static constexpr const char* name = "BGK";
  struct Rates {};  // BGK has no rates besides the shear one

  // h holds f - feq (+ Fbar/2); on return it holds the collision change K h.
  KOKKOS_INLINE_FUNCTION static void relax(Real h[d3q27::Q], Real omegaShear, const Rates&) {
    for (int q = 0; q < d3q27::Q; ++q) h[q] *= omegaShear;
  }
};

}  // namespace rockscour::lbm
