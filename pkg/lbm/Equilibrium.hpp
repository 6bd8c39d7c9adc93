#pragma once
// Second-order polynomial equilibrium of the D3Q27 lattice (the one Suga et
// al. 2015 relax towards, also used by BGK).
#include "pkg/lbm/D3Q27.hpp"

namespace rockscour::lbm {

template <class Real>
KOKKOS_INLINE_FUNCTION Real equilibrium(int q, Real rho, Real ux, Real uy, Real uz) {
  const Real cu = d3q27::cx(q) * ux + d3q27::cy(q) * uy + d3q27::cz(q) * uz;
  const Real u2 = ux * ux + uy * uy + uz * uz;
  return d3q27::weight<Real>(q) * rho *
         (Real(1) + Real(3) * cu + Real(4.5) * cu * cu - Real(1.5) * u2);
}

}  // namespace rockscour::lbm
