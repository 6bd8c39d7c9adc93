// Bindings of pkg/dem/BlockSystem: blocks, materials, the Hart joint law and
// velocity-Verlet/quaternion integration, stepped from Python.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <tuple>

#include "pkg/dem/BlockSystem.hpp"
#include "plugin/binding/arrays.hpp"
#include "plugin/binding/bindings.hpp"
#include "plugin/binding/long_runs.hpp"
#include "plugin/binding/parameters.hpp"

namespace py = pybind11;
using namespace rockscour;
using namespace rockscour::dem;
using rockscour::binding::RunGuard;
using rockscour::binding::toArray;
using rockscour::binding::whenIdle;

namespace {

Eigen::Quaterniond quaternion(const Eigen::Vector4d& wxyz) { return {wxyz[0], wxyz[1], wxyz[2], wxyz[3]}; }

py::array_t<double> quaternionsToArray(const std::vector<Eigen::Quaterniond>& q) {
  py::array_t<double> out({py::ssize_t(q.size()), py::ssize_t(4)});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < q.size(); ++i) {
    w(i, 0) = q[i].w();
    w(i, 1) = q[i].x();
    w(i, 2) = q[i].y();
    w(i, 3) = q[i].z();
  }
  return out;
}


// A material from keywords of the block-material table (snake_case), the
// others at their declared defaults.
// Positional arguments stand for the parameters in declaration order.
BlockMaterial materialFrom(const py::args& args, const py::kwargs& kw, const std::string& owner) {
  if (args.size() > kBlockMaterialParameters.size())
    throw py::type_error(owner + " takes at most " + std::to_string(kBlockMaterialParameters.size()) +
                         " material parameters, " + std::to_string(args.size()) + " given");
  py::dict given;
  for (std::size_t i = 0; i < args.size(); ++i) given[kBlockMaterialParameters[i].name] = args[i];
  for (auto item : kw) {
    if (given.contains(item.first))
      throw py::type_error(owner + " got " + std::string(py::str(item.first)) + " twice (by position and by name)");
    given[item.first] = item.second;
  }
  ParameterValues values(kBlockMaterialParameters, Spelling::Python);
  binding::setValues(values, given, owner);
  BlockMaterial m;
  for (const BlockMaterialField& f : kBlockMaterialFields) m.*f.field = values.number(f.parameter.name);
  return m;
}

std::string systemHelp() {
  std::string help = "time_step [s] (0: set later, after the blocks); gravity [m/s^2]; damping: Cundall alpha in [0, 1)";
  for (const Parameter& p : kBlockSystemParameters)
    help += std::string("; ") + p.name + (*p.unit ? std::string(" [") + p.unit + "]" : std::string()) + ": " + p.doc;
  return help + ".";
}

std::string materialHelp(const std::string& before, const std::string& after) {
  std::string help = before;
  for (const Parameter& p : kBlockMaterialParameters)
    help += std::string(p.name) + " [" + (*p.unit ? p.unit : "-") + "] (" + p.doc + "; " + p.limits(Spelling::Python) + "), ";
  return help + after;
}

void checkBlock(const BlockSystem& s, int b) {
  if (b < 0 || b >= s.size())
    throw py::index_error("block = " + std::to_string(b) + " is not in 0.." + std::to_string(s.size() - 1));
}

}  // namespace

