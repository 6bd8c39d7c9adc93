#include "pkg/dem/BlockSystem.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <sstream>
#include <type_traits>

#include <Kokkos_Core.hpp>

#include "pkg/dem/OverlapVolume.hpp"

namespace rockscour::dem {

namespace {

using HostPolicy = Kokkos::RangePolicy<Kokkos::DefaultHostExecutionSpace>;
// Pairs cost from a box test (apart) to two LPs and a clipping (touching), and
// touching pairs cluster in the pair order: equal static halves left one of
// two threads idle for a third of the loop (1.37x on a 10^4 pile).
using BalancedPolicy = Kokkos::RangePolicy<Kokkos::DefaultHostExecutionSpace, Kokkos::Schedule<Kokkos::Dynamic>>;
constexpr int kPairChunk = 32;

// Smallest index in [0, count) where `fails` holds, or count: a serial pass
// that raises at its first failure gives the same message after this.
// Kokkos 3's OpenMP backend runs a parallel_for serially in a thread other
// than the one that initialised it (a Python thread stepping the system with
// the GIL released) but refuses a parallel_reduce there.
bool kokkosRunsInParallelHere() {
#if defined(KOKKOS_ENABLE_OPENMP)
  if constexpr (std::is_same_v<Kokkos::DefaultHostExecutionSpace, Kokkos::OpenMP>) return !Kokkos::OpenMP::in_parallel();
#endif
  return true;
}

template <class Predicate>
std::size_t firstWhere(std::size_t count, const Predicate& fails) {
  if (!kokkosRunsInParallelHere()) {
    for (std::size_t i = 0; i < count; ++i)
      if (fails(i)) return i;
    return count;
  }
  std::size_t first = count;  // Kokkos::Min starts each thread from the largest size_t
  Kokkos::parallel_reduce(
      "rockscour::dem::first_failure", HostPolicy(0, count),
      [&](std::size_t i, std::size_t& lowest) {
        if (i < lowest && fails(i)) lowest = i;
      },
      Kokkos::Min<std::size_t>(first));
  return std::min(first, count);
}

// One thread's buffers for the pair being computed (pair frame).
struct PairScratch {
  std::vector<double> offsetsA, offsetsB;  // plane offsets of A and B
  ClipScratch clip;
};

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

// Cundall local damping: each component loses alpha |F_k| against the
// direction of motion, so damping acts only on accelerating motion.
Eigen::Vector3d cundallDamped(const Eigen::Vector3d& f, const Eigen::Vector3d& v, double alpha) {
  if (alpha == 0) return f;
  Eigen::Vector3d out;
  for (int k = 0; k < 3; ++k) {
    const double sign = v[k] > 0 ? 1.0 : (v[k] < 0 ? -1.0 : 0.0);
    out[k] = f[k] - alpha * std::abs(f[k]) * sign;
  }
  return out;
}

// Body-frame Euler equations: d(omega)/dt = I^-1 (tau - omega x I omega).
Eigen::Vector3d angularAcceleration(const Eigen::Vector3d& omega, const Eigen::Vector3d& torque,
                                    const Eigen::Vector3d& inertia) {
  return (torque - omega.cross(inertia.cwiseProduct(omega))).cwiseQuotient(inertia);
}

// Exact rotation by the rotation vector theta (body frame): q <- q (x) exp(theta/2).
Eigen::Quaterniond rotatedInBody(const Eigen::Quaterniond& q, const Eigen::Vector3d& theta) {
  const double angle = theta.norm();
  if (angle == 0) return q;
  const Eigen::Quaterniond dq(Eigen::AngleAxisd(angle, theta / angle));
  return (q * dq).normalized();
}

}  // namespace

BlockSystem::BlockSystem(BlockSystemSettings settings)
    : settings_(settings), collider_({std::max(0.0, settings.verletMargin), 0.0}) {
  setDamping(settings.damping);
  setGravity(settings.gravity);
  kBlockSystemParameters.check("verlet_margin", settings.verletMargin, Spelling::Python);
  autoMargin_ = settings.verletMargin < 0;
  if (settings.timeStep < 0 || !std::isfinite(settings.timeStep))
    throw std::invalid_argument("time_step must be finite and > 0 [s]");
}

int BlockSystem::addShape(const ConvexBlock& block, std::vector<FaceTag> faceTags) {
  BlockShape shape = BlockShape::fromBlock(block);
  if (!faceTags.empty()) {
    if (faceTags.size() != shape.normals.size())
      throw std::invalid_argument("face tags: " + std::to_string(faceTags.size()) + " given for a block of " +
                                  std::to_string(shape.normals.size()) + " faces");
    for (const FaceTag& t : faceTags)
      if (t.kind < FaceTag::kFictitiousFace || t.plane < -1)
        throw std::invalid_argument("face tags: kind " + std::to_string(t.kind) + ", plane " + std::to_string(t.plane) +
                                    " (kinds are a joint set >= 0, -1 region, -2 fictitious; planes >= -1)");
    shape.faceTags = std::move(faceTags);
    faceTagged_ = true;
  }
  shapes_.push_back(std::move(shape));
  return int(shapes_.size()) - 1;
}

void BlockSystem::setJointStrengths(std::vector<JointStrength> sets, const JointStrength& intact) {
  auto check = [](const JointStrength& s, const std::string& where) {
    if (!(s.frictionAngle >= 0 && s.frictionAngle < 1.5707963267948966))
      throw std::invalid_argument(where + ": friction_angle = " + std::to_string(s.frictionAngle) +
                                  " rad must be in [0, pi/2)");
    if (!(std::isfinite(s.cohesion) && s.cohesion >= 0))
      throw std::invalid_argument(where + ": cohesion must be finite and >= 0 Pa");
    if (!(std::isfinite(s.tensileStrength) && s.tensileStrength >= 0))
      throw std::invalid_argument(where + ": tensile_strength must be finite and >= 0 Pa");
  };
  for (std::size_t k = 0; k < sets.size(); ++k) check(sets[k], "joint set " + std::to_string(k));
  check(intact, "intact rock");
  setStrengths_ = std::move(sets);
  intactStrength_ = intact;
}

const JointStrength* BlockSystem::sharedPlaneStrength(int a, int b, const Eigen::Vector3d& normal) const {
  const BlockShape& sa = shapes_[shapeIndex_[a]];
  const BlockShape& sb = shapes_[shapeIndex_[b]];
  if (sa.faceTags.empty() || sb.faceTags.empty()) return nullptr;
  // The faces most nearly facing each other across the contact plane.
  auto facing = [&](int block, int count, const Eigen::Vector3d& n) {
    int best = 0;
    double most = -2;
    for (int i = 0; i < count; ++i) {
      const double c = worldNormals_[planeStart_[block] + i].dot(n);
      if (c > most) {
        most = c;
        best = i;
      }
    }
    return most > 0.95 ? best : -1;  // within 18 degrees
  };
  const int fa = facing(a, int(sa.normals.size()), normal), fb = facing(b, int(sb.normals.size()), -normal);
  if (fa < 0 || fb < 0) return nullptr;
  const FaceTag& ta = sa.faceTags[fa];
  const FaceTag& tb = sb.faceTags[fb];
  if (ta.plane < 0 || ta.plane != tb.plane || ta.kind != tb.kind) return nullptr;
  if (ta.kind == FaceTag::kFictitiousFace) return &intactStrength_;
  if (ta.kind >= 0 && ta.kind < int(setStrengths_.size())) return &setStrengths_[ta.kind];
  return nullptr;
}

int BlockSystem::addMaterial(const BlockMaterial& material) {
  material.validate("material " + std::to_string(materials_.size()));
  materials_.push_back(material);
  updateJoints();
  return int(materials_.size()) - 1;
}

void BlockSystem::setMaterial(int index, const BlockMaterial& material) {
  if (index < 0 || index >= int(materials_.size()))
    throw std::invalid_argument("material = " + std::to_string(index) + " is not a material of this system");
  material.validate("material " + std::to_string(index));
  materials_[index] = material;
  updateJoints();
  forcesCurrent_ = false;
}

void BlockSystem::updateJoints() {
  const int n = int(materials_.size());
  joints_.assign(std::size_t(n) * n, {});
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) joints_[std::size_t(i) * n + j] = JointProperties::between(materials_[i], materials_[j]);
}

