// Bindings of pkg/dem's rock mass generator (RockMass.hpp, JointSet.hpp).
// The Python package's rockscour.rockmass builds these from user input.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "pkg/dem/ConvexBlock.hpp"
#include "pkg/dem/RockMass.hpp"
#include "plugin/binding/arrays.hpp"
#include "plugin/binding/bindings.hpp"

namespace py = pybind11;

namespace rockscour::binding {

using namespace rockscour::dem;

namespace {
// One value per face of block i: what `of` reads from the face.
template <class Of>
auto perFace(const RockMass& r, std::size_t i, Of of) {
  std::vector<decltype(of(r.blocks.at(i).faces.front()))> out;
  for (const CellFace& f : r.blocks.at(i).faces) out.push_back(of(f));
  return out;
}
}  // namespace

void bindRockMass(py::module_& m) {
  py::enum_<SpacingLaw>(m, "SpacingLaw", "How a joint set's spacings are drawn.")
      .value("fixed", SpacingLaw::Fixed)
      .value("exponential", SpacingLaw::Exponential)
      .value("log_normal", SpacingLaw::LogNormal);

  py::class_<JointSetSpec>(m, "JointSetSpec", "A joint set as the generator takes it (see rockscour.rockmass.JointSet).")
      .def(py::init<>())
      .def_readwrite("normal", &JointSetSpec::normal)
      .def_readwrite("spacing", &JointSetSpec::spacing)
      .def_readwrite("spacing_law", &JointSetSpec::spacingLaw)
      .def_readwrite("spacing_deviation", &JointSetSpec::spacingDeviation)
      .def_readwrite("origin", &JointSetSpec::origin)
      .def_readwrite("offset", &JointSetSpec::offset)
      .def_readwrite("fisher_kappa", &JointSetSpec::fisherKappa)
      .def_readwrite("radius", &JointSetSpec::radius)
      .def_readwrite("disc_spacing", &JointSetSpec::discSpacing)
      .def_readwrite("disc_sides", &JointSetSpec::discSides)
      .def_property(
          "friction_angle", [](const JointSetSpec& s) { return s.strength.frictionAngle; },
          [](JointSetSpec& s, double v) { s.strength.frictionAngle = v; })
      .def_property(
          "cohesion", [](const JointSetSpec& s) { return s.strength.cohesion; },
          [](JointSetSpec& s, double v) { s.strength.cohesion = v; })
      .def_property(
          "tensile_strength", [](const JointSetSpec& s) { return s.strength.tensileStrength; },
          [](JointSetSpec& s, double v) { s.strength.tensileStrength = v; })
      .def_readwrite("name", &JointSetSpec::name);

  py::class_<JointPlane>(m, "JointPlane", "One joint: plane normal . x = offset of set `set`, and its polygon.")
      .def(py::init([](int set, const Eigen::Vector3d& normal, double offset, const Points& polygon) {
             JointPlane p{normal, offset, set, {}};
             if (polygon.size()) p.polygon = toPoints(polygon, "polygon");
             return p;
           }),
           py::arg("set"), py::arg("normal"), py::arg("offset"), py::arg("polygon") = Points())
      .def_readonly("set", &JointPlane::set)
      .def_readonly("normal", &JointPlane::normal)
      .def_readonly("offset", &JointPlane::offset)
      .def_property_readonly("polygon", [](const JointPlane& p) { return toArray(p.polygon); });

  m.def("normal_from_dip", &normalFromDip, py::arg("dip"), py::arg("dip_direction"),
        "Upward unit normal of a plane of dip and dip direction [rad] (x east, y north, z up).");
  m.def("dip_of",
        [](const Eigen::Vector3d& n) {
          double dip = 0, direction = 0;
          dipOf(n, dip, direction);
          return std::make_pair(dip, direction);
        },
        py::arg("normal"), "(dip, dip direction) [rad] of a plane of this normal (either sign).");
  m.def("disc_polygon",
        [](const Eigen::Vector3d& centre, const Eigen::Vector3d& n, double radius, int sides) {
          return toArray(discPolygon(centre, n.normalized(), radius, sides));
        },
        py::arg("centre"), py::arg("normal"), py::arg("radius"), py::arg("sides"),
        "Regular polygon (sides, 3) of a disc joint, counter-clockwise about the normal.");
  m.def("joint_planes",
        [](const JointSetSpec& s, double lo, double hi, const Eigen::Vector3d& centre, double radius,
           std::uint64_t seed) { return jointPlanes(s, 0, lo, hi, centre, radius, seed); },
        py::arg("set"), py::arg("lo"), py::arg("hi"), py::arg("centre"), py::arg("radius"), py::arg("seed"),
        "The planes a joint set makes over [lo, hi] along its normal, for a region's bounding sphere.");

  py::class_<RockMassSpec>(m, "RockMassSpec", "Input of the generator (see rockscour.rockmass.RockMass).")
      .def(py::init<>())
      .def("add_region_piece",
           [](RockMassSpec& s, const Points& normals, const std::vector<double>& offsets) {
             s.region.push_back({toPoints(normals, "normals"), offsets});
           },
           py::arg("normals"), py::arg("offsets"), "A convex piece n . x <= d of the region.")
      .def("add_set", [](RockMassSpec& s, const JointSetSpec& j) { s.sets.push_back(j); })
      .def("add_joint", [](RockMassSpec& s, const JointPlane& j) { s.joints.push_back(j); })
      .def_readwrite("min_radius", &RockMassSpec::minRadius)
      .def_readwrite("max_aspect_ratio", &RockMassSpec::maxAspectRatio)
      .def_readwrite("max_blocks", &RockMassSpec::maxBlocks)
      .def_readwrite("seed", &RockMassSpec::seed)
      .def("estimate_block_count", &estimateBlockCount);

  py::class_<RockMass>(m, "RockMassBlocks", "Blocks made by generate_rock_mass: one convex cell per block.")
      .def("__len__", [](const RockMass& r) { return r.blocks.size(); })
      .def_readonly("cuts", &RockMass::cuts)
      .def_readonly("rejected_cuts", &RockMass::rejectedCuts)
      .def_readonly("planes", &RockMass::planes)
      .def("corners", [](const RockMass& r, std::size_t i) { return toArray(r.blocks.at(i).corners); })
      .def("loops", [](const RockMass& r, std::size_t i) { return perFace(r, i, [](const CellFace& f) { return f.loop; }); },
           "Corner indices of each face, counter-clockwise seen from outside.")
      .def("normals",
           [](const RockMass& r, std::size_t i) {
             return toArray(perFace(r, i, [](const CellFace& f) { return Eigen::Vector3d(f.normal); }));
           })
      .def("offsets", [](const RockMass& r, std::size_t i) { return perFace(r, i, [](const CellFace& f) { return f.offset; }); })
      .def("face_kinds", [](const RockMass& r, std::size_t i) { return perFace(r, i, [](const CellFace& f) { return f.tag.kind; }); },
           "Per face: the joint set index, -1 for the region's boundary, -2 for a fictitious face.")
      .def("face_planes", [](const RockMass& r, std::size_t i) { return perFace(r, i, [](const CellFace& f) { return f.tag.plane; }); },
           "Per face: the id of the plane that made it (-1 for the region's outer faces).")
      .def("volumes",
           [](const RockMass& r) {
             std::vector<double> v;
             v.reserve(r.blocks.size());
             for (const ConvexCell& c : r.blocks) v.push_back(c.volume());
             return v;
           })
      .def("centroids",
           [](const RockMass& r) {
             std::vector<Eigen::Vector3d> c;
             c.reserve(r.blocks.size());
             for (const ConvexCell& b : r.blocks) c.push_back(b.centroid());
             return toArray(c);
           })
      .def("inscribed_radius", [](const RockMass& r, std::size_t i) { return inscribedRadius(r.blocks.at(i)); })
      .def("block",
           [](const RockMass& r, std::size_t i) {
             const ConvexCell& c = r.blocks.at(i);
             std::vector<Eigen::Vector3d> n;
             std::vector<double> d;
             std::vector<std::vector<int>> loops;
             for (const CellFace& f : c.faces) {
               n.push_back(f.normal);
               d.push_back(f.offset);
               loops.push_back(f.loop);
             }
             return ConvexBlock::fromFaces(n, d, c.corners, loops);
           },
           "Block i as a ConvexBlock (its faces in the same order as face_kinds).");

  m.def("generate_rock_mass",
        [](const RockMassSpec& spec) {
          py::gil_scoped_release release;
          return generateRockMass(spec);
        },
        py::arg("spec"), "Cut the region into blocks (see rockscour.rockmass).");
}

}  // namespace rockscour::binding
