#pragma once
// Options of the YADE engines that belong to no model of the core (output,
// which bodies an engine takes): declared once, like the models' tables.
#include "pkg/common/Parameter.hpp"

namespace rockscour::binding {

inline constexpr Parameter kFluidEngineOptionList[] = {
    Parameter::flagOf("coupling", true, "couple the blocks of the BlockEngines and YADE's spheres to the fluid"),
    Parameter::textOf("vtk_dir", "", "directory of the ParaView output; '': no output").changeableLater(),
    Parameter::numberOf("vtk_period", "s", 0, "interval of the ParaView output in simulated time; 0: no output")
        .atLeast(0).changeableLater(),
};
inline constexpr ParameterTable kFluidEngineOptions{"FluidEngine options", kFluidEngineOptionList};

inline constexpr Parameter kBlockEngineOptionList[] = {
    Parameter::wholeOf("mask", 0, "bodies handled: those with (b.mask & mask) != 0; 0: every block body").atLeast(0),
};
inline constexpr ParameterTable kBlockEngineOptions{"BlockEngine options", kBlockEngineOptionList};

}  // namespace rockscour::binding
