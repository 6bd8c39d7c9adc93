#include "pkg/lbm/FluidLattice.hpp"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <sstream>
#include <type_traits>

#include "pkg/common/AvailableMemory.hpp"
#include "pkg/common/HugePages.hpp"
#include "pkg/common/Pack.hpp"
#include "pkg/common/Require.hpp"
#include "pkg/lbm/BgkCollision.hpp"
#include "pkg/lbm/FluidStepLaunch.hpp"
#include "pkg/lbm/FieldKernels.hpp"

namespace rockscour::lbm {

namespace {

constexpr long long noCell = LLONG_MAX;
const char* faceNames[numFaces] = {"x-", "x+", "y-", "y+", "z-", "z+"};

using HostRange = launch_detail::CellRange;  // FluidStepLaunch.hpp
// Host-side loops over host data (std::vector, host mirrors), on the host's threads.
using HostLoop = Kokkos::RangePolicy<Kokkos::DefaultHostExecutionSpace, Kokkos::IndexType<long long>>;

template <class View>
auto toHost(const View& v) {
  return Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v);
}

// Populations in host memory ask for huge pages (pkg/common/HugePages.hpp)
// before their first touch, which is the zero fill here. Measured on AMD EPYC
// (AVX2), 128^3, the two kinds of lattice alternating in one process, 20 pairs:
// 2 threads 4-7 % faster (median; BGK quartiles 0.99-1.13), 1 thread the same.
PopulationView<Real> allocatePopulations(const std::string& label, long long rowLength) {
  PopulationView<Real> f(Kokkos::view_alloc(label, Kokkos::WithoutInitializing), d3q27::Q, rowLength);
  if constexpr (Kokkos::SpaceAccessibility<Kokkos::HostSpace, MemSpace>::accessible)
    adviseHugePages(f.data(), f.span() * sizeof(Real));
  Kokkos::deep_copy(f, Real(0));
  return f;
}

}  // namespace

FluidLattice::FluidLattice(const FluidSettings& settings) : settings_(settings) {
  validate();
  const long long n = settings_.shape.cells();
  const long long rowLength = populationRowLength(n, int(sizeof(Real)));
  fSrc_ = allocatePopulations("f_src", rowLength);
  fDst_ = allocatePopulations("f_dst", rowLength);
  kinds_ = CellKindView("cell_kinds", n);
  solidHost_.assign(n, 0);
  firstDiverged_ = CellIndexFlag("first_diverged");
  Kokkos::deep_copy(firstDiverged_, noCell);
  firstFast_ = CellIndexFlag("first_fast");
  Kokkos::deep_copy(firstFast_, noCell);
  classifyCells();
  variant_ = sceneVariant();
  const bool mrt = settings_.collision == CollisionModel::MRT;
  prefetch_ = PrefetchTuner(settings_.prefetch, 2.0 * double(rowLength) * d3q27::Q * sizeof(Real),
                            std::string(mrt ? "mrt" : "bgk") + " | pack " +
                                std::to_string(packBytes(mrt ? MrtSuga<Real>::packBytes : BgkCollision<Real>::packBytes)) +
                                " B");
  updateOutletProfiles();
  if (settings_.les) allocateVelocityFields();
  initialiseUniform(1.0, {0, 0, 0});
}

void FluidLattice::updateOutletProfiles() {
  for (int face = 0; face < numFaces; ++face)
    for (int a = 0; a < 3; ++a)
      settings_.box.face[face].densityGradient[a] =
          Real(settings_.box.periodic(a) ? 0.0 : 3.0 * settings_.gravity[a]);
}

void FluidLattice::setInflowPatch(int face, const std::vector<double>& velocity,
                                  const std::vector<std::uint8_t>& inside, const InflowSchedule& schedule,
                                  const std::string& where) {
  require(face >= 0 && face < numFaces, "face index must be 0..5");
  inflow_.set(face, settings_.shape, velocity, inside, schedule, settings_.maxMach, where, settings_.box);
  settings_.box.patch[face].amplitude = Real(schedule.factor(double(steps_)));
}

void FluidLattice::clearInflowPatch(int face) {
  require(face >= 0 && face < numFaces, "face index must be 0..5");
  inflow_.clear(face, settings_.box);
}

std::vector<Real> FluidLattice::inflowFluctuation(int face) const {
  require(face >= 0 && face < numFaces, "face index must be 0..5");
  return inflow_.fluctuation(face);
}

void FluidLattice::setInflowFluctuation(int face, const std::vector<Real>& values) {
  require(face >= 0 && face < numFaces, "face index must be 0..5");
  inflow_.setFluctuation(face, values);
}

double FluidLattice::inflowFactor(int face) const {
  require(face >= 0 && face < numFaces, "face index must be 0..5");
  return inflow_.present(face) ? inflow_.schedule(face).factor(double(steps_)) : 1.0;
}

void FluidLattice::attach(std::shared_ptr<FluidSampler> sampler) {
  require(sampler != nullptr, "attach: no sampler");
  sampler->requireGrid(*this);
  for (const auto& s : samplers_)
    if (s == sampler) return;
  samplers_.push_back(std::move(sampler));
}

