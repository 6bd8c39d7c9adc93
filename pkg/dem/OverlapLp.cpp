// The dedicated solver of the block-overlap programme and the analytic centre
// (the programme and the conventions are in OverlapLp.hpp; GLPK's reference
// solver is in OverlapLpGlpk.cpp).
//
// Dedicated solver: a primal vertex walk (the simplex method on the inequality
// form, equivalently the dual simplex on the 4-row standard-form dual).
// Unknowns y = (x, s); rows r_i = (a_i, -1), constraints r_i . y <= b_i.
//  * A vertex is 4 active constraints B with M_B (rows r_i, i in B)
//    non-singular; y = M_B^-1 b_B. Its multipliers lambda = -M_B^-T e_s, i.e.
//    lambda_j = -(M_B^-1)(3, j), satisfy sum lambda_j a_j = 0, sum lambda_j = 1;
//    the vertex is optimal when all lambda_j >= 0.
//  * Pivot: release a constraint j with lambda_j < 0 and move along
//    d = -M_B^-1 e_j (the other three stay active, s falls by |lambda_j| per
//    unit step) until the first constraint i becomes active (ratio test);
//    i replaces j and M_B^-1 is updated by a rank-one (Sherman-Morrison) step.
//  * First vertex ("crash"): from a start point x0 with s0 = max_i(a_i.x0 - b_i)
//    (feasible, one constraint active), move three times along the steepest
//    descent of s within the active set until a new constraint blocks; each
//    step adds one linearly independent row, so after four rows y is a vertex.
//    x0 is the previous vertex of a warm start, else the least-squares point
//    of all planes (sum a a^T) x = sum a b, a cheap guess near the blocks.
//  * Degeneracy (face-face contacts: many constraints active at the optimal
//    vertex, zero-length pivots): Dantzig's rule (most negative multiplier,
//    ties in the ratio test to the largest rate) while every pivot decreases s;
//    after the first zero-length pivot the solve switches for good to Bland's
//    rule (smallest plane index both for the released constraint and among
//    tied ratios), which cannot cycle. Before the switch s decreases strictly,
//    so no vertex repeats either. Ties are decided with a slack tolerance
//    1e-12 * max|b_i| (the size of the rounding errors of the slacks, so
//    relative to the block size and to the distance from the origin).
//  * Safety: a pivot cap (4 m + 40), a rank check of every fresh basis, and a
//    final check on a fresh factorisation (multipliers >= -1e-11, violation
//    <= 1e-9 max|b_i|). Any failure returns GLPK's answer and counts a fallback.
// All work arrays are on the stack (kMaxOverlapPlanes planes in total).
#include "pkg/dem/OverlapLp.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/Cholesky>
#include <Eigen/QR>

