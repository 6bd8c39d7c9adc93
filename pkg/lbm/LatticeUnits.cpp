#include "pkg/lbm/LatticeUnits.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace rockscour::lbm {

namespace {
void requirePositive(double v, const char* name, const char* unit) {
  if (!(std::isfinite(v) && v > 0)) {
    std::ostringstream m;
    m << name << " = " << v << " " << unit << " is not allowed: it must be finite and > 0";
    throw std::invalid_argument(m.str());
  }
}
}  // namespace

LatticeUnits makeLatticeUnits(const PhysicalFluid& p) {
  requirePositive(p.dx, "dx", "m");
  requirePositive(p.nu, "nu", "m^2/s");
  requirePositive(p.rho, "rho", "kg/m^3");
  if (!(std::isfinite(p.maxMach) && p.maxMach > 0 && p.maxMach <= 0.4))
    throw std::invalid_argument("max_mach = " + std::to_string(p.maxMach) + " must lie in (0, 0.4]");
  LatticeUnits u;
  u.dx = p.dx;
  u.rho = p.rho;
  // dt may come with u_ref (then the Mach number is checked); u_lattice needs u_ref.
  if (p.dt.has_value() == p.uLattice.has_value())
    throw std::invalid_argument(
        "give either dt, or u_lattice together with u_ref (the physical velocity it stands for)");
  if (p.uReference) requirePositive(*p.uReference, "u_ref", "m/s");
  if (p.dt) {
    requirePositive(*p.dt, "dt", "s");
    u.dt = *p.dt;
  } else {
    if (!p.uReference) throw std::invalid_argument("u_lattice needs u_ref, the physical velocity it stands for");
    requirePositive(*p.uLattice, "u_lattice", "");
    u.dt = *p.uLattice * p.dx / *p.uReference;
  }
  u.nuLattice = p.nu * u.dt / (p.dx * p.dx);
  u.tau = 3.0 * u.nuLattice + 0.5;
  if (!(u.tau > 0.5 + 1e-12)) {
    std::ostringstream m;
    m.precision(12);
    m << "tau = 3 nu dt/dx^2 + 1/2 = " << u.tau
      << " is not allowed: tau must be > 0.5; raise dt or nu, or coarsen dx";
    throw std::invalid_argument(m.str());
  }
  if (p.uReference) {
    u.mach = *p.uReference * u.dt / p.dx * std::sqrt(3.0);
    if (u.mach > p.maxMach) {
      std::ostringstream m;
      m << "lattice Mach number u_ref dt/dx sqrt(3) = " << u.mach << " exceeds max_mach = "
        << p.maxMach
        << ": the compressibility error grows as Ma^2 (about 1% at 0.1); lower dt or u_lattice, "
           "or raise max_mach (at most 0.4)";
      throw std::invalid_argument(m.str());
    }
  }
  return u;
}

}  // namespace rockscour::lbm
