// The one adapter between YADE's body frames and the core's, for contact
// and hydrodynamic loads alike. YADE's body frame (origin P, orientation Q)
// and the core's frame of a body (centroid, principal axes) differ by a
// fixed offset c and turn q0 per body: centroid = P + Q c, orientation =
// Q q0 (c = 0, q0 = 1 for a sphere). States go in converted, and a load
// about the centroid comes out about P, as YADE's O.forces takes it.
//
// The states are read from YADE's State objects: `pos`, `ori`, `vel`,
// `angVel` are Boost.Python objects of YADE's minieigen holding Eigen values
// (YADE is built with Real = double), which Boost.Python's converter registry
// (shared with YADE through libboost_python) hands over as C++ references.
// Doing this here rather than in numpy keeps the fixed cost of a step small
// for scenes of a few blocks.
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <boost/python/converter/from_python.hpp>
#include <boost/python/converter/registered.hpp>
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "pkg/coupling/RigidBodyAccessor.hpp"
#include "pkg/dem/BlockSystem.hpp"
#include "plugin/binding/arrays.hpp"
#include "plugin/binding/bindings.hpp"

namespace py = pybind11;
using rockscour::coupling::RigidBodyAccessor;
using rockscour::dem::BlockSystem;

namespace {

// Copy of the Eigen value a Boost.Python object holds (a minieigen Vector3 or
// Quaternion), read from attribute `name` of a YADE State.
template <class T>
T heldValue(PyObject* state, PyObject* name) {
  PyObject* value = PyObject_GetAttr(state, name);
  if (!value) throw py::error_already_set();
  void* held = boost::python::converter::get_lvalue_from_python(
      value, boost::python::converter::registered<T>::converters);
  if (!held) {
    Py_DECREF(value);
    PyErr_Clear();
    throw std::invalid_argument(std::string("State.") + PyUnicode_AsUTF8(name) +
                                " is not a YADE (double) minieigen value");
  }
  const T copy = *static_cast<const T*>(held);
  Py_DECREF(value);
  return copy;
}

// YADE bodies as the core sees them: the accessor of their states in the
// core's frames, and their loads back in YADE's.
class YadeBodies : public RigidBodyAccessor {
 public:
  // A body: its State, the centroid c in its body frame [m] and the turn q0
  // (w, x, y, z) from its body frame to the core's frame.
  void append(py::object state, const Eigen::Vector3d& offset, const Eigen::Vector4d& turn) {
    states_.push_back(std::move(state));
    offset_.push_back(offset);
    turn_.emplace_back(turn[0], turn[1], turn[2], turn[3]);
    resize();
  }
  // Keep only `rows` (ascending), in that order.
  void keep(const std::vector<int>& rows) {
    std::vector<py::object> states;
    std::vector<Eigen::Vector3d> offset;
    std::vector<Eigen::Quaterniond> turn;
    for (int r : rows) {
      if (r < 0 || r >= size()) throw std::invalid_argument("keep: row " + std::to_string(r) + " is not a body");
      states.push_back(states_[r]);
      offset.push_back(offset_[r]);
      turn.push_back(turn_[r]);
    }
    states_.swap(states), offset_.swap(offset), turn_.swap(turn);
    resize();
  }
  int size() const override { return int(states_.size()); }

  // Read every State now and convert it to the core's frame.
  void read() {
    // Interned once and never freed: no Py_DECREF at exit, after the interpreter is gone.
    static PyObject* const pos = PyUnicode_InternFromString("pos");
    static PyObject* const ori = PyUnicode_InternFromString("ori");
    static PyObject* const vel = PyUnicode_InternFromString("vel");
    static PyObject* const angVel = PyUnicode_InternFromString("angVel");
    for (int b = 0; b < size(); ++b) {
      PyObject* state = states_[b].ptr();
      origin_[b] = heldValue<Eigen::Vector3d>(state, pos);
      const Eigen::Quaterniond bodyToWorld = heldValue<Eigen::Quaterniond>(state, ori);
      const Eigen::Vector3d v = heldValue<Eigen::Vector3d>(state, vel);
      spin_[b] = heldValue<Eigen::Vector3d>(state, angVel);
      centroid_[b] = origin_[b] + bodyToWorld.normalized() * offset_[b];
      orientation_[b] = bodyToWorld * turn_[b];
      velocity_[b] = v + spin_[b].cross(centroid_[b] - origin_[b]);
    }
  }
  // The accessor: the states of the last read().
  Eigen::Vector3d centre(int b) const override { return centroid_[b]; }
  Eigen::Quaterniond orientation(int b) const override { return orientation_[b]; }
  Eigen::Vector3d velocity(int b) const override { return velocity_[b]; }
  Eigen::Vector3d angularVelocity(int b) const override { return spin_[b]; }
  const std::vector<Eigen::Vector3d>& centres() const { return centroid_; }
  const std::vector<Eigen::Quaterniond>& orientations() const { return orientation_; }
  const std::vector<Eigen::Vector3d>& velocities() const { return velocity_; }
  const std::vector<Eigen::Vector3d>& spins() const { return spin_; }

