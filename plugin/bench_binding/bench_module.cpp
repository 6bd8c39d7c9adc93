// rockscour._bench: timed benchmark drivers, kept out of the shipped _core.
// overlap_lp_batch runs and times many block-overlap programmes in C++ (no
// Python per pair) for tests/test_dem_contact_lp.py and
// bench/dem_contact_solvers.py. This module has its own copy of pkg/dem: its
// overlap_lp_fallback_count counts the solves made here.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>

#include "plugin/binding/overlap_arrays.hpp"

namespace py = pybind11;
using namespace rockscour::binding::overlap;
using rockscour::dem::AnalyticCentreResult;
using rockscour::dem::OverlapLpResult;

namespace {

// ---------------------------------------------------------------------------- batch

enum class Warm { cold, previous, own };

Warm toWarm(const std::string& name) {
  if (name == "cold") return Warm::cold;
  if (name == "previous") return Warm::previous;
  if (name == "own") return Warm::own;
  throw std::invalid_argument("warm must be 'cold', 'previous' or 'own', got '" + name + "'");
}

struct BatchPairs {
  Planes planes;
  std::vector<std::size_t> first;  // index of pair k's first plane (A's, then B's)
  std::vector<int> countA, countB;
  PlaneSpan a(std::size_t k) const { return planes.span(first[k], countA[k]); }
  PlaneSpan b(std::size_t k) const { return planes.span(first[k] + countA[k], countB[k]); }
  std::size_t size() const { return first.size(); }
};

BatchPairs toBatch(const Doubles& normals, const Doubles& offsets, const Ints& counts) {
  BatchPairs pairs;
  pairs.planes = toPlanes(normals, offsets, "normals", "offsets");
  if (counts.ndim() != 2 || counts.shape(1) != 2)
    throw std::invalid_argument("counts must be an integer array of shape (pairs, 2)");
  const auto c = counts.unchecked<2>();
  std::size_t next = 0;
  for (py::ssize_t k = 0; k < counts.shape(0); ++k) {
    if (c(k, 0) < 0 || c(k, 1) < 0)
      throw std::invalid_argument("counts: pair " + std::to_string(k) + " has a negative plane count");
    checkTotal(std::size_t(c(k, 0)), std::size_t(c(k, 1)), "counts: pair " + std::to_string(k));
    pairs.first.push_back(next);
    pairs.countA.push_back(int(c(k, 0)));
    pairs.countB.push_back(int(c(k, 1)));
    next += std::size_t(c(k, 0) + c(k, 1));
  }
  if (next != pairs.planes.normals.size())
    throw std::invalid_argument("counts: the pairs use " + std::to_string(next) + " planes but normals has " +
                                std::to_string(pairs.planes.normals.size()) + " rows");
  return pairs;
}

// One pass over all pairs with one solver; returns the elapsed time [ns].
double solvePass(const BatchPairs& pairs, Solver solver, Warm warm, const std::vector<OverlapLpResult>& own,
                 std::vector<OverlapLpResult>& out) {
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    try {
      if (solver == Solver::glpk) {
        out[k] = rockscour::dem::solveOverlapGlpk(pairs.a(k), pairs.b(k));
      } else {
        const std::array<int, 4>* basis = nullptr;
        if (warm == Warm::previous && k > 0) basis = &out[k - 1].basis;
        if (warm == Warm::own) basis = &own[k].basis;
        out[k] = rockscour::dem::solveOverlapDedicated(pairs.a(k), pairs.b(k), basis);
      }
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("pair " + std::to_string(k) + ": " + e.what());
    }
  }
  const auto t1 = std::chrono::steady_clock::now();
  return double(std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
}

py::dict batch(const Doubles& normals, const Doubles& offsets, const Ints& counts, const std::vector<std::string>& solvers,
               const std::string& warmName, int repeats, bool centres, double tolerance) {
  const BatchPairs pairs = toBatch(normals, offsets, counts);
  const Warm warm = toWarm(warmName);
  if (repeats < 1) throw std::invalid_argument("repeats must be >= 1");
  if (!(tolerance > 0)) throw std::invalid_argument("tolerance must be positive");
  const std::size_t n = pairs.size();
  py::dict result;
  result["pairs"] = n;
  result["warm"] = warmName;
  result["repeats"] = repeats;

  std::vector<OverlapLpResult> dedicated;  // kept for the analytic centres
  for (const std::string& name : solvers) {
    const Solver solver = toSolver(name);
    std::vector<OverlapLpResult> out(n), own;
    std::vector<double> nsPerPair;
    long fallbacks = 0;
    {
      py::gil_scoped_release release;
      if (solver == Solver::dedicated && warm == Warm::own) {  // untimed cold pass: each pair's own basis
        own.resize(n);
        solvePass(pairs, Solver::dedicated, Warm::cold, own, own);
      }
      for (int r = 0; r < repeats; ++r) {
        const long before = rockscour::dem::overlapLpFallbackCount();
        const double ns = solvePass(pairs, solver, warm, own, out);
        if (r == 0) fallbacks = rockscour::dem::overlapLpFallbackCount() - before;
        nsPerPair.push_back(n ? ns / double(n) : 0.0);
      }
    }
    py::array_t<double> clearance(n), objective(n), point({py::ssize_t(n), py::ssize_t(3)});
    py::array_t<std::int64_t> basis({py::ssize_t(n), py::ssize_t(4)}), iterations(n);
    auto c = clearance.mutable_unchecked<1>();
    auto o = objective.mutable_unchecked<1>();
    auto p = point.mutable_unchecked<2>();
    auto bs = basis.mutable_unchecked<2>();
    auto it = iterations.mutable_unchecked<1>();
    for (std::size_t k = 0; k < n; ++k) {
      c(k) = out[k].clearance;
      o(k) = objectiveAt(pairs.a(k), pairs.b(k), out[k].point);
      for (int j = 0; j < 3; ++j) p(k, j) = out[k].point[j];
      for (int j = 0; j < 4; ++j) bs(k, j) = out[k].basis[j];
      it(k) = out[k].iterations;
    }
    result[("clearance_" + name).c_str()] = clearance;
    result[("objective_" + name).c_str()] = objective;
    result[("point_" + name).c_str()] = point;
    result[("basis_" + name).c_str()] = basis;
    result[("iterations_" + name).c_str()] = iterations;
    result[("ns_per_pair_" + name).c_str()] = nsPerPair;
    result[("ns_" + name).c_str()] = *std::min_element(nsPerPair.begin(), nsPerPair.end());
    if (solver == Solver::dedicated) {
      result["fallbacks"] = fallbacks;
      dedicated = out;
    }
  }

  if (centres) {
    if (dedicated.empty()) throw std::invalid_argument("analytic_centre=True needs the 'dedicated' solver in solvers");
    // Centres of the overlapping pairs (clearance < 0), started at the LP point.
    std::vector<std::size_t> overlapping;
    for (std::size_t k = 0; k < n; ++k)
      if (dedicated[k].clearance < 0) overlapping.push_back(k);
    std::vector<AnalyticCentreResult> centre(n);
    std::vector<double> nsPerCentre;
    {
      py::gil_scoped_release release;
      for (int r = 0; r < repeats; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        for (std::size_t k : overlapping)
          centre[k] = rockscour::dem::analyticCentre(pairs.a(k), pairs.b(k), dedicated[k].point, tolerance);
        const auto t1 = std::chrono::steady_clock::now();
        const double ns = double(std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
        nsPerCentre.push_back(overlapping.empty() ? 0.0 : ns / double(overlapping.size()));
      }
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    py::array_t<double> point({py::ssize_t(n), py::ssize_t(3)});
    py::array_t<std::int64_t> iterations(n);
    py::array_t<bool> converged(n);
    auto p = point.mutable_unchecked<2>();
    auto it = iterations.mutable_unchecked<1>();
    auto cv = converged.mutable_unchecked<1>();
    for (std::size_t k = 0; k < n; ++k) {
      const bool have = dedicated[k].clearance < 0;
      for (int j = 0; j < 3; ++j) p(k, j) = have ? centre[k].point[j] : nan;
      it(k) = have ? centre[k].iterations : 0;
      cv(k) = have && centre[k].converged;
    }
    result["centre"] = point;
    result["centre_iterations"] = iterations;
    result["centre_converged"] = converged;
    result["centre_count"] = overlapping.size();
    result["ns_per_centre_runs"] = nsPerCentre;
    result["ns_per_centre"] = *std::min_element(nsPerCentre.begin(), nsPerCentre.end());
  }
  return result;
}

}  // namespace

PYBIND11_MODULE(_bench, m) {
  m.doc() = "rockscour benchmark drivers (timed loops in C++); not needed to run a simulation";
  m.def("overlap_lp_fallback_count", &rockscour::dem::overlapLpFallbackCount,
        "How often the dedicated solver gave up and returned GLPK's answer in this module (since import).");
  m.def("overlap_lp_batch", &batch, py::arg("normals"), py::arg("offsets"), py::arg("counts"),
        py::arg("solvers") = std::vector<std::string>{"dedicated", "glpk"}, py::arg("warm") = "cold",
        py::arg("repeats") = 1, py::arg("analytic_centre") = false, py::arg("tolerance") = 1e-10,
        "Many overlap programmes in one call, solved and timed in C++ (no Python per pair). "
        "normals (N, 3) unit outward normals, offsets (N,) [m]: the planes of all pairs stacked, pair k "
        "taking counts[k, 0] planes of its block A followed by counts[k, 1] planes of its block B "
        "(counts: (pairs, 2) integers; at most OVERLAP_LP_MAX_PLANES per pair). solvers: any of "
        "'dedicated', 'glpk'. warm (dedicated solver only; GLPK always builds a fresh problem): 'cold'; "
        "'previous': pair k starts from pair k-1's basis (pairs forming a trajectory of poses); 'own': "
        "from its own basis of an untimed cold pass (unchanged poses, the best case). repeats: timed passes "
        "over the whole batch (std::chrono::steady_clock). analytic_centre: also the analytic centre, "
        "from the dedicated solver's point, of every pair with clearance < 0 (tolerance as in "
        "analytic_centre). Returns a dict: pairs, warm, repeats; per solver NAME: clearance_NAME (pairs,) [m], "
        "objective_NAME (pairs,) [m] = max_i(a_i . x - b_i) at the returned point, point_NAME (pairs, 3) "
        "[m], basis_NAME (pairs, 4), iterations_NAME (pairs,) (simplex pivots; GLPK: its iteration count), "
        "ns_per_pair_NAME (one value per pass) and ns_NAME (the fastest pass) [ns per pair]; fallbacks: "
        "dedicated solves that returned GLPK's answer (first pass). With analytic_centre: centre (pairs, "
        "3) [m] (NaN where clearance >= 0), centre_iterations, centre_converged, centre_count, "
        "ns_per_centre_runs and ns_per_centre [ns per centre].");
}
