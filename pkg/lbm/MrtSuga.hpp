#pragma once
// D3Q27 multiple-relaxation-time collision of Suga, Kuwata, Takashima &
// Chikasue (2015), Comput. Math. Appl. 69, 518-529: their 27 moment
// polynomials (1, c, c^2, 2cx^2-cy^2-cz^2, ..., cx cy cz) and relaxation
// rates, orthogonalised with respect to the lattice weights.
//
// Why weighted: orthogonalised with the plain dot product (as the polynomial
// list is usually read), the moments of the rest equilibrium w_q rho are not
// zero beyond density, density fluctuations feed the fast-relaxing moments,
// and a fluid at rest is linearly unstable at the paper's rates (largest
// amplification 1.03 per step at tau = 0.6 on 16^3; tests/test_lbm_mrt.py
// computes it). With weighted orthogonality the linearised collision is
// symmetric in the weighted inner product and every mode decays.
//
// Every orthogonalised moment lies in one symmetry class of the weighted
// tensor-product (Hermite) basis
//   T_abc(c) = P_a(cx) P_b(cy) P_c(cz),  P_0 = 1, P_1 = c, P_2 = 3c^2 - 1,
// so M^-1 S M is block-diagonal in T: the relaxation below acts class by
// class, and the transforms to and from T factorise into three 1-D passes
// (about 330 flops instead of two dense 27x27 products). Equality with the
// dense operator built from Suga's polynomials is checked in
// tests/test_lbm_mrt.py.
#include "pkg/common/Pack.hpp"
#include "pkg/common/Unroll.hpp"
#include "pkg/lbm/D3Q27.hpp"

namespace rockscour::lbm {

template <class Real>
struct MrtSuga {
  static constexpr const char* name = "MRT";
  static constexpr bool relaxesInMomentSpace = true;  // collideInMomentSpace()
  // CPU cell pack: one vector register (AMD EPYC, AVX2: 32 bytes ran 3-4 %,
  // with forcing 8-9 %, faster than 64 in one run, within 5 % either way in
  // another; AVX-512: 64 faster than 32 or 128).
  static constexpr int packBytes = kVectorBytes;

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

  template <class T>
  KOKKOS_FORCEINLINE_FUNCTION static T thirdOrderRate(const T& omegaShear) {
    return Real(8) * (Real(2) - omegaShear) / (Real(8) - omegaShear);
  }

  // Moment index in the tensor-product basis: a + 3b + 9c for T_abc.
  template <class T>
  KOKKOS_FORCEINLINE_FUNCTION static void forward1d(T& a, T& b, T& c) {
    const T s = a + c;
    const T m0 = s + b, m1 = c - a;
    const T m2 = Real(2) * s - b;  // P_2 = 3c^2 - 1: 2 at c = +-1, -1 at c = 0
    a = m0;
    b = m1;
    c = m2;
  }
  // Inverse of forward1d: h(c) = w(c) sum_n m_n P_n(c) / N_n with the
  // weighted norms N = 1, 1/3, 2 and w = 1/6, 2/3, 1/6.
  template <class T>
  KOKKOS_FORCEINLINE_FUNCTION static void inverse1d(T& m0, T& m1, T& m2) {
    const T side = (m0 + m2) * (Real(1) / Real(6));
    const T odd = m1 * Real(0.5);
    const T hm = side - odd;
    const T h0 = (m0 - Real(0.5) * m2) * (Real(2) / Real(3));
    const T hp = side + odd;
    m0 = hm;
    m1 = h0;
    m2 = hp;
  }

  struct Forward {
    template <class T>
    KOKKOS_FORCEINLINE_FUNCTION void operator()(T& a, T& b, T& c) const { forward1d(a, b, c); }
  };
  struct Inverse {
    template <class T>
    KOKKOS_FORCEINLINE_FUNCTION void operator()(T& a, T& b, T& c) const { inverse1d(a, b, c); }
  };

  template <class T, class Op>
  KOKKOS_FORCEINLINE_FUNCTION static void threePasses(T v[d3q27::Q], Op op) {
    ROCKSCOUR_UNROLL
    for (int k = 0; k < 9; ++k) op(v[3 * k], v[3 * k + 1], v[3 * k + 2]);  // x lines
    ROCKSCOUR_UNROLL
    for (int k = 0; k < 3; ++k) {
      ROCKSCOUR_UNROLL
      for (int i = 0; i < 3; ++i) op(v[i + 9 * k], v[i + 3 + 9 * k], v[i + 6 + 9 * k]);  // y
    }
    ROCKSCOUR_UNROLL
    for (int i = 0; i < 9; ++i) op(v[i], v[i + 9], v[i + 18]);  // z lines
  }

  // A class of three moments with equal norms: the isotropic part (their
  // mean) is kept by kTrace, the deviatoric part by kDev (k = 1 - s).
  template <class T, class KTrace, class KDev>
  KOKKOS_FORCEINLINE_FUNCTION static void keepTraceDeviator(T& a, T& b, T& c, const KTrace& kTrace,
                                                            const KDev& kDev) {
    const T shift = (kTrace - kDev) * ((a + b + c) * (Real(1) / Real(3)));
    a = kDev * a + shift;
    b = kDev * b + shift;
    c = kDev * c + shift;
  }
  // A pair of third-order moments: symmetric sum kept by kSym, difference by kAnti.
  template <class T, class KAnti>
  KOKKOS_FORCEINLINE_FUNCTION static void keepPair(T& a, T& b, const T& kSym, const KAnti& kAnti) {
    const T sym = Real(0.5) * (a + b), anti = Real(0.5) * (a - b);
    a = kSym * sym + kAnti * anti;
    b = kSym * sym - kAnti * anti;
  }