int BlockSystem::addBlock(int shape, int material, const Eigen::Vector3d& position,
                          const Eigen::Quaterniond& orientation, const Eigen::Vector3d& velocity,
                          const Eigen::Vector3d& angularVelocity, bool fixed) {
  if (shape < 0 || shape >= int(shapes_.size()))
    throw std::invalid_argument("shape = " + std::to_string(shape) + " is not a shape of this system (0.." +
                                std::to_string(int(shapes_.size()) - 1) + ")");
  if (material < 0 || material >= int(materials_.size()))
    throw std::invalid_argument("material = " + std::to_string(material) + " is not a material of this system (0.." +
                                std::to_string(int(materials_.size()) - 1) + ")");
  if (!position.allFinite() || !velocity.allFinite() || !angularVelocity.allFinite() ||
      !orientation.coeffs().allFinite() || orientation.norm() < 1e-12)
    throw std::invalid_argument("block " + std::to_string(size()) +
                                ": position, orientation, velocity and angular velocity must be finite "
                                "(orientation a non-zero quaternion)");
  const BlockShape& s = shapes_[shape];
  const double density = materials_[material].density;
  blockIds_.clear();  // the caller names the new set again
  shapeIndex_.push_back(shape);
  materialIndex_.push_back(material);
  fixed_.push_back(fixed ? 1 : 0);
  mass_.push_back(density * s.volume);
  inertia_.push_back(density * s.unitInertia);
  const Eigen::Quaterniond q = orientation.normalized();
  position_.push_back(position);
  orientation_.push_back(q);
  velocity_.push_back(fixed ? Eigen::Vector3d::Zero() : velocity);
  omegaBody_.push_back(fixed ? Eigen::Vector3d::Zero() : Eigen::Vector3d(q.conjugate() * angularVelocity));
  force_.push_back(Eigen::Vector3d::Zero());
  torque_.push_back(Eigen::Vector3d::Zero());
  forcesCurrent_ = false;
  return size() - 1;
}

void BlockSystem::setGravity(const Eigen::Vector3d& g) {
  if (!g.allFinite()) throw std::invalid_argument("gravity must be finite [m/s^2]");
  settings_.gravity = g;
  forcesCurrent_ = false;
}

