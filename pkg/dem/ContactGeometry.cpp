#include "pkg/dem/ContactGeometry.hpp"

#include <cmath>
#include <limits>

namespace rockscour::dem {

Eigen::Vector3d potentialGradient(PlaneSpan planes, const Eigen::Vector3d& x) {
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  for (int i = 0; i < planes.count; ++i)
    g += planes.normals[i] / (planes.offsets[i] - planes.normals[i].dot(x));
  return g;
}

double chordThrough(PlaneSpan a, PlaneSpan b, const Eigen::Vector3d& x, const Eigen::Vector3d& u) {
  double forward = std::numeric_limits<double>::infinity(), backward = forward;
  for (const PlaneSpan& set : {a, b})
    for (int i = 0; i < set.count; ++i) {
      const double along = set.normals[i].dot(u);
      const double room = set.offsets[i] - set.normals[i].dot(x);
      if (along > 0) forward = std::min(forward, room / along);
      else if (along < 0) backward = std::min(backward, room / -along);
    }
  return forward + backward;
}

namespace {
bool strictlyInside(PlaneSpan a, PlaneSpan b, const Eigen::Vector3d& x) {
  for (const PlaneSpan& set : {a, b})
    for (int i = 0; i < set.count; ++i)
      if (!(set.offsets[i] - set.normals[i].dot(x) > 0)) return false;
  return true;
}
}  // namespace

ContactGeometry computeContactGeometry(PlaneSpan a, PlaneSpan b, const std::array<int, 4>* warm,
                                       OverlapSolver solver, const Eigen::Vector3d* centreGuess, bool depthAtCentre) {
  const OverlapLpResult lp =
      solver == OverlapSolver::Glpk ? solveOverlapGlpk(a, b) : solveOverlapDedicated(a, b, warm);
  ContactGeometry g;
  g.clearance = lp.clearance;
  g.point = lp.point;
  g.basis = lp.basis;
  if (!(lp.clearance < 0)) return g;
  // An overlap thinner than round-off: the LP point need not be strictly
  // inside every plane, and the blocks are only touching.
  if (!strictlyInside(a, b, lp.point)) {
    g.clearance = 0;
    return g;
  }
  const bool guessInside = centreGuess && strictlyInside(a, b, *centreGuess);
  g.point = analyticCentre(a, b, guessInside ? *centreGuess : lp.point).point;
  // grad phi_A and -grad phi_B agree at the exact centre; their sum halves
  // what an unconverged Newton step leaves.
  const Eigen::Vector3d n = potentialGradient(a, g.point) - potentialGradient(b, g.point);
  g.normal = n.normalized();
  if (depthAtCentre) g.depth = chordThrough(a, b, g.point, g.normal);
  return g;
}

}  // namespace rockscour::dem