namespace rockscour::dem {

namespace {

std::atomic<long> fallbackCounter{0};

std::string planeName(int i, int countA) {
  return i < countA ? "plane " + std::to_string(i) + " of block A"
                    : "plane " + std::to_string(i - countA) + " of block B";
}

// The programme's rows on the stack: row_i = (a_i, -1), rhs_i = b_i.
struct StackProgramme {
  int m = 0;
  Eigen::Vector4d row[kMaxOverlapPlanes];
  double rhs[kMaxOverlapPlanes];
  double magnitude = 0;  // max |b_i| [m]: the size of the slacks' rounding errors
};

void checkCounts(PlaneSpan a, PlaneSpan b) {
  if (a.count < 0 || b.count < 0 || a.count + b.count > kMaxOverlapPlanes ||
      (a.count > 0 && (!a.normals || !a.offsets)) || (b.count > 0 && (!b.normals || !b.offsets)))
    validateOverlapPlanes(a, b);  // throws with the message
}

void load(PlaneSpan a, PlaneSpan b, StackProgramme& p) {
  checkCounts(a, b);
  p.m = a.count + b.count;
  double magnitude = 0, finiteness = 0;
  for (int i = 0; i < p.m; ++i) {
    const bool inA = i < a.count;
    const Eigen::Vector3d& n = inA ? a.normals[i] : b.normals[i - a.count];
    const double offset = inA ? a.offsets[i] : b.offsets[i - a.count];
    p.row[i] << n, -1.0;
    p.rhs[i] = offset;
    magnitude = std::max(magnitude, std::abs(offset));
    finiteness += n.sum() + offset;  // NaN/inf anywhere makes the sum non-finite
  }
  if (!std::isfinite(finiteness)) validateOverlapPlanes(a, b);  // names the plane (an overflow passes)
  p.magnitude = std::max(magnitude, std::numeric_limits<double>::min());
}

struct Tolerances {
  double slack;        // [m] two slacks / ratios closer than this are tied
  double feasibility;  // [m] largest constraint violation accepted at the end
  double multiplier;   // lambda_j >= -multiplier counts as non-negative
  explicit Tolerances(double magnitude)
      : slack(1e-12 * magnitude), feasibility(1e-9 * magnitude), multiplier(1e-11) {}
};

struct Vertex {
  std::array<int, 4> basis{{-1, -1, -1, -1}};
  Eigen::Matrix4d inverse;  // of M_B, rows row[basis[j]]
  Eigen::Vector4d y;        // (x, s)
};

// Fresh factorisation of M_B: inverse and y. False when M_B is (nearly) singular.
bool factorise(const StackProgramme& p, Vertex& v) {
  Eigen::Matrix4d rows;
  Eigen::Vector4d rhs;
  for (int j = 0; j < 4; ++j) {
    rows.row(j) = p.row[v.basis[j]].transpose();
    rhs[j] = p.rhs[v.basis[j]];
  }
  // Closed-form (cofactor) inverse: several times cheaper than a pivoted LU at
  // 4 x 4. Rows have norm sqrt(2), so |det| <= 4 (Hadamard); a determinant below
  // 1e-12 of that marks a (nearly) dependent basis. One refinement step for y
  // recovers the accuracy the cofactors lose on moderately ill-conditioned bases.
  double determinant = 0;
  bool invertible = false;
  rows.computeInverseAndDetWithCheck(v.inverse, determinant, invertible, 4e-12);
  if (!invertible) return false;
  v.y = v.inverse * rhs;
  v.y += v.inverse * (rhs - rows * v.y);
  return v.y.allFinite() && v.inverse.allFinite();
}

double maxViolation(const StackProgramme& p, const Eigen::Vector4d& y) {
  double worst = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < p.m; ++i) worst = std::max(worst, p.row[i].dot(y) - p.rhs[i]);
  return worst;
}

bool validIndices(const std::array<int, 4>& basis, int m) {
  for (int j = 0; j < 4; ++j) {
    if (basis[j] < 0 || basis[j] >= m) return false;
    for (int k = 0; k < j; ++k)
      if (basis[k] == basis[j]) return false;
  }
  return true;
}

// Least-squares point of a_i . x = b_i over all planes: near the blocks.
Eigen::Vector3d referencePoint(const StackProgramme& p) {
  Eigen::Matrix3d normalMatrix = Eigen::Matrix3d::Zero();
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (int i = 0; i < p.m; ++i) {
    const Eigen::Vector3d n = p.row[i].head<3>();
    normalMatrix.noalias() += n * n.transpose();
    moment += p.rhs[i] * n;
  }
  Eigen::LLT<Eigen::Matrix3d> llt(normalMatrix);
  if (llt.info() != Eigen::Success) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d x = llt.solve(moment);
  return x.allFinite() ? x : Eigen::Vector3d::Zero();
}

enum class Outcome { optimal, unbounded, failed };

// From x0 to a vertex: steepest descent of s within the active set, one new
// active (independent) row per step.
Outcome crash(const StackProgramme& p, const Tolerances& tol, const Eigen::Vector3d& x0, Vertex& v,
              int& iterations) {
  Eigen::Vector4d y;
  y << x0, 0.0;
  int first = 0;
  double highest = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < p.m; ++i) {
    const double value = p.row[i].head<3>().dot(x0) - p.rhs[i];
    if (value > highest) highest = value, first = i;
  }
  y[3] = highest;

