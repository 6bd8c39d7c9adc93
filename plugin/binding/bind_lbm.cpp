// Bindings of pkg/lbm: the lattice (lattice units), unit conversion and output.
#include <cmath>
#include <optional>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "pkg/lbm/FluidLattice.hpp"
#include "pkg/lbm/FluidOutput.hpp"
#include "pkg/lbm/FluidSetup.hpp"
#include "pkg/lbm/LatticeUnits.hpp"
#include "plugin/binding/bindings.hpp"
#include "plugin/binding/long_runs.hpp"
#include "plugin/binding/parameters.hpp"

namespace py = pybind11;
using namespace rockscour;
using namespace rockscour::lbm;

namespace {

// Keeps the Kokkos live-object count for the exit hook.
struct LatticeHandle : FluidLattice {
  explicit LatticeHandle(const FluidSettings& s) : FluidLattice(s) { ++binding::liveKokkosObjects(); }
  ~LatticeHandle() { --binding::liveKokkosObjects(); }
};

py::array_t<Real> gridArray(const std::vector<Real>& data, const LatticeShape& s, int components) {
  std::vector<py::ssize_t> shape{s.nz, s.ny, s.nx};
  if (components > 1) shape.insert(shape.begin(), components);
  py::array_t<Real> out(shape);
  std::copy(data.begin(), data.end(), out.mutable_data());
  return out;
}

// A grid array must have shape (nz, ny, nx), or (components, nz, ny, nx).
template <class Array>
void requireGridShape(const Array& a, const LatticeShape& s, int components, const char* what) {
  std::vector<py::ssize_t> want{s.nz, s.ny, s.nx};
  if (components > 1) want.insert(want.begin(), components);
  bool ok = a.ndim() == py::ssize_t(want.size());
  for (std::size_t i = 0; ok && i < want.size(); ++i) ok = a.shape(i) == want[i];
  if (!ok) {
    std::string shape = "(";
    for (std::size_t i = 0; i < want.size(); ++i) shape += std::to_string(want[i]) + (i + 1 < want.size() ? ", " : ")");
    throw std::invalid_argument(std::string(what) + " must have shape " + shape + " (z, y, x order)");
  }
}

std::vector<Real> flatten(py::array_t<Real, py::array::c_style | py::array::forcecast> a,
                          long long expected, const char* what) {
  if (a.size() != expected)
    throw std::invalid_argument(std::string(what) + " has " + std::to_string(a.size()) +
                                " values, expected " + std::to_string(expected));
  return std::vector<Real>(a.data(), a.data() + a.size());
}

PyObject* machWarningType = nullptr;  // rockscour.MachWarning, made by bindLbm

}  // namespace