void BlockSystem::setDamping(double alpha) {
  if (!(alpha >= 0 && alpha < 1))
    throw std::invalid_argument("damping = " + fmt(alpha) + " must be in [0, 1) (Cundall local damping)");
  settings_.damping = alpha;
}

double BlockSystem::criticalTimeStep() const {
  double dt = std::numeric_limits<double>::infinity();
  const int nm = int(materials_.size());
  double zeta = 0;
  for (const JointProperties& j : joints_) zeta = std::max(zeta, j.dampingRatio);
  for (int b = 0; b < size(); ++b) {
    if (fixed_[b]) continue;
    double kn = 0;  // stiffest joint this block can form, normal or shear
    for (int m = 0; m < nm; ++m) {
      const JointProperties& j = joints_[std::size_t(materialIndex_[b]) * nm + m];
      kn = std::max({kn, j.kn, j.ks});
    }
    const double r = shapes_[shapeIndex_[b]].boundingRadius;
    kn *= shapes_[shapeIndex_[b]].largestFaceArea;
    dt = std::min({dt, std::sqrt(mass_[b] / kn), std::sqrt(inertia_[b].minCoeff() / (kn * r * r))});
  }
  return (std::sqrt(1 + zeta * zeta) - zeta) * dt;  // a dashpot lowers the limit
}

void BlockSystem::setTimeStep(double dt) {
  if (!(std::isfinite(dt) && dt > 0)) throw std::invalid_argument("time_step = " + fmt(dt) + " must be > 0 [s]");
  const double critical = criticalTimeStep();
  if (dt > critical)
    throw std::invalid_argument("time_step = " + fmt(dt) + " s exceeds the critical time step " + fmt(critical) +
                                " s ((sqrt(1+zeta^2)-zeta) x min over blocks of sqrt(m/k), sqrt(I_min/(k R^2)), k = max(jkn, jks) x "
                                "largest face area); use "
                                "time_step <= " +
                                fmt(critical));
  settings_.timeStep = dt;
}

void BlockSystem::requireTimeStep() const {
  if (settings_.timeStep <= 0)
    throw std::invalid_argument("time_step is not set: set time_step (<= critical_time_step) before stepping");
  if (settings_.timeStep > criticalTimeStep())  // blocks added after setting dt
    throw std::invalid_argument("time_step = " + fmt(settings_.timeStep) + " s exceeds the critical time step " +
                                fmt(criticalTimeStep()) + " s of the blocks now in the system");
}

Eigen::Vector3d BlockSystem::angularVelocityWorld(int b) const { return orientation_[b] * omegaBody_[b]; }

std::vector<Eigen::Vector3d> BlockSystem::angularVelocities() const {
  std::vector<Eigen::Vector3d> w(size());
  for (int b = 0; b < size(); ++b) w[b] = angularVelocityWorld(b);
  return w;
}

Eigen::Matrix3d BlockSystem::inertiaWorld(int b) const {
  const Eigen::Matrix3d r = orientation_.at(b).toRotationMatrix();
  return r * inertia_[b].asDiagonal() * r.transpose();
}

std::string BlockSystem::blockName(int b) const {
  return blockIds_.empty() ? "block " + std::to_string(b) : "body " + std::to_string(blockIds_.at(b));
}

std::string BlockSystem::pairName(int a, int b) const {
  return blockIds_.empty() ? "blocks " + std::to_string(a) + " and " + std::to_string(b)
                           : "bodies " + std::to_string(blockIds_.at(a)) + " and " + std::to_string(blockIds_.at(b));
}

void BlockSystem::setBlockIds(std::vector<long long> ids) {
  if (!ids.empty() && int(ids.size()) != size())
    throw std::invalid_argument("block ids: " + std::to_string(ids.size()) + " ids for " + std::to_string(size()) +
                                " blocks (one per block, or none)");
  blockIds_ = std::move(ids);
}

void BlockSystem::setVelocity(int b, const Eigen::Vector3d& v) {
  if (!v.allFinite()) throw std::invalid_argument("velocity must be finite");
  if (fixed_.at(b)) throw std::invalid_argument(blockName(b) + " is fixed: it has no velocity");
  velocity_[b] = v;
  forcesCurrent_ = false;  // the dashpot depends on it
}

void BlockSystem::setAngularVelocity(int b, const Eigen::Vector3d& w) {
  if (!w.allFinite()) throw std::invalid_argument("angular_velocity must be finite");
  if (fixed_.at(b)) throw std::invalid_argument(blockName(b) + " is fixed: it has no angular velocity");
  omegaBody_[b] = orientation_[b].conjugate() * w;
  forcesCurrent_ = false;
}

void BlockSystem::setPose(int b, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  if (!p.allFinite() || !q.coeffs().allFinite() || q.norm() < 1e-12)
    throw std::invalid_argument("position and orientation must be finite");
  position_.at(b) = p;
  orientation_[b] = q.normalized();
  forcesCurrent_ = false;
}

