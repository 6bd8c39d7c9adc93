#pragma once
// Welford's running mean and sum of squared deviations of (pressure, ux, uy,
// uz) per cell [lattice, p = (rho - 1)/3]. One update rule for both ways a
// sample is taken: inside the fluid kernel, from the moments it has just
// computed (the default: no second pass over the populations), or by the
// separate StatisticsUpdate kernel from the stored populations (the cross-check).
#include <type_traits>

#include "pkg/common/Pack.hpp"
#include "pkg/lbm/LatticeViews.hpp"

namespace rockscour::lbm {

using StatisticsView = Kokkos::View<double**, Kokkos::LayoutRight, MemSpace>;  // (4, cells)

struct RunningStatistics {
  StatisticsView mean, squares;
  double inverseCount = 0;  // 1 / (samples including the one being added)
  bool active = false;       // the fluid kernel adds a sample during this step

  // T = double: the sample of one cell; a Pack of doubles: of its lanes'
  // consecutive cells from `cell`, with the same operations lane by lane.
  template <class T>
  KOKKOS_INLINE_FUNCTION void add(long long cell, const T value[4]) const {
    for (int k = 0; k < 4; ++k) {
      double* m = &mean(k, cell);
      double* s = &squares(k, cell);
      const T old = load<T>(m);
      const T delta = value[k] - old;
      const T updated = old + delta * inverseCount;
      store(s, load<T>(s) + delta * (value[k] - updated));
      store(m, updated);
    }
  }
  // From moments: drho = rho - 1, u the velocity (half-step force included).
  template <class T>
  KOKKOS_INLINE_FUNCTION void addMoments(long long cell, const T& drho, const T u[3]) const {
    using Sample = std::conditional_t<std::is_arithmetic_v<T>, double, T>;
    const Sample value[4] = {Sample(drho) / 3.0, Sample(u[0]), Sample(u[1]), Sample(u[2])};
    add(cell, value);
  }

 private:
  template <class T>
  KOKKOS_FORCEINLINE_FUNCTION static T load(const double* p) {
    if constexpr (std::is_same_v<T, double>) return *p;
    else return T::load(p);
  }
  KOKKOS_FORCEINLINE_FUNCTION static void store(double* p, double v) { *p = v; }
  template <int W>
  KOKKOS_FORCEINLINE_FUNCTION static void store(double* p, const Pack<double, W>& v) { v.store(p); }
};

}  // namespace rockscour::lbm