void FluidLattice::detach(const FluidSampler* sampler) {
  samplers_.erase(std::remove_if(samplers_.begin(), samplers_.end(),
                                 [&](const auto& s) { return s.get() == sampler; }),
                  samplers_.end());
}

void FluidLattice::validate() const {
  const auto& s = settings_;
  kFluidParameters.at("prefetch").choiceIndex(s.prefetch, "prefetch");
  require(s.shape.nx >= 1 && s.shape.ny >= 1 && s.shape.nz >= 1,
          "grid shape must be at least 1 cell along every axis");
  // 2^36 cells would already need 32 TB of populations; the bound keeps
  // every index and byte count far inside 64 bits.
  require(double(s.shape.nx) * s.shape.ny * s.shape.nz <= double(1LL << 36),
          "grid shape has more than 2^36 cells");
  // What the constructor allocates per cell: two population sets, the cell
  // kinds, the host solid mask, the initial density and velocity, and with
  // LES two velocity fields and the eddy viscosity. Checked first: with
  // overcommit a grid too big is "allocated" and the process killed later.
  const double perCell = 2.0 * d3q27::Q * sizeof(Real) + sizeof(CellKindView::value_type) + 1 +
                         4.0 * sizeof(Real) + (s.les ? 7.0 * sizeof(Real) : 0.0);
  const double need = perCell * double(s.shape.cells());
  // Host memory only: a device back-end's Views live in the device's memory.
  const std::uint64_t available =
      Kokkos::SpaceAccessibility<Kokkos::HostSpace, MemSpace>::accessible ? availableMemoryBytes() : 0;
  require(available == 0 || need <= double(available),
          "grid shape (" + std::to_string(s.shape.nx) + ", " + std::to_string(s.shape.ny) + ", " +
              std::to_string(s.shape.nz) + ") needs about " + bytesText(need) + " (" +
              std::to_string(int(perCell)) + " bytes per cell), more than the " + bytesText(double(available)) +
              " of memory available now: use fewer cells (a coarser dx or a smaller domain)");
  require(std::isfinite(s.tau) && s.tau > 0.5,
          "tau = " + std::to_string(s.tau) +
              " is not allowed: the relaxation time must be finite and > 0.5 "
              "(lattice viscosity (tau - 1/2)/3 must be positive)");
  // Named as the caller spells them (FluidSettings::spelling: a FluidEngine's camelCase).
  const Spelling spelling = s.spelling;
  const auto name = [&](const char* n) { return kFluidParameters.at(n).spelled(spelling); };
  for (double g : s.gravity) require(std::isfinite(g), name("gravity") + " must be finite");
  for (int a = 0; a < 3; ++a) {
    require(std::isfinite(s.hydrostaticGravity[a]), name("gravity") + " must be finite");
    require(s.hydrostaticGravity[a] == 0.0 || !s.box.periodic(a),
            "hydrostatic gravity along periodic axis " + std::string(1, "xyz"[a]) +
                ": a periodic axis has no hydrostatic pressure difference, its gravity must drive the lattice");
  }
  kFluidParameters.check("c_wale", s.cWale, spelling);
  kFluidParameters.check("max_mach", s.maxMach, spelling);
  kFluidParameters.at("stop_mach").checkAbove(s.stopMach, s.maxMach, name("stop_mach"), spelling);
  kFluidParameters.check("divergence_check_every", double(s.checkEvery), spelling);
  const std::string faces = name("boundaries") + ": ";
  {
    std::ostringstream density;
    density << "divergence_density_max = " << s.densityMax << " must be finite and > 1";
    require(std::isfinite(s.densityMax) && s.densityMax > 1, density.str());
  }
  for (int a = 0; a < 3; ++a) {
    const bool lo = s.box.face[2 * a].type == FaceType::Periodic;
    const bool hi = s.box.face[2 * a + 1].type == FaceType::Periodic;
    require(lo == hi, faces + "face " + faceNames[lo ? 2 * a : 2 * a + 1] +
                          " is periodic but " + faceNames[lo ? 2 * a + 1 : 2 * a] +
                          " is not: periodic faces come in pairs");
  }
  for (int face = 0; face < numFaces; ++face) {
    const auto& r = s.box.face[face];
    double u2 = 0;
    for (double v : r.velocity) {
      require(std::isfinite(v), faces + "velocity of face " + faceNames[face] + " must be finite");
      u2 += v * v;
    }
    const double mach = std::sqrt(3.0 * u2);
    require(mach <= s.maxMach, faces + "face " + faceNames[face] + " velocity has lattice Mach " +
                                   std::to_string(mach) + " > " + name("max_mach") + " = " +
                                   std::to_string(s.maxMach) + " (compressibility error grows as Ma^2; lower " +
                                   name("dt") + " or the velocity)");
    require(std::isfinite(r.density) && r.density > 0,
            faces + "outlet density of face " + faceNames[face] + " must be finite and > 0");
  }
}