// Translation: v += dt/2 a. Rotation, body frame: the first half kick is
// explicit in the gyroscopic term, the second (after the drift) implicit, by
// fixed-point iteration, which makes the step time-symmetric.
void BlockSystem::kick(double half, bool closing) {
  const double alpha = settings_.damping;
  Kokkos::parallel_for("rockscour::dem::kick", HostPolicy(0, size()), [&](int b) {
    if (fixed_[b]) return;
    const Eigen::Vector3d f = cundallDamped(force_[b], velocity_[b], alpha);
    velocity_[b] += half / mass_[b] * f;
    const Eigen::Quaterniond& q = orientation_[b];
    const Eigen::Vector3d tauWorld = cundallDamped(torque_[b], q * omegaBody_[b], alpha);
    const Eigen::Vector3d tau = q.conjugate() * tauWorld;
    const Eigen::Vector3d start = omegaBody_[b];
    Eigen::Vector3d w = start + half * angularAcceleration(start, tau, inertia_[b]);
    if (closing)  // fixed point; contracts when |omega| dt is small (checked after the step)
      for (int it = 0; it < 20; ++it) {
        const Eigen::Vector3d next = start + half * angularAcceleration(w, tau, inertia_[b]);
        const bool converged = (next - w).norm() <= 1e-14 * next.norm();
        w = next;
        if (converged) break;
      }
    omegaBody_[b] = w;
  });
}

void BlockSystem::drift(double dt) {
  forcesCurrent_ = false;
  Kokkos::parallel_for("rockscour::dem::drift", HostPolicy(0, size()), [&](int b) {
    if (fixed_[b]) return;
    position_[b] += dt * velocity_[b];
    orientation_[b] = rotatedInBody(orientation_[b], dt * omegaBody_[b]);
  });
}

PlaneSpan BlockSystem::planesAround(int b, const Eigen::Vector3d& origin, std::vector<double>& offsets) const {
  const int start = planeStart_[b], count = planeStart_[b + 1] - start;
  const std::vector<double>& fromCentroid = shapes_[shapeIndex_[b]].offsets;
  const Eigen::Vector3d centroid = position_[b] - origin;
  offsets.resize(count);
  for (int i = 0; i < count; ++i) offsets[i] = fromCentroid[i] + worldNormals_[start + i].dot(centroid);
  return {worldNormals_.data() + start, offsets.data(), count};
}

void BlockSystem::updateWorldGeometry() {
  const int n = size();
  if (int(planeStart_.size()) != n + 1) {
    planeStart_.assign(n + 1, 0);
    for (int b = 0; b < n; ++b) planeStart_[b + 1] = planeStart_[b] + int(shapes_[shapeIndex_[b]].normals.size());
    worldNormals_.resize(planeStart_[n]);
    vertexStart_.assign(n + 1, 0);
    for (int b = 0; b < n; ++b) vertexStart_[b + 1] = vertexStart_[b] + int(shapes_[shapeIndex_[b]].vertices.size());
    turnedCorners_.resize(vertexStart_[n]);
    boxes_.resize(n);
  }
  Kokkos::parallel_for("rockscour::dem::world_geometry", HostPolicy(0, n), [&](int b) {
    const BlockShape& s = shapes_[shapeIndex_[b]];
    const Eigen::Matrix3d r = orientation_[b].toRotationMatrix();
    const Eigen::Vector3d& x = position_[b];
    for (std::size_t i = 0; i < s.normals.size(); ++i) worldNormals_[planeStart_[b] + i] = r * s.normals[i];
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (std::size_t i = 0; i < s.vertices.size(); ++i) {
      const Eigen::Vector3d turned = r * s.vertices[i];
      turnedCorners_[vertexStart_[b] + i] = turned;
      const Eigen::Vector3d w = x + turned;
      lo = lo.cwiseMin(w);
      hi = hi.cwiseMax(w);
    }
    boxes_[b] = {lo, hi};
  });
}

// Contact history lives with the pair; a rebuilt pair list keeps the history
// of the pairs it still holds (both lists are sorted, so one merge pass).
void BlockSystem::updatePairs() {
  if (!collider_.update(boxes_) && pairs_.size() == collider_.pairs().size()) return;
  const PairList& fresh = collider_.pairs();
  std::vector<PairState> kept(fresh.size());
  std::size_t old = 0;
  for (std::size_t p = 0; p < fresh.size(); ++p) {
    while (old < pairs_.size() && pairs_[old] < fresh[p]) ++old;
    if (old < pairs_.size() && pairs_[old] == fresh[p]) kept[p] = pairState_[old];
  }
  pairs_ = fresh;
  pairState_ = std::move(kept);
  pairOut_.assign(pairs_.size(), {});
  incidencesCurrent_ = false;
}

void BlockSystem::updateIncidences() {
  const int n = size();
  incidenceStart_.assign(std::size_t(n) + 1, 0);
  for (const auto& [a, b] : pairs_) {
    ++incidenceStart_[a + 1];
    ++incidenceStart_[b + 1];
  }
  for (int b = 0; b < n; ++b) incidenceStart_[b + 1] += incidenceStart_[b];
  incidences_.resize(2 * pairs_.size());
  std::vector<int> fill(incidenceStart_.begin(), incidenceStart_.end() - 1);
  for (std::size_t p = 0; p < pairs_.size(); ++p) {  // ascending p: each block's list is in pair order
    incidences_[fill[pairs_[p].first]++] = int(2 * p);
    incidences_[fill[pairs_[p].second]++] = int(2 * p + 1);
  }
  incidencesCurrent_ = true;
}

