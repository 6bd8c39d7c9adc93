#pragma once
// Joint sets of a rock mass and the joint planes they make. Orientation
// conventions (world frame x = east, y = north, z = up):
//   dip / dip direction: dip delta in [0, 90] degrees below horizontal, dip
//     direction alpha clockwise from north; the upward unit normal is
//     (sin delta sin alpha, sin delta cos alpha, cos delta);
//   strike / dip (right-hand rule): the plane dips to the right of the strike
//     direction, alpha = strike + 90 degrees.
// A set's planes are parallel, `spacing` apart along the normal and through a
// point (`origin` + `offset` along the normal), or, with Fisher's kappa > 0,
// each plane's normal is drawn from a Fisher distribution about the mean.
// Spacings are fixed or drawn (exponential, log-normal) from a seeded
// generator: the same seed gives the same planes bitwise on every machine.
// A persistent joint cuts every block it crosses; a non-persistent one only
// within its extent, a disc (a regular polygon of `discSides` sides) of
// `radius`, centred on a square grid of pitch `discSpacing` in its plane.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace rockscour::dem {

// Upward unit normal of a plane of dip and dip direction [rad].
Eigen::Vector3d normalFromDip(double dip, double dipDirection);
// Dip and dip direction [rad] of a plane of normal n (either sign).
void dipOf(const Eigen::Vector3d& n, double& dip, double& dipDirection);
// Regular polygon of `sides` corners at `radius` [m] about `centre`, in the
// plane of unit normal n, counter-clockwise about n: a disc joint.
std::vector<Eigen::Vector3d> discPolygon(const Eigen::Vector3d& centre, const Eigen::Vector3d& n, double radius,
                                         int sides);

enum class SpacingLaw { Fixed, Exponential, LogNormal };

struct JointStrength {
  double frictionAngle = 0.5235987755982988;  // phi [rad]
  double cohesion = 0;                        // c [Pa]
  double tensileStrength = 0;                 // T [Pa]
};

struct JointSetSpec {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // mean unit normal
  double spacing = 1;                                 // mean spacing along the normal [m]
  SpacingLaw spacingLaw = SpacingLaw::Fixed;
  double spacingDeviation = 0;       // standard deviation of a log-normal spacing [m]
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();   // a point the set's grid is measured from [m]
  double offset = 0;                 // shift of the first plane from `origin` along the normal [m]
  double fisherKappa = 0;            // 0: every plane has the mean normal
  // Non-persistent joints: radius [m] of each joint's disc (<= 0: persistent),
  // the pitch of the disc centres in the plane [m] (<= 0: 2 radius), sides.
  double radius = 0;
  double discSpacing = 0;
  int discSides = 8;
  JointStrength strength;
  std::string name;

  bool persistent() const { return !(radius > 0); }
  // Refuses a value outside its limits, naming the parameter (after `where`).
  void validate(const std::string& where) const;
};

// One joint: its plane n . x = d and, when non-persistent, the convex polygon
// (in the plane, counter-clockwise about n) it covers.
struct JointPlane {
  Eigen::Vector3d normal;
  double offset = 0;
  int set = 0;
  std::vector<Eigen::Vector3d> polygon;  // empty: persistent
};

// The planes of `set` (index `setIndex`) that cross the projection range
// [lo, hi] of the region along the set's mean normal, for the region's
// bounding sphere (centre, radius), drawn from `seed`.
std::vector<JointPlane> jointPlanes(const JointSetSpec& set, int setIndex, double lo, double hi,
                                    const Eigen::Vector3d& centre, double radius, std::uint64_t seed);

}  // namespace rockscour::dem
