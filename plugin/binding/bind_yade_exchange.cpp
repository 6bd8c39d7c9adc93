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
  struct Body {
    py::object state;
    Eigen::Vector3d offset;
    Eigen::Quaterniond turn;
    bool oriented = true;
    // the last read, in the core's frame
    Eigen::Vector3d origin = Eigen::Vector3d::Zero(), centroid = Eigen::Vector3d::Zero();
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero(), spin = Eigen::Vector3d::Zero();
    Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  };

  // A body: its State, the centroid c in its body frame [m] and the turn q0
  // (w, x, y, z) from its body frame to the core's frame. `oriented` false:
  // a sphere, whose orientation the core takes as the identity (a spinning
  // sphere covers the same cells). Its state is read now.
  void append(py::object state, const Eigen::Vector3d& offset, const Eigen::Vector4d& turn, bool oriented) {
    Body body{std::move(state), offset, Eigen::Quaterniond(turn[0], turn[1], turn[2], turn[3]), oriented};
    readInto(body);
    bodies_.push_back(std::move(body));
  }
  // Keep only `rows` (ascending), in that order.
  void keep(const std::vector<int>& rows) {
    std::vector<Body> kept;
    for (int r : rows) {
      if (r < 0 || r >= size()) throw std::invalid_argument("keep: row " + std::to_string(r) + " is not a body");
      kept.push_back(bodies_[r]);
    }
    bodies_.swap(kept);
  }
  int size() const override { return int(bodies_.size()); }
  // True while every body still has the State object it was added with.
  bool holds(const py::sequence& states) const {
    if (py::len(states) != bodies_.size()) return false;
    for (std::size_t b = 0; b < bodies_.size(); ++b)
      if (py::object(states[b]).ptr() != bodies_[b].state.ptr()) return false;
    return true;
  }

  // Read every State now and convert it to the core's frame.
  void read() {
    for (Body& b : bodies_) readInto(b);
  }
  // The accessor: the states of the last read.
  Eigen::Vector3d centre(int b) const override { return bodies_[b].centroid; }
  Eigen::Quaterniond orientation(int b) const override { return bodies_[b].orientation; }
  Eigen::Vector3d velocity(int b) const override { return bodies_[b].velocity; }
  Eigen::Vector3d angularVelocity(int b) const override { return bodies_[b].spin; }
  template <class T>
  std::vector<T> each(T Body::*field) const {
    std::vector<T> out;
    out.reserve(bodies_.size());
    for (const Body& b : bodies_) out.push_back(b.*field);
    return out;
  }

  // A torque about body b's centroid (at the last read) about its YADE origin.
  Eigen::Vector3d torqueAboutOrigin(int b, const Eigen::Vector3d& force, const Eigen::Vector3d& torque) const {
    return torque + (bodies_[b].centroid - bodies_[b].origin).cross(force);
  }
  // Centroid of each body relative to its origin, in the core's frame (n, 3).
  std::vector<Eigen::Vector3d> centroidOffsets() const {
    std::vector<Eigen::Vector3d> out;
    for (const Body& b : bodies_) out.push_back(b.turn.conjugate() * b.offset);
    return out;
  }


 private:
  static void readInto(Body& b) {
    // Interned once and never freed: no Py_DECREF at exit, after the interpreter is gone.
    static PyObject* const pos = PyUnicode_InternFromString("pos");
    static PyObject* const ori = PyUnicode_InternFromString("ori");
    static PyObject* const vel = PyUnicode_InternFromString("vel");
    static PyObject* const angVel = PyUnicode_InternFromString("angVel");
    PyObject* state = b.state.ptr();
    b.origin = heldValue<Eigen::Vector3d>(state, pos);
    const Eigen::Quaterniond bodyToWorld = heldValue<Eigen::Quaterniond>(state, ori);
    const Eigen::Vector3d v = heldValue<Eigen::Vector3d>(state, vel);
    b.spin = heldValue<Eigen::Vector3d>(state, angVel);
    b.centroid = b.origin + bodyToWorld.normalized() * b.offset;
    b.orientation = b.oriented ? bodyToWorld * b.turn : Eigen::Quaterniond::Identity();
    b.velocity = v + b.spin.cross(b.centroid - b.origin);
  }
  std::vector<Body> bodies_;
};

// BlockEngine's step: impose the bodies' states on the system, compute the
// contact forces, return (rows, forces, torques about the origins) of the
// blocks with a load.
py::tuple exchange(BlockSystem& system, YadeBodies& bodies, double elapsed, long long step) {
  if (bodies.size() != system.size())
    throw std::invalid_argument("exchange: " + std::to_string(bodies.size()) + " YADE bodies for " +
                                std::to_string(system.size()) + " blocks (one per block)");
  bodies.read();
  using Body = YadeBodies::Body;
  system.imposeStates(bodies.each(&Body::centroid), bodies.each(&Body::orientation), bodies.each(&Body::velocity),
                      bodies.each(&Body::spin), step);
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
           py::arg("oriented") = true,
           "A body: its YADE State, its centroid in its body frame [m] and the turn (w, x, y, z) from its body "
           "frame to the core's frame; oriented=False: a sphere (orientation taken as the identity). Read now.")
      .def("holds", &YadeBodies::holds, py::arg("states"),
           "True while the bodies' States are these objects, in this order.")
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
