#pragma once
// Inflow patches of the box faces (Boundary.hpp's InflowPatch): their
// per-cell velocity on the device, the time factor of each step (a cosine
// ramp from rest and an optional amplitude table) and the random
// fluctuation (InflowFluctuation.hpp), advanced once per step before the
// fluid kernel runs. Lattice units throughout.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "pkg/lbm/Boundary.hpp"
#include "pkg/lbm/LatticeViews.hpp"

namespace rockscour::lbm {

struct InflowSchedule {
  // Cosine ramp from rest: factor (1 - cos(pi s / rampSteps)) / 2 until
  // step rampSteps, 1 after (0: start at full speed).
  double rampSteps = 0;
  // Amplitude table (steps ascending, values), linear between entries and
  // held past the ends; empty: 1.
  std::vector<double> tableSteps, tableValues;
  // Random fluctuation: rms = intensity x |mean inflow| of each cell, time
  // scale correlationSteps (>= 1), reproducible per seed.
  double intensity = 0;
  double correlationSteps = 1;
  std::uint64_t seed = 0;
  // Largest factor the schedule reaches (the Mach check uses it).
  double peakFactor() const;
  double factor(double step) const;
};

class InflowDrivers {
 public:
  // Face cells of face `face` on a grid of `shape`.
  static long long faceCells(const LatticeShape& shape, int face);

  // Velocity (face cells x 3, cell-major) and patch membership of `face`;
  // refuses NaN, a wrong size, an empty patch and a lattice Mach number
  // (peak factor x (1 + 3 intensity) x |u| sqrt 3) past maxMach. `where`
  // starts every refusal (e.g. "boundaries: face z+ inlet").
  void set(int face, const LatticeShape& shape, const std::vector<double>& velocity,
           const std::vector<std::uint8_t>& inside, const InflowSchedule& schedule, double maxMach,
           const std::string& where, BoxBoundaries<Real>& box);
  void clear(int face, BoxBoundaries<Real>& box);
  bool present(int face) const { return faces_[face].cells > 0; }
  const InflowSchedule& schedule(int face) const { return faces_[face].schedule; }
  // The random fluctuation's current value (face cells x 3), empty without
  // one: the only inflow state a step carries to the next (checkpoints).
  std::vector<Real> fluctuation(int face) const;
  void setFluctuation(int face, const std::vector<Real>& values);

  // Before the kernel computes step `step` -> step + 1: the factor at the
  // new time, and the fluctuation's next value.
  void prepareStep(long long step, BoxBoundaries<Real>& box);

 private:
  struct Face {
    long long cells = 0;
    InflowSchedule schedule;
    Kokkos::View<Real**, Kokkos::LayoutRight, MemSpace> velocity, fluctuation;
    Kokkos::View<std::uint8_t*, MemSpace> inside;
    Kokkos::View<Real*, MemSpace> sigma;
  };
  std::array<Face, numFaces> faces_;
};

}  // namespace rockscour::lbm
