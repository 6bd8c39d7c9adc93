#pragma once
// Body-force source term of Guo, Zheng & Shi (2002), Phys. Rev. E 65 046308:
//   Fbar_q = w_q [ (c_q - u)/cs^2 + (c_q.u) c_q / cs^4 ] . F
// It enters every collision model the same way (StreamCollideKernel.hpp):
//   f* = f - K (f - feq + Fbar/2) + Fbar,
// which is the moment-space form (I - K/2) M Fbar for MRT and the usual
// (1 - omega/2) Fbar for BGK. The velocity is then u = (sum c f + F/2)/rho.
#include "pkg/lbm/D3Q27.hpp"

namespace rockscour::lbm {

template <class Real>
KOKKOS_INLINE_FUNCTION Real guoSource(int q, Real ux, Real uy, Real uz, Real Fx, Real Fy,
                                      Real Fz) {
  const int ex = d3q27::cx(q), ey = d3q27::cy(q), ez = d3q27::cz(q);
  const Real cF = ex * Fx + ey * Fy + ez * Fz;
  const Real uF = ux * Fx + uy * Fy + uz * Fz;
  const Real cu = ex * ux + ey * uy + ez * uz;
  return d3q27::weight<Real>(q) * (Real(3) * (cF - uF) + Real(9) * cu * cF);
}

}  // namespace rockscour::lbm
