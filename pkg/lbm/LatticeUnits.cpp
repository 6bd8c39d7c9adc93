#include "pkg/lbm/LatticeUnits.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace rockscour::lbm {

LatticeUnits makeLatticeUnits(const PhysicalFluid& p, Spelling spelling) {
  const ParameterTable& table = kFluidParameters;
  const auto name = [&](const char* n) { return table.at(n).spelled(spelling); };
  const auto say = [&](const char* text) { return table.render(text, spelling); };
  table.check("dx", p.dx, spelling);
  table.check("nu", p.nu, spelling);
  table.check("rho", p.rho, spelling);
  table.check("max_mach", p.maxMach, spelling);
  LatticeUnits u;
  u.dx = p.dx;
  u.rho = p.rho;
  // dt may come with u_ref (then the Mach number is checked); u_lattice needs u_ref.
  if (p.dt.has_value() == p.uLattice.has_value())
    throw std::invalid_argument(
        say("give either {dt}, or {u_lattice} together with {u_ref} (the physical velocity it stands for)"));
  if (p.uReference) table.check("u_ref", *p.uReference, spelling);
  if (p.dt) {
    table.check("dt", *p.dt, spelling);
    u.dt = *p.dt;
  } else {
    if (!p.uReference) throw std::invalid_argument(say("{u_lattice} needs {u_ref}, the physical velocity it stands for"));
    table.check("u_lattice", *p.uLattice, spelling);
    u.dt = *p.uLattice * p.dx / *p.uReference;
  }
  u.nuLattice = p.nu * u.dt / (p.dx * p.dx);
  u.tau = 3.0 * u.nuLattice + 0.5;
  if (!(u.tau > 0.5 + 1e-12)) {
    std::ostringstream m;
    m.precision(12);
    m << say("tau = 3 {nu} {dt}/{dx}^2 + 1/2 = ") << u.tau
      << say(" is not allowed: tau must be > 0.5; raise {dt} or {nu}, or coarsen {dx}");
    throw std::invalid_argument(m.str());
  }
  if (p.uReference) {
    u.mach = *p.uReference * u.dt / p.dx * std::sqrt(3.0);
    if (u.mach > p.maxMach) {
      std::ostringstream m;
      m << say("lattice Mach number {u_ref} {dt}/{dx} sqrt(3) = ") << u.mach << " exceeds " << name("max_mach")
        << " = " << p.maxMach
        << say(": the compressibility error grows as Ma^2 (about 1% at 0.1); lower {dt} or {u_lattice}, "
               "or raise {max_mach} (at most ")
        << table.at("max_mach").upper << ")";
      throw std::invalid_argument(m.str());
    }
  }
  return u;
}

}  // namespace rockscour::lbm
