#pragma once
// A fractured rock mass: a region (one convex polyhedron, or a non-convex one
// as a union of convex pieces) cut into convex blocks by joint sets, after
// SparkRocks (Gardner et al. 2017): each cut splits one convex block into two.
// A cut is not made where either part would have an inscribed radius below
// `minRadius` or a bounding radius above `maxAspectRatio` x its inscribed
// radius (SparkRocks' minRadius and maxAspectRatio). A non-persistent joint
// (a convex polygon) first cuts the blocks it crosses along the sides of its
// polygon (fictitious faces, bonded with the intact rock's strength), then
// the pieces inside them along its plane. Seams between the convex pieces
// of a non-convex region are fictitious too. The result does not depend on
// the thread count.
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pkg/dem/ConvexCell.hpp"
#include "pkg/dem/JointSet.hpp"

namespace rockscour::dem {

// One convex piece of the region: n_i . x <= d_i (normals need not be unit).
struct RegionPiece {
  std::vector<Eigen::Vector3d> normals;
  std::vector<double> offsets;
};

struct RockMassSpec {
  std::vector<RegionPiece> region;
  std::vector<JointSetSpec> sets;
  // Joints given one by one, each belonging to set `set` (its strength); a
  // set with given joints makes no planes of its own.
  std::vector<JointPlane> joints;
  double minRadius = 0;                                              // [m]; 0: no limit
  double maxAspectRatio = std::numeric_limits<double>::infinity();  // bounding / inscribed radius
  double maxBlocks = 1e6;  // refused before cutting when the estimate is larger
  std::uint64_t seed = 0;
};

struct RockMass {
  std::vector<ConvexCell> blocks;
  long long cuts = 0;          // splits made
  long long rejectedCuts = 0;  // splits not made (minRadius, maxAspectRatio)
  int planes = 0;              // joint planes generated (discs counted one by one)
};

// Upper estimate of the block count (each set's planes crossing each piece,
// multiplied over the sets), computed without cutting.
double estimateBlockCount(const RockMassSpec& spec);

// The blocks. Refuses (std::invalid_argument, naming the parameter) bad
// input: an open or degenerate piece, overlapping pieces, a joint set out of
// its limits, and an estimate above maxBlocks.
RockMass generateRockMass(const RockMassSpec& spec);

// Largest inscribed sphere radius of a cell [m] (Chebyshev centre, the
// contact LP of the cell with itself).
double inscribedRadius(const ConvexCell& cell);

}  // namespace rockscour::dem