void BlockSystem::sumForces() {
  if (!incidencesCurrent_ || int(incidenceStart_.size()) != size() + 1) updateIncidences();
  const std::size_t bad = firstWhere(pairs_.size(), [&](std::size_t p) {
    const PairOutput& out = pairOut_[p];
    return out.active && !(out.force.force.allFinite() && out.forcePoint.allFinite());
  });
  if (bad < pairs_.size()) {
    const PairOutput& out = pairOut_[bad];
    const auto [a, b] = pairs_[bad];
    throw BlockSystemDivergence("contact of " + pairName(a, b) + " at step " + std::to_string(iteration_) +
                                    " has a non-finite force (clearance " + fmt(out.geometry.clearance) +
                                    " m, overlap volume " + fmt(out.volume) + " m^3, depth " +
                                    fmt(out.geometry.depth) + " m)",
                                iteration_, fixed_[a] ? b : a);
  }
  Kokkos::parallel_for("rockscour::dem::sum_forces", HostPolicy(0, size()), [&](int b) {
    Eigen::Vector3d force = fixed_[b] ? Eigen::Vector3d::Zero() : Eigen::Vector3d(mass_[b] * settings_.gravity);
    Eigen::Vector3d torque = Eigen::Vector3d::Zero();
    for (int k = incidenceStart_[b]; k < incidenceStart_[b + 1]; ++k) {
      const PairOutput& out = pairOut_[incidences_[k] >> 1];
      if (!out.active) continue;
      const Eigen::Vector3d& f = out.force.force;
      if (incidences_[k] & 1) {  // B: the force acts on it as reported
        force += f;
        torque += out.armB.cross(f);
      } else {
        force -= f;
        torque -= out.armA.cross(f);
      }
    }
    force_[b] = force;
    torque_[b] = torque;
  });
}

void BlockSystem::detectAndLaw(std::size_t p, double elapsed) {
  const auto [a, b] = pairs_[p];
  PairState& state = pairState_[p];
  PairOutput& out = pairOut_[p];
  out = {};
  if (fixed_[a] && fixed_[b]) return;
  // Pairs come from boxes grown by the skin; most are apart right now.
  const bool boxesApart = (boxes_[a].lo.array() > boxes_[b].hi.array()).any() ||
                          (boxes_[b].lo.array() > boxes_[a].hi.array()).any();
  if (boxesApart && !state.joint.bonded) {
    state = {};
    return;
  }
  // The pair's geometry is computed in a frame at the smaller block's
  // centroid: offsets and corners are then of the blocks' size, not of their
  // distance from the world origin (map coordinates reach 1e6 m), so the
  // round-off and the solvers' tolerances scale with the blocks.
  const bool aSmaller = shapes_[shapeIndex_[a]].boundingRadius <= shapes_[shapeIndex_[b]].boundingRadius;
  const Eigen::Vector3d origin = position_[aSmaller ? a : b];
  const Eigen::Vector3d xa = position_[a] - origin, xb = position_[b] - origin;
  thread_local PairScratch local;
  const PlaneSpan planesA = planesAround(a, origin, local.offsetsA), planesB = planesAround(b, origin, local.offsetsB);
  const bool warm = state.basis[0] >= 0;
  const Eigen::Vector3d centreGuess = xa + orientation_[a] * state.centreInA;
  // The depth is measured below, through the overlap's centroid.
  ContactGeometry g = computeContactGeometry(planesA, planesB, warm ? &state.basis : nullptr, settings_.solver,
                                             state.centreKnown ? &centreGuess : nullptr, /*depthAtCentre=*/false);
  state.basis = g.basis;
  state.centreKnown = g.clearance < 0;  // then g.point is the analytic centre
  if (state.centreKnown) state.centreInA = orientation_[a].conjugate() * (g.point - xa);
  Eigen::Vector3d point = g.point;  // pair frame, as everything below
  double area = state.area;
  OverlapVolume overlap;
  if (g.clearance < 0) {
    // Clip the smaller block by the planes of the larger (fewer polygons).
    const int clipped = aSmaller ? a : b;
    const BlockShape& shape = shapes_[shapeIndex_[clipped]];
    // The pair frame's origin is the clipped block's centroid: its corners there are the turned ones.
    overlap = overlapVolume(turnedCorners_.data() + vertexStart_[clipped], int(shape.vertices.size()), shape.faces, aSmaller ? planesB : planesA, g.point, local.clip);
  }
  if (overlap.volume > 0) {
    point = overlap.centroid;
    if (!g.normal.allFinite()) {
      // The analytic centre of a sliver can fail to converge; the overlap's
      // centroid is strictly inside it, and the potentials' gradients there
      // still give the contact plane's normal.
      g.normal = (potentialGradient(planesA, point) - potentialGradient(planesB, point)).normalized();
    }
    g.depth = chordThrough(planesA, planesB, point, g.normal);
    area = overlap.volume / g.depth;
    out.volume = overlap.volume;
    state.anchorA = orientation_[a].conjugate() * (point - xa);
    state.normalInA = orientation_[a].conjugate() * g.normal;
    state.anchorB = orientation_[b].conjugate() * (point - xb);
    state.area = area;
  } else {
    // Apart, or touching with no overlap beyond round-off (faces exactly
    // against each other): no normal is defined by the overlap, so no overlap
    // force. Only a bonded joint acts, across its gap.
    if (!state.joint.bonded) {
      state = {};
      state.basis = g.basis;
      return;
    }
    // A bonded joint holds across a gap: the LP clearance of two parallel
    // faces is half their gap (for faces that are not parallel, -2 clearance
    // is only an estimate of the opening), and the normal is the last
    // overlap's, turned with block A.
    g.normal = orientation_[a] * state.normalInA;
    g.depth = -2 * g.clearance;
    point = 0.5 * (xa + orientation_[a] * state.anchorA + xb + orientation_[b] * state.anchorB);
  }
  out.armA = point - xa;
  out.armB = point - xb;
  const double dt = elapsed;  // 0 when forces are refreshed without a step
  const Eigen::Vector3d wa = angularVelocityWorld(a), wb = angularVelocityWorld(b);
  const Eigen::Vector3d relative = velocity_[b] + wb.cross(out.armB) - velocity_[a] - wa.cross(out.armA);
  const double spin = 0.5 * (wa + wb).dot(g.normal) * dt;
  const int nm = int(materials_.size());
  JointProperties perArea = joints_[std::size_t(materialIndex_[a]) * nm + materialIndex_[b]];
  if (faceTagged_) {
    if (const JointStrength* plane = sharedPlaneStrength(a, b, g.normal)) {
      perArea.tanFriction = std::tan(plane->frictionAngle);
      perArea.cohesion = plane->cohesion;
      perArea.tensileStrength = plane->tensileStrength;
      if (!state.bondDecided && (plane->cohesion > 0 || plane->tensileStrength > 0) &&
          !brokenBonds_.count({a, b}))
        state.joint.bonded = true;
    }
    state.bondDecided = true;
  }
  const JointProperties joint = perArea.overArea(area);
  const bool wasBonded = state.joint.bonded;
  double dashpot = 0;
  if (joint.dampingRatio > 0) {
    const double ma = fixed_[a] ? 0.0 : 1.0 / mass_[a], mb = fixed_[b] ? 0.0 : 1.0 / mass_[b];
    dashpot = -2 * joint.dampingRatio * std::sqrt(joint.kn / (ma + mb)) * relative.dot(g.normal);
  }
  out.force = applyHartLaw(state.joint, joint, g.normal, g.depth, relative * dt, spin, dashpot);
  out.bondBroke = wasBonded && !state.joint.bonded;
  g.point += origin;  // reported in the world frame
  out.geometry = g;
  out.forcePoint = point + origin;
  out.area = area;
  out.active = true;
}

