#include "pkg/dem/OverlapVolume.hpp"

#include <algorithm>
#include <cmath>

namespace rockscour::dem {

namespace {

// Monotone in the angle of (x, y) over (-pi, pi], without atan2: the cap is
// sorted once per cut and this runs for every point of it.
double pseudoAngle(double x, double y) {
  const double r = std::abs(x) + std::abs(y);
  if (r == 0) return 0;
  const double t = x / r;                // in [-1, 1]
  return y >= 0 ? 1 - t : 3 + t;         // [0, 2) upper half, [2, 4) lower half
}

// Order the cut points around their mean in the cutting plane and append them
// to `out` as one polygon, dropping repeats (a corner lying on the plane is
// met by two of its faces).
void appendCap(ClipScratch& s, const Eigen::Vector3d& normal, double tolerance, PolygonSoup& out) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : s.cap) mean += p;
  mean /= double(s.cap.size());
  const Eigen::Vector3d u = normal.unitOrthogonal(), v = normal.cross(u);
  s.order.clear();
  for (int i = 0; i < int(s.cap.size()); ++i) {
    const Eigen::Vector3d d = s.cap[i] - mean;
    s.order.emplace_back(pseudoAngle(d.dot(u), d.dot(v)), i);
  }
  std::sort(s.order.begin(), s.order.end());
  const int first = int(out.points.size());
  for (const auto& [angle, i] : s.order) {
    const Eigen::Vector3d& p = s.cap[i];
    if (int(out.points.size()) > first && (p - out.points.back()).norm() <= tolerance) continue;
    out.points.push_back(p);
  }
  while (int(out.points.size()) > first + 1 && (out.points.back() - out.points[first]).norm() <= tolerance)
    out.points.pop_back();
  if (int(out.points.size()) - first >= 3) out.close();
  else out.points.resize(first);
}

// Clip one polygon (corner k at point(k), its signed distance from the plane
// dist(k)) by the plane: the part at distance <= tolerance goes to `out`, the
// points on the plane to `cap`. One code for the block's own faces (corners
// by vertex index) and for the polygons of earlier cuts.
template <class Point, class Distance>
void clipPolygon(int count, const Point& point, const Distance& dist, double tolerance, PolygonSoup& out,
                 std::vector<Eigen::Vector3d>& cap) {
  const int first = int(out.points.size());
  for (int i = 0; i < count; ++i) {
    const int j = i + 1 < count ? i + 1 : 0;
    const Eigen::Vector3d& p = point(i);
    const double dp = dist(i), dq = dist(j);
    if (dp <= tolerance) out.points.push_back(p);
    if (std::abs(dp) <= tolerance) cap.push_back(p);
    if ((dp < -tolerance && dq > tolerance) || (dp > tolerance && dq < -tolerance)) {
      const Eigen::Vector3d x = p + (dp / (dp - dq)) * (point(j) - p);
      out.points.push_back(x);
      cap.push_back(x);
    }
  }
  if (int(out.points.size()) - first >= 3) out.close();
  else out.points.resize(first);
}

}  // namespace

OverlapVolume overlapVolume(const Eigen::Vector3d* vertices, int vertexCount,
                            const FaceList& faces, PlaneSpan planes,
                            const Eigen::Vector3d& inside, ClipScratch& s) {
  PolygonSoup* current = &s.polygons;
  PolygonSoup* next = &s.next;
  double size = 0, radius2 = 0;
  for (int i = 0; i < vertexCount; ++i) {
    size = std::max(size, vertices[i].cwiseAbs().maxCoeff());
    radius2 = std::max(radius2, vertices[i].squaredNorm());
  }
  const double tolerance = 1e-12 * size;  // of the block's size: callers pass corners in a frame at the block
  // A plane farther from the frame's origin than every corner cannot cut:
  // skipped without testing the corners (most of the larger block's planes).
  // (A bounding sphere shrunk to the piece left after each cut skipped no
  // more time: measured on AMD EPYC, a 1000-block pile, in turns.)
  const double reach = std::sqrt(radius2) + tolerance;
  const auto outOfReach = [&](const Eigen::Vector3d& a, double b) { return b > 0 && b * b > reach * reach * a.squaredNorm(); };
  s.planeOrder.clear();
  for (int j = 0; j < planes.count; ++j)
    s.planeOrder.emplace_back(planes.offsets[j] - planes.normals[j].dot(inside), j);
  std::sort(s.planeOrder.begin(), s.planeOrder.end());
  // Until a plane cuts, the polytope is the block itself: its faces are
  // clipped straight from the vertices (one distance per vertex, not per
  // face corner), and faces wholly outside are never copied.
  bool whole = true;
  for (const auto& [slack, j] : s.planeOrder) {
    const Eigen::Vector3d& a = planes.normals[j];
    const double b = planes.offsets[j];
    if (outOfReach(a, b)) continue;
    const Eigen::Vector3d* points = whole ? vertices : current->points.data();
    const int count = whole ? vertexCount : int(current->points.size());
    s.distance.resize(count);
    bool cuts = false, anyInside = false;
    for (int i = 0; i < count; ++i) {
      const double d = a.dot(points[i]) - b;
      s.distance[i] = d;
      cuts |= d > tolerance;
      anyInside |= d < -tolerance;
    }
    if (!cuts) continue;
    if (!anyInside) return {};
    next->clear();
    s.cap.clear();
    const double* distance = s.distance.data();
    if (whole) {
      for (int f = 0; f < faces.size(); ++f) {
        const int* face = faces.corners.data() + faces.start[f];
        clipPolygon(faces.start[f + 1] - faces.start[f], [&](int k) -> const Eigen::Vector3d& { return vertices[face[k]]; },
                    [&](int k) { return distance[face[k]]; }, tolerance, *next, s.cap);
      }
      whole = false;
    } else {
      for (int k = 0; k < current->size(); ++k) {
        const int begin = current->start[k];
        clipPolygon(current->start[k + 1] - begin, [&](int i) -> const Eigen::Vector3d& { return points[begin + i]; },
                    [&](int i) { return distance[begin + i]; }, tolerance, *next, s.cap);
      }
    }
    if (s.cap.size() >= 3) appendCap(s, a, tolerance, *next);
    std::swap(current, next);
    if (current->size() < 4) return {};
  }
  if (whole) {  // no plane cuts: the block lies inside the other
    current->clear();
    for (int f = 0; f < faces.size(); ++f) {
      for (int k = faces.start[f]; k < faces.start[f + 1]; ++k) current->points.push_back(vertices[faces.corners[k]]);
      current->close();
    }
  }
  // Fan every face into tetrahedra with an interior reference point; the
  // polytope is convex, so each has the sign of its face's orientation and
  // |volume| is right whichever way a face was listed.
  Eigen::Vector3d ref = Eigen::Vector3d::Zero();
  for (const auto& p : current->points) ref += p;
  ref /= double(current->points.size());
  OverlapVolume out;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (int k = 0; k < current->size(); ++k) {
    const Eigen::Vector3d* poly = current->points.data() + current->start[k];
    const int count = current->start[k + 1] - current->start[k];
    for (int i = 1; i + 1 < count; ++i) {
      const double v = std::abs((poly[0] - ref).dot((poly[i] - ref).cross(poly[i + 1] - ref))) / 6;
      out.volume += v;
      moment += v * (ref + poly[0] + poly[i] + poly[i + 1]) / 4;
    }
  }
  if (out.volume > 0) out.centroid = moment / out.volume;
  return out;
}

}  // namespace rockscour::dem
