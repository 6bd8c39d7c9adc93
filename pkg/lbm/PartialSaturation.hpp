#pragma once
// Partially saturated cells (Noble & Torczynski 1998): moving solids cover a
// fraction eps of a cell, and the cell's collision is blended between the
// fluid's and a solid operator that drives the cell to the solid's velocity:
//   f* = (1 - B) f*_fluid + sum_s B_s (f + Omega_s),
//   Omega_s,q = f_qbar - f_q + feq_q(rho, u_s) - feq_qbar(rho, u)
// (non-equilibrium bounce-back, the default; SolidModel.hpp has the other
// operators: the bounce-back about the solid's equilibrium in partly covered
// cells, and the superposition), with Holdych's (2003) weighting per body s,
//   B_s = eps_s (tau - 1/2) / ((1 - eps) + (tau - 1/2)),  eps = sum_s eps_s <= 1,
// (or B_s = eps_s, SolidWeighting::Linear: as tau -> 1/2 Holdych's B_s
// vanishes unless eps = 1, so a body's partly covered cells turn to fluid and
// a sub-cell motion switches whole layers between solid and fluid),
// and u_s = v_s + omega_s x (x - X_s), the rigid motion at the cell centre;
// with WALE, tau is the cell's total relaxation time (molecular + eddy).
// f*_fluid is the full fluid collision (MRT or BGK, Guo forcing, WALE) of
// StreamCollideKernel, so forcing acts on the fluid share (1 - B) only.
//
// The momentum a body gives its cells in one step is B_s sum_q c_q Omega_s,q
// = B_s (rho u_s + rho u - 2 j) (j = sum c f before collision; the other
// operators' sums are at the force below): the body
// receives the opposite, the hydrodynamic force of Owen et al. 2010; the
// torque is that force's moment about X_s. Both are summed with a
// ScatterView (per-thread copies on CPUs, atomics on GPUs).
//
// A buried cell (it and its neighbours fully covered) holds only fictitious
// fluid: its solid operator is Omega_s = feq(rho, u_s) - f instead, which
// resets it to the solids' equilibrium. The bounce-back operator there
// would keep non-equilibrium populations alive for ever between a body and
// a wall or body it touches, passing momentum through the contact.
//
// This is the solids hook of StreamCollideKernel (its Solids parameter):
// once the fluid kernel has collided and stored an x-line, the line's
// covered cells are blended in place while their populations are still in
// cache; a scene without moving solids compiles the kernel with NoSolids.
// (The fluid kernel flags diverged cells; the blend of finite states with
// bounded weights stays finite.)
#include <Kokkos_ScatterView.hpp>

#include "pkg/common/Unroll.hpp"
#include "pkg/lbm/Boundary.hpp"
#include "pkg/lbm/Equilibrium.hpp"
#include "pkg/lbm/LatticeViews.hpp"
#include "pkg/lbm/SolidModel.hpp"
#include "pkg/lbm/SolidSlots.hpp"

namespace rockscour::lbm {

// Covered cells and who covers them, in lattice units. An unused slot has
// body -1. Entries are sorted by cell index; those of x-line y + ny z are
// lineStart(line) .. lineStart(line + 1) - 1.
template <class Real>
struct SolidCoverageViews {
  Kokkos::View<const long long*, MemSpace> cell;                   // (entries), ascending
  Kokkos::View<const int*, MemSpace> lineStart;                    // (ny nz + 1)
  Kokkos::View<const int**, Kokkos::LayoutRight, MemSpace> body;   // (entries, kSolidsPerCell)
  Kokkos::View<const Real**, Kokkos::LayoutRight, MemSpace> fraction;  // (entries, kSolidsPerCell)
  Kokkos::View<const std::uint8_t*, MemSpace> buried;  // (entries) neighbours all covered
};

// Rigid motion of every body, lattice units: centre X in cell coordinates
// (cell (i, j, k) has its centre at (i, j, k)), velocity and angular velocity.
template <class Real>
struct RigidMotionViews {
  using Rows = Kokkos::View<Real**, Kokkos::LayoutRight, MemSpace>;
  Rows centre;    // (bodies, 3)
  Rows velocity;  // (bodies, 3)
  Rows spin;      // (bodies, 3)
};

// Force (0..2) and torque (3..5) on each body, lattice units, one step.
using SolidLoadView = Kokkos::View<double**, Kokkos::LayoutRight, MemSpace>;
using SolidLoadScatter =
    Kokkos::Experimental::ScatterView<double**, Kokkos::LayoutRight, ExecSpace,
                                      Kokkos::Experimental::ScatterSum>;

// The Solids hook of StreamCollideKernel for moving bodies: who covers which
// cell, the bodies' motions, the weighting and the load sums.
template <class Real>
struct PartialSaturation {
  static constexpr bool present = true;
  SolidCoverageViews<Real> coverage;
  RigidMotionViews<Real> motion;
  Real tauMinusHalf;  // tau - 1/2 of the molecular viscosity
  SolidWeighting weighting = SolidWeighting::Holdych;
  SolidOperator solidOperator = SolidOperator::BounceBack;
  SolidLoadScatter loads;

