#pragma once
// Wall-adapting local eddy-viscosity subgrid model, Nicoud & Ducros (1999),
// Flow Turbul. Combust. 62, 183-200:
//   nu_t = (Cw D)^2 (Sd:Sd)^(3/2) / ((S:S)^(5/2) + (Sd:Sd)^(5/4))
// with g = grad u, S = (g + g^T)/2 and Sd the traceless symmetric part of g.g.
// It vanishes in pure shear and near walls without damping functions.
// All quantities in lattice units (D = dx = 1); T is Real or a Pack.
#include "pkg/common/Pack.hpp"

namespace rockscour::lbm {

template <class T>
KOKKOS_FORCEINLINE_FUNCTION T waleEddyViscosity(const T g[3][3], ScalarOfT<T> cWale) {
  using Real = ScalarOfT<T>;
  T g2[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) g2[i][j] = g[i][0] * g[0][j] + g[i][1] * g[1][j] + g[i][2] * g[2][j];
  const T trace = (g2[0][0] + g2[1][1] + g2[2][2]) * (Real(1) / Real(3));
  T sdsd(Real(0)), ss(Real(0));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      T sd = Real(0.5) * (g2[i][j] + g2[j][i]);
      if (i == j) sd -= trace;
      const T s = Real(0.5) * (g[i][j] + g[j][i]);
      sdsd += sd * sd;
      ss += s * s;
    }
  const T rootSdsd = rockscour::sqrt(sdsd);
  const T denom = ss * ss * rockscour::sqrt(ss) + sdsd * rockscour::sqrt(rootSdsd);
  // Zero gradient gives 0/0: the floor (a literal, usable in device code and
  // above float's smallest normal) makes it 0 without a branch.
  return (cWale * cWale) * sdsd * rootSdsd / rockscour::max(denom, Real(1e-30));
}

}  // namespace rockscour::lbm
