#pragma once
// Orchestration of the D3Q27 fluid in lattice units: owns the fields, picks
// the kernel specialised for the scene (collision model, forcing, LES,
// walls), advances time and catches divergence at the step it happens.
// Physical units are handled by LatticeUnits; output by FluidOutput.
#include <array>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "pkg/lbm/Boundary.hpp"
#include "pkg/lbm/FluidParameters.hpp"
#include "pkg/lbm/FluidProbes.hpp"
#include "pkg/lbm/Inflow.hpp"
#include "pkg/lbm/LatticeViews.hpp"
#include "pkg/lbm/MrtSuga.hpp"
#include "pkg/lbm/PartialSaturation.hpp"
#include "pkg/lbm/PrefetchTuning.hpp"
#include "pkg/lbm/StreamCollideKernel.hpp"

namespace rockscour::lbm {

enum class CollisionModel { BGK, MRT };

// What a name of the `collision` / `solid_weighting` parameter stands for (refuses other names).
inline CollisionModel collisionModelNamed(std::string_view name) {
  kFluidParameters.at("collision").choiceIndex(name, "collision");
  return name == "bgk" ? CollisionModel::BGK : CollisionModel::MRT;
}
inline SolidWeighting solidWeightingNamed(std::string_view name) {
  kFluidParameters.at("solid_weighting").choiceIndex(name, "solid_weighting");
  return name == "linear" ? SolidWeighting::Linear : SolidWeighting::Holdych;
}
inline SolidOperator solidOperatorNamed(std::string_view name) {
  kFluidParameters.at("solid_operator").choiceIndex(name, "solid_operator");
  return name == "superposition"       ? SolidOperator::Superposition
         : name == "solid_bounce_back" ? SolidOperator::SolidBounceBack
                                       : SolidOperator::BounceBack;
}

// divergence_check_every when None: every step where reading the flags is
// free, every 100 steps where each read waits for a GPU.
inline constexpr long long kDefaultCheckEvery = kFieldsOnHost ? 1 : 100;

struct FluidSettings {
  LatticeShape shape;
  CollisionModel collision = collisionModelNamed(kFluidParameters.at("collision").choice(0));
  double tau = 0.6;                     // relaxation time of the molecular viscosity [-]
  bool les = kFluidParameters.at("les").number != 0;  // WALE subgrid model on/off
  double cWale = kFluidParameters.at("c_wale").number;  // WALE constant Cw [-]
  std::array<double, 3> gravity{0, 0, 0};  // body acceleration the lattice is driven by [lattice]
  // Gravity carried as the hydrostatic pressure rho g.x instead of by the
  // lattice (hydrostatics = 'superposed'; non-periodic axes only) [lattice].
  std::array<double, 3> hydrostaticGravity{0, 0, 0};
  BoxBoundaries<Real> box;              // face rules, default all periodic
  MrtSuga<Real>::Rates mrtRates;        // Suga et al. 2015 defaults
  // largest wall/inflow/initial Mach number |u| sqrt(3) accepted, warned past in a run [-]
  double maxMach = kFluidParameters.at("max_mach").number;
  double stopMach = kFluidParameters.at("stop_mach").number;  // lattice Mach number that stops a run [-]
  double densityMax = 1e3;  // density [lattice] that stops a run (DivergenceError) [-]
  long long checkEvery = kDefaultCheckEvery;  // steps between reads of the divergence and Mach flags
  SolidWeighting solidWeighting = solidWeightingNamed(kFluidParameters.at("solid_weighting").choice(0));  // moving solids' B(eps, tau)
  SolidOperator solidOperator = solidOperatorNamed(kFluidParameters.at("solid_operator").choice(0));
  std::string prefetch = kFluidParameters.at("prefetch").choice(0);  // PrefetchTuner's setting
  Spelling spelling = Spelling::Python;  // how refusals name the parameters: as the caller spells them
};

// Thrown by step() when a cell's density or velocity runs away.
class DivergenceError : public std::runtime_error {
 public:
  DivergenceError(const std::string& what, long long step, std::array<int, 3> cell)
      : std::runtime_error(what), step(step), cell(cell) {}
  long long step;
  std::array<int, 3> cell;
};

// Which compiled kernel runs; chosen from the scene, overridable for benchmarks.
struct KernelVariant {
  bool forcing = false, les = false, walls = false;
};

class FluidLattice {
 public:
  explicit FluidLattice(const FluidSettings& settings);