namespace rockscour::binding {

void bindBlockSystem(py::module_& m) {
  static py::exception<BlockSystemDivergence> divergenceType(m, "BlockDivergenceError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const BlockSystemDivergence& e) {
      py::object error = py::reinterpret_borrow<py::object>(divergenceType.ptr())(e.what());
      error.attr("step") = e.step;
      error.attr("block") = e.block;
      PyErr_SetObject(divergenceType.ptr(), error.ptr());
    }
  });

  py::class_<BlockSystem>(m, "BlockSystem",
                          "Convex polyhedral blocks with linear-programming contact, the Hart et al. (1988) joint "
                          "law, velocity Verlet with quaternion rotation and Cundall damping. SI units.")
      .def(py::init([](double dt, const Eigen::Vector3d& g, double damping, double margin, const std::string& solver) {
             BlockSystemSettings s;
             s.gravity = g;
             s.damping = damping;
             s.verletMargin = margin;
             s.solver = overlapSolverNamed(solver);
             auto sys = std::make_unique<BlockSystem>(s);
             if (dt != 0) sys->setTimeStep(dt);  // 0: set later; anything else is checked
             return sys;
           }),
           py::arg("time_step") = 0.0, py::arg("gravity") = Eigen::Vector3d(0, 0, -9.81), py::arg("damping") = 0.0,
           py::arg("verlet_margin") = kBlockSystemParameters.at("verlet_margin").number,
           py::arg("solver") = kBlockSystemParameters.at("solver").choice(0),
           systemHelp().c_str())
      .def("add_shape",
           [](BlockSystem& s, const rockscour::dem::ConvexBlock& block, const std::vector<int>& kinds, const std::vector<int>& planes) {
             RunGuard::requireIdle(&s, "BlockSystem.add_shape");
             if (kinds.size() != planes.size())
               throw std::invalid_argument("face_kinds and face_planes must have one entry per face each (" +
                                           std::to_string(kinds.size()) + " and " + std::to_string(planes.size()) +
                                           " given)");
             std::vector<rockscour::dem::FaceTag> tags;
             for (std::size_t i = 0; i < kinds.size(); ++i) tags.push_back({kinds[i], planes[i]});
             return s.addShape(block, std::move(tags));
           },
           py::arg("block"), py::arg("face_kinds") = std::vector<int>(), py::arg("face_planes") = std::vector<int>(),
           "Register a ConvexBlock's shape; returns its index. Its body frame is its centroid and principal axes. "
           "face_kinds / face_planes (one per face, as RockMass gives them): the joint set (>= 0), region (-1) or "
           "fictitious (-2) face, and the id of the plane that made it; two blocks touching along faces of one plane "
           "take that plane's strength (set_joint_strengths).")
      .def("set_joint_strengths",
           [](BlockSystem& s, const std::vector<std::tuple<double, double, double>>& sets,
              const std::tuple<double, double, double>& intact) {
             RunGuard::requireIdle(&s, "BlockSystem.set_joint_strengths");
             std::vector<rockscour::dem::JointStrength> v;
             for (const auto& [phi, c, t] : sets) v.push_back({phi, c, t});
             s.setJointStrengths(std::move(v), {std::get<0>(intact), std::get<1>(intact), std::get<2>(intact)});
           },
           py::arg("sets"), py::arg("intact"),
           "(friction_angle [rad], cohesion [Pa], tensile_strength [Pa]) per rock mass joint set, and of the intact "
           "rock (fictitious faces). A contact along one plane with cohesion or tension starts bonded when it first "
           "forms and never re-bonds once broken.")
      .def("set_block_ids", whenIdle("BlockSystem.set_block_ids", &BlockSystem::setBlockIds), py::arg("ids"),
           "How messages name the blocks: one id per block (e.g. YADE body ids: 'body 17'), or [] for their "
           "indices ('block 2'). Adding or removing blocks clears them.")
      .def("add_material",
           [](BlockSystem& s, const py::args& args, const py::kwargs& kw) {
             RunGuard::requireIdle(&s, "BlockSystem.add_material");
             return s.addMaterial(materialFrom(args, kw, "BlockSystem.add_material"));
           },
           materialHelp("Parameters, by name or in this order (the others at their defaults): ",
                        "Returns the material index.").c_str())
      .def("set_material",
           [](BlockSystem& s, int index, const py::args& args, const py::kwargs& kw) {
             RunGuard::requireIdle(&s, "BlockSystem.set_material");
             s.setMaterial(index, materialFrom(args, kw, "BlockSystem.set_material"));
           },
           py::arg("index"),
           materialHelp("Replace material `index`; keywords as add_material: ", "Blocks keep their masses.").c_str())
      .def("add_block",
           [](BlockSystem& s, int shape, int material, const Eigen::Vector3d& x, const Eigen::Vector4d& q,
              const Eigen::Vector3d& v, const Eigen::Vector3d& w, bool fixed) {
             RunGuard::requireIdle(&s, "BlockSystem.add_block");
             return s.addBlock(shape, material, x, quaternion(q), v, w, fixed);
           },
           py::arg("shape"), py::arg("material"), py::arg("position"),
           py::arg("orientation") = Eigen::Vector4d(1, 0, 0, 0), py::arg("velocity") = Eigen::Vector3d::Zero(),
           py::arg("angular_velocity") = Eigen::Vector3d::Zero(), py::arg("fixed") = false,
           "position: centroid [m]; orientation: quaternion (w, x, y, z) from the shape's principal frame to the "
           "world; velocity [m/s]; angular_velocity [rad/s], world frame; fixed: a wall (never moves).")
      .def("defined_pose",
           [](const BlockSystem&, const ConvexBlock& b) {
             const BlockShape s = BlockShape::fromBlock(b);
             const Eigen::Quaterniond& q = s.definedOrientation;
             return py::make_tuple(s.definedCentroid, Eigen::Vector4d(q.w(), q.x(), q.y(), q.z()));
           },
           py::arg("block"),
           "(position, orientation) that places a block of this shape exactly where its ConvexBlock was defined.")
      .def_property_readonly("critical_time_step", &BlockSystem::criticalTimeStep,
                             "min over moving blocks of sqrt(m/k) and sqrt(I_min/(k R^2)), k = jkn x largest face area [s].")
      .def_property("time_step", [](const BlockSystem& s) { return s.settings().timeStep; }, whenIdle("BlockSystem.time_step", &BlockSystem::setTimeStep),
                    "dt [s]; refused above critical_time_step.")
      .def_property("gravity", [](const BlockSystem& s) { return s.settings().gravity; }, whenIdle("BlockSystem.gravity", &BlockSystem::setGravity),
                    "[m/s^2]")
      .def_property("damping", [](const BlockSystem& s) { return s.settings().damping; }, whenIdle("BlockSystem.damping", &BlockSystem::setDamping),
                    "Cundall local damping alpha in [0, 1).")
      .def_property("solver",
                    [](const BlockSystem& s) { return s.settings().solver == OverlapSolver::Glpk ? "glpk" : "dedicated"; },
                    [](BlockSystem& s, const std::string& n) {
                      RunGuard::requireIdle(&s, "BlockSystem.solver");
                      s.setSolver(overlapSolverNamed(n));
                    },
                    kBlockSystemParameters.at("solver").doc)
      .def("step",
           [](BlockSystem& s, long long steps) {
             if (steps < 0) throw std::invalid_argument("steps = " + std::to_string(steps) + " must be >= 0");
             RunGuard guard(&s, "BlockSystem.step");
             py::gil_scoped_release release;
             if (steps == 0) s.step(0);  // still refuses an unset or too large time step
             rockscour::binding::runInterruptibly(steps, false, [&] { s.step(1); });
           },
           py::arg("steps") = 1,
           "Advance `steps` time steps. Raises BlockDivergenceError (.step, .block) at the step a block's state "
           "turns non-finite, a contact overlaps more than half a block's bounding radius, or a block moves more "
           "than half its radius or turns more than 0.5 rad in one step. Ctrl-C stops it after a whole step "
           "(KeyboardInterrupt). Releases the GIL: a second thread's step and every setter of the system are "
           "refused meanwhile (RuntimeError); reading positions or contacts then sees a state being computed.")
      .def("bond_contacts", whenIdle("BlockSystem.bond_contacts", &BlockSystem::bondContacts),
           "Bond the joints now overlapping (by any amount; blocks placed exactly face to face do not overlap) "
           "whose materials have cohesion or tensile strength; returns how many.")
      .def("__len__", &BlockSystem::size)
      .def_property_readonly("iteration", &BlockSystem::iteration)
      .def_property_readonly("time", &BlockSystem::time, "[s]")
      .def_property_readonly("positions", [](const BlockSystem& s) { return toArray(s.positions()); }, "(n, 3) [m]")
      .def_property_readonly("orientations", [](const BlockSystem& s) { return quaternionsToArray(s.orientations()); },
                             "(n, 4) quaternions (w, x, y, z), body to world")
      .def_property_readonly("velocities", [](const BlockSystem& s) { return toArray(s.velocities()); }, "(n, 3) [m/s]")
      .def_property_readonly("angular_velocities", [](const BlockSystem& s) { return toArray(s.angularVelocities()); },
                             "(n, 3) world frame [rad/s]")
      .def_property_readonly("forces", [](const BlockSystem& s) { return toArray(s.forces()); },
                             "(n, 3) contact + gravity forces of the last step [N]")
      .def_property_readonly("torques", [](const BlockSystem& s) { return toArray(s.torques()); },
                             "(n, 3) about the centroids [N m]")
      .def("mass", [](const BlockSystem& s, int b) { checkBlock(s, b); return s.mass(b); }, py::arg("block"), "[kg]")
      .def("inertia", [](const BlockSystem& s, int b) { checkBlock(s, b); return s.inertiaWorld(b); },
           py::arg("block"), "Inertia tensor about the centroid, world frame [kg m^2].")
      .def("is_fixed", [](const BlockSystem& s, int b) { checkBlock(s, b); return s.isFixed(b); }, py::arg("block"))
      .def("body_planes",
           [](const BlockSystem& s, int b) {
             checkBlock(s, b);
             const auto& shape = s.shapeOf(b);
             return py::make_tuple(toArray(shape.normals), shape.offsets);
           },
           py::arg("block"), "(normals (m, 3), offsets [m]) of the block's planes n . x <= d in its body "
           "frame: origin at the centroid, principal axes (the frame `orientations` turn to the world)")
      .def("world_vertices", [](const BlockSystem& s, int b) { checkBlock(s, b); return toArray(s.worldVertices(b)); },
           py::arg("block"), "(k, 3) corners of a block in the world [m].")
      .def("set_velocity",
           [](BlockSystem& s, int b, const Eigen::Vector3d& v) {
             RunGuard::requireIdle(&s, "BlockSystem.set_velocity");
             checkBlock(s, b);
             s.setVelocity(b, v);
           },
           py::arg("block"), py::arg("velocity"))
      .def("set_angular_velocity",
           [](BlockSystem& s, int b, const Eigen::Vector3d& w) {
             RunGuard::requireIdle(&s, "BlockSystem.set_angular_velocity");
             checkBlock(s, b);
             s.setAngularVelocity(b, w);
           },
           py::arg("block"), py::arg("angular_velocity"))
      .def("set_pose",
           [](BlockSystem& s, int b, const Eigen::Vector3d& x, const Eigen::Vector4d& q) {
             RunGuard::requireIdle(&s, "BlockSystem.set_pose");
             checkBlock(s, b);
             s.setPose(b, x, quaternion(q));
           },
           py::arg("block"), py::arg("position"), py::arg("orientation"),
           "Move a block (a fixed one too: a wall moved this way has no velocity, so it drags nothing).")
      .def("impose_states",
           [](BlockSystem& s, const rockscour::binding::Points& x, const rockscour::binding::Points& q,
              const rockscour::binding::Points& v, const rockscour::binding::Points& w, long long step) {
             RunGuard::requireIdle(&s, "BlockSystem.impose_states");
             s.imposeStates(rockscour::binding::toPoints(x, "positions"), rockscour::binding::toQuaternions(q, "orientations"),
                            rockscour::binding::toPoints(v, "velocities"),
                            rockscour::binding::toPoints(w, "angular_velocities"), step);
           },
           py::arg("positions"), py::arg("orientations"), py::arg("velocities"), py::arg("angular_velocities"),
           py::arg("step") = 0,
           "Driven by an outside integrator: impose every block's state, fixed blocks too: positions (n, 3) [m] "
           "(centroids), orientations (n, 4) quaternions (w, x, y, z) body to world, velocities (n, 3) [m/s], "
           "angular_velocities (n, 3) world frame [rad/s]; step: the outside loop's step they belong to (error "
           "messages count in it). Raises BlockDivergenceError naming a non-finite one.")
      .def("compute_contact_forces",
           [](BlockSystem& s, double elapsed) {
             RunGuard guard(&s, "BlockSystem.compute_contact_forces");
             py::gil_scoped_release release;
             s.computeContactForces(elapsed);
           },
           py::arg("elapsed"),
           "Contact forces and torques at the imposed states into `forces`/`torques` (plus mass x gravity: "
           "give the system zero gravity when the integrator adds it). elapsed: time since the previous "
           "imposed state [s], over which the joints' shear displacement accrued (0 for the first). Checks time_step against the critical one and "
           "raises BlockDivergenceError as step() does.")
      .def("set_fixed",
           [](BlockSystem& s, int b, bool fixed) {
             RunGuard::requireIdle(&s, "BlockSystem.set_fixed");
             checkBlock(s, b);
             s.setFixed(b, fixed);
           },
           py::arg("block"), py::arg("fixed"), "Make a block a wall (infinite mass) or free it again.")
      .def("remove_blocks",
           [](BlockSystem& s, const std::vector<int>& blocks) {
             RunGuard::requireIdle(&s, "BlockSystem.remove_blocks");
             s.removeBlocks(blocks);
           },
           py::arg("blocks"),
           "Remove blocks; the others keep their order (indices shift down) and their contacts keep their "
           "history.")
      .def_property_readonly("contact_count", &BlockSystem::contactCount)
      .def_property_readonly("candidate_pairs", &BlockSystem::candidatePairs)
      .def_property_readonly("collider_rebuilds", &BlockSystem::colliderRebuilds)
      .def_property_readonly("kinetic_energy", &BlockSystem::kineticEnergy, "[J]")
      .def_property_readonly("linear_momentum", &BlockSystem::linearMomentum, "[kg m/s]")
      .def_property_readonly("angular_momentum", &BlockSystem::angularMomentum, "about the origin [kg m^2/s]")
      .def("contacts",
           [](const BlockSystem& s) {
             const auto c = s.contacts();
             const py::ssize_t n = py::ssize_t(c.size());
             py::array_t<int> ids({n, py::ssize_t(2)});
             py::array_t<double> depth(n), fn(n), volume(n), area(n);
             py::array_t<bool> bonded(n), sliding(n);
             std::vector<Eigen::Vector3d> point, centre, normal, force;
             auto idv = ids.mutable_unchecked<2>();
             for (py::ssize_t i = 0; i < n; ++i) {
               idv(i, 0) = c[i].blockA;
               idv(i, 1) = c[i].blockB;
               depth.mutable_at(i) = c[i].depth;
               volume.mutable_at(i) = c[i].volume;
               area.mutable_at(i) = c[i].area;
               centre.push_back(c[i].centre);
               fn.mutable_at(i) = c[i].normalForce;
               bonded.mutable_at(i) = c[i].bonded;
               sliding.mutable_at(i) = c[i].sliding;
               point.push_back(c[i].point);
               normal.push_back(c[i].normal);
               force.push_back(c[i].force);
             }
             py::dict d;
             d["blocks"] = ids;
             d["point"] = toArray(point);
             d["normal"] = toArray(normal);
             d["depth"] = depth;
             d["centre"] = toArray(centre);
             d["volume"] = volume;
             d["area"] = area;
             d["normal_force"] = fn;
             d["force"] = toArray(force);
             d["bonded"] = bonded;
             d["sliding"] = sliding;
             return d;
           },
           "Contacts of the last step: blocks (A, B), point (overlap centroid, where the force acts) [m], centre "
           "(analytic centre) [m], normal (A to B), depth [m], volume [m^3], area [m^2], normal_force [N], force "
           "on B [N], bonded, sliding.")
      .def("state",
           [](const BlockSystem& s) {
             const BlockSystemState st = s.state();
             py::dict d;
             for (const auto& [name, v] : st.reals) d[py::str("real/" + name)] = py::array_t<double>(py::ssize_t(v.size()), v.data());
             for (const auto& [name, v] : st.integers)
               d[py::str("integer/" + name)] = py::array_t<long long>(py::ssize_t(v.size()), v.data());
             return d;
           },
           "Everything a step carries to the next (checkpoints), as flat arrays keyed 'real/NAME' (float64) "
           "and 'integer/NAME' (int64): block states and the integrator's forces, masses, materials, "
           "settings, every pair's contact history and warm starts, broken bonds, the collider's last build.")
      .def("restore_state",
           [](BlockSystem& s, const py::dict& d) {
             BlockSystemState st;
             for (const auto& [key, value] : d) {
               const std::string k = py::str(key);
               if (k.rfind("real/", 0) == 0) {
                 auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
                 if (!a) throw std::invalid_argument("block system state: '" + k + "' is not an array of numbers");
                 st.reals[k.substr(5)] = std::vector<double>(a.data(), a.data() + a.size());
               } else if (k.rfind("integer/", 0) == 0) {
                 auto a = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(value);
                 if (!a) throw std::invalid_argument("block system state: '" + k + "' is not an array of integers");
                 st.integers[k.substr(8)] = std::vector<long long>(a.data(), a.data() + a.size());
               } else {
                 throw std::invalid_argument("block system state: unknown entry '" + k + "'");
               }
             }
             s.restore(st);
           },
           py::arg("state"),
           "Put back a state() into a system built the same way (same shapes and blocks, in the same order); "
           "refused, naming what differs, before anything changes.");
}

}  // namespace rockscour::binding