namespace rockscour::binding {

void warnIfTooFast(FluidLattice& fluid) {
  const std::string warning = fluid.takeMachWarning();
  if (warning.empty()) return;
  if (PyErr_WarnEx(machWarningType, warning.c_str(), 1) != 0) throw py::error_already_set();
}

// Run what reads the flags, then issue the Mach warning that read left, also
// when the same read found a blow-up (the warning first, then the error).
template <class ReadsFlags>
void warningsAfter(FluidLattice& fluid, ReadsFlags&& action) {
  try {
    action();
  } catch (const DivergenceError&) {
    warnIfTooFast(fluid);
    throw;
  }
  warnIfTooFast(fluid);
}

void bindLbm(py::module_& m) {
  // A RuntimeWarning, so `warnings.simplefilter("error", MachWarning)` can
  // turn it into a stop.
  machWarningType = PyErr_NewExceptionWithDoc(
      "rockscour._core.MachWarning",
      "A cell of the fluid passed max_mach during a run (warned once per initial state).",
      PyExc_RuntimeWarning, nullptr);
  m.add_object("MachWarning", py::handle(machWarningType));
  // DivergenceError carries .step and .cell (i, j, k) besides its message.
  static py::exception<DivergenceError> divergenceType(m, "DivergenceError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const DivergenceError& e) {
      py::object type = py::reinterpret_borrow<py::object>(divergenceType.ptr());
      py::object error = type(e.what());
      error.attr("step") = e.step;
      error.attr("cell") = py::make_tuple(e.cell[0], e.cell[1], e.cell[2]);
      PyErr_SetObject(divergenceType.ptr(), error.ptr());
    }
  });

  py::enum_<FaceType>(m, "FaceType")
      .value("periodic", FaceType::Periodic)
      .value("no_slip", FaceType::NoSlip)
      .value("moving_wall", FaceType::MovingWall)
      .value("velocity_inlet", FaceType::VelocityInlet)
      .value("pressure_outlet", FaceType::PressureOutlet)
      .value("free_slip", FaceType::FreeSlip)
      .value("outflow", FaceType::Outflow)
      .value("equilibrium_outlet", FaceType::EquilibriumOutlet);
  py::enum_<SolidWeighting>(m, "SolidWeighting")
      .value("holdych", SolidWeighting::Holdych)
      .value("linear", SolidWeighting::Linear);
  py::enum_<SolidOperator>(m, "SolidOperator")
      .value("bounce_back", SolidOperator::BounceBack)
      .value("superposition", SolidOperator::Superposition)
      .value("solid_bounce_back", SolidOperator::SolidBounceBack);
  py::enum_<CollisionModel>(m, "CollisionModel")
      .value("bgk", CollisionModel::BGK)
      .value("mrt", CollisionModel::MRT);

  py::class_<FaceRule<Real>>(m, "FaceRule", "Rule of one box face, lattice units.")
      .def(py::init([](FaceType t, std::array<Real, 3> v, Real rho) {
             FaceRule<Real> r;
             r.type = t;
             for (int a = 0; a < 3; ++a) r.velocity[a] = v[a];
             r.density = rho;
             return r;
           }),
           py::arg("type") = FaceType::Periodic, py::arg("velocity") = std::array<Real, 3>{0, 0, 0},
           py::arg("density") = Real(1))
      .def_readwrite("type", &FaceRule<Real>::type)
      .def_property("velocity",
                    [](const FaceRule<Real>& r) { return std::array<Real, 3>{r.velocity[0], r.velocity[1], r.velocity[2]}; },
                    [](FaceRule<Real>& r, std::array<Real, 3> v) { for (int a = 0; a < 3; ++a) r.velocity[a] = v[a]; })
      .def_readwrite("density", &FaceRule<Real>::density);

  py::class_<MrtSuga<Real>::Rates>(m, "MrtRates", "Fixed MRT rates of Suga et al. 2015.")
      .def(py::init<>())
      .def_readwrite("energy", &MrtSuga<Real>::Rates::energy)
      .def_readwrite("fourth_trace", &MrtSuga<Real>::Rates::fourthTrace)
      .def_readwrite("sixth", &MrtSuga<Real>::Rates::sixth)
      .def_readwrite("fourth_deviator", &MrtSuga<Real>::Rates::fourthDeviator)
      .def_readwrite("fourth_shear", &MrtSuga<Real>::Rates::fourthShear)
      .def_readwrite("fifth", &MrtSuga<Real>::Rates::fifth)
      .def_readwrite("third_anti", &MrtSuga<Real>::Rates::thirdAnti)
      .def_readwrite("third_xyz", &MrtSuga<Real>::Rates::thirdXYZ);

  py::class_<FluidSettings>(m, "FluidSettings", "Lattice-unit settings of a FluidLattice.")
      .def(py::init<>())
      .def_property("shape",
                    [](const FluidSettings& s) { return std::array<int, 3>{s.shape.nx, s.shape.ny, s.shape.nz}; },
                    [](FluidSettings& s, std::array<int, 3> n) { s.shape.nx = n[0]; s.shape.ny = n[1]; s.shape.nz = n[2]; })
      .def_readwrite("collision", &FluidSettings::collision)
      .def_readwrite("tau", &FluidSettings::tau)
      .def_readwrite("les", &FluidSettings::les)
      .def_readwrite("c_wale", &FluidSettings::cWale)
      .def_readwrite("gravity", &FluidSettings::gravity)
      .def_readwrite("hydrostatic_gravity", &FluidSettings::hydrostaticGravity)
      .def_readwrite("max_mach", &FluidSettings::maxMach)
      .def_readwrite("solid_weighting", &FluidSettings::solidWeighting)
      .def_readwrite("solid_operator", &FluidSettings::solidOperator)
      .def_readwrite("prefetch", &FluidSettings::prefetch)
      .def_readwrite("mrt_rates", &FluidSettings::mrtRates)
      .def("set_face", [](FluidSettings& s, int face, const FaceRule<Real>& r) {
             if (face < 0 || face >= numFaces) throw std::invalid_argument("face index must be 0..5");
             s.box.face[face] = r; })
      .def("face", [](const FluidSettings& s, int face) {
             if (face < 0 || face >= numFaces) throw std::invalid_argument("face index must be 0..5");
             return s.box.face[face]; })
      .def_readwrite("stop_mach", &FluidSettings::stopMach, kFluidParameters.at("stop_mach").doc)
      .def_readwrite("divergence_check_every", &FluidSettings::checkEvery,
                     kFluidParameters.at("divergence_check_every").doc)
      .def_readwrite("divergence_density_max", &FluidSettings::densityMax,
                     "lattice density that stops a run with DivergenceError (default 1000, > 1)");

  py::class_<KernelVariant>(m, "KernelVariant")
      .def(py::init([](bool f, bool l, bool w) { return KernelVariant{f, l, w}; }),
           py::arg("forcing") = false, py::arg("les") = false, py::arg("walls") = false)
      .def_readwrite("forcing", &KernelVariant::forcing)
      .def_readwrite("les", &KernelVariant::les)
      .def_readwrite("walls", &KernelVariant::walls)
      .def("__repr__", [](const KernelVariant& v) {
        return "KernelVariant(forcing=" + std::to_string(v.forcing) + ", les=" + std::to_string(v.les) +
               ", walls=" + std::to_string(v.walls) + ")"; });

  py::class_<FluidLattice>(m, "FluidLatticeBase");
  py::class_<LatticeHandle, FluidLattice>(m, "FluidLattice",
                                          "D3Q27 lattice Boltzmann fluid in lattice units.")
      .def(py::init<const FluidSettings&>())
      .def_property_readonly("shape", [](const FluidLattice& f) {
        return std::array<int, 3>{f.shape().nx, f.shape().ny, f.shape().nz}; })
      .def_property_readonly("steps", &FluidLattice::stepCount)
      .def_property_readonly("prefetch", [](const FluidLattice& l) {
        const auto& t = l.prefetchTuner();
        py::dict d;
        d["plan"] = t.name();
        d["origin"] = t.origin();
        d["key"] = t.key();
        d["trials_s"] = t.trials();
        return d;
      }, "The software prefetch plan the fluid kernel runs now: plan (a prefetch choice), origin ('set', "
         "'remembered', 'tuning', 'tuned', 'untuned' or 'compiled out'), key (CPU model, threads, precision, "
         "collision) and trials_s (fastest kernel time of each candidate [s], once tuned)")
      .def_property_readonly("settings", [](const FluidLattice& f) { return f.settings(); },
                             "A copy of the settings (changing it does not change the lattice).")
      // The GIL stays held: a lattice (and Kokkos 3.4's OpenMP back-end) must
      // not be driven from two Python threads at once.
      .def("step",
           [](FluidLattice& f, long long n) {
             if (n < 0) throw std::invalid_argument("n = " + std::to_string(n) + " steps must be >= 0");
             rockscour::binding::runInterruptibly(n, true, [&] { warningsAfter(f, [&] { f.step(1); }); });
           },
           py::arg("n") = 1,
           "Advance n steps. Raises DivergenceError (.step, .cell: where the flow blew up, density or "
           "Mach past its stop limit) at the first read of the flags after it (every divergence_check_every "
           "steps); warns (MachWarning) once when a cell first passes max_mach; "
           "Ctrl-C stops it after a whole step (KeyboardInterrupt).")
      .def("check_divergence",
           [](FluidLattice& f) { warningsAfter(f, [&] { f.checkDivergence(); }); },
           "Read the divergence and Mach flags now (step() reads them every divergence_check_every "
           "steps): raises DivergenceError for the earliest step since the last read with a diverged cell.")
      .def("set_solid", [](FluidLattice& f, py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast> a) {
             requireGridShape(a, f.shape(), 1, "solid mask");
             f.setSolidCells(std::vector<std::uint8_t>(a.data(), a.data() + a.size())); },
           "Fixed solid cells from an array of shape (nz, ny, nx), non-zero = solid.")
      .def("initialise", [](FluidLattice& f, py::array_t<Real, py::array::c_style | py::array::forcecast> rho,
                            py::array_t<Real, py::array::c_style | py::array::forcecast> u) {
             const long long n = f.shape().cells();
             requireGridShape(rho, f.shape(), 1, "rho");
             requireGridShape(u, f.shape(), 3, "velocity");
             f.initialise(flatten(rho, n, "rho"), flatten(u, 3 * n, "velocity")); },
           py::arg("rho"), py::arg("velocity"),
           "Equilibrium state: rho (nz, ny, nx), velocity (3, nz, ny, nx), lattice units.")
      .def("initialise_uniform", &FluidLattice::initialiseUniform, py::arg("rho") = 1.0,
           py::arg("velocity") = std::array<double, 3>{0, 0, 0})
      .def("set_gravity", &FluidLattice::setGravity)
      .def("set_face", &FluidLattice::setFace)
      .def("density", [](const FluidLattice& f) {
             std::vector<Real> r, u; f.macroscopic(r, u); return gridArray(r, f.shape(), 1); })
      .def("velocity", [](const FluidLattice& f) {
             std::vector<Real> r, u; f.macroscopic(r, u); return gridArray(u, f.shape(), 3); })
      .def("hydrostatic_pressure", [](const FluidLattice& f) {
             auto p = f.hydrostaticPressure();
             if (p.empty()) p.assign(std::size_t(f.shape().cells()), 0.0);
             return gridArray(std::vector<Real>(p.begin(), p.end()), f.shape(), 1); },
           "Superposed hydrostatic pressure rho g.x per cell (nz, ny, nx) [lattice], zero without it.")
      .def("eddy_viscosity", [](const FluidLattice& f) {
             auto v = f.eddyViscosity();
             if (v.empty()) throw std::runtime_error("eddy viscosity exists only with les=True");
             return gridArray(v, f.shape(), 1); })
      .def("populations", [](const FluidLattice& f, bool zeroCentred) {
             auto p = f.populations(zeroCentred);
             py::array_t<Real> out({py::ssize_t(27), py::ssize_t(f.shape().cells())});
             std::copy(p.begin(), p.end(), out.mutable_data());
             return out; }, py::arg("zero_centred") = false,
           "Post-collision populations (27, cells); zero_centred=True gives the stored f - w "
           "(bit-exact checkpoints).")
      .def("les_velocity", [](const FluidLattice& f) {
             auto v = f.lesVelocity();
             if (v.empty()) throw std::runtime_error("les_velocity exists only with les=True");
             return gridArray(v, f.shape(), 3); },
           "LES: the velocity (3, nz, ny, nx) [lattice] the next step's WALE gradient reads; with "
           "populations(zero_centred=True) it restarts a run bitwise.")
      .def("set_populations", [](FluidLattice& f, py::array_t<Real, py::array::c_style | py::array::forcecast> a,
                                 long long steps, bool zeroCentred,
                                 std::optional<py::array_t<Real, py::array::c_style | py::array::forcecast>> les) {
             if (steps < 0) throw std::invalid_argument("steps = " + std::to_string(steps) + " must be >= 0");
             std::vector<Real> lesVelocity;
             if (les) {
               requireGridShape(*les, f.shape(), 3, "les_velocity");
               lesVelocity = flatten(*les, 3 * f.shape().cells(), "les_velocity");
             }
             f.setPopulations(flatten(a, 27 * f.shape().cells(), "populations"), steps, zeroCentred,
                              les ? &lesVelocity : nullptr); },
           py::arg("populations"), py::arg("steps") = 0, py::arg("zero_centred") = false,
           py::arg("les_velocity") = py::none(),
           "Restore post-collision populations (27, cells) saved by populations(), at step `steps`. "
           "Bitwise the saved run with zero_centred=True and, with LES, les_velocity=les_velocity() "
           "saved with them; without les_velocity the LES velocity is recomputed (equal to round-off).")
      .def("cell_kinds", [](const FluidLattice& f) {
             auto k = f.cellKinds();
             py::array_t<std::uint8_t> out({f.shape().nz, f.shape().ny, f.shape().nx});
             std::copy(k.begin(), k.end(), out.mutable_data());
             return out; })
      .def("total_mass", &FluidLattice::totalMass)
      .def("total_momentum", &FluidLattice::totalMomentum, "sum of c f over the fluid cells [lattice]")
      .def_property_readonly("covered_cells", &FluidLattice::coveredCells,
                             "cells partially saturated by moving solids")
      .def_property_readonly("variant", &FluidLattice::variant)
      .def("force_variant", &FluidLattice::forceVariant,
           "Benchmarks: run a kernel compiled with more features than the scene uses.")
      .def("suspend_solids", &FluidLattice::suspendSolids, py::arg("suspended"),
           "Benchmarks: step without the moving solids (same lattice, same memory) to time the coupling.")
      .def("set_inflow_patch",
           [](FluidLattice& f, int face, py::array_t<double, py::array::c_style | py::array::forcecast> velocity,
              py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast> inside,
              const InflowSchedule& schedule, const std::string& where) {
             f.setInflowPatch(face, std::vector<double>(velocity.data(), velocity.data() + velocity.size()),
                              std::vector<std::uint8_t>(inside.data(), inside.data() + inside.size()), schedule,
                              where);
           },
           py::arg("face"), py::arg("velocity"), py::arg("inside"), py::arg("schedule"),
           py::arg("where") = "inflow patch",
           "Velocity inlet on part of a face: velocity (face cells, 3) [lattice], inside (face cells) 1 = in "
           "the patch; face cells numbered by the two other axes, the lower one fastest.")
      .def("clear_inflow_patch", &FluidLattice::clearInflowPatch, py::arg("face"))
      .def("has_inflow_patch", &FluidLattice::hasInflowPatch, py::arg("face"))
      .def("inflow_fluctuation", [](const FluidLattice& f, int face) {
             const auto v = f.inflowFluctuation(face);
             py::array_t<Real> out({py::ssize_t(v.size() / 3), py::ssize_t(3)});
             std::copy(v.begin(), v.end(), out.mutable_data());
             return out; }, py::arg("face"),
           "an inflow patch's random fluctuation now (face cells, 3) [lattice]; (0, 3) without one")
      .def("set_inflow_fluctuation",
           [](FluidLattice& f, int face, py::array_t<Real, py::array::c_style | py::array::forcecast> v) {
             f.setInflowFluctuation(face, std::vector<Real>(v.data(), v.data() + v.size())); },
           py::arg("face"), py::arg("values"), "restore inflow_fluctuation (checkpoints)")
      .def("inflow_factor", &FluidLattice::inflowFactor, py::arg("face"),
           "time factor (ramp x amplitude table) of a face's inflow patch now")
      .def("attach", &FluidLattice::attach, py::arg("sampler"),
           "run a sampler (FluidProbe, FluidStatistics) after every step whose count is a multiple of its every")
      .def("detach", [](FluidLattice& f, const std::shared_ptr<FluidSampler>& s) { f.detach(s.get()); },
           py::arg("sampler"))
      .def("plane_mass_flux", [](const FluidLattice& f, int axis, int layer) { return planeMassFlux(f, axis, layer); },
           py::arg("axis"), py::arg("layer"),
           "mass [lattice] the next streaming carries across the plane between layers layer and layer + 1 "
           "along axis (exact where the plane's edges meet periodic, no-slip or free-slip faces)");

  py::class_<InflowSchedule>(m, "InflowSchedule", "Time factor and fluctuation of an inflow patch, in steps.")
      .def(py::init<>())
      .def_readwrite("ramp_steps", &InflowSchedule::rampSteps)
      .def_readwrite("table_steps", &InflowSchedule::tableSteps)
      .def_readwrite("table_values", &InflowSchedule::tableValues)
      .def_readwrite("intensity", &InflowSchedule::intensity)
      .def_readwrite("correlation_steps", &InflowSchedule::correlationSteps)
      .def_readwrite("seed", &InflowSchedule::seed)
      .def("factor", &InflowSchedule::factor, py::arg("step"));

  py::class_<FluidSampler, std::shared_ptr<FluidSampler>>(m, "FluidSampler")
      .def_property_readonly("every", &FluidSampler::every);
  py::class_<FluidProbe, FluidSampler, std::shared_ptr<FluidProbe>>(
      m, "FluidProbe", "Density and velocity at points (lattice coordinates), trilinear, kept per sample.")
      .def(py::init([](const FluidLattice& f, py::array_t<double, py::array::c_style | py::array::forcecast> points,
                       long long every, const std::string& where) {
             return std::make_shared<FluidProbe>(f, std::vector<double>(points.data(), points.data() + points.size()),
                                                 every, where);
           }),
           py::arg("fluid"), py::arg("points"), py::arg("every") = 1, py::arg("where") = "probe")
      .def_property_readonly("point_count", &FluidProbe::pointCount)
      .def_property_readonly("steps", [](const FluidProbe& p) {
        return py::array_t<long long>(py::ssize_t(p.steps().size()), p.steps().data()); })
      .def_property_readonly("records", [](const FluidProbe& p) {
        const py::ssize_t n = py::ssize_t(p.steps().size());
        py::array_t<double> out({n, py::ssize_t(p.pointCount()), py::ssize_t(4)});
        std::copy(p.records().begin(), p.records().end(), out.mutable_data());
        return out; }, "(samples, points, 4): rho, ux, uy, uz [lattice]")
      .def("read", [](const FluidProbe& p, const FluidLattice& f) {
        const std::vector<double> v = p.read(f);
        py::array_t<double> out({py::ssize_t(p.pointCount()), py::ssize_t(4)});
        std::copy(v.begin(), v.end(), out.mutable_data());
        return out; }, py::arg("fluid"), "(points, 4) now, not kept")
      .def("clear", &FluidProbe::clear)
      .def("restore", [](FluidProbe& p, py::array_t<long long, py::array::c_style | py::array::forcecast> steps,
                         py::array_t<double, py::array::c_style | py::array::forcecast> records) {
             p.restore(std::vector<long long>(steps.data(), steps.data() + steps.size()),
                       std::vector<double>(records.data(), records.data() + records.size())); },
           py::arg("steps"), py::arg("records"), "a checkpoint's series back (steps, records as given)");
  py::class_<FluidStatistics, FluidSampler, std::shared_ptr<FluidStatistics>>(
      m, "FluidStatistics", "Running mean and rms of pressure and velocity per cell (Welford), on the device.")
      .def(py::init([](const FluidLattice& f, long long every, bool fused) {
             return std::make_shared<FluidStatistics>(f, every, fused); }),
           py::arg("fluid"), py::arg("every") = 1, py::arg("fused") = true,
           "fused: the fluid kernel takes the samples on the steps due (no second pass over the "
           "populations); False: a kernel of their own after the step (the cross-check)")
      .def_property_readonly("fused", &FluidStatistics::fused)
      .def("sample", [](FluidStatistics& s, const FluidLattice& f) { s.sample(f); }, py::arg("fluid"),
           "one sample of the stored state now, by the separate kernel")
      .def_property_readonly("samples", &FluidStatistics::samples)
      .def_property_readonly("first_step", &FluidStatistics::firstStep)
      .def_property_readonly("last_step", &FluidStatistics::lastStep)
      .def("mean", [](const FluidStatistics& s) {
        const auto v = s.mean();
        py::array_t<double> out({py::ssize_t(4), py::ssize_t(v.size() / 4)});
        std::copy(v.begin(), v.end(), out.mutable_data());
        return out; }, "(4, cells): pressure (rho - 1)/3, ux, uy, uz [lattice]")
      .def("rms", [](const FluidStatistics& s) {
        const auto v = s.rms();
        py::array_t<double> out({py::ssize_t(4), py::ssize_t(v.size() / 4)});
        std::copy(v.begin(), v.end(), out.mutable_data());
        return out; }, "(4, cells) standard deviations [lattice]")
      .def("squares", [](const FluidStatistics& s) {
        const auto v = s.squares();
        py::array_t<double> out({py::ssize_t(4), py::ssize_t(v.size() / 4)});
        std::copy(v.begin(), v.end(), out.mutable_data());
        return out; }, "(4, cells) sums of squared deviations (Welford's M2) [lattice]")
      .def("restore", [](FluidStatistics& s, py::array_t<double, py::array::c_style | py::array::forcecast> mean,
                         py::array_t<double, py::array::c_style | py::array::forcecast> squares, long long samples,
                         long long firstStep, long long lastStep) {
             s.restore(std::vector<double>(mean.data(), mean.data() + mean.size()),
                       std::vector<double>(squares.data(), squares.data() + squares.size()), samples, firstStep,
                       lastStep); },
           py::arg("mean"), py::arg("squares"), py::arg("samples"), py::arg("first_step"), py::arg("last_step"),
           "a checkpoint's accumulators back (as mean() and squares() gave them)")
      .def("reset", &FluidStatistics::reset);

  py::class_<LatticeUnits>(m, "LatticeUnits", "Conversion factors between lattice and SI units.")
      .def_readonly("dx", &LatticeUnits::dx)
      .def_readonly("dt", &LatticeUnits::dt)
      .def_readonly("rho", &LatticeUnits::rho)
      .def_readonly("tau", &LatticeUnits::tau)
      .def_readonly("nu_lattice", &LatticeUnits::nuLattice)
      .def_readonly("mach", &LatticeUnits::mach)
      .def_property_readonly("velocity", &LatticeUnits::velocity)
      .def_property_readonly("acceleration", &LatticeUnits::acceleration)
      .def_property_readonly("pressure", &LatticeUnits::pressure)
      .def_property_readonly("viscosity", &LatticeUnits::viscosity)
      .def_property_readonly("force", &LatticeUnits::force)
      .def_property_readonly("torque", &LatticeUnits::torque)
      .def_property_readonly("mass", &LatticeUnits::mass)
      .def_property_readonly("momentum", &LatticeUnits::momentum)
      .def_property_readonly("angular_velocity", &LatticeUnits::angularVelocity)
      .def("pressure_of_density", py::vectorize(&LatticeUnits::pressureOfDensity), py::arg("rho_lattice"),
           "pressure [Pa] relative to the reference state of a lattice density (p = (rho - 1) / 3, scaled)")
      .def("density_of_pressure", py::vectorize(&LatticeUnits::densityOfPressure), py::arg("pressure"),
           "lattice density of a pressure [Pa] relative to the reference state");
  m.def("lattice_units",
        [](double dx, double nu, double rho, std::optional<double> dt, std::optional<double> uLattice,
           std::optional<double> uRef, double maxMach) {
          PhysicalFluid p;
          p.dx = dx; p.nu = nu; p.rho = rho; p.dt = dt; p.uLattice = uLattice; p.uReference = uRef;
          p.maxMach = maxMach;
          return makeLatticeUnits(p);
        },
        py::arg("dx"), py::arg("nu"), py::arg("rho"), py::arg("dt") = py::none(),
        py::arg("u_lattice") = py::none(), py::arg("u_ref") = py::none(),
        py::arg("max_mach") = kFluidParameters.at("max_mach").number,
        "Lattice units from dx [m], nu [m^2/s], rho [kg/m^3] and dt [s] or u_lattice with u_ref [m/s].");

  py::class_<PhysicalFace>(m, "PhysicalFace", "Rule of one box face in SI units (Fluid's boundaries).")
      .def(py::init([](FaceType t, std::array<double, 3> v, double p) { return PhysicalFace{t, v, p}; }),
           py::arg("type") = FaceType::Periodic, py::arg("velocity") = std::array<double, 3>{0, 0, 0},
           py::arg("pressure") = 0.0)
      .def_readonly("type", &PhysicalFace::type)
      .def_readonly("velocity", &PhysicalFace::velocity, "[m/s]")
      .def_readonly("pressure", &PhysicalFace::pressure, "[Pa] relative to the reference pressure");
  py::class_<FluidSetup>(m, "FluidSetup", "Lattice units and settings of a fluid given in SI units.")
      .def_readonly("units", &FluidSetup::units)
      .def_readonly("settings", &FluidSetup::settings)
      .def_readonly("origin", &FluidSetup::origin, "the grid's lower corner [m]")
      .def_readonly("output", &FluidSetup::output, "how its ParaView files are written");
  m.def("fluid_setup",
        [](const py::dict& values, const std::vector<PhysicalFace>& faces, const std::string& spelling,
           const std::string& owner) {
          ParameterValues v(kFluidParameters, spellingNamed(spelling));
          setValues(v, values, owner);
          if (faces.size() != numFaces) throw std::invalid_argument("faces: one PhysicalFace per face, six");
          PhysicalFaces rules;
          std::copy(faces.begin(), faces.end(), rules.begin());
          return makeFluidSetup(v, rules);
        },
        py::arg("values"), py::arg("faces"), py::arg("spelling") = "python", py::arg("owner") = "Fluid",
        "A fluid's lattice units and settings from its parameters (the 'fluid' table; SI units), keyed as "
        "`spelling` ('python' or 'engine') spells them, and its six face rules (x-, x+, y-, y+, z-, z+).");

  py::class_<VtkOutputOptions>(m, "VtkOutputOptions", "How ParaView files are written (Fluid's vtk_* parameters).")
      .def(py::init([](bool background, bool singlePrecision, const std::string& compression) {
             return VtkOutputOptions{background, singlePrecision, vtkCompressionNamed(compression)};
           }),
           py::arg("background") = true, py::arg("single_precision") = true, py::arg("compression") = "none")
      .def_readonly("background", &VtkOutputOptions::background)
      .def_readonly("single_precision", &VtkOutputOptions::singlePrecision)
      .def_property_readonly("compression", [](const VtkOutputOptions& o) {
        return o.compression == VtkCompression::zlib ? "zlib" : o.compression == VtkCompression::lz4 ? "lz4" : "none";
      });
  py::class_<VtkImageSeries>(m, "VtkImageSeries",
                             "ParaView .vti files plus a .pvd time series, written from a thread of their own "
                             "with options.background (flush() waits for them).")
      .def(py::init<std::string, std::string, VtkOutputOptions>(), py::arg("directory"),
           py::arg("basename") = "fluid", py::arg("options") = VtkOutputOptions{})
      .def_property_readonly("pvd_path", &VtkImageSeries::pvdPath)
      .def_property_readonly("files", &VtkImageSeries::files, "the files written (waits for one in flight)")
      .def_property_readonly("options", &VtkImageSeries::options)
      // flush keeps the GIL: it is what serialises it with write_fluid_vtk from another Python
      // thread (YADE's O.run thread) on the same series.
      .def("flush", &VtkImageSeries::flush,
           "Wait until every file is written; raises a failure of the background writer.");
  m.def("write_fluid_vtk",
        [](VtkImageSeries& series, const FluidLattice& fluid, const LatticeUnits& units, std::array<double, 3> origin,
           const std::shared_ptr<FluidStatistics>& statistics) {
          writeFluidVtk(series, fluid, units, origin, statistics.get());
        },
        py::arg("series"), py::arg("fluid"), py::arg("units"), py::arg("origin") = std::array<double, 3>{0, 0, 0},
        py::arg("statistics") = std::shared_ptr<FluidStatistics>{},
        "Copy the fluid's physical fields at this step (and the running statistics' mean and rms, when "
        "given) and write them as the series' next file (in the background with the series' options.background).");
}

}  // namespace rockscour::binding
