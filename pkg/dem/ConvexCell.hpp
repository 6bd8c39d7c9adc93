#pragma once
// The rock mass generator's working block: a convex polyhedron as faces, each
// a plane n . x <= d with a counter-clockwise (seen from outside) loop of
// corners and a tag saying where the face came from. Cutting by a plane
// splits it into the two convex cells on either side (convex subdivision:
// each cut splits one convex block into two), in time linear in its corners.
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace rockscour::dem {

// Where a face came from.
struct FaceTag {
  // kind >= 0: a joint of joint set `kind`; kRegionFace: the region's
  // boundary; kFictitiousFace: a cut made only to keep blocks convex (the
  // edge of a non-persistent joint, the seam between convex pieces of a
  // non-convex region) that starts bonded with the intact rock's strength.
  static constexpr int kRegionFace = -1, kFictitiousFace = -2;
  int kind = kRegionFace;
  // Id of the plane that made the face (unique over one generation; the two
  // faces of one cut share it), -1 for an outer face of the region.
  int plane = -1;
};

struct CellFace {
  Eigen::Vector3d normal;  // unit, outward
  double offset = 0;       // n . x <= offset [m]
  FaceTag tag;
  std::vector<int> loop;   // corner indices, counter-clockwise seen from outside
};

class ConvexCell {
 public:
  std::vector<Eigen::Vector3d> corners;
  std::vector<CellFace> faces;

  // The cell bounded by planes n_i . x <= d_i (unit normals), tags per plane;
  // built through ConvexBlock::fromPlanes (refuses open or degenerate sets).
  static ConvexCell fromPlanes(const std::vector<Eigen::Vector3d>& normals, const std::vector<double>& offsets,
                               const std::vector<FaceTag>& tags);

  // Splits by the plane n . x = d (n unit): `below` is the part with
  // n . x <= d, `above` the rest; the new faces carry `tag`. Corners within
  // `tolerance` [m] of the plane count as on it. Returns false (and leaves
  // both untouched) when the plane does not cut the cell by more than the
  // tolerance on both sides.
  bool split(const Eigen::Vector3d& n, double d, const FaceTag& tag, double tolerance, ConvexCell& below,
             ConvexCell& above) const;

  // Range of n . x over the corners.
  std::pair<double, double> extent(const Eigen::Vector3d& n) const;
  double volume() const;
  Eigen::Vector3d centroid() const;
  // Centre of the corners and the largest corner distance from it [m].
  std::pair<Eigen::Vector3d, double> boundingSphere() const;
  // Area of face f [m^2].
  double faceArea(int f) const;
};

}  // namespace rockscour::dem
