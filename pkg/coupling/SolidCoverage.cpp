#include "pkg/coupling/SolidCoverage.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "pkg/common/Pack.hpp"
#include "pkg/common/Require.hpp"
#include "pkg/coupling/CouplingParameters.hpp"
#include "pkg/dem/ConvexBlock.hpp"
#include "pkg/lbm/SolidSlots.hpp"

namespace rockscour::coupling {

SolidCoverage::SolidCoverage(const CoverageGrid& grid) : grid_(grid) {
  for (int n : grid_.cells) require(n >= 1, "coverage grid must have at least one cell along every axis");
  require(std::isfinite(grid_.dx) && grid_.dx > 0, "coverage grid cell size dx must be finite and > 0");
  require(grid_.origin.allFinite(), "coverage grid origin must be finite");
  kCouplingParameters.check("subsamples", grid_.subsamples, Spelling::Python);
}

int SolidCoverage::addSphere(double radius) {
  require(std::isfinite(radius) && radius > 0, "sphere radius " + std::to_string(radius) + " must be > 0");
  Body b;
  b.radius = radius;
  b.boundingRadius = radius;
  return addBody(std::move(b));
}

int SolidCoverage::addBody(Body&& b) {
  // A body's cells along a periodic axis must not reach its own image: the
  // bounding diameter plus the one cell it may straddle, at most the period
  // (cover() keeps at most one period of cells; beyond it a fraction would be
  // dropped or wrap onto the body itself).
  const char axis[] = "xyz";
  for (int a = 0; a < 3; ++a)
    require(!grid_.periodic[a] || 2 * b.boundingRadius + grid_.dx <= grid_.cells[a] * grid_.dx,
            "body " + std::to_string(size()) + ": bounding diameter " + std::to_string(2 * b.boundingRadius) +
                " m plus one cell is wider than the periodic length " + std::to_string(grid_.cells[a] * grid_.dx) +
                " m along " + axis[a] + ", so it would reach its own periodic image: make the domain longer "
                "along " + axis[a] + " or the body smaller");
  bodies_.push_back(std::move(b));
  return size() - 1;
}

int SolidCoverage::addPolyhedron(const std::vector<Eigen::Vector3d>& normals, const std::vector<double>& offsets) {
  require(normals.size() >= 4 && normals.size() == offsets.size(),
          "a polyhedron needs >= 4 planes, as many normals as offsets");
  Body b;
  for (std::size_t i = 0; i < normals.size(); ++i) {
    const double length = normals[i].norm();
    require(std::isfinite(length) && length > 0 && std::isfinite(offsets[i]) && offsets[i] > 0,
            "plane " + std::to_string(i) + " must have a finite non-zero normal and an offset > 0 "
            "(the centre lies inside the block)");
    b.normals.push_back(normals[i] / length);
    b.offsets.push_back(offsets[i] / length);
  }
  // The block's own checks refuse open, degenerate and redundant plane sets;
  // its corners give the bounding radius.
  const dem::ConvexBlock block = dem::ConvexBlock::fromPlanes(b.normals, b.offsets);
  b.corners = block.vertices();
  for (const Eigen::Vector3d& corner : b.corners) b.boundingRadius = std::max(b.boundingRadius, corner.norm());
  return addBody(std::move(b));
}

int SolidCoverage::update(const std::vector<Eigen::Vector3d>& centres,
                          const std::vector<Eigen::Quaterniond>& orientations) {
  require(int(centres.size()) == size() && int(orientations.size()) == size(),
          "coverage update needs a centre and an orientation for each of the " + std::to_string(size()) +
              " bodies");
  std::vector<int> moved;
  for (int i = 0; i < size(); ++i) {
    Body& b = bodies_[i];
    // (messages built only on failure: this loop runs over every body each step)
    if (!(centres[i].allFinite() && orientations[i].coeffs().allFinite()))
      require(false, "pose of body " + std::to_string(i) + " is not finite");
    if (!(orientations[i].norm() > 0))
      require(false, "orientation of body " + std::to_string(i) + " is the zero quaternion");
    const Eigen::Quaterniond q = orientations[i].normalized();
    const bool same = b.covered && b.centre == centres[i] && b.orientation.coeffs() == q.coeffs();
    if (same) continue;
    b.centre = centres[i];
    b.orientation = q;
    moved.push_back(i);
  }
  long long examined = 0;
  // One body per thread: bodies are independent, their cell lists private.
#pragma omp parallel for schedule(dynamic) reduction(+ : examined) if (moved.size() > 1)
  for (std::size_t i = 0; i < moved.size(); ++i) {
    Body& b = bodies_[moved[i]];
    examined += cover(b);
    b.covered = true;
  }
  examined_ = examined;
  // Nothing moved: the merged cells of the last update still hold.
  if (!moved.empty() || !merged_) merge();
  merged_ = true;
  return int(moved.size());
}

long long SolidCoverage::cover(Body& body) const {
  const double dx = grid_.dx;
  const int ns = grid_.subsamples;
  const Eigen::Vector3d centre = (body.centre - grid_.origin) / dx;  // cell units from the grid origin
  // Bounding box in cells, lo..hi inclusive: the rotated corners' extent (a
  // sphere's for a sphere), at most the grid along a periodic axis (a body
  // never overlaps its own image) and clipped to it otherwise.
  Eigen::Vector3d lower = centre - Eigen::Vector3d::Constant(body.radius / dx);
  Eigen::Vector3d upper = centre + Eigen::Vector3d::Constant(body.radius / dx);
  if (body.radius <= 0) {
    lower = upper = centre;
    const Eigen::Matrix3d rotation = body.orientation.toRotationMatrix() / dx;
    for (const Eigen::Vector3d& corner : body.corners) {
      const Eigen::Vector3d p = centre + rotation * corner;
      lower = lower.cwiseMin(p);
      upper = upper.cwiseMax(p);
    }
  }
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = int(std::floor(lower[a]));
    hi[a] = int(std::floor(upper[a]));
    const int n = grid_.cells[a];
    if (grid_.periodic[a]) {
      if (hi[a] - lo[a] + 1 > n) hi[a] = lo[a] + n - 1;
    } else {
      lo[a] = std::max(lo[a], 0);
      hi[a] = std::min(hi[a], n - 1);
    }
  }
  body.cell.clear();
  body.fraction.clear();
  body.runs.clear();
  if (lo[0] > hi[0] || lo[1] > hi[1] || lo[2] > hi[2]) return 0;
  const int bx = hi[0] - lo[0] + 1, by = hi[1] - lo[1] + 1, bz = hi[2] - lo[2] + 1;
  std::vector<double> box(std::size_t(bx) * by * bz, 0.0);