  bool active[kMaxOverlapPlanes] = {};
  Eigen::Vector4d orthonormal[4];  // orthonormal basis of the active rows' span
  int count = 0;
  auto addRow = [&](int i) {
    Eigen::Vector4d q = p.row[i];
    for (int k = 0; k < count; ++k) q -= orthonormal[k].dot(q) * orthonormal[k];
    orthonormal[count] = q.normalized();
    v.basis[count++] = i;
    active[i] = true;
  };
  addRow(first);

  while (count < 4) {
    // Steepest descent of s in the null space of the active rows.
    Eigen::Vector4d d = -Eigen::Vector4d::UnitW();
    for (int k = 0; k < count; ++k) d -= orthonormal[k].dot(d) * orthonormal[k];
    if (d.norm() < 1e-12) {
      // s is already fixed by the active rows: any null-space direction (s
      // stays constant) reaches another constraint, because the blocks are closed.
      double best = -1;
      for (int e = 0; e < 3; ++e) {
        Eigen::Vector4d candidate = Eigen::Vector4d::Unit(e);
        for (int k = 0; k < count; ++k) candidate -= orthonormal[k].dot(candidate) * orthonormal[k];
        if (candidate.norm() > best) best = candidate.norm(), d = candidate;
      }
    }
    const double size = d.cwiseAbs().maxCoeff();
    const double minimumRate = 1e-9 * size;
    double step[kMaxOverlapPlanes];
    double shortest = std::numeric_limits<double>::infinity();
    for (int i = 0; i < p.m; ++i) {
      step[i] = -1;
      if (active[i]) continue;
      const double rate = p.row[i].dot(d);
      if (rate <= minimumRate) continue;
      step[i] = std::max(0.0, p.rhs[i] - p.row[i].dot(y)) / rate;
      shortest = std::min(shortest, step[i]);
    }
    if (!std::isfinite(shortest)) return Outcome::unbounded;
    // Among (nearly) tied blocking rows take the steepest: best conditioned basis.
    const double tie = tol.slack / size;
    int enter = -1;
    double steepest = 0;
    for (int i = 0; i < p.m; ++i) {
      if (step[i] < 0 || step[i] > shortest + tie) continue;
      const double rate = p.row[i].dot(d);
      if (rate > steepest) steepest = rate, enter = i;
    }
    y += shortest * d;
    addRow(enter);
    ++iterations;
  }
  return Outcome::optimal;
}

// The vertex walk from a feasible vertex with a valid inverse.
Outcome walk(const StackProgramme& p, const Tolerances& tol, Vertex& v, int& iterations, int cap, bool& bland) {
  bool inBasis[kMaxOverlapPlanes] = {};
  for (int j = 0; j < 4; ++j) inBasis[v.basis[j]] = true;
  double step[kMaxOverlapPlanes];
  double rate[kMaxOverlapPlanes];
  for (;;) {
    // Released constraint: Bland: smallest plane index; Dantzig: most negative multiplier.
    int release = -1;
    double releasedMultiplier = -tol.multiplier;
    for (int j = 0; j < 4; ++j) {
      const double multiplier = -v.inverse(3, j);
      if (multiplier >= -tol.multiplier) continue;
      if (bland ? (release < 0 || v.basis[j] < v.basis[release]) : multiplier < releasedMultiplier)
        release = j, releasedMultiplier = multiplier;
    }
    if (release < 0) return Outcome::optimal;
    if (iterations >= cap) return Outcome::failed;

    const Eigen::Vector4d d = -v.inverse.col(release);
    const double size = d.cwiseAbs().maxCoeff();
    const double minimumRate = 1e-9 * size;
    double shortest = std::numeric_limits<double>::infinity();
    for (int i = 0; i < p.m; ++i) {
      step[i] = -1;
      if (inBasis[i]) continue;
      rate[i] = p.row[i].dot(d);
      if (rate[i] <= minimumRate) continue;
      step[i] = std::max(0.0, p.rhs[i] - p.row[i].dot(v.y)) / rate[i];
      shortest = std::min(shortest, step[i]);
    }
    if (!std::isfinite(shortest)) return Outcome::unbounded;
    const double tie = tol.slack / size;
    int enter = -1;
    for (int i = 0; i < p.m; ++i) {
      if (step[i] < 0 || step[i] > shortest + tie) continue;
      if (bland) {  // smallest index among the tied
        enter = i;
        break;
      }
      if (enter < 0 || rate[i] > rate[enter]) enter = i;
    }
    if (shortest * size <= tol.slack) bland = true;  // a zero-length (degenerate) pivot

    v.y += shortest * d;
    // Row `release` of M_B becomes row[enter]: Sherman-Morrison on the inverse.
    const Eigen::Vector4d column = v.inverse.col(release);
    Eigen::Vector4d w = v.inverse.transpose() * p.row[enter];  // row[enter]^T M_B^-1
    const double pivot = w[release];                           // = -rate[enter], not small
    w[release] -= 1.0;
    v.inverse.noalias() -= (column / pivot) * w.transpose();
    inBasis[v.basis[release]] = false;
    inBasis[enter] = true;
    v.basis[release] = enter;
    ++iterations;
  }
}

