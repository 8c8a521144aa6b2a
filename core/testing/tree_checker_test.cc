#include "pto/core/testing/tree_checker.h"

#include <string>

#include <gtest/gtest.h>

#include "pto/core/robot/configuration_space.h"
#include "pto/core/testing/test_scenes.h"

namespace pto::core {
namespace {

/// A disk robot (r = 0.2) and the wall `west_wall_west_of_door_b` of scenes/doors.json, whose
/// north-west corner is at (-3.3, -0.55).
Scene wallScene(double margin) {
  Scene scene = testing::emptyScene(RobotKind::kDisk);
  scene.obstacles.push_back(testing::box(-2.85, -0.6, 0.5, 0.9, 0.1, 1.0));
  scene.planner.safety_margin = margin;
  return scene;
}

/// A tree of one unsolved hypothesis that moves straight from `a` to `b`.
PathTree straightTree(const Scene& scene, const Configuration& a, const Configuration& b) {
  const ConfigurationSpace space(scene.robot, scene.planner.cost);
  auto* sa = space.allocState();
  auto* sb = space.allocState();
  space.fromConfiguration(a, sa);
  space.fromConfiguration(b, sb);
  const double cost = space.distance(sa, sb);
  space.freeState(sa);
  space.freeState(sb);
  PathTree tree;
  tree.hypothesis_names = {"all"};
  tree.priors = {1.0};
  PathTreeNode root;
  root.configuration = a;
  root.belief = {0};
  root.path = {a};
  root.children = {1};
  PathTreeNode leaf;
  leaf.kind = PathTreeNodeKind::kUnsolved;
  leaf.configuration = b;
  leaf.belief = {0};
  leaf.parent = 0;
  leaf.path = {a, b};
  leaf.path_cost = cost;
  tree.nodes = {root, leaf};
  HypothesisTrajectory t;
  t.hypothesis = 0;
  t.name = "all";
  t.cost = cost;
  t.leaf = 1;
  t.waypoints = {a, b};
  tree.trajectories = {t};
  tree.expected_cost = cost;
  return tree;
}

/// The motion along the north-east diagonal that passes the corner at `distance` (between the
/// disk's centre and the corner) to its north-west.
PathTree cornerTree(const Scene& scene, double distance) {
  const Eigen::Vector2d corner(-3.3, -0.55);
  const Eigen::Vector2d p = corner + distance * Eigen::Vector2d(-1.0, 1.0).normalized();
  const Eigen::Vector2d d = Eigen::Vector2d(1.0, 1.0).normalized();
  const Eigen::Vector2d a = p - 0.5 * d, b = p + 0.5 * d;
  return straightTree(scene, {a.x(), a.y()}, {b.x(), b.y()});
}

std::string joined(const std::vector<std::string>& problems) {
  std::string s;
  for (const auto& p : problems) s += p + "\n";
  return s;
}

TEST(TreeChecker, ProvesMotionsFreeAndFindsA27MicronCornerGraze) {
  const Scene scene = wallScene(0.0);
  const TreeChecker checker(Problem::create(scene));
  // 1 cm clear of the corner: proved free.
  EXPECT_TRUE(checker.check(cornerTree(scene, 0.21)).empty())
      << joined(checker.check(cornerTree(scene, 0.21)));
  // 0.19997: 27 um into the wall, for about 7 mm of the motion (the doors defect).
  const auto problems = checker.check(cornerTree(scene, 0.19997));
  ASSERT_EQ(problems.size(), 1U) << joined(problems);
  EXPECT_NE(problems[0].find("all: "), std::string::npos) << problems[0];
  EXPECT_NE(problems[0].find("not provably free at"), std::string::npos) << problems[0];
}

TEST(TreeChecker, ReportsMotionsInsideTheSafetyMargin) {
  // With a 2 cm margin the pass 1 cm clear is not enough; 3 cm clear is.
  const Scene scene = wallScene(0.02);
  const TreeChecker checker(Problem::create(scene));
  const auto problems = checker.check(cornerTree(scene, 0.21));
  ASSERT_EQ(problems.size(), 1U) << joined(problems);
  EXPECT_NE(problems[0].find("not provably free at"), std::string::npos) << problems[0];
  EXPECT_NE(problems[0].find("margin 0.02"), std::string::npos) << problems[0];
  EXPECT_TRUE(checker.check(cornerTree(scene, 0.23)).empty())
      << joined(checker.check(cornerTree(scene, 0.23)));
}

/// A tree whose two hypotheses (a crate absent / present) both take the straight motion a -> b
/// from the root (one unsolved leaf each: the shared motion is proved for both at once).
PathTree sharedTree(const Scene& scene, const Configuration& a, const Configuration& b) {
  PathTree tree = straightTree(scene, a, b);
  const HypothesisSpace hyps(scene);
  tree.hypothesis_names = {hyps.name(0), hyps.name(1)};
  tree.priors = {0.5, 0.5};
  tree.nodes[0].belief = {0, 1};
  PathTreeNode& leaf = tree.nodes[1];
  leaf.kind = PathTreeNodeKind::kObservation;  // its two children part here, staying put
  leaf.belief = {0, 1};
  leaf.children = {2, 3};
  HypothesisTrajectory t0 = tree.trajectories[0];
  tree.trajectories.clear();
  for (int h = 0; h < 2; ++h) {
    PathTreeNode child;
    child.kind = PathTreeNodeKind::kUnsolved;
    child.configuration = b;
    child.belief = {h};
    child.parent = 1;
    child.path = {b};
    tree.nodes.push_back(child);
    HypothesisTrajectory t = t0;
    t.hypothesis = h;
    t.name = hyps.name(h);
    t.leaf = 2 + h;
    tree.trajectories.push_back(t);
  }
  return tree;
}

/// wallScene with a crate that is absent or present (hypotheses 0 and 1), a box 0.2 m wide
/// whose west face is at x = -2.1 (the disk's centre at x = -2.3 touches it).
Scene crateScene() {
  Scene scene = wallScene(0.0);
  UncertainObject crate;
  crate.id = "crate";
  crate.states = {{"absent", {}}, {"present", {testing::box(-2.0, 1.0, 0.5, 0.2, 0.2, 1.0)}}};
  scene.objects.push_back(crate);
  return scene;
}

/// The trajectories' problems only (not whether the camera at the observation node tells the
/// hypotheses apart).
std::vector<std::string> trajectoryProblems(const TreeChecker& checker, const PathTree& tree) {
  std::vector<std::string> out;
  for (const auto& p : checker.check(tree)) {
    if (p.rfind("observation node", 0) != 0) out.push_back(p);
  }
  return out;
}

TEST(TreeChecker, AMotionSharedByHypothesesIsProvedInEachOfTheirWorlds) {
  const Scene scene = crateScene();
  const TreeChecker checker(Problem::create(scene));
  // Clear of the wall and of the crate (10 cm short of it): proved (once, in the union of both
  // worlds).
  const PathTree free_tree = sharedTree(scene, {-3.0, 1.0}, {-2.4, 1.0});
  EXPECT_TRUE(trajectoryProblems(checker, free_tree).empty())
      << joined(trajectoryProblems(checker, free_tree));
  // Through the crate: the union proof fails, and each hypothesis is proved on its own: free
  // where the crate is absent, reported where it is present.
  const auto through = trajectoryProblems(checker, sharedTree(scene, {-3.0, 1.0}, {-1.6, 1.0}));
  ASSERT_EQ(through.size(), 1U) << joined(through);
  EXPECT_EQ(through[0].rfind(HypothesisSpace(scene).name(1) + ": not provably free at", 0), 0U)
      << through[0];
  // Past the wall's corner 27 um deep: reported for both.
  const Eigen::Vector2d corner(-3.3, -0.55);
  const Eigen::Vector2d p = corner + 0.19997 * Eigen::Vector2d(-1.0, 1.0).normalized();
  const Eigen::Vector2d d = Eigen::Vector2d(1.0, 1.0).normalized();
  const Eigen::Vector2d a = p - 0.5 * d, b = p + 0.5 * d;
  const auto graze = trajectoryProblems(checker, sharedTree(scene, {a.x(), a.y()}, {b.x(), b.y()}));
  EXPECT_EQ(graze.size(), 2U) << joined(graze);
  for (const auto& problem : graze) {
    EXPECT_NE(problem.find("not provably free at"), std::string::npos) << problem;
  }
}

TEST(TreeChecker, ReportsAnObservationNodeOfTheWrongDimension) {
  // The camera is placed by the robot model's forward kinematics, which takes exactly its
  // dimension's coordinates: a disk's observation node at (x, y, yaw) is a problem, not a read
  // past the end.
  const Scene scene = wallScene(0.0);
  const TreeChecker checker(Problem::create(scene));
  PathTree tree = straightTree(scene, {0.0, 2.0}, {1.0, 2.0});
  ASSERT_TRUE(checker.check(tree).empty()) << joined(checker.check(tree));
  tree.nodes[1].kind = PathTreeNodeKind::kObservation;
  EXPECT_TRUE(checker.check(tree).empty()) << joined(checker.check(tree));
  tree.nodes[1].configuration = {1.0, 2.0, 0.0};
  EXPECT_NE(joined(checker.check(tree)).find("observation node 1 has 3 coordinates, not 2"),
            std::string::npos)
      << joined(checker.check(tree));
}

}  // namespace
}  // namespace pto::core
