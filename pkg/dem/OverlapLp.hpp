#pragma once
// Overlap of two convex blocks as a linear programme (Boon et al. 2012).
//
// Both blocks are half-space sets a_i . x <= b_i with unit outward normals
// a_i, in the world frame. The programme over (x, s), 4 unknowns,
//
//     minimise s   subject to   a_i . x - b_i <= s   for every plane of A and B,
//
// is always feasible and, for closed blocks, bounded. Its optimum s* is the
// signed "clearance": s* < 0 when the interiors overlap (-s* is then the
// radius of the largest ball inside A ∩ B and x* its centre), s* = 0 when the
// blocks just touch, s* > 0 when they are apart.
//
// Two solvers of the same programme: GLPK (reference) and a dedicated dense
// solver for this small LP (the default in the contact loop only because it
// agrees with GLPK on >= 1e4 random pairs, tests/test_dem_contact_lp.py).
// Afterwards the contact point is the analytic centre of A ∩ B, the minimiser
// of the barrier phi(x) = -sum_i log(b_i - a_i . x) over the planes of both.
#include <array>

#include <Eigen/Core>

namespace rockscour::dem {

// A view of one block's planes (not owning). normals[i] is unit length.
struct PlaneSpan {
  const Eigen::Vector3d* normals = nullptr;
  const double* offsets = nullptr;  // b_i [m]
  int count = 0;
};

// Most planes of both blocks together that the solvers accept (the dedicated
// solver and the analytic centre work on stack buffers of this size).
constexpr int kMaxOverlapPlanes = 128;

// Throws std::invalid_argument (naming block A/B, the plane and the limit)
// for a negative count, a null pointer, more than kMaxOverlapPlanes planes in
// total or a non-finite normal/offset. Called by all the functions below.
void validateOverlapPlanes(PlaneSpan a, PlaneSpan b);

struct OverlapLpResult {
  double clearance = 0;                               // s* [m]
  Eigen::Vector3d point = Eigen::Vector3d::Zero();    // x* [m]
  // Indices of the (up to 4) constraints defining the optimal vertex: planes of
  // A are 0..a.count-1, planes of B follow. -1 where fewer. Used as warm start.
  std::array<int, 4> basis{{-1, -1, -1, -1}};
  int iterations = 0;
};

// GLPK's simplex on the programme above (fresh problem per call).
OverlapLpResult solveOverlapGlpk(PlaneSpan a, PlaneSpan b);

// The dedicated solver. `warm` is the basis of the previous step's solution
// for this pair (or nullptr); the answer does not depend on it, only the speed.
// The optimal clearance is unique, the optimal point need not be (face-face
// contacts have a segment or polygon of optimal points): then either solver may
// return any of them.
OverlapLpResult solveOverlapDedicated(PlaneSpan a, PlaneSpan b, const std::array<int, 4>* warm = nullptr);

// How often solveOverlapDedicated gave up (pivot cap, singular basis or failed
// final check) and returned GLPK's answer instead; all threads, since start.
long overlapLpFallbackCount();

struct AnalyticCentreResult {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // [m]
  int iterations = 0;
  bool converged = false;
};

// Analytic centre of {x : a_i . x < b_i for the planes of A and B} by damped
// Newton from `start`, which must be strictly inside both (the LP point when
// clearance < 0), else std::invalid_argument. Converged when half the squared
// Newton decrement (dimensionless: the predicted decrease of phi) is below
// `tolerance`, or is bound to be after the next full step (self-concordance);
// that last Newton step is still taken. Not converged when the
// budget runs out or no decrease is possible (e.g. an empty interior).
AnalyticCentreResult analyticCentre(PlaneSpan a, PlaneSpan b, const Eigen::Vector3d& start,
                                    double tolerance = 1e-10, int maxIterations = 50);

}  // namespace rockscour::dem
