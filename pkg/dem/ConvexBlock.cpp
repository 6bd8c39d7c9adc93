#include "pkg/dem/ConvexBlock.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <sstream>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace rockscour::dem {

namespace {

[[noreturn]] void refuse(const std::string& message) { throw BlockGeometryError(message); }

std::string vec(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s << "(" << v.x() + 0.0 << ", " << v.y() + 0.0 << ", " << v.z() + 0.0 << ")";  // no "-0"
  return s.str();
}

// The planes bound a finite region only if their normals surround the origin:
// every face of the normals' convex hull must have the origin strictly on its
// inner side. Returns a direction no plane bounds, or zero if there is none.
Eigen::Vector3d unboundedDirection(const std::vector<Eigen::Vector3d>& n) {
  const int m = int(n.size());
  const double tol = 1e-12;
  bool anyFace = false;
  for (int i = 0; i < m; ++i)
    for (int j = i + 1; j < m; ++j)
      for (int k = j + 1; k < m; ++k) {
        Eigen::Vector3d p = (n[j] - n[i]).cross(n[k] - n[i]);
        if (p.norm() < 1e-12) continue;
        p.normalize();
        double lo = 0, hi = 0;
        for (const auto& q : n) {
          lo = std::min(lo, p.dot(q - n[i]));
          hi = std::max(hi, p.dot(q - n[i]));
        }
        if (hi > tol && lo < -tol) continue;
        if (hi > tol) p = -p;  // outward: all normals on the non-positive side
        anyFace = true;
        if (p.dot(-n[i]) >= -tol) return p;  // origin not strictly inside this face
      }
  if (!anyFace) {  // all normals coplanar: the normal of that plane is unbounded
    Eigen::Vector3d p = n[0].cross(n[1]);
    for (int j = 2; p.norm() < 1e-12 && j < m; ++j) p = n[0].cross(n[j]);
    return p.norm() < 1e-12 ? Eigen::Vector3d(n[0].unitOrthogonal()) : Eigen::Vector3d(p.normalized());
  }
  return Eigen::Vector3d::Zero();
}

}  // namespace

// A coordinate x is known to about eps |x|: the tolerances below never go
// under a few of those (a 1 mm block at 1e6 m has corners only to 1e-10 m).
static double roundOffOf(double magnitude) { return 16 * std::numeric_limits<double>::epsilon() * magnitude; }

ConvexBlock ConvexBlock::fromPlanes(const std::vector<Eigen::Vector3d>& normals,
                                    const std::vector<double>& distances, bool dropRedundant) {
  double far = 0;
  for (std::size_t i = 0; i < normals.size() && i < distances.size(); ++i)
    if (normals[i].norm() > 0) far = std::max(far, std::abs(distances[i]) / normals[i].norm());
  return build(normals, distances, dropRedundant, std::isfinite(far) ? roundOffOf(far) : 0.0);
}

