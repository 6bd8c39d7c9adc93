#pragma once
// Orchestration of the block DEM, one step:
//   half kick (velocity Verlet; Cundall damping)  ->  drift (positions;
//   quaternions after Johnson et al. 2008)  ->  boxes + CGRID pair list  ->
//   contact geometry by LP (parallel over pairs)  ->  Hart joint law  ->
//   forces and torques summed per block  ->  half kick.
// Fixed blocks (walls) never move and carry infinite mass.
#include <array>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pkg/dem/BlockMaterial.hpp"
#include "pkg/dem/BlockShape.hpp"
#include "pkg/dem/BlockSystemState.hpp"
#include "pkg/dem/CgridCollider.hpp"
#include "pkg/dem/ContactGeometry.hpp"
#include "pkg/dem/HartContactLaw.hpp"
#include "pkg/dem/JointSet.hpp"

namespace rockscour::dem {

// A run that left the physically possible: raised at the step it happens.
struct BlockSystemDivergence : std::runtime_error {
  BlockSystemDivergence(const std::string& what, long long step, int block)
      : std::runtime_error(what), step(step), block(block) {}
  long long step;
  int block;
};

// The system's options users set by name (BlockEngine, BlockSystem(...)).
inline constexpr Parameter kBlockSystemParameterList[] = {
    Parameter::numberOf("verlet_margin", "m", -1,
                        "collider skin; < 0: 0.1 x the mean bounding radius of the moving blocks"),
    Parameter::choiceOf("solver", "dedicated|glpk",
                        "overlap LP solver: 'dedicated' (vertex walk) or 'glpk' (the reference, one thread)"),
};
inline constexpr ParameterTable kBlockSystemParameters{"block system", kBlockSystemParameterList};

// The solver a name of the `solver` parameter stands for (refuses other names).
inline OverlapSolver overlapSolverNamed(std::string_view name) {
  kBlockSystemParameters.at("solver").choiceIndex(name, "solver");
  return name == "glpk" ? OverlapSolver::Glpk : OverlapSolver::Dedicated;
}

struct BlockSystemSettings {
  double timeStep = 0;                                       // dt [s]; 0 = not set yet
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.81);    // [m/s^2]
  double damping = 0;                                        // Cundall local damping alpha [-], in [0, 1)
  double verletMargin = kBlockSystemParameters.at("verlet_margin").number;  // collider skin [m]; < 0: automatic
  OverlapSolver solver = overlapSolverNamed(kBlockSystemParameters.at("solver").choice(0));  // Glpk: reference, single thread
};

// What a contact did this step (world frame).
struct ContactReport {
  int blockA = -1, blockB = -1;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   // force point: centroid of A ∩ B [m]
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // analytic centre of A ∩ B [m]
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // unit, A to B
  double depth = 0;                                  // chord of A ∩ B through `point` along the normal [m]
  double volume = 0;                                 // of A ∩ B [m^3]
  double area = 0;                                   // volume / depth [m^2]
  double normalForce = 0;                            // [N], > 0 compression
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   // on B [N]
  bool bonded = false, sliding = false;
};

class BlockSystem {
 public:
  explicit BlockSystem(BlockSystemSettings settings = {});

  // `faceTags`: one per face (RockMass), or empty. Two blocks in contact
  // along faces made by one plane (the same FaceTag::plane) take that
  // plane's strength (setJointStrengths) instead of the materials'.
  int addShape(const ConvexBlock& block, std::vector<FaceTag> faceTags = {});
  int addMaterial(const BlockMaterial& material);
  // How messages name the blocks: the caller's ids, one per block ("body 17",
  // "bodies 3 and 5", e.g. YADE's body ids), or none ("block 2"). Adding or
  // removing blocks clears them.
  void setBlockIds(std::vector<long long> ids);
  // Change a material in place (e.g. soft contacts to settle a pile, then the
  // real stiffness); masses of blocks already added keep their density.
  void setMaterial(int index, const BlockMaterial& material);
  // Position: centroid [m]; orientation: body (principal) frame to world.
  int addBlock(int shape, int material, const Eigen::Vector3d& position, const Eigen::Quaterniond& orientation,
               const Eigen::Vector3d& velocity = Eigen::Vector3d::Zero(),
               const Eigen::Vector3d& angularVelocity = Eigen::Vector3d::Zero(), bool fixed = false);

