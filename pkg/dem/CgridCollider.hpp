#pragma once
// Neighbour search for bodies of very different sizes: CGRID (Williams,
// Perkins & Cook 2003). Bodies are binned by their axis-aligned bounding boxes
// (AABB) into a uniform grid; a body spanning several cells is entered in each
// of them; a pair is reported only from the one cell holding the lower corner
// of the two boxes' intersection, so every candidate pair appears once.
// The grid is sparse: (cell key, body) entries sorted by a radix sort, so the
// memory is O(entries), never O(grid volume).
//
// Verlet-style skin: the boxes are inflated by `margin` on every side when the
// pair list is built; update() rebuilds only when some body's current box is
// no longer inside its inflated box of the last rebuild (it moved or grew by
// more than the margin), or the number of bodies changed.
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace rockscour::dem {

struct Aabb {
  Eigen::Vector3d lo, hi;  // [m]
};

// Candidate pairs (i < j), sorted ascending by (i, j), no duplicates.
using PairList = std::vector<std::pair<int, int>>;

// Reference answers for tests and benchmarks: every pair whose boxes overlap
// (closed intervals: touching boxes count).
PairList bruteForcePairs(const std::vector<Aabb>& boxes);
PairList sweepAndPrunePairs(const std::vector<Aabb>& boxes);  // sort on x, sweep

// (At namespace scope so it can be a default argument inside the class.)
struct CgridSettings {
  double margin = 0;    // skin added to every box when the list is built [m]
  double cellSize = 0;  // grid spacing [m]; 0 = chosen from the box sizes
};

class CgridCollider {
 public:
  using Settings = CgridSettings;
  explicit CgridCollider(Settings s = {});

  // One-shot: pairs of overlapping boxes (boxes used as given, no skin).
  PairList findPairs(const std::vector<Aabb>& boxes);

  // Stepping use: `boxes` are the bodies' current tight boxes. Returns true
  // when the list was rebuilt. pairs() then holds every pair whose current
  // boxes overlap (plus some that are merely within the skin).
  bool update(const std::vector<Aabb>& boxes);
  const PairList& pairs() const { return pairs_; }
  // The bodies were renumbered: the next update() rebuilds.
  void invalidate() { built_ = false; }
  // The last build (checkpoints): its inflated boxes and pairs, and putting them back.
  bool built() const { return built_; }
  const std::vector<Aabb>& builtBoxes() const { return builtBoxes_; }
  void restoreBuild(std::vector<Aabb> builtBoxes, PairList pairs) {
    builtBoxes_ = std::move(builtBoxes);
    pairs_ = std::move(pairs);
    built_ = true;
  }
  int rebuilds() const { return rebuilds_; }
  double cellSize() const { return cellSizeUsed_; }

  // Diagnostics of the last grid build (findPairs or a rebuild in update):
  // (cell, body) entries binned, and bodies too large to bin (tested directly).
  std::size_t entries() const { return entries_; }
  int oversizedBodies() const { return oversized_; }

 private:
  PairList buildPairs(const std::vector<Aabb>& boxes);

  Settings settings_;
  PairList pairs_;
  std::vector<Aabb> builtBoxes_;  // inflated boxes of the last rebuild
  bool built_ = false;
  int rebuilds_ = 0;
  double cellSizeUsed_ = 0;
  std::size_t entries_ = 0;
  int oversized_ = 0;

  // Scratch kept between builds so a rebuild does not reallocate.
  struct BodyCells {
    double lo[3], hi[3];
    std::int32_t firstCell[3];  // cell index of the box's lower corner
  };
  std::vector<BodyCells> bodies_;  // in grid order
  std::vector<int> order_;         // grid order -> caller's body index
  std::vector<std::uint64_t> keys_, keysTmp_;  // (cell << bodyBits) | body
  std::vector<int> oversizedList_;
  PairList rawPairs_;
  std::vector<std::size_t> runStart_;  // first entry of each parallel run of cells
  std::vector<PairList> runPairs_;     // pairs found by each run
};

}  // namespace rockscour::dem
