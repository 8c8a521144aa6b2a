#pragma once

#include <memory>
#include <string>
#include <vector>

#include "pto/core/planning/path_tree.h"
#include "pto/core/planning/problem.h"

namespace pto::core {

/// An independent check of a path tree against its scene, sharing nothing with the planner's
/// masks. It runs three phases:
///  - structure: the tree is a partition (an observation node's children split its belief, and
///    each child's outcome is what its hypotheses really look like), and the camera, queried
///    again at every observation node, tells its children's hypotheses apart;
///  - trajectories: every hypothesis' trajectory is proved collision free in that hypothesis'
///    own world (static solids plus its objects' state solids; an arm also against itself) by
///    clearance stepping with plain FCL distances (ReferenceCollision): each motion is covered
///    by balls about visited states, each no larger than the distance there less the safety
///    margin (PlannerOptions::safety_margin) and FCL's error (1e-5 m), stepped along the
///    configuration space's sweep bound; a motion whose clearance falls below that is reported.
///    Two savings that prove the same: along a motion, a primitive-solid pair whose last FCL
///    distance, less how far the robot has moved since, is no nearer than the running minimum
///    is not asked again (ReferenceCollision::clearanceAlong); and a motion that trajectories of
///    several hypotheses share is proved once in the union of their worlds (free of it, free in
///    each), and only a motion not proved so is proved per hypothesis (and reported there).
///    Solved trajectories end in a goal region of their hypothesis, and costs add up;
///  - shared prefixes: two hypotheses follow the same waypoints until the observation node
///    where they part.
class TreeChecker {
 public:
  explicit TreeChecker(std::shared_ptr<const Problem> problem);

  /// Human-readable problems; empty when the tree passes.
  [[nodiscard]] std::vector<std::string> check(const PathTree& tree) const;

 private:
  void checkStructure(const PathTree& tree, std::vector<std::string>& problems) const;
  void checkTrajectories(const PathTree& tree, std::vector<std::string>& problems) const;
  void checkSharedPrefixes(const PathTree& tree, std::vector<std::string>& problems) const;

  std::shared_ptr<const Problem> problem_;
};

}  // namespace pto::core
