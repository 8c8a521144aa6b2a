#pragma once

// The planner's result: a tree of paths that branches where an observation splits the belief.

#include <string>
#include <vector>

#include "pto/core/world/configuration.h"

namespace pto::core {

/// What the camera saw of one object at an observation node.
struct ObservedState {
  std::string object;
  std::string state;
  bool operator==(const ObservedState& o) const { return object == o.object && state == o.state; }
};

enum class PathTreeNodeKind {
  kStart,        ///< the root: the start configuration in the initial belief
  kObservation,  ///< the robot looks; one child per distinct outcome
  kGoal,         ///< a goal region of every hypothesis of the node's belief is reached
  kUnsolved,     ///< no known way on for this belief: its hypotheses are unsolved
};

struct PathTreeNode {
  PathTreeNodeKind kind = PathTreeNodeKind::kStart;
  Configuration configuration;
  std::vector<int> belief;   ///< hypothesis indices consistent with what was observed so far
  double probability = 1.0;  ///< prior probability of the belief (sum over its hypotheses)
  int parent = -1;           ///< index in PathTree::nodes, -1 for the root
  /// Outcome at the parent observation node that leads here (empty when the parent is the root).
  std::vector<ObservedState> outcome;
  /// Motion from the parent's configuration to this node's, first and last waypoint included
  /// (a single waypoint when no motion is needed). Valid in every hypothesis of `belief`.
  std::vector<Configuration> path;
  double path_cost = 0.0;  ///< length of `path` in the configuration metric
  std::vector<int> children;
};

/// The trajectory one hypothesis follows through the tree.
struct HypothesisTrajectory {
  int hypothesis = -1;
  std::string name;
  bool solved = false;  ///< ends at a goal node
  double cost = 0.0;    ///< motion cost plus observation costs along the trajectory
  int leaf = -1;        ///< the node the trajectory ends at
  std::vector<Configuration> waypoints;
};

struct PathTree {
  std::vector<std::string> hypothesis_names;
  std::vector<double> priors;
  std::vector<PathTreeNode> nodes;  ///< nodes[0] is the root
  std::vector<HypothesisTrajectory> trajectories;  ///< one per hypothesis, by index
  /// Sum over hypotheses of prior times trajectory cost (unsolved trajectories count up to the
  /// node where they stop). Equals the dynamic programme's value of the start when unshortened.
  double expected_cost = 0.0;
  double solved_probability = 0.0;  ///< prior mass of the solved hypotheses

  [[nodiscard]] bool complete() const;
  [[nodiscard]] std::vector<std::string> unsolvedHypotheses() const;
  [[nodiscard]] int observationCount() const;
};

}  // namespace pto::core