  // World planes n . p <= d in cell units, solved for the x of the line
  // (y, z): x <= a - b y - c z where n_x > 0 (exits), x >= ... where n_x < 0
  // (entries); a plane parallel to x keeps or empties the whole line.
  struct LineBound {
    double a, b, c;
  };
  std::vector<LineBound> exits, entries, sides;
  for (std::size_t i = 0; i < body.normals.size(); ++i) {
    const Eigen::Vector3d n = body.orientation * body.normals[i];
    const double d = body.offsets[i] / dx + n.dot(centre);
    if (std::abs(n[0]) > 1e-14) (n[0] > 0 ? exits : entries).push_back({d / n[0], n[1] / n[0], n[2] / n[0]});
    else sides.push_back({d, n[1], n[2]});
  }
  const double radius2 = (body.radius / dx) * (body.radius / dx);
  const double weight = 1.0 / (double(ns) * ns);
  const double xBegin = lo[0], xEnd = hi[0] + 1;

  // The ns x ns chords of one cell row (j, k) are done together, as arrays
  // the compiler vectorises: offsets (oy, oz) of chord l in the row's cross
  // section, then its entry t0 and exit t1 along x.
  const int chords = ns * ns;
  // rockscour::min / max (pkg/common/Pack.hpp) return by value: std::min
  // returns a reference, which keeps GCC from vectorising these loops.
  std::vector<double> scratch(4 * std::size_t(chords));
  // (restrict: the four arrays never alias, so the loops vectorise)
  double* __restrict__ oy = scratch.data();
  double* __restrict__ oz = oy + chords;
  double* __restrict__ t0 = oz + chords;
  double* __restrict__ t1 = t0 + chords;
  for (int l = 0; l < chords; ++l) {
    oy[l] = (l % ns + 0.5) / ns;
    oz[l] = (l / ns + 0.5) / ns;
  }
  using Cells = Pack<double, 4>;
  Cells lane;  // 0, 1, 2, 3: the cells' offsets in a Pack
  for (int m = 0; m < Cells::width; ++m) lane.v[m] = m;
  for (int k = 0; k < bz; ++k)
    for (int j = 0; j < by; ++j) {
      const double y0 = lo[1] + j, z0 = lo[2] + k;
      for (int l = 0; l < chords; ++l) {
        t0[l] = xBegin;
        t1[l] = xEnd;
      }
      if (body.radius > 0) {
#pragma omp simd
        for (int l = 0; l < chords; ++l) {
          const double ry = y0 + oy[l] - centre[1], rz = z0 + oz[l] - centre[2];
          const double h2 = radius2 - ry * ry - rz * rz;
          const double h = h2 > 0 ? std::sqrt(max(h2, 0.0)) : -1.0;  // -1: the chord misses
          t0[l] = max(t0[l], centre[0] - h);
          t1[l] = min(t1[l], centre[0] + h);
        }
      } else {
        for (const LineBound& p : exits) {
          const double base = p.a - p.b * y0 - p.c * z0, pb = p.b, pc = p.c;
#pragma omp simd
          for (int l = 0; l < chords; ++l) t1[l] = min(t1[l], base - pb * oy[l] - pc * oz[l]);
        }
        for (const LineBound& p : entries) {
          const double base = p.a - p.b * y0 - p.c * z0, pb = p.b, pc = p.c;
#pragma omp simd
          for (int l = 0; l < chords; ++l) t0[l] = max(t0[l], base - pb * oy[l] - pc * oz[l]);
        }
        for (const LineBound& p : sides) {
          const double base = p.a - p.b * y0 - p.c * z0, pb = p.b, pc = p.c;
#pragma omp simd
          for (int l = 0; l < chords; ++l) t1[l] = base - pb * oy[l] - pc * oz[l] < 0 ? xBegin : t1[l];
        }
      }
      // Cells the row's chords reach; a missed chord (t1 <= t0) adds nothing.
      double first = xEnd, last = xBegin;
#pragma omp simd reduction(min : first) reduction(max : last)
      for (int l = 0; l < chords; ++l) {
        t1[l] = max(t1[l], t0[l]);
        first = t1[l] > t0[l] ? min(first, t0[l]) : first;
        last = max(last, t1[l]);
      }
      if (!(first < last)) continue;
      // Cell i gets the length of each chord inside [i, i + 1), summed over
      // the chords for a Pack of consecutive cells at once: no sum across a
      // vector's lanes per cell (with the vector along the chords, that sum,
      // stored and re-read, had cost a third of the integral).
      double* row = &box[(std::size_t(k) * by + j) * bx];
      const int i0 = int(std::floor(first)), i1 = std::min(int(std::floor(last)), hi[0]);
      for (int i = i0; i <= i1; i += Cells::width) {
        const Cells start = Cells(double(i)) + lane;
        Cells length(0.0);
        for (int l = 0; l < chords; ++l)
          length += min(max(Cells(t1[l]) - start, 0.0), 1.0) - min(max(Cells(t0[l]) - start, 0.0), 1.0);
        for (int m = 0; m < Cells::width && i + m <= i1; ++m) row[i + m - lo[0]] = weight * length.v[m];
      }
    }