  // A torque about body b's centroid (at the last read) about its YADE origin.
  Eigen::Vector3d torqueAboutOrigin(int b, const Eigen::Vector3d& force, const Eigen::Vector3d& torque) const {
    return torque + (centroid_[b] - origin_[b]).cross(force);
  }
  // Centroid of each body relative to its origin, in the core's frame (n, 3).
  std::vector<Eigen::Vector3d> centroidOffsets() const {
    std::vector<Eigen::Vector3d> out(size());
    for (int b = 0; b < size(); ++b) out[b] = turn_[b].conjugate() * offset_[b];
    return out;
  }

 private:
  void resize() {
    const std::size_t n = states_.size();
    origin_.resize(n), centroid_.resize(n), velocity_.resize(n), spin_.resize(n), orientation_.resize(n);
  }
  std::vector<py::object> states_;
  std::vector<Eigen::Vector3d> offset_;
  std::vector<Eigen::Quaterniond> turn_;
  std::vector<Eigen::Vector3d> origin_, centroid_, velocity_, spin_;
  std::vector<Eigen::Quaterniond> orientation_;
};

// BlockEngine's step: impose the bodies' states on the system, compute the
// contact forces, return (rows, forces, torques about the origins) of the
// blocks with a load.
py::tuple exchange(BlockSystem& system, YadeBodies& bodies, double elapsed, long long step) {
  if (bodies.size() != system.size())
    throw std::invalid_argument("exchange: " + std::to_string(bodies.size()) + " YADE bodies for " +
                                std::to_string(system.size()) + " blocks (one per block)");
  bodies.read();
  system.imposeStates(bodies.centres(), bodies.orientations(), bodies.velocities(), bodies.spins(), step);
  system.computeContactForces(elapsed);  // with the GIL: Kokkos is shared between YADE's threads
  py::list rows, forces, torques;
  for (int b = 0; b < system.size(); ++b) {
    const Eigen::Vector3d& f = system.forces()[b];
    const Eigen::Vector3d t = bodies.torqueAboutOrigin(b, f, system.torques()[b]);
    if (f.isZero(0) && t.isZero(0)) continue;
    rows.append(b);
    forces.append(py::make_tuple(f[0], f[1], f[2]));
    torques.append(py::make_tuple(t[0], t[1], t[2]));
  }
  return py::make_tuple(rows, forces, torques);
}

}  // namespace

namespace rockscour::binding {

void bindYadeExchange(py::module_& m) {
  py::class_<YadeBodies, RigidBodyAccessor>(
      m, "YadeBodies",
      "YADE bodies and the core's frames: their states in the core's frame (centroid, principal axes) and "
      "their loads back about YADE's body origins. One per engine.")
      .def(py::init<>())
      .def("append", &YadeBodies::append, py::arg("state"), py::arg("offset"), py::arg("turn"),
           "A body: its YADE State, its centroid in its body frame [m] and the turn (w, x, y, z) from its body "
           "frame to the core's frame.")
      .def("keep", &YadeBodies::keep, py::arg("rows"), "Keep only these rows (ascending).")
      .def("read", &YadeBodies::read, "Read the States now.")
      .def("__len__", &YadeBodies::size)
      .def("centroid_offsets", [](const YadeBodies& b) { return toArray(b.centroidOffsets()); },
           "Centroid relative to the body origin in the core's frame (n, 3) [m].")
      .def("torques_about_origins",
           [](const YadeBodies& b, const std::vector<int>& rows, const Points& forces, const Points& torques) {
             const auto f = toPoints(forces, "forces"), t = toPoints(torques, "torques");
             if (f.size() != rows.size() || t.size() != rows.size())
               throw std::invalid_argument("torques_about_origins: one force and torque per row");
             std::vector<Eigen::Vector3d> out(rows.size());
             for (std::size_t i = 0; i < rows.size(); ++i) {
               if (rows[i] < 0 || rows[i] >= b.size())
                 throw std::invalid_argument("torques_about_origins: row " + std::to_string(rows[i]) + " is not a body");
               out[i] = b.torqueAboutOrigin(rows[i], f[i], t[i]);
             }
             return toArray(out);
           },
           py::arg("rows"), py::arg("forces"), py::arg("torques"),
           "Torques about the centroids (as of the last read) of bodies `rows` made torques about their YADE "
           "origins [N m].");
  m.def("exchange_body_loads", &exchange, py::arg("system"), py::arg("bodies"), py::arg("elapsed"), py::arg("step"),
        "For YADE: read the bodies' States (YadeBodies, one per block), impose them on the system, compute the "
        "contact forces (BlockSystem.compute_contact_forces(elapsed); step numbers YADE's step in messages) and "
        "return (rows, forces, torques) of the blocks with a load, torques about the body origins [N, N m].");
}

}  // namespace rockscour::binding
