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

// Keeps a rarely taken, register-hungry branch out of its caller's loop, so
// the loop's common path is allocated as if the branch were not there.
#if defined(__CUDA_ARCH__)
#define ROCKSCOUR_NOINLINE __noinline__
#elif defined(__GNUC__) || defined(__clang__)
#define ROCKSCOUR_NOINLINE __attribute__((noinline))
#else
#define ROCKSCOUR_NOINLINE
#endif
