#include "pto/core/robot/self_collision.h"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <limits>
#include <list>
#include <mutex>
#include <random>

#include "pto/core/base/check.h"
#include "pto/core/collision/fcl_geometry.h"

namespace pto::core {
namespace {

using GeometryPtr = std::shared_ptr<fcl::CollisionGeometryd>;

// Fixed seed of the configurations that find the always-touching pairs.
constexpr std::uint64_t kSampleSeed = 0x5e1fc011ULL;
// FCL's distances between primitives are not exact: the bound reported is this much smaller.
constexpr double kDistanceMargin = 1e-4;

GeometryPtr makeGeometry(const Shape& shape) { return makeFclGeometry(shape); }

}  // namespace

struct SelfCollision::Impl {
  struct BodyShape {
    int link;
    GeometryPtr geometry;
    Eigen::Isometry3d origin;  ///< in the link frame
    double radius;             ///< bounding radius about the shape's origin
  };
  struct Body {
    int root_link;
    std::vector<BodyShape> shapes;
  };

  std::vector<Body> bodies;
  std::vector<std::pair<int, int>> checked;  ///< body pairs
  int always_colliding = 0;
  std::vector<Eigen::Isometry3d> shape_poses;  ///< scratch: world pose of every shape
  std::vector<std::size_t> shape_offset;       ///< first shape of each body in shape_poses

  void place(const Eigen::Isometry3d* link_poses) {
    std::size_t k = 0;
    for (const Body& b : bodies) {
      for (const BodyShape& s : b.shapes) shape_poses[k++] = link_poses[s.link] * s.origin;
    }
  }

  bool pairCollides(int a, int b) const {
    fcl::CollisionRequestd request;
    for (std::size_t i = 0; i < bodies[a].shapes.size(); ++i) {
      const BodyShape& sa = bodies[a].shapes[i];
      const Eigen::Isometry3d& ta = shape_poses[shape_offset[a] + i];
      for (std::size_t j = 0; j < bodies[b].shapes.size(); ++j) {
        const BodyShape& sb = bodies[b].shapes[j];
        const Eigen::Isometry3d& tb = shape_poses[shape_offset[b] + j];
        if ((ta.translation() - tb.translation()).norm() > sa.radius + sb.radius) continue;
        fcl::CollisionResultd result;
        fcl::collide(sa.geometry.get(), ta, sb.geometry.get(), tb, request, result);
        if (result.isCollision()) return true;
      }
    }
    return false;
  }
};

SelfCollision::SelfCollision(const KinematicChain& chain) : impl_(std::make_unique<Impl>()) {
  const int n = chain.linkCount();
  // Rigid bodies: a link joined to its parent by a fixed joint belongs to its parent's body.
  std::vector<int> body_of(static_cast<std::size_t>(n), -1);
  for (int l = 0; l < n; ++l) {
    const int parent = chain.parentLink(l);
    if (parent >= 0 && chain.jointOfLink(l) < 0) {
      body_of[l] = body_of[parent];
    } else {
      body_of[l] = static_cast<int>(impl_->bodies.size());
      impl_->bodies.push_back({l, {}});
    }
  }
  std::size_t shape_count = 0;
  for (int l = 0; l < n; ++l) {
    for (const auto& s : chain.collisionShapes(l)) {
      impl_->bodies[body_of[l]].shapes.push_back(
          {l, makeGeometry(s.shape), s.origin, boundingRadius(s.shape)});
    }
  }
  for (const Impl::Body& b : impl_->bodies) {
    impl_->shape_offset.push_back(shape_count);
    shape_count += b.shapes.size();
  }
  impl_->shape_poses.assign(shape_count, Eigen::Isometry3d::Identity());

  const int bodies = static_cast<int>(impl_->bodies.size());
  auto parentBody = [&](int b) {
    const int parent = chain.parentLink(impl_->bodies[b].root_link);
    return parent < 0 ? -1 : body_of[parent];
  };
  std::vector<std::pair<int, int>> candidates;
  for (int a = 0; a < bodies; ++a) {
    for (int b = a + 1; b < bodies; ++b) {
      if (impl_->bodies[a].shapes.empty() || impl_->bodies[b].shapes.empty()) continue;
      if (parentBody(a) == b || parentBody(b) == a) continue;
      candidates.emplace_back(a, b);
    }
  }

  // Pairs that touch in every sampled configuration overlap by construction.
  std::vector<int> hits(candidates.size(), 0);
  std::mt19937_64 rng(kSampleSeed);
  std::vector<double> q(static_cast<std::size_t>(chain.dof()));
  std::vector<Eigen::Isometry3d> poses(static_cast<std::size_t>(n));
  for (int s = 0; s < kSampleCount; ++s) {
    for (int j = 0; j < chain.dof(); ++j) {
      q[j] = std::uniform_real_distribution<double>(chain.lowerLimit(j), chain.upperLimit(j))(rng);
    }
    chain.forward(Eigen::Isometry3d::Identity(), q.data(), poses.data());
    impl_->place(poses.data());
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      if (impl_->pairCollides(candidates[c].first, candidates[c].second)) ++hits[c];
    }
  }
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    if (hits[c] == kSampleCount) {
      ++impl_->always_colliding;
    } else {
      impl_->checked.push_back(candidates[c]);
    }
  }

  for (const auto& [a, b] : impl_->checked) {
    std::vector<int> la, lb;
    for (const auto& s : impl_->bodies[a].shapes) la.push_back(s.link);
    for (const auto& s : impl_->bodies[b].shapes) lb.push_back(s.link);
    for (const int x : la) {
      for (const int y : lb) checked_link_pairs_.emplace_back(std::min(x, y), std::max(x, y));
    }
  }
  std::sort(checked_link_pairs_.begin(), checked_link_pairs_.end());
  checked_link_pairs_.erase(std::unique(checked_link_pairs_.begin(), checked_link_pairs_.end()),
                            checked_link_pairs_.end());
}