ConvexBlock ConvexBlock::build(const std::vector<Eigen::Vector3d>& normals, const std::vector<double>& distances,
                               bool dropRedundant, double roundOff) {
  if (normals.size() != distances.size())
    refuse("got " + std::to_string(normals.size()) + " normals but " +
           std::to_string(distances.size()) + " distances");
  if (normals.size() < 4) refuse("a closed block needs at least 4 face planes, got " +
                                 std::to_string(normals.size()));
  // Refused before the corner search (cubic in the planes): a block keeps at most
  // kMaxPlanesPerBlock; redundant ones to drop may come on top, up to 4 times that.
  const std::size_t mostPlanes = std::size_t(dropRedundant ? 4 : 1) * kMaxPlanesPerBlock;
  if (normals.size() > mostPlanes)
    refuse(std::to_string(normals.size()) + " face planes given; a block may have at most " +
           std::to_string(kMaxPlanesPerBlock) + " (the contact kernels' limit)" +
           (dropRedundant ? ", and at most " + std::to_string(mostPlanes) + " may be given with drop_redundant" : ""));
  ConvexBlock b;
  double scale = 0;
  for (std::size_t i = 0; i < normals.size(); ++i) {
    const double len = normals[i].norm();
    if (!(std::isfinite(len) && len > 0 && std::isfinite(distances[i])))
      refuse("plane " + std::to_string(i) + ": normal " + vec(normals[i]) + ", distance " +
             std::to_string(distances[i]) + " is not a finite plane");
    b.normals_.push_back(normals[i] / len);
    b.distances_.push_back(distances[i] / len);
    scale = std::max(scale, std::abs(distances[i] / len));
  }
  const Eigen::Vector3d open = unboundedDirection(b.normals_);
  if (open.norm() > 0)
    refuse("open block: no face plane bounds the direction " + vec(open) +
           " (the outward normals must surround every direction)");
  // Corners, faces and mass properties are found about a point near the block
  // (the least-squares point of its planes), then moved back: the distances
  // are then of the block's size wherever it lies (map coordinates reach
  // 1e6 m), and so are the tolerances below and their round-off.
  Eigen::Matrix3d normalMatrix = Eigen::Matrix3d::Zero();
  Eigen::Vector3d normalRhs = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < b.normals_.size(); ++i) {
    normalMatrix += b.normals_[i] * b.normals_[i].transpose();
    normalRhs += b.distances_[i] * b.normals_[i];
  }
  const Eigen::Vector3d reference = normalMatrix.ldlt().solve(normalRhs);  // positive definite: the block is closed
  scale = 0;
  for (std::size_t i = 0; i < b.normals_.size(); ++i) {
    b.distances_[i] -= b.normals_[i].dot(reference);
    scale = std::max(scale, std::abs(b.distances_[i]));
  }
  const double tol = std::max(1e-9 * std::max(scale, 1e-300), roundOff);
  const int m = int(b.normals_.size());
  // Corners: every feasible intersection of three planes, duplicates merged.
  for (int i = 0; i < m; ++i)
    for (int j = i + 1; j < m; ++j)
      for (int k = j + 1; k < m; ++k) {
        Eigen::Matrix3d A;
        A.row(0) = b.normals_[i];
        A.row(1) = b.normals_[j];
        A.row(2) = b.normals_[k];
        if (std::abs(A.determinant()) < 1e-12) continue;
        const Eigen::Vector3d x =
            A.partialPivLu().solve(Eigen::Vector3d(b.distances_[i], b.distances_[j], b.distances_[k]));
        bool feasible = true;
        for (int p = 0; p < m && feasible; ++p) feasible = b.normals_[p].dot(x) <= b.distances_[p] + tol;
        if (!feasible) continue;
        bool known = false;
        for (const auto& v : b.vertices_) known = known || (v - x).norm() <= 10 * tol;
        if (!known) b.vertices_.push_back(x);
      }
  if (b.vertices_.size() < 4)
    refuse("the planes enclose no volume (" + std::to_string(b.vertices_.size()) +
           " corners found): the block is open, empty or degenerate");
  // Planes that carry no face (fewer than 3 corners on them) are redundant.
  std::vector<int> redundant;
  for (int p = 0; p < m; ++p) {
    int on = 0;
    for (const auto& v : b.vertices_) on += std::abs(b.normals_[p].dot(v) - b.distances_[p]) <= 10 * tol;
    if (on < 3) redundant.push_back(p);
  }
  if (!redundant.empty()) {
    if (!dropRedundant) {
      std::string list;
      for (int p : redundant) list += (list.empty() ? "" : ", ") + std::to_string(p);
      refuse("plane(s) " + list + " bound no face (redundant); remove them or pass drop_redundant=True");
    }
    for (auto it = redundant.rbegin(); it != redundant.rend(); ++it) {
      b.normals_.erase(b.normals_.begin() + *it);
      b.distances_.erase(b.distances_.begin() + *it);
    }
  }
  if (int(b.normals_.size()) > kMaxPlanesPerBlock)
    refuse("the block has " + std::to_string(b.normals_.size()) + " faces; a block may have at most " +
           std::to_string(kMaxPlanesPerBlock) + " (the contact kernels' limit)");
  b.buildFaces(10 * tol);
  b.computeMassProperties();
  if (!(b.volume_ > 1e-12 * std::pow(scale, 3)))
    refuse("the block has zero volume (degenerate planes)");
  b.translate(reference);
  return b;
}

