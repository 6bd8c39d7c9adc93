// One crossing per YADE step for BlockEngine: the body states read from YADE
// in, the contact loads on the bodies out. YADE's body frame (origin P,
// orientation Q) and the core's block frame (centroid, principal axes)
// differ by a fixed offset c and turn q0 per block: centroid = P + Q c,
// orientation = Q q0. Doing this here rather than in numpy keeps the fixed
// cost of a step small for scenes of a few blocks.
//
// The states are read from YADE's State objects: `pos`, `ori`, `vel`,
// `angVel` are Boost.Python objects of YADE's minieigen holding Eigen values
// (YADE is built with Real = double), which Boost.Python's converter registry
// (shared with YADE through libboost_python) hands over as C++ references.
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <boost/python/converter/from_python.hpp>
#include <boost/python/converter/registered.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "pkg/dem/BlockSystem.hpp"
#include "plugin/binding/bindings.hpp"

namespace py = pybind11;
using rockscour::dem::BlockSystem;

namespace {

using Rows = py::array_t<double, py::array::c_style | py::array::forcecast>;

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
    throw std::invalid_argument(std::string("exchange: State.") + PyUnicode_AsUTF8(name) +
                                " is not a YADE (double) minieigen value");
  }
  const T copy = *static_cast<const T*>(held);
  Py_DECREF(value);
  return copy;
}

py::tuple exchange(BlockSystem& system, const py::list& states, const Rows& offsets, const Rows& turns,
                   double elapsed, long long step) {
  const py::ssize_t n = py::ssize_t(system.size());
  if (py::ssize_t(py::len(states)) != n || offsets.shape(0) != n || turns.shape(0) != n || offsets.ndim() != 2 ||
      offsets.shape(1) != 3 || turns.ndim() != 2 || turns.shape(1) != 4)
    throw std::invalid_argument("exchange: states, offsets (n, 3) and turns (n, 4) must have one row per block");
  // Interned once and never freed: no Py_DECREF at exit, after the interpreter is gone.
  static PyObject* const pos = PyUnicode_InternFromString("pos");
  static PyObject* const ori = PyUnicode_InternFromString("ori");
  static PyObject* const vel = PyUnicode_InternFromString("vel");
  static PyObject* const angVel = PyUnicode_InternFromString("angVel");
  std::vector<Eigen::Vector3d> origin(n), centroid(n), velocity(n), angular(n);
  std::vector<Eigen::Quaterniond> orientation(n);
  for (py::ssize_t b = 0; b < n; ++b) {
    PyObject* state = PyList_GET_ITEM(states.ptr(), b);
    origin[b] = heldValue<Eigen::Vector3d>(state, pos);
    const Eigen::Quaterniond bodyToWorld = heldValue<Eigen::Quaterniond>(state, ori);
    const Eigen::Vector3d v = heldValue<Eigen::Vector3d>(state, vel);
    angular[b] = heldValue<Eigen::Vector3d>(state, angVel);
    const Eigen::Vector3d c(offsets.at(b, 0), offsets.at(b, 1), offsets.at(b, 2));
    const Eigen::Quaterniond q0(turns.at(b, 0), turns.at(b, 1), turns.at(b, 2), turns.at(b, 3));
    centroid[b] = origin[b] + bodyToWorld.normalized() * c;
    orientation[b] = bodyToWorld * q0;
    velocity[b] = v + angular[b].cross(centroid[b] - origin[b]);
  }
  system.imposeStates(centroid, orientation, velocity, angular, step);
  system.computeContactForces(elapsed);  // with the GIL: Kokkos is shared between YADE's threads
  // Loads on the bodies that have any, torques about YADE's body origin.
  py::list rows, forces, torques;
  for (py::ssize_t b = 0; b < n; ++b) {
    const Eigen::Vector3d& f = system.forces()[b];
    const Eigen::Vector3d t = system.torques()[b] + (centroid[b] - origin[b]).cross(f);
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
  m.def("exchange_body_loads", &exchange, py::arg("system"), py::arg("states"), py::arg("offsets"),
        py::arg("turns"), py::arg("elapsed"), py::arg("step"),
        "For an outside integrator whose body frames are not the blocks' principal frames (YADE): impose the "
        "states of the body origins, read from YADE State objects (pos, ori, vel, angVel), one per block, with each "
        "block's centroid `offsets` (n, 3) [m] and frame `turns` (n, 4) in its body frame; compute the contact "
        "forces (BlockSystem.compute_contact_forces(elapsed); step numbers the outside loop's step in error messages) and return (rows, forces, torques) of the "
        "blocks with a load, torques about the body origins [N, N m].");
}

}  // namespace rockscour::binding
