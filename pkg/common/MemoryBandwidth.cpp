#include "pkg/common/MemoryBandwidth.hpp"

#include <algorithm>

#include <Kokkos_Core.hpp>

namespace rockscour {

CopyBandwidth measureCopyBandwidth(double arrayBytes, int repeats) {
  using Exec = Kokkos::DefaultExecutionSpace;
  const long long n = (long long)(arrayBytes / sizeof(double));
  Kokkos::View<double*, Exec::memory_space> a("stream_a", n), b("stream_b", n);
  Kokkos::deep_copy(a, 1.0);
  Kokkos::deep_copy(b, 0.0);
  const Kokkos::RangePolicy<Exec, Kokkos::IndexType<long long>> range(0, n);
  double best = 1e300;
  for (int r = 0; r < repeats + 1; ++r) {
    Kokkos::fence();
    Kokkos::Timer timer;
    Kokkos::parallel_for("stream_copy", range, KOKKOS_LAMBDA(const long long i) { b(i) = a(i); });
    Kokkos::fence();
    if (r > 0) best = std::min(best, timer.seconds());  // first pass warms up pages
  }
  CopyBandwidth out;
  out.bytesPerSecond = 2.0 * n * sizeof(double) / best;
  out.arrayBytes = double(n) * sizeof(double);
  out.repeats = repeats;
  return out;
}

}  // namespace rockscour
