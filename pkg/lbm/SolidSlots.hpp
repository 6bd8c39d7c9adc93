#pragma once
// How many bodies one fluid cell can be shared by: the slots of the partially
// saturated kernel (PartialSaturation.hpp) and of the coverage that fills
// them (pkg/coupling/SolidCoverage), which keeps the largest fractions.

namespace rockscour::lbm {

inline constexpr int kSolidsPerCell = 4;

}  // namespace rockscour::lbm