void BlockSystem::computeForces(double elapsed) {
  updateWorldGeometry();
  if (autoMargin_ && marginBlocks_ != size()) {
    // 0.1 x the mean bounding radius of the moving blocks (walls are often huge).
    double r = 0;
    int moving = 0;
    for (int b = 0; b < size(); ++b)
      if (!fixed_[b]) {
        r += shapes_[shapeIndex_[b]].boundingRadius;
        ++moving;
      }
    settings_.verletMargin = moving ? 0.1 * r / moving : 0.0;
    collider_ = CgridCollider({settings_.verletMargin, 0.0});
    marginBlocks_ = size();
  }
  updatePairs();
  // An exception must not leave a parallel region (OpenMP would terminate):
  // each pair keeps its message and the first is raised after the loop.
  pairError_.resize(pairs_.size());  // entries stay empty unless a pair fails
  std::atomic<bool> failed{false};
  auto guarded = [&](std::size_t p) {
    try {
      detectAndLaw(p, elapsed);
    } catch (const std::exception& e) {
      pairError_[p] = e.what();
      pairOut_[p] = {};
      failed = true;
    }
  };
  if (settings_.solver == OverlapSolver::Glpk) {  // the reference: one thread
    for (std::size_t p = 0; p < pairs_.size(); ++p) guarded(p);
  } else {
    Kokkos::parallel_for("rockscour::dem::contacts", BalancedPolicy(0, pairs_.size()).set_chunk_size(kPairChunk),
                         guarded);
  }
  for (std::size_t p = 0; failed && p < pairs_.size(); ++p)
    if (!pairError_[p].empty()) {
      const std::string message = "contact of " + pairName(pairs_[p].first, pairs_[p].second) + " at step " + std::to_string(iteration_) +
                                  ": " + pairError_[p];
      for (auto& e : pairError_) e.clear();  // a caller that goes on starts clean
      throw std::runtime_error(message);
    }
  if (faceTagged_)
    for (std::size_t p = 0; p < pairs_.size(); ++p)
      if (pairOut_[p].bondBroke) brokenBonds_.insert(pairs_[p]);
  sumForces();
  forcesCurrent_ = true;
}

void BlockSystem::checkFinite() const {
  enum Problem { kNone, kNotFinite, kTurns, kMoves };
  const double dt = settings_.timeStep;
  const auto problemOf = [&](std::size_t b) {
    if (!position_[b].allFinite() || !velocity_[b].allFinite() || !omegaBody_[b].allFinite()) return kNotFinite;
    if (fixed_[b]) return kNone;
    // A block that moves more than half its size in a step can pass through
    // a neighbour between two contact checks.
    if (omegaBody_[b].norm() * dt > 0.5) return kTurns;
    if (velocity_[b].norm() * dt > 0.5 * shapes_[shapeIndex_[b]].boundingRadius) return kMoves;
    return kNone;
  };
  const int b = int(firstWhere(std::size_t(size()), [&](std::size_t i) { return problemOf(i) != kNone; }));
  if (b == size()) return checkOverlaps();
  const std::string where = blockName(b), step = " at step " + std::to_string(iteration_);
  switch (problemOf(b)) {
    case kNotFinite:
      throw BlockSystemDivergence(where + " has a non-finite state" + step, iteration_, b);
    case kTurns:
      throw BlockSystemDivergence(where + " turns " + fmt(omegaBody_[b].norm() * dt) + " rad in one step" + step +
                                      " (more than 0.5): reduce the time step",
                                  iteration_, b);
    case kMoves:
      throw BlockSystemDivergence(where + " moves " + fmt(velocity_[b].norm() * dt) + " m in one step" + step +
                                      ", more than half its bounding radius " +
                                      fmt(shapes_[shapeIndex_[b]].boundingRadius) + " m: reduce the time step",
                                  iteration_, b);
    case kNone:
      break;
  }
}