  const FluidSettings& settings() const { return settings_; }
  const LatticeShape& shape() const { return settings_.shape; }
  long long stepCount() const { return steps_; }
  // The software prefetch plan the kernel runs now, and how it was chosen.
  const PrefetchTuner& prefetchTuner() const { return prefetch_; }

  // Cells flagged non-zero become fixed solid obstacles (x fastest order).
  void setSolidCells(const std::vector<std::uint8_t>& solid);
  // Equilibrium state from density (cells) and velocity (3 x cells, component-major).
  void initialise(const std::vector<Real>& rho, const std::vector<Real>& velocity);
  void initialiseUniform(double rho, std::array<double, 3> velocity);

  void setGravity(std::array<double, 3> g);
  void setFace(int face, const FaceRule<Real>& rule);
  // A velocity inlet on part of face `face` (Inflow.hpp): velocity per face
  // cell (face cells x 3 [lattice]), the patch's cells (1 = inside); the
  // face's own rule holds outside the patch. `where` starts refusals.
  void setInflowPatch(int face, const std::vector<double>& velocity, const std::vector<std::uint8_t>& inside,
                      const InflowSchedule& schedule, const std::string& where);
  void clearInflowPatch(int face);
  bool hasInflowPatch(int face) const { return inflow_.present(face); }
  std::vector<Real> inflowFluctuation(int face) const;
  void setInflowFluctuation(int face, const std::vector<Real>& values);
  // Time factor of face `face`'s patch at the current time.
  double inflowFactor(int face) const;

  // Samplers (FluidProbes.hpp) run after every step whose count is a
  // multiple of their `every`, until detached.
  void attach(std::shared_ptr<FluidSampler> sampler);
  void detach(const FluidSampler* sampler);

  // Advance n steps; throws DivergenceError naming the step and cell.
  // The first step in which a cell's Mach number passes max_mach leaves a
  // warning (once per initial state), taken by takeMachWarning(). The flags
  // are read after every step whose count is a multiple of settings().checkEvery.
  void step(long long n = 1);
  // Read the flags now: throws DivergenceError for the earliest step since the
  // last read in which a cell diverged; sets the pending Mach warning.
  void checkDivergence();
  // The pending running-Mach warning (step, cell, Mach), or "" ; cleared.
  std::string takeMachWarning();

  // Density (cells) and velocity (3 x cells) at the current time, on the host.
  void macroscopic(std::vector<Real>& rho, std::vector<Real>& velocity) const;
  std::vector<Real> eddyViscosity() const;  // empty unless LES is on
  // Hydrostatic pressure rho g_h.x of settings().hydrostaticGravity per cell
  // (x from the grid's lower corner, rho = 1) [lattice]; empty without it.
  std::vector<double> hydrostaticPressure() const;
  // Post-collision populations (27 x cells): f, or with zeroCentred the
  // stored g = f - w, which round-trips bit-exactly (checkpoints).
  std::vector<Real> populations(bool zeroCentred = false) const;
  // With LES, the velocity (3 x cells) the next step's WALE gradient reads;
  // empty without LES. A bitwise restart with LES needs it besides the populations.
  std::vector<Real> lesVelocity() const;
  void setPopulations(const std::vector<Real>& f, long long stepCount, bool zeroCentred = false,
                      const std::vector<Real>* lesVelocity = nullptr);
  std::vector<std::uint8_t> cellKinds() const;
  double totalMass() const;

  // Moving solids (PartialSaturation.hpp), lattice units. The coverage lists
  // the covered cells, distinct and ascending, with kSolidsPerCell (body, fraction) slots each
  // (body -1: unused); bodyCount sizes the motion and load arrays. An empty
  // coverage compiles the fluid kernel without its partially saturated hook.
  // `buried` (one flag per covered cell, or empty: none) marks cells whose
  // neighbours are all covered: their populations are reset to the solids'
  // equilibrium (PartialSaturation.hpp).
  void setSolidCoverage(const std::vector<long long>& cells, const std::vector<int>& bodies,
                        const std::vector<Real>& fractions, int bodyCount,
                        const std::vector<std::uint8_t>& buried = {});
  // Centre (cell coordinates: cell (i, j, k) is centred at (i, j, k)),
  // velocity and angular velocity of every body, bodyCount x 3 each.
  void setSolidMotion(const std::vector<double>& centres, const std::vector<double>& velocities,
                      const std::vector<double>& spins);
  // Force and torque (about the centre) on every body, bodyCount x 6, summed
  // over the steps since resetSolidLoads(); solidLoadSteps() counts them.
  std::vector<double> solidLoads() const;
  long long solidLoadSteps() const { return loadSteps_; }
  void resetSolidLoads();
  long long coveredCells() const { return coveredCount_; }
  // Momentum sum c f of the fluid cells' stored (post-collision) populations.
  std::array<double, 3> totalMomentum() const;

