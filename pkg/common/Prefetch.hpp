#pragma once
// Software prefetch of the streams a CPU kernel walks: a hint, no effect on
// results. With 27 read and 27 write streams per x-line the hardware
// prefetchers do not keep up (measured on AMD EPYC AVX2: D3Q27 MRT 1.24-1.36x
// with a read and a write prefetch 512 B ahead, docs/benchmarks.md); the
// distance is ROCKSCOUR_PREFETCH_BYTES (CMake option of the same name, 0 = off).
// On devices, and with compilers without the builtin, it compiles to nothing.
#include <Kokkos_Core.hpp>

namespace rockscour {

#if defined(ROCKSCOUR_PREFETCH_BYTES)
inline constexpr int kPrefetchBytes = ROCKSCOUR_PREFETCH_BYTES;
#else
inline constexpr int kPrefetchBytes = 512;
#endif
static_assert(kPrefetchBytes >= 0, "ROCKSCOUR_PREFETCH_BYTES must be >= 0");

// Prefetch p + kPrefetchBytes (into L1, not kept: streamed once) for reading
// (Write = false) or for a coming store (Write = true).
template <bool Write, class T>
KOKKOS_FORCEINLINE_FUNCTION void prefetchAhead(const T* p) {
#if (defined(__GNUC__) || defined(__clang__)) && !defined(__CUDA_ARCH__)
  if constexpr (kPrefetchBytes > 0)
    __builtin_prefetch(reinterpret_cast<const char*>(p) + kPrefetchBytes, Write ? 1 : 0, 0);
#else
  (void)p;
#endif
}

// Prefetch the count elements from p (into every cache level: they are read
// soon, and more than once): a short array read at a place the hardware
// prefetchers cannot foresee.
template <class T>
KOKKOS_FORCEINLINE_FUNCTION void prefetchSpan(const T* p, long long count) {
#if (defined(__GNUC__) || defined(__clang__)) && !defined(__CUDA_ARCH__)
  if constexpr (kPrefetchBytes > 0)
    for (long long byte = 0; byte < count * (long long)sizeof(T); byte += 64)
      __builtin_prefetch(reinterpret_cast<const char*>(p) + byte, 0, 3);
#else
  (void)p;
  (void)count;
#endif
}

}  // namespace rockscour