void FluidLattice::allocateVelocityFields() {
  if (velocityOld_.extent(0)) return;
  const long long n = settings_.shape.cells();
  velocityOld_ = VectorFieldView<Real>("velocity_old", 3, n);
  velocityNew_ = VectorFieldView<Real>("velocity_new", 3, n);
  eddyViscosity_ = ScalarFieldView<Real>("eddy_viscosity", n);
}

void FluidLattice::classifyCells() {
  const LatticeShape& sh = settings_.shape;
  std::vector<std::uint8_t> kinds(sh.cells(), FluidInterior);
  for (int z = 0; z < sh.nz; ++z)
    for (int y = 0; y < sh.ny; ++y)
      for (int x = 0; x < sh.nx; ++x) {
        const long long cell = sh.index(x, y, z);
        if (solidHost_[cell]) {
          kinds[cell] = SolidCell;
          continue;
        }
        const int here[3] = {x, y, z};
        for (int q = 0; q < d3q27::Q && kinds[cell] == FluidInterior; ++q) {
          int s[3];
          bool outside = false;
          for (int a = 0; a < 3; ++a) {
            s[a] = here[a] - d3q27::c(q, a);
            const int n = sh.extent(a);
            if (s[a] >= 0 && s[a] < n) continue;
            if (settings_.box.periodic(a)) s[a] = (s[a] + n) % n;
            else outside = true;
          }
          if (outside || solidHost_[sh.index(s[0], s[1], s[2])]) kinds[cell] = FluidBoundary;
        }
      }
  auto host = Kokkos::create_mirror_view(kinds_);
  for (long long i = 0; i < sh.cells(); ++i) host(i) = kinds[i];
  Kokkos::deep_copy(kinds_, host);
  if (!lineInterior_.extent(0)) lineInterior_ = CellKindView("line_interior", (long long)sh.ny * sh.nz);
  auto lines = Kokkos::create_mirror_view(lineInterior_);
  for (long long line = 0; line < (long long)sh.ny * sh.nz; ++line) {
    bool interior = true;
    for (int x = 1; x + 1 < sh.nx && interior; ++x) interior = kinds[line * sh.nx + x] == FluidInterior;
    lines(line) = interior;
  }
  Kokkos::deep_copy(lineInterior_, lines);
}

KernelVariant FluidLattice::sceneVariant() const {
  KernelVariant v;
  for (double g : settings_.gravity) v.forcing |= g != 0.0;
  v.les = settings_.les;
  for (int f = 0; f < numFaces; ++f) v.walls |= settings_.box.face[f].type != FaceType::Periodic;
  for (auto s : solidHost_) v.walls |= s != 0;
  return v;
}

void FluidLattice::forceVariant(KernelVariant v) {
  const KernelVariant need = sceneVariant();
  require((v.forcing || !need.forcing) && (v.les || !need.les) && (v.walls || !need.walls),
          "a forced kernel variant must include every feature the scene uses");
  variant_ = v;
  variantForced_ = true;
  if (v.les) {
    allocateVelocityFields();
    setPopulations(populations(true), steps_, true);  // fills the velocity fields
  }
}

void FluidLattice::setSolidCells(const std::vector<std::uint8_t>& solid) {
  require((long long)solid.size() == shape().cells(),
          "solid mask has " + std::to_string(solid.size()) + " entries, the grid has " +
              std::to_string(shape().cells()) + " cells");
  // Cells that change kind get a consistent state: newly opened cells start
  // at rest at the reference density (post-collision form feq + S/2 in f - w),
  // newly closed ones store zero velocity for the WALE gradient.
  std::vector<Real> g = populations(true);
  const long long n = shape().cells();
  bool opened = false;
  for (long long i = 0; i < n; ++i) {
    if (!solidHost_[i] || solid[i]) continue;
    opened = true;
    for (int q = 0; q < d3q27::Q; ++q) {
      double cg = 0;
      for (int a = 0; a < 3; ++a) cg += d3q27::c(q, a) * settings_.gravity[a];
      g[q * n + i] = Real(0.5 * 3.0 * d3q27::weight<double>(q) * cg);  // Guo source at u = 0
    }
  }
  solidHost_ = solid;
  for (auto& v : solidHost_) v = v ? 1 : 0;
  if (opened) setPopulations(g, steps_, true);
  if (velocityOld_.extent(0)) {
    auto uOld = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), velocityOld_);
    for (long long i = 0; i < n; ++i)
      if (solidHost_[i])
        for (int a = 0; a < 3; ++a) uOld(a, i) = 0;
    Kokkos::deep_copy(velocityOld_, uOld);
    Kokkos::deep_copy(velocityNew_, uOld);
  }
  classifyCells();
  if (!variantForced_) variant_ = sceneVariant();
  else variant_.walls = variant_.walls || sceneVariant().walls;
}

std::vector<double> FluidLattice::hydrostaticPressure() const {
  const auto& g = settings_.hydrostaticGravity;
  if (g[0] == 0.0 && g[1] == 0.0 && g[2] == 0.0) return {};
  const LatticeShape& s = settings_.shape;
  std::vector<double> p(std::size_t(s.cells()));
  std::size_t i = 0;
  for (int z = 0; z < s.nz; ++z)
    for (int y = 0; y < s.ny; ++y)
      for (int x = 0; x < s.nx; ++x) p[i++] = g[0] * (x + 0.5) + g[1] * (y + 0.5) + g[2] * (z + 0.5);
  return p;
}

