// Bindings of pkg/dem: convex polyhedral blocks.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "pkg/dem/ContactGeometry.hpp"
#include "pkg/dem/ConvexBlock.hpp"
#include "pkg/dem/OverlapVolume.hpp"
#include "plugin/binding/arrays.hpp"
#include "plugin/binding/bindings.hpp"

namespace py = pybind11;
using rockscour::dem::ConvexBlock;

using rockscour::binding::Points;
using rockscour::binding::toArray;
using rockscour::binding::toPoints;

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
  m.def("block_overlap",
        [](const ConvexBlock& a, const ConvexBlock& b) {
          using namespace rockscour::dem;
          const PlaneSpan pa{a.normals().data(), a.distances().data(), int(a.normals().size())};
          const PlaneSpan pb{b.normals().data(), b.distances().data(), int(b.normals().size())};
          const ContactGeometry g = computeContactGeometry(pa, pb, nullptr);
          py::dict d;
          d["clearance"] = g.clearance;
          d["centre"] = g.point;
          d["normal"] = g.normal;
          d["volume"] = 0.0;
          d["centroid"] = Eigen::Vector3d(Eigen::Vector3d::Zero());
          d["depth"] = 0.0;
          if (g.clearance < 0) {
            ClipScratch scratch;
            const OverlapVolume v = overlapVolume(a.vertices().data(), int(a.vertices().size()), FaceList::of(a.faces()), pb, g.point, scratch);
            d["volume"] = v.volume;
            d["centroid"] = v.centroid;
            d["depth"] = v.volume > 0 ? chordThrough(pa, pb, v.centroid, g.normal) : 0.0;
          }
          return d;
        },
        py::arg("a"), py::arg("b"),
        "Contact geometry of two blocks in the frame they were defined in, as the block system computes it: "
        "LP clearance [m], analytic centre [m], normal (a to b), and the overlap volume [m^3], centroid [m] "
        "and depth [m] from clipping a's faces by b's planes.");
}

}  // namespace rockscour::binding
