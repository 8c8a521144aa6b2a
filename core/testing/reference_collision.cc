#include "pto/core/testing/reference_collision.h"

#include <algorithm>
#include <limits>

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include "pto/core/base/check.h"
#include "pto/core/collision/fcl_geometry.h"
#include "pto/core/robot/arm_model.h"
#include "pto/core/robot/self_collision.h"

namespace pto::core {
namespace {

using CollisionObject = fcl::CollisionObjectd;

}  // namespace

struct ReferenceCollision::Impl {
  /// One primitive of the robot: the footprint prism, or one shape of an arm's link.
  struct Part {
    std::unique_ptr<CollisionObject> object;  ///< placed in the world
    RobotPrimitive shape;
  };
  /// One solid of the world.
  struct Body {
    std::unique_ptr<CollisionObject> object;
    double radius = 0.0;  ///< bounding sphere about its origin
  };

  Footprint footprint;
  std::unique_ptr<ArmModel> arm;
  SelfCollision* self = nullptr;
  std::unique_ptr<SelfCollision> own_self;
  std::vector<Part> parts;
  std::vector<Body> bodies;
  /// clearanceAlong: per (part, body), part-major, a lower bound on their distance.
  std::vector<double> pair_bound;

  void place(const Configuration& q) {
    if (arm == nullptr) {
      auto& body = *parts[0].object;
      body.setTransform(footprintPose(footprint, q[0], q[1], q.size() > 2 ? q[2] : 0.0));
      body.computeAABB();
      return;
    }
    PTO_DEMAND(static_cast<int>(q.size()) == 3 + arm->chain().dof());
    arm->place(q.data());
    for (auto& part : parts) {
      part.object->setTransform(arm->linkPose(part.shape.link) * part.shape.origin);
      part.object->computeAABB();
    }
  }

  /// A lower bound on the distance between a part and a body: their bounding spheres'.
  static double sphereBound(const Part& part, const Body& body) {
    const double centres =
        (part.object->getTranslation() - body.object->getTranslation()).norm();
    return centres - part.shape.radius - body.radius;
  }
};

ReferenceCollision::ReferenceCollision(const Robot& robot,
                                       std::shared_ptr<const KinematicChain> chain,
                                       const std::vector<Solid>& solids, SelfCollision* self)
    : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.footprint = robot.footprint;
  if (robot.kind == RobotKind::kMobileManipulator) {
    PTO_DEMAND(chain != nullptr);
    if (self == nullptr) {
      m.own_self = std::make_unique<SelfCollision>(*chain);
      self = m.own_self.get();
    }
    m.self = self;
    m.arm = std::make_unique<ArmModel>(chain, robot);
  }
  for (auto& prim : robotPrimitives(robot.footprint, m.arm ? &m.arm->chain() : nullptr)) {
    m.parts.push_back({std::make_unique<CollisionObject>(prim.geometry), prim});
  }
  for (const auto& solid : solids) {
    Impl::Body body;
    body.object =
        std::make_unique<CollisionObject>(makeFclGeometry(solid.shape), solid.pose.isometry());
    body.object->computeAABB();
    body.radius = boundingRadius(solid.shape);
    m.bodies.push_back(std::move(body));
  }
}

ReferenceCollision::~ReferenceCollision() = default;

bool ReferenceCollision::collides(const Configuration& q) {
  auto& m = *impl_;
  m.place(q);
  if (m.self != nullptr && m.self->collides(m.arm->linkPoses())) return true;
  for (const auto& part : m.parts) {
    for (const auto& body : m.bodies) {
      fcl::CollisionRequestd request;
      fcl::CollisionResultd result;
      if (fcl::collide(part.object.get(), body.object.get(), request, result) > 0) return true;
    }
  }
  return false;
}

ReferenceCollision::Clearance ReferenceCollision::clearance(const Configuration& q, double cap) {
  return clearanceAlong(q, cap, -1.0);
}

ReferenceCollision::Clearance ReferenceCollision::clearanceAlong(const Configuration& q,
                                                                 double cap, double moved) {
  auto& m = *impl_;
  m.place(q);
  Clearance c;
  c.self = m.self == nullptr ? std::numeric_limits<double>::infinity()
                             : 0.5 * m.self->distance(m.arm->linkPoses(), 2.0 * cap);
  c.world = cap;
  const std::size_t n = m.bodies.size();
  if (moved < 0.0 || m.pair_bound.size() != m.parts.size() * n) {
    m.pair_bound.assign(m.parts.size() * n, 0.0);
  } else {
    for (double& b : m.pair_bound) b -= moved;
  }
  for (std::size_t p = 0; p < m.parts.size(); ++p) {
    const auto& part = m.parts[p];
    for (std::size_t k = 0; k < n; ++k) {
      const auto& body = m.bodies[k];
      double& bound = m.pair_bound[p * n + k];
      bound = std::max(bound, Impl::sphereBound(part, body));
      if (bound >= c.world) continue;
      fcl::DistanceRequestd request;  // libccd GJK: not the planner's solver
      fcl::DistanceResultd result;
      bound = fcl::distance(part.object.get(), body.object.get(), request, result);
      c.world = std::min(c.world, bound);
      if (c.world <= 0.0) return c;  // the pairs not looked at keep valid bounds
    }
  }
  return c;
}

bool ReferenceCollision::collides(const Robot& robot, const std::vector<Solid>& solids, double x,
                                  double y, double yaw) {
  ReferenceCollision world(robot, nullptr, solids);
  return world.collides(Configuration{x, y, yaw});
}

bool ReferenceCollision::collides(const Robot& robot,
                                  const std::shared_ptr<const KinematicChain>& chain,
                                  const std::vector<Solid>& solids, const Configuration& q,
                                  SelfCollision* self) {
  ReferenceCollision world(robot, chain, solids, self);
  return world.collides(q);
}

std::vector<Solid> hypothesisWorld(const Scene& scene, const HypothesisSpace& hypotheses, int h) {
  std::vector<Solid> world = scene.obstacles;
  for (int o = 0; o < hypotheses.objectCount(); ++o) {
    const auto& solids = scene.objects[o].states[hypotheses.stateOf(h, o)].solids;
    world.insert(world.end(), solids.begin(), solids.end());
  }
  return world;
}

}  // namespace pto::core
