#pragma once
// A convex polyhedral rock block as a set of face planes n_i . x <= d_i
// (unit outward normals, distances from the block's reference point; Boon et
// al. 2012), with its vertices, faces and exact mass properties. Built from
// planes or from vertices; open, non-convex, degenerate and redundant
// definitions are refused with a message naming the offending plane/vertex.
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace rockscour::dem {

// Planes per block the contact kernels accept (fixed-size scratch buffers);
// blocks with more faces are refused when built.
inline constexpr int kMaxPlanesPerBlock = 64;

struct BlockGeometryError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

class ConvexBlock {
 public:
  // Planes n_i . x <= d_i in the frame of the given points [m]. Normals need
  // not be unit length (they are normalised). A plane that bounds no face is
  // redundant: refused unless dropRedundant, then it is removed.
  static ConvexBlock fromPlanes(const std::vector<Eigen::Vector3d>& normals,
                                const std::vector<double>& distances, bool dropRedundant = false);
  // Convex hull of the vertices; every vertex must be a corner of the hull.
  static ConvexBlock fromVertices(const std::vector<Eigen::Vector3d>& vertices);
  // A block whose faces are known already (the cells of a convex subdivision,
  // RockMass.hpp): plane i (unit normal) bounds face i, faces[i] its corner
  // loop, counter-clockwise seen from outside. Skips the corner search; checks
  // that every corner lies inside every plane and on its faces' planes.
  static ConvexBlock fromFaces(const std::vector<Eigen::Vector3d>& normals, const std::vector<double>& distances,
                               const std::vector<Eigen::Vector3d>& vertices,
                               const std::vector<std::vector<int>>& faces);

  // Geometry in the input frame [m].
  const std::vector<Eigen::Vector3d>& vertices() const { return vertices_; }
  const std::vector<std::vector<int>>& faces() const { return faces_; }  // counter-clockwise seen from outside
  const std::vector<Eigen::Vector3d>& normals() const { return normals_; }
  const std::vector<double>& distances() const { return distances_; }  // from the input origin
  // Mass properties for unit density: volume [m^3], centroid [m], inertia
  // tensor about the centroid [m^5] (multiply by density for kg m^2).
  double volume() const { return volume_; }
  const Eigen::Vector3d& centroid() const { return centroid_; }
  const Eigen::Matrix3d& inertia() const { return inertia_; }
  // Principal moments (ascending) and axes (columns, right-handed).
  const Eigen::Vector3d& principalMoments() const { return principalMoments_; }
  const Eigen::Matrix3d& principalAxes() const { return principalAxes_; }
  // Plane distances measured from the centroid (the block's body frame origin).
  std::vector<double> distancesFromCentroid() const;

 private:
  void buildFaces(double tolerance);
  // fromPlanes, with `roundOff` [m]: how far the input may be from exact
  // (the rounding of coordinates far from the origin), a floor of the tolerances.
  static ConvexBlock build(const std::vector<Eigen::Vector3d>& normals, const std::vector<double>& distances,
                           bool dropRedundant, double roundOff);
  void computeMassProperties();
  // Move the block by t [m] (corners, plane distances, centroid).
  void translate(const Eigen::Vector3d& t);
  std::vector<Eigen::Vector3d> normals_;
  std::vector<double> distances_;
  std::vector<Eigen::Vector3d> vertices_;
  std::vector<std::vector<int>> faces_;
  double volume_ = 0;
  Eigen::Vector3d centroid_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia_ = Eigen::Matrix3d::Zero();
  Eigen::Vector3d principalMoments_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d principalAxes_ = Eigen::Matrix3d::Identity();
};

}  // namespace rockscour::dem