void FluidLattice::setGravity(std::array<double, 3> g) {
  for (double v : g) require(std::isfinite(v), "gravity must be finite");
  settings_.gravity = g;
  updateOutletProfiles();
  const KernelVariant need = sceneVariant();
  if (!variantForced_) variant_ = need;
  else variant_.forcing = variant_.forcing || need.forcing;
}

void FluidLattice::setFace(int face, const FaceRule<Real>& rule) {
  require(face >= 0 && face < numFaces, "face index must be 0..5");
  FluidSettings trial = settings_;
  trial.box.face[face] = rule;
  std::swap(trial, settings_);
  try {
    validate();
  } catch (...) {
    std::swap(trial, settings_);
    throw;
  }
  if (rule.type == FaceType::Periodic) inflow_.clear(face, settings_.box);
  updateOutletProfiles();
  classifyCells();
  if (!variantForced_) variant_ = sceneVariant();
  else variant_.walls = variant_.walls || sceneVariant().walls;
}

void FluidLattice::initialiseUniform(double rho, std::array<double, 3> velocity) {
  const long long n = shape().cells();
  std::vector<Real> r(n, Real(rho)), u(3 * n);
  for (int a = 0; a < 3; ++a)
    for (long long i = 0; i < n; ++i) u[a * n + i] = Real(velocity[a]);
  initialise(r, u);
}

void FluidLattice::initialise(const std::vector<Real>& rho, const std::vector<Real>& velocity) {
  const long long n = shape().cells();
  require((long long)rho.size() == n, "initial density must have one value per cell");
  require((long long)velocity.size() == 3 * n, "initial velocity must have 3 values per cell");
  Kokkos::View<Real*, MemSpace> rhoView("rho0", n);
  VectorFieldView<Real> uView("u0", 3, n);
  auto rhoHost = Kokkos::create_mirror_view(rhoView);
  auto uHost = Kokkos::create_mirror_view(uView);
  // The messages are built only for a cell that fails (built for every cell,
  // five per cell, they took about 5 % of a 40-step coupled run's samples at
  // 128 x 128 x 64 in perf).
  for (long long i = 0; i < n; ++i) {
    if (!(std::isfinite(rho[i]) && rho[i] > 0))
      require(false, "initial density must be finite and > 0 (cell " + std::to_string(i) + ")");
    rhoHost(i) = rho[i];
    double u2 = 0;
    for (int a = 0; a < 3; ++a) {
      const Real v = solidHost_[i] ? Real(0) : velocity[a * n + i];
      if (!std::isfinite(v)) require(false, "initial velocity must be finite (cell " + std::to_string(i) + ")");
      uHost(a, i) = v;
      u2 += double(v) * v;
    }
    if (!(std::sqrt(3 * u2) <= settings_.maxMach))
      require(false, "initial velocity in cell " + std::to_string(i) + " has lattice Mach " +
                         std::to_string(std::sqrt(3 * u2)) + " > max_mach = " + std::to_string(settings_.maxMach));
  }
  Kokkos::deep_copy(rhoView, rhoHost);
  Kokkos::deep_copy(uView, uHost);
  InitialiseEquilibrium<Real> init{fSrc_, rhoView, uView, {}};
  for (int a = 0; a < 3; ++a) init.gravity[a] = Real(settings_.gravity[a]);
  Kokkos::parallel_for("lbm_initialise", HostRange(0, n), init);
  Kokkos::deep_copy(fDst_, fSrc_);
  if (velocityOld_.extent(0)) {
    Kokkos::deep_copy(velocityOld_, uView);
    Kokkos::deep_copy(velocityNew_, uView);
    Kokkos::deep_copy(eddyViscosity_, Real(0));
  }
  Kokkos::deep_copy(firstDiverged_, noCell);
  Kokkos::deep_copy(firstFast_, noCell);
  machWarned_ = false;  // a new initial state: a new run to watch
  machWarning_.clear();
  steps_ = 0;
}

