#include "pto/core/testing/tree_checker.h"

#include <cmath>
#include <sstream>

#include "pto/core/robot/arm_model.h"
#include "pto/core/collision/collision_world.h"
#include "pto/core/robot/configuration_space.h"
#include "pto/core/sensing/observation_model_factory.h"
#include "pto/core/robot/self_collision.h"

namespace pto::core {
namespace {

bool contains(const std::vector<int>& v, int x) {
  for (int y : v) {
    if (y == x) return true;
  }
  return false;
}

std::string str(const Configuration& q) {
  std::ostringstream out;
  out << "(";
  for (std::size_t i = 0; i < q.size(); ++i) out << (i ? ", " : "") << q[i];
  out << ")";
  return out.str();
}

}  // namespace

TreeChecker::TreeChecker(std::shared_ptr<const Problem> problem, double step)
    : problem_(std::move(problem)), step_(step) {}

std::vector<std::string> TreeChecker::check(const PathTree& tree) const {
  std::vector<std::string> problems;
  const Scene& scene = problem_->scene();
  const HypothesisSpace& hyps = problem_->hypotheses();
  const int n_h = hyps.size();
  if (tree.nodes.empty()) return {"the tree has no nodes"};
  if (static_cast<int>(tree.trajectories.size()) != n_h) {
    problems.push_back("trajectory count " + std::to_string(tree.trajectories.size()) +
                       " != hypothesis count " + std::to_string(n_h));
    return problems;
  }
  ConfigurationSpace space(scene.robot, scene.planner.cost, problem_->chain());
  std::unique_ptr<ArmModel> arm;
  std::unique_ptr<SelfCollision> self;
  if (problem_->chain()) {
    arm = std::make_unique<ArmModel>(problem_->chain(), scene.robot);
    self = std::make_unique<SelfCollision>(*problem_->chain());
  }

  // Structure: beliefs partition along the tree, outcomes are what the hypotheses look like.
  const auto camera = makeObservationModel(scene, hyps);
  for (int n = 0; n < static_cast<int>(tree.nodes.size()); ++n) {
    const auto& node = tree.nodes[n];
    std::vector<int> covered;
    for (int c : node.children) {
      const auto& child = tree.nodes[c];
      if (child.parent != n) problems.push_back("node " + std::to_string(c) + " has the wrong parent");
      for (int h : child.belief) {
        if (!contains(node.belief, h)) {
          problems.push_back("node " + std::to_string(c) + " holds hypothesis " + hyps.name(h) +
                             " that its parent does not");
        }
        if (contains(covered, h)) {
          problems.push_back("hypothesis " + hyps.name(h) + " is in two children of node " +
                             std::to_string(n));
        }
        covered.push_back(h);
        for (const auto& seen : child.outcome) {
          const int o = hyps.objectIndex(seen.object);
          if (o < 0 || hyps.stateName(o, hyps.stateOf(h, o)) != seen.state) {
            problems.push_back("node " + std::to_string(c) + ": hypothesis " + hyps.name(h) +
                               " does not have " + seen.object + "=" + seen.state);
          }
        }
      }
      if (!child.path.empty() && child.path.front() != node.configuration) {
        problems.push_back("node " + std::to_string(c) + "'s path does not start at its parent");
      }
    }
    if (!node.children.empty() && covered.size() != node.belief.size()) {
      problems.push_back("the children of node " + std::to_string(n) + " do not cover its belief");
    }
    if (node.kind != PathTreeNodeKind::kObservation && node.kind != PathTreeNodeKind::kStart &&
        !node.children.empty()) {
      problems.push_back("leaf node " + std::to_string(n) + " has children");
    }
    if (node.kind == PathTreeNodeKind::kObservation) {
      // The camera, asked again at the node, must separate the children's hypotheses.
      double x = node.configuration[0], y = node.configuration[1];
      double yaw = node.configuration.size() > 2 ? node.configuration[2] : 0.0;
      // The scene's own camera model, asked again: class of each hypothesis (-1: nothing seen).
      std::vector<int> outcome(n_h, -1);
      std::vector<OutcomeClass> classes;
      if (arm) {
        arm->place(node.configuration.data());
        classes = camera->observeFrom(arm->cameraPose(), arm->bodySolids(true));
      } else {
        classes = camera->observe(x, y, yaw);
      }
      for (int k = 0; k < static_cast<int>(classes.size()); ++k) {
        classes[k].hypotheses.forEach([&](int h) { outcome[h] = k; });
      }
      for (int c : node.children) {
        for (int h : tree.nodes[c].belief) {
          for (int d : node.children) {
            if (d == c) continue;
            for (int g : tree.nodes[d].belief) {
              const bool differ = outcome[h] != outcome[g] && outcome[h] >= 0 && outcome[g] >= 0;
              if (!differ) {
                problems.push_back("observation node " + std::to_string(n) + " cannot tell " +
                                   hyps.name(h) + " from " + hyps.name(g));
              }
            }
          }
        }
      }
    }
  }

  // Trajectories: collision-free in their own world, goal reached, costs add up.
  auto* a = space.allocState();
  auto* b = space.allocState();
  auto* s = space.allocState();
  double expected = 0.0;
  for (const auto& t : tree.trajectories) {
    const int h = t.hypothesis;
    std::vector<Solid> world = scene.obstacles;
    for (int o = 0; o < hyps.objectCount(); ++o) {
      const auto& solids = scene.objects[o].states[hyps.stateOf(h, o)].solids;
      world.insert(world.end(), solids.begin(), solids.end());
    }
    double motion_cost = 0.0;
    bool reported = false;
    for (std::size_t k = 0; k < t.waypoints.size() && !reported; ++k) {
      space.fromConfiguration(t.waypoints[k], b);
      if (!space.inBounds(b)) {
        problems.push_back(t.name + ": waypoint " + str(t.waypoints[k]) + " out of bounds");
        reported = true;
      }
      if (k == 0) continue;
      space.fromConfiguration(t.waypoints[k - 1], a);
      motion_cost += space.distance(a, b);
      const int steps = 1 + static_cast<int>(space.sweepBound(a, b) / step_);
      ConfigurationSpace::Motion motion(space, a, b);
      for (int i = 0; i <= steps && !reported; ++i) {
        motion.at(static_cast<double>(i) / steps, s);
        const Configuration here = space.toConfiguration(s);
        if (CollisionWorld::collides(scene.robot, problem_->chain(), world, here, self.get())) {
          problems.push_back(t.name + ": collision at " + str(here) + " between " +
                             str(t.waypoints[k - 1]) + " and " + str(t.waypoints[k]));
          reported = true;
        }
      }
    }
    if (t.solved) {
      const auto& q = t.waypoints.back();
      const HypothesisSet goal =
          problem_->goalMaskAt(q[0], q[1], q.size() > 2 ? q[2] : 0.0);
      if (!goal.test(h)) problems.push_back(t.name + ": trajectory ends outside its goal regions");
    }
    int observations = 0;
    for (int n = t.leaf; n >= 0; n = tree.nodes[n].parent) {
      if (tree.nodes[n].kind == PathTreeNodeKind::kObservation) ++observations;
    }
    const double cost = motion_cost + observations * scene.planner.cost.observation;
    if (std::fabs(cost - t.cost) > 1e-6 * std::max(1.0, cost)) {
      problems.push_back(t.name + ": cost " + std::to_string(t.cost) + " but its waypoints add up to " +
                         std::to_string(cost));
    }
    expected += hyps.prior(h) * t.cost;
  }
  space.freeState(a);
  space.freeState(b);
  space.freeState(s);
  if (std::fabs(expected - tree.expected_cost) > 1e-6 * std::max(1.0, expected)) {
    problems.push_back("expected cost " + std::to_string(tree.expected_cost) +
                       " != sum of prior times cost " + std::to_string(expected));
  }

  // Shared prefixes: two hypotheses follow the same waypoints down to the node where they part.
  auto depthPath = [&](int leaf) {
    std::vector<int> path;
    for (int n = leaf; n >= 0; n = tree.nodes[n].parent) path.insert(path.begin(), n);
    return path;
  };
  for (int h = 0; h < n_h; ++h) {
    for (int g = h + 1; g < n_h; ++g) {
      const auto ph = depthPath(tree.trajectories[h].leaf);
      const auto pg = depthPath(tree.trajectories[g].leaf);
      std::size_t k = 0;
      while (k < ph.size() && k < pg.size() && ph[k] == pg[k]) ++k;
      const int split = ph[k - 1];  // deepest common node
      if (ph.size() > k && pg.size() > k &&
          tree.nodes[split].kind != PathTreeNodeKind::kObservation) {
        problems.push_back(hyps.name(h) + " and " + hyps.name(g) + " part at node " +
                           std::to_string(split) + ", which is no observation");
      }
      std::size_t shared = 0;  // waypoints up to and including the split node
      for (std::size_t i = 0; i < k; ++i) {
        shared += tree.nodes[ph[i]].path.size() - (i == 0 ? 0 : 1);
      }
      const auto& wh = tree.trajectories[h].waypoints;
      const auto& wg = tree.trajectories[g].waypoints;
      for (std::size_t i = 0; i < shared && i < wh.size() && i < wg.size(); ++i) {
        if (wh[i] != wg[i]) {
          problems.push_back(hyps.name(h) + " and " + hyps.name(g) +
                             " follow different waypoints before they can be told apart");
          break;
        }
      }
    }
  }
  return problems;
}

}  // namespace pto::core
