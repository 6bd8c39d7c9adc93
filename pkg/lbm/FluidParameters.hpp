#pragma once
// The fluid's parameters as users give them, in SI units: one table (name,
// unit, default, limits, one doc line) that Fluid, FluidEngine and their
// help are generated from; FluidSetup converts the values to the lattice.
// {name} in a doc line is another parameter, spelled as the reader spells it.
#include "pkg/common/Parameter.hpp"

namespace rockscour::lbm {

inline constexpr Parameter kFluidParameterList[] = {
    Parameter::cellsOf("shape", "grid size (nx, ny, nz)"),
    Parameter::numberOf("dx", "m", 0, "cell size").mustGive().above(0),
    Parameter::vectorOf("origin", "m", "position of the grid's lower corner"),
    Parameter::numberOf("nu", "m^2/s", 1e-6, "kinematic viscosity (1e-6: water at 20 C)").above(0),
    Parameter::numberOf("rho", "kg/m^3", 1000, "density").above(0),
    Parameter::numberOf("dt", "s", 0, "lattice Boltzmann time step; None: set by {u_lattice} and {u_ref}")
        .orNone().above(0).engine("fluidDt"),
    Parameter::numberOf("u_lattice", "", 0,
                        "lattice velocity (e.g. 0.05) that {u_ref} stands for, which sets {dt} = {u_lattice} {dx} / "
                        "{u_ref}; only without {dt}")
        .orNone().above(0),
    Parameter::numberOf("u_ref", "m/s", 0,
                        "physical reference velocity: with {u_lattice} it sets {dt}; with {dt} its lattice Mach "
                        "number is checked against {max_mach}")
        .orNone().above(0),
    Parameter::choiceOf("collision", "mrt|bgk", "collision model: 'mrt' (Suga et al. 2015) or 'bgk'"),
    Parameter::flagOf("les", false, "WALE subgrid (LES) model on"),
    Parameter::numberOf("c_wale", "", 0.5, "WALE constant (with {les} only)").atLeast(0),
    Parameter::vectorOf("gravity", "m/s^2", "body acceleration of the fluid, any direction"),
    Parameter::facesOf("boundaries",
                       "dict face -> rule, faces 'x-', 'x+', 'y-', 'y+', 'z-', 'z+' (missing faces, or None: "
                       "periodic); rules 'periodic', 'no_slip', 'free_slip', 'outflow' (zero normal gradient), "
                       "('moving_wall', (ux, uy, uz) [m/s]), ('velocity_inlet', (ux, uy, uz) [m/s]), "
                       "('pressure_outlet', p [Pa] relative to the reference pressure, at the origin's level: the "
                       "outlet follows the hydrostatic profile), ('equilibrium_outlet', p [Pa]) (the same pressure, incoming "
                       "populations at equilibrium: dissipative, stable in turbulent or reversing outflow at tau near "
                       "1/2), or an Inlet (a patch with a profile, "
                       "rockscour.inlets)"),
    Parameter::numberOf("max_mach", "", 0.1,
                        "largest lattice Mach number accepted in the settings; a run warns (MachWarning) once when a "
                        "cell passes it")
        .above(0).atMost(0.4)
        .because("beyond it the weakly compressible lattice Boltzmann equation no longer models incompressible flow"),
    Parameter::numberOf("stop_mach", "", 0.5,
                        "lattice Mach number of a cell that stops a run with DivergenceError")
        .above(0).aboveParameter("max_mach").atMost(1),
    Parameter::wholeOf("divergence_check_every", 1,
                       "steps between two reads of the flags the fluid kernel raises (divergence past {stop_mach}, "
                       "a cell past {max_mach}): a blow-up is still reported with the step and cell where it "
                       "began, up to this many steps after it; None: every step on a CPU build (the flags are in "
                       "host memory: free to read), every 100 steps on a GPU (each read waits for the device)")
        .orNone().atLeast(1),
    Parameter::choiceOf("solid_weighting", "holdych|linear",
                        "weight B of moving solids in partly covered cells: 'holdych' (B = eps (tau - 1/2) / "
                        "((1 - eps) + tau - 1/2)) or 'linear' (B = eps; for tau near 1/2, where Holdych's B "
                        "vanishes unless eps = 1)"),
    Parameter::choiceOf("hydrostatics", "superposed|lattice",
                        "where the fluid's weight goes: 'superposed' takes the {gravity} components along "
                        "non-periodic axes out of the lattice as the hydrostatic pressure rho g.(x - {origin}), "
                        "which gives coupled bodies Archimedes' force of their covered volume exactly (the lattice "
                        "carries the rest of the pressure; a pressure outlet's value is relative to the hydrostatic "
                        "pressure); 'lattice': all of {gravity} drives the lattice as a body force"),
    Parameter::choiceOf("vtk_precision", "float32|float64",
                        "number type of the arrays in the ParaView files: 'float32' (half the bytes: what kept "
                        "the output under 5 % of the run time on 2 threads, docs/benchmarks.md) or 'float64' (the state's own "
                        "values; the state itself stays in the build's precision either way)"),
    Parameter::choiceOf("vtk_compression", "none|lz4|zlib",
                        "compression of the ParaView files' appended binary data: 'none' (fastest to write; flow "
                        "fields compress by only ~10 %), 'lz4' or 'zlib' (smallest, slowest); VTK's XML reader, the one ParaView "
                        "uses, reads all three"),
    Parameter::flagOf("vtk_background", true,
                      "write the ParaView files from a thread of their own while the fluid steps on (the fields "
                      "are copied at their step first); off: each write finishes before the next step"),
    Parameter::choiceOf("solid_operator", "bounce_back|solid_bounce_back|superposition",
                        "solid collision operator of covered cells (Owen et al. 2011 eqs. 28, 33, 29): "
                        "'bounce_back' (the non-equilibrium part about the fluid's equilibrium bounced back, Noble & "
                        "Torczynski 1998), 'solid_bounce_back' (the populations bounced back about the solid's "
                        "equilibrium in partly covered cells: a fixed body's drag independent of tau within 2.5 % at "
                        "8 cells per diameter, but a settling sphere 6 % slow, docs/validation.md) or "
                        "'superposition' (feq(u_s) plus the fluid's relaxed non-equilibrium part)"),
    Parameter::choiceOf("prefetch", "auto|off|nta_512|t0_256|t0_512|nta_512_nt|t0_256_nt|t0_512_nt",
                        "software prefetch of the CPU fluid kernel's streams (a hint: results do not change): "
                        "'auto' times the candidates on the first steps of a grid too large for the caches and "
                        "keeps the fastest, remembered per CPU model, threads, precision and collision model in "
                        "$ROCKSCOUR_TUNING_FILE (default $XDG_CACHE_HOME or ~/.cache, rockscour/prefetch.txt); "
                        "or one plan: 'off', "
                        "'nta_512' (non-temporal, 512 B ahead), 't0_256', 't0_512' (into every cache level); "
                        "'_nt': the same, with streaming (non-temporal) stores of the aligned packs"),
};
inline constexpr ParameterTable kFluidParameters{"fluid", kFluidParameterList};

}  // namespace rockscour::lbm
