#include "pkg/lbm/FluidProbes.hpp"

#include <cmath>
#include <sstream>

#include "pkg/common/Require.hpp"
#include "pkg/lbm/FluidLattice.hpp"

namespace rockscour::lbm {

namespace {

using Range = Kokkos::RangePolicy<ExecSpace, Kokkos::IndexType<long long>>;

void lowerGravity(const FluidLattice& fluid, double g[3]) {
  for (int a = 0; a < 3; ++a) g[a] = fluid.settings().gravity[a];
}

}  // namespace

FluidSampler::FluidSampler(const FluidLattice& fluid, long long every) : every_(every), shape_(fluid.shape()) {
  require(every >= 1, "every = " + std::to_string(every) + " must be a whole number of steps >= 1");
}

void FluidSampler::requireGrid(const FluidLattice& fluid) const {
  const LatticeShape& s = fluid.shape();
  require(s.nx == shape_.nx && s.ny == shape_.ny && s.nz == shape_.nz,
          "sampler made for a grid of " + std::to_string(shape_.nx) + " x " + std::to_string(shape_.ny) + " x " +
              std::to_string(shape_.nz) + " cells, attached to one of " + std::to_string(s.nx) + " x " +
              std::to_string(s.ny) + " x " + std::to_string(s.nz) + ": make it from this fluid");
}

FluidProbe::FluidProbe(const FluidLattice& fluid, const std::vector<double>& points, long long every,
                       const std::string& where)
    : FluidSampler(fluid, every), count_((long long)points.size() / 3) {
  require(points.size() % 3 == 0 && count_ > 0, where + ": points must be a non-empty (n, 3) array");
  const LatticeShape& sh = fluid.shape();
  points_ = Kokkos::View<double**, Kokkos::LayoutRight, MemSpace>("probe_points", count_, 3);
  values_ = Kokkos::View<double**, Kokkos::LayoutRight, MemSpace>("probe_values", count_, 4);
  auto host = Kokkos::create_mirror_view(points_);
  for (long long p = 0; p < count_; ++p)
    for (int a = 0; a < 3; ++a) {
      const double x = points[3 * p + a];
      const double hi = sh.extent(a) - 0.5;
      if (!(std::isfinite(x) && x >= -0.5 && x <= hi)) {
        std::ostringstream m;
        m << where << ": point " << p << " is outside the grid along " << "xyz"[a] << ": " << x
          << " cells from the first cell centre, the grid spans [-0.5, " << hi << "]";
        throw std::invalid_argument(m.str());
      }
      host(p, a) = x;
    }
  Kokkos::deep_copy(points_, host);
}

std::vector<double> FluidProbe::read(const FluidLattice& fluid) const {
  requireGrid(fluid);
  ProbeKernel k{fluid.populationView(), fluid.cellKindView(), points_, values_, fluid.shape(), {}, {}};
  for (int a = 0; a < 3; ++a) k.periodic[a] = fluid.settings().box.periodic(a);
  lowerGravity(fluid, k.gravity);
  Kokkos::parallel_for("lbm_probe", Range(0, count_), k);
  auto host = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), values_);
  return std::vector<double>(host.data(), host.data() + 4 * count_);
}

void FluidProbe::sample(const FluidLattice& fluid) {
  const std::vector<double> v = read(fluid);
  records_.insert(records_.end(), v.begin(), v.end());
  steps_.push_back(fluid.stepCount());
}

void FluidProbe::clear() {
  records_.clear();
  steps_.clear();
}

void FluidProbe::restore(const std::vector<long long>& steps, const std::vector<double>& records) {
  require(records.size() == steps.size() * std::size_t(4 * count_),
          "probe restore: " + std::to_string(records.size()) + " record values for " + std::to_string(steps.size()) +
              " samples of " + std::to_string(count_) + " points (4 values each)");
  steps_ = steps;
  records_ = records;
}

FluidStatistics::FluidStatistics(const FluidLattice& fluid, long long every, bool fused)
    : FluidSampler(fluid, every), cells_(fluid.shape().cells()), fused_(fused) {
  mean_ = StatisticsView("statistics_mean", 4, cells_);
  squares_ = StatisticsView("statistics_squares", 4, cells_);
}

RunningStatistics FluidStatistics::beginSample(long long step) {
  ++samples_;
  if (firstStep_ < 0) firstStep_ = step;
  lastStep_ = step;
  return RunningStatistics{mean_, squares_, 1.0 / double(samples_), true};
}

void FluidStatistics::sample(const FluidLattice& fluid) {
  requireGrid(fluid);
  StatisticsUpdate k{fluid.populationView(), fluid.cellKindView(), beginSample(fluid.stepCount()), {}};
  lowerGravity(fluid, k.gravity);
  Kokkos::parallel_for("lbm_statistics", Range(0, cells_), k);
}

std::vector<double> FluidStatistics::mean() const {
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), mean_);
  return std::vector<double>(h.data(), h.data() + 4 * cells_);
}

std::vector<double> FluidStatistics::rms() const {
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), squares_);
  std::vector<double> r(4 * cells_, 0.0);
  if (samples_ < 2) return r;
  for (long long i = 0; i < 4 * cells_; ++i) r[i] = std::sqrt(std::max(0.0, h.data()[i]) / double(samples_));
  return r;
}

std::vector<double> FluidStatistics::squares() const {
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), squares_);
  return std::vector<double>(h.data(), h.data() + 4 * cells_);
}

void FluidStatistics::restore(const std::vector<double>& mean, const std::vector<double>& squares,
                              long long samples, long long firstStep, long long lastStep) {
  const std::size_t n = std::size_t(4 * cells_);
  require(mean.size() == n && squares.size() == n,
          "statistics restore: mean and squares must hold 4 x " + std::to_string(cells_) + " values, got " +
              std::to_string(mean.size()) + " and " + std::to_string(squares.size()));
  require(samples >= 0, "statistics restore: samples = " + std::to_string(samples) + " must be >= 0");
  auto hm = Kokkos::create_mirror_view(mean_);
  auto hs = Kokkos::create_mirror_view(squares_);
  std::copy(mean.begin(), mean.end(), hm.data());
  std::copy(squares.begin(), squares.end(), hs.data());
  Kokkos::deep_copy(mean_, hm);
  Kokkos::deep_copy(squares_, hs);
  samples_ = samples;
  firstStep_ = firstStep;
  lastStep_ = lastStep;
}

void FluidStatistics::reset() {
  Kokkos::deep_copy(mean_, 0.0);
  Kokkos::deep_copy(squares_, 0.0);
  samples_ = 0;
  firstStep_ = lastStep_ = -1;
}

double planeMassFlux(const FluidLattice& fluid, int axis, int layer) {
  const LatticeShape& sh = fluid.shape();
  require(axis >= 0 && axis < 3, "plane flux: axis must be 0, 1 or 2");
  require(layer >= 0 && layer + 1 < sh.extent(axis),
          "plane flux: layer " + std::to_string(layer) + " must be in [0, " + std::to_string(sh.extent(axis) - 2) +
              "] (the plane lies between layer and layer + 1)");
  PlaneMassFlux k{fluid.populationView(), fluid.cellKindView(), sh, axis, layer, {}};
  for (int f = 0; f < numFaces; ++f) k.tangentType[f] = fluid.settings().box.face[f].type;
  const long long items = sh.cells() / sh.extent(axis);
  double sum = 0;
  Kokkos::parallel_reduce("lbm_plane_flux", Range(0, items), k, sum);
  return sum;
}

}  // namespace rockscour::lbm
