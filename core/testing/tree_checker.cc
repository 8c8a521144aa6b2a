#include "pto/core/testing/tree_checker.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <utility>
#include <sstream>

#include "pto/core/robot/robot_model_factory.h"
#include "pto/core/robot/configuration_space.h"
#include "pto/core/sensing/observation_model_factory.h"
#include "pto/core/robot/self_collision.h"
#include "pto/core/sensing/observation_model.h"
#include "pto/core/testing/reference_collision.h"

namespace pto::core {
namespace {

// FCL's distance error the proof allows for (metres): every distance is used less this.
constexpr double kDistanceError = 1e-5;
// The shortest step: a motion that leaves less room than this is not proved free.
constexpr double kMinStep = 1e-5;

bool contains(const std::vector<int>& v, int x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

/// Every digit: a reported configuration can be put into a test again.
std::string str(const Configuration& q) {
  std::ostringstream out;
  out.precision(17);
  out << "(";
  for (std::size_t i = 0; i < q.size(); ++i) out << (i ? ", " : "") << q[i];
  out << ")";
  return out.str();
}

/// Node n's children: each holds part of n's belief, together all of it, none twice; each
/// child's outcome is what its hypotheses look like; its path starts at n.
void checkChildren(const PathTree& tree, int n, const HypothesisSpace& hyps,
                   std::vector<std::string>& problems) {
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
}

/// The scene's own camera, asked again at observation node n (placed by the robot's model),
/// must separate its children's hypotheses.
void checkObservation(const PathTree& tree, int n, const HypothesisSpace& hyps,
                      ObservationModel& camera, const RobotModel& robot,
                      std::vector<std::string>& problems) {
  const auto& node = tree.nodes[n];
  const Configuration& q = node.configuration;
  if (static_cast<int>(q.size()) != robot.dimension()) {
    problems.push_back("observation node " + std::to_string(n) + " has " +
                       std::to_string(q.size()) + " coordinates, not " +
                       std::to_string(robot.dimension()));
    return;
  }
  std::vector<OutcomeClass> classes;
  if (robot.chain()) {
    std::vector<Eigen::Isometry3d> poses(static_cast<std::size_t>(robot.linkCount()));
    robot.linkPoses(q.data(), poses.data());
    classes = camera.observeFromSensors(robot.sensorPoses(poses.data()),
                                        robot.sensorBodies(poses.data()));
  } else {
    // A base robot: every sensor, each at its mount (sensor_pose.h).
    classes = camera.observe(q[0], q[1], robot.hasYaw() ? q[2] : 0.0);
  }
  std::vector<int> outcome(hyps.size(), -1);  // class of each hypothesis (-1: nothing seen)
  for (int k = 0; k < static_cast<int>(classes.size()); ++k) {
    classes[k].hypotheses.forEach([&](int h) { outcome[h] = k; });
  }
  for (int c : node.children) {
    for (int h : tree.nodes[c].belief) {
      for (int d : node.children) {
        if (d == c) continue;
        for (int g : tree.nodes[d].belief) {
          if (outcome[h] != outcome[g] && outcome[h] >= 0 && outcome[g] >= 0) continue;
          problems.push_back("observation node " + std::to_string(n) + " cannot tell " +
                             hyps.name(h) + " from " + hyps.name(g));
        }
      }
    }
  }
}

/// Proves the motion a -> b free of `world` with `margin` to spare, by clearance stepping: at
/// each visited state (fraction t) the room r = min(distance - margin, half the arm's self
/// distance) - kDistanceError covers the motion up to t + r / sweep (no point moves further
/// than sweep times the fraction travelled). The distances along the motion come from
/// ReferenceCollision::clearanceAlong (each primitive-solid pair's last FCL distance, less how far
/// the robot has moved since, spares the queries that cannot be the nearest). Empty when
/// proved; else where it fails.
std::string proveMotion(const ConfigurationSpace& space, ReferenceCollision& world,
                        const ConfigurationSpace::State* a, const ConfigurationSpace::State* b,
                        double margin, ConfigurationSpace::State* scratch) {
  const double sweep = space.sweepBound(a, b);
  ConfigurationSpace::Motion motion(space, a, b);
  double t = 0.0;
  double moved = -1.0;  // a new motion
  while (true) {
    motion.at(t, scratch);
    const Configuration here = space.toConfiguration(scratch);
    const double rest = (1.0 - t) * sweep;
    const auto c = world.clearanceAlong(here, rest + margin + kDistanceError + kMinStep, moved);
    const double room = std::min(c.world - margin, c.self) - kDistanceError;
    if (room < kMinStep) {
      std::ostringstream why;
      why << (c.world <= 0.0 || c.self <= 0.0 ? "collision: " : "") << "not provably free at "
          << str(here) << " (distance " << c.world << ", half self distance "
          << c.self << ", margin " << margin << ")";
      return why.str();
    }
    if (room >= rest) return "";
    t += room / sweep;
    moved = room;
  }
}

/// The world of a set of hypotheses: the static obstacles and every state solid of an object in
/// a state that one of them has. A motion free of it is free in each of them (each hypothesis'
/// world is part of it); a motion all of them take is free of it when it is free in each.
std::vector<Solid> unionWorld(const Scene& scene, const HypothesisSpace& hyps,
                              const std::vector<int>& set) {
  std::vector<Solid> world = scene.obstacles;
  for (int o = 0; o < hyps.objectCount(); ++o) {
    std::vector<int> states;
    for (const int h : set) states.push_back(hyps.stateOf(h, o));
    std::sort(states.begin(), states.end());
    states.erase(std::unique(states.begin(), states.end()), states.end());
    for (const int st : states) {
      const auto& solids = scene.objects[o].states[st].solids;
      world.insert(world.end(), solids.begin(), solids.end());
    }
  }
  return world;
}

/// The motions that trajectories of several hypotheses share (the same two waypoints), each
/// proved once in the union of their worlds (unionWorld) instead of once per hypothesis: per
/// trajectory, per waypoint k >= 1, whether its motion from waypoint k - 1 is proved so. A motion
/// not proved there (or taken by one hypothesis only) is left to the per-hypothesis proof.
std::vector<std::vector<char>> proveSharedMotions(const Problem& problem, const PathTree& tree,
                                                  const ConfigurationSpace& space,
                                                  SelfCollision* self) {
  const Scene& scene = problem.scene();
  const HypothesisSpace& hyps = problem.hypotheses();
  const auto n_t = tree.trajectories.size();
  std::vector<std::vector<char>> proven(n_t);
  auto valid = [&](const Configuration& q, ConfigurationSpace::State* s) {
    if (static_cast<int>(q.size()) != space.dimension()) return false;
    space.fromConfiguration(q, s);
    return space.inBounds(s);
  };
  auto* a = space.allocState();
  auto* b = space.allocState();
  auto* s = space.allocState();
  // Who takes each motion: (trajectory, waypoint) pairs.
  std::map<std::pair<Configuration, Configuration>, std::vector<std::pair<std::size_t, std::size_t>>>
      users;
  for (std::size_t ti = 0; ti < n_t; ++ti) {
    const auto& w = tree.trajectories[ti].waypoints;
    proven[ti].assign(w.size(), 0);
    for (std::size_t k = 1; k < w.size(); ++k) users[{w[k - 1], w[k]}].emplace_back(ti, k);
  }
  std::map<std::vector<int>, std::unique_ptr<ReferenceCollision>> worlds;
  for (const auto& [motion, takers] : users) {
    std::vector<int> set;
    for (const auto& [ti, k] : takers) set.push_back(tree.trajectories[ti].hypothesis);
    std::sort(set.begin(), set.end());
    set.erase(std::unique(set.begin(), set.end()), set.end());
    if (set.size() < 2 || !valid(motion.first, a) || !valid(motion.second, b)) continue;
    auto& world = worlds[set];
    if (!world) {
      world = std::make_unique<ReferenceCollision>(scene.robot, problem.chain(),
                                                   unionWorld(scene, hyps, set), self);
    }
    if (!proveMotion(space, *world, a, b, scene.planner.safety_margin, s).empty()) continue;
    for (const auto& [ti, k] : takers) proven[ti][k] = 1;
  }
  space.freeState(a);
  space.freeState(b);
  space.freeState(s);
  return proven;
}

}  // namespace

TreeChecker::TreeChecker(std::shared_ptr<const Problem> problem) : problem_(std::move(problem)) {}

std::vector<std::string> TreeChecker::check(const PathTree& tree) const {
  if (tree.nodes.empty()) return {"the tree has no nodes"};
  // One trajectory per possible hypothesis (all of them unless a re-plan ruled some out).
  const int n_h = problem_->hypotheses().possible().count();
  if (static_cast<int>(tree.trajectories.size()) != n_h) {
    return {"trajectory count " + std::to_string(tree.trajectories.size()) +
            " != possible hypothesis count " + std::to_string(n_h)};
  }
  if (tree.nodes[0].belief != problem_->hypotheses().possible().indices()) {
    return {"the root's belief is not the possible hypotheses"};
  }
  std::vector<std::string> problems;
  checkStructure(tree, problems);
  checkTrajectories(tree, problems);
  checkSharedPrefixes(tree, problems);
  return problems;
}

void TreeChecker::checkStructure(const PathTree& tree, std::vector<std::string>& problems) const {
  const Scene& scene = problem_->scene();
  const HypothesisSpace& hyps = problem_->hypotheses();
  const auto robot = makeRobotModel(scene.robot, scene.planner.cost, problem_->chain());
  const auto camera = makeObservationModel(scene, hyps);
  for (int n = 0; n < static_cast<int>(tree.nodes.size()); ++n) {
    checkChildren(tree, n, hyps, problems);
    if (tree.nodes[n].kind == PathTreeNodeKind::kObservation) {
      checkObservation(tree, n, hyps, *camera, *robot, problems);
    }
  }
}

void TreeChecker::checkTrajectories(const PathTree& tree,
                                    std::vector<std::string>& problems) const {
  const Scene& scene = problem_->scene();
  const HypothesisSpace& hyps = problem_->hypotheses();
  const double margin = scene.planner.safety_margin;
  ConfigurationSpace space(scene.robot, scene.planner.cost, problem_->chain());
  std::unique_ptr<SelfCollision> self;
  if (problem_->chain()) self = std::make_unique<SelfCollision>(*problem_->chain());
  auto* a = space.allocState();
  auto* b = space.allocState();
  auto* s = space.allocState();
  const auto shared = proveSharedMotions(*problem_, tree, space, self.get());
  double expected = 0.0;
  for (std::size_t ti = 0; ti < tree.trajectories.size(); ++ti) {
    const auto& t = tree.trajectories[ti];
    const int h = t.hypothesis;
    ReferenceCollision world(scene.robot, problem_->chain(), hypothesisWorld(scene, hyps, h),
                             self.get());
    double motion_cost = 0.0;
    bool failed = false;  // the cost is only added up along a trajectory that passed
    for (std::size_t k = 0; k < t.waypoints.size() && !failed; ++k) {
      space.fromConfiguration(t.waypoints[k], b);
      if (!space.inBounds(b)) {
        problems.push_back(t.name + ": waypoint " + str(t.waypoints[k]) + " out of bounds");
        failed = true;
        continue;
      }
      if (k == 0) {
        if (world.collides(t.waypoints[0])) {
          problems.push_back(t.name + ": collision at its start " + str(t.waypoints[0]));
          failed = true;
        }
        continue;
      }
      space.fromConfiguration(t.waypoints[k - 1], a);
      motion_cost += space.distance(a, b);
      if (shared[ti][k]) continue;  // proved in the union of the worlds that take it
      const std::string why = proveMotion(space, world, a, b, margin, s);
      if (!why.empty()) {
        problems.push_back(t.name + ": " + why + " between " + str(t.waypoints[k - 1]) +
                           " and " + str(t.waypoints[k]));
        failed = true;
      }
    }
    if (t.solved) {
      const auto& q = t.waypoints.back();
      const HypothesisSet goal = problem_->goalMaskAt(q[0], q[1], q.size() > 2 ? q[2] : 0.0);
      if (!goal.test(h)) problems.push_back(t.name + ": trajectory ends outside its goal regions");
    }
    int observations = 0;
    for (int n = t.leaf; n >= 0; n = tree.nodes[n].parent) {
      if (tree.nodes[n].kind == PathTreeNodeKind::kObservation) ++observations;
    }
    const double cost = motion_cost + observations * scene.planner.cost.observation;
    if (!failed && std::fabs(cost - t.cost) > 1e-6 * std::max(1.0, cost)) {
      problems.push_back(t.name + ": cost " + std::to_string(t.cost) +
                         " but its waypoints add up to " + std::to_string(cost));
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
}

void TreeChecker::checkSharedPrefixes(const PathTree& tree,
                                      std::vector<std::string>& problems) const {
  const HypothesisSpace& hyps = problem_->hypotheses();
  const int n_t = static_cast<int>(tree.trajectories.size());
  auto depthPath = [&](int leaf) {
    std::vector<int> path;
    for (int n = leaf; n >= 0; n = tree.nodes[n].parent) path.insert(path.begin(), n);
    return path;
  };
  for (int ti = 0; ti < n_t; ++ti) {
    for (int tj = ti + 1; tj < n_t; ++tj) {
      const int h = tree.trajectories[ti].hypothesis, g = tree.trajectories[tj].hypothesis;
      const auto ph = depthPath(tree.trajectories[ti].leaf);
      const auto pg = depthPath(tree.trajectories[tj].leaf);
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
      const auto& wh = tree.trajectories[ti].waypoints;
      const auto& wg = tree.trajectories[tj].waypoints;
      for (std::size_t i = 0; i < shared && i < wh.size() && i < wg.size(); ++i) {
        if (wh[i] != wg[i]) {
          problems.push_back(hyps.name(h) + " and " + hyps.name(g) +
                             " follow different waypoints before they can be told apart");
          break;
        }
      }
    }
  }
}

}  // namespace pto::core
