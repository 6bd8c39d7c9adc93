#include "pkg/lbm/Inflow.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "pkg/common/Require.hpp"
#include "pkg/lbm/InflowFluctuation.hpp"

namespace rockscour::lbm {

namespace {
constexpr double kPi = 3.141592653589793;
}

double InflowSchedule::factor(double step) const {
  double f = 1;
  if (rampSteps > 0 && step < rampSteps) f = 0.5 * (1.0 - std::cos(kPi * step / rampSteps));
  if (tableSteps.empty()) return f;
  if (step <= tableSteps.front()) return f * tableValues.front();
  if (step >= tableSteps.back()) return f * tableValues.back();
  const auto hi = std::upper_bound(tableSteps.begin(), tableSteps.end(), step) - tableSteps.begin();
  const double s0 = tableSteps[hi - 1], s1 = tableSteps[hi];
  const double w = s1 > s0 ? (step - s0) / (s1 - s0) : 1.0;
  return f * ((1 - w) * tableValues[hi - 1] + w * tableValues[hi]);
}

double InflowSchedule::peakFactor() const {
  double peak = 1;
  if (!tableValues.empty()) {
    peak = 0;
    for (double v : tableValues) peak = std::max(peak, std::abs(v));
  }
  return peak;
}

long long InflowDrivers::faceCells(const LatticeShape& shape, int face) {
  const int axis = face / 2;
  return axis == 0 ? (long long)shape.ny * shape.nz
                   : (long long)shape.nx * (axis == 1 ? shape.nz : shape.ny);
}

void InflowDrivers::set(int face, const LatticeShape& shape, const std::vector<double>& velocity,
                        const std::vector<std::uint8_t>& inside, const InflowSchedule& s, double maxMach,
                        const std::string& where, BoxBoundaries<Real>& box) {
  require(face >= 0 && face < numFaces, "inflow patch: face index must be 0..5");
  require(!box.periodic(face / 2), where + ": a periodic face has no inflow");
  const long long n = faceCells(shape, face);
  require((long long)inside.size() == n,
          where + ": patch has " + std::to_string(inside.size()) + " cells, the face has " + std::to_string(n));
  require((long long)velocity.size() == 3 * n, where + ": profile needs 3 values per face cell (" +
                                                    std::to_string(3 * n) + "), got " +
                                                    std::to_string(velocity.size()));
  require(std::isfinite(s.rampSteps) && s.rampSteps >= 0, where + ": ramp time must be finite and >= 0");
  require(std::isfinite(s.intensity) && s.intensity >= 0 && s.intensity <= 1,
          where + ": turbulence intensity must be in [0, 1]");
  require(std::isfinite(s.correlationSteps) && s.correlationSteps >= 1,
          where + ": fluctuation time scale must be at least one fluid step");
  require(s.tableSteps.size() == s.tableValues.size(), where + ": amplitude table needs one value per time");
  for (std::size_t i = 0; i < s.tableSteps.size(); ++i) {
    require(std::isfinite(s.tableSteps[i]) && std::isfinite(s.tableValues[i]),
            where + ": amplitude table must be finite");
    require(i == 0 || s.tableSteps[i] > s.tableSteps[i - 1], where + ": amplitude table times must increase");
  }
  long long members = 0;
  double peakSpeed = 0;
  for (long long c = 0; c < n; ++c) {
    double u2 = 0;
    for (int a = 0; a < 3; ++a) {
      const double v = velocity[3 * c + a];
      if (!std::isfinite(v)) require(false, where + ": profile value of face cell " + std::to_string(c) + " is not finite");
      u2 += v * v;
    }
    if (inside[c]) {
      ++members;
      peakSpeed = std::max(peakSpeed, std::sqrt(u2));
    }
  }
  require(members > 0, where + ": the patch covers no face cell centre");
  // The fluctuation's peak is taken as 3 rms: exceeded by 0.3 % of draws.
  const double mach = std::sqrt(3.0) * peakSpeed * s.peakFactor() * (1.0 + 3.0 * s.intensity);
  std::ostringstream m;
  m << where << ": inflow has lattice Mach " << mach << " > max_mach = " << maxMach
    << " (peak speed x peak amplitude x (1 + 3 turbulence intensity) x sqrt 3; lower the velocity or the time step)";
  require(mach <= maxMach, m.str());

  Face& f = faces_[face];
  f.cells = n;
  f.schedule = s;
  f.velocity = Kokkos::View<Real**, Kokkos::LayoutRight, MemSpace>("inflow_velocity", n, 3);
  f.inside = Kokkos::View<std::uint8_t*, MemSpace>("inflow_inside", n);
  auto vh = Kokkos::create_mirror_view(f.velocity);
  auto ih = Kokkos::create_mirror_view(f.inside);
  for (long long c = 0; c < n; ++c) {
    ih(c) = inside[c] ? 1 : 0;
    for (int a = 0; a < 3; ++a) vh(c, a) = Real(inside[c] ? velocity[3 * c + a] : 0.0);
  }
  Kokkos::deep_copy(f.velocity, vh);
  Kokkos::deep_copy(f.inside, ih);
  f.fluctuation = {};
  f.sigma = {};
  if (s.intensity > 0) {
    f.fluctuation = Kokkos::View<Real**, Kokkos::LayoutRight, MemSpace>("inflow_fluctuation", n, 3);
    f.sigma = Kokkos::View<Real*, MemSpace>("inflow_sigma", n);
    auto sh = Kokkos::create_mirror_view(f.sigma);
    for (long long c = 0; c < n; ++c) {
      double u2 = 0;
      for (int a = 0; a < 3; ++a) u2 += velocity[3 * c + a] * velocity[3 * c + a];
      sh(c) = Real(inside[c] ? s.intensity * std::sqrt(u2) : 0.0);
    }
    Kokkos::deep_copy(f.sigma, sh);
  }
  InflowPatch<Real>& p = box.patch[face];
  p.velocity = f.velocity;
  p.inside = f.inside;
  p.fluctuation = f.fluctuation;
  p.amplitude = Real(s.factor(0));
}

std::vector<Real> InflowDrivers::fluctuation(int face) const {
  const Face& f = faces_[face];
  if (!f.fluctuation.extent(0)) return {};
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), f.fluctuation);
  return std::vector<Real>(h.data(), h.data() + 3 * f.cells);
}