  // h holds f - feq (+ Fbar/2); on return it holds (I - M^-1 S M) h, the
  // non-equilibrium part that survives the collision. T is Real or a Pack.
  template <class T>
  KOKKOS_FORCEINLINE_FUNCTION static void relax(T h[d3q27::Q], const T& omegaShear, const Rates& r) {
    threePasses(h, Forward());
    relaxMoments(h, omegaShear, r);
    threePasses(h, Inverse());
  }

  // The collision done in moment space: g holds the zero-centred populations
  // f - w of a cell, drho = rho - 1, u its velocity (with forcing: + g/2) and
  // F the force density. On return g holds
  //   feq - w + (I - M^-1 S M)(f - feq + Fbar/2) + Fbar/2,
  // as the population form gives it, without forming feq or Fbar: the
  // second-order equilibrium and Guo's source have only ten non-zero moments
  // in the tensor-product basis (D3Q27's quadrature is exact to degree 5 per
  // axis, so their projections beyond second order vanish):
  //   feq:  T000 = rho, T100 = rho ux, T200 = 3 rho ux^2, T110 = rho ux uy;
  //   Fbar: T100 = Fx, T200 = 6 ux Fx, T110 = ux Fy + uy Fx (and permutations);
  //   M w = T000 = 1 only.
  // That saves 27 equilibrium values (and 27 source values) and their 54 (108)
  // additions per cell; it agrees with the dense reference operator to 1e-13
  // (tests/test_lbm_mrt.py: test_collision_matches_dense_reference,
  // test_vectorised_lines_match_dense_collide_and_stream).
  template <bool Forcing, class T>
  KOKKOS_FORCEINLINE_FUNCTION static void collideInMomentSpace(T g[d3q27::Q], const T& drho, const T& rho,
                                                              const T u[3], const T force[3],
                                                              const T& omegaShear, const Rates& r) {
    threePasses(g, Forward());
    const T& ux = u[0];
    const T& uy = u[1];
    const T& uz = u[2];
    const T jx = rho * ux, jy = rho * uy, jz = rho * uz;
    constexpr int index[10] = {0, 1, 3, 9, 2, 6, 18, 4, 10, 12};
    const T eq[10] = {drho, jx, jy, jz, Real(3) * jx * ux, Real(3) * jy * uy, Real(3) * jz * uz,
                      jx * uy, jx * uz, jy * uz};
    T halfSource[10];
    if constexpr (Forcing) {
      const T hx = Real(0.5) * force[0], hy = Real(0.5) * force[1], hz = Real(0.5) * force[2];
      const T zero(Real(0));
      const T moments[10] = {zero, hx, hy, hz, Real(6) * ux * hx, Real(6) * uy * hy, Real(6) * uz * hz,
                             ux * hy + uy * hx, ux * hz + uz * hx, uy * hz + uz * hy};
      ROCKSCOUR_UNROLL
      for (int k = 0; k < 10; ++k) halfSource[k] = moments[k];
    }
    ROCKSCOUR_UNROLL
    for (int k = 4; k < 10; ++k) {  // 0, 1, 3, 9 are conserved: relaxMoments zeroes them
      g[index[k]] -= eq[k];
      if constexpr (Forcing) g[index[k]] += halfSource[k];
    }
    relaxMoments(g, omegaShear, r);
    ROCKSCOUR_UNROLL
    for (int k = 0; k < 10; ++k) {
      g[index[k]] += eq[k];
      if constexpr (Forcing) g[index[k]] += halfSource[k];
    }
    threePasses(g, Inverse());
  }

  // The relaxation of non-equilibrium moments h (tensor-product basis).
  template <class T>
  KOKKOS_FORCEINLINE_FUNCTION static void relaxMoments(T h[d3q27::Q], const T& omegaShear, const Rates& r) {
    const T kNu = Real(1) - omegaShear;
    const T kQ = Real(1) - thirdOrderRate(omegaShear);
    const T zero(Real(0));
    h[0] = h[1] = h[3] = h[9] = zero;                               // rho, j: conserved
    keepTraceDeviator(h[2], h[6], h[18], Real(1) - r.energy, kNu);  // T200 class
    h[4] *= kNu;                                                    // T110 class
    h[10] *= kNu;
    h[12] *= kNu;
    const Real kAnti = Real(1) - r.thirdAnti;
    keepPair(h[7], h[19], kQ, kAnti);                               // T120, T102
    keepPair(h[5], h[21], kQ, kAnti);                               // T210, T012
    keepPair(h[11], h[15], kQ, kAnti);                              // T201, T021
    h[13] *= Real(1) - r.thirdXYZ;                                  // T111
    keepTraceDeviator(h[8], h[20], h[24], Real(1) - r.fourthTrace,
                      Real(1) - r.fourthDeviator);                  // T220 class
    const Real kShear4 = Real(1) - r.fourthShear, kFifth = Real(1) - r.fifth;
    h[14] *= kShear4;                                               // T211 class
    h[16] *= kShear4;
    h[22] *= kShear4;
    h[17] *= kFifth;                                                // T221 class
    h[23] *= kFifth;
    h[25] *= kFifth;
    h[26] *= Real(1) - r.sixth;                                     // T222
  }
};

}  // namespace rockscour::lbm
