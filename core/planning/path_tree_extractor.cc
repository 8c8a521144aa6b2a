#include "pto/core/planning/path_tree_extractor.h"

#include "pto/core/base/check.h"

namespace pto::core {

PathTreeExtractor::PathTreeExtractor(const Roadmap& roadmap, const BeliefSolver& solver,
                                     const HypothesisSpace& hypotheses)
    : roadmap_(roadmap), solver_(solver), hypotheses_(hypotheses) {}

PathTree PathTreeExtractor::extract(int start_vertex, std::vector<PolicyMotion>* motions) const {
  PathTree tree;
  tree.hypothesis_names = hypotheses_.names();
  tree.priors = hypotheses_.priors();
  const auto& space = roadmap_.space();
  PathTreeNode root;
  root.kind = PathTreeNodeKind::kStart;
  root.configuration = space.toConfiguration(roadmap_.vertex(start_vertex).state);
  root.belief = hypotheses_.possible().indices();
  root.probability = 1.0;
  root.path = {root.configuration};
  tree.nodes.push_back(std::move(root));
  const int child = follow(tree, BeliefSolver::initialBelief(), start_vertex, 0, {}, motions);
  tree.nodes[0].children.push_back(child);
  finalize(tree, space, hypotheses_, solver_.observationCost());
  return tree;
}

int PathTreeExtractor::follow(PathTree& tree, int b, int vertex, int parent,
                              std::vector<ObservedState> outcome,
                              std::vector<PolicyMotion>* motions) const {
  const auto& space = roadmap_.space();
  const auto& belief = solver_.belief(b);
  PathTreeNode node;
  node.parent = parent;
  node.outcome = std::move(outcome);
  node.belief = belief.hypotheses.indices();
  node.probability = belief.probability;
  node.path.push_back(space.toConfiguration(roadmap_.vertex(vertex).state));
  int v = vertex;
  // A path is simple (Dijkstra successors strictly decrease the value), so it ends.
  for (std::size_t steps = 0;; ++steps) {
    PTO_DEMAND(steps <= static_cast<std::size_t>(roadmap_.vertexCount()));
    const int i = belief.local(v);
    PTO_DEMAND(i >= 0);
    const int next = belief.next[i];
    if (next >= 0) {
      if (motions) motions->push_back({b, v, next});
      v = next;
      node.path.push_back(space.toConfiguration(roadmap_.vertex(v).state));
      continue;
    }
    node.configuration = node.path.back();
    const auto action = static_cast<BeliefSolver::Action>(next);
    if (action == BeliefSolver::Action::kGoal) {
      node.kind = PathTreeNodeKind::kGoal;
    } else if (action == BeliefSolver::Action::kGiveUp) {
      node.kind = PathTreeNodeKind::kUnsolved;
    } else {
      node.kind = PathTreeNodeKind::kObservation;
    }
    break;
  }
  const int id = static_cast<int>(tree.nodes.size());
  tree.nodes.push_back(node);
  if (node.kind != PathTreeNodeKind::kObservation) return id;

  const BeliefSolver::Observation* obs = nullptr;
  for (const auto& o : belief.observations) {
    if (o.vertex == v) obs = &o;
  }
  PTO_DEMAND(obs != nullptr);
  const auto& classes = roadmap_.partition(roadmap_.vertex(v).partition);
  // Copied: following a child may not touch this belief, but keep no reference across calls.
  const BeliefSolver::Split split = belief.splits[obs->split];
  for (std::size_t k = 0; k < split.children.size(); ++k) {
    std::vector<ObservedState> seen;
    for (const auto& [o, s] : classes[split.classes[k]].seen) {
      seen.push_back({hypotheses_.objectId(o), hypotheses_.stateName(o, s)});
    }
    const int child = follow(tree, split.children[k], v, id, std::move(seen), motions);
    tree.nodes[id].children.push_back(child);
  }
  return id;
}

void PathTreeExtractor::finalize(PathTree& tree, const ConfigurationSpace& space,
                                 const HypothesisSpace& hypotheses, double observation_cost) {
  auto* a = space.allocState();
  auto* b = space.allocState();
  for (auto& node : tree.nodes) {
    node.path_cost = 0.0;
    for (std::size_t k = 1; k < node.path.size(); ++k) {
      space.fromConfiguration(node.path[k - 1], a);
      space.fromConfiguration(node.path[k], b);
      node.path_cost += space.distance(a, b);
    }
  }
  space.freeState(a);
  space.freeState(b);

  // One trajectory per possible hypothesis (the root's belief); ruled-out ones have none. Each
  // hypothesis follows the one child whose belief holds it (the children of a node split its
  // belief), so the trajectories grow together, node by node from the root: one pass over the
  // nodes' beliefs, not one walk per hypothesis that scans every child's belief.
  std::vector<int> slot(static_cast<std::size_t>(hypotheses.size()), -1);
  tree.trajectories.clear();
  auto extend = [&](HypothesisTrajectory& t, const PathTreeNode& node, int id) {
    const std::size_t skip = t.waypoints.empty() ? 0 : 1;
    t.waypoints.insert(t.waypoints.end(), node.path.begin() + skip, node.path.end());
    t.cost += node.path_cost;
    if (node.kind == PathTreeNodeKind::kObservation) t.cost += observation_cost;
    t.leaf = id;
  };
  for (int h : tree.nodes[0].belief) {
    slot[h] = static_cast<int>(tree.trajectories.size());
    HypothesisTrajectory t;
    t.hypothesis = h;
    t.name = hypotheses.name(h);
    extend(t, tree.nodes[0], 0);
    tree.trajectories.push_back(std::move(t));
  }
  std::vector<int> queue{0};
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const int n = queue[q];
    for (int c : tree.nodes[n].children) {
      for (int h : tree.nodes[c].belief) {
        PTO_DEMAND(slot[h] >= 0);  // the children split their parent's belief
        auto& t = tree.trajectories[slot[h]];
        PTO_DEMAND(t.leaf == n);  // in exactly one child of each node it passes
        extend(t, tree.nodes[c], c);
      }
      queue.push_back(c);
    }
  }
  tree.expected_cost = 0.0;
  tree.solved_probability = 0.0;
  for (auto& t : tree.trajectories) {
    t.solved = tree.nodes[t.leaf].kind == PathTreeNodeKind::kGoal;
    tree.expected_cost += hypotheses.prior(t.hypothesis) * t.cost;
    if (t.solved) tree.solved_probability += hypotheses.prior(t.hypothesis);
  }
}

}  // namespace pto::core
