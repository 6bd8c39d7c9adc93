#pragma once
// The parameters of a velocity inlet on a face patch (rockscour.Inlet), in SI
// units: the Python Inlet's signature, help and checks come from this table;
// Inflow.hpp holds what they become on the lattice. Object rows (the patch,
// a profile given as an array or function, the amplitude table) are checked
// by the Python front end, which interprets them.
#include "pkg/common/Parameter.hpp"

namespace rockscour::lbm {

inline constexpr Parameter kInletParameterList[] = {
    Parameter::vectorOf("velocity", "m/s",
                        "(ux, uy, uz): the uniform velocity, the peak of 'parabolic' and 'power', the scale of a "
                        "user profile's shape")
        .mustGive(),
    Parameter::objectOf("patch", "",
                        "Rectangle, Circle or Ellipse in face coordinates [m] (the face's two other axes, the "
                        "lower-numbered first), or None: the whole face"),
    Parameter::choiceOf("profile", "uniform|parabolic|power",
                        "'uniform'; 'parabolic' (Poiseuille: 1 - r^2 on a circle or ellipse, (1 - s^2)(1 - t^2) "
                        "on a rectangle); 'power' ((1 - r)^(1/{exponent}), turbulent pipe flow); or an array over "
                        "the face cells, shape (n_b, n_a) of factors or (n_b, n_a, 3) of velocities [m/s], or a "
                        "function f(a, b) of face coordinates [m] returning either, sampled once"),
    Parameter::numberOf("exponent", "", 7.0, "exponent n of the 'power' profile").above(0),
    Parameter::choiceOf("outside", "no_slip|free_slip|outflow|pressure_outlet|equilibrium_outlet",
                        "rule of the face outside the patch; the outlets as ('pressure_outlet', p [Pa]) or "
                        "('equilibrium_outlet', p [Pa])"),
    Parameter::numberOf("turbulence", "", 0.0,
                        "rms fluctuation over the local inflow speed (0: none): a random perturbation per face "
                        "cell, correlated in time over {correlation_time}")
        .atLeast(0).atMost(1),
    Parameter::numberOf("correlation_time", "s", 0, "time scale of the fluctuation; None: one fluid step")
        .orNone().above(0),
    Parameter::numberOf("ramp_time", "s", 0.0, "cosine ramp of the inflow from rest (0: full speed at once)")
        .atLeast(0),
    Parameter::objectOf("amplitude", "",
                        "None, or a table (times [s], factors): linear between its points, held past its ends; "
                        "multiplies the ramp"),
    Parameter::wholeOf("seed", 0, "seed of the fluctuation (the same numbers on any thread count)").atLeast(0),
};
inline constexpr ParameterTable kInletParameters{"inlet", kInletParameterList};

}  // namespace rockscour::lbm
