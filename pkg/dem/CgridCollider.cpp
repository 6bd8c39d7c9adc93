// CGRID neighbour search (Williams, Perkins & Cook 2003) and the two reference
// searches (brute force, sweep and prune) it is tested and timed against.
#include "pkg/dem/CgridCollider.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Kokkos_Core.hpp>

namespace rockscour::dem {

namespace {

const char* const kAxis[3] = {"x", "y", "z"};

// A body whose box would cover more cells than this is not binned but tested
// against every other body directly (O(N) each). Without the cap one huge
// body (a floor slab under small blocks) could cost more entries than all the
// others together; with it the grid stays sized by the bulk of the bodies.
constexpr double kMaxCellsPerBody = 4096;  // 16^3
// Cost of one (cell, body) entry (generate, two radix passes, scan) relative
// to one pair test in a cell; measured ratio on random packings, 1:1 to 1:100.
constexpr double kEntryCost = 2.0;
// Cell-size candidates are evaluated on at most this many bodies.
constexpr int kCellSizeSample = 4096;
// Per-axis and total cell-count limits keep (cell << bodyBits | body) in 64 bits.
constexpr double kMaxCellsPerAxis = 1 << 30;
// Entries per parallel run of cells: below this a run costs less than starting it.
constexpr std::size_t kEntriesPerRun = 2048;

void checkParameter(double value, const char* name) {
  if (!(std::isfinite(value) && value >= 0)) {
    std::ostringstream msg;
    msg << "CgridCollider: " << name << " must be a finite number >= 0 [m], got " << value;
    throw std::invalid_argument(msg.str());
  }
}

void checkBoxes(const std::vector<Aabb>& boxes) {
  if (boxes.size() > std::size_t(std::numeric_limits<int>::max()))
    throw std::invalid_argument("CgridCollider: too many boxes (" + std::to_string(boxes.size()) + ")");
  for (std::size_t i = 0; i < boxes.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      const double lo = boxes[i].lo[a], hi = boxes[i].hi[a];
      if (std::isfinite(lo) && std::isfinite(hi) && lo <= hi) continue;
      std::ostringstream msg;
      msg << "box " << i << ": ";
      if (!std::isfinite(lo))
        msg << "lo." << kAxis[a] << " is not finite (" << lo << ")";
      else if (!std::isfinite(hi))
        msg << "hi." << kAxis[a] << " is not finite (" << hi << ")";
      else
        msg << "lo." << kAxis[a] << " = " << lo << " > hi." << kAxis[a] << " = " << hi;
      throw std::invalid_argument(msg.str());
    }
}

// Closed intervals: touching boxes overlap. Works on Aabb and on the
// collider's packed body records alike.
template <class Box>
inline bool overlap(const Box& p, const Box& q) {
  return p.lo[0] <= q.hi[0] && q.lo[0] <= p.hi[0] && p.lo[1] <= q.hi[1] && q.lo[1] <= p.hi[1] &&
         p.lo[2] <= q.hi[2] && q.lo[2] <= p.hi[2];
}

// (i, j) with i < j into ascending order: counting sort by i (O(N + pairs)),
// then each body's few partners sorted; cheaper than sorting all pairs.
PairList sortedPairs(const PairList& raw, int n) {
  std::vector<int> start(std::size_t(n) + 1, 0);
  for (const auto& p : raw) ++start[p.first + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<int> partner(raw.size());
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (const auto& p : raw) partner[fill[p.first]++] = p.second;
  PairList out(raw.size());
  for (int i = 0; i < n; ++i) {
    std::sort(partner.begin() + start[i], partner.begin() + start[i + 1]);
    for (int k = start[i]; k < start[i + 1]; ++k) out[k] = {i, partner[k]};
  }
  return out;
}

int bitsFor(std::uint64_t maxValue) {
  int bits = 0;
  while (bits < 64 && (maxValue >> bits) != 0) ++bits;
  return bits;
}

// Stable LSD radix sort of `keys` on bits [lowBit, lowBit + bits). Entries are
// generated in ascending body order, so after sorting on the cell bits alone
// the bodies of one cell are still ascending (pairs come out with i < j).
void radixSort(std::vector<std::uint64_t>& keys, std::vector<std::uint64_t>& tmp, int lowBit,
               int bits) {
  if (bits <= 0 || keys.size() < 2) return;
  const int passes = (bits + 10) / 11;
  const int digitBits = (bits + passes - 1) / passes;
  const std::uint64_t digitMask = (std::uint64_t(1) << digitBits) - 1;
  std::vector<std::size_t> count(std::size_t(1) << digitBits);
  tmp.resize(keys.size());
  for (int pass = 0; pass < passes; ++pass) {
    const int shift = lowBit + pass * digitBits;
    std::fill(count.begin(), count.end(), 0);
    for (std::uint64_t k : keys) ++count[(k >> shift) & digitMask];
    std::size_t sum = 0;
    for (auto& c : count) {
      const std::size_t here = c;
      c = sum;
      sum += here;
    }
    for (std::uint64_t k : keys) tmp[count[(k >> shift) & digitMask]++] = k;
    keys.swap(tmp);
  }
}

// Automatic cell size. A single rule such as "median box size" is poor for
// wide size distributions: at 1:100 (log-uniform) most of the volume belongs
// to the large bodies, which then cover ~10^3 cells each. Instead the cell
// size minimises an estimate of the work of a build, evaluated for candidates
// h = median size * 2^(k/2), from half the median up to the largest size:
//   entries  E(h) = sum_i prod_a (extent_ia / h + 1)   (expected cells per box)
//   pair tests P(h) = E^2 / (2 G(h)),  G = cells of the bodies' bounding box
//                (entries spread at random over the occupied region)
//   oversized bodies cost N box tests each (weight 1/2: a tight loop).
//   cost = kEntryCost * E + P + oversized tests
// The estimate is taken on a strided sample of at most kCellSizeSample bodies,
// so choosing costs O(1) beyond the O(N) bounding-box pass. Clustered scenes
// (bodies filling a small part of their bounding box) make P underestimated,
// i.e. the cells somewhat too large: a constant factor, not a change of order.
double automaticCellSize(const std::vector<Aabb>& boxes, const Eigen::Array3d& span) {
  const int n = int(boxes.size());
  const int stride = std::max(1, n / kCellSizeSample);
  std::vector<Eigen::Array3d> extents;
  extents.reserve(std::size_t(n / stride) + 1);
  for (int i = 0; i < n; i += stride) extents.push_back((boxes[i].hi - boxes[i].lo).array());
  std::vector<double> size(extents.size());
  for (std::size_t k = 0; k < extents.size(); ++k) size[k] = extents[k].maxCoeff();
  const double largest = *std::max_element(size.begin(), size.end());
  auto mid = size.begin() + size.size() / 2;
  std::nth_element(size.begin(), mid, size.end());
  double base = *mid;
  if (!(base > 0)) base = largest;                                      // mostly point boxes
  if (!(base > 0)) base = span.maxCoeff() / std::cbrt(double(n));        // all point boxes
  if (!(base > 0)) return 1.0;                                           // all at one point

  const double scale = double(n) / double(extents.size());
  double bestH = base, bestCost = std::numeric_limits<double>::infinity();
  for (int k = -2; k <= 24; ++k) {
    const double h = base * std::pow(2.0, 0.5 * k);
    double entries = 0, oversized = 0;
    for (const auto& e : extents) {
      const double cells = (e / h + 1.0).prod();
      if (cells > kMaxCellsPerBody)
        oversized += 1;
      else
        entries += cells;
    }
    entries *= scale;
    oversized *= scale;
    const double gridCells = (span / h).max(1.0).prod();
    const double cost = kEntryCost * entries + entries * entries / (2 * gridCells) + 0.5 * oversized * n;
    if (cost < bestCost) {
      bestCost = cost;
      bestH = h;
    }
    if (h > largest) break;  // larger cells only crowd the cells further
  }
  return bestH;
}

}  // namespace

PairList bruteForcePairs(const std::vector<Aabb>& boxes) {
  checkBoxes(boxes);
  const int n = int(boxes.size());
  PairList out;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (overlap(boxes[i], boxes[j])) out.emplace_back(i, j);
  return out;
}

PairList sweepAndPrunePairs(const std::vector<Aabb>& boxes) {
  checkBoxes(boxes);
  const int n = int(boxes.size());
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return boxes[a].lo.x() < boxes[b].lo.x() || (boxes[a].lo.x() == boxes[b].lo.x() && a < b);
  });
  std::vector<Aabb> sorted(n);
  for (int s = 0; s < n; ++s) sorted[s] = boxes[order[s]];
  PairList raw;
  for (int s = 0; s < n; ++s) {
    const Aabb& p = sorted[s];
    // Later boxes start at or after p.lo.x: they overlap p in x iff they start by p.hi.x.
    for (int t = s + 1; t < n && sorted[t].lo.x() <= p.hi.x(); ++t) {
      const Aabb& q = sorted[t];
      if (p.lo.y() <= q.hi.y() && q.lo.y() <= p.hi.y() && p.lo.z() <= q.hi.z() &&
          q.lo.z() <= p.hi.z())
        raw.emplace_back(std::min(order[s], order[t]), std::max(order[s], order[t]));
    }
  }
  return sortedPairs(raw, n);
}

