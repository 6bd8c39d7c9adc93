#pragma once
// Conversion between physical (SI) and lattice units for the fluid: the one
// place where SI values become lattice values (viscosity, time step,
// gravity, face velocities and pressures) and back.
// The user gives the cell size dx, kinematic viscosity nu and density rho,
// and either the time step dt or a lattice velocity with the physical
// velocity it stands for; the relaxation time follows:
//   nu_lattice = nu dt / dx^2,  tau = 3 nu_lattice + 1/2.
// Limits enforced (std::invalid_argument naming the parameter as the user
// spelled it, FluidParameters.hpp):
//   * every input finite and positive;
//   * tau > 0.5 (positive viscosity; tau -> 0.5 is the inviscid, unstable limit);
//   * lattice Mach number Ma = u_ref dt/dx * sqrt(3) <= max_mach (default 0.1):
//     the lattice Boltzmann equation is weakly compressible, its error grows as
//     Ma^2 (about 1% at 0.1). max_mach may be raised explicitly up to 0.4.
#include <array>
#include <optional>

#include "pkg/common/Real.hpp"
#include "pkg/lbm/Boundary.hpp"
#include "pkg/lbm/FluidParameters.hpp"

namespace rockscour::lbm {

struct PhysicalFluid {
  double dx = 0;                                            // cell size [m]
  double nu = kFluidParameters.at("nu").number;             // kinematic viscosity [m^2/s]
  double rho = kFluidParameters.at("rho").number;           // density [kg/m^3]
  std::optional<double> dt;                                 // time step [s] (u_ref optional, for the Mach check), or
  std::optional<double> uLattice;                           // lattice velocity standing for ...
  std::optional<double> uReference;                         // ... this physical velocity [m/s]
  double maxMach = kFluidParameters.at("max_mach").number;  // accepted lattice Mach number of uReference [-]
};

// A face rule in SI units, as the user gives it.
struct PhysicalFace {
  FaceType type = FaceType::Periodic;
  std::array<double, 3> velocity{0, 0, 0};  // moving wall, velocity inlet [m/s]
  double pressure = 0;                      // pressure outlet, relative to the reference pressure [Pa]
};

struct LatticeUnits {
  double dx = 1, dt = 1, rho = 1;  // cell size [m], step [s], reference density [kg/m^3]
  double tau = 1;                  // relaxation time of the molecular viscosity [-]
  double nuLattice = 0;            // lattice viscosity [-]
  double mach = 0;                 // Mach number of uReference, 0 if not given
  double velocity() const { return dx / dt; }                  // [m/s] per lattice velocity
  double acceleration() const { return dx / (dt * dt); }       // [m/s^2] per lattice unit
  double pressure() const { return rho * velocity() * velocity(); }  // [Pa] per lattice unit
  double viscosity() const { return dx * dx / dt; }            // [m^2/s] per lattice unit
  double force() const { return pressure() * dx * dx; }        // [N] per lattice unit
  double torque() const { return force() * dx; }               // [N m] per lattice unit
  double mass() const { return rho * dx * dx * dx; }           // [kg] per lattice unit
  double momentum() const { return mass() * velocity(); }      // [kg m/s] per lattice unit
  double angularVelocity() const { return 1.0 / dt; }          // [rad/s] per lattice unit
  // The lattice's equation of state p = cs^2 (rho - 1), cs^2 = 1/3: pressure
  // [Pa] relative to the reference state from a lattice density, and back.
  double pressureOfDensity(double rhoLattice) const { return (rhoLattice - 1.0) / 3.0 * pressure(); }
  double densityOfPressure(double pascal) const { return 1.0 + 3.0 * pascal / pressure(); }
  // A body acceleration [m/s^2] in lattice units.
  std::array<double, 3> latticeAcceleration(const std::array<double, 3>& g) const {
    return {g[0] / acceleration(), g[1] / acceleration(), g[2] / acceleration()};
  }
  // A face rule in lattice units (velocity, and an outlet's pressure as a density).
  FaceRule<Real> latticeFace(const PhysicalFace& face) const {
    FaceRule<Real> r;
    r.type = face.type;
    for (int a = 0; a < 3; ++a) r.velocity[a] = Real(face.velocity[a] / velocity());
    r.density = Real(densityOfPressure(face.pressure));
    return r;
  }
};

// Refusals name the parameters as spelled in `spelling`.
LatticeUnits makeLatticeUnits(const PhysicalFluid& fluid, Spelling spelling = Spelling::Python);

}  // namespace rockscour::lbm
