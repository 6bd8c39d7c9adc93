#pragma once
// Full unrolling of the fixed 27-velocity loops: with q a compile-time
// constant the velocity components and weights fold into the arithmetic, and
// the per-cell arrays stay in registers (which lets the x-loop vectorise).
#if defined(__CUDA_ARCH__) || defined(__clang__)
#define ROCKSCOUR_UNROLL _Pragma("unroll")
#elif defined(__GNUC__)
#define ROCKSCOUR_UNROLL _Pragma("GCC unroll 32")
#else
#define ROCKSCOUR_UNROLL
#endif

// Vectorise a loop whose iterations are independent (OpenMP SIMD; ignored
// where unsupported).
#if defined(_OPENMP) && !defined(__CUDA_ARCH__)
#define ROCKSCOUR_PRAGMA(text) _Pragma(#text)
#define ROCKSCOUR_SIMD_OR(var) ROCKSCOUR_PRAGMA(omp simd reduction(| : var))
#else
#define ROCKSCOUR_SIMD_OR(var)
#endif
