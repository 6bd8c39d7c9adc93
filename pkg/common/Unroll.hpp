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
