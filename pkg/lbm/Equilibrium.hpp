#pragma once
// Second-order polynomial equilibrium of the D3Q27 lattice (the one Suga et
// al. 2015 relax towards, also used by BGK). T is Real or a Pack of cells.
#include "pkg/common/Pack.hpp"
#include "pkg/lbm/D3Q27.hpp"

namespace rockscour::lbm {

// c_q . (ax, ay, az) using only the non-zero velocity components.
template <class T>
KOKKOS_FORCEINLINE_FUNCTION T dotLattice(int q, const T& ax, const T& ay, const T& az) {
  T sum;
  bool started = false;
  addSigned(sum, started, d3q27::cx(q), ax);
  addSigned(sum, started, d3q27::cy(q), ay);
  addSigned(sum, started, d3q27::cz(q), az);
  return started ? sum : T(ScalarOfT<T>(0));
}

// Populations are stored zero-centred, g = f - w (see D3Q27.hpp), so the
// equilibrium is needed as feq - w: w (drho + rho (3 cu + 4.5 cu^2 - 1.5 u^2))
// with drho = rho - 1, from cu = c_q.u and u2 = |u|^2 shared between directions.
template <class T>
KOKKOS_FORCEINLINE_FUNCTION T equilibriumDeviation(int q, const T& drho, const T& rho,
                                                   const T& cu, const T& u2) {
  using Real = ScalarOfT<T>;
  return d3q27::weight<Real>(q) *
         (drho + rho * (Real(3) * cu + Real(4.5) * cu * cu - Real(1.5) * u2));
}

// The deviations of q and of its opposite at once (c_opposite = -c_q, the
// same weight): they share the even part in cu and differ in the sign of
// the odd one, so a pair costs little more than one direction.
template <class T>
KOKKOS_FORCEINLINE_FUNCTION void equilibriumDeviationPair(int q, const T& drho, const T& rho, const T& cu,
                                                          const T& u2, T& forward, T& backward) {
  using Real = ScalarOfT<T>;
  const T even = d3q27::weight<Real>(q) * (drho + rho * (Real(4.5) * cu * cu - Real(1.5) * u2));
  const T odd = d3q27::weight<Real>(q) * (rho * (Real(3) * cu));
  forward = even + odd;
  backward = even - odd;
}

}  // namespace rockscour::lbm
