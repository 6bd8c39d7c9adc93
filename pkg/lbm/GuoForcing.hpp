#pragma once
// Body-force source term of Guo, Zheng & Shi (2002), Phys. Rev. E 65 046308:
//   Fbar_q = w_q [ (c_q - u)/cs^2 + (c_q.u) c_q / cs^4 ] . F
// It enters every collision model the same way (StreamCollideKernel.hpp):
//   f* = f - K (f - feq + Fbar/2) + Fbar,
// which is the moment-space form (I - K/2) M Fbar for MRT and the usual
// (1 - omega/2) Fbar for BGK. The velocity is then u = (sum c f + F/2)/rho.
#include "pkg/lbm/Equilibrium.hpp"

namespace rockscour::lbm {

// cu = c_q.u and uF = u.F are precomputed by the caller.
template <class T>
KOKKOS_FORCEINLINE_FUNCTION T guoSource(int q, const T& cu, const T& uF, const T& Fx,
                                        const T& Fy, const T& Fz) {
  using Real = ScalarOfT<T>;
  const T cF = dotLattice(q, Fx, Fy, Fz);
  return d3q27::weight<Real>(q) * (Real(3) * (cF - uF) + Real(9) * cu * cF);
}

// All 27 source terms, a direction pair (q, 26 - q) at a time: with
// cF = c_q.F and cu = c_q.u both odd in c_q, Fbar = w (-3 uF + 9 cu cF)
// +- 3 w cF (as equilibriumDeviations in Equilibrium.hpp).
template <class T>
KOKKOS_FORCEINLINE_FUNCTION void guoSources(const T& ux, const T& uy, const T& uz, const T& Fx, const T& Fy,
                                            const T& Fz, const T& uF, T source[d3q27::Q]) {
  using Real = ScalarOfT<T>;
  const T minus3uF = Real(-3) * uF;
  source[d3q27::rest] = d3q27::weight<Real>(d3q27::rest) * minus3uF;
  ROCKSCOUR_UNROLL
  for (int q = 0; q < d3q27::rest; ++q) {
    const Real w = d3q27::weight<Real>(q);
    const T cu = dotLattice(q, ux, uy, uz), cF = dotLattice(q, Fx, Fy, Fz);
    const T even = w * (minus3uF + Real(9) * cu * cF), odd = (Real(3) * w) * cF;
    source[q] = even + odd;
    source[d3q27::opposite(q)] = even - odd;
  }
}

}  // namespace rockscour::lbm
