#pragma once
// D3Q27 multiple-relaxation-time collision of Suga, Kuwata, Takashima &
// Chikasue (2015), Comput. Math. Appl. 69, 518-529.
//
// Suga's 27 moments are the Gram-Schmidt orthogonalisation (plain dot product
// over the 27 velocities) of the polynomials 1, c, c^2, 2cx^2-cy^2-cz^2, ...,
// cx cy cz, relaxed with a diagonal rate matrix S. Because every one of them
// lies in one symmetry class of the tensor-product basis
//   T_abc(c) = P_a(cx) P_b(cy) P_c(cz),  P_0 = 1, P_1 = c, P_2 = 3c^2 - 2,
// (itself orthogonal), M^-1 S M is block-diagonal in T: the relaxation below
// acts class by class, and the transforms to and from T factorise into three
// 1-D passes (about 330 flops instead of two dense 27x27 products). The
// equality with the dense Suga operator is checked in tests/test_lbm_mrt.py.
#include "pkg/lbm/D3Q27.hpp"

namespace rockscour::lbm {

template <class Real>
struct MrtSuga {
  static constexpr const char* name = "MRT";

  // Rates of the non-hydrodynamic moments, Suga et al. 2015 (numbering of
  // their moment list). The shear rate (moments 5-9) comes from the viscosity
  // and the third-order rate of moments 10-12 follows it: s = 8(2-s_nu)/(8-s_nu).
  struct Rates {
    Real energy = Real(1.54);         // s_4: c^2 (bulk viscosity)
    Real fourthTrace = Real(1.4);     // s_16: c^4
    Real sixth = Real(1.61);          // s_17: c^6
    Real fourthDeviator = Real(1.98); // s_18,19: (2cx^2-cy^2-cz^2)c^2, (cy^2-cz^2)c^2
    Real fourthShear = Real(1.98);    // s_20-22: cx cy c^2 ...
    Real fifth = Real(1.83);          // s_13-15: c^4 cx ...
    Real thirdAnti = Real(1.74);      // s_23-25: cx(cy^2-cz^2) ...
    Real thirdXYZ = Real(1.74);       // s_26: cx cy cz
  };

  KOKKOS_INLINE_FUNCTION static Real thirdOrderRate(Real omegaShear) {
    return Real(8) * (Real(2) - omegaShear) / (Real(8) - omegaShear);
  }

  // Moment index in the tensor-product basis: a + 3b + 9c for T_abc.
  KOKKOS_INLINE_FUNCTION static void forward1d(Real& a, Real& b, Real& c) {
    const Real s = a + c;
    const Real m0 = s + b, m1 = c - a;
    const Real m2 = s - Real(2) * b;  // P_2 = 3c^2 - 2: +1 at c = +-1, -2 at c = 0
    a = m0;
    b = m1;
    c = m2;
  }
  // Inverse of forward1d: h(c) = sum_n m_n P_n(c) / |P_n|^2, norms 3, 2, 6.
  KOKKOS_INLINE_FUNCTION static void inverse1d(Real& m0, Real& m1, Real& m2) {
    const Real t0 = m0 * (Real(1) / Real(3));
    const Real t2 = m2 * (Real(1) / Real(6));
    const Real t1 = m1 * Real(0.5);
    const Real hm = t0 - t1 + t2;
    const Real h0 = t0 - Real(2) * t2;
    const Real hp = t0 + t1 + t2;
    m0 = hm;
    m1 = h0;
    m2 = hp;
  }

  template <class Op>
  KOKKOS_INLINE_FUNCTION static void threePasses(Real v[d3q27::Q], Op op) {
    for (int k = 0; k < 9; ++k) op(v[3 * k], v[3 * k + 1], v[3 * k + 2]);  // x lines
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < 3; ++i) op(v[i + 9 * k], v[i + 3 + 9 * k], v[i + 6 + 9 * k]);  // y
    for (int i = 0; i < 9; ++i) op(v[i], v[i + 9], v[i + 18]);  // z lines
  }

  // Relax a class of three moments with equal norms: the isotropic part
  // (their mean) with sTrace, the deviatoric part with sDev.
  KOKKOS_INLINE_FUNCTION static void relaxTraceDeviator(Real& a, Real& b, Real& c, Real sTrace,
                                                        Real sDev) {
    const Real mean = (a + b + c) * (Real(1) / Real(3));
    const Real shift = (sTrace - sDev) * mean;
    a = sDev * a + shift;
    b = sDev * b + shift;
    c = sDev * c + shift;
  }
  // Relax a pair of third-order moments: symmetric sum with sSym, difference with sAnti.
  KOKKOS_INLINE_FUNCTION static void relaxPair(Real& a, Real& b, Real sSym, Real sAnti) {
    const Real sym = Real(0.5) * (a + b), anti = Real(0.5) * (a - b);
    a = sSym * sym + sAnti * anti;
    b = sSym * sym - sAnti * anti;
  }

  // h holds f - feq (+ Fbar/2); on return it holds M^-1 S M h.
  KOKKOS_INLINE_FUNCTION static void relax(Real h[d3q27::Q], Real omegaShear, const Rates& r) {
    threePasses(h, [](Real& a, Real& b, Real& c) { forward1d(a, b, c); });
    const Real sNu = omegaShear, sQ = thirdOrderRate(omegaShear);
    h[0] = h[1] = h[3] = h[9] = Real(0);                           // rho, j: conserved
    relaxTraceDeviator(h[2], h[6], h[18], r.energy, sNu);           // T200 class
    h[4] *= sNu;                                                    // T110 class
    h[10] *= sNu;
    h[12] *= sNu;
    relaxPair(h[7], h[19], sQ, r.thirdAnti);                        // T120, T102
    relaxPair(h[5], h[21], sQ, r.thirdAnti);                        // T210, T012
    relaxPair(h[11], h[15], sQ, r.thirdAnti);                       // T201, T021
    h[13] *= r.thirdXYZ;                                            // T111
    relaxTraceDeviator(h[8], h[20], h[24], r.fourthTrace, r.fourthDeviator);  // T220 class
    h[14] *= r.fourthShear;                                         // T211 class
    h[16] *= r.fourthShear;
    h[22] *= r.fourthShear;
    h[17] *= r.fifth;                                               // T221 class
    h[23] *= r.fifth;
    h[25] *= r.fifth;
    h[26] *= r.sixth;                                               // T222
    threePasses(h, [](Real& a, Real& b, Real& c) { inverse1d(a, b, c); });
  }
};

}  // namespace rockscour::lbm
