#pragma once
// The fused stream-collide kernel: pull the populations (PullStreaming),
// take moments, relax with the collision model, add the Guo source, store.
// Compile-time switches remove what a scene does not use:
//   Forcing - body acceleration (Guo 2002),
//   LES     - WALE eddy viscosity from the stored velocity field,
//   Walls   - any non-periodic face or solid cell.
#include "pkg/common/Math.hpp"
#include "pkg/lbm/Equilibrium.hpp"
#include "pkg/lbm/GuoForcing.hpp"
#include "pkg/lbm/PullStreaming.hpp"
#include "pkg/lbm/WaleModel.hpp"

namespace rockscour::lbm {

// Limits beyond which a cell is declared diverged: density must stay positive
// and finite, and the speed below the lattice speed 1 (far past any valid
// low-Mach state; NaN fails every comparison and is caught too).
template <class Real>
struct DivergenceLimits {
  Real rhoMax = Real(1e3);
  Real speed2Max = Real(1);
};

template <class Real>
struct EddyViscosityFields {
  Kokkos::View<const Real**, Kokkos::LayoutRight, MemSpace> velocityOld;  // (3, cells), time t
  VectorFieldView<Real> velocityNew;                                     // (3, cells), time t+1
  ScalarFieldView<Real> eddyViscosity;                                   // nu_t [lattice]
  Real cWale = Real(0.5);
};

template <class Real, class Collision, bool Forcing, bool LES, bool Walls>
struct StreamCollideKernel {
  PullStreaming<Real, Walls> pull;
  PopulationView<Real> dst;
  Real omegaShear;          // 1/tau of the molecular viscosity
  Real nuMolecular;         // (tau - 1/2)/3, used with the eddy viscosity
  typename Collision::Rates rates;
  EddyViscosityFields<Real> les;
  DivergenceLimits<Real> limits;
  CellIndexFlag firstDiverged;

  KOKKOS_INLINE_FUNCTION void operator()(const long long item) const {
    int x0, x1, y, z;
    pull.shape.decompose(item, x0, x1, y, z);
    for (int x = x0; x < x1; ++x) updateCell(x, y, z);
  }

  KOKKOS_INLINE_FUNCTION void updateCell(int x, int y, int z) const {
    const long long cell = pull.shape.index(x, y, z);
    if (Walls && pull.kinds(cell) == SolidCell) return;
    Real f[d3q27::Q];
    pull.gather(x, y, z, cell, f);

    Real rho = 0, jx = 0, jy = 0, jz = 0;
    for (int q = 0; q < d3q27::Q; ++q) {
      rho += f[q];
      jx += d3q27::cx(q) * f[q];
      jy += d3q27::cy(q) * f[q];
      jz += d3q27::cz(q) * f[q];
    }
    const Real* g = pull.gravity;
    const Real inv = Real(1) / rho;
    const Real ux = jx * inv + (Forcing ? Real(0.5) * g[0] : Real(0));
    const Real uy = jy * inv + (Forcing ? Real(0.5) * g[1] : Real(0));
    const Real uz = jz * inv + (Forcing ? Real(0.5) * g[2] : Real(0));
    if (!(rho > Real(0) && rho < limits.rhoMax &&
          ux * ux + uy * uy + uz * uz < limits.speed2Max))
      Kokkos::atomic_fetch_min(&firstDiverged(), cell);

    Real omega = omegaShear;
    if (LES) {
      Real grad[3][3];
      velocityGradient(x, y, z, grad);
      const Real nuT = waleEddyViscosity(grad, les.cWale);
      omega = Real(1) / (Real(3) * (nuMolecular + nuT) + Real(0.5));
      les.velocityNew(0, cell) = ux;
      les.velocityNew(1, cell) = uy;
      les.velocityNew(2, cell) = uz;
      les.eddyViscosity(cell) = nuT;
    }

    Real h[d3q27::Q], source[d3q27::Q];
    for (int q = 0; q < d3q27::Q; ++q) {
      h[q] = f[q] - equilibrium(q, rho, ux, uy, uz);
      if (Forcing) {
        source[q] = guoSource(q, ux, uy, uz, rho * g[0], rho * g[1], rho * g[2]);
        h[q] += Real(0.5) * source[q];
      }
    }
    Collision::relax(h, omega, rates);
    for (int q = 0; q < d3q27::Q; ++q)
      dst(q, cell) = f[q] - h[q] + (Forcing ? source[q] : Real(0));
  }

  // Second-order central differences of the stored velocity (one-sided at
  // non-periodic faces). Solid cells store zero velocity.
  KOKKOS_INLINE_FUNCTION void velocityGradient(int x, int y, int z, Real grad[3][3]) const {
    const int here[3] = {x, y, z};
    for (int b = 0; b < 3; ++b) {
      int lo[3] = {x, y, z}, hi[3] = {x, y, z};
      const int n = pull.shape.extent(b);
      Real span = 2;
      if (here[b] + 1 < n) hi[b] += 1;
      else if (pull.box.periodic(b)) hi[b] = 0;
      else span -= 1;
      if (here[b] > 0) lo[b] -= 1;
      else if (pull.box.periodic(b)) lo[b] = n - 1;
      else span -= 1;
      const long long ch = pull.shape.index(hi[0], hi[1], hi[2]);
      const long long cl = pull.shape.index(lo[0], lo[1], lo[2]);
      const Real inv = span > Real(0) ? Real(1) / span : Real(0);
      for (int a = 0; a < 3; ++a)
        grad[a][b] = (les.velocityOld(a, ch) - les.velocityOld(a, cl)) * inv;
    }
  }
};

}  // namespace rockscour::lbm
