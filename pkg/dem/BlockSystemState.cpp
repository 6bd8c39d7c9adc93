// BlockSystem::state and BlockSystem::restore (BlockSystemState.hpp).
#include <sstream>
#include <stdexcept>

#include "pkg/dem/BlockSystem.hpp"

namespace rockscour::dem {
namespace {

void putVectors(std::vector<double>& out, const std::vector<Eigen::Vector3d>& v) {
  out.reserve(out.size() + 3 * v.size());
  for (const auto& x : v) out.insert(out.end(), {x.x(), x.y(), x.z()});
}

// A saved array, refused (naming it) when missing or of another size.
template <class T>
const std::vector<T>& entry(const std::map<std::string, std::vector<T>>& arrays, const std::string& name,
                            std::size_t size) {
  auto it = arrays.find(name);
  if (it == arrays.end()) throw std::invalid_argument("block system state: '" + name + "' is missing");
  if (it->second.size() != size) {
    std::ostringstream m;
    m << "block system state: '" << name << "' holds " << it->second.size() << " values, this system needs "
      << size;
    throw std::invalid_argument(m.str());
  }
  return it->second;
}

std::vector<Eigen::Vector3d> vectors(const std::vector<double>& flat, std::size_t first, std::size_t count) {
  std::vector<Eigen::Vector3d> v(count);
  for (std::size_t i = 0; i < count; ++i)
    v[i] = {flat[first + 3 * i], flat[first + 3 * i + 1], flat[first + 3 * i + 2]};
  return v;
}

}  // namespace

BlockSystemState BlockSystem::state() const {
  BlockSystemState s;
  auto& r = s.reals;
  auto& i = s.integers;
  const std::size_t n = std::size_t(size());
  i["counters"] = {iteration_, forcesCurrent_ ? 1 : 0, autoMargin_ ? 1 : 0, marginBlocks_,
                   static_cast<long long>(settings_.solver), (long long)shapes_.size(), (long long)materials_.size()};
  r["settings"] = {time_, settings_.timeStep, settings_.gravity.x(), settings_.gravity.y(), settings_.gravity.z(),
                   settings_.damping, settings_.verletMargin};
  for (const char* name : {"position", "velocity", "omega_body", "force", "torque", "inertia"}) r[name];
  putVectors(r["position"], position_);
  putVectors(r["velocity"], velocity_);
  putVectors(r["omega_body"], omegaBody_);
  putVectors(r["force"], force_);
  putVectors(r["torque"], torque_);
  putVectors(r["inertia"], inertia_);
  auto& q = r["orientation"];
  for (const auto& o : orientation_) q.insert(q.end(), {o.w(), o.x(), o.y(), o.z()});
  r["mass"] = mass_;
  auto& blocks = i["blocks"];  // shape, material, fixed per block
  for (std::size_t b = 0; b < n; ++b) blocks.insert(blocks.end(), {shapeIndex_[b], materialIndex_[b], fixed_[b]});
  auto& materials = r["materials"];
  for (const auto& m : materials_)
    for (const auto& f : kBlockMaterialFields) materials.push_back(m.*(f.field));
  // Shapes are compared on restore: their planes, in order.
  auto& planeCounts = i["shape_planes"];
  auto& planes = r["shape_planes"];
  for (const auto& sh : shapes_) {
    planeCounts.push_back((long long)sh.offsets.size());
    for (std::size_t p = 0; p < sh.offsets.size(); ++p)
      planes.insert(planes.end(), {sh.normals[p].x(), sh.normals[p].y(), sh.normals[p].z(), sh.offsets[p]});
  }
  // Pairs and their history.
  auto& pairs = i["pairs"];
  auto& flags = i["pair_flags"];  // bonded, sliding, centre known, bond decided
  auto& basis = i["pair_basis"];
  auto& pairReals = r["pair_state"];  // normal, shear force, normal in A, anchor A, anchor B, centre in A, area
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    const PairState& st = pairState_[p];
    pairs.insert(pairs.end(), {pairs_[p].first, pairs_[p].second});
    flags.insert(flags.end(), {st.joint.bonded, st.joint.sliding, st.centreKnown, st.bondDecided});
    basis.insert(basis.end(), st.basis.begin(), st.basis.end());
    putVectors(pairReals, {st.joint.normal, st.joint.shearForce, st.normalInA, st.anchorA, st.anchorB, st.centreInA});
    pairReals.push_back(st.area);
  }
  auto& broken = i["broken_bonds"];
  for (const auto& [a, b] : brokenBonds_) broken.insert(broken.end(), {a, b});
  // The collider's last build: when the next rebuild falls is part of the run.
  auto& built = i["collider_pairs"];
  for (const auto& [a, b] : collider_.pairs()) built.insert(built.end(), {a, b});
  i["collider_built"] = {collider_.built() ? 1 : 0};
  auto& boxes = r["collider_boxes"];
  for (const Aabb& box : collider_.builtBoxes())
    boxes.insert(boxes.end(), {box.lo.x(), box.lo.y(), box.lo.z(), box.hi.x(), box.hi.y(), box.hi.z()});
  return s;
}