  // Largest dt accepted: (sqrt(1 + zeta^2) - zeta) x the min over moving
  // blocks of sqrt(m / k) and sqrt(I_min / (k R^2)), k = max(jkn, jks) x the
  // largest face area (the stiffest contact the block can form), R its
  // bounding radius, zeta the largest normal damping ratio. sqrt(m/k) is the
  // stability limit of a row of equal blocks in face contact; a block pressed
  // by more contacts needs less (the benchmarks use 0.2 sqrt(m/kn)).
  double criticalTimeStep() const;
  void setTimeStep(double dt);  // refused above criticalTimeStep()
  const BlockSystemSettings& settings() const { return settings_; }
  void setGravity(const Eigen::Vector3d& g);
  void setDamping(double alpha);
  void setSolver(OverlapSolver s) { settings_.solver = s; }

  // Strength of the joints of each rock mass joint set (FaceTag::kind >= 0)
  // and of the fictitious faces (kFictitiousFace): friction, cohesion and
  // tension of a contact along such a face pair; stiffnesses stay the
  // materials'. A contact along one plane whose strength has cohesion or
  // tension starts bonded when it first forms, and never re-bonds once broken.
  void setJointStrengths(std::vector<JointStrength> sets, const JointStrength& intact);

  void step(int steps = 1);
  // Bond every joint now in contact (cohesion and tension become active).
  int bondContacts();

  int size() const { return int(position_.size()); }
  long long iteration() const { return iteration_; }
  double time() const { return time_; }
  const std::vector<Eigen::Vector3d>& positions() const { return position_; }
  const std::vector<Eigen::Quaterniond>& orientations() const { return orientation_; }
  const std::vector<Eigen::Vector3d>& velocities() const { return velocity_; }
  std::vector<Eigen::Vector3d> angularVelocities() const;  // world frame [rad/s]
  const std::vector<Eigen::Vector3d>& forces() const { return force_; }    // contact + gravity [N]
  const std::vector<Eigen::Vector3d>& torques() const { return torque_; }  // about the centroid [N m]
  double mass(int block) const { return mass_.at(block); }
  Eigen::Matrix3d inertiaWorld(int block) const;
  const BlockShape& shapeOf(int block) const { return shapes_.at(shapeIndex_.at(block)); }
  bool isFixed(int block) const { return fixed_.at(block) != 0; }
  void setVelocity(int block, const Eigen::Vector3d& v);
  void setAngularVelocity(int block, const Eigen::Vector3d& w);
  void setPose(int block, const Eigen::Vector3d& position, const Eigen::Quaterniond& orientation);

  // --- Driven by an outside integrator (YADE's NewtonIntegrator) ----------
  // Impose the state of every block, fixed ones too (a moving wall's
  // velocity enters the joints' shear increments); angular velocities in the
  // world frame [rad/s]; `step`: the outside loop's step they belong to
  // (error messages count in it). Refused, naming the block, when a state is
  // not finite.
  void imposeStates(const std::vector<Eigen::Vector3d>& positions, const std::vector<Eigen::Quaterniond>& orientations,
                    const std::vector<Eigen::Vector3d>& velocities,
                    const std::vector<Eigen::Vector3d>& angularVelocities, long long step);
  // Contact forces and torques (plus gravity x mass: set gravity to zero when
  // the integrator adds it) at the imposed state. `elapsed` [s]: time since
  // the previous state, over which the joints' shear displacement accrued
  // (0 for the first). Checks the time step and the contacts as step() does.
  void computeContactForces(double elapsed);
  void setFixed(int block, bool fixed);  // a fixed block has infinite mass
  // Remove blocks; the others keep their order (indices shift down) and
  // their contacts keep their history.
  void removeBlocks(std::vector<int> blocks);

  std::vector<ContactReport> contacts() const;
  int contactCount() const;
  int candidatePairs() const { return int(collider_.pairs().size()); }
  int colliderRebuilds() const { return collider_.rebuilds(); }
  double kineticEnergy() const;                   // [J]
  Eigen::Vector3d linearMomentum() const;         // [kg m/s]
  Eigen::Vector3d angularMomentum() const;        // about the origin [kg m^2/s]
  std::vector<Eigen::Vector3d> worldVertices(int block) const;

  // Checkpoints (BlockSystemState.hpp): the state a step carries to the
  // next, and putting it back into a system built the same way (refused,
  // naming what differs, before anything is changed).
  BlockSystemState state() const;
  void restore(const BlockSystemState& state);

