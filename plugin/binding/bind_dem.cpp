// Bindings of pkg/dem: convex polyhedral blocks.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "pkg/dem/ConvexBlock.hpp"
#include "plugin/binding/bindings.hpp"

namespace py = pybind11;
using rockscour::dem::ConvexBlock;

namespace {

using Points = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::vector<Eigen::Vector3d> toPoints(const Points& a, const char* what) {
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw std::invalid_argument(std::string(what) + " must be an array of shape (n, 3)");
  std::vector<Eigen::Vector3d> out(a.shape(0));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) out[i] = {a.at(i, 0), a.at(i, 1), a.at(i, 2)};
  return out;
}

py::array_t<double> toArray(const std::vector<Eigen::Vector3d>& v) {
  py::array_t<double> out({py::ssize_t(v.size()), py::ssize_t(3)});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int a = 0; a < 3; ++a) w(i, a) = v[i][a];
  return out;
}

}  // namespace

namespace rockscour::binding {

void bindDem(py::module_& m) {
  py::class_<ConvexBlock>(m, "ConvexBlock",
                          "Convex polyhedral block: face planes n.x <= d, corners, faces and exact "
                          "mass properties (unit density).")
      .def_static("from_planes",
                  [](const Points& normals, const std::vector<double>& distances, bool drop) {
                    return ConvexBlock::fromPlanes(toPoints(normals, "normals"), distances, drop);
                  },
                  py::arg("normals"), py::arg("distances"), py::arg("drop_redundant") = false,
                  "Block from outward normals (m, 3) and distances (m,) [m] of its face planes.")
      .def_static("from_vertices",
                  [](const Points& vertices) { return ConvexBlock::fromVertices(toPoints(vertices, "vertices")); },
                  py::arg("vertices"), "Block as the convex hull of its corners (n, 3) [m].")
      .def_property_readonly("vertices", [](const ConvexBlock& b) { return toArray(b.vertices()); })
      .def_property_readonly("faces", &ConvexBlock::faces,
                             "Corner indices of each face, counter-clockwise seen from outside.")
      .def_property_readonly("normals", [](const ConvexBlock& b) { return toArray(b.normals()); })
      .def_property_readonly("distances", &ConvexBlock::distances)
      .def_property_readonly("distances_from_centroid", &ConvexBlock::distancesFromCentroid)
      .def_property_readonly("volume", &ConvexBlock::volume, "[m^3]")
      .def_property_readonly("centroid", &ConvexBlock::centroid, "[m]")
      .def_property_readonly("inertia", &ConvexBlock::inertia,
                             "Inertia tensor about the centroid for unit density [m^5].")
      .def_property_readonly("principal_moments", &ConvexBlock::principalMoments)
      .def_property_readonly("principal_axes", &ConvexBlock::principalAxes,
                             "Columns: principal axes (right-handed), matching principal_moments.");
}

}  // namespace rockscour::binding