  // The stored (post-collision) populations and cell kinds on the device,
  // for sampling kernels (FluidProbes.hpp).
  ConstPopulationView populationView() const { return fSrc_; }
  Kokkos::View<const std::uint8_t*, MemSpace> cellKindView() const { return kinds_; }

  KernelVariant variant() const { return variant_; }
  // Benchmarks only: run a more general kernel than the scene needs.
  void forceVariant(KernelVariant v);
  // Benchmarks only: step the same lattice with its moving solids left out
  // (the coupling's cost, measured on the same memory as the fluid's).
  void suspendSolids(bool suspended) { solidsSuspended_ = suspended; }

 private:
  void validate() const;
  void classifyCells();
  KernelVariant sceneVariant() const;
  template <class Collision, bool... Chosen>
  void launchSelected();
  template <class Collision, bool Forcing, bool LES, bool Walls>
  void launch();
  template <class Kernel>
  void configureFluidKernel(Kernel& k) const;
  void allocateVelocityFields();
  // Outlet densities follow the hydrostatic profile of the gravity the
  // lattice carries along non-periodic axes (FaceRule::densityGradient).
  void updateOutletProfiles();
  // Density and speed [lattice] of one cell's stored state, the velocity as
  // velocity() reports it.
  void cellState(long long cell, double& rho, double& speed) const;
  std::array<int, 3> cellCoordinates(long long cell) const;

  FluidSettings settings_;
  PopulationView<Real> fSrc_, fDst_;
  CellKindView kinds_;
  CellKindView lineInterior_;  // per x-line: cells 1..nx-2 all FluidInterior
  std::vector<std::uint8_t> solidHost_;
  VectorFieldView<Real> velocityOld_, velocityNew_;
  ScalarFieldView<Real> eddyViscosity_;
  CellIndexFlag firstDiverged_;  // earliest (step, cell) diverged since the last read, keyed as the kernel keys it
  CellIndexFlag firstFast_;      // the same for cells past max_mach
  bool machWarned_ = false;     // warned since the initial state
  std::string machWarning_;     // pending, see takeMachWarning
  SolidCoverageViews<Real> coverage_;  // read-only views of the five below
  Kokkos::View<int*, MemSpace> lineStartView_;
  Kokkos::View<long long*, MemSpace> coveredCellsView_;
  Kokkos::View<int**, Kokkos::LayoutRight, MemSpace> coveringBodiesView_;
  Kokkos::View<Real**, Kokkos::LayoutRight, MemSpace> solidFractionsView_;
  Kokkos::View<std::uint8_t*, MemSpace> buriedView_;
  long long coveredCount_ = 0;  // entries of the views in use
  RigidMotionViews<Real> motion_;
  int solidBodies_ = 0;
  std::vector<int> lineStartHost_;  // scratch of setSolidCoverage: first entry of each x-line
  // With moving solids on host threads, thread t steps x-lines solidParts_[t]
  // .. solidParts_[t + 1] - 1 (setSolidCoverage: parts of about equal cost).
  std::vector<long long> solidParts_;
  // mutable: solidLoads() sums the scatter copies into loadSum_ when read.
  mutable SolidLoadView loadSum_;
  mutable SolidLoadScatter loadScatter_;
  long long loadSteps_ = 0;
  bool solidsSuspended_ = false;
  InflowDrivers inflow_;
  std::vector<std::shared_ptr<FluidSampler>> samplers_;
  RunningStatistics fusedStatistics_;  // active only while a step's kernel takes a sample
  KernelVariant variant_;
  bool variantForced_ = false;
  PrefetchTuner prefetch_;
  long long steps_ = 0;
};

}  // namespace rockscour::lbm
