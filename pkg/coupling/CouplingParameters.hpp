#pragma once
// The coupling's parameters as users give them (FluidEngine, the Python
// API): one table of name, unit, default, limits and doc line.
#include "pkg/common/Parameter.hpp"

namespace rockscour::coupling {

inline constexpr Parameter kCouplingParameterList[] = {
    Parameter::wholeOf("subsamples", 4, "chords per cell and axis integrating a body's solid fraction of the cells")
        .atLeast(1).atMost(64),
    Parameter::wholeOf("mask", 0, "couple only bodies whose mask shares a bit with it; 0: all bodies")
        .atLeast(0).engine("couplingMask"),
    Parameter::flagOf("buoyancy", false,
                      "add Archimedes' force -rho V g (g of the DEM's gravity) to each coupled body; for a fluid "
                      "without gravity")
        .changeableLater(),
};
inline constexpr ParameterTable kCouplingParameters{"coupling", kCouplingParameterList};

}  // namespace rockscour::coupling
