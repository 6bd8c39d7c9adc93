#pragma once
// Solid volume fraction of every fluid cell covered by convex bodies
// (polyhedral blocks as face planes, spheres by radius), for the partially
// saturated fluid kernel (pkg/lbm/PartialSaturation.hpp).
//
// Method: each cell's fraction is the integral over its y-z cross-section of
// the body's chord along x, clipped to the cell; the chord of a convex body
// along a line is exact (the line cut by every face plane, or the sphere's
// chord), so only the y-z integral is approximated, by the midpoint rule on
// `subsamples` x `subsamples` lines per cell. One chord serves the whole row
// of cells it crosses. Only bodies whose pose changed are recomputed, and
// only over the cells of their bounding box.
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pkg/coupling/CouplingParameters.hpp"

namespace rockscour::coupling {

struct CoverageGrid {
  std::array<int, 3> cells{1, 1, 1};                // nx, ny, nz
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // lower corner of cell (0, 0, 0) [m]
  double dx = 1;                                     // cell size [m]
  std::array<bool, 3> periodic{true, true, true};    // bodies wrap across periodic axes
  int subsamples = int(kCouplingParameters.at("subsamples").number);  // chords per cell along y and along z
};

class SolidCoverage {
 public:
  explicit SolidCoverage(const CoverageGrid& grid);

  // Register a body; returns its index. Planes n . x <= d (unit n) are in the
  // body frame, about the point the pose places (the centre of mass).
  int addSphere(double radius);
  int addPolyhedron(const std::vector<Eigen::Vector3d>& normals, const std::vector<double>& offsets);
  int size() const { return int(bodies_.size()); }
  const CoverageGrid& grid() const { return grid_; }
  double boundingRadius(int body) const { return bodies_.at(body).boundingRadius; }

  // New poses of all bodies (centre [m], orientation body -> world). Bodies
  // whose pose changed (or is new) are recomputed; returns how many were.
  int update(const std::vector<Eigen::Vector3d>& centres, const std::vector<Eigen::Quaterniond>& orientations);

  // Merged coverage, one entry per covered cell in ascending cell order,
  // kSolidsPerCell (body, fraction) slots each (body -1: unused). A cell covered by more bodies
  // keeps the largest fractions; overflowCount() counts the body-cell
  // contributions that found their cell's slots full.
  const std::vector<long long>& cells() const { return cells_; }
  const std::vector<int>& bodies() const { return slotBodies_; }
  const std::vector<double>& fractions() const { return slotFractions_; }
  long long overflowCount() const { return overflow_; }
  // 1 for a covered cell whose neighbours are all fully covered too (or walls).
  const std::vector<std::uint8_t>& buried() const { return buried_; }
  // Sum of the body's fractions x dx^3 [m^3] (its own cells, before merging).
  double coveredVolume(int body) const;
  // Centroid of that covered volume less the body's centre [m] (across
  // periodic faces the nearest image): the centre of buoyancy's arm.
  Eigen::Vector3d coveredCentroidOffset(int body) const;
  // Cells examined in the last update (the bounding boxes of moved bodies).
  long long examinedCells() const { return examined_; }

 private:
  struct Body {
    double radius = 0;  // sphere radius, or 0 for a polyhedron
    std::vector<Eigen::Vector3d> normals;
    std::vector<double> offsets;
    std::vector<Eigen::Vector3d> corners;  // polyhedron vertices, body frame (tight bounding box)
    double boundingRadius = 0;
    Eigen::Vector3d centre = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
    bool covered = false;
    std::vector<long long> cell;  // global cell indices
    std::vector<double> fraction;
    struct Run {                  // the body's cells of one x-line: cell[begin .. begin + count - 1]
      long long line;
      int begin, count;
    };
    std::vector<Run> runs;        // in the order of `cell`
  };
  int addBody(Body&& body);  // refuses a body wider than a periodic length
  long long cover(Body& body) const;  // returns cells examined
  void merge();
  void markBuried();

  CoverageGrid grid_;
  std::vector<Body> bodies_;
  std::vector<long long> cells_;
  std::vector<int> slotBodies_;
  std::vector<double> slotFractions_;
  std::vector<std::uint8_t> buried_;
  std::vector<std::uint8_t> full_, rowFull_;  // scratch of markBuried: entry full; it and its x-neighbours full
  struct Item {  // one body's fraction of one cell
    long long cell;
    int body;
    double fraction;
  };
  std::vector<Item> items_;                          // scratch of merge: every body's cells, sorted by cell
  std::vector<long long> itemStart_, cursor_;        // scratch of merge: items of x-line l from itemStart_[l]
  std::vector<long long> runStart_, runPlace_;       // scratch of merge: body b's runs from runStart_[b], their items' place
  std::vector<long long> entryStart_;                // entries of x-line l: entryStart_[l] .. entryStart_[l + 1] - 1
  long long overflow_ = 0, examined_ = 0;
  bool merged_ = false;  // merge() has run once (after that, an update where nothing moved keeps its result)
};

}  // namespace rockscour::coupling
