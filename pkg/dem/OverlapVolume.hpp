#pragma once
// Volume and centroid of the overlap A ∩ B of two convex blocks: the faces of
// A (polygons, world frame) are clipped by the planes of B one plane at a
// time (Sutherland-Hodgman on each face, the cut closed by a cap polygon).
//
// Why: the joint's normal force is the Winkler integral of the overlap,
// F = kn_area * V, acting at the overlap centroid. That force derives from the
// energy 1/2 kn_area ∫ t^2 dA, so a block resting on a face cannot gain energy
// by rocking, which a force at the LP's analytic centre with magnitude from a
// single depth does (measured: a cube at rest on a 30° plane with 40°
// friction bounced off it within 0.04 s).
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pkg/dem/FaceList.hpp"
#include "pkg/dem/OverlapLp.hpp"

namespace rockscour::dem {

struct OverlapVolume {
  double volume = 0;                                   // [m^3]
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // [m]
};

// `vertices` (vertexCount of them) and `faces` (corner indices, any
// orientation) describe block A in the world; `planes` are block B's. `scratch` is reused between calls.
// Polygons stored flat (corners of polygon k: points[start[k] .. start[k+1]))
// so that a reused scratch allocates nothing once warm.
struct PolygonSoup {
  std::vector<Eigen::Vector3d> points;
  std::vector<int> start{0};
  void clear() {
    points.clear();
    start.assign(1, 0);
  }
  int size() const { return int(start.size()) - 1; }
  void close() { start.push_back(int(points.size())); }
};
struct ClipScratch {
  PolygonSoup polygons, next;
  std::vector<Eigen::Vector3d> cap;
  std::vector<double> distance;  // of the current points from the cutting plane
  std::vector<std::pair<double, int>> order, planeOrder;
};
// `inside`, a point of A ∩ B (the analytic centre), orders the cuts: the
// planes closest to it go first, so the polygon soup shrinks to the small
// overlap early and most later planes no longer cut it.
OverlapVolume overlapVolume(const Eigen::Vector3d* vertices, int vertexCount,
                            const FaceList& faces, PlaneSpan planes,
                            const Eigen::Vector3d& inside, ClipScratch& scratch);

}  // namespace rockscour::dem