ConvexBlock ConvexBlock::fromFaces(const std::vector<Eigen::Vector3d>& normals, const std::vector<double>& distances,
                                   const std::vector<Eigen::Vector3d>& vertices,
                                   const std::vector<std::vector<int>>& faces) {
  if (normals.size() != distances.size() || normals.size() != faces.size())
    refuse("got " + std::to_string(normals.size()) + " normals, " + std::to_string(distances.size()) +
           " distances and " + std::to_string(faces.size()) + " faces");
  if (normals.size() < 4) refuse("a closed block needs at least 4 faces, got " + std::to_string(normals.size()));
  if (int(normals.size()) > kMaxPlanesPerBlock)
    refuse("the block has " + std::to_string(normals.size()) + " faces; a block may have at most " +
           std::to_string(kMaxPlanesPerBlock) + " (the contact kernels' limit)");
  ConvexBlock b;
  b.normals_ = normals;
  b.distances_ = distances;
  b.vertices_ = vertices;
  b.faces_ = faces;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& v : vertices) mean += v;
  mean /= double(std::max<std::size_t>(1, vertices.size()));
  double scale = 0;
  for (const auto& v : vertices) scale = std::max(scale, (v - mean).norm());
  const double tol = 1e-8 * scale;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (!(std::abs(normals[f].norm() - 1) < 1e-9)) refuse("face " + std::to_string(f) + ": normal is not unit length");
    if (faces[f].size() < 3) refuse("face " + std::to_string(f) + " has fewer than 3 corners");
    for (int v : faces[f]) {
      if (v < 0 || v >= int(vertices.size())) refuse("face " + std::to_string(f) + ": corner index out of range");
      if (std::abs(normals[f].dot(vertices[v]) - distances[f]) > tol)
        refuse("face " + std::to_string(f) + ": corner " + vec(vertices[v]) + " is not on its plane");
    }
    for (const auto& v : vertices)
      if (normals[f].dot(v) > distances[f] + tol)
        refuse("corner " + vec(v) + " lies outside the plane of face " + std::to_string(f) + " (not convex)");
  }
  b.computeMassProperties();
  if (!(b.volume_ > 0)) refuse("the block has zero volume (degenerate faces)");
  return b;
}

void ConvexBlock::translate(const Eigen::Vector3d& t) {
  for (auto& v : vertices_) v += t;
  for (std::size_t i = 0; i < normals_.size(); ++i) distances_[i] += normals_[i].dot(t);
  centroid_ += t;
}

void ConvexBlock::buildFaces(double tol) {
  faces_.clear();
  std::map<std::pair<int, int>, int> edgeUse;  // directed edge -> count
  for (std::size_t p = 0; p < normals_.size(); ++p) {
    std::vector<int> on;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (std::size_t v = 0; v < vertices_.size(); ++v)
      if (std::abs(normals_[p].dot(vertices_[v]) - distances_[p]) <= tol) {
        on.push_back(int(v));
        centre += vertices_[v];
      }
    centre /= double(on.size());
    const Eigen::Vector3d& n = normals_[p];
    const Eigen::Vector3d u = (vertices_[on[0]] - centre).normalized();
    const Eigen::Vector3d w = n.cross(u);
    std::sort(on.begin(), on.end(), [&](int a, int c) {
      const Eigen::Vector3d ra = vertices_[a] - centre, rc = vertices_[c] - centre;
      return std::atan2(ra.dot(w), ra.dot(u)) < std::atan2(rc.dot(w), rc.dot(u));
    });
    for (std::size_t i = 0; i < on.size(); ++i) ++edgeUse[{on[i], on[(i + 1) % on.size()]}];
    faces_.push_back(on);
  }
  // Closed surface: every edge is used once in each direction by two faces.
  for (const auto& [edge, count] : edgeUse)
    if (count != 1 || edgeUse.count({edge.second, edge.first}) != 1)
      refuse("the faces do not close: the edge between corners " + vec(vertices_[edge.first]) +
             " and " + vec(vertices_[edge.second]) +
             " borders one face only, so the block is open (a direction without a bounding plane)");
}

