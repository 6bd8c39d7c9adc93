#pragma once
// What the fluid coupling reads of the bodies it couples, through an
// accessor (waLBerla style), so it needs no knowledge of who keeps them (the
// core's BlockSystem, YADE, a test): each body's centre of mass, orientation
// (body -> world), velocity and angular velocity, SI units, world frame.
// Loads go back in the same convention: force [N] and torque about the
// centre of mass [N m], world frame.
#include <stdexcept>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pkg/dem/BlockSystem.hpp"

namespace rockscour::coupling {

class RigidBodyAccessor {
 public:
  virtual ~RigidBodyAccessor() = default;
  virtual int size() const = 0;
  virtual Eigen::Vector3d centre(int body) const = 0;
  virtual Eigen::Quaterniond orientation(int body) const = 0;
  virtual Eigen::Vector3d velocity(int body) const = 0;
  virtual Eigen::Vector3d angularVelocity(int body) const = 0;
};

// Bodies given as arrays, one row per body.
class RigidBodyArrays : public RigidBodyAccessor {
 public:
  RigidBodyArrays(std::vector<Eigen::Vector3d> centres, std::vector<Eigen::Quaterniond> orientations,
                  std::vector<Eigen::Vector3d> velocities, std::vector<Eigen::Vector3d> spins)
      : centres_(std::move(centres)),
        orientations_(std::move(orientations)),
        velocities_(std::move(velocities)),
        spins_(std::move(spins)) {
    if (orientations_.size() != centres_.size() || velocities_.size() != centres_.size() ||
        spins_.size() != centres_.size())
      throw std::invalid_argument("rigid body arrays: one centre, orientation, velocity and angular velocity per body");
  }
  int size() const override { return int(centres_.size()); }
  Eigen::Vector3d centre(int b) const override { return centres_[b]; }
  Eigen::Quaterniond orientation(int b) const override { return orientations_[b]; }
  Eigen::Vector3d velocity(int b) const override { return velocities_[b]; }
  Eigen::Vector3d angularVelocity(int b) const override { return spins_[b]; }

 private:
  std::vector<Eigen::Vector3d> centres_;
  std::vector<Eigen::Quaterniond> orientations_;
  std::vector<Eigen::Vector3d> velocities_, spins_;
};

// Blocks `rows` of a BlockSystem, as its last step or imposed states left them.
class BlockSystemBodies : public RigidBodyAccessor {
 public:
  BlockSystemBodies(const dem::BlockSystem& system, std::vector<int> rows)
      : system_(system), rows_(std::move(rows)), spins_(system.angularVelocities()) {}
  int size() const override { return int(rows_.size()); }
  Eigen::Vector3d centre(int b) const override { return system_.positions()[rows_[b]]; }
  Eigen::Quaterniond orientation(int b) const override { return system_.orientations()[rows_[b]]; }
  Eigen::Vector3d velocity(int b) const override { return system_.velocities()[rows_[b]]; }
  Eigen::Vector3d angularVelocity(int b) const override { return spins_[rows_[b]]; }

 private:
  const dem::BlockSystem& system_;
  std::vector<int> rows_;
  std::vector<Eigen::Vector3d> spins_;  // computed once: angularVelocities() builds them
};

// Several accessors one after the other (blocks of two engines, then spheres).
class ConcatenatedBodies : public RigidBodyAccessor {
 public:
  explicit ConcatenatedBodies(std::vector<const RigidBodyAccessor*> parts) : parts_(std::move(parts)) {
    for (const RigidBodyAccessor* p : parts_) size_ += p->size();
  }
  int size() const override { return size_; }
  Eigen::Vector3d centre(int b) const override { return locate(b).first->centre(locate(b).second); }
  Eigen::Quaterniond orientation(int b) const override { return locate(b).first->orientation(locate(b).second); }
  Eigen::Vector3d velocity(int b) const override { return locate(b).first->velocity(locate(b).second); }
  Eigen::Vector3d angularVelocity(int b) const override {
    return locate(b).first->angularVelocity(locate(b).second);
  }

 private:
  std::pair<const RigidBodyAccessor*, int> locate(int b) const {
    for (const RigidBodyAccessor* p : parts_) {
      if (b < p->size()) return {p, b};
      b -= p->size();
    }
    return {parts_.back(), b};  // out of range: the caller checked size()
  }
  std::vector<const RigidBodyAccessor*> parts_;
  int size_ = 0;
};

}  // namespace rockscour::coupling