  // Grid index of every box cell: coordinates wrapped once per axis (an
  // integer division per cell would cost more than the chords).
  std::vector<long long> wrapped(std::size_t(bx) + by + bz);
  long long* wx = wrapped.data();
  long long* wy = wx + bx;
  long long* wz = wy + by;
  const int extent[3] = {bx, by, bz};
  long long* axes[3] = {wx, wy, wz};
  for (int a = 0; a < 3; ++a) {
    const int n = grid_.cells[a];
    int c = lo[a];
    if (grid_.periodic[a]) c = ((c % n) + n) % n;
    for (int i = 0; i < extent[a]; ++i, c = c + 1 == n && grid_.periodic[a] ? 0 : c + 1) axes[a][i] = c;
  }
  const long long nx = grid_.cells[0], nxy = nx * grid_.cells[1];
  for (int k = 0; k < bz; ++k)
    for (int j = 0; j < by; ++j) {
      const double* row = &box[(std::size_t(k) * by + j) * bx];
      const long long base = nx * wy[j] + nxy * wz[k];
      const int begin = int(body.cell.size());
      for (int i = 0; i < bx; ++i) {
        if (row[i] <= 0) continue;
        body.cell.push_back(base + wx[i]);
        body.fraction.push_back(std::min(row[i], 1.0));
      }
      if (int(body.cell.size()) > begin)
        body.runs.push_back({wy[j] + grid_.cells[1] * wz[k], begin, int(body.cell.size()) - begin});
    }
  return (long long)box.size();
}

