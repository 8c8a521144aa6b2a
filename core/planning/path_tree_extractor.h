#pragma once

#include "pto/core/planning/belief_solver.h"
#include "pto/core/world/hypothesis_space.h"
#include "pto/core/planning/path_tree.h"
#include "pto/core/planning/roadmap.h"

namespace pto::core {

/// Extracts the optimal path tree from a solved belief graph by following the policy of the
/// dynamic programme from (start, initial belief): move along the Dijkstra successors, observe
/// where observing is optimal, stop at goals. So the tree's expected cost equals the value of the
/// start, unlike a greedy extraction. Also fills every hypothesis' trajectory and cost.
class PathTreeExtractor {
 public:
  /// One motion of the optimal policy: the roadmap edge from -> to, taken in belief `belief`.
  struct PolicyMotion {
    int belief = -1;
    int from = -1;
    int to = -1;
  };

  PathTreeExtractor(const Roadmap& roadmap, const BeliefSolver& solver,
                    const HypothesisSpace& hypotheses);

  /// With `motions`, also lists the roadmap motions the tree is made of.
  [[nodiscard]] PathTree extract(int start_vertex,
                                 std::vector<PolicyMotion>* motions = nullptr) const;

  /// Recomputes path costs, hypothesis trajectories, expected cost and solved mass of a tree
  /// from its nodes (after the nodes' paths were edited, e.g. shortcut).
  static void finalize(PathTree& tree, const ConfigurationSpace& space,
                       const HypothesisSpace& hypotheses, double observation_cost);

 private:
  int follow(PathTree& tree, int belief, int vertex, int parent,
             std::vector<ObservedState> outcome, std::vector<PolicyMotion>* motions) const;

  const Roadmap& roadmap_;
  const BeliefSolver& solver_;
  const HypothesisSpace& hypotheses_;
};

}  // namespace pto::core
