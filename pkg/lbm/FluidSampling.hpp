#pragma once
// Kernels that sample the stored state without copying the whole field:
// probes (trilinear interpolation at points), running statistics (Welford's
// mean and variance per cell) and the mass crossing a plane of links.
// Each reads the post-collision populations of the current time.
#include <cmath>

#include "pkg/common/Math.hpp"
#include "pkg/lbm/Boundary.hpp"
#include "pkg/lbm/CellMoments.hpp"
#include "pkg/lbm/D3Q27.hpp"
#include "pkg/lbm/LatticeViews.hpp"
#include "pkg/lbm/RunningStatistics.hpp"

namespace rockscour::lbm {

using ConstPopulationView = Kokkos::View<const Real**, Kokkos::LayoutRight, MemSpace>;

// Lower corner index and weight of the interpolation along one axis for the
// cell-centre coordinate x (cell i at x = i): wrapped across a periodic
// axis, held at the edge cell's value between it and a wall.
KOKKOS_INLINE_FUNCTION void interpolationStencil(double x, int n, bool periodic, int& i0, int& i1, double& w) {
  double base = math::floor(x);
  w = x - base;
  i0 = int(base);
  if (periodic) {
    i0 = ((i0 % n) + n) % n;
    i1 = (i0 + 1) % n;
    return;
  }
  if (i0 < 0) { i0 = 0; w = 0; }
  if (i0 > n - 1) { i0 = n - 1; w = 0; }
  i1 = i0 + 1 < n ? i0 + 1 : i0;
}

// Density and velocity at points (lattice coordinates) from the fluid
// corners of their interpolation cube (weights renormalised over fluid cells;
// a point with only solid corners gives NaN).
struct ProbeKernel {
  ConstPopulationView f;
  Kokkos::View<const std::uint8_t*, MemSpace> kinds;  // may be empty
  Kokkos::View<const double**, Kokkos::LayoutRight, MemSpace> points;  // (points, 3)
  Kokkos::View<double**, Kokkos::LayoutRight, MemSpace> out;           // (points, 4): rho, ux, uy, uz
  LatticeShape shape;
  bool periodic[3];
  double gravity[3];
  KOKKOS_INLINE_FUNCTION void operator()(const long long p) const {
    int lo[3], hi[3];
    double w[3];
    for (int a = 0; a < 3; ++a) interpolationStencil(points(p, a), shape.extent(a), periodic[a], lo[a], hi[a], w[a]);
    double sum[4] = {0, 0, 0, 0}, weight = 0;
    for (int corner = 0; corner < 8; ++corner) {
      int c[3];
      double wc = 1;
      for (int a = 0; a < 3; ++a) {
        const bool up = (corner >> a) & 1;
        c[a] = up ? hi[a] : lo[a];
        wc *= up ? w[a] : 1.0 - w[a];
      }
      if (wc == 0.0) continue;
      const long long cell = shape.index(c[0], c[1], c[2]);
      if (kinds.extent(0) && kinds(cell) == SolidCell) continue;
      double rho, u[3];
      storedMoments(f, cell, gravity, rho, u);
      sum[0] += wc * rho;
      for (int a = 0; a < 3; ++a) sum[1 + a] += wc * u[a];
      weight += wc;
    }
    for (int k = 0; k < 4; ++k) out(p, k) = weight > 0 ? sum[k] / weight : NAN;
  }
};

// One more sample of every cell's pressure and velocity from the stored
// populations (RunningStatistics; solid cells sample zeros).
struct StatisticsUpdate {
  ConstPopulationView f;
  Kokkos::View<const std::uint8_t*, MemSpace> kinds;  // may be empty
  RunningStatistics stats;
  double gravity[3];
  KOKKOS_INLINE_FUNCTION void operator()(const long long cell) const {
    double value[4] = {0, 0, 0, 0};
    if (!(kinds.extent(0) && kinds(cell) == SolidCell)) RunningStatistics::storedSample(f, cell, gravity, value);
    stats.add(cell, value);
  }
};

// Mass the next streaming carries across the plane between layers `layer`
// and `layer` + 1 along `axis` (positive along the axis), summed over the
// plane's cells: sum of f*_q with c_q,axis = +1 leaving the lower layer minus
// those with -1 leaving the upper one, between fluid cells. Exact for an
// interior plane whose edges meet periodic, no-slip or free-slip faces: these
// are the values the pull reads (a free-slip face reflects its links across).
// Where the plane meets an open face (inlet, outlet, outflow, moving wall) the
// links leaving through that face's edge are not counted.
struct PlaneMassFlux {
  ConstPopulationView f;
  Kokkos::View<const std::uint8_t*, MemSpace> kinds;  // may be empty
  LatticeShape shape;
  int axis, layer;
  FaceType tangentType[numFaces];  // the face rules (only those of the two other axes are read)
  KOKKOS_INLINE_FUNCTION void operator()(const long long item, double& sum) const {
    const int t0 = axis == 0 ? 1 : 0, t1 = axis == 2 ? 1 : 2;
    const int n0 = shape.extent(t0);
    int here[3];
    here[axis] = layer;
    here[t0] = int(item % n0);
    here[t1] = int(item / n0);
    for (int q = 0; q < d3q27::Q; ++q) {
      const int cn = d3q27::c(q, axis);
      if (cn == 0) continue;
      // The link leaves `from` (lower layer for cn = +1, upper for -1) and
      // enters the cell across the plane shifted by the tangential components.
      int from[3] = {here[0], here[1], here[2]}, to[3];
      if (cn < 0) from[axis] = layer + 1;
      bool inside = true;
      for (int a = 0; a < 3; ++a) {
        to[a] = from[a] + d3q27::c(q, a);
        if (a == axis) continue;
        const int n = shape.extent(a);
        if (to[a] < 0 || to[a] >= n) {
          const FaceType side = tangentType[2 * a + (to[a] >= n ? 1 : 0)];
          if (side == FaceType::Periodic) to[a] = (to[a] + n) % n;
          else if (side == FaceType::FreeSlip) to[a] = from[a];  // reflected: still crosses the plane
          else inside = false;  // bounced back by a wall, or through an open face: not across
        }
      }
      if (!inside) continue;
      const long long fromCell = shape.index(from[0], from[1], from[2]);
      const long long toCell = shape.index(to[0], to[1], to[2]);
      if (kinds.extent(0) && (kinds(fromCell) == SolidCell || kinds(toCell) == SolidCell)) continue;
      sum += cn * (d3q27::weight<double>(q) + double(f(q, fromCell)));
    }
  }
};

}  // namespace rockscour::lbm