 private:
  struct PairState {
    JointState joint;
    double area = 0;  // contact area of the last overlap, kept for a bonded joint across a gap [m^2]
    Eigen::Vector3d normalInA = Eigen::Vector3d::Zero();  // last overlap's normal in A's body frame
    // Where the last overlap's centroid sits in each block's body frame: a
    // bonded joint across a gap acts at the midpoint of the two, which moves
    // with the blocks (the LP point of a gap between faces is not unique).
    Eigen::Vector3d anchorA = Eigen::Vector3d::Zero(), anchorB = Eigen::Vector3d::Zero();
    std::array<int, 4> basis{{-1, -1, -1, -1}};
    // The last overlap's analytic centre in A's body frame: the next step's
    // Newton start (a step or two from the new centre).
    Eigen::Vector3d centreInA = Eigen::Vector3d::Zero();
    bool centreKnown = false;
    bool bondDecided = false;  // a face pair's bond at first contact was settled
  };
  struct PairOutput {
    bool active = false;
    ContactGeometry geometry;
    Eigen::Vector3d forcePoint = Eigen::Vector3d::Zero();  // world frame [m]
    Eigen::Vector3d armA = Eigen::Vector3d::Zero(), armB = Eigen::Vector3d::Zero();  // force point - centroids [m]
    double volume = 0, area = 0;
    JointForce force;
    bool bondBroke = false;  // a face pair's bond failed this step (recorded in brokenBonds_)
  };
  // The strength of the plane A and B touch along (faces best aligned with
  // the normal, made by the same plane), or nullptr.
  const JointStrength* sharedPlaneStrength(int a, int b, const Eigen::Vector3d& normal) const;

  void requireTimeStep() const;
  std::string blockName(int b) const;
  std::string pairName(int a, int b) const;
  void updateJoints();
  void kick(double halfStep, bool implicitGyroscopic);
  void drift(double dt);
  void computeForces(double elapsed);  // elapsed: time the shear slip accumulates over [s]
  void updateWorldGeometry();
  void updatePairs();
  // Each block's pairs in pair order (incidences), rebuilt when the pair list changes.
  void updateIncidences();
  void sumForces();
  void detectAndLaw(std::size_t pair, double elapsed);
  void checkFinite() const;
  // A contact deeper than half the smaller block: refused, naming the pair
  // (placed inside each other at step 0, or a blow-up later).
  void checkOverlaps() const;
  // The planes of `block` in a frame whose origin is `origin` (world axes);
  // the offsets go to `offsets`, the normals are the world normals.
  PlaneSpan planesAround(int block, const Eigen::Vector3d& origin, std::vector<double>& offsets) const;
  Eigen::Vector3d angularVelocityWorld(int block) const;

  BlockSystemSettings settings_;
  std::vector<BlockShape> shapes_;
  std::vector<BlockMaterial> materials_;
  std::vector<JointProperties> joints_;  // materials x materials
  std::vector<JointStrength> setStrengths_;  // per rock mass joint set
  JointStrength intactStrength_;             // of fictitious faces
  bool faceTagged_ = false;                  // some shape has face tags
  std::set<std::pair<int, int>> brokenBonds_;  // block pairs whose face bond failed

  // Per block.
  std::vector<int> shapeIndex_, materialIndex_;
  std::vector<char> fixed_;
  std::vector<long long> blockIds_;  // names of the blocks in messages; empty: their indices
  std::vector<double> mass_;
  std::vector<Eigen::Vector3d> inertia_;  // principal moments [kg m^2]
  std::vector<Eigen::Vector3d> position_, velocity_, omegaBody_, force_, torque_;
  std::vector<Eigen::Quaterniond> orientation_;
  // World-frame plane normals and turned corners of every block, refreshed after each drift.
  std::vector<int> planeStart_;
  std::vector<Eigen::Vector3d> worldNormals_;
  std::vector<int> vertexStart_;
  std::vector<Eigen::Vector3d> turnedCorners_;  // R * body-frame corner: the world's axes, origin at the centroid
  std::vector<Aabb> boxes_;

  CgridCollider collider_;
  PairList pairs_;
  std::vector<PairState> pairState_;
  std::vector<PairOutput> pairOut_;
  // Forces are summed per block (in parallel) over the block's pairs in
  // ascending pair order: the same additions in the same order as one serial
  // pass over the pairs, so the sums do not depend on the thread count.
  // incidence = 2 x pair + (1 when the block is the pair's second, B).
  std::vector<int> incidenceStart_, incidences_;
  bool incidencesCurrent_ = false;

  bool forcesCurrent_ = false;
  bool autoMargin_ = false;  // verlet margin chosen from the blocks (recomputed when blocks are added)
  int marginBlocks_ = -1;    // block count the margin was chosen for
  std::vector<std::string> pairError_;  // an exception met inside the parallel pair loop
  long long iteration_ = 0;
  double time_ = 0;
};

}  // namespace rockscour::dem