void BlockSystem::checkOverlaps() const {
  const auto limit = [&](std::size_t p) {
    const auto [a, b] = pairs_[p];
    return 0.5 * std::min(fixed_[a] ? 1e300 : shapes_[shapeIndex_[a]].boundingRadius,
                          fixed_[b] ? 1e300 : shapes_[shapeIndex_[b]].boundingRadius);
  };
  const std::size_t first = firstWhere(pairs_.size(), [&](std::size_t p) {
    return pairOut_[p].active && !(pairOut_[p].geometry.depth < limit(p));
  });
  if (first < pairs_.size()) {
    const std::size_t p = first;
    const PairOutput& out = pairOut_[p];
    const auto [a, b] = pairs_[p];
    const double size = 2 * limit(p);
    const std::string pair = pairName(a, b);
    const int culprit = fixed_[a] ? b : a;
    // One block (nearly) inside the other - identical poses, or a block placed
    // in another - leaves no direction to push them apart along.
    const double smaller = std::min(shapes_[shapeIndex_[a]].volume, shapes_[shapeIndex_[b]].volume);
    if (!std::isfinite(out.geometry.depth) || out.volume > 0.99 * smaller)
      throw BlockSystemDivergence(pair + " at step " + std::to_string(iteration_) + " share " +
                                      fmt(100 * out.volume / smaller) + " % of the smaller block's volume (" +
                                      fmt(out.volume) + " m^3): one lies inside the other" +
                                      (iteration_ == 0 ? " as placed (two blocks at one pose?); move them apart" : ""),
                                  iteration_, culprit);
    if (iteration_ == 0)
      throw BlockSystemDivergence(pair + " are placed overlapping by " + fmt(out.geometry.depth) +
                                      " m, more than half the block's bounding radius " + fmt(size) +
                                      " m: move them apart before the run",
                                  iteration_, culprit);
    throw BlockSystemDivergence(
        "contact of " + pair + " at step " + std::to_string(iteration_) + " overlaps " + fmt(out.geometry.depth) +
            " m, more than half the block's bounding radius " + fmt(size) +
            " m: the stiffness is too low for the load, or the time step too large",
        iteration_, culprit);
  }
}

void BlockSystem::step(int steps) {
  if (steps < 0) throw std::invalid_argument("steps must be >= 0");
  requireTimeStep();
  const double dt = settings_.timeStep;
  for (int s = 0; s < steps; ++s) {
    if (!forcesCurrent_) {
      computeForces(0);
      if (iteration_ == 0) checkOverlaps();  // the placement, before it moves
    }
    kick(0.5 * dt, false);
    drift(dt);
    ++iteration_;
    time_ += dt;
    computeForces(dt);
    kick(0.5 * dt, true);
    checkFinite();
  }
}

void BlockSystem::imposeStates(const std::vector<Eigen::Vector3d>& positions,
                               const std::vector<Eigen::Quaterniond>& orientations,
                               const std::vector<Eigen::Vector3d>& velocities,
                               const std::vector<Eigen::Vector3d>& angularVelocities, long long step) {
  iteration_ = step;
  const std::size_t n = std::size_t(size());
  if (positions.size() != n || orientations.size() != n || velocities.size() != n || angularVelocities.size() != n)
    throw std::invalid_argument("imposed states: " + std::to_string(n) + " blocks need " + std::to_string(n) +
                                " positions, orientations, velocities and angular velocities");
  for (std::size_t b = 0; b < n; ++b)
    if (!positions[b].allFinite() || !orientations[b].coeffs().allFinite() || orientations[b].norm() < 1e-12 ||
        !velocities[b].allFinite() || !angularVelocities[b].allFinite())
      throw BlockSystemDivergence(blockName(int(b)) + " has a non-finite state at step " +
                                      std::to_string(iteration_),
                                  iteration_, int(b));
  for (std::size_t b = 0; b < n; ++b) {
    position_[b] = positions[b];
    orientation_[b] = orientations[b].normalized();
    velocity_[b] = velocities[b];
    omegaBody_[b] = orientation_[b].conjugate() * angularVelocities[b];
  }
  forcesCurrent_ = false;
}

void BlockSystem::computeContactForces(double elapsed) {
  if (!(std::isfinite(elapsed) && elapsed >= 0))
    throw std::invalid_argument("elapsed = " + fmt(elapsed) + " must be >= 0 [s]");
  requireTimeStep();
  computeForces(elapsed);
  checkFinite();
}

void BlockSystem::setFixed(int b, bool fixed) {
  fixed_.at(b) = fixed ? 1 : 0;
  if (fixed) {
    velocity_[b].setZero();
    omegaBody_[b].setZero();
  }
  marginBlocks_ = -1;  // the automatic margin follows the moving blocks
  forcesCurrent_ = false;
}

