#pragma once

// Self-collision checking of an articulated robot (KinematicChain) from its link poses.

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "pto/core/robot/kinematic_chain.h"

namespace pto::core {

/// Checks the robot's links against each other.
///
/// Which pairs are checked, decided once at construction:
///  - links joined through fixed joints only are one rigid body and are never checked against
///    each other;
///  - a body is not checked against its parent body or its child bodies (the bodies joined by
///    one movable joint touch at that joint by construction);
///  - a pair of bodies in contact in every one of `kSampleCount` configurations drawn
///    deterministically (fixed seed, uniform within the joint limits) is not checked either:
///    such shapes overlap by construction (e.g. generous covers of neighbouring links);
///  - every other pair of bodies that both have collision shapes is checked.
/// checkedPairs() lists the checked pairs as pairs of link indices (lower index first): every
/// pair of links with shapes, one in each body of a checked body pair.
///
/// FCL stays in the .cc. Not thread safe (it keeps scratch state): make one per planner. Keeps
/// no reference to the chain. Movable, not copyable. collides() allocates inside FCL (a few small
/// blocks per narrow-phase call).
class SelfCollision {
 public:
  /// Configurations sampled to find the pairs that always touch.
  static constexpr int kSampleCount = 200;

  explicit SelfCollision(const KinematicChain& chain);
  ~SelfCollision();
  SelfCollision(SelfCollision&&) noexcept;
  SelfCollision& operator=(SelfCollision&&) noexcept;
  SelfCollision(const SelfCollision&) = delete;
  SelfCollision& operator=(const SelfCollision&) = delete;

  /// True when a checked pair touches, for the link poses from KinematicChain::forward.
  [[nodiscard]] bool collides(const Eigen::Isometry3d* link_poses);

  /// A lower bound on the distance between the checked pairs (0 when one touches), measured up
  /// to `cap` metres (the result is at most `cap`).
  [[nodiscard]] double distance(const Eigen::Isometry3d* link_poses, double cap = 1.0);

  /// The checked link pairs (a < b), sorted.
  [[nodiscard]] const std::vector<std::pair<int, int>>& checkedPairs() const {
    return checked_link_pairs_;
  }
  /// SelfCollision(*chain).checkedPairs(), sampled once per chain: the pairs of the last
  /// kKeptChains chains asked for are kept while those chains live (KinematicChain::shared
  /// hands one chain to every job of a robot), so a checker that needs only the pairs does not
  /// sample 200 configurations each time. Thread safe.
  [[nodiscard]] static std::vector<std::pair<int, int>> checkedPairsOf(
      const std::shared_ptr<const KinematicChain>& chain);
  static constexpr std::size_t kKeptChains = 8;
  /// Number of rigid bodies (links merged through fixed joints) and of checked body pairs.
  [[nodiscard]] int bodyCount() const;
  [[nodiscard]] int checkedBodyPairCount() const;
  /// Body pairs left out because they touched in every sampled configuration.
  [[nodiscard]] int alwaysCollidingBodyPairCount() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<std::pair<int, int>> checked_link_pairs_;
};

}  // namespace pto::core