void FluidLattice::step(long long n) {
  for (long long i = 0; i < n; ++i) {
    inflow_.prepareStep(steps_, settings_.box);
    // The first fused statistics due at this step are taken by the fluid kernel itself.
    const FluidSampler* fused = nullptr;
    for (const auto& s : samplers_) {
      auto* stats = dynamic_cast<FluidStatistics*>(s.get());
      if (stats && stats->fused() && (steps_ + 1) % s->every() == 0) {
        fusedStatistics_ = stats->beginSample(steps_ + 1);
        fused = s.get();
        break;
      }
    }
    const bool trial = prefetch_.timesNextStep();  // a prefetch plan on trial: time the kernel alone
    const auto start = std::chrono::steady_clock::now();
    if (settings_.collision == CollisionModel::MRT) launchSelected<MrtSuga<Real>>();
    else launchSelected<BgkCollision<Real>>();
    if (trial) Kokkos::fence();
    prefetch_.stepped(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    fusedStatistics_.active = false;
    ++steps_;
    if (steps_ % settings_.checkEvery == 0) checkDivergence();
    for (const auto& s : samplers_)
      if (s.get() != fused && steps_ % s->every() == 0) s->sample(*this);
  }
}

std::string FluidLattice::takeMachWarning() {
  std::string w;
  w.swap(machWarning_);
  return w;
}

std::array<int, 3> FluidLattice::cellCoordinates(long long cell) const {
  const LatticeShape& sh = settings_.shape;
  return {int(cell % sh.nx), int((cell / sh.nx) % sh.ny), int(cell / ((long long)sh.nx * sh.ny))};
}

void FluidLattice::cellState(long long cell, double& rho, double& speed) const {
  // The kernel flags a cell while pulling populations of the step that just
  // ran; the stored state is that step's result (collisions keep rho and j,
  // forcing shifts j by the step's force: j/rho - g/2 is the velocity it saw).
  auto fCell = Kokkos::subview(fSrc_, Kokkos::ALL, cell);
  auto fHost = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), fCell);
  rho = 1;  // zero-centred storage
  double j[3] = {0, 0, 0};
  for (int q = 0; q < d3q27::Q; ++q) {
    rho += fHost(q);
    for (int a = 0; a < 3; ++a) j[a] += d3q27::c(q, a) * fHost(q);
  }
  double u2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double ua = j[a] / rho - 0.5 * settings_.gravity[a];
    u2 += ua * ua;
  }
  speed = std::sqrt(u2);
}

void FluidLattice::checkDivergence() {
  long long bad = noCell, fast = noCell;
  Kokkos::deep_copy(bad, firstDiverged_);
  if (!machWarned_) Kokkos::deep_copy(fast, firstFast_);
  const long long cells = settings_.shape.cells();
  // When a flag was raised, and how the stored state (this step's) looks there.
  auto describe = [&](long long key, std::ostringstream& msg, long long& step, std::array<int, 3>& ijk) {
    step = key / cells + 1;
    ijk = cellCoordinates(key % cells);
    double rho, speed;
    cellState(key % cells, rho, speed);
    msg << " at step " << step << " in cell (" << ijk[0] << ", " << ijk[1] << ", " << ijk[2] << ")";
    if (step != steps_)
      msg << " (found at step " << steps_ << ": "
          << kFluidParameters.at("divergence_check_every").spelled(settings_.spelling) << " = " << settings_.checkEvery
          << "; the state below is step " << steps_ << "'s)";
    return std::pair<double, double>{rho, speed};
  };
  long long step;
  std::array<int, 3> ijk;
  if (fast != noCell) {
    machWarned_ = true;
    std::ostringstream msg;
    msg << "fluid faster than max_mach = " << settings_.maxMach;
    const auto [rho, speed] = describe(fast, msg, step, ijk);
    msg << ": lattice Mach " << std::sqrt(3.0) * speed
        << " (compressibility error grows as Ma^2; warned once). The run stops past stop_mach = "
        << settings_.stopMach << ". Lower the velocity or time step (u_lattice, dt).";
    machWarning_ = msg.str();
  }
  if (bad == noCell) return;
  std::ostringstream msg;
  msg << "fluid diverged";
  const auto [rho, speed] = describe(bad, msg, step, ijk);
  msg << ": density " << rho << ", speed " << speed << " = lattice Mach " << std::sqrt(3.0) * speed
      << " (lattice units; limits: 0 < density < divergence_density_max = " << settings_.densityMax
      << ", Mach < stop_mach = " << settings_.stopMach
      << "). Lower the velocity or time step, raise tau (viscosity), or enable LES.";
  throw DivergenceError(msg.str(), step, ijk);
}

void FluidLattice::macroscopic(std::vector<Real>& rho, std::vector<Real>& velocity) const {
  const long long n = shape().cells();
  ScalarFieldView<Real> r("rho", n);
  VectorFieldView<Real> u("u", 3, n);
  MacroscopicFields<Real> k{fSrc_, kinds_, r, u, {}};
  for (int a = 0; a < 3; ++a) k.gravity[a] = Real(settings_.gravity[a]);
  Kokkos::parallel_for("lbm_macroscopic", HostRange(0, n), k);
  auto rh = toHost(r);
  auto uh = toHost(u);
  rho.assign(rh.data(), rh.data() + n);
  velocity.resize(3 * n);
  for (int a = 0; a < 3; ++a)
    for (long long i = 0; i < n; ++i) velocity[a * n + i] = uh(a, i);
}

std::vector<Real> FluidLattice::eddyViscosity() const {
  if (!settings_.les || !eddyViscosity_.extent(0)) return {};
  auto h = toHost(eddyViscosity_);
  return std::vector<Real>(h.data(), h.data() + h.extent(0));
}

