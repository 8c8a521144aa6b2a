#include "pto/core/collision/collision_world.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/broadphase/default_broadphase_callbacks.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include "pto/core/robot/arm_model.h"
#include "pto/core/base/check.h"
#include "pto/core/collision/fcl_geometry.h"
#include "pto/core/robot/self_collision.h"

namespace pto::core {
namespace {

using CollisionObject = fcl::CollisionObjectd;
using GeometryPtr = std::shared_ptr<fcl::CollisionGeometryd>;

// FCL's GJK distances are not exact: a reported distance may exceed the true one by up to this
// much (metres).
constexpr double kContactMargin = 1e-4;
// Taken off every distance before it decides a step: FCL's error, and as much again kept clear,
// so that an independent checker with its own (smaller) error still proves the motion free.
constexpr double kStepAllowance = 2.0 * kContactMargin;
// The shortest step a motion check takes: where a geometry leaves less room than this (beyond
// the safety margin and kStepAllowance), the motion is not provably free of it and is rejected.
// It bounds a check at sweep / kMinStep states (10^4 per metre, only while grazing).
constexpr double kMinStep = 1e-4;
// Rounding of the float clearances (values below kClearanceCap), metres.
constexpr double kFloatSlack = 1e-6;
// End-state clearances are measured up to this distance (metres): enough to skip the checks of
// any motion shorter than twice the cap.
constexpr double kClearanceCap = 3.0;

GeometryPtr makeGeometry(const Shape& shape) { return makeFclGeometry(shape); }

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
  /// One collision shape of the robot: the footprint prism, or one shape of an arm's link.
  struct Part {
    std::unique_ptr<CollisionObject> object;  ///< placed in the world
    RobotPrimitive shape;
  };

  Footprint footprint;
  double margin = 0.0;  ///< PlannerOptions::safety_margin
  int hypothesis_count = 0;
  std::vector<Part> parts;
  std::unique_ptr<ArmModel> arm;            // mobile manipulators only
  std::unique_ptr<SelfCollision> self;      // mobile manipulators only
  std::vector<double> values;               // scratch: one configuration
  std::vector<std::unique_ptr<CollisionObject>> static_objects;
  fcl::DynamicAABBTreeCollisionManagerd static_manager;
  std::vector<StateSolid> state_solids;
  std::vector<int> active;  // scratch: indices of state solids still relevant in a motion check
  std::vector<double> part_lb;  // scratch: per part, a lower bound on its static distance
  std::vector<int> part_order;  // scratch: parts by that bound

  void place(double x, double y, double yaw) {
    PTO_ASSERT(arm == nullptr);
    auto& robot = *parts[0].object;
    robot.setTransform(footprintPose(footprint, x, y, yaw));
    robot.computeAABB();
  }

  /// Places the robot (footprint or every link shape) at a state.
  void placeState(const ConfigurationSpace& space, const ConfigurationSpace::State* s) {
    if (arm == nullptr) {
      double x, y, yaw;
      space.pose2(s, x, y, yaw);
      place(x, y, yaw);
      return;
    }
    values.resize(static_cast<std::size_t>(space.dimension()));
    space.values(s, values.data());
    arm->place(values.data());
    for (auto& part : parts) {
      part.object->setTransform(arm->linkPose(part.shape.link) * part.shape.origin);
      part.object->computeAABB();
    }
  }

  bool selfCollision() { return self != nullptr && self->collides(arm->linkPoses()); }
  /// Half the distance between the arm's checked link pairs (each point of a motion moves at
  /// most the sweep, so two links close in by at most twice it); infinite without an arm.
  double selfClearance(double cap) {
    if (self == nullptr) return std::numeric_limits<double>::infinity();
    return 0.5 * self->distance(arm->linkPoses(), 2.0 * cap);
  }

  bool staticCollision() {
    if (static_objects.empty()) return false;
    for (auto& part : parts) {
      fcl::DefaultCollisionData<double> data;
      static_manager.collide(part.object.get(), &data, fcl::DefaultCollisionFunction<double>);
      if (data.result.isCollision()) return true;
    }
    return false;
  }

  /// min(cap, distance to the static world): solids whose bounding boxes are farther than the
  /// cap are pruned by the broad phase without a narrow-phase query.
  double staticDistance(double cap) {
    if (static_objects.empty()) return std::numeric_limits<double>::infinity();
    double best = cap;
    for (auto& part : parts) {
      fcl::DefaultDistanceData<double> data;
      data.request.gjk_solver_type = fcl::GST_INDEP;
      data.result.min_distance = best;
      static_manager.distance(part.object.get(), &data, fcl::DefaultDistanceFunction<double>);
      best = std::min(best, data.result.min_distance);
      if (best <= 0.0) break;
    }
    return best;
  }

