#include "pkg/dem/RockMass.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <stdexcept>
#include <string>

#include "pkg/dem/ConvexBlock.hpp"
#include "pkg/dem/OverlapLp.hpp"

namespace rockscour::dem {

namespace {

[[noreturn]] void refuse(const std::string& what) { throw std::invalid_argument(what); }

std::string number(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", x);
  return text;
}

struct Region {
  std::vector<ConvexCell> pieces;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0;
};

struct PlanesOf {
  std::vector<Eigen::Vector3d> normals;
  std::vector<double> offsets;
  explicit PlanesOf(const ConvexCell& c) {
    for (const CellFace& f : c.faces) {
      normals.push_back(f.normal);
      offsets.push_back(f.offset);
    }
  }
  PlaneSpan span() const { return {normals.data(), offsets.data(), int(normals.size())}; }
};

// Area that face `f` of cell `a` shares with face `g` of cell `b`, the two on
// one plane with opposite normals: f's polygon clipped by g's edges.
double sharedArea(const ConvexCell& a, const CellFace& f, const ConvexCell& b, const CellFace& g) {
  std::vector<Eigen::Vector3d> polygon;
  for (int v : f.loop) polygon.push_back(a.corners[v]);
  const std::size_t m = g.loop.size();
  for (std::size_t k = 0; k < m && polygon.size() >= 3; ++k) {
    const Eigen::Vector3d p = b.corners[g.loop[k]], q = b.corners[g.loop[(k + 1) % m]];
    const Eigen::Vector3d out = (q - p).cross(g.normal);  // g's loop is counter-clockwise about g.normal
    std::vector<Eigen::Vector3d> kept;
    for (std::size_t i = 0; i < polygon.size(); ++i) {
      const Eigen::Vector3d& u = polygon[i];
      const Eigen::Vector3d& w = polygon[(i + 1) % polygon.size()];
      const double su = out.dot(u - p), sw = out.dot(w - p);
      if (su <= 0) kept.push_back(u);
      if ((su < 0 && sw > 0) || (su > 0 && sw < 0)) kept.push_back(u + (su / (su - sw)) * (w - u));
    }
    polygon.swap(kept);
  }
  if (polygon.size() < 3) return 0;
  Eigen::Vector3d twice = Eigen::Vector3d::Zero();
  for (std::size_t i = 1; i + 1 < polygon.size(); ++i)
    twice += (polygon[i] - polygon[0]).cross(polygon[i + 1] - polygon[0]);
  return 0.5 * std::abs(twice.dot(f.normal));
}

Region buildRegion(const RockMassSpec& spec, int& nextPlane) {
  if (spec.region.empty()) refuse("region: no convex piece given");
  Region r;
  for (std::size_t i = 0; i < spec.region.size(); ++i) {
    const RegionPiece& p = spec.region[i];
    const std::string where = spec.region.size() > 1 ? "region piece " + std::to_string(i) : "region";
    if (p.normals.size() != p.offsets.size())
      refuse(where + ": " + std::to_string(p.normals.size()) + " normals but " + std::to_string(p.offsets.size()) +
             " offsets");
    try {
      r.pieces.push_back(ConvexCell::fromPlanes(p.normals, p.offsets, std::vector<FaceTag>(p.normals.size())));
    } catch (const std::invalid_argument& e) {
      refuse(where + ": " + e.what());
    }
  }
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const ConvexCell& c : r.pieces)
    for (const auto& v : c.corners) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
  r.centre = 0.5 * (lo + hi);
  for (const ConvexCell& c : r.pieces)
    for (const auto& v : c.corners) r.radius = std::max(r.radius, (v - r.centre).norm());
  const double tol = 1e-9 * r.radius;
  for (std::size_t i = 0; i < r.pieces.size(); ++i)
    for (std::size_t j = i + 1; j < r.pieces.size(); ++j) {
      const PlanesOf a(r.pieces[i]), b(r.pieces[j]);
      const double clearance = solveOverlapDedicated(a.span(), b.span()).clearance;
      if (clearance < -1e-6 * r.radius)
        refuse("region pieces " + std::to_string(i) + " and " + std::to_string(j) + " overlap (by a ball of radius " +
               number(-clearance) + " m): a non-convex region is a union of convex pieces that only touch");
      // Seams: a face of i against a face of j, on one plane, sharing area.
      for (CellFace& fi : r.pieces[i].faces)
        for (CellFace& fj : r.pieces[j].faces)
          if (fi.normal.dot(fj.normal) < -1 + 1e-12 && std::abs(fi.offset + fj.offset) <= tol &&
              sharedArea(r.pieces[i], fi, r.pieces[j], fj) > 1e-12 * r.radius * r.radius) {
            const int id = fi.tag.kind == FaceTag::kFictitiousFace ? fi.tag.plane : nextPlane++;
            fi.tag = {FaceTag::kFictitiousFace, id};
            fj.tag = {FaceTag::kFictitiousFace, id};
          }
    }
  return r;
}

// Splits with the shape limits (minRadius, maxAspectRatio).
struct Cutter {
  double tolerance = 0, minRadius = 0, maxAspectRatio = 0;
  bool limits = false;
  long long cuts = 0, rejected = 0;