CgridCollider::CgridCollider(Settings s) : settings_(s) {
  checkParameter(s.margin, "margin");
  checkParameter(s.cellSize, "cellSize");
}

PairList CgridCollider::findPairs(const std::vector<Aabb>& boxes) {
  checkBoxes(boxes);
  return buildPairs(boxes);
}

bool CgridCollider::update(const std::vector<Aabb>& boxes) {
  checkBoxes(boxes);
  bool rebuild = !built_ || boxes.size() != builtBoxes_.size();
  for (std::size_t i = 0; !rebuild && i < boxes.size(); ++i) {
    const Aabb &now = boxes[i], &skin = builtBoxes_[i];
    rebuild = !((now.lo.array() >= skin.lo.array()).all() && (now.hi.array() <= skin.hi.array()).all());
  }
  if (!rebuild) return false;
  std::vector<Aabb> inflated(boxes);
  for (auto& b : inflated) {
    b.lo.array() -= settings_.margin;
    b.hi.array() += settings_.margin;
  }
  checkBoxes(inflated);  // only fails when the margin overflows a coordinate
  pairs_ = buildPairs(inflated);
  builtBoxes_ = std::move(inflated);
  built_ = true;
  ++rebuilds_;
  return true;
}

PairList CgridCollider::buildPairs(const std::vector<Aabb>& boxes) {
  const int n = int(boxes.size());
  entries_ = 0;
  oversized_ = 0;
  if (n < 2) {
    cellSizeUsed_ = settings_.cellSize;
    return {};
  }

  Eigen::Array3d origin = Eigen::Array3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Array3d top = -origin;
  for (const auto& b : boxes) {
    origin = origin.min(b.lo.array());
    top = top.max(b.hi.array());
  }
  const Eigen::Array3d span = top - origin;
  if (!span.isFinite().all())
    throw std::invalid_argument("CgridCollider: the boxes span more than the double range");

  double h = settings_.cellSize > 0 ? settings_.cellSize : automaticCellSize(boxes, span);
  // Keys (cell << bodyBits) | body must fit in 64 bits: in a scene sparse
  // enough to break this (> 2^40 cells per body) larger cells cost nothing.
  const int bodyBits = std::max(1, bitsFor(std::uint64_t(n - 1)));
  const double maxCells = std::ldexp(1.0, 62 - bodyBits);
  Eigen::Array3d cellsPerAxis;
  for (int attempt = 0;; ++attempt) {
    cellsPerAxis = (span * (1.0 / h)).floor() + 1.0;
    const double worst = std::max(cellsPerAxis.prod() / maxCells, cellsPerAxis.maxCoeff() / kMaxCellsPerAxis);
    if (worst <= 1 || attempt > 64) break;
    h *= 1.01 * std::max(std::cbrt(worst), 1.0 + 1e-6);
  }
  cellSizeUsed_ = h;
  const double invH = 1.0 / h;
  const std::uint64_t nx = std::uint64_t(cellsPerAxis[0]), ny = std::uint64_t(cellsPerAxis[1]);

  // The cell of a coordinate is floor((x - origin) / h), always computed as
  // (x - origin) * invH: monotone in x, so the lower corner of two boxes'
  // intersection, max(lo_i, lo_j), lies in cell max(cell(lo_i), cell(lo_j)),
  // which both boxes cover when they overlap (touching included): the
  // uniqueness rule needs no more arithmetic than the stored first cells.
  const auto cellOf = [&](double x, int a) { return std::int32_t((x - origin[a]) * invH); };
  const std::uint64_t cellCount = nx * ny * std::uint64_t(cellsPerAxis[2]);
  const int cellBits = bitsFor(cellCount - 1);
  const std::uint64_t bodyMask = (std::uint64_t(1) << bodyBits) - 1;
  const auto key = [&](std::uint64_t x, std::uint64_t y, std::uint64_t z) { return (z * ny + y) * nx + x; };

  // Bodies are renumbered in the order of their first cell, so that the
  // bodies met in neighbouring cells lie close in memory: with the caller's
  // numbering the pair tests were dominated by cache misses.
  keys_.resize(n);
  for (int i = 0; i < n; ++i)
    keys_[i] = (key(cellOf(boxes[i].lo[0], 0), cellOf(boxes[i].lo[1], 1), cellOf(boxes[i].lo[2], 2))
                << bodyBits) | std::uint64_t(i);
  radixSort(keys_, keysTmp_, bodyBits, cellBits);
  order_.resize(n);
  bodies_.resize(n);
  oversizedList_.clear();
  std::size_t total = 0;
  for (int r = 0; r < n; ++r) {
    const int i = int(keys_[r] & bodyMask);
    order_[r] = i;
    BodyCells& b = bodies_[r];
    double cells = 1;
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = boxes[i].lo[a];
      b.hi[a] = boxes[i].hi[a];
      b.firstCell[a] = cellOf(b.lo[a], a);
      cells *= double(cellOf(b.hi[a], a) - b.firstCell[a] + 1);
    }
    if (cells > kMaxCellsPerBody)
      oversizedList_.push_back(r);
    else
      total += std::size_t(cells);
  }

  // (cell, body) entries, sorted by cell; within a cell by (new) body number.
  keys_.resize(total);
  std::size_t e = 0, o = 0;
  for (int r = 0; r < n; ++r) {
    if (o < oversizedList_.size() && oversizedList_[o] == r) {
      ++o;
      continue;
    }
    const BodyCells& b = bodies_[r];
    const std::int32_t lastX = cellOf(b.hi[0], 0), lastY = cellOf(b.hi[1], 1), lastZ = cellOf(b.hi[2], 2);
    for (std::int32_t z = b.firstCell[2]; z <= lastZ; ++z)
      for (std::int32_t y = b.firstCell[1]; y <= lastY; ++y) {
        const std::uint64_t row = key(0, y, z);
        for (std::int32_t x = b.firstCell[0]; x <= lastX; ++x)
          keys_[e++] = ((row + std::uint64_t(x)) << bodyBits) | std::uint64_t(r);
      }
  }
  entries_ = total;
  oversized_ = int(oversizedList_.size());
  radixSort(keys_, keysTmp_, bodyBits, cellBits);

  // Pair tests, cell by cell, in parallel over runs of whole cells; each run
  // reports into its own list. The lists are merged and sorted below, so the
  // result does not depend on the number of threads.
  const auto report = [&](PairList& out, int r, int s) {
    const int i = order_[r], j = order_[s];
    out.emplace_back(std::min(i, j), std::max(i, j));
  };
  const auto cellAt = [&](std::size_t entry) { return keys_[entry] >> bodyBits; };
  const std::size_t runs = std::min<std::size_t>(
      std::size_t(4 * Kokkos::DefaultHostExecutionSpace().concurrency()), total / kEntriesPerRun + 1);
  runStart_.assign(runs + 1, total);
  for (std::size_t k = 0; k < runs; ++k) {
    std::size_t start = k * total / runs;  // moved forward to the first entry of a cell
    while (start > 0 && start < total && cellAt(start) == cellAt(start - 1)) ++start;
    runStart_[k] = std::max(start, k ? runStart_[k - 1] : 0);
  }
  runPairs_.resize(runs);
  Kokkos::parallel_for(
      "rockscour::dem::cgrid_pair_tests", Kokkos::RangePolicy<Kokkos::DefaultHostExecutionSpace>(0, runs),
      [&](std::size_t k) {
        PairList& found = runPairs_[k];
        found.clear();
        for (std::size_t begin = runStart_[k]; begin < runStart_[k + 1];) {
          const std::uint64_t cell = cellAt(begin);
          std::size_t end = begin + 1;
          while (end < total && cellAt(end) == cell) ++end;
          if (end - begin >= 2) {
            const std::int32_t cx = std::int32_t(cell % nx);
            const std::int32_t cy = std::int32_t((cell / nx) % ny);
            const std::int32_t cz = std::int32_t(cell / nx / ny);
            for (std::size_t p = begin; p + 1 < end; ++p) {
              const int r = int(keys_[p] & bodyMask);
              const BodyCells& A = bodies_[r];
              for (std::size_t q = p + 1; q < end; ++q) {
                const int s = int(keys_[q] & bodyMask);
                const BodyCells& B = bodies_[s];
                // Non-short-circuit: the outcome is unpredictable, a branch per
                // test cost more than evaluating all of them.
                const bool hit = (A.lo[0] <= B.hi[0]) & (B.lo[0] <= A.hi[0]) & (A.lo[1] <= B.hi[1]) &
                                 (B.lo[1] <= A.hi[1]) & (A.lo[2] <= B.hi[2]) & (B.lo[2] <= A.hi[2]) &
                                 (std::max(A.firstCell[0], B.firstCell[0]) == cx) &
                                 (std::max(A.firstCell[1], B.firstCell[1]) == cy) &
                                 (std::max(A.firstCell[2], B.firstCell[2]) == cz);
                if (hit) report(found, r, s);
              }
            }
          }
          begin = end;
        }
      });
  rawPairs_.clear();
  for (const PairList& found : runPairs_) rawPairs_.insert(rawPairs_.end(), found.begin(), found.end());

  // Oversized bodies against all others; a pair of two oversized bodies is
  // taken once, from the lower-numbered one.
  if (!oversizedList_.empty()) {
    std::vector<char> isOversized(n, 0);
    for (int big : oversizedList_) isOversized[big] = 1;
    for (int big : oversizedList_)
      for (int s = 0; s < n; ++s)
        if (s != big && !(isOversized[s] && s < big) && overlap(bodies_[big], bodies_[s])) report(rawPairs_, big, s);
  }
  return sortedPairs(rawPairs_, n);
}

}  // namespace rockscour::dem