std::vector<Real> FluidLattice::populations(bool zeroCentred) const {
  auto h = toHost(fSrc_);
  const long long n = shape().cells();
  std::vector<Real> f(d3q27::Q * n);
  for (int q = 0; q < d3q27::Q; ++q)
    for (long long i = 0; i < n; ++i)
      f[q * n + i] = zeroCentred ? h(q, i) : h(q, i) + d3q27::weight<Real>(q);  // stored as f - w
  return f;
}

std::vector<Real> FluidLattice::lesVelocity() const {
  if (!velocityOld_.extent(0)) return {};
  auto h = toHost(velocityOld_);
  return std::vector<Real>(h.data(), h.data() + h.size());
}

void FluidLattice::setPopulations(const std::vector<Real>& f, long long stepCount, bool zeroCentred,
                                  const std::vector<Real>* lesVelocity) {
  require((long long)f.size() == d3q27::Q * shape().cells(), "populations must have 27 values per cell");
  for (Real v : f) require(std::isfinite(double(v)), "populations must be finite");
  if (lesVelocity) {
    require(velocityOld_.extent(0) > 0, "les_velocity is given but the fluid has no LES (les=False)");
    require(lesVelocity->size() == velocityOld_.size(),
            "les_velocity must have 3 values per cell (" + std::to_string(velocityOld_.size()) + "), got " +
                std::to_string(lesVelocity->size()));
    for (Real v : *lesVelocity) require(std::isfinite(double(v)), "les_velocity must be finite");
  }
  auto host = Kokkos::create_mirror_view(fSrc_);
  const long long n = shape().cells();
  for (int q = 0; q < d3q27::Q; ++q)
    for (long long i = 0; i < n; ++i)
      host(q, i) = zeroCentred ? f[q * n + i] : f[q * n + i] - d3q27::weight<Real>(q);
  Kokkos::deep_copy(fSrc_, host);
  Kokkos::deep_copy(fDst_, fSrc_);
  if (velocityOld_.extent(0)) {
    // The WALE gradient of the next step reads the velocity the last step
    // stored: given, the restart is bitwise; else it is recomputed from the
    // populations, equal to round-off.
    std::vector<Real> rho, u;
    if (lesVelocity) u = *lesVelocity;
    else macroscopic(rho, u);
    auto uh = Kokkos::create_mirror_view(velocityOld_);
    const long long n = shape().cells();
    for (int a = 0; a < 3; ++a)
      for (long long i = 0; i < n; ++i) uh(a, i) = u[a * n + i];
    Kokkos::deep_copy(velocityOld_, uh);
    Kokkos::deep_copy(velocityNew_, uh);
  }
  Kokkos::deep_copy(firstDiverged_, noCell);
  Kokkos::deep_copy(firstFast_, noCell);
  steps_ = stepCount;
}

