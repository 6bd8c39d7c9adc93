#pragma once
// Software prefetch of the streams a CPU kernel walks: a hint, no effect on
// results. With 27 read and 27 write streams per x-line the hardware
// prefetchers do not keep up, but which hint helps depends on the CPU
// (measured, docs/benchmarks.md: on AMD EPYC AVX2 a non-temporal prefetch 512 B
// ahead gave D3Q27 MRT 1.24-1.36x; on an Intel Xeon AVX-512 the same plan was
// 0.8x of none, and a prefetch into every cache level 1.4x). So the plan is a
// run-time value (pkg/lbm/PrefetchTuning.hpp times the candidates on first use);
// the CMake option ROCKSCOUR_PREFETCH=OFF compiles every prefetch out.
// On devices, and with compilers without the builtin, it compiles to nothing.
#include <Kokkos_Core.hpp>

namespace rockscour {

#if defined(ROCKSCOUR_PREFETCH) && !ROCKSCOUR_PREFETCH
inline constexpr bool kPrefetchCompiled = false;
#elif (defined(__GNUC__) || defined(__clang__))
inline constexpr bool kPrefetchCompiled = true;
#else
inline constexpr bool kPrefetchCompiled = false;
#endif

// How far ahead of a stream, and into which caches, a kernel prefetches.
struct StreamPrefetch {
  int bytes = 0;      // distance ahead of the access [bytes]; 0: no prefetch
  bool keep = false;  // true: into every cache level (prefetcht0); false: non-temporal (prefetchnta)
};

// Prefetch p + plan.bytes for reading (Write = false) or for a coming store (Write = true).
template <bool Write, class T>
KOKKOS_FORCEINLINE_FUNCTION void prefetchAhead(const T* p, StreamPrefetch plan) {
#if (defined(__GNUC__) || defined(__clang__)) && !defined(__CUDA_ARCH__)
  if constexpr (kPrefetchCompiled) {
    const char* at = reinterpret_cast<const char*>(p) + plan.bytes;
    if (plan.keep) __builtin_prefetch(at, Write ? 1 : 0, 3);
    else __builtin_prefetch(at, Write ? 1 : 0, 0);
  }
#else
  (void)p;
  (void)plan;
#endif
}

// Prefetch the count elements from p (into every cache level: they are read
// soon, and more than once): a short array read at a place the hardware
// prefetchers cannot foresee.
template <class T>
KOKKOS_FORCEINLINE_FUNCTION void prefetchSpan(const T* p, long long count) {
#if (defined(__GNUC__) || defined(__clang__)) && !defined(__CUDA_ARCH__)
  if constexpr (kPrefetchCompiled)
    for (long long byte = 0; byte < count * (long long)sizeof(T); byte += 64)
      __builtin_prefetch(reinterpret_cast<const char*>(p) + byte, 0, 3);
#else
  (void)p;
  (void)count;
#endif
}

}  // namespace rockscour
