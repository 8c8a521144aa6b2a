#include "pto/core/planning/problem.h"

#include <cmath>

#include "pto/core/world/scene_validator.h"

namespace pto::core {
namespace {

const Scene& validated(Scene& scene, const StartKnowledge& knowledge) {
  if (knowledge.start) scene.start = *knowledge.start;
  validateScene(scene);
  return scene;
}

// Is yaw inside the interval from lo to hi, going counter-clockwise (wrapping)?
bool yawInInterval(double yaw, double lo, double hi) {
  const double width = std::fmod(std::fmod(hi - lo, 2.0 * M_PI) + 2.0 * M_PI, 2.0 * M_PI);
  if (hi - lo >= 2.0 * M_PI) return true;
  const double off = std::fmod(std::fmod(yaw - lo, 2.0 * M_PI) + 2.0 * M_PI, 2.0 * M_PI);
  return off <= width + 1e-12;
}

}  // namespace

Problem::Problem(Scene scene, StartKnowledge knowledge)
    : scene_(std::move(scene)),
      knowledge_(std::move(knowledge)),
      hypotheses_(applyKnowledge(HypothesisSpace(validated(scene_, knowledge_)), knowledge_)) {
  for (int g = 0; g < static_cast<int>(scene_.goals.size()); ++g) {
    goal_masks_.push_back(hypotheses_.goalMask(scene_, g));
  }
  if (scene_.robot.kind == RobotKind::kMobileManipulator) {
    chain_ = KinematicChain::shared(scene_.robot.arm.urdf, "robot.arm.urdf");
  }
}

std::shared_ptr<const Problem> Problem::create(Scene scene, StartKnowledge knowledge) {
  return std::make_shared<const Problem>(std::move(scene), std::move(knowledge));
}

bool Problem::inGoal(int g, double x, double y, double yaw) const {
  const Goal& goal = scene_.goals[g];
  const bool has_yaw = configurationDimension(scene_.robot.kind) > 2;
  if (goal.type == GoalRegionType::kPose) {
    const auto& q = goal.configuration;
    if (std::hypot(x - q[0], y - q[1]) > goal.position_tolerance) return false;
    return !has_yaw || angleDistance(yaw, q[2]) <= goal.yaw_tolerance;
  }
  if (x < goal.box_min[0] || x > goal.box_max[0] || y < goal.box_min[1] || y > goal.box_max[1]) {
    return false;
  }
  return !has_yaw || yawInInterval(yaw, goal.box_min[2], goal.box_max[2]);
}

HypothesisSet Problem::goalMaskAt(double x, double y, double yaw) const {
  HypothesisSet mask(hypotheses_.size());
  for (int g = 0; g < static_cast<int>(goal_masks_.size()); ++g) {
    if (inGoal(g, x, y, yaw)) mask |= goal_masks_[g];
  }
  return mask;
}

}  // namespace pto::core