void SolidCoverage::merge() {
  constexpr int slots = lbm::kSolidsPerCell;
  // Every body's (cell, fraction) sorted by cell, the order the fluid lattice
  // takes: a counting sort by x-line of the bodies' runs (a body's cells of
  // one x-line), then each line's few items sorted by cell. Runs are placed
  // in body order and both sorts are stable, so a cell's bodies stay in body
  // order, the order its slots are filled in. (No dense map of the grid: its
  // lookups, scattered over 4 bytes per grid cell, had cost as much as the
  // chords.) Only the placing of the runs is serial: a few per body and line.
  const long long lines = (long long)grid_.cells[1] * grid_.cells[2];
  const int n = size();
  itemStart_.assign(lines + 1, 0);
  runStart_.resize(n + 1);
  runStart_[0] = 0;
  for (int b = 0; b < n; ++b) {
    for (const Body::Run& run : bodies_[b].runs) itemStart_[run.line + 1] += run.count;
    runStart_[b + 1] = runStart_[b] + (long long)bodies_[b].runs.size();
  }
  for (long long l = 0; l < lines; ++l) itemStart_[l + 1] += itemStart_[l];
  cursor_.assign(itemStart_.begin(), itemStart_.end() - 1);
  runPlace_.resize(runStart_[n]);
  for (int b = 0; b < n; ++b) {
    long long* place = &runPlace_[runStart_[b]];
    for (const Body::Run& run : bodies_[b].runs) {
      *place++ = cursor_[run.line];
      cursor_[run.line] += run.count;
    }
  }
  const long long items = itemStart_[lines];
  items_.resize(items);
  entryStart_.resize(lines + 1);
  const auto byCell = [](const Item& a, const Item& b) { return a.cell < b.cell; };
  long long overflow = 0;
#pragma omp parallel if (items > 4096)
  {
#pragma omp for schedule(dynamic)
    for (int b = 0; b < n; ++b) {
      const Body& body = bodies_[b];
      const long long* place = &runPlace_[runStart_[b]];
      for (const Body::Run& run : body.runs) {
        Item* to = &items_[*place++];
        for (int e = run.begin; e < run.begin + run.count; ++e) *to++ = {body.cell[e], b, body.fraction[e]};
      }
    }
    // Each line's items sorted, and its distinct cells counted (its entries).
#pragma omp for schedule(dynamic, 64)
    for (long long l = 0; l < lines; ++l) {
      const auto first = items_.begin() + itemStart_[l], last = items_.begin() + itemStart_[l + 1];
      if (!std::is_sorted(first, last, byCell)) std::stable_sort(first, last, byCell);
      long long entries = 0;
      for (auto item = first; item != last; ++item) entries += item == first || item->cell != (item - 1)->cell;
      entryStart_[l + 1] = entries;
    }
#pragma omp single
    {
      entryStart_[0] = 0;
      for (long long l = 0; l < lines; ++l) entryStart_[l + 1] += entryStart_[l];
      const std::size_t m = std::size_t(entryStart_[lines]);
      cells_.resize(m);
      slotBodies_.resize(m * slots);
      slotFractions_.resize(m * slots);
    }
    // One entry per distinct cell; a cell covered by more bodies than slots
    // keeps the largest fractions.
#pragma omp for schedule(dynamic, 64) reduction(+ : overflow)
    for (long long l = 0; l < lines; ++l) {
      long long entry = entryStart_[l] - 1;
      for (long long i = itemStart_[l]; i < itemStart_[l + 1]; ++i) {
        const Item& item = items_[i];
        if (entry < entryStart_[l] || cells_[entry] != item.cell) {
          cells_[++entry] = item.cell;
          std::fill_n(&slotBodies_[entry * slots], slots, -1);
          std::fill_n(&slotFractions_[entry * slots], slots, 0.0);
        }
        int* ids = &slotBodies_[entry * slots];
        double* eps = &slotFractions_[entry * slots];
        int target = -1;
        for (int s = 0; s < slots && target < 0; ++s)
          if (ids[s] < 0) target = s;
        if (target < 0) {  // full: the smallest fraction gives way to a larger one
          int smallest = 0;
          for (int s = 1; s < slots; ++s)
            if (eps[s] < eps[smallest]) smallest = s;
          if (item.fraction > eps[smallest]) target = smallest;
          ++overflow;
        }
        if (target >= 0) {
          ids[target] = item.body;
          eps[target] = item.fraction;
        }
      }
    }
  }
  overflow_ = overflow;
  markBuried();
}