void FluidLattice::setSolidCoverage(const std::vector<long long>& cells, const std::vector<int>& bodies,
                                    const std::vector<Real>& fractions, int bodyCount,
                                    const std::vector<std::uint8_t>& buried) {
  const std::size_t m = cells.size();
  require(m < std::size_t(INT_MAX), "solid coverage has more than 2^31 covered cells");
  require(buried.empty() || buried.size() == m, "buried flags must be empty or one per covered cell");
  require(bodyCount >= 0, "solid body count must be >= 0");
  require(bodies.size() == m * kSolidsPerCell && fractions.size() == m * kSolidsPerCell,
          "solid coverage needs " + std::to_string(kSolidsPerCell) + " (body, fraction) slots per covered cell");
  const long long n = shape().cells();
  const long long lines = (long long)shape().ny * shape().nz;
  require(lines < INT_MAX, "moving solids need a grid of fewer than 2^31 x-lines (ny nz)");
  const long long nx = shape().nx;
  // One pass checks the entries without a branch per value (this runs over
  // every covered cell each step; the check with its branches and the copy
  // below took 1.6 ms per step at 38 000 covered cells on 1 thread) and finds
  // where each x-line's entries start; the host's threads take a contiguous
  // part of the entries each. Only if some entry is wrong a second pass finds
  // the first one for the message. Nothing is copied before the whole
  // coverage passed: a refused one leaves the lattice as it was.
  lineStartHost_.resize(lines + 1);
  int* lineStart = lineStartHost_.data();
  const int parts = std::max(1, Kokkos::DefaultHostExecutionSpace().concurrency());
  const auto partBegin = [&](long long part) { return std::size_t(m * part / parts); };
  long long wrong = 0;
  Kokkos::parallel_reduce(
      "lbm_check_solid_coverage", HostLoop(0, parts),
      [&, n, nx, bodyCount](const long long part, long long& bad) {  // (sizes by value: no reloads after each store)
        const std::size_t begin = partBegin(part), end = partBegin(part + 1);
        if (begin == end) return;
        const long long* cellOf = cells.data();
        const int* bodyOf = bodies.data();
        const Real* fractionOf = fractions.data();
        long long previous = begin ? cellOf[begin - 1] : -1;
        if (previous < -1 || previous >= n) {  // entry begin - 1 is wrong, and its part says so
          ++bad;
          return;
        }
        // The lines after the previous entry's get their first entry here.
        long long line = previous < 0 ? 0 : previous / nx, lineEnd = (line + 1) * nx;
        if (previous < 0) lineStart[0] = 0;
        bool ok = true;
        for (std::size_t e = begin; e < end; ++e) {
          const long long cell = cellOf[e];
          // Ascending, so distinct: each covered cell is updated by one work item.
          ok &= (cell > previous) & (cell < n);
          previous = cell;
          if (!ok) break;  // the line search below needs ascending cells
          for (; cell >= lineEnd; lineEnd += nx) lineStart[++line] = int(e);
        }
        bool slotsOk = true;
        for (std::size_t k = begin * kSolidsPerCell; k < end * kSolidsPerCell; ++k)  // NaN fails both fraction tests
          slotsOk &= (bodyOf[k] >= -1) & (bodyOf[k] < bodyCount) & (fractionOf[k] >= Real(0)) & (fractionOf[k] <= Real(1));
        bad += !(ok && slotsOk);
      },
      wrong);
  const bool ok = wrong == 0;
  if (!ok) {
    for (std::size_t e = 0; e < m; ++e) {
      if (!(cells[e] >= 0 && cells[e] < n && (e == 0 || cells[e] > cells[e - 1])))
        require(false, "covered cells must be distinct grid cells in ascending order (entry " + std::to_string(e) +
                           ", cell " + std::to_string(cells[e]) + ", grid of " + std::to_string(n) + " cells)");
      for (int s = 0; s < kSolidsPerCell; ++s) {
        const int b = bodies[e * kSolidsPerCell + s];
        const double eps = fractions[e * kSolidsPerCell + s];
        if (!(b >= -1 && b < bodyCount))
          require(false, "covering body " + std::to_string(b) + " of cell " + std::to_string(cells[e]) +
                             " is not in 0.." + std::to_string(bodyCount - 1));
        if (!(std::isfinite(eps) && eps >= 0 && eps <= 1))
          require(false, "solid fraction " + std::to_string(eps) + " of cell " + std::to_string(cells[e]) +
                             " must lie in [0, 1]");
      }
    }
    require(false, "solid coverage refused");  // not reached: the scan above names the entry
  }
  for (long long l = m ? cells[m - 1] / nx + 1 : 0; l <= lines; ++l) lineStart[l] = int(m);
  // Parts of the x-lines of about equal cost, one per host thread: covered
  // cells cost more than plain ones and lie where the bodies are (a bed of
  // blocks in the lowest planes would be one thread's equal share of the
  // lines). Fixed for a given coverage, so the loads' sums over the threads
  // are too, run to run.
  if constexpr (lineWiseLoops) {
    // A covered cell's blend adds about 2.5 plain cell updates (AMD EPYC: a pack of
    // 4 cells, 2.6 of them covered, cost about 2.6 plain packs; Intel Xeon: 380 ns
    // per covered cell against 140 ns per cell update). Cutting by 2.5 or 4 balanced
    // a 100-block step on 2 threads equally well, by 0, 1 or 10 less (benchmarks.md §8).
    constexpr double coveredCellCost = 2.5;
    const int threads = std::max(1, ExecSpace().concurrency());
    const double total = double(lines) * nx + coveredCellCost * double(m);
    solidParts_.assign(threads + 1, lines);
    solidParts_[0] = 0;
    double cost = 0;
    for (long long l = 0, part = 1; l < lines && part < threads; ++l) {
      cost += double(nx) + coveredCellCost * double(lineStart[l + 1] - lineStart[l]);
      while (part < threads && cost >= total * double(part) / threads) solidParts_[part++] = l + 1;
    }
  }
  // Kept between calls and grown by half when short: a moving scene re-covers
  // every step, and allocating (and zero-filling) device views each time
  // would cost more than the coverage itself.
  if (m > coverage_.cell.extent(0)) {
    const std::size_t capacity = std::max<std::size_t>(m, 3 * coverage_.cell.extent(0) / 2);
    const auto raw = [](const char* name) { return Kokkos::view_alloc(Kokkos::WithoutInitializing, std::string(name)); };
    coveredCellsView_ = Kokkos::View<long long*, MemSpace>(raw("covered_cells"), capacity);
    coveringBodiesView_ = Kokkos::View<int**, Kokkos::LayoutRight, MemSpace>(raw("covering_bodies"), capacity,
                                                                             kSolidsPerCell);
    solidFractionsView_ = Kokkos::View<Real**, Kokkos::LayoutRight, MemSpace>(raw("solid_fractions"), capacity,
                                                                              kSolidsPerCell);
    buriedView_ = Kokkos::View<std::uint8_t*, MemSpace>(raw("buried_cells"), capacity);
    coverage_ = {coveredCellsView_, lineStartView_, coveringBodiesView_, solidFractionsView_, buriedView_};
  }
  if (lineStartView_.extent(0) != std::size_t(lines + 1))
    lineStartView_ = Kokkos::View<int*, MemSpace>("covered_line_start", lines + 1);
  auto ch = Kokkos::create_mirror_view(coveredCellsView_);
  auto bh = Kokkos::create_mirror_view(coveringBodiesView_);
  auto fh = Kokkos::create_mirror_view(solidFractionsView_);
  auto uh = Kokkos::create_mirror_view(buriedView_);
  auto lh = Kokkos::create_mirror_view(lineStartView_);
  // (The host views are contiguous, entries and slots as in the vectors.)
  Kokkos::parallel_for("lbm_copy_solid_coverage", HostLoop(0, parts), [&](const long long part) {
    const std::size_t begin = partBegin(part), end = partBegin(part + 1), K = kSolidsPerCell;
    std::copy(cells.begin() + begin, cells.begin() + end, ch.data() + begin);
    std::copy(bodies.begin() + K * begin, bodies.begin() + K * end, bh.data() + K * begin);
    std::copy(fractions.begin() + K * begin, fractions.begin() + K * end, fh.data() + K * begin);
    if (buried.empty()) std::fill(uh.data() + begin, uh.data() + end, std::uint8_t(0));
    else std::copy(buried.begin() + begin, buried.begin() + end, uh.data() + begin);
  });
  for (long long l = 0; l <= lines; ++l) lh(l) = lineStart[l];
  Kokkos::deep_copy(coveredCellsView_, ch);
  Kokkos::deep_copy(coveringBodiesView_, bh);
  Kokkos::deep_copy(solidFractionsView_, fh);
  Kokkos::deep_copy(buriedView_, uh);
  Kokkos::deep_copy(lineStartView_, lh);
  coverage_.lineStart = lineStartView_;
  coveredCount_ = (long long)m;
  if (bodyCount != solidBodies_ || !loadSum_.extent(0)) {
    solidBodies_ = bodyCount;
    using Rows = RigidMotionViews<Real>::Rows;
    motion_ = {Rows("solid_centres", bodyCount, 3), Rows("solid_velocities", bodyCount, 3),
               Rows("solid_spins", bodyCount, 3)};
    loadSum_ = SolidLoadView("solid_loads", bodyCount, 6);
    loadScatter_ = SolidLoadScatter(loadSum_);
    loadScatter_.reset_except(loadSum_);
    loadSteps_ = 0;
  }
}

