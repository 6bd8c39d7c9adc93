#pragma once
// The overlap programme's plane arrays from numpy: shared by the bindings
// (plugin/binding/bind_contact.cpp) and the benchmark module
// (plugin/bench_binding), which both check their input the same way.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pkg/dem/OverlapLp.hpp"

namespace rockscour::binding::overlap {

namespace py = pybind11;
using rockscour::dem::kMaxOverlapPlanes;
using rockscour::dem::PlaneSpan;

using Doubles = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Ints = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

// Unit normals are part of the programme's meaning (s is a distance): checked here.
inline constexpr double kUnitTolerance = 1e-6;

struct Planes {
  std::vector<Eigen::Vector3d> normals;
  std::vector<double> offsets;
  PlaneSpan span(std::size_t first = 0, int count = -1) const {
    PlaneSpan s;
    s.count = count < 0 ? int(normals.size()) : count;
    s.normals = normals.data() + first;
    s.offsets = offsets.data() + first;
    return s;
  }
};

inline Planes toPlanes(const Doubles& normals, const Doubles& offsets, const std::string& normalsName,
                const std::string& offsetsName) {
  if (normals.ndim() != 2 || normals.shape(1) != 3)
    throw std::invalid_argument(normalsName + " must be an array of shape (n, 3)");
  if (offsets.ndim() != 1 || offsets.shape(0) != normals.shape(0))
    throw std::invalid_argument(offsetsName + " must be an array of shape (" + std::to_string(normals.shape(0)) +
                                ",) matching " + normalsName);
  const auto n = normals.unchecked<2>();
  const auto b = offsets.unchecked<1>();
  Planes out;
  out.normals.resize(normals.shape(0));
  out.offsets.resize(normals.shape(0));
  for (py::ssize_t i = 0; i < normals.shape(0); ++i) {
    out.normals[i] = {n(i, 0), n(i, 1), n(i, 2)};
    out.offsets[i] = b(i);
    if (!out.normals[i].allFinite())
      throw std::invalid_argument(normalsName + ": row " + std::to_string(i) + " is not finite");
    if (!std::isfinite(b(i))) throw std::invalid_argument(offsetsName + ": entry " + std::to_string(i) + " is not finite");
    const double length = out.normals[i].norm();
    if (std::abs(length - 1) > kUnitTolerance)
      throw std::invalid_argument(normalsName + ": row " + std::to_string(i) + " has length " +
                                  std::to_string(length) + ", unit normals expected");
  }
  return out;
}

inline void checkTotal(std::size_t countA, std::size_t countB, const std::string& what) {
  if (countA + countB > std::size_t(kMaxOverlapPlanes))
    throw std::invalid_argument(what + ": " + std::to_string(countA) + " + " + std::to_string(countB) +
                                " planes exceed the limit of " + std::to_string(kMaxOverlapPlanes) +
                                " planes in total (OVERLAP_LP_MAX_PLANES)");
}

enum class Solver { dedicated, glpk };

inline Solver toSolver(const std::string& name) {
  if (name == "dedicated") return Solver::dedicated;
  if (name == "glpk") return Solver::glpk;
  throw std::invalid_argument("solver must be 'dedicated' or 'glpk', got '" + name + "'");
}

inline py::array_t<double> vector3(const Eigen::Vector3d& v) {
  py::array_t<double> out(3);
  auto w = out.mutable_unchecked<1>();
  for (int k = 0; k < 3; ++k) w(k) = v[k];
  return out;
}

inline py::tuple basisTuple(const std::array<int, 4>& basis) {
  return py::make_tuple(basis[0], basis[1], basis[2], basis[3]);
}

// max_i (a_i . x - b_i): the programme's objective at x.
inline double objectiveAt(PlaneSpan a, PlaneSpan b, const Eigen::Vector3d& x) {
  double worst = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < a.count; ++i) worst = std::max(worst, a.normals[i].dot(x) - a.offsets[i]);
  for (int i = 0; i < b.count; ++i) worst = std::max(worst, b.normals[i].dot(x) - b.offsets[i]);
  return worst;
}

inline const char* const kPlanesDoc =
    "normals_a (n, 3), offsets_a (n,): block A as half-spaces a_i . x <= b_i, unit outward normals "
    "(|a_i| = 1 within 1e-6), offsets [m], world frame; normals_b, offsets_b: block B likewise. At most "
    "OVERLAP_LP_MAX_PLANES planes in total. ValueError names the parameter for a wrong shape, a "
    "non-finite entry, a non-unit normal or too many planes.";

}  // namespace rockscour::binding::overlap