// A cell is buried when it and its 26 neighbours are fully covered (closed
// faces count as covered): no fluid reaches it in one step, so the fluid it
// holds is fictitious and is reset to the solid's equilibrium. Otherwise
// non-equilibrium populations would bounce for ever between the inside of
// a body and a wall or another body it rests on, carrying momentum through
// the contact. Found line by line from the sorted entries, no grid map:
// first whether a cell and its two x-neighbours are full ("row full"), then
// whether the cell is row full in its own x-line and in the 8 around it,
// each of those walked by a cursor that only moves on as x grows.
void SolidCoverage::markBuried() {
  constexpr int slots = lbm::kSolidsPerCell;
  const int nx = grid_.cells[0], ny = grid_.cells[1], nz = grid_.cells[2];
  const long long m = (long long)cells_.size(), lines = (long long)ny * nz;
  full_.resize(m);
  rowFull_.resize(m);
  buried_.assign(m, 0);
#pragma omp parallel if (m > 4096)
  {
#pragma omp for schedule(static)
    for (long long e = 0; e < m; ++e) {
      double eps = 0;
      for (int s = 0; s < slots; ++s)
        if (slotBodies_[std::size_t(e) * slots + s] >= 0) eps += slotFractions_[std::size_t(e) * slots + s];
      full_[e] = eps >= 1.0 - 1e-12;
    }
    // Row full: the cell and its x-neighbours full (beyond a closed face: covered).
#pragma omp for schedule(dynamic, 64)
    for (long long l = 0; l < lines; ++l) {
      const long long begin = entryStart_[l], end = entryStart_[l + 1], base = l * nx;
      for (long long e = begin; e < end; ++e) {
        if (!full_[e]) {
          rowFull_[e] = 0;
          continue;
        }
        const long long x = cells_[e] - base;
        // The x-neighbour's entry, if full: the next (or previous) entry, or
        // across a periodic face the line's last (or first).
        const auto fullAt = [&](long long at, long long entry) {
          return entry >= begin && entry < end && cells_[entry] == base + at && full_[entry];
        };
        const bool below = x > 0 ? fullAt(x - 1, e - 1) : !grid_.periodic[0] || fullAt(nx - 1, end - 1);
        const bool above = x < nx - 1 ? fullAt(x + 1, e + 1) : !grid_.periodic[0] || fullAt(0, begin);
        rowFull_[e] = below && above;
      }
    }
#pragma omp for schedule(dynamic, 64)
    for (long long l = 0; l < lines; ++l) {
      const long long begin = entryStart_[l], end = entryStart_[l + 1];
      if (begin == end) continue;
      const int y = int(l % ny), z = int(l / ny);
      // The 8 x-lines around: a cursor into each, or -1 beyond a closed face (covered).
      long long cursor[8], stop[8], base[8];
      int around = 0;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy) {
          if (!dy && !dz) continue;
          int p[2] = {y + dy, z + dz};
          const int n[2] = {ny, nz};
          bool wall = false;
          for (int a = 0; a < 2; ++a) {
            if (p[a] >= 0 && p[a] < n[a]) continue;
            if (grid_.periodic[a + 1]) p[a] = (p[a] + n[a]) % n[a];
            else wall = true;
          }
          const long long line = p[0] + (long long)ny * p[1];
          cursor[around] = wall ? -1 : entryStart_[line];
          stop[around] = wall ? -1 : entryStart_[line + 1];
          base[around] = line * nx;
          ++around;
        }
      for (long long e = begin; e < end; ++e) {
        if (!rowFull_[e]) continue;
        const long long x = cells_[e] - l * nx;
        bool buried = true;
        for (int k = 0; k < 8 && buried; ++k) {
          if (cursor[k] < 0) continue;
          while (cursor[k] < stop[k] && cells_[cursor[k]] < base[k] + x) ++cursor[k];
          buried = cursor[k] < stop[k] && cells_[cursor[k]] == base[k] + x && rowFull_[cursor[k]];
        }
        buried_[e] = buried;
      }
    }
  }
}

double SolidCoverage::coveredVolume(int body) const {
  const Body& b = bodies_.at(body);
  double sum = 0;
  for (double eps : b.fraction) sum += eps;
  return sum * grid_.dx * grid_.dx * grid_.dx;
}

Eigen::Vector3d SolidCoverage::coveredCentroidOffset(int body) const {
  const Body& b = bodies_.at(body);
  const long long nx = grid_.cells[0], ny = grid_.cells[1];
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  double sum = 0;
  for (std::size_t e = 0; e < b.cell.size(); ++e) {
    const long long c = b.cell[e];
    const long long index[3] = {c % nx, (c / nx) % ny, c / (nx * ny)};
    Eigen::Vector3d arm;
    for (int a = 0; a < 3; ++a) {
      double r = grid_.origin[a] + (double(index[a]) + 0.5) * grid_.dx - b.centre[a];
      const double length = grid_.cells[a] * grid_.dx;
      if (grid_.periodic[a]) r -= length * std::round(r / length);
      arm[a] = r;
    }
    moment += b.fraction[e] * arm;
    sum += b.fraction[e];
  }
  return sum > 0 ? Eigen::Vector3d(moment / sum) : Eigen::Vector3d::Zero();
}

}  // namespace rockscour::coupling