  // Arm x - X, the shortest one across periodic faces.
  template <class Fluid>
  KOKKOS_INLINE_FUNCTION Real arm(const Fluid& fluid, int axis, int x, int body) const {
    Real r = Real(x) - motion.centre(body, axis);
    if (fluid.pull.box.periodic(axis)) {
      const Real n = Real(fluid.pull.shape.extent(axis));
      if (r > Real(0.5) * n) r -= n;
      else if (r < Real(-0.5) * n) r += n;
    }
    return r;
  }

  // Blend the covered cells x0 <= x < x1 of line (y, z), which `fluid` has
  // just collided and stored.
  template <class Fluid>
  KOKKOS_INLINE_FUNCTION void blendRange(const Fluid& fluid, int y, int z, int x0, int x1) const {
    const LatticeShape& sh = fluid.pull.shape;
    const long long line = y + (long long)sh.ny * z;
    int lo = coverage.lineStart(line), hi = coverage.lineStart(line + 1);
    if (lo == hi) return;
    const long long first = line * sh.nx + x0, end = line * sh.nx + x1;
    while (lo < hi) {  // first entry at or after x0 (one cell per work item on GPUs)
      const int mid = (lo + hi) / 2;
      if (coverage.cell(mid) < first) lo = mid + 1;
      else hi = mid;
    }
    for (int e = lo; e < coverage.lineStart(line + 1) && coverage.cell(e) < end; ++e)
      blendCell(fluid, e, int(coverage.cell(e) - line * sh.nx), y, z);
  }

  template <class Fluid>
  KOKKOS_INLINE_FUNCTION void blendCell(const Fluid& fluid, const long long entry, int x, int y, int z) const {
    const long long cell = coverage.cell(entry);
    if (Fluid::hasWalls && fluid.pull.kinds(cell) == SolidCell) return;
    constexpr bool LES = Fluid::hasLES;
    // The fluid kernel has just collided this cell from the same
    // populations: its result f*_fluid (and, with LES, nu_t) is read back,
    // still in cache, rather than recomputed.
    Real f[d3q27::Q], drho, j[3], u[3];
    fluid.pull.gather(x, y, z, cell, f);
    fluid.moments(f, drho, j, u);
    const Real nuT = LES ? fluid.les.eddyViscosity(cell) : Real(0);
    const Real rho = Real(1) + drho;
    const Real u2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];

    // Overlapping bodies may cover more than the cell: their fractions are
    // scaled to sum to 1, so that the weights B_s never sum past 1.
    Real eps = 0;
    for (int s = 0; s < kSolidsPerCell; ++s)
      if (coverage.body(entry, s) >= 0) eps += coverage.fraction(entry, s);
    const Real scale = eps > Real(1) ? Real(1) / eps : Real(1);
    eps = eps > Real(1) ? Real(1) : eps;
    // With LES the cell relaxes with the total viscosity: tau - 1/2 = 3 (nu + nu_t).
    const Real relaxation = LES ? tauMinusHalf + Real(3) * nuT : tauMinusHalf;
    const Real denominator = (Real(1) - eps) + relaxation;