void ConvexBlock::computeMassProperties() {
  // Tetrahedra from an interior point (mean of corners) to fan triangles of
  // each face; exact volume, first and second moments.
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  for (const auto& v : vertices_) o += v;
  o /= double(vertices_.size());
  double volume = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // int x x^T dV about o
  for (const auto& face : faces_)
    for (std::size_t i = 1; i + 1 < face.size(); ++i) {
      const Eigen::Vector3d a = vertices_[face[0]] - o, b = vertices_[face[i]] - o,
                            c = vertices_[face[i + 1]] - o;
      const double v = a.dot(b.cross(c)) / 6.0;  // positive: faces are counter-clockwise outside
      const Eigen::Vector3d s = a + b + c;       // the fourth corner is o (origin here)
      volume += v;
      first += v * s / 4.0;
      second += v / 20.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
    }
  volume_ = volume;
  const Eigen::Vector3d shift = first / volume;  // centroid relative to o
  centroid_ = o + shift;
  const Eigen::Matrix3d aboutCentroid = second - volume * shift * shift.transpose();
  inertia_ = aboutCentroid.trace() * Eigen::Matrix3d::Identity() - aboutCentroid;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(inertia_);
  principalMoments_ = eig.eigenvalues();
  principalAxes_ = eig.eigenvectors();
  if (principalAxes_.determinant() < 0) principalAxes_.col(2) *= -1.0;
}

std::vector<double> ConvexBlock::distancesFromCentroid() const {
  std::vector<double> d(distances_.size());
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = distances_[i] - normals_[i].dot(centroid_);
  return d;
}

