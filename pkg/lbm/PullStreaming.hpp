#pragma once
// Pull streaming: the populations arriving at a cell are read from its
// upstream neighbours' post-collision values; where the upstream site is a
// solid cell or lies beyond a non-periodic face, the boundary rule of that
// face supplies the population instead (BoundaryRules below). Scenes with no
// walls and no solid cells compile the periodic-only path (Walls = false).
#include "pkg/common/Unroll.hpp"
#include "pkg/lbm/Boundary.hpp"
#include "pkg/lbm/CellMoments.hpp"
#include "pkg/lbm/D3Q27.hpp"
#include "pkg/lbm/Equilibrium.hpp"
#include "pkg/lbm/LatticeViews.hpp"

namespace rockscour::lbm {

template <class Real>
struct WrappedNeighbours {
  // Upstream coordinate for velocity component c in {-1,0,1}: index c+1.
  int sx[3], sy[3], sz[3];
  KOKKOS_INLINE_FUNCTION WrappedNeighbours(const LatticeShape& s, int x, int y, int z) {
    sx[0] = x + 1 == s.nx ? 0 : x + 1;
    sx[1] = x;
    sx[2] = x == 0 ? s.nx - 1 : x - 1;
    sy[0] = y + 1 == s.ny ? 0 : y + 1;
    sy[1] = y;
    sy[2] = y == 0 ? s.ny - 1 : y - 1;
    sz[0] = z + 1 == s.nz ? 0 : z + 1;
    sz[1] = z;
    sz[2] = z == 0 ? s.nz - 1 : z - 1;
  }
};

template <class Real, bool Walls>
struct PullStreaming {
  Kokkos::View<const Real**, Kokkos::LayoutRight, MemSpace> src;  // post-collision, time t
  LatticeShape shape;
  BoxBoundaries<Real> box;
  Kokkos::View<const std::uint8_t*, MemSpace> kinds;  // read only when Walls
  Real gravity[3] = {0, 0, 0};  // body acceleration g (F = rho g), for the outlet's velocity

  KOKKOS_INLINE_FUNCTION void gatherPeriodic(int x, int y, int z, Real f[d3q27::Q]) const {
    const WrappedNeighbours<Real> n(shape, x, y, z);
    ROCKSCOUR_UNROLL
    for (int q = 0; q < d3q27::Q; ++q)
      f[q] = src(q, shape.index(n.sx[q % 3], n.sy[(q / 3) % 3], n.sz[q / 9]));
  }

  KOKKOS_INLINE_FUNCTION void gather(int x, int y, int z, long long cell,
                                     Real f[d3q27::Q]) const {
    if (!Walls || kinds(cell) == FluidInterior) {
      gatherPeriodic(x, y, z, f);
      return;
    }
    gatherNearBoundary(x, y, z, cell, f);
  }

  // Rank of a face rule when a diagonal population crosses two faces: walls
  // win, a moving wall (a lid) over a resting one, whatever the orientation.
  KOKKOS_INLINE_FUNCTION static int precedence(FaceType t) {
    switch (t) {
      case FaceType::MovingWall: return 5;
      case FaceType::NoSlip: return 4;
      case FaceType::VelocityInlet: return 3;
      case FaceType::PressureOutlet:
      case FaceType::EquilibriumOutlet: return 2;
      case FaceType::Outflow: return 1;
      default: return 0;
    }
  }

  // The rule of `face` at the boundary cell `here`: a velocity inlet inside
  // the face's inflow patch, the face's own rule elsewhere.
  KOKKOS_INLINE_FUNCTION FaceType typeAt(int face, const int here[3]) const {
    const InflowPatch<Real>& p = box.patch[face];
    if (p.present() && p.inside(faceCellIndex(face, here, shape.nx, shape.ny))) return FaceType::VelocityInlet;
    return box.face[face].type;
  }

