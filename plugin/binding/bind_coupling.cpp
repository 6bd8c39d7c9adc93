// Bindings of pkg/coupling: solid coverage of the fluid cells, the
// hydrodynamic coupling of rigid bodies to a FluidLattice, and the choice of
// DEM steps per fluid step. Arrays are numpy, SI units, quaternions (w, x, y, z).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "pkg/coupling/HydrodynamicCoupling.hpp"
#include "plugin/binding/arrays.hpp"
#include "plugin/binding/bindings.hpp"
#include "plugin/binding/parameters.hpp"

namespace py = pybind11;
using namespace rockscour;
using namespace rockscour::coupling;

namespace {

std::vector<Eigen::Vector3d> rows(const binding::Points& a, std::size_t n, const char* what) {
  auto v = binding::toPoints(a, what);
  if (v.size() != n)
    throw std::invalid_argument(std::string(what) + " must have " + std::to_string(n) + " rows, one per body");
  return v;
}

template <class T>
py::array_t<T> vectorArray(const std::vector<T>& v, py::ssize_t columns) {
  py::array_t<T> out({py::ssize_t(v.size()) / columns, columns});
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

void bindShapes(py::class_<SolidCoverage>& c) {
  c.def("add_sphere", &SolidCoverage::addSphere, py::arg("radius"), "A sphere of radius [m]; returns its index.")
      .def("add_polyhedron",
           [](SolidCoverage& s, const binding::Points& normals, std::vector<double> offsets) {
             return s.addPolyhedron(binding::toPoints(normals, "normals"), offsets);
           },
           py::arg("normals"), py::arg("offsets"),
           "A convex polyhedron n . x <= d in its body frame (about its centre of mass); returns its index.");
}

}  // namespace

namespace rockscour::binding {

void bindCoupling(py::module_& m) {
  py::class_<SolidCoverage> coverage(m, "SolidCoverage",
                                     "Solid volume fraction of the fluid cells covered by convex bodies.");
  coverage
      .def(py::init([](std::array<int, 3> cells, Eigen::Vector3d origin, double dx, std::array<bool, 3> periodic,
                       int subsamples) {
             CoverageGrid g;
             g.cells = cells;
             g.origin = origin;
             g.dx = dx;
             g.periodic = periodic;
             g.subsamples = subsamples;
             return SolidCoverage(g);
           }),
           py::arg("shape"), py::arg("origin"), py::arg("dx"), py::arg("periodic") = std::array<bool, 3>{true, true, true},
           py::arg("subsamples") = int(kCouplingParameters.at("subsamples").number))
      .def("update",
           [](SolidCoverage& s, const Points& centres, const Points& orientations) {
             return s.update(rows(centres, s.size(), "centres"), binding::toQuaternions(orientations, "orientations", s.size()));
           },
           py::arg("centres"), py::arg("orientations"),
           "New poses (n, 3) [m] and (n, 4); recomputes moved bodies, returns how many.")
      .def_property_readonly("cells", [](const SolidCoverage& s) {
        return py::array_t<long long>(py::ssize_t(s.cells().size()), s.cells().data()); })
      .def_property_readonly("bodies", [](const SolidCoverage& s) { return vectorArray(s.bodies(), lbm::kSolidsPerCell); })
      .def_property_readonly("fractions", [](const SolidCoverage& s) { return vectorArray(s.fractions(), lbm::kSolidsPerCell); })
      .def_property_readonly("buried", [](const SolidCoverage& s) {
        return py::array_t<std::uint8_t>(py::ssize_t(s.buried().size()), s.buried().data()); },
        "1 for a covered cell that and whose 26 neighbours are fully covered (closed faces count as covered)")
      .def("covered_volume", &SolidCoverage::coveredVolume, py::arg("body"), "Sum of fraction x dx^3 [m^3].")
      .def("bounding_radius", &SolidCoverage::boundingRadius, py::arg("body"))
      .def_property_readonly("overflow_count", &SolidCoverage::overflowCount)
      .def_property_readonly("examined_cells", &SolidCoverage::examinedCells)
      .def("__len__", &SolidCoverage::size);
  bindShapes(coverage);

  py::class_<RigidBodyAccessor>(m, "RigidBodyAccessor",
                                "States of rigid bodies as the coupling reads them (SI, world frame, centre of mass).")
      .def("__len__", &RigidBodyAccessor::size);
  py::class_<BlockSystemBodies, RigidBodyAccessor>(m, "BlockSystemBodies",
                                                   "Blocks `rows` of a BlockSystem, as its last step or imposed "
                                                   "states left them.")
      .def(py::init([](const dem::BlockSystem& s, std::vector<int> rows) {
             for (int r : rows)
               if (r < 0 || r >= s.size())
                 throw std::invalid_argument("BlockSystemBodies: row " + std::to_string(r) + " is not a block of the "
                                             "system (0.." + std::to_string(s.size() - 1) + ")");
             return std::make_unique<BlockSystemBodies>(s, std::move(rows));
           }),
           py::arg("system"), py::arg("rows"), py::keep_alive<1, 2>());

  py::class_<HydrodynamicCoupling>(m, "HydrodynamicCoupling",
                                   "Rigid bodies in a FluidLattice: partially saturated cells, force and torque.")
      .def(py::init<lbm::FluidLattice&, const lbm::LatticeUnits&, const Eigen::Vector3d&, int>(), py::arg("lattice"),
           py::arg("units"), py::arg("origin"), py::arg("subsamples") = int(kCouplingParameters.at("subsamples").number), py::keep_alive<1, 2>())
      .def("add_sphere", &HydrodynamicCoupling::addSphere, py::arg("radius"))
      .def("add_polyhedron",
           [](HydrodynamicCoupling& c, const Points& normals, std::vector<double> offsets) {
             return c.addPolyhedron(toPoints(normals, "normals"), offsets);
           },
           py::arg("normals"), py::arg("offsets"))
      .def("set_states",
           [](HydrodynamicCoupling& c, const Points& centres, const Points& orientations, const Points& velocities,
              const Points& spins) {
             const std::size_t n = c.size();
             return c.setStates(RigidBodyArrays(rows(centres, n, "centres"),
                                                binding::toQuaternions(orientations, "orientations", n),
                                                rows(velocities, n, "velocities"), rows(spins, n, "angular velocities")));
           },
           py::arg("centres"), py::arg("orientations"), py::arg("velocities"), py::arg("angular_velocities"),
           "States (SI) of all bodies for the coming fluid steps; returns how many bodies were re-covered.")
      .def("set_body_states",
           [](HydrodynamicCoupling& c, const std::vector<const RigidBodyAccessor*>& parts) {
             for (const RigidBodyAccessor* p : parts)
               if (!p) throw std::invalid_argument("set_body_states: parts must be accessors, not None");
             return c.setStates(ConcatenatedBodies(parts));
           },
           py::arg("parts"),
           "States of all bodies read through accessors (BlockSystemBodies, YadeBodies...), one after the other "
           "in the order the bodies were added; returns how many bodies were re-covered.")
      .def("set_naming",
           [](HydrodynamicCoupling& c, std::vector<long long> ids, const std::string& spelling) {
             c.setNaming(std::move(ids), spellingNamed(spelling));
           },
           py::arg("ids"), py::arg("spelling") = "python",
           "How refusals name the bodies (e.g. YADE body ids, one per body) and the fluid's parameters "
           "('python' or 'engine' spelling).")
      // The GIL stays held, as for FluidLattice.step (YADE's O.run thread shares Kokkos).
      .def("advance",
           [](HydrodynamicCoupling& c, long long steps) {
             try {
               c.advance(steps);
             } catch (const lbm::DivergenceError&) {
               warnIfTooFast(c.fluid());  // the warning of an earlier step of this advance first
               throw;
             }
             warnIfTooFast(c.fluid());
           },
           py::arg("steps") = 1)
      .def_property_readonly("forces", [](const HydrodynamicCoupling& c) { return toArray(c.forces()); },
                             "(n, 3) [N], mean over the last advance")
      .def_property_readonly("torques", [](const HydrodynamicCoupling& c) { return toArray(c.torques()); },
                             "(n, 3) about the centres [N m]")
      .def_property_readonly("hydrostatic_forces",
                             [](const HydrodynamicCoupling& c) { return toArray(c.hydrostaticForces()); },
                             "(n, 3) [N]: the part of forces from the superposed hydrostatic pressure, -rho V g")
      .def_property_readonly("hydrostatic_torques",
                             [](const HydrodynamicCoupling& c) { return toArray(c.hydrostaticTorques()); },
                             "(n, 3) [N m]: the part of torques from the superposed hydrostatic pressure")
      .def_property_readonly("fastest_surface_speed", &HydrodynamicCoupling::fastestSurfaceSpeed,
                             "lattice units, last states")
      .def_property_readonly("covered_cells", [](const HydrodynamicCoupling& c) { return c.coverage().cells().size(); })
      .def("covered_volume",
           [](const HydrodynamicCoupling& c, int b) {
             if (b < 0 || b >= c.size())
               throw py::index_error("covered_volume(body = " + std::to_string(b) + "): the coupling has " +
                                     std::to_string(c.size()) + " bodies (0.." + std::to_string(c.size() - 1) +
                                     ")");
             return c.coverage().coveredVolume(b);
           },
           py::arg("body"), "Volume of the cells body covers, weighted by its solid fractions [m^3].")
      .def("__len__", &HydrodynamicCoupling::size);

  m.def("choose_coupling_steps",
        [](double fluidDt, double demCriticalDt, double safety) {
          const CouplingSteps c = chooseCouplingSteps(fluidDt, demCriticalDt, safety);
          return py::make_tuple(c.demStepsPerFluidStep, c.demDt);
        },
        py::arg("fluid_dt"), py::arg("dem_critical_dt"), py::arg("safety") = 0.5,
        "(DEM steps per fluid step, DEM dt [s]) from the fluid step and the DEM's critical step.");
}

}  // namespace rockscour::binding
