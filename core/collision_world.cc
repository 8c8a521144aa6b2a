#include "pto/core/collision_world.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/broadphase/default_broadphase_callbacks.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include "pto/core/check.h"

namespace pto::core {
namespace {

using CollisionObject = fcl::CollisionObjectd;
using GeometryPtr = std::shared_ptr<fcl::CollisionGeometryd>;

// Distances below this count as contact: FCL's GJK distances are not exact near contact.
constexpr double kContactMargin = 1e-4;
// End-state clearances are measured up to this distance (metres): enough to skip the checks of
// any motion shorter than twice the cap.
constexpr double kClearanceCap = 3.0;

GeometryPtr makeGeometry(const Shape& shape) {
  switch (shape.type) {
    case ShapeType::kBox:
      return std::make_shared<fcl::Boxd>(shape.size.x(), shape.size.y(), shape.size.z());
    case ShapeType::kCylinder:
      return std::make_shared<fcl::Cylinderd>(shape.radius, shape.length);
    case ShapeType::kSphere:
      return std::make_shared<fcl::Sphered>(shape.radius);
  }
  return nullptr;
}

GeometryPtr makeRobotGeometry(const Footprint& f) {
  if (f.type == FootprintType::kDisk) return std::make_shared<fcl::Cylinderd>(f.radius, f.height);
  return std::make_shared<fcl::Boxd>(f.size.x(), f.size.y(), f.height);
}

double robotBoundingRadius(const Footprint& f) {
  const double half_h = 0.5 * f.height;
  if (f.type == FootprintType::kDisk) return std::hypot(f.radius, half_h);
  return std::hypot(0.5 * f.size.norm(), half_h);
}

fcl::Transform3d robotTransform(const Footprint& f, double x, double y, double yaw) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  const double c = std::cos(yaw), s = std::sin(yaw);
  t.translation() = Eigen::Vector3d(x + c * f.offset.x() - s * f.offset.y(),
                                    y + s * f.offset.x() + c * f.offset.y(), 0.5 * f.height);
  t.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return t;
}

std::unique_ptr<CollisionObject> makeObject(const Solid& solid) {
  auto obj = std::make_unique<CollisionObject>(makeGeometry(solid.shape), solid.pose.isometry());
  obj->computeAABB();
  return obj;
}

}  // namespace

struct CollisionWorld::Impl {
  /// One solid of an uncertain object's state.
  struct StateSolid {
    std::unique_ptr<CollisionObject> object;
    Eigen::Vector3d centre;
    double radius;
    HypothesisSet hypotheses;  ///< where the object is in this state
  };

  Footprint footprint;
  int hypothesis_count = 0;
  std::unique_ptr<CollisionObject> robot;
  double robot_radius = 0.0;
  std::vector<std::unique_ptr<CollisionObject>> static_objects;
  fcl::DynamicAABBTreeCollisionManagerd static_manager;
  std::vector<StateSolid> state_solids;
  std::vector<int> active;  // scratch: indices of state solids still relevant in a motion check

  void place(double x, double y, double yaw) {
    robot->setTransform(robotTransform(footprint, x, y, yaw));
    robot->computeAABB();
  }

  bool staticCollision() {
    if (static_objects.empty()) return false;
    fcl::DefaultCollisionData<double> data;
    static_manager.collide(robot.get(), &data, fcl::DefaultCollisionFunction<double>);
    return data.result.isCollision();
  }

  /// min(cap, distance to the static world): solids whose bounding boxes are farther than the
  /// cap are pruned by the broad phase without a narrow-phase query.
  double staticDistance(double cap) {
    if (static_objects.empty()) return std::numeric_limits<double>::infinity();
    fcl::DefaultDistanceData<double> data;
    data.request.gjk_solver_type = fcl::GST_INDEP;
    data.result.min_distance = cap;
    static_manager.distance(robot.get(), &data, fcl::DefaultDistanceFunction<double>);
    return data.result.min_distance;
  }

  bool collidesWith(const CollisionObject& obj) {
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    return fcl::collide(robot.get(), &obj, request, result) > 0;
  }

  double distanceTo(const CollisionObject& obj) {
    fcl::DistanceRequestd request;
    request.gjk_solver_type = fcl::GST_INDEP;
    fcl::DistanceResultd result;
    return fcl::distance(robot.get(), &obj, request, result);
  }

  /// Cheap lower bound on the distance from the robot to a state solid.
  double lowerBound(const StateSolid& s) const {
    return (robot->getTranslation() - s.centre).norm() - robot_radius - s.radius;
  }
};

CollisionWorld::CollisionWorld(const Scene& scene, const HypothesisSpace& hypotheses)
    : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.footprint = scene.robot.footprint;
  m.hypothesis_count = hypotheses.size();
  m.robot = std::make_unique<CollisionObject>(makeRobotGeometry(m.footprint));
  m.robot_radius = robotBoundingRadius(m.footprint);
  for (const auto& solid : scene.obstacles) {
    m.static_objects.push_back(makeObject(solid));
    m.static_manager.registerObject(m.static_objects.back().get());
  }
  m.static_manager.setup();
  for (int o = 0; o < static_cast<int>(scene.objects.size()); ++o) {
    const auto& obj = scene.objects[o];
    for (int s = 0; s < static_cast<int>(obj.states.size()); ++s) {
      for (const auto& solid : obj.states[s].solids) {
        Impl::StateSolid ss;
        ss.object = makeObject(solid);
        ss.centre = solid.pose.position;
        ss.radius = boundingRadius(solid.shape);
        ss.hypotheses = hypotheses.stateMask(o, s);
        m.state_solids.push_back(std::move(ss));
      }
    }
  }
}

