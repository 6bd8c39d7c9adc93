#pragma once
// A block's shape in its body frame: origin at the centroid, axes along the
// principal axes of inertia, so the body-frame inertia tensor is diagonal.
// Planes a.x <= b and corners are stored in that frame; a pose (position,
// orientation) places them in the world. Shared by all blocks of one shape.
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pkg/dem/ConvexBlock.hpp"
#include "pkg/dem/ConvexCell.hpp"
#include "pkg/dem/FaceList.hpp"
#include "pkg/dem/OverlapLp.hpp"

namespace rockscour::dem {

static_assert(2 * kMaxPlanesPerBlock <= kMaxOverlapPlanes, "a pair's planes must fit the overlap LP");

struct BlockShape {
  std::vector<Eigen::Vector3d> normals;   // unit, body frame
  std::vector<double> offsets;            // distance of each plane from the centroid [m]
  std::vector<Eigen::Vector3d> vertices;  // body frame [m]
  FaceList faces;                        // corner indices of each face
  double largestFaceArea = 0;             // [m^2], sets the stiffest contact the block can form
  double volume = 0;                      // [m^3]
  Eigen::Vector3d unitInertia = Eigen::Vector3d::Zero();  // principal moments for unit density [m^5]
  double boundingRadius = 0;              // largest corner distance from the centroid [m]
  // Pose of the body frame in the frame the ConvexBlock was defined in: a
  // block "as defined" sits at position = centroid, orientation = axes.
  Eigen::Vector3d definedCentroid = Eigen::Vector3d::Zero();
  Eigen::Quaterniond definedOrientation = Eigen::Quaterniond::Identity();
  // Where each face came from (a rock mass's joint set, a fictitious cut);
  // empty: every face is plain, and contacts take the materials' joint.
  std::vector<FaceTag> faceTags;

  static BlockShape fromBlock(const ConvexBlock& block);
};

}  // namespace rockscour::dem