namespace {
template <class T>
void keepRenumbered(std::vector<T>& values, const std::vector<int>& newIndex) {
  std::size_t next = 0;
  for (std::size_t i = 0; i < values.size(); ++i)
    if (newIndex[i] >= 0) values[next++] = values[i];
  values.resize(next);
}
}  // namespace

void BlockSystem::removeBlocks(std::vector<int> blocks) {
  std::vector<int> newIndex(size(), 0);
  for (int b : blocks) {
    if (b < 0 || b >= size())
      throw std::invalid_argument("block = " + std::to_string(b) + " is not in 0.." + std::to_string(size() - 1));
    newIndex[b] = -1;
  }
  blockIds_.clear();  // the caller names the new set again
  for (int b = 0, next = 0; b < size(); ++b)
    if (newIndex[b] >= 0) newIndex[b] = next++;
  keepRenumbered(shapeIndex_, newIndex);
  keepRenumbered(materialIndex_, newIndex);
  keepRenumbered(fixed_, newIndex);
  keepRenumbered(mass_, newIndex);
  keepRenumbered(inertia_, newIndex);
  keepRenumbered(position_, newIndex);
  keepRenumbered(velocity_, newIndex);
  keepRenumbered(omegaBody_, newIndex);
  keepRenumbered(force_, newIndex);
  keepRenumbered(torque_, newIndex);
  keepRenumbered(orientation_, newIndex);
  // The renumbering is increasing, so the surviving pairs stay sorted.
  std::size_t kept = 0;
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    const auto [a, b] = pairs_[p];
    if (newIndex[a] < 0 || newIndex[b] < 0) continue;
    pairs_[kept] = {newIndex[a], newIndex[b]};
    pairState_[kept] = pairState_[p];
    ++kept;
  }
  pairs_.resize(kept);
  pairState_.resize(kept);
  pairOut_.assign(kept, {});
  std::set<std::pair<int, int>> broken;
  for (const auto& [a, b] : brokenBonds_)
    if (newIndex[a] >= 0 && newIndex[b] >= 0) broken.insert({newIndex[a], newIndex[b]});
  brokenBonds_.swap(broken);
  incidencesCurrent_ = false;
  planeStart_.clear();  // world-geometry layout rebuilt on the next force computation
  collider_.invalidate();
  marginBlocks_ = -1;
  forcesCurrent_ = false;
}

int BlockSystem::bondContacts() {
  if (!forcesCurrent_) computeForces(0);
  int bonded = 0;
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    if (!pairOut_[p].active) continue;
    const auto [a, b] = pairs_[p];
    const int nm = int(materials_.size());
    const JointProperties& joint = joints_[std::size_t(materialIndex_[a]) * nm + materialIndex_[b]];
    if ((joint.cohesion > 0 || joint.tensileStrength > 0) && pairState_[p].area > 0) {
      pairState_[p].joint.bonded = true;
      ++bonded;
    }
  }
  return bonded;
}

std::vector<ContactReport> BlockSystem::contacts() const {
  std::vector<ContactReport> out;
  for (std::size_t p = 0; p < pairOut_.size(); ++p) {
    const PairOutput& o = pairOut_[p];
    if (!o.active) continue;
    ContactReport r;
    r.blockA = pairs_[p].first;
    r.blockB = pairs_[p].second;
    r.point = o.forcePoint;
    r.centre = o.geometry.point;
    r.normal = o.geometry.normal;
    r.depth = o.geometry.depth;
    r.volume = o.volume;
    r.area = o.area;
    r.normalForce = o.force.normalForce;
    r.force = o.force.force;
    r.bonded = pairState_[p].joint.bonded;
    r.sliding = pairState_[p].joint.sliding;
    out.push_back(r);
  }
  return out;
}

int BlockSystem::contactCount() const {
  return int(std::count_if(pairOut_.begin(), pairOut_.end(), [](const PairOutput& o) { return o.active; }));
}

double BlockSystem::kineticEnergy() const {
  double e = 0;
  for (int b = 0; b < size(); ++b) {
    if (fixed_[b]) continue;
    e += 0.5 * mass_[b] * velocity_[b].squaredNorm() + 0.5 * omegaBody_[b].dot(inertia_[b].cwiseProduct(omegaBody_[b]));
  }
  return e;
}

Eigen::Vector3d BlockSystem::linearMomentum() const {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int b = 0; b < size(); ++b)
    if (!fixed_[b]) p += mass_[b] * velocity_[b];
  return p;
}

Eigen::Vector3d BlockSystem::angularMomentum() const {
  Eigen::Vector3d l = Eigen::Vector3d::Zero();
  for (int b = 0; b < size(); ++b)
    if (!fixed_[b])
      l += position_[b].cross(mass_[b] * velocity_[b]) +
           orientation_[b] * Eigen::Vector3d(inertia_[b].cwiseProduct(omegaBody_[b]));
  return l;
}

std::vector<Eigen::Vector3d> BlockSystem::worldVertices(int b) const {
  const BlockShape& s = shapes_.at(shapeIndex_.at(b));
  std::vector<Eigen::Vector3d> out;
  for (const auto& v : s.vertices) out.push_back(position_[b] + orientation_[b] * v);
  return out;
}

}  // namespace rockscour::dem