void InflowDrivers::setFluctuation(int face, const std::vector<Real>& values) {
  const Face& f = faces_[face];
  const std::size_t n = f.fluctuation.extent(0) ? std::size_t(3 * f.cells) : 0;
  if (values.size() != n)
    throw std::invalid_argument("inflow fluctuation of face " + std::to_string(face) + ": " +
                                std::to_string(values.size()) + " values given, the patch holds " +
                                std::to_string(n) + (n ? " (face cells x 3)" : " (it has no fluctuation)"));
  if (!n) return;
  auto h = Kokkos::create_mirror_view(f.fluctuation);
  std::copy(values.begin(), values.end(), h.data());
  Kokkos::deep_copy(f.fluctuation, h);
}

void InflowDrivers::clear(int face, BoxBoundaries<Real>& box) {
  faces_[face] = Face{};
  box.patch[face] = InflowPatch<Real>{};
}

void InflowDrivers::prepareStep(long long step, BoxBoundaries<Real>& box) {
  for (int face = 0; face < numFaces; ++face) {
    Face& f = faces_[face];
    if (!f.cells) continue;
    box.patch[face].amplitude = Real(f.schedule.factor(double(step + 1)));
    if (!f.fluctuation.extent(0)) continue;
    const double memory = std::exp(-1.0 / f.schedule.correlationSteps);
    InflowFluctuationStep<Real> k{f.fluctuation, f.sigma, memory, std::sqrt(1.0 - memory * memory),
                                  f.schedule.seed * 6u + std::uint64_t(face), step};
    Kokkos::parallel_for("lbm_inflow_fluctuation", Kokkos::RangePolicy<ExecSpace, Kokkos::IndexType<long long>>(0, f.cells), k);
  }
}

}  // namespace rockscour::lbm
