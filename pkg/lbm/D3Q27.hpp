#pragma once
// D3Q27 velocity set in tensor-product order: q = (cx+1) + 3(cy+1) + 9(cz+1).
// This order makes opposite(q) = 26 - q and lets moment transforms factorise
// into three 1-D passes (see MrtSuga.hpp). Rest population is q = 13.
#include <Kokkos_Core.hpp>

namespace rockscour::lbm::d3q27 {

constexpr int Q = 27;
constexpr int rest = 13;

KOKKOS_INLINE_FUNCTION constexpr int cx(int q) { return q % 3 - 1; }
KOKKOS_INLINE_FUNCTION constexpr int cy(int q) { return (q / 3) % 3 - 1; }
KOKKOS_INLINE_FUNCTION constexpr int cz(int q) { return q / 9 - 1; }
KOKKOS_INLINE_FUNCTION constexpr int c(int q, int axis) {
  return axis == 0 ? cx(q) : (axis == 1 ? cy(q) : cz(q));
}
KOKKOS_INLINE_FUNCTION constexpr int opposite(int q) { return Q - 1 - q; }
KOKKOS_INLINE_FUNCTION constexpr int index(int ex, int ey, int ez) {
  return (ex + 1) + 3 * (ey + 1) + 9 * (ez + 1);
}

// Weights factorise: w(c) = w1(cx) w1(cy) w1(cz), w1(0) = 2/3, w1(+-1) = 1/6,
// giving 8/27 (rest), 2/27 (face), 1/54 (edge), 1/216 (corner).
template <class Real>
KOKKOS_INLINE_FUNCTION constexpr Real weight1d(int ci) {
  return ci == 0 ? Real(2) / Real(3) : Real(1) / Real(6);
}
template <class Real>
KOKKOS_INLINE_FUNCTION constexpr Real weight(int q) {
  return weight1d<Real>(cx(q)) * weight1d<Real>(cy(q)) * weight1d<Real>(cz(q));
}

// Storage convention: every population array holds g_q = f_q - w_q, the
// deviation from the rest state at unit density. The stored numbers are
// small, so single precision keeps the digits that carry the flow (as in
// waLBerla and lbmpy); moments follow as rho = 1 + sum g, j = sum c g.
// Bounce-back and specular rules read the same in g, since w_q = w_opposite(q).

// Squared lattice speed of sound.
template <class Real>
KOKKOS_INLINE_FUNCTION constexpr Real cs2() {
  return Real(1) / Real(3);
}

}  // namespace rockscour::lbm::d3q27