std::vector<std::pair<int, int>> SelfCollision::checkedPairsOf(
    const std::shared_ptr<const KinematicChain>& chain) {
  // Most recent first. An entry is the chain's while its weak pointer leads to it: a chain
  // freed and another made at its address is not mistaken for it.
  struct Kept {
    std::weak_ptr<const KinematicChain> chain;
    std::vector<std::pair<int, int>> pairs;
  };
  static std::mutex mutex;
  static std::list<Kept> kept;
  {
    const std::lock_guard<std::mutex> lock(mutex);
    for (auto it = kept.begin(); it != kept.end(); ++it) {
      if (it->chain.lock() != chain) continue;
      kept.splice(kept.begin(), kept, it);
      return kept.front().pairs;
    }
  }
  std::vector<std::pair<int, int>> pairs = SelfCollision(*chain).checkedPairs();  // no lock held
  const std::lock_guard<std::mutex> lock(mutex);
  kept.remove_if([](const Kept& k) { return k.chain.expired(); });
  kept.push_front({chain, pairs});
  if (kept.size() > kKeptChains) kept.pop_back();
  return pairs;
}

SelfCollision::~SelfCollision() = default;
SelfCollision::SelfCollision(SelfCollision&&) noexcept = default;
SelfCollision& SelfCollision::operator=(SelfCollision&&) noexcept = default;

bool SelfCollision::collides(const Eigen::Isometry3d* link_poses) {
  impl_->place(link_poses);
  for (const auto& [a, b] : impl_->checked) {
    if (impl_->pairCollides(a, b)) return true;
  }
  return false;
}

double SelfCollision::distance(const Eigen::Isometry3d* link_poses, double cap) {
  impl_->place(link_poses);
  double best = cap;
  fcl::DistanceRequestd request;
  for (const auto& [a, b] : impl_->checked) {
    const auto& ba = impl_->bodies[a];
    const auto& bb = impl_->bodies[b];
    for (std::size_t i = 0; i < ba.shapes.size(); ++i) {
      const Eigen::Isometry3d& ta = impl_->shape_poses[impl_->shape_offset[a] + i];
      for (std::size_t j = 0; j < bb.shapes.size(); ++j) {
        const Eigen::Isometry3d& tb = impl_->shape_poses[impl_->shape_offset[b] + j];
        // The bounding spheres bound the distance from below.
        const double spheres = (ta.translation() - tb.translation()).norm() - ba.shapes[i].radius -
                               bb.shapes[j].radius;
        if (spheres >= best) continue;
        fcl::DistanceResultd result;
        fcl::distance(ba.shapes[i].geometry.get(), ta, bb.shapes[j].geometry.get(), tb, request,
                      result);
        best = std::min(best, std::max(0.0, result.min_distance - kDistanceMargin));
        if (best <= 0.0) return 0.0;
      }
    }
  }
  return best;
}

int SelfCollision::bodyCount() const { return static_cast<int>(impl_->bodies.size()); }
int SelfCollision::checkedBodyPairCount() const { return static_cast<int>(impl_->checked.size()); }
int SelfCollision::alwaysCollidingBodyPairCount() const { return impl_->always_colliding; }

}  // namespace pto::core
