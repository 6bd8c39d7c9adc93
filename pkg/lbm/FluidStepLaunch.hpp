#pragma once
// The fluid step's kernel selection and launch (FluidLattice::launchSelected,
// launch, configureFluidKernel). The 32 specialisations of the fused kernel
// (collision x forcing x LES x walls x solids) are compiled in four translation
// units, one per collision model and forcing (CMake generates them from
// FluidStepInstance.cpp.in), so a parallel build compiles them side by side;
// every other includer sees them as extern.

#include <type_traits>

#include "pkg/lbm/BgkCollision.hpp"
#include "pkg/lbm/FluidLattice.hpp"

namespace rockscour::lbm {

namespace launch_detail {
using CellRange = Kokkos::RangePolicy<ExecSpace, Kokkos::IndexType<long long>>;
// Host threads step parts of the x-lines, part t lines bounds[t] ..
// bounds[t + 1] - 1 in order, one part per work item (FluidLattice's
// solidParts_: of about equal cost with moving solids).
template <class Kernel>
struct LineParts {
  Kernel kernel;
  const long long* bounds;
  void operator()(const long long part) const {
    for (long long line = bounds[part]; line < bounds[part + 1]; ++line) kernel(line);
  }
};
}

template <class Collision, bool... Chosen>
void FluidLattice::launchSelected() {
  constexpr std::size_t k = sizeof...(Chosen);
  if constexpr (k == 3) {
    launch<Collision, Chosen...>();
  } else {
    const bool flag = k == 0 ? variant_.forcing : (k == 1 ? variant_.les : variant_.walls);
    if (flag) launchSelected<Collision, Chosen..., true>();
    else launchSelected<Collision, Chosen..., false>();
  }
}

template <class Kernel>
void FluidLattice::configureFluidKernel(Kernel& k) const {
  k.pull.src = fSrc_;
  k.pull.shape = settings_.shape;
  k.pull.box = settings_.box;
  k.pull.kinds = kinds_;
  k.lineInterior = lineInterior_;
  for (int a = 0; a < 3; ++a) k.pull.gravity[a] = Real(settings_.gravity[a]);
  k.dst = fDst_;
  k.omegaShear = Real(1.0 / settings_.tau);
  k.nuMolecular = Real((settings_.tau - 0.5) / 3.0);
  if constexpr (std::is_same_v<typename Kernel::CollisionType, MrtSuga<Real>>) k.rates = settings_.mrtRates;
  k.limits.rhoMax = Real(settings_.densityMax);
  k.limits.speed2Max = Real(settings_.stopMach * settings_.stopMach / 3.0);
  k.alarmStepBase = steps_ * settings_.shape.cells();
  k.firstDiverged = firstDiverged_;
  // Once warned, cells are flagged fast only past the stop (the line path would
  // otherwise redo every fast line).
  k.speed2Warn = machWarned_ ? k.limits.speed2Max : Real(settings_.maxMach * settings_.maxMach / 3.0);
  k.firstFast = firstFast_;
  k.stats = fusedStatistics_;
  k.prefetch = prefetch_.plan();
  if (Kernel::hasLES) {
    k.les.velocityOld = velocityOld_;
    k.les.velocityNew = velocityNew_;
    k.les.eddyViscosity = eddyViscosity_;
    k.les.cWale = Real(settings_.les ? settings_.cWale : 0.0);
  }
}

template <class Collision, bool Forcing, bool LES, bool Walls>
void FluidLattice::launch() {
  const long long items = settings_.shape.workItems();
  if (coveredCount_ && !solidsSuspended_) {
    StreamCollideKernel<Real, Collision, Forcing, LES, Walls, PartialSaturation<Real>> k;
    configureFluidKernel(k);
    k.solids = {coverage_, motion_, Real(settings_.tau - 0.5), settings_.solidWeighting, settings_.solidOperator,
                loadScatter_};
    if constexpr (lineWiseLoops)
      Kokkos::parallel_for("lbm_stream_collide_solids", launch_detail::CellRange(0, (long long)solidParts_.size() - 1),
                           launch_detail::LineParts<decltype(k)>{k, solidParts_.data()});
    else
      Kokkos::parallel_for("lbm_stream_collide_solids", launch_detail::CellRange(0, items), k);
    ++loadSteps_;
  } else {
    StreamCollideKernel<Real, Collision, Forcing, LES, Walls> k;
    configureFluidKernel(k);
    Kokkos::parallel_for("lbm_stream_collide", launch_detail::CellRange(0, items), k);
  }
  std::swap(fSrc_, fDst_);
  if (LES) std::swap(velocityOld_, velocityNew_);
}

// Compiled in the generated FluidStep_<collision>_<forcing>.cpp units.
extern template void FluidLattice::launchSelected<MrtSuga<Real>, false>();
extern template void FluidLattice::launchSelected<MrtSuga<Real>, true>();
extern template void FluidLattice::launchSelected<BgkCollision<Real>, false>();
extern template void FluidLattice::launchSelected<BgkCollision<Real>, true>();

}  // namespace rockscour::lbm