bool multipliersNonNegative(const Vertex& v, const Tolerances& tol) {
  for (int j = 0; j < 4; ++j)
    if (-v.inverse(3, j) < -tol.multiplier) return false;
  return true;
}

[[noreturn]] void throwUnbounded() {
  throw std::invalid_argument("overlap LP is unbounded: the planes of the two blocks enclose no bounded region");
}

// The dedicated solve; false when it gave up (the caller falls back to GLPK).
bool solveDedicated(const StackProgramme& p, const std::array<int, 4>* warm, OverlapLpResult& out) {
  const Tolerances tol(p.magnitude);
  Vertex v;
  bool feasibleVertex = false, haveStart = false;
  Eigen::Vector3d start;
  if (warm && validIndices(*warm, p.m)) {
    v.basis = *warm;
    if (factorise(p, v)) {
      start = v.y.head<3>();
      haveStart = true;
      feasibleVertex = maxViolation(p, v.y) <= tol.slack;
    }
  }
  int iterations = 0;
  if (!feasibleVertex) {
    if (crash(p, tol, haveStart ? start : referencePoint(p), v, iterations) == Outcome::unbounded)
      throwUnbounded();
    if (!factorise(p, v)) return false;
  }
  const int cap = 4 * p.m + 40;
  bool bland = false;
  for (;;) {
    const Outcome outcome = walk(p, tol, v, iterations, cap, bland);
    if (outcome == Outcome::unbounded) throwUnbounded();
    if (outcome == Outcome::failed) return false;
    // Check on a fresh factorisation (the rank-one updates accumulate rounding).
    if (!factorise(p, v)) return false;
    if (multipliersNonNegative(v, tol)) break;
    if (iterations >= cap) return false;
  }
  if (maxViolation(p, v.y) > tol.feasibility) return false;

  out.point = v.y.head<3>();
  // The objective of the returned point itself (equal to s at the vertex up to rounding).
  double clearance = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < p.m; ++i) clearance = std::max(clearance, p.row[i].head<3>().dot(out.point) - p.rhs[i]);
  out.clearance = clearance;
  out.basis = v.basis;
  out.iterations = iterations;
  return true;
}

}  // namespace

void validateOverlapPlanes(PlaneSpan a, PlaneSpan b) {
  if (a.count < 0 || b.count < 0)
    throw std::invalid_argument("overlap LP: negative plane count (block A " + std::to_string(a.count) +
                                ", block B " + std::to_string(b.count) + ")");
  if (a.count + b.count > kMaxOverlapPlanes)
    throw std::invalid_argument("overlap LP: " + std::to_string(a.count) + " + " + std::to_string(b.count) +
                                " planes exceed the limit of " + std::to_string(kMaxOverlapPlanes) +
                                " planes in total (kMaxOverlapPlanes)");
  if ((a.count > 0 && (!a.normals || !a.offsets)) || (b.count > 0 && (!b.normals || !b.offsets)))
    throw std::invalid_argument("overlap LP: null plane data");
  for (int i = 0; i < a.count + b.count; ++i) {
    const bool inA = i < a.count;
    const Eigen::Vector3d& n = inA ? a.normals[i] : b.normals[i - a.count];
    const double offset = inA ? a.offsets[i] : b.offsets[i - a.count];
    if (!n.allFinite() || !std::isfinite(offset))
      throw std::invalid_argument("overlap LP: " + planeName(i, a.count) + " is not finite");
  }
}

