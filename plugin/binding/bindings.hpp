#pragma once
#include <pybind11/pybind11.h>

namespace rockscour::lbm {
class FluidLattice;
}

namespace rockscour::binding {
int& liveKokkosObjects();
// Emits the lattice's pending running-Mach warning as a Python MachWarning
// (bind_lbm.cpp); throws error_already_set if warnings are errors.
void warnIfTooFast(lbm::FluidLattice& fluid);
void bindParameters(pybind11::module_& m);  // the models' parameter tables (bind_parameters.cpp)
void bindLbm(pybind11::module_& m);
void bindDem(pybind11::module_& m);          // blocks (bind_dem.cpp)
void bindCollider(pybind11::module_& m);     // CGRID neighbour search (bind_collider.cpp)
void bindContactLp(pybind11::module_& m);    // overlap LP, analytic centre (bind_contact.cpp)
void bindBlockSystem(pybind11::module_& m);  // contact law + integration (bind_block_system.cpp)
void bindYadeExchange(pybind11::module_& m);  // YADE body states in, loads out (bind_yade_exchange.cpp)
void bindCoupling(pybind11::module_& m);       // fluid-solid coupling (bind_coupling.cpp)
void bindRockMass(pybind11::module_& m);       // joint sets, rock mass generator (bind_rock_mass.cpp)
}  // namespace rockscour::binding