  bool acceptable(const ConvexCell& c) const {
    const double r = inscribedRadius(c);
    return r >= minRadius && c.boundingSphere().second <= maxAspectRatio * r;
  }
  bool cut(const ConvexCell& cell, const Eigen::Vector3d& n, double d, const FaceTag& tag, ConvexCell& below,
           ConvexCell& above) {
    if (!cell.split(n, d, tag, tolerance, below, above)) return false;
    if (limits && !(acceptable(below) && acceptable(above))) {
      ++rejected;
      return false;
    }
    ++cuts;
    return true;
  }
};

// A joint and the ids of the planes it cuts along (its own, its sides').
struct Joint {
  const JointPlane* plane;
  int id;
  // A polygon's centre and the largest distance of its corners from it: a
  // block whose bounding sphere misses this sphere is not cut.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double reach = std::numeric_limits<double>::infinity();
  std::vector<Eigen::Vector3d> sideNormals;
  std::vector<double> sideOffsets;
  std::vector<int> sideIds;
};

// Cuts `piece` by `joint`, appending the resulting cells to `out`.
void cutByJoint(const ConvexCell& piece, const Joint& joint, Cutter& cutter, std::vector<ConvexCell>& out) {
  const JointPlane& p = *joint.plane;
  const auto [centre, radius] = piece.boundingSphere();
  const FaceTag tag{p.set, joint.id};
  ConvexCell below, above;
  if (std::abs(p.normal.dot(centre) - p.offset) > radius + cutter.tolerance ||
      !piece.split(p.normal, p.offset, tag, cutter.tolerance, below, above)) {
    out.push_back(piece);
    return;
  }
  if (!p.polygon.empty()) {
    // The piece's section by the joint plane (the new face of `below`) against
    // the sides of the joint's polygon: entirely outside one, no cut; across
    // some, the piece is first cut along those.
    const CellFace& section = below.faces.back();
    std::vector<int> across;
    for (std::size_t k = 0; k < joint.sideIds.size(); ++k) {
      bool in = false, outside = false;
      for (int v : section.loop) {
        const double s = joint.sideNormals[k].dot(below.corners[v]) - joint.sideOffsets[k];
        in = in || s < -cutter.tolerance;
        outside = outside || s > cutter.tolerance;
      }
      if (!in) {
        out.push_back(piece);
        return;
      }
      if (outside) across.push_back(int(k));
    }
    if (!across.empty()) {
      std::vector<ConvexCell> outer;
      ConvexCell work = piece, inside, beyond;
      for (int k : across) {
        if (!work.split(joint.sideNormals[k], joint.sideOffsets[k], {FaceTag::kFictitiousFace, joint.sideIds[k]},
                        cutter.tolerance, inside, beyond))
          continue;
        if (cutter.limits && !(cutter.acceptable(inside) && cutter.acceptable(beyond))) {
          ++cutter.rejected;
          out.push_back(piece);  // the joint is left out of this block whole
          return;
        }
        outer.push_back(std::move(beyond));
        work = std::move(inside);
      }
      cutter.cuts += (long long)outer.size();
      for (ConvexCell& c : outer) out.push_back(std::move(c));
      if (cutter.cut(work, p.normal, p.offset, tag, below, above)) {
        out.push_back(std::move(below));
        out.push_back(std::move(above));
      } else {
        out.push_back(std::move(work));
      }
      return;
    }
  }
  if (cutter.limits && !(cutter.acceptable(below) && cutter.acceptable(above))) {
    ++cutter.rejected;
    out.push_back(piece);
    return;
  }
  ++cutter.cuts;
  out.push_back(std::move(below));
  out.push_back(std::move(above));
}

// The joints of every set, with plane ids assigned in order.
std::vector<std::vector<JointPlane>> allJointPlanes(const RockMassSpec& spec, const Region& region) {
  std::vector<std::vector<JointPlane>> planes(spec.sets.size());
  for (const JointPlane& j : spec.joints) {
    if (j.set < 0 || j.set >= int(spec.sets.size()))
      refuse("joint of set " + std::to_string(j.set) + ": no such joint set (" + std::to_string(spec.sets.size()) +
             " given)");
    const double len = j.normal.norm();
    if (!(std::isfinite(len) && len > 0 && std::isfinite(j.offset)))
      refuse("joint of set " + std::to_string(j.set) + ": its plane is not finite");
    JointPlane unit = j;
    unit.normal /= len;
    unit.offset /= len;
    if (!j.polygon.empty() && j.polygon.size() < 3)
      refuse("joint of set " + std::to_string(j.set) + ": a polygon needs at least 3 corners");
    planes[j.set].push_back(std::move(unit));
  }
  for (std::size_t k = 0; k < spec.sets.size(); ++k) {
    const JointSetSpec& s = spec.sets[k];  // validated by generateRockMass
    if (!planes[k].empty()) continue;      // given joint by joint
    const Eigen::Vector3d n = s.normal.normalized();
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const ConvexCell& c : region.pieces) {
      const auto [a, b] = c.extent(n);
      lo = std::min(lo, a);
      hi = std::max(hi, b);
    }
    if (s.fisherKappa > 0) {  // tilted planes reach beyond the mean normal's range
      lo = n.dot(region.centre) - region.radius;
      hi = n.dot(region.centre) + region.radius;
    }
    planes[k] = jointPlanes(s, int(k), lo, hi, region.centre, region.radius,
                            spec.seed * 0x9E3779B97F4A7C15ull + std::uint64_t(k) + 1);
  }
  return planes;
}

}  // namespace

