// Bindings of pkg/dem/OverlapLp: the block-overlap linear programme (GLPK and
// the dedicated solver) and the analytic centre. The timed batch driver lives
// in the benchmark module (plugin/bench_binding).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "plugin/binding/bindings.hpp"
#include "plugin/binding/overlap_arrays.hpp"

namespace py = pybind11;
using namespace rockscour::binding::overlap;
using rockscour::dem::AnalyticCentreResult;
using rockscour::dem::OverlapLpResult;

namespace rockscour::binding {

void bindContactLp(py::module_& m) {
  m.attr("OVERLAP_LP_MAX_PLANES") = kMaxOverlapPlanes;

  m.def(
      "overlap_lp",
      [](const Doubles& na, const Doubles& ba, const Doubles& nb, const Doubles& bb, const std::string& solverName,
         py::object warm) {
        const Solver solver = toSolver(solverName);
        const Planes a = toPlanes(na, ba, "normals_a", "offsets_a");
        const Planes b = toPlanes(nb, bb, "normals_b", "offsets_b");
        checkTotal(a.normals.size(), b.normals.size(), "normals_a and normals_b");
        std::array<int, 4> warmBasis{{-1, -1, -1, -1}};
        const bool haveWarm = !warm.is_none();
        if (haveWarm) {
          const auto list = warm.cast<std::vector<int>>();
          if (list.size() != 4) throw std::invalid_argument("warm must be 4 plane indices (or None)");
          std::copy(list.begin(), list.end(), warmBasis.begin());
        }
        OverlapLpResult r;
        {
          py::gil_scoped_release release;
          r = solver == Solver::glpk ? rockscour::dem::solveOverlapGlpk(a.span(), b.span())
                                     : rockscour::dem::solveOverlapDedicated(a.span(), b.span(),
                                                                             haveWarm ? &warmBasis : nullptr);
        }
        return py::make_tuple(r.clearance, vector3(r.point), basisTuple(r.basis));
      },
      py::arg("normals_a"), py::arg("offsets_a"), py::arg("normals_b"), py::arg("offsets_b"),
      py::arg("solver") = "dedicated", py::arg("warm") = py::none(),
      (std::string("Overlap of two convex blocks by the linear programme (Boon et al. 2012): minimise s "
                   "subject to a_i . x - b_i <= s for every plane of both blocks. ") +
       kPlanesDoc +
       " solver: 'dedicated' (vertex walk, falls back to GLPK when it gives up) or 'glpk' (reference, "
       "fresh problem per call). warm: the basis of a previous answer for this pair (4 plane indices, "
       "A's planes first, then B's; invalid ones are ignored), dedicated solver only. Returns "
       "(clearance s* [m], point x* (3,) [m], basis): s* < 0 overlap (-s* is the radius of the largest "
       "ball in A and B, x* its centre), 0 touching, > 0 apart; basis: the 4 planes active at the optimal "
       "vertex (-1 where fewer). x* need not be unique (face-face contacts). ValueError also when the "
       "programme is unbounded (the planes enclose no bounded region).")
          .c_str());

  m.def(
      "analytic_centre",
      [](const Doubles& na, const Doubles& ba, const Doubles& nb, const Doubles& bb, const Doubles& start,
         double tolerance, int maxIterations) {
        const Planes a = toPlanes(na, ba, "normals_a", "offsets_a");
        const Planes b = toPlanes(nb, bb, "normals_b", "offsets_b");
        checkTotal(a.normals.size(), b.normals.size(), "normals_a and normals_b");
        if (start.ndim() != 1 || start.shape(0) != 3) throw std::invalid_argument("start must be an array of shape (3,)");
        const Eigen::Vector3d x0(start.at(0), start.at(1), start.at(2));
        if (!x0.allFinite()) throw std::invalid_argument("start is not finite");
        if (!(tolerance > 0) || !std::isfinite(tolerance))
          throw std::invalid_argument("tolerance must be positive and finite");
        if (maxIterations < 0) throw std::invalid_argument("max_iterations must be >= 0");
        AnalyticCentreResult r;
        {
          py::gil_scoped_release release;
          r = rockscour::dem::analyticCentre(a.span(), b.span(), x0, tolerance, maxIterations);
        }
        return py::make_tuple(vector3(r.point), r.iterations, r.converged);
      },
      py::arg("normals_a"), py::arg("offsets_a"), py::arg("normals_b"), py::arg("offsets_b"), py::arg("start"),
      py::arg("tolerance") = 1e-10, py::arg("max_iterations") = 50,
      (std::string("Analytic centre of A and B: the minimiser of -sum log(b_i - a_i . x) over the planes of "
                   "both blocks (redundant planes count too), by damped Newton with a backtracking line "
                   "search. ") +
       kPlanesDoc +
       " start (3,) [m]: strictly inside both blocks (e.g. overlap_lp's point when its clearance < 0), "
       "else ValueError. tolerance: on half the squared Newton decrement (dimensionless: the predicted "
       "decrease of the barrier). Returns (point (3,) [m], Newton iterations, converged).")
          .c_str());

  m.def("overlap_lp_fallback_count", &rockscour::dem::overlapLpFallbackCount,
        "How often the dedicated solver gave up and returned GLPK's answer (all threads, since import).");
}

}  // namespace rockscour::binding
