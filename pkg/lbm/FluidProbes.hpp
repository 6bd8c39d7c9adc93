#pragma once
// Samplers of a running fluid: FluidLattice::step calls every attached
// sampler after each step whose count is a multiple of its `every`.
//   FluidProbe       density and velocity at fixed points (a point list, a
//                    line or a plane), trilinear, kept as a time series;
//   FluidStatistics  running mean and rms of pressure and velocity per cell
//                    from the samples since it started (or was reset); by
//                    default the fluid kernel takes them on the steps due
//                    (fused), else a kernel of their own after the step.
// Both run on the device and copy back only what they keep. Lattice units;
// the Python layer converts to SI.
#include <memory>
#include <string>
#include <vector>

#include "pkg/lbm/FluidSampling.hpp"

namespace rockscour::lbm {

class FluidLattice;

class FluidSampler {
 public:
  FluidSampler(const FluidLattice& fluid, long long every);
  virtual ~FluidSampler() = default;
  long long every() const { return every_; }
  virtual void sample(const FluidLattice& fluid) = 0;
  // Refuses a lattice of another grid than the one the sampler was made for.
  void requireGrid(const FluidLattice& fluid) const;

 private:
  long long every_;
  LatticeShape shape_;
};

class FluidProbe : public FluidSampler {
 public:
  // points: (n, 3) lattice coordinates (cell (i, j, k) centred at (i, j, k)),
  // each within [-1/2, n_axis - 1/2] on every axis; `where` names them in refusals.
  FluidProbe(const FluidLattice& fluid, const std::vector<double>& points, long long every,
             const std::string& where = "probe");
  void sample(const FluidLattice& fluid) override;
  // Density and velocity now at the points (n x 4: rho, ux, uy, uz), not kept.
  std::vector<double> read(const FluidLattice& fluid) const;
  long long pointCount() const { return count_; }
  const std::vector<long long>& steps() const { return steps_; }
  const std::vector<double>& records() const { return records_; }  // samples x points x 4
  void clear();
  // A checkpoint's series back (steps, samples x points x 4 records).
  void restore(const std::vector<long long>& steps, const std::vector<double>& records);

 private:
  long long count_;
  Kokkos::View<double**, Kokkos::LayoutRight, MemSpace> points_, values_;
  std::vector<long long> steps_;
  std::vector<double> records_;
};

class FluidStatistics : public FluidSampler {
 public:
  FluidStatistics(const FluidLattice& fluid, long long every, bool fused = true);
  // A sample of the stored state now, by the separate kernel.
  void sample(const FluidLattice& fluid) override;
  bool fused() const { return fused_; }
  // Counts a sample of step `step` and gives the accumulators its kernel adds to.
  RunningStatistics beginSample(long long step);
  long long samples() const { return samples_; }
  long long firstStep() const { return firstStep_; }
  long long lastStep() const { return lastStep_; }
  // (4, cells): pressure (rho - 1)/3, ux, uy, uz [lattice].
  std::vector<double> mean() const;
  std::vector<double> rms() const;  // standard deviation over the samples (0 with fewer than 2)
  // The accumulated sums of squared deviations (4, cells), which rms() cannot give back bitwise.
  std::vector<double> squares() const;
  // A checkpoint's accumulators back (mean and squares (4, cells) as mean() and squares() gave them).
  void restore(const std::vector<double>& mean, const std::vector<double>& squares, long long samples,
               long long firstStep, long long lastStep);
  void reset();

 private:
  long long cells_, samples_ = 0, firstStep_ = -1, lastStep_ = -1;
  bool fused_;
  StatisticsView mean_, squares_;
};

// Mass [lattice] the next streaming carries across the plane between layers
// `layer` and `layer` + 1 along `axis` (0 <= layer < n_axis - 1).
double planeMassFlux(const FluidLattice& fluid, int axis, int layer);

}  // namespace rockscour::lbm
