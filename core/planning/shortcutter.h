#pragma once

#include <random>
#include <set>
#include <utility>

#include "pto/core/collision/collision_checker.h"
#include "pto/core/robot/configuration_space.h"
#include "pto/core/world/hypothesis_space.h"
#include "pto/core/planning/path_tree.h"

namespace pto::core {

/// Shortens the motion of every path-tree node by shortcutting: a stretch of waypoints is
/// replaced by the direct motion between its ends when that motion is free in every hypothesis
/// of the node's belief and strictly cheaper. Node configurations (observation points, goals)
/// never move, so the tree's structure and beliefs stay as they are and its expected cost never
/// rises.
///
/// The random pass after the greedy one mostly draws pairs of waypoints whose direct motion the
/// greedy pass (or an earlier draw) already found blocked in the same belief. A node's blocked
/// pairs are remembered (BlockedPairs::kRemembered, the default) and not checked again: the
/// motion check is a deterministic function of the two waypoints and the belief, so the trees are
/// the same as with kCheckedAgain (the old path, kept for the test and the benchmark), and the
/// random numbers drawn are the same.
class Shortcutter {
 public:
  enum class BlockedPairs { kRemembered, kCheckedAgain };

  Shortcutter(const ConfigurationSpace& space, CollisionChecker& collision,
              const HypothesisSpace& hypotheses, double resolution,
              BlockedPairs blocked = BlockedPairs::kRemembered);

  /// Shortcuts every node's path with `rounds` random attempts each (plus one greedy pass that
  /// tries to jump from each waypoint to the farthest reachable one). Returns the number of
  /// shortcuts made.
  int shorten(PathTree& tree, int rounds, std::mt19937_64& rng);

 private:
  bool free(const Configuration& a, const Configuration& b, const HypothesisSet& belief);
  /// free(), unless the pair (a, b) of original waypoint indices is remembered as blocked.
  bool freeOnce(const Configuration& a, const Configuration& b, std::size_t ia, std::size_t ib,
                const HypothesisSet& belief);

  const ConfigurationSpace& space_;
  CollisionChecker& collision_;
  const HypothesisSpace& hypotheses_;
  double resolution_;
  BlockedPairs blocked_mode_;
  std::set<std::pair<std::size_t, std::size_t>> blocked_;  ///< the current node's, by index
};

}  // namespace pto::core