  /// staticDistance along a motion: each part keeps a lower bound on its distance (its last
  /// answer, less `moved`, the most any robot point has moved since), and only the parts whose
  /// bound is below the running minimum are asked again, nearest first. An arm's far links cost
  /// nothing while its hand passes a wall.
  double staticDistanceAlong(double cap, double moved) {
    if (static_objects.empty()) return std::numeric_limits<double>::infinity();
    if (parts.size() == 1) return staticDistance(cap);
    for (auto& lb : part_lb) lb = std::max(0.0, lb - moved);
    std::sort(part_order.begin(), part_order.end(),
              [this](int a, int b) { return part_lb[a] < part_lb[b]; });
    double best = cap;
    for (int p : part_order) {
      if (part_lb[p] >= best) break;  // sorted: no later part can be nearer
      fcl::DefaultDistanceData<double> data;
      data.request.gjk_solver_type = fcl::GST_INDEP;
      data.result.min_distance = best;
      static_manager.distance(parts[p].object.get(), &data, fcl::DefaultDistanceFunction<double>);
      // FCL answers min(best, the part's distance): a lower bound either way.
      part_lb[p] = data.result.min_distance;
      best = std::min(best, data.result.min_distance);
      if (best <= 0.0) break;
    }
    return best;
  }

  /// Starts a motion: every part's bound is unknown.
  void resetPartBounds() {
    part_lb.assign(parts.size(), 0.0);
    part_order.resize(parts.size());
    for (std::size_t i = 0; i < parts.size(); ++i) part_order[i] = static_cast<int>(i);
  }

  static double partBound(const Part& part, const StateSolid& s) {
    return (part.object->getTranslation() - s.centre).norm() - part.shape.radius - s.radius;
  }

  bool collidesWith(const StateSolid& s) {
    for (auto& part : parts) {
      if (parts.size() > 1 && partBound(part, s) > 0.0) continue;
      fcl::CollisionRequestd request;
      fcl::CollisionResultd result;
      if (fcl::collide(part.object.get(), s.object.get(), request, result) > 0) return true;
    }
    return false;
  }

  double distanceTo(const StateSolid& s) {
    double best = std::numeric_limits<double>::infinity();
    for (auto& part : parts) {
      if (parts.size() > 1 && partBound(part, s) >= best) continue;
      fcl::DistanceRequestd request;
      request.gjk_solver_type = fcl::GST_INDEP;
      fcl::DistanceResultd result;
      best = std::min(best, fcl::distance(part.object.get(), s.object.get(), request, result));
      if (best <= 0.0) break;
    }
    return best;
  }

  /// How far the robot may move from where it is placed keeping the margin from the static
  /// world (and, for an arm, half the distance between its links), FCL's error taken off.
  /// Measured up to a little more than `rest` (the rest of the motion's sweep); `moved`: how far
  /// any robot point has moved since the last call in this motion.
  double staticStep(double rest, double moved) {
    const double cap = rest + margin + kStepAllowance + kMinStep;
    double usable = staticDistanceAlong(cap, moved) - margin;
    if (usable - kStepAllowance >= kMinStep) usable = std::min(usable, selfClearance(cap));
    return usable - kStepAllowance;
  }

  /// Whether the placed robot comes closer than the margin to the static world (touches it,
  /// with no margin) or to a state solid.
  bool staticTouches() {
    if (margin <= 0.0) return staticCollision();
    return staticDistance(2.0 * margin) <= margin;
  }
  bool touches(const StateSolid& s) {
    if (lowerBound(s) > margin) return false;
    return margin <= 0.0 ? collidesWith(s) : distanceTo(s) <= margin;
  }

  /// The step that the active state solids leave (at most `step`), at the placed state: a solid
  /// that leaves less than kMinStep removes its hypotheses from `mask` and the solids that can
  /// no longer change it are dropped.
  double solidSteps(HypothesisSet& mask, double step, Stats& stats) {
    for (std::size_t k = 0; k < active.size();) {
      const auto& s = state_solids[active[k]];
      // The cheap bound decides when it already leaves the step as it is.
      double usable = lowerBound(s) - margin - kStepAllowance;
      if (usable < step) {
        ++stats.distance_queries;
        usable = distanceTo(s) - margin - kStepAllowance;
      }
      if (usable < kMinStep) {
        mask.subtract(s.hypotheses);
        active[k] = active.back();
        active.pop_back();
        continue;
      }
      step = std::min(step, usable);
      ++k;
    }
    // Drop solids that can no longer change the answer.
    for (std::size_t k = 0; k < active.size();) {
      if (!state_solids[active[k]].hypotheses.intersects(mask)) {
        active[k] = active.back();
        active.pop_back();
      } else {
        ++k;
      }
    }
    return step;
  }

  /// Cheap lower bound on the distance from the robot to a state solid.
  double lowerBound(const StateSolid& s) const {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& part : parts) best = std::min(best, partBound(part, s));
    return best;
  }
};

CollisionWorld::CollisionWorld(const Scene& scene, const HypothesisSpace& hypotheses,
                               std::shared_ptr<const KinematicChain> chain)
    : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.footprint = scene.robot.footprint;
  m.margin = scene.planner.safety_margin;
  m.hypothesis_count = hypotheses.size();
  if (scene.robot.kind == RobotKind::kMobileManipulator) {
    PTO_DEMAND(chain != nullptr);
    m.self = std::make_unique<SelfCollision>(*chain);
    m.arm = std::make_unique<ArmModel>(std::move(chain), scene.robot);
  }
  for (auto& prim : robotPrimitives(m.footprint, m.arm ? &m.arm->chain() : nullptr)) {
    m.parts.push_back({std::make_unique<CollisionObject>(prim.geometry), prim});
  }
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