  // Wall or inflow velocity of `face` where population q, arriving at
  // boundary cell `here` from it, was reflected at the half-way wall
  // [lattice]: the patch's inside it, the face rule's own elsewhere. A
  // diagonal link meets the wall at here - c_q/2 along the face, so the
  // profile is averaged over the face cells it passes between (as Ladd evaluates a moving body's velocity at
  // the link's midpoint): sampling the cell's own value there would make the
  // mass flux first order wherever the profile varies along the face. Only
  // patch cells are averaged (a patch's edge keeps its cell's value); the
  // fluctuation is the cell's own.
  KOKKOS_INLINE_FUNCTION void inflowAt(int face, int q, const int here[3], Real u[3]) const {
    const InflowPatch<Real>& p = box.patch[face];
    const long long fc = p.present() ? faceCellIndex(face, here, shape.nx, shape.ny) : 0;
    if (!p.present() || !p.inside(fc)) {
      for (int a = 0; a < 3; ++a) u[a] = box.face[face].velocity[a];
      return;
    }
    // The tangential steps the link makes, where the face cell it reaches is in the patch.
    const int axis = face / 2, t0 = axis == 0 ? 1 : 0, t1 = axis == 2 ? 1 : 2;
    int step[2] = {-d3q27::c(q, t0), -d3q27::c(q, t1)};
    const int tangent[2] = {t0, t1};
    for (int k = 0; k < 2; ++k) {
      if (!step[k]) continue;
      int there[3] = {here[0], here[1], here[2]};
      there[tangent[k]] += step[k];
      if (there[tangent[k]] < 0 || there[tangent[k]] >= shape.extent(tangent[k]) ||
          !p.inside(faceCellIndex(face, there, shape.nx, shape.ny)))
        step[k] = 0;
    }
    // Summed in pairs, so that a uniform profile keeps its value bit for bit.
    Real pair[2][3] = {{0, 0, 0}, {0, 0, 0}};
    int count = 0;
    for (int k0 = 0; k0 <= (step[0] ? 1 : 0); ++k0)
      for (int k1 = 0; k1 <= (step[1] ? 1 : 0); ++k1) {
        int there[3] = {here[0], here[1], here[2]};
        there[t0] += k0 * step[0];
        there[t1] += k1 * step[1];
        const long long c = faceCellIndex(face, there, shape.nx, shape.ny);
        if (!p.inside(c)) continue;  // a diagonal neighbour past a curved patch edge
        for (int a = 0; a < 3; ++a) pair[k0][a] += p.velocity(c, a);
        ++count;
      }
    const bool fluctuates = p.fluctuation.extent(0) > 0;
    for (int a = 0; a < 3; ++a)
      u[a] = p.amplitude * ((pair[0][a] + pair[1][a]) / Real(count) + (fluctuates ? p.fluctuation(fc, a) : Real(0)));
  }

