#include "pkg/lbm/FluidSetup.hpp"

#include <stdexcept>

namespace rockscour::lbm {

FluidSetup makeFluidSetup(const ParameterValues& v, const PhysicalFaces& faces) {
  if (&v.table() != &kFluidParameters) throw std::logic_error("makeFluidSetup needs the fluid's parameters");
  v.requireGiven();
  const Spelling spelling = v.spelling();
  PhysicalFluid physical;
  physical.dx = v.number("dx");
  physical.nu = v.number("nu");
  physical.rho = v.number("rho");
  physical.dt = v.optionalNumber("dt");
  physical.uLattice = v.optionalNumber("u_lattice");
  physical.uReference = v.optionalNumber("u_ref");
  physical.maxMach = v.number("max_mach");
  FluidSetup out;
  out.units = makeLatticeUnits(physical, spelling);
  out.origin = v.vector("origin");
  out.output.singlePrecision = v.text("vtk_precision") == "float32";
  out.output.compression = vtkCompressionNamed(v.text("vtk_compression"));
  out.output.background = v.flag("vtk_background");

  FluidSettings& s = out.settings;
  const auto cells = v.cells("shape");
  s.shape.nx = cells[0], s.shape.ny = cells[1], s.shape.nz = cells[2];
  s.collision = collisionModelNamed(v.text("collision"));
  s.solidWeighting = solidWeightingNamed(v.text("solid_weighting"));
  s.prefetch = v.text("prefetch");
  s.solidOperator = solidOperatorNamed(v.text("solid_operator"));
  s.spelling = spelling;
  s.tau = out.units.tau;
  s.les = v.flag("les");
  s.cWale = v.number("c_wale");
  s.maxMach = physical.maxMach;
  s.stopMach = v.number("stop_mach");
  kFluidParameters.at("stop_mach").checkAbove(s.stopMach, s.maxMach, v.spelled("stop_mach"), spelling);
  s.checkEvery = (long long)v.optionalNumber("divergence_check_every").value_or(double(kDefaultCheckEvery));
  for (int face = 0; face < numFaces; ++face) s.box.face[face] = out.units.latticeFace(faces[face]);
  s.gravity = out.units.latticeAcceleration(v.vector("gravity"));
  // Superposed hydrostatics: along a non-periodic axis gravity only builds
  // the hydrostatic pressure (a constant-density fluid's weight is balanced
  // by it alone), so it is carried analytically; along a periodic axis it
  // drives the flow and stays a body force.
  if (v.text("hydrostatics") == "superposed")
    for (int a = 0; a < 3; ++a)
      if (!s.box.periodic(a)) std::swap(s.gravity[a], s.hydrostaticGravity[a]);
  return out;
}

}  // namespace rockscour::lbm
