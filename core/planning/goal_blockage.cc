#include "pto/core/planning/goal_blockage.h"

#include <algorithm>
#include <cmath>

#include "pto/core/collision/collision_world.h"

namespace pto::core {
namespace {

/// Distance from the robot's reference point (the frame's origin) to the edge of its footprint;
/// 0 or less when the reference point is not inside it.
double innerRadius(const Footprint& f) {
  if (f.type == FootprintType::kDisk) return f.radius - f.offset.norm();
  return std::min(0.5 * f.size.x() - std::abs(f.offset.x()),
                  0.5 * f.size.y() - std::abs(f.offset.y()));
}

/// The largest distance of a goal region's reference points from its centre (x, y).
double regionSpread(const Goal& goal) {
  if (goal.type == GoalRegionType::kPose) return goal.position_tolerance;
  return 0.5 * std::hypot(goal.box_max[0] - goal.box_min[0], goal.box_max[1] - goal.box_min[1]);
}

Eigen::Vector2d regionCentre(const Goal& goal) {
  if (goal.type == GoalRegionType::kPose) return {goal.configuration[0], goal.configuration[1]};
  return {0.5 * (goal.box_min[0] + goal.box_max[0]), 0.5 * (goal.box_min[1] + goal.box_max[1])};
}

/// The scene with the robot replaced by a disc of `radius` about its reference point, as high
/// as its footprint.
Scene withDiscRobot(const Scene& scene, double radius) {
  Scene disc = scene;
  disc.robot.kind = RobotKind::kDisk;
  disc.robot.footprint.type = FootprintType::kDisk;
  disc.robot.footprint.radius = radius;
  disc.robot.footprint.offset = Eigen::Vector2d::Zero();
  return disc;
}

std::string blockedMessage(const Scene& scene, int g, int hypotheses) {
  const Goal& goal = scene.goals[static_cast<std::size_t>(g)];
  std::string name = "goals[" + std::to_string(g) + "]";
  if (!goal.name.empty()) name += " (\"" + goal.name + "\")";
  return name + " is in collision in each of its " + std::to_string(hypotheses) +
         " possible hypotheses: every pose of its region touches an obstacle or object there";
}

}  // namespace

std::optional<std::string> GoalBlockage::firstBlockedGoal() const {
  const Scene& scene = problem_.scene();
  if (scene.robot.kind == RobotKind::kMobileManipulator) return std::nullopt;
  const double rho = innerRadius(scene.robot.footprint);
  const HypothesisSpace& hyps = problem_.hypotheses();
  for (int g = 0; g < static_cast<int>(scene.goals.size()); ++g) {
    const Goal& goal = scene.goals[static_cast<std::size_t>(g)];
    const double radius = rho - regionSpread(goal);
    HypothesisSet tagged = problem_.goalMasks()[static_cast<std::size_t>(g)];
    tagged &= hyps.possible();
    if (radius <= 0.0 || tagged.empty()) continue;
    CollisionWorld disc(withDiscRobot(scene, radius), hyps);
    const Eigen::Vector2d c = regionCentre(goal);
    HypothesisSet free_there = disc.poseMask(c.x(), c.y(), 0.0);
    free_there &= tagged;
    if (free_there.empty()) return blockedMessage(scene, g, tagged.count());
  }
  return std::nullopt;
}

}  // namespace pto::core
