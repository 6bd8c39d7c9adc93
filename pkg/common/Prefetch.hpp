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

#include <cstdint>

#include "pkg/common/VectorBytes.hpp"
#if defined(__SSE2__) && !defined(__CUDA_ARCH__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#endif

namespace rockscour {

#if defined(ROCKSCOUR_PREFETCH) && !ROCKSCOUR_PREFETCH
inline constexpr bool kPrefetchCompiled = false;
#elif (defined(__GNUC__) || defined(__clang__))
inline constexpr bool kPrefetchCompiled = true;
#else
inline constexpr bool kPrefetchCompiled = false;
#endif

// How far ahead of a stream, and into which caches, a kernel prefetches;
// and whether its whole aligned vector stores bypass the caches.
struct StreamPrefetch {
  int bytes = 0;      // distance ahead of the access [bytes]; 0: no prefetch
  bool keep = false;  // true: into every cache level (prefetcht0); false: non-temporal (prefetchnta)
  // Streaming (non-temporal) stores: a written line is not read from memory
  // first (write-allocate), a third less traffic for a kernel that reads and
  // writes each byte once; the written lines are not prefetched. It pays
  // where a store fills a whole cache line at once (AVX-512: measured,
  // docs/benchmarks.md); with 32-byte stores 27 streams overflowed the
  // write-combining buffers (AMD EPYC AVX2: 0.6-0.7x).
  bool streamStores = false;
};

#if defined(__SSE2__) && !defined(__CUDA_ARCH__) && (defined(__GNUC__) || defined(__clang__))
#define ROCKSCOUR_STREAMING_STORES 1
namespace detail {
// One streaming store of Chunk bytes, the widest the target has.
template <int Chunk>
struct StreamingStore;
#if defined(__AVX512F__)
template <>
struct StreamingStore<64> {
  static void store(void* p, const void* from) {
    _mm512_stream_si512(static_cast<__m512i*>(p), _mm512_load_si512(from));
  }
};
#endif
#if defined(__AVX__)
template <>
struct StreamingStore<32> {
  static void store(void* p, const void* from) {
    _mm256_stream_si256(static_cast<__m256i*>(p), _mm256_load_si256(static_cast<const __m256i*>(from)));
  }
};
#endif
template <>
struct StreamingStore<16> {
  static void store(void* p, const void* from) {
    _mm_stream_si128(static_cast<__m128i*>(p), _mm_load_si128(static_cast<const __m128i*>(from)));
  }
};
inline constexpr int kStreamingChunk = kVectorBytes;  // a StreamingStore exists for it
}  // namespace detail
#endif

// Store `Bytes` bytes from `from` (aligned to its size) to p without
// bringing p's lines into the caches: true if done, false where the target
// has no such store, `Bytes` is not a whole number of its vectors or p is
// not aligned to them (the caller then stores as usual). Call
// streamingStoresDone() before the data is read again.
template <int Bytes>
KOKKOS_FORCEINLINE_FUNCTION bool storeStreaming(void* p, const void* from) {
#if defined(ROCKSCOUR_STREAMING_STORES)
  constexpr int chunk = Bytes % detail::kStreamingChunk == 0 ? detail::kStreamingChunk
                        : Bytes % 32 == 0 && detail::kStreamingChunk >= 32 ? 32
                                                                             : 16;
  if constexpr (Bytes % chunk == 0) {
    if (reinterpret_cast<std::uintptr_t>(p) % chunk) return false;
    for (int k = 0; k < Bytes / chunk; ++k)
      detail::StreamingStore<chunk>::store(static_cast<char*>(p) + k * chunk, static_cast<const char*>(from) + k * chunk);
    return true;
  }
#endif
  (void)p;
  (void)from;
  return false;
}

// Orders the streaming stores before later loads and stores (they are
// weakly ordered): once per line of them, not per store.
KOKKOS_FORCEINLINE_FUNCTION void streamingStoresDone() {
#if defined(ROCKSCOUR_STREAMING_STORES)
  _mm_sfence();
#endif
}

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
