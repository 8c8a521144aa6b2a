#pragma once

#include <random>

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
class Shortcutter {
 public:
  Shortcutter(const ConfigurationSpace& space, CollisionChecker& collision,
              const HypothesisSpace& hypotheses, double resolution);

  /// Shortcuts every node's path with `rounds` random attempts each (plus one greedy pass that
  /// tries to jump from each waypoint to the farthest reachable one). Returns the number of
  /// shortcuts made.
  int shorten(PathTree& tree, int rounds, std::mt19937_64& rng);

 private:
  bool free(const Configuration& a, const Configuration& b, const HypothesisSet& belief);

  const ConfigurationSpace& space_;
  CollisionChecker& collision_;
  const HypothesisSpace& hypotheses_;
  double resolution_;
};

}  // namespace pto::core