  KOKKOS_FUNCTION void gatherNearBoundary(int x, int y, int z, long long cell,
                                                   Real f[d3q27::Q]) const {
    const int here[3] = {x, y, z};
    bool haveOwnMoments = false;
    int outletFace = -1;  // the face whose outlet state rhoOut, uOut holds
    Real rho = 1, u[3] = {0, 0, 0}, rhoOut = 1, uOut[3] = {0, 0, 0};
    for (int q = 0; q < d3q27::Q; ++q) {
      const int qbar = d3q27::opposite(q);
      int s[3];
      int crossed = 0, rule = -1;
      FaceType type = FaceType::Periodic;
      for (int a = 0; a < 3; ++a) {
        s[a] = here[a] - d3q27::c(q, a);
        const int n = shape.extent(a);
        if (s[a] >= 0 && s[a] < n) continue;
        if (box.periodic(a)) {
          s[a] = s[a] < 0 ? s[a] + n : s[a] - n;
          continue;
        }
        crossed |= 1 << a;
        const int face = 2 * a + (s[a] >= n ? 1 : 0);
        const FaceType t = typeAt(face, here);
        if (rule < 0 || precedence(t) > precedence(type)) {
          rule = face;
          type = t;
        }
      }
      if (!crossed) {
        const long long sc = shape.index(s[0], s[1], s[2]);
        f[q] = kinds(sc) == SolidCell ? src(qbar, cell) : src(q, sc);
        continue;
      }
      const FaceRule<Real>& r = box.face[rule];
      const Real w = d3q27::weight<Real>(q);
      switch (type) {
        case FaceType::MovingWall:
        case FaceType::VelocityInlet: {
          // Ladd's moving bounce-back, with the cell's density so that the
          // wall/inflow velocity (not momentum) is imposed when the density
          // departs from 1 (e.g. the pressure drop of a long channel).
          if (!haveOwnMoments) {
            ownMoments(cell, rho, u);
            haveOwnMoments = true;
          }
          Real uw[3];
          inflowAt(rule, q, here, uw);
          const Real cu = d3q27::cx(q) * uw[0] + d3q27::cy(q) * uw[1] + d3q27::cz(q) * uw[2];
          f[q] = src(qbar, cell) + Real(6) * w * rho * cu;
          break;
        }
        case FaceType::PressureOutlet:
        case FaceType::EquilibriumOutlet: {
          // Both fix the density at the half-way wall, following the
          // hydrostatic profile where the lattice carries gravity.
          //   PressureOutlet: anti-bounce-back, the wall velocity extrapolated
          //     to second order from the cell and its inner neighbour
          //     (Krueger et al. 2017, sec. 5.3.5);
          //   EquilibriumOutlet: the incoming population at equilibrium with
          //     the cell's velocity, dropping the non-equilibrium part that
          //     destabilises anti-bounce-back at tau near 1/2.
          const bool antiBounceBack = type == FaceType::PressureOutlet;
          if (outletFace != rule) {  // once per cell and outlet face (an edge may touch two)
            outletState(rule, here, cell, uOut, rhoOut, antiBounceBack);
            outletFace = rule;
          }
          const Real cu = d3q27::cx(q) * uOut[0] + d3q27::cy(q) * uOut[1] + d3q27::cz(q) * uOut[2];
          const Real u2 = uOut[0] * uOut[0] + uOut[1] * uOut[1] + uOut[2] * uOut[2];
          // In g = f - w: g_q = -g*_qbar + 2w[(rho_out - 1) + rho_out (4.5 cu^2 - 1.5 u^2)].
          f[q] = antiBounceBack
                     ? -src(qbar, cell) +
                           Real(2) * w * ((rhoOut - Real(1)) + rhoOut * (Real(4.5) * cu * cu - Real(1.5) * u2))
                     : equilibriumDeviation(q, rhoOut - Real(1), rhoOut, cu, u2);
          break;
        }
        case FaceType::Outflow: {
          // Zero normal gradient: the population that reaches the layer one
          // cell inside, taken from that layer (first order).
          for (int a = 0; a < 3; ++a)
            if (crossed & (1 << a)) s[a] = here[a];
          const long long sc = shape.index(s[0], s[1], s[2]);
          f[q] = kinds(sc) == SolidCell ? src(qbar, cell) : src(q, sc);
          break;
        }
        case FaceType::FreeSlip: {
          // Specular reflection: the population left the tangential upstream
          // site with its normal components reversed.
          int e[3];
          for (int a = 0; a < 3; ++a) {
            e[a] = d3q27::c(q, a);
            if (crossed & (1 << a)) {
              e[a] = -e[a];
              s[a] = here[a];
            }
          }
          const long long sc = shape.index(s[0], s[1], s[2]);
          f[q] = kinds(sc) == SolidCell ? src(qbar, cell) : src(d3q27::index(e[0], e[1], e[2]), sc);
          break;
        }
        default:  // NoSlip
          f[q] = src(qbar, cell);
      }
    }
  }

  // Density and velocity at the half-way wall of pressure outlet `face` next
  // to boundary cell `here`: with `extrapolate` u_w = u(here) + (u(here) -
  // u(inner))/2, inner the neighbour one cell in along the face normal
  // (u(here) alone without, or if that is solid or outside);
  // rho_w = density + densityGradient . x_w.
  KOKKOS_INLINE_FUNCTION void outletState(int face, const int here[3], long long cell, Real uWall[3],
                                          Real& rhoWall, bool extrapolate) const {
    const FaceRule<Real>& r = box.face[face];
    const int axis = face / 2, side = face % 2;
    Real rhoHere, uHere[3];
    ownMoments(cell, rhoHere, uHere);
    int inner[3] = {here[0], here[1], here[2]};
    inner[axis] += side ? -1 : 1;
    const bool haveInner = extrapolate && inner[axis] >= 0 && inner[axis] < shape.extent(axis) &&
                           kinds(shape.index(inner[0], inner[1], inner[2])) != SolidCell;
    Real rhoIn = rhoHere, uIn[3] = {uHere[0], uHere[1], uHere[2]};
    if (haveInner) ownMoments(shape.index(inner[0], inner[1], inner[2]), rhoIn, uIn);
    rhoWall = r.density;
    for (int a = 0; a < 3; ++a) {
      uWall[a] = Real(1.5) * uHere[a] - Real(0.5) * uIn[a];
      const Real xWall = a == axis ? Real(side ? shape.extent(a) : 0) : Real(here[a]) + Real(0.5);
      rhoWall += r.densityGradient[a] * xWall;
    }
  }

  // Density and velocity at time t from the cell's own post-collision
  // populations: collision keeps rho and adds F = rho g to the momentum, so
  // u = sum c f* / rho - g/2 is exact.
  KOKKOS_INLINE_FUNCTION void ownMoments(long long cell, Real& rho, Real u[3]) const {
    storedMoments(src, cell, gravity, rho, u);
  }
};

}  // namespace rockscour::lbm