namespace {

// Face planes n . x = d (unit outward n) of the convex hull of the points
// (already about their mean), from Qhull (Barber et al. 1996, O(n log n));
// facets Qhull leaves within `tolerance` of one plane are merged into it.
// Refuses a flat point set, naming Qhull's finding.
void hullPlanes(const std::vector<Eigen::Vector3d>& points, double tolerance, std::vector<Eigen::Vector3d>& normals,
                std::vector<double>& distances) {
  std::vector<coordT> coordinates;
  coordinates.reserve(3 * points.size());
  for (const auto& p : points) coordinates.insert(coordinates.end(), {p.x(), p.y(), p.z()});
  char* errorText = nullptr;
  std::size_t errorSize = 0;
  FILE* errors = open_memstream(&errorText, &errorSize);  // Qhull's message, for ours
  if (!errors) refuse("no memory for the convex hull of " + std::to_string(points.size()) + " vertices");
  qhT qhull;
  qhT* qh = &qhull;
  qh_zero(qh, errors);
  // "Qt" is not given: Qhull merges coplanar facets into one (its default C-0).
  char options[] = "qhull";
  const int failed = qh_new_qhull(qh, 3, int(points.size()), coordinates.data(), False, options, nullptr, errors);
  if (!failed) {
    facetT* facet;
    FORALLfacets {
      const Eigen::Vector3d n(facet->normal[0], facet->normal[1], facet->normal[2]);
      const double d = -facet->offset;
      bool known = false;
      for (std::size_t p = 0; p < normals.size() && !known; ++p)
        known = normals[p].dot(n) > 1 - 1e-12 && std::abs(distances[p] - d) <= tolerance;
      if (!known) {
        normals.push_back(n);
        distances.push_back(d);
      }
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int longFree = 0, totalFree = 0;
  qh_memfreeshort(qh, &longFree, &totalFree);
  std::fclose(errors);
  std::string message(errorText ? errorText : "");
  std::free(errorText);
  if (failed) {
    const std::size_t firstLine = message.find('\n');
    refuse("the vertices span no volume (coplanar, collinear or too close together); Qhull: " +
           message.substr(0, firstLine));
  }
}

}  // namespace

ConvexBlock ConvexBlock::fromVertices(const std::vector<Eigen::Vector3d>& vertices) {
  const int n = int(vertices.size());
  if (n < 4) refuse("a block needs at least 4 vertices, got " + std::to_string(n));
  for (int i = 0; i < n; ++i)
    if (!vertices[i].allFinite()) refuse("vertex " + std::to_string(i) + " is not finite");
  // The same corners in another order give the same block, bit for bit: the
  // mean is summed and Qhull is given the points in lexicographic order (YADE
  // hands a Polyhedra's corners over in an order that changes from run to run).
  const auto lexicographic = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  };
  const auto sortedOrder = [&](const std::vector<Eigen::Vector3d>& p) {
    std::vector<int> order(n);
    for (int i = 0; i < n; ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](int a, int b) { return lexicographic(p[a], p[b]); });
    return order;
  };
  // The hull is found about the vertices' mean, then moved back (as in fromPlanes).
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i : sortedOrder(vertices)) mean += vertices[i];
  mean /= double(n);
  double far = 0;
  for (const auto& v : vertices) far = std::max(far, v.cwiseAbs().maxCoeff());
  const double roundOff = roundOffOf(far);
  std::vector<Eigen::Vector3d> points(vertices);
  for (auto& p : points) p -= mean;
  // Coincident vertices (after the shift, as Qhull sees them): equal ones are
  // adjacent in the sorted order (n log n).
  const std::vector<int> order = sortedOrder(points);
  for (int i = 1; i < n; ++i)
    if (points[order[i]] == points[order[i - 1]])
      refuse("vertices " + std::to_string(std::min(order[i - 1], order[i])) + " and " +
             std::to_string(std::max(order[i - 1], order[i])) + " coincide");
  double scale = 0;  // about the diameter (within a factor 2): tolerances only
  for (const auto& p : points) scale = std::max(scale, 2 * p.norm());
  const double tol = std::max(1e-9 * scale, roundOff);
  std::vector<Eigen::Vector3d> normals;
  std::vector<double> distances;
  std::vector<Eigen::Vector3d> sortedPoints(n);
  for (int i = 0; i < n; ++i) sortedPoints[i] = points[order[i]];
  hullPlanes(sortedPoints, tol, normals, distances);
  if (int(normals.size()) > kMaxPlanesPerBlock)
    refuse("the convex hull of the " + std::to_string(n) + " vertices has " + std::to_string(normals.size()) +
           " faces; a block may have at most " + std::to_string(kMaxPlanesPerBlock) +
           " (the contact kernels' limit): use fewer vertices or merge nearly coplanar faces");
  // Qhull hulls a sliver of round-off thickness too: its width across each face.
  double thinnest = std::numeric_limits<double>::infinity();
  for (std::size_t f = 0; f < normals.size(); ++f) {
    double lowest = distances[f];
    for (const auto& p : points) lowest = std::min(lowest, normals[f].dot(p));
    thinnest = std::min(thinnest, distances[f] - lowest);
  }
  if (!(thinnest > 1e3 * tol)) {
    std::ostringstream m;
    m << "the vertices span no volume: the hull is " << thinnest << " m thin across a face, for a block "
      << scale << " m across (coplanar vertices)";
    refuse(m.str());
  }
  ConvexBlock b = build(normals, distances, false, roundOff);
  // Every vertex must be a corner: matched against the corners in sorted order.
  std::vector<Eigen::Vector3d> corners = b.vertices_;
  std::sort(corners.begin(), corners.end(), [](const Eigen::Vector3d& a, const Eigen::Vector3d& c) {
    return a.x() < c.x();
  });
  for (int i = 0; i < n; ++i) {
    const double x = points[i].x();
    auto it = std::lower_bound(corners.begin(), corners.end(), x - 10 * tol,
                               [](const Eigen::Vector3d& c, double value) { return c.x() < value; });
    bool corner = false;
    for (; it != corners.end() && it->x() <= x + 10 * tol && !corner; ++it) corner = (*it - points[i]).norm() <= 10 * tol;
    if (!corner)
      refuse("vertex " + std::to_string(i) + " " + vec(vertices[i]) +
             " is not a corner of the convex hull: the block is not convex (or the vertex is "
             "redundant, inside a face or edge)");
  }
  b.translate(mean);
  return b;
}

}  // namespace rockscour::dem
