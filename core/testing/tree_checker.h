#pragma once

#include <string>
#include <vector>

#include "pto/core/planning/path_tree.h"
#include "pto/core/planning/problem.h"

namespace pto::core {

/// An independent check of a path tree against its scene, sharing nothing with the planner's
/// masks: every hypothesis' trajectory is interpolated densely and checked for collision in that
/// hypothesis' own world (static solids plus its objects' state solids) with plain FCL calls;
/// solved trajectories must end in a goal region of their hypothesis; the tree's structure must
/// be a partition (an observation node's children split its belief, and each child's outcome is
/// what its hypotheses really look like); two hypotheses must follow the same waypoints until the
/// observation node where the camera (queried again here) tells them apart; costs must add up.
class TreeChecker {
 public:
  explicit TreeChecker(std::shared_ptr<const Problem> problem, double step = 0.005);

  /// Human-readable problems; empty when the tree passes.
  [[nodiscard]] std::vector<std::string> check(const PathTree& tree) const;

 private:
  std::shared_ptr<const Problem> problem_;
  double step_;
};

}  // namespace pto::core