double inscribedRadius(const ConvexCell& cell) {
  const PlanesOf p(cell);
  return -solveOverlapDedicated(p.span(), p.span()).clearance;
}

namespace {

double estimateOver(const RockMassSpec& spec, const Region& region) {
  double total = 0;
  for (const ConvexCell& piece : region.pieces) {
    double product = 1;
    for (std::size_t k = 0; k < spec.sets.size(); ++k) {
      const JointSetSpec& s = spec.sets[k];
      const auto [lo, hi] = piece.extent(s.normal.normalized());
      double crossing = 0;
      bool given = false;
      for (const JointPlane& j : spec.joints)
        if (j.set == int(k)) {
          given = true;
          const auto [a, b] = piece.extent(j.normal.normalized());
          const double d = j.offset / j.normal.norm();
          crossing += (d > a && d < b) ? 1 : 0;
        }
      if (!given && std::isfinite(s.spacing) && s.spacing > 0) crossing = (hi - lo) / s.spacing;
      product *= 1 + crossing;
    }
    total += product;
  }
  return total;
}

}  // namespace

double estimateBlockCount(const RockMassSpec& spec) {
  int ids = 0;
  return estimateOver(spec, buildRegion(spec, ids));
}

RockMass generateRockMass(const RockMassSpec& spec) {
  if (!(spec.minRadius >= 0 && std::isfinite(spec.minRadius)))
    refuse("min_radius = " + number(spec.minRadius) + " m must be finite and >= 0");
  if (!(spec.maxAspectRatio >= 1))
    refuse("max_aspect_ratio = " + number(spec.maxAspectRatio) + " must be >= 1 (bounding over inscribed radius)");
  if (!(spec.maxBlocks >= 1)) refuse("max_blocks = " + number(spec.maxBlocks) + " must be >= 1");
  for (std::size_t k = 0; k < spec.sets.size(); ++k)
    spec.sets[k].validate("joint set " + std::to_string(k) + (spec.sets[k].name.empty() ? "" : " ('" + spec.sets[k].name + "')"));
  int nextPlane = 0;
  Region region = buildRegion(spec, nextPlane);
  const double estimate = estimateOver(spec, region);
  if (estimate > spec.maxBlocks)
    refuse("the joint spacings would make about " + number(estimate) + " blocks, more than max_blocks = " +
           number(spec.maxBlocks) + ": widen the spacings, shrink the region or raise max_blocks");
  const std::vector<std::vector<JointPlane>> planes = allJointPlanes(spec, region);
  RockMass mass;
  Cutter cutter;
  cutter.tolerance = 1e-9 * region.radius;
  cutter.minRadius = spec.minRadius;
  cutter.maxAspectRatio = spec.maxAspectRatio;
  cutter.limits = spec.minRadius > 0 || std::isfinite(spec.maxAspectRatio);
  std::vector<ConvexCell> blocks = std::move(region.pieces);
  for (const std::vector<JointPlane>& set : planes) {
    std::vector<Joint> joints;
    for (const JointPlane& p : set) {
      Joint j{&p, nextPlane++, Eigen::Vector3d::Zero(), std::numeric_limits<double>::infinity(), {}, {}, {}};
      if (!p.polygon.empty()) {
        for (const auto& c : p.polygon) j.centre += c;
        j.centre /= double(p.polygon.size());
        j.reach = 0;
        for (const auto& c : p.polygon) j.reach = std::max(j.reach, (c - j.centre).norm());
      }
      for (std::size_t k = 0; k < p.polygon.size(); ++k) {
        const Eigen::Vector3d edge = p.polygon[(k + 1) % p.polygon.size()] - p.polygon[k];
        const Eigen::Vector3d m = edge.cross(p.normal).normalized();  // outward: the polygon is counter-clockwise
        j.sideNormals.push_back(m);
        j.sideOffsets.push_back(m.dot(p.polygon[k]));
        j.sideIds.push_back(nextPlane++);
      }
      joints.push_back(std::move(j));
    }
    mass.planes += int(set.size());
    // Parallel joints (no Fisher scatter): ordered by offset, so each block
    // visits only the joints within its extent along the normal.
    bool parallel = !joints.empty();
    for (const Joint& j : joints) parallel = parallel && j.plane->normal == joints[0].plane->normal;
    std::vector<double> offsets;
    if (parallel) {
      std::stable_sort(joints.begin(), joints.end(),
                       [](const Joint& x, const Joint& y) { return x.plane->offset < y.plane->offset; });
      for (const Joint& j : joints) offsets.push_back(j.plane->offset);
    }
    // Each block is cut by the set's joints independently of the others: in
    // parallel, the results concatenated in block order.
    std::vector<std::vector<ConvexCell>> parts(blocks.size());
    long long cuts = 0, rejected = 0;
    std::string failure;
#pragma omp parallel for schedule(dynamic) reduction(+ : cuts, rejected) if (blocks.size() > 1)
    for (std::size_t b = 0; b < blocks.size(); ++b) {
      Cutter local = cutter;
      local.cuts = local.rejected = 0;
      try {
        std::vector<ConvexCell> pieces{blocks[b]}, next;
        std::size_t first = 0, last = joints.size();
        if (parallel) {
          const auto [lo, hi] = blocks[b].extent(joints[0].plane->normal);
          first = std::size_t(std::upper_bound(offsets.begin(), offsets.end(), lo) - offsets.begin());
          last = std::size_t(std::lower_bound(offsets.begin(), offsets.end(), hi) - offsets.begin());
        }
        const auto [blockCentre, blockRadius] = blocks[b].boundingSphere();
        for (std::size_t k = first; k < last; ++k) {
          if ((joints[k].centre - blockCentre).norm() > joints[k].reach + blockRadius + local.tolerance) continue;
          next.clear();
          for (const ConvexCell& piece : pieces) cutByJoint(piece, joints[k], local, next);
          pieces.swap(next);
        }
        parts[b] = std::move(pieces);
      } catch (const std::exception& e) {
#pragma omp critical(rockscour_rock_mass_failure)
        if (failure.empty()) failure = e.what();
      }
      cuts += local.cuts;
      rejected += local.rejected;
    }
    if (!failure.empty()) throw std::runtime_error("rock mass cutting failed: " + failure);
    mass.cuts += cuts;
    mass.rejectedCuts += rejected;
    blocks.clear();
    for (auto& p : parts)
      for (ConvexCell& c : p) blocks.push_back(std::move(c));
  }
  mass.blocks = std::move(blocks);
  return mass;
}

}  // namespace rockscour::dem
