#include "pkg/dem/ConvexCell.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <limits>

#include "pkg/dem/ConvexBlock.hpp"

namespace rockscour::dem {

ConvexCell ConvexCell::fromPlanes(const std::vector<Eigen::Vector3d>& normals, const std::vector<double>& offsets,
                                  const std::vector<FaceTag>& tags) {
  const ConvexBlock block = ConvexBlock::fromPlanes(normals, offsets);  // keeps the planes' order
  ConvexCell cell;
  cell.corners = block.vertices();
  for (std::size_t f = 0; f < block.faces().size(); ++f)
    cell.faces.push_back({block.normals()[f], block.distances()[f], tags.at(f), block.faces()[f]});
  return cell;
}

namespace {

// Orders the corners `ids` of a planar convex polygon counter-clockwise seen
// from the side `normal` points to.
void orderAround(const std::vector<Eigen::Vector3d>& corners, const Eigen::Vector3d& normal, std::vector<int>& ids) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int i : ids) centre += corners[i];
  centre /= double(ids.size());
  // In-plane basis from the corner farthest from the centre (well defined).
  int far = ids[0];
  for (int i : ids)
    if ((corners[i] - centre).squaredNorm() > (corners[far] - centre).squaredNorm()) far = i;
  const Eigen::Vector3d u = (corners[far] - centre).normalized(), w = normal.cross(u);
  std::vector<std::pair<double, int>> angle;
  angle.reserve(ids.size());
  for (int i : ids) {
    const Eigen::Vector3d r = corners[i] - centre;
    angle.push_back({std::atan2(r.dot(w), r.dot(u)), i});
  }
  std::sort(angle.begin(), angle.end());
  for (std::size_t k = 0; k < ids.size(); ++k) ids[k] = angle[k].second;
}

}  // namespace

bool ConvexCell::split(const Eigen::Vector3d& n, double d, const FaceTag& tag, double tolerance, ConvexCell& below,
                       ConvexCell& above) const {
  const int count = int(corners.size());
  std::vector<double> s(count);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int v = 0; v < count; ++v) {
    s[v] = n.dot(corners[v]) - d;
    lo = std::min(lo, s[v]);
    hi = std::max(hi, s[v]);
  }
  if (!(lo < -tolerance && hi > tolerance)) return false;
  std::vector<signed char> side(count);
  for (int v = 0; v < count; ++v) side[v] = s[v] < -tolerance ? -1 : (s[v] > tolerance ? 1 : 0);

  ConvexCell b, a;
  std::vector<int> inBelow(count, -1), inAbove(count, -1);
  std::vector<int> capBelow, capAbove;
  for (int v = 0; v < count; ++v) {
    if (side[v] <= 0) {
      inBelow[v] = int(b.corners.size());
      b.corners.push_back(corners[v]);
    }
    if (side[v] >= 0) {
      inAbove[v] = int(a.corners.size());
      a.corners.push_back(corners[v]);
    }
    if (side[v] == 0) {
      capBelow.push_back(inBelow[v]);
      capAbove.push_back(inAbove[v]);
    }
  }
  // One new corner per crossed edge, shared by the two faces of the edge and
  // computed from its lower-numbered end, so both give the same point.
  struct Crossing {
    int u, w, below, above;
  };
  std::vector<Crossing> crossings;
  auto crossing = [&](int u, int w) -> const Crossing& {
    if (u > w) std::swap(u, w);
    for (const Crossing& c : crossings)
      if (c.u == u && c.w == w) return c;
    const Eigen::Vector3d p = corners[u] + (s[u] / (s[u] - s[w])) * (corners[w] - corners[u]);
    crossings.push_back({u, w, int(b.corners.size()), int(a.corners.size())});
    b.corners.push_back(p);
    a.corners.push_back(p);
    capBelow.push_back(crossings.back().below);
    capAbove.push_back(crossings.back().above);
    return crossings.back();
  };
  for (const CellFace& face : faces) {
    CellFace fb{face.normal, face.offset, face.tag, {}}, fa{face.normal, face.offset, face.tag, {}};
    const std::size_t m = face.loop.size();
    for (std::size_t i = 0; i < m; ++i) {
      const int v = face.loop[i], w = face.loop[(i + 1) % m];
      if (side[v] <= 0) fb.loop.push_back(inBelow[v]);
      if (side[v] >= 0) fa.loop.push_back(inAbove[v]);
      if (side[v] * side[w] < 0) {
        const Crossing& c = crossing(v, w);
        fb.loop.push_back(c.below);
        fa.loop.push_back(c.above);
      }
    }
    if (fb.loop.size() >= 3) b.faces.push_back(std::move(fb));
    if (fa.loop.size() >= 3) a.faces.push_back(std::move(fa));
  }
  orderAround(b.corners, n, capBelow);
  orderAround(a.corners, -n, capAbove);
  b.faces.push_back({n, d, tag, capBelow});
  a.faces.push_back({-n, -d, tag, capAbove});
  below = std::move(b);
  above = std::move(a);
  return true;
}

std::pair<double, double> ConvexCell::extent(const Eigen::Vector3d& n) const {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& c : corners) {
    const double x = n.dot(c);
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  return {lo, hi};
}

double ConvexCell::volume() const {
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  for (const auto& c : corners) o += c;
  o /= double(corners.size());
  double v = 0;
  for (const CellFace& f : faces)
    for (std::size_t i = 1; i + 1 < f.loop.size(); ++i)
      v += (corners[f.loop[0]] - o).dot((corners[f.loop[i]] - o).cross(corners[f.loop[i + 1]] - o));
  return v / 6.0;
}

Eigen::Vector3d ConvexCell::centroid() const {
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  for (const auto& c : corners) o += c;
  o /= double(corners.size());
  double v = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  for (const CellFace& f : faces)
    for (std::size_t i = 1; i + 1 < f.loop.size(); ++i) {
      const Eigen::Vector3d p = corners[f.loop[0]] - o, q = corners[f.loop[i]] - o, r = corners[f.loop[i + 1]] - o;
      const double t = p.dot(q.cross(r));
      v += t;
      first += t * (p + q + r) / 4.0;
    }
  return o + first / v;
}

std::pair<Eigen::Vector3d, double> ConvexCell::boundingSphere() const {
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  for (const auto& c : corners) o += c;
  o /= double(corners.size());
  double r2 = 0;
  for (const auto& c : corners) r2 = std::max(r2, (c - o).squaredNorm());
  return {o, std::sqrt(r2)};
}

double ConvexCell::faceArea(int f) const {
  const CellFace& face = faces.at(f);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = 1; i + 1 < face.loop.size(); ++i)
    sum += (corners[face.loop[i]] - corners[face.loop[0]]).cross(corners[face.loop[i + 1]] - corners[face.loop[0]]);
  return 0.5 * sum.dot(face.normal);
}

}  // namespace rockscour::dem
