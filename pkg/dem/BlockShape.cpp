#include "pkg/dem/BlockShape.hpp"

#include <algorithm>
#include <string>

namespace rockscour::dem {

BlockShape BlockShape::fromBlock(const ConvexBlock& block) {
  if (int(block.normals().size()) > kMaxPlanesPerBlock)
    throw BlockGeometryError("block has " + std::to_string(block.normals().size()) +
                             " face planes; the contact kernels accept at most " +
                             std::to_string(kMaxPlanesPerBlock));
  BlockShape s;
  const Eigen::Matrix3d axes = block.principalAxes();  // columns: body axes in the defining frame
  const Eigen::Vector3d c = block.centroid();
  s.definedCentroid = c;
  s.definedOrientation = Eigen::Quaterniond(axes).normalized();
  for (std::size_t i = 0; i < block.normals().size(); ++i) {
    const Eigen::Vector3d& n = block.normals()[i];
    s.normals.push_back(axes.transpose() * n);
    s.offsets.push_back(block.distances()[i] - n.dot(c));
  }
  for (const auto& v : block.vertices()) {
    s.vertices.push_back(axes.transpose() * (v - c));
    s.boundingRadius = std::max(s.boundingRadius, (v - c).norm());
  }
  s.faces = FaceList::of(block.faces());
  for (const auto& f : block.faces()) {
    Eigen::Vector3d twiceArea = Eigen::Vector3d::Zero();
    for (std::size_t i = 1; i + 1 < f.size(); ++i)
      twiceArea += (s.vertices[f[i]] - s.vertices[f[0]]).cross(s.vertices[f[i + 1]] - s.vertices[f[0]]);
    s.largestFaceArea = std::max(s.largestFaceArea, 0.5 * twiceArea.norm());
  }
  s.volume = block.volume();
  s.unitInertia = block.principalMoments();
  return s;
}

}  // namespace rockscour::dem