CollisionWorld::~CollisionWorld() = default;

HypothesisSet CollisionWorld::maskHere() {
  auto& m = *impl_;
  ++stats_.pose_checks;
  HypothesisSet mask(m.hypothesis_count);
  if (m.staticTouches() || m.selfCollision()) return mask;
  mask = HypothesisSet(m.hypothesis_count, true);
  for (const auto& s : m.state_solids) {
    if (m.touches(s)) mask.subtract(s.hypotheses);
  }
  return mask;
}

CollisionWorld::Clearance CollisionWorld::clearanceHere() {
  auto& m = *impl_;
  Clearance c;
  ++stats_.distance_queries;
  c.static_distance = static_cast<float>(
      std::max(0.0, std::min(m.staticDistance(kClearanceCap), m.selfClearance(kClearanceCap))));
  c.solids.resize(m.state_solids.size());
  for (std::size_t i = 0; i < m.state_solids.size(); ++i) {
    double d = m.lowerBound(m.state_solids[i]);
    if (d < 1.0) {  // far solids keep the cheap bound
      ++stats_.distance_queries;
      d = m.distanceTo(m.state_solids[i]);
    }
    c.solids[i] = static_cast<float>(std::max(0.0, d));
  }
  return c;
}

HypothesisSet CollisionWorld::poseMask(double x, double y, double yaw) {
  impl_->place(x, y, yaw);
  return maskHere();
}

CollisionWorld::Clearance CollisionWorld::poseClearance(double x, double y, double yaw) {
  impl_->place(x, y, yaw);
  return clearanceHere();
}

HypothesisSet CollisionWorld::stateMask(const ConfigurationSpace& space,
                                        const ConfigurationSpace::State* s) {
  impl_->placeState(space, s);
  return maskHere();
}

double CollisionWorld::reach(const ConfigurationSpace& space, double sweep) const {
  // States look at geometry within kClearanceCap (and the margin), a motion's steps within
  // staticStep's cap: the rest of the sweep, the margin and the step allowances.
  const double margin = impl_->margin;
  return space.footprintRadius() +
         std::max(kClearanceCap, sweep + margin + kStepAllowance + kMinStep) + 2.0 * margin +
         kStepAllowance;
}

CollisionWorld::Clearance CollisionWorld::stateClearance(const ConfigurationSpace& space,
                                                         const ConfigurationSpace::State* s) {
  impl_->placeState(space, s);
  return clearanceHere();
}

HypothesisSet CollisionWorld::motionMask(const ConfigurationSpace& space,
                                         ConfigurationSpace::Motion& motion, double sweep,
                                         const HypothesisSet& endpoints, double /*resolution*/,
                                         const Clearance* from, const Clearance* to) {
  auto& m = *impl_;
  ++stats_.motion_checks;
  HypothesisSet mask = endpoints;
  if (mask.empty() || sweep <= 0.0) return mask;
  // A geometry is out of reach when every state of the motion keeps more than the margin and
  // the allowance from it: a state at fraction t is within t * sweep of `from` and (1 - t) *
  // sweep of `to`, so its distance is at least (clearance(from) + clearance(to) - sweep) / 2,
  // less FCL's error. (The clearances are floats: keep a little more.)
  const double reach =
      sweep * (1.0 + 1e-6) + 2.0 * (m.margin + kStepAllowance) + kFloatSlack;
  const bool check_static = motionReach(
      from, to, reach, mask, static_cast<int>(m.state_solids.size()),
      [&m](int k) -> const HypothesisSet& { return m.state_solids[k].hypotheses; }, m.active);
  if (!check_static && m.active.empty()) {
    ++stats_.motions_skipped;
    return mask;
  }
  // Clearance stepping: at each visited state, `step` is the distance the robot may still move
  // keeping the margin from every geometry that matters (its distance, less the margin and
  // FCL's error); the next state is that far along the sweep bound. A step is never longer than
  // the clearance it was decided on, so the balls around the visited states cover the whole
  // motion. Where a geometry leaves less than kMinStep, the motion is not provably free of it.
  ConfigurationSpace::State* state = scratch_.of(space);
  double t = 0.0;
  double t_before = 0.0;
  m.resetPartBounds();
  while (true) {
    motion.at(t, state);
    m.placeState(space, state);
    ++stats_.motion_states;
    double step = std::numeric_limits<double>::infinity();
    if (check_static) {
      ++stats_.distance_queries;
      step = m.staticStep((1.0 - t) * sweep, (t - t_before) * sweep);
      if (step < kMinStep) {
        mask.clear();
        break;
      }
    }
    step = m.solidSteps(mask, step, stats_);
    if (mask.empty()) break;
    if (!check_static && m.active.empty()) break;
    t_before = t;
    t += step / sweep;
    if (t >= 1.0) break;  // the end state was checked as a vertex
  }
  return mask;
}

}  // namespace pto::core
