#pragma once
// Bytes of the target's widest vector register (-march decides, at compile time).
namespace rockscour {

#if defined(__AVX512F__)
inline constexpr int kVectorBytes = 64;
#elif defined(__AVX__)
inline constexpr int kVectorBytes = 32;
#else
inline constexpr int kVectorBytes = 16;
#endif

}  // namespace rockscour
