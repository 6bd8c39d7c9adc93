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

}  // namespace rockscour::lbm
