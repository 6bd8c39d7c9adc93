#include "pkg/dem/JointSet.hpp"

#include <cmath>

#include <Eigen/Geometry>
#include <random>
#include <stdexcept>

namespace rockscour::dem {

namespace {

constexpr double kPi = 3.14159265358979323846;

[[noreturn]] void refuse(const std::string& where, const std::string& what) {
  throw std::invalid_argument(where + ": " + what);
}

// Uniform in (0, 1] from the 53 high bits: the same numbers from the same
// seed on every platform (std::mt19937_64's output is fixed by the standard;
// the library's distributions are not, so they are not used).
double uniformOpen(std::mt19937_64& rng) { return double((rng() >> 11) + 1) * 0x1.0p-53; }

double standardNormal(std::mt19937_64& rng) {  // Box-Muller, one of the pair
  const double u = uniformOpen(rng), v = uniformOpen(rng);
  return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * kPi * v);
}

// Unit vectors e1, e2 completing n to a right-handed frame.
void planeBasis(const Eigen::Vector3d& n, Eigen::Vector3d& e1, Eigen::Vector3d& e2) {
  const Eigen::Vector3d helper = std::abs(n.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  e1 = n.cross(helper).normalized();
  e2 = n.cross(e1);
}

double drawSpacing(const JointSetSpec& s, std::mt19937_64& rng) {
  switch (s.spacingLaw) {
    case SpacingLaw::Fixed:
      return s.spacing;
    case SpacingLaw::Exponential:
      return -s.spacing * std::log(uniformOpen(rng));
    case SpacingLaw::LogNormal: {
      // mean m and standard deviation sd of the spacing itself
      const double m = s.spacing, sd = s.spacingDeviation;
      const double sigma2 = std::log(1.0 + (sd * sd) / (m * m));
      return std::exp(std::log(m) - 0.5 * sigma2 + std::sqrt(sigma2) * standardNormal(rng));
    }
  }
  return s.spacing;
}

// A unit normal from Fisher's distribution about `mean` (Fisher 1953):
// cos theta = 1 + ln(u + (1 - u) e^{-2 kappa}) / kappa, azimuth uniform.
Eigen::Vector3d drawFisher(const Eigen::Vector3d& mean, double kappa, std::mt19937_64& rng) {
  const double u = uniformOpen(rng), azimuth = 2.0 * kPi * uniformOpen(rng);
  const double w = 1.0 + std::log(u + (1.0 - u) * std::exp(-2.0 * kappa)) / kappa;
  const double r = std::sqrt(std::max(0.0, 1.0 - w * w));
  Eigen::Vector3d e1, e2;
  planeBasis(mean, e1, e2);
  return (w * mean + r * (std::cos(azimuth) * e1 + std::sin(azimuth) * e2)).normalized();
}

}  // namespace

Eigen::Vector3d normalFromDip(double dip, double dipDirection) {
  return {std::sin(dip) * std::sin(dipDirection), std::sin(dip) * std::cos(dipDirection), std::cos(dip)};
}

void dipOf(const Eigen::Vector3d& normal, double& dip, double& dipDirection) {
  Eigen::Vector3d n = normal.normalized();
  if (n.z() < 0) n = -n;
  dip = std::acos(std::min(1.0, n.z()));
  dipDirection = std::atan2(n.x(), n.y());
  if (dipDirection < 0) dipDirection += 2 * kPi;
}

std::vector<Eigen::Vector3d> discPolygon(const Eigen::Vector3d& centre, const Eigen::Vector3d& n, double radius,
                                         int sides) {
  Eigen::Vector3d e1, e2;
  planeBasis(n, e1, e2);
  std::vector<Eigen::Vector3d> corners;
  for (int k = 0; k < sides; ++k) {
    const double angle = 2 * kPi * k / sides;
    corners.push_back(centre + radius * (std::cos(angle) * e1 + std::sin(angle) * e2));
  }
  return corners;
}

void JointSetSpec::validate(const std::string& where) const {
  const double len = normal.norm();
  if (!(std::isfinite(len) && len > 0)) refuse(where, "orientation gives no finite normal");
  if (!(std::isfinite(spacing) && spacing > 0))
    refuse(where, "spacing = " + std::to_string(spacing) + " m must be finite and > 0");
  if (spacingLaw == SpacingLaw::LogNormal && !(std::isfinite(spacingDeviation) && spacingDeviation > 0))
    refuse(where, "spacing_deviation = " + std::to_string(spacingDeviation) +
                      " m must be finite and > 0 for a log-normal spacing");
  if (!origin.allFinite()) refuse(where, "origin must be finite");
  if (!std::isfinite(offset)) refuse(where, "offset must be finite");
  if (!(std::isfinite(fisherKappa) && fisherKappa >= 0))
    refuse(where, "fisher_kappa = " + std::to_string(fisherKappa) + " must be finite and >= 0 (0: no scatter)");
  if (!std::isfinite(radius)) refuse(where, "radius must be finite (<= 0: persistent)");
  if (!std::isfinite(discSpacing)) refuse(where, "disc_spacing must be finite");
  if (radius > 0 && discSpacing > 0 && discSpacing < 1e-3 * radius)
    refuse(where, "disc_spacing = " + std::to_string(discSpacing) + " m is below 1e-3 x radius");
  if (discSides < 3 || discSides > 32) refuse(where, "disc_sides = " + std::to_string(discSides) + " must be in [3, 32]");
  if (!(strength.frictionAngle >= 0 && strength.frictionAngle < kPi / 2))
    refuse(where, "friction_angle = " + std::to_string(strength.frictionAngle) + " rad must be in [0, pi/2)");
  if (!(std::isfinite(strength.cohesion) && strength.cohesion >= 0))
    refuse(where, "cohesion = " + std::to_string(strength.cohesion) + " Pa must be finite and >= 0");
  if (!(std::isfinite(strength.tensileStrength) && strength.tensileStrength >= 0))
    refuse(where, "tensile_strength = " + std::to_string(strength.tensileStrength) + " Pa must be finite and >= 0");
}

std::vector<JointPlane> jointPlanes(const JointSetSpec& set, int setIndex, double lo, double hi,
                                    const Eigen::Vector3d& centre, double radius, std::uint64_t seed) {
  const Eigen::Vector3d n = set.normal.normalized();
  std::mt19937_64 rng(seed);
  // Positions along the mean normal: from the set's first plane up past hi,
  // then down past lo (one stream of draws, always in this order).
  const double first = n.dot(set.origin) + set.offset;
  std::vector<double> positions;
  if (set.spacingLaw == SpacingLaw::Fixed) {
    // first + k spacing in [lo, hi], however far `first` lies from the region
    for (double k = std::ceil((lo - first) / set.spacing); first + k * set.spacing <= hi; ++k)
      positions.push_back(first + k * set.spacing);
  } else {
    for (double t = first; t <= hi; t += drawSpacing(set, rng))
      if (t >= lo) positions.push_back(t);
    std::vector<double> downward;
    for (double t = first - drawSpacing(set, rng); t >= lo; t -= drawSpacing(set, rng))
      if (t <= hi) downward.push_back(t);
    positions.insert(positions.begin(), downward.rbegin(), downward.rend());
  }

  std::vector<JointPlane> planes;
  for (double t : positions) {
    // The plane passes through the point at t on the mean normal's axis
    // through the region's centre.
    const Eigen::Vector3d through = centre + (t - n.dot(centre)) * n;
    const Eigen::Vector3d normal = set.fisherKappa > 0 ? drawFisher(n, set.fisherKappa, rng) : n;
    JointPlane plane{normal, normal.dot(through), setIndex, {}};
    if (set.persistent()) {
      planes.push_back(std::move(plane));
      continue;
    }
    // Disc centres on a square grid in the plane, shifted at random per
    // plane, where a disc can reach the region's bounding sphere.
    Eigen::Vector3d e1, e2;
    planeBasis(normal, e1, e2);
    const double pitch = set.discSpacing > 0 ? set.discSpacing : 2 * set.radius;
    const double distance = normal.dot(centre) - plane.offset;
    const Eigen::Vector3d foot = centre - distance * normal;  // region centre projected on the plane
    const double reach = std::sqrt(std::max(0.0, radius * radius - distance * distance)) + set.radius;
    const double shift1 = pitch * uniformOpen(rng), shift2 = pitch * uniformOpen(rng);
    const int cells = int(std::ceil(reach / pitch)) + 1;
    for (int i = -cells; i <= cells; ++i)
      for (int j = -cells; j <= cells; ++j) {
        const double a = i * pitch + shift1 - 0.5 * pitch, b = j * pitch + shift2 - 0.5 * pitch;
        if (a * a + b * b > reach * reach) continue;
        planes.push_back({normal, plane.offset, setIndex, discPolygon(foot + a * e1 + b * e2, normal, set.radius,
                                                                      set.discSides)});
      }
  }
  return planes;
}

}  // namespace rockscour::dem
