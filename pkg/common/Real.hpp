#pragma once
// Floating-point type of the whole core. Double by default; the CMake option
// ROCKSCOUR_SINGLE_PRECISION switches every field and kernel to float.
namespace rockscour {
#if defined(ROCKSCOUR_SINGLE_PRECISION) && ROCKSCOUR_SINGLE_PRECISION
using Real = float;
#else
using Real = double;
#endif
}  // namespace rockscour
