#include "pto/core/collision/collision_checker.h"

#include "pto/core/collision/collision_world.h"
#include "pto/core/collision/footprint_checker.h"
#include "pto/core/collision/sphere_checker.h"

namespace pto::core {

std::unique_ptr<CollisionChecker> makeCollisionChecker(const Scene& scene,
                                                       const HypothesisSpace& hypotheses,
                                                       std::shared_ptr<const KinematicChain> chain) {
  if (scene.planner.collision_checker == CollisionCheckerKind::kExact) {
    return std::make_unique<CollisionWorld>(scene, hypotheses, std::move(chain));
  }
  if (scene.planner.collision_checker == CollisionCheckerKind::kFootprint) {
    return std::make_unique<FootprintChecker>(scene, hypotheses);
  }
  return std::make_unique<SphereChecker>(scene, hypotheses, std::move(chain));
}

}  // namespace pto::core
