#pragma once
// Geometry of one contact between two posed convex blocks:
//   1. overlap test: the linear programme of OverlapLp (clearance < 0);
//   2. contact point: the analytic centre x_c of the overlap A ∩ B;
//   3. normal: gradient of the blocks' potential phi_X(x) = -sum log(b_i - a_i.x)
//      over the planes of block X. At the analytic centre grad phi_A = -grad phi_B
//      exactly, so the normal is the same seen from either block; it is the face
//      normal for face-face and vertex-face contacts and parallel to e_A x e_B
//      for edge-edge contacts, since only the planes next to x_c weigh in;
//   4. depth: the chord of A ∩ B through x_c along the normal (unless the
//      caller measures it elsewhere: the block system takes the overlap's centroid).
#include <array>

#include <Eigen/Core>

#include "pkg/dem/OverlapLp.hpp"

namespace rockscour::dem {

enum class OverlapSolver { Dedicated, Glpk };

struct ContactGeometry {
  double clearance = 0;                              // LP optimum s* [m], < 0: overlap
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   // analytic centre (LP point if apart) [m]
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // unit, from A to B (zero if apart)
  double depth = 0;                                  // [m]; 0 if apart or not asked for
  std::array<int, 4> basis{{-1, -1, -1, -1}};        // LP basis, the warm start of the next step
};

// warm: the last step's LP basis; centreGuess: the last step's analytic centre
// (moved with the blocks). The centre is unique, so a guess changes only the
// Newton iterations it takes (one or two from a guess instead of ~6 from the
// LP vertex); a guess no longer strictly inside both blocks is ignored.
// depthAtCentre = false skips step 4 (a chord costs as much as the normal).
ContactGeometry computeContactGeometry(PlaneSpan a, PlaneSpan b, const std::array<int, 4>* warm,
                                       OverlapSolver solver = OverlapSolver::Dedicated,
                                       const Eigen::Vector3d* centreGuess = nullptr, bool depthAtCentre = true);

// Length of the chord of {a_i.x <= b_i} (both sets) through x along unit u [m].
double chordThrough(PlaneSpan a, PlaneSpan b, const Eigen::Vector3d& x, const Eigen::Vector3d& u);

// sum_i a_i / (b_i - a_i.x): the gradient of one block's potential at x.
Eigen::Vector3d potentialGradient(PlaneSpan planes, const Eigen::Vector3d& x);

}  // namespace rockscour::dem
