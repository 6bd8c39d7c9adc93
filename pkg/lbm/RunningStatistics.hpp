#pragma once
// Welford's running mean and sum of squared deviations of (pressure, ux, uy,
// uz) per cell [lattice, p = (rho - 1)/3]. One update rule for both ways a
// sample is taken: inside the fluid kernel, from the moments it has just
// computed (the default: no second pass over the populations), or by the
// separate StatisticsUpdate kernel from the stored populations (the cross-check).
#include <type_traits>

#include "pkg/common/Pack.hpp"
#include "pkg/lbm/CellMoments.hpp"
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
  // Replaces the sample just added at `cell`, value `was`, by `now` (a cell
  // a moving body covers is blended after the fluid kernel sampled it): with
  // d = x - (the mean before it), the mean is that mean + d/n and the sum of
  // squares gained d^2 (1 - 1/n).
  KOKKOS_INLINE_FUNCTION void replace(long long cell, const double was[4], const double now[4]) const {
    const double n = 1.0 / inverseCount;
    for (int k = 0; k < 4; ++k) {
      const double m = mean(k, cell);
      const double before = n > 1.5 ? (n * m - was[k]) / (n - 1.0) : 0.0;
      const double dWas = was[k] - before, dNow = now[k] - before;
      mean(k, cell) = before + dNow * inverseCount;
      squares(k, cell) += (dNow * dNow - dWas * dWas) * (1.0 - inverseCount);
    }
  }
  // From moments: drho = rho - 1, u the velocity (half-step force included).
  template <class T>
  KOKKOS_INLINE_FUNCTION void addMoments(long long cell, const T& drho, const T u[3]) const {
    using Sample = std::conditional_t<std::is_arithmetic_v<T>, double, T>;
    const Sample value[4] = {Sample(drho) / 3.0, Sample(u[0]), Sample(u[1]), Sample(u[2])};
    add(cell, value);
  }
  // The sample of a cell's stored (post-collision) populations `f`: what the
  // separate kernel adds, and what a blended cell's sample is replaced by.
  template <class View, class G>
  KOKKOS_INLINE_FUNCTION static void storedSample(const View& f, long long cell, const G gravity[3],
                                                  double value[4]) {
    double rho;
    storedMoments(f, cell, gravity, rho, value + 1);
    value[0] = (rho - 1.0) / 3.0;
  }
  // The cell's sample, taken by addMoments from `drho`, `u`, replaced by storedSample.
  template <class View, class Real>
  KOKKOS_INLINE_FUNCTION void resample(long long cell, Real drho, const Real u[3], const View& f,
                                       const Real gravity[3]) const {
    const double was[4] = {double(drho) / 3.0, double(u[0]), double(u[1]), double(u[2])};
    double now[4];
    storedSample(f, cell, gravity, now);
    replace(cell, was, now);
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