    // f + Omega_s - feq(u_s), common to every body of the cell: the
    // non-equilibrium part of f reflected (bounce-back) or relaxed as the
    // fluid's BGK would (superposition), nothing in a buried cell.
    const bool buried = coverage.buried(entry);
    // (the solid's bounce-back subtracts feq_qbar(u_s) per body, below; in a fully
    // covered cell it would reflect the cell's velocity about u_s every step, an
    // undamped period-2 oscillation of the cell and of the force: such a cell
    // takes the non-equilibrium bounce-back, which sets its momentum to rho u_s)
    const bool aroundSolid = !buried && solidOperator == SolidOperator::SolidBounceBack && eps < Real(1);
    const bool bounceBack = solidOperator == SolidOperator::BounceBack ||
                            (solidOperator == SolidOperator::SolidBounceBack && !aroundSolid);
    const Real kept = Real(1) - Real(1) / (relaxation + Real(0.5));  // 1 - omega of the cell
    // (Loops run over the direction pairs q, opposite(q), q <= 13 = rest.)
    constexpr int pairs = d3q27::Q / 2 + 1;
    Real reflected[d3q27::Q];
    ROCKSCOUR_UNROLL
    for (int q = 0; q < pairs; ++q) {
      const int qbar = d3q27::opposite(q);
      Real eq, eqBar;
      equilibriumDeviationPair(q, drho, rho, dotLattice(q, u[0], u[1], u[2]), u2, eq, eqBar);
      const Real neq = f[q] - eq, neqBar = f[qbar] - eqBar;
      reflected[q] = buried ? Real(0) : bounceBack ? neqBar : aroundSolid ? f[qbar] : kept * neq;
      reflected[qbar] = buried ? Real(0) : bounceBack ? neq : aroundSolid ? f[q] : kept * neqBar;
    }
    Real blendedU[3] = {u[0], u[1], u[2]};
    Real bTotal = 0;
    Real solidPart[d3q27::Q];
    ROCKSCOUR_UNROLL
    for (int q = 0; q < d3q27::Q; ++q) solidPart[q] = 0;
    auto load = loads.access();
    for (int s = 0; s < kSolidsPerCell; ++s) {
      const int b = coverage.body(entry, s);
      if (b < 0) continue;
      const Real share = coverage.fraction(entry, s) * scale;
      const Real weight = weighting == SolidWeighting::Linear ? share : share * relaxation / denominator;
      if (!(weight > Real(0))) continue;
      const Real r[3] = {arm(fluid, 0, x, b), arm(fluid, 1, y, b), arm(fluid, 2, z, b)};
      const Real us[3] = {motion.velocity(b, 0) + motion.spin(b, 1) * r[2] - motion.spin(b, 2) * r[1],
                          motion.velocity(b, 1) + motion.spin(b, 2) * r[0] - motion.spin(b, 0) * r[2],
                          motion.velocity(b, 2) + motion.spin(b, 0) * r[1] - motion.spin(b, 1) * r[0]};
      const Real us2 = us[0] * us[0] + us[1] * us[1] + us[2] * us[2];
      ROCKSCOUR_UNROLL
      for (int q = 0; q < pairs; ++q) {
        const int qbar = d3q27::opposite(q);
        Real eq, eqBar;
        equilibriumDeviationPair(q, drho, rho, dotLattice(q, us[0], us[1], us[2]), us2, eq, eqBar);
        solidPart[q] += weight * (reflected[q] + eq - (aroundSolid ? eqBar : Real(0)));
        if (qbar != q) solidPart[qbar] += weight * (reflected[qbar] + eqBar - (aroundSolid ? eq : Real(0)));
      }
      // Force on the body: minus the momentum its share of the cell received,
      // sum c Omega_s = rho u_s + rho u - 2 j (bounce-back),
      // rho u_s - j + (1 - omega)(j - rho u) (superposition), 2 (rho u_s - j)
      // (the solid's bounce-back), rho u_s - j (buried).
      double F[3];
      for (int a = 0; a < 3; ++a) {
        const double toSolid = double(rho) * double(us[a]) - double(j[a]);
        const double exchanged = buried        ? toSolid
                                 : bounceBack  ? toSolid + double(rho) * double(u[a]) - double(j[a])
                                 : aroundSolid ? 2.0 * toSolid
                                               : toSolid + double(kept) * (double(j[a]) - double(rho) * double(u[a]));
        F[a] = -double(weight) * exchanged;
        load(b, a) += F[a];
        blendedU[a] += weight * (us[a] - u[a]);
      }
      load(b, 3) += double(r[1]) * F[2] - double(r[2]) * F[1];
      load(b, 4) += double(r[2]) * F[0] - double(r[0]) * F[2];
      load(b, 5) += double(r[0]) * F[1] - double(r[1]) * F[0];
      bTotal += weight;
    }
    ROCKSCOUR_UNROLL
    for (int q = 0; q < d3q27::Q; ++q) fluid.dst(q, cell) = (Real(1) - bTotal) * fluid.dst(q, cell) + solidPart[q];
    if (LES) fluid.storeVelocity(cell, blendedU, nuT);
    // The fluid kernel sampled this cell before the blend: its statistics take the blended state.
    if (fluid.stats.active) fluid.stats.resample(cell, drho, u, fluid.dst, fluid.pull.gravity);
  }
};

}  // namespace rockscour::lbm
