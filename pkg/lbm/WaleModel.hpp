#pragma once
// Wall-adapting local eddy-viscosity subgrid model, Nicoud & Ducros (1999),
// Flow Turbul. Combust. 62, 183-200:
//   nu_t = (Cw D)^2 (Sd:Sd)^(3/2) / ((S:S)^(5/2) + (Sd:Sd)^(5/4))
// with g = grad u, S = (g + g^T)/2 and Sd the traceless symmetric part of g.g.
// It vanishes in pure shear and near walls without damping functions.
// All quantities in lattice units (D = dx = 1).
#include "pkg/common/Math.hpp"

namespace rockscour::lbm {

template <class Real>
KOKKOS_INLINE_FUNCTION Real waleEddyViscosity(const Real g[3][3], Real cWale) {
  Real g2[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) g2[i][j] = g[i][0] * g[0][j] + g[i][1] * g[1][j] + g[i][2] * g[2][j];
  const Real trace = (g2[0][0] + g2[1][1] + g2[2][2]) * (Real(1) / Real(3));
  Real sdsd = 0, ss = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Real sd = Real(0.5) * (g2[i][j] + g2[j][i]) - (i == j ? trace : Real(0));
      const Real s = Real(0.5) * (g[i][j] + g[j][i]);
      sdsd += sd * sd;
      ss += s * s;
    }
  const Real denom = ss * ss * math::sqrt(ss) + math::sqrt(sdsd * math::sqrt(sdsd));
  if (!(denom > Real(0))) return Real(0);
  return cWale * cWale * sdsd * math::sqrt(sdsd) / denom;
}

}  // namespace rockscour::lbm