void FluidLattice::setSolidMotion(const std::vector<double>& centres, const std::vector<double>& velocities,
                                  const std::vector<double>& spins) {
  const std::size_t want = 3 * std::size_t(solidBodies_);
  require(centres.size() == want && velocities.size() == want && spins.size() == want,
          "solid motion needs centre, velocity and angular velocity (3 values each) of all " +
              std::to_string(solidBodies_) + " bodies of the coverage");
  const double* source[3] = {centres.data(), velocities.data(), spins.data()};
  const char* names[3] = {"centre", "velocity", "angular velocity"};
  const RigidMotionViews<Real>::Rows targets[3] = {motion_.centre, motion_.velocity, motion_.spin};
  for (int k = 0; k < 3; ++k) {
    const auto& target = targets[k];
    auto host = Kokkos::create_mirror_view(target);
    for (int b = 0; b < solidBodies_; ++b)
      for (int a = 0; a < 3; ++a) {
        const double v = source[k][3 * b + a];
        if (!std::isfinite(v))
          require(false, std::string("solid ") + names[k] + " of body " + std::to_string(b) + " is not finite");
        host(b, a) = Real(v);
      }
    Kokkos::deep_copy(target, host);
  }
}

// The kernels add into the ScatterView's copies step after step; they are
// summed into loadSum_ only when read (two parallel launches per step less:
// on a loaded machine each launch can wait milliseconds for a thread).
std::vector<double> FluidLattice::solidLoads() const {
  if (!loadSum_.extent(0)) return {};
  Kokkos::Experimental::contribute(loadSum_, loadScatter_);
  loadScatter_.reset_except(loadSum_);
  auto h = toHost(loadSum_);
  return std::vector<double>(h.data(), h.data() + h.size());
}

void FluidLattice::resetSolidLoads() {
  if (loadSum_.extent(0)) {
    loadScatter_.reset_except(loadSum_);
    Kokkos::deep_copy(loadSum_, 0.0);
  }
  loadSteps_ = 0;
}

std::array<double, 3> FluidLattice::totalMomentum() const {
  std::array<double, 3> p{0, 0, 0};
  for (int a = 0; a < 3; ++a) {
    double sum = 0;
    Kokkos::parallel_reduce("lbm_total_momentum", HostRange(0, shape().cells()),
                            TotalMomentum<Real>{fSrc_, kinds_, a}, sum);
    p[a] = sum;
  }
  return p;
}

std::vector<std::uint8_t> FluidLattice::cellKinds() const {
  auto h = toHost(kinds_);
  return std::vector<std::uint8_t>(h.data(), h.data() + h.extent(0));
}

double FluidLattice::totalMass() const {
  double mass = 0;
  Kokkos::parallel_reduce("lbm_total_mass", HostRange(0, shape().cells()),
                          TotalMass<Real>{fSrc_, kinds_}, mass);
  return mass;
}

}  // namespace rockscour::lbm