long overlapLpFallbackCount() { return fallbackCounter.load(std::memory_order_relaxed); }

OverlapLpResult solveOverlapDedicated(PlaneSpan a, PlaneSpan b, const std::array<int, 4>* warm) {
  StackProgramme programme;
  load(a, b, programme);
  if (programme.m == 0) throwUnbounded();
  OverlapLpResult result;
  if (solveDedicated(programme, warm, result)) return result;
  fallbackCounter.fetch_add(1, std::memory_order_relaxed);
  return solveOverlapGlpk(a, b);
}

// ---------------------------------------------------------------------------
// Analytic centre: damped Newton on phi(x) = -sum log(b_i - a_i . x).
// gradient g = sum a_i / sigma_i, Hessian H = sum a_i a_i^T / sigma_i^2
// (sigma_i = b_i - a_i . x > 0). The Newton decrement lambda^2 = g^T H^-1 g is
// dimensionless and invariant under translation, rotation and scaling of the
// blocks, so the tolerance on lambda^2 / 2 (the predicted decrease of phi)
// needs no length scale. phi is self-concordant: once lambda < 1 the full step
// stays strictly inside (every plane gives up the fraction
// r_i = a_i . d / sigma_i <= lambda of its slack) and convergence is quadratic;
// the step that passes the test is still taken, so the returned point is one
// quadratic step further.
// Numerics: the slacks are updated by sigma_i *= 1 - t r_i rather than
// recomputed as b_i - a_i . x, and the line search compares
// phi(t) - phi(0) = -sum log1p(-t r_i): both free of the cancellation that
// makes b_i - a_i . x noisy for thin overlaps (slack << |b_i|).
// Far from the centre (a start near a face, e.g. the LP vertex of a thin
// face-face overlap) Newton only doubles the small slacks per step; there the
// accepted full step is extended by doubling t while the directional
// derivative sum r_i / (1 - t r_i) stays <= 0 (phi keeps decreasing, phi being
// convex along the ray), which costs no logarithm.
AnalyticCentreResult analyticCentre(PlaneSpan a, PlaneSpan b, const Eigen::Vector3d& start, double tolerance,
                                    int maxIterations) {
  StackProgramme p;
  load(a, b, p);
  if (!start.allFinite()) throw std::invalid_argument("analytic centre: the start point is not finite");
  if (!(tolerance > 0) || !std::isfinite(tolerance))
    throw std::invalid_argument("analytic centre: tolerance must be positive and finite");
  if (maxIterations < 0) throw std::invalid_argument("analytic centre: maxIterations must be >= 0");
  if (p.m == 0) throw std::invalid_argument("analytic centre: no planes");

  double sigma[kMaxOverlapPlanes];
  for (int i = 0; i < p.m; ++i) {
    sigma[i] = p.rhs[i] - p.row[i].head<3>().dot(start);
    if (!(sigma[i] > 0))
      throw std::invalid_argument("analytic centre: the start point is not strictly inside both blocks (" +
                                  planeName(i, a.count) + ": slack " + std::to_string(sigma[i]) + " m)");
  }

  AnalyticCentreResult result;
  result.point = start;
  // Newton's system H d = -g with H = G^T G, g = G^T 1, rows G_i = a_i / sigma_i.
  // When H is ill conditioned it is solved as the least-squares problem
  // min |G d + 1| by Householder QR: cond(G) = sqrt(cond(H)), which keeps thin
  // overlaps (slacks 1e-9 of the size next to slacks of the size) solvable.
  // Max-size matrices: on the stack.
  using Rows = Eigen::Matrix<double, Eigen::Dynamic, 3, 0, kMaxOverlapPlanes, 3>;
  using Column = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxOverlapPlanes, 1>;
  Rows scaledNormals(p.m, 3);
  Column ones = Column::Ones(p.m);
  Column fraction(p.m);  // r_i = a_i . d / sigma_i = (G d)_i
  for (int iteration = 0; iteration < maxIterations; ++iteration) {
    for (int i = 0; i < p.m; ++i) scaledNormals.row(i) = p.row[i].head<3>().transpose() / sigma[i];
    // Normal equations (3 x 3 Cholesky) while H is well conditioned (diagonal
    // of L within 1e-4: cond(H) about 1e8 at most, a Newton direction good to
    // ~1e-8, which Newton absorbs), QR for the rest. QR at every iteration
    // cost 10 % of a settled pile's step (measured, perf).
    const Eigen::Matrix3d hessian = scaledNormals.transpose() * scaledNormals;
    const Eigen::LLT<Eigen::Matrix3d> cholesky(hessian);
    const Eigen::Vector3d diagonal = cholesky.matrixL().toDenseMatrix().diagonal();
    Eigen::Vector3d newton;
    if (cholesky.info() == Eigen::Success && diagonal.minCoeff() > 1e-4 * diagonal.maxCoeff()) {
      newton = cholesky.solve(-(scaledNormals.transpose() * ones));
    } else {
      const Eigen::HouseholderQR<Rows> qr(scaledNormals);
      newton = qr.solve(-ones);
      if (!newton.allFinite() || qr.matrixQR().diagonal().cwiseAbs().minCoeff() <=
                                     1e-14 * qr.matrixQR().diagonal().cwiseAbs().maxCoeff())
        break;  // normals do not span: no centre
    }
    if (!newton.allFinite()) break;
    fraction.noalias() = scaledNormals * newton;
    const double decrement2 = fraction.squaredNorm();  // = -g . d at the least-squares solution
    const double largestFraction = std::max(0.0, fraction.maxCoeff());
    const double limit = largestFraction > 0 ? 1 / largestFraction : std::numeric_limits<double>::infinity();
    const bool converged = decrement2 / 2 < tolerance;
    double t = 1;
    if (!converged) {
      // Backtracking (Armijo) from the full step or 99 % of the way to the boundary.
      // phi(t) - phi(0) = -sum log(1 - u_i), u_i = t r_i, is bounded above without a
      // logarithm by sum u_i + u_i^2 / (2 (1 - max(u_i, 0))) (series of -log(1 - u));
      // the exact change (logarithms) is computed only when the bound is too coarse.
      t = std::min(1.0, 0.99 * limit);
      bool accepted = false;
      for (int halving = 0; halving < 60; ++halving) {
        const double wanted = -0.25 * t * decrement2;
        double bound = 0;
        for (int i = 0; i < p.m; ++i) {
          const double u = t * fraction[i];
          bound += u + u * u / (2 * (1 - std::max(u, 0.0)));
        }
        accepted = bound <= wanted;
        if (!accepted) {
          double change = 0;
          for (int i = 0; i < p.m; ++i) change -= std::log1p(-t * fraction[i]);
          accepted = change <= wanted;
        }
        if (accepted) break;
        t *= 0.5;
      }
      if (!accepted) break;  // no decrease left at this precision: not converged
      if (t == 1) {
        for (int doubling = 0; doubling < 60; ++doubling) {
          const double longer = std::min(2 * t, t + 0.5 * (limit - t));
          double slope = 0;  // d phi / dt at `longer`
          for (int i = 0; i < p.m; ++i) slope += fraction[i] / (1 - longer * fraction[i]);
          if (!(slope <= 0) || longer <= t) break;
          t = longer;
        }
      }
    } else if (!(largestFraction < 1)) {
      break;  // cannot happen for lambda < 1 unless rounding: keep the last point
    }
    result.point += t * newton;
    for (int i = 0; i < p.m; ++i) sigma[i] *= 1 - t * fraction[i];
    result.iterations = iteration + 1;
    if (converged) {
      result.converged = true;
      break;
    }
  }
  return result;
}

}  // namespace rockscour::dem