void BlockSystem::restore(const BlockSystemState& s) {
  const std::size_t n = std::size_t(size());
  const auto& counters = entry(s.integers, "counters", 7);
  const auto& blocks = s.integers.count("blocks") ? s.integers.at("blocks") : std::vector<long long>{};
  if (blocks.size() != 3 * n) {
    std::ostringstream m;
    m << "block system state: it holds " << blocks.size() / 3 << " blocks, this system " << n
      << ": build the system as the saved run did (same shapes and blocks, in the same order) before restoring";
    throw std::invalid_argument(m.str());
  }
  if (counters[5] != (long long)shapes_.size() || counters[6] != (long long)materials_.size()) {
    std::ostringstream m;
    m << "block system state: it has " << counters[5] << " shapes and " << counters[6] << " materials, this system "
      << shapes_.size() << " and " << materials_.size();
    throw std::invalid_argument(m.str());
  }
  for (std::size_t b = 0; b < n; ++b)
    if (blocks[3 * b] != shapeIndex_[b] || blocks[3 * b + 1] != materialIndex_[b]) {
      std::ostringstream m;
      m << "block system state: " << blockName(int(b)) << " has shape " << blocks[3 * b] << " and material "
        << blocks[3 * b + 1] << " in the checkpoint, shape " << shapeIndex_[b] << " and material "
        << materialIndex_[b] << " here";
      throw std::invalid_argument(m.str());
    }
  const auto& planeCounts = entry(s.integers, "shape_planes", shapes_.size());
  std::size_t planeTotal = 0;
  for (std::size_t k = 0; k < shapes_.size(); ++k) planeTotal += std::size_t(planeCounts[k]);
  const auto& planes = entry(s.reals, "shape_planes", 4 * planeTotal);
  std::size_t at = 0;
  for (std::size_t k = 0; k < shapes_.size(); ++k) {
    const BlockShape& sh = shapes_[k];
    bool same = std::size_t(planeCounts[k]) == sh.offsets.size();
    for (std::size_t p = 0; same && p < sh.offsets.size(); ++p)
      same = planes[at + 4 * p] == sh.normals[p].x() && planes[at + 4 * p + 1] == sh.normals[p].y() &&
             planes[at + 4 * p + 2] == sh.normals[p].z() && planes[at + 4 * p + 3] == sh.offsets[p];
    if (!same)
      throw std::invalid_argument("block system state: shape " + std::to_string(k) +
                                  " differs from the checkpoint's (its planes are not the same)");
    at += 4 * std::size_t(planeCounts[k]);
  }
  const auto& settings = entry(s.reals, "settings", 7);
  const std::size_t fields = std::size(kBlockMaterialFields);
  const auto& materials = entry(s.reals, "materials", fields * materials_.size());
  const auto& position = entry(s.reals, "position", 3 * n);
  const auto& velocity = entry(s.reals, "velocity", 3 * n);
  const auto& omega = entry(s.reals, "omega_body", 3 * n);
  const auto& force = entry(s.reals, "force", 3 * n);
  const auto& torque = entry(s.reals, "torque", 3 * n);
  const auto& inertia = entry(s.reals, "inertia", 3 * n);
  const auto& orientation = entry(s.reals, "orientation", 4 * n);
  const auto& mass = entry(s.reals, "mass", n);
  const std::size_t pairCount = s.integers.count("pairs") ? s.integers.at("pairs").size() / 2 : 0;
  const auto& pairs = entry(s.integers, "pairs", 2 * pairCount);
  const auto& flags = entry(s.integers, "pair_flags", 4 * pairCount);
  const auto& basis = entry(s.integers, "pair_basis", 4 * pairCount);
  const auto& pairReals = entry(s.reals, "pair_state", 19 * pairCount);
  const auto& broken = s.integers.count("broken_bonds") ? s.integers.at("broken_bonds") : std::vector<long long>{};
  const std::size_t builtCount = s.integers.count("collider_pairs") ? s.integers.at("collider_pairs").size() / 2 : 0;
  const auto& builtPairs = entry(s.integers, "collider_pairs", 2 * builtCount);
  const auto& builtFlag = entry(s.integers, "collider_built", 1);
  const std::size_t boxCount = s.reals.count("collider_boxes") ? s.reals.at("collider_boxes").size() / 6 : 0;
  const auto& boxes = entry(s.reals, "collider_boxes", 6 * boxCount);
  for (std::size_t p = 0; p < 2 * pairCount; ++p)
    if (pairs[p] < 0 || pairs[p] >= (long long)n)
      throw std::invalid_argument("block system state: pair " + std::to_string(p / 2) + " names block " +
                                  std::to_string(pairs[p]) + ", the system has " + std::to_string(n));

  // Everything checked: nothing below can fail half-way.
  iteration_ = counters[0];
  forcesCurrent_ = counters[1] != 0;
  autoMargin_ = counters[2] != 0;
  marginBlocks_ = int(counters[3]);
  settings_.solver = static_cast<OverlapSolver>(counters[4]);
  time_ = settings[0];
  settings_.timeStep = settings[1];
  settings_.gravity = {settings[2], settings[3], settings[4]};
  settings_.damping = settings[5];
  settings_.verletMargin = settings[6];
  for (std::size_t k = 0; k < materials_.size(); ++k)
    for (std::size_t f = 0; f < fields; ++f) materials_[k].*(kBlockMaterialFields[f].field) = materials[k * fields + f];
  updateJoints();
  position_ = vectors(position, 0, n);
  velocity_ = vectors(velocity, 0, n);
  omegaBody_ = vectors(omega, 0, n);
  force_ = vectors(force, 0, n);
  torque_ = vectors(torque, 0, n);
  inertia_ = vectors(inertia, 0, n);
  mass_ = mass;
  for (std::size_t b = 0; b < n; ++b) {
    orientation_[b] = Eigen::Quaterniond(orientation[4 * b], orientation[4 * b + 1], orientation[4 * b + 2],
                                         orientation[4 * b + 3]);  // raw: no normalisation, bitwise
    fixed_[b] = char(blocks[3 * b + 2]);
  }
  pairs_.resize(pairCount);
  pairState_.assign(pairCount, {});
  for (std::size_t p = 0; p < pairCount; ++p) {
    pairs_[p] = {int(pairs[2 * p]), int(pairs[2 * p + 1])};
    PairState& st = pairState_[p];
    const std::vector<Eigen::Vector3d> v = vectors(pairReals, 19 * p, 6);
    st.joint.normal = v[0];
    st.joint.shearForce = v[1];
    st.normalInA = v[2];
    st.anchorA = v[3];
    st.anchorB = v[4];
    st.centreInA = v[5];
    st.area = pairReals[19 * p + 18];
    st.joint.bonded = flags[4 * p] != 0;
    st.joint.sliding = flags[4 * p + 1] != 0;
    st.centreKnown = flags[4 * p + 2] != 0;
    st.bondDecided = flags[4 * p + 3] != 0;
    for (int k = 0; k < 4; ++k) st.basis[k] = int(basis[4 * p + k]);
  }
  pairOut_.assign(pairCount, {});
  incidencesCurrent_ = false;
  brokenBonds_.clear();
  for (std::size_t k = 0; k + 1 < broken.size(); k += 2) brokenBonds_.insert({int(broken[k]), int(broken[k + 1])});
  PairList built(builtCount);
  for (std::size_t p = 0; p < builtCount; ++p) built[p] = {int(builtPairs[2 * p]), int(builtPairs[2 * p + 1])};
  std::vector<Aabb> builtBoxes(boxCount);
  for (std::size_t b = 0; b < boxCount; ++b)
    builtBoxes[b] = {{boxes[6 * b], boxes[6 * b + 1], boxes[6 * b + 2]},
                     {boxes[6 * b + 3], boxes[6 * b + 4], boxes[6 * b + 5]}};
  collider_ = CgridCollider({settings_.verletMargin, 0.0});
  if (builtFlag[0]) collider_.restoreBuild(std::move(builtBoxes), std::move(built));
  updateWorldGeometry();
}

}  // namespace rockscour::dem