CollisionWorld::~CollisionWorld() {
  if (scratch_ != nullptr) scratch_space_->freeState(scratch_);
}

HypothesisSet CollisionWorld::poseMask(double x, double y, double yaw) {
  auto& m = *impl_;
  ++stats_.pose_checks;
  m.place(x, y, yaw);
  HypothesisSet mask(m.hypothesis_count);
  if (m.staticCollision()) return mask;
  mask = HypothesisSet(m.hypothesis_count, true);
  for (const auto& s : m.state_solids) {
    if (m.lowerBound(s) > 0.0) continue;
    if (m.collidesWith(*s.object)) mask.subtract(s.hypotheses);
  }
  return mask;
}

CollisionWorld::Clearance CollisionWorld::poseClearance(double x, double y, double yaw) {
  auto& m = *impl_;
  m.place(x, y, yaw);
  Clearance c;
  ++stats_.distance_queries;
  c.static_distance = static_cast<float>(std::max(0.0, m.staticDistance(kClearanceCap)));
  c.solids.resize(m.state_solids.size());
  for (std::size_t i = 0; i < m.state_solids.size(); ++i) {
    double d = m.lowerBound(m.state_solids[i]);
    if (d < 1.0) {  // far solids keep the cheap bound
      ++stats_.distance_queries;
      d = m.distanceTo(*m.state_solids[i].object);
    }
    c.solids[i] = static_cast<float>(std::max(0.0, d));
  }
  return c;
}

HypothesisSet CollisionWorld::motionMask(const ConfigurationSpace& space,
                                         ConfigurationSpace::Motion& motion, double sweep,
                                         const HypothesisSet& endpoints, double resolution,
                                         const Clearance* from, const Clearance* to) {
  auto& m = *impl_;
  ++stats_.motion_checks;
  HypothesisSet mask = endpoints;
  if (mask.empty() || sweep <= 0.0) return mask;
  // A geometry is out of reach when every state of the motion is closer to one of its ends
  // than that end's clearance: sweep < clearance(from) + clearance(to). (float: keep a margin.)
  const double reach = sweep * (1.0 + 1e-6) + 2.0 * kContactMargin;
  const bool have_clearance = from != nullptr && to != nullptr;
  const bool check_static =
      !have_clearance || static_cast<double>(from->static_distance) + to->static_distance <= reach;
  m.active.clear();
  for (int i = 0; i < static_cast<int>(m.state_solids.size()); ++i) {
    if (!m.state_solids[i].hypotheses.intersects(mask)) continue;
    if (have_clearance &&
        static_cast<double>(from->solids[i]) + to->solids[i] > reach) {
      continue;
    }
    m.active.push_back(i);
  }
  if (!check_static && m.active.empty()) {
    ++stats_.motions_skipped;
    return mask;
  }
  if (scratch_space_ != space.space()) {
    if (scratch_ != nullptr) scratch_space_->freeState(scratch_);
    scratch_space_ = space.space();
    scratch_ = scratch_space_->allocState();
  }
  ConfigurationSpace::State* state = scratch_;
  double t = 0.0;
  while (true) {
    motion.at(t, state);
    double x, y, yaw;
    space.pose2(state, x, y, yaw);
    m.place(x, y, yaw);
    ++stats_.motion_states;
    double clearance = std::numeric_limits<double>::infinity();
    if (check_static) {
      ++stats_.distance_queries;
      // Clearance beyond the rest of the sweep is never needed.
      clearance = m.staticDistance((1.0 - t) * sweep + resolution);
      if (clearance <= kContactMargin) {
        mask.clear();
        break;
      }
    }
    for (std::size_t k = 0; k < m.active.size();) {
      const auto& s = m.state_solids[m.active[k]];
      double d = m.lowerBound(s);
      if (d < clearance) {
        ++stats_.distance_queries;
        d = m.distanceTo(*s.object);
      }
      if (d <= kContactMargin) {
        mask.subtract(s.hypotheses);
        m.active[k] = m.active.back();
        m.active.pop_back();
        continue;
      }
      clearance = std::min(clearance, d);
      ++k;
    }
    if (mask.empty()) break;
    if (!check_static && m.active.empty()) break;
    // Drop solids that can no longer change the answer.
    for (std::size_t k = 0; k < m.active.size();) {
      if (!m.state_solids[m.active[k]].hypotheses.intersects(mask)) {
        m.active[k] = m.active.back();
        m.active.pop_back();
      } else {
        ++k;
      }
    }
    const double step = std::max(clearance - kContactMargin, resolution);
    t += step / sweep;
    if (t >= 1.0) break;  // the end state was checked as a vertex
  }
  return mask;
}

bool CollisionWorld::collides(const Robot& robot, const std::vector<Solid>& solids, double x,
                              double y, double yaw) {
  CollisionObject body(makeRobotGeometry(robot.footprint),
                       robotTransform(robot.footprint, x, y, yaw));
  for (const auto& solid : solids) {
    auto obj = makeObject(solid);
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    if (fcl::collide(&body, obj.get(), request, result) > 0) return true;
  }
  return false;
}

}  // namespace pto::core
