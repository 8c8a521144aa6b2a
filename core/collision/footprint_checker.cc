#include "pto/core/collision/footprint_checker.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "pto/core/base/check.h"

namespace pto::core {
namespace {

// A step is this fraction of the room it was decided on.
constexpr double kStepShrink = 1.0 - 1e-9;
// Rounding of the float clearances (values below kClearanceCap), metres.
constexpr double kFloatSlack = 1e-6;

/// Distance from (px, py) to the rectangle centred at (cx, cy) with x axis (ux, uy) and half
/// sizes (hx, hy) (0 inside).
double pointToRectangle(double px, double py, double cx, double cy, double ux, double uy,
                        double hx, double hy) {
  const double dx = px - cx, dy = py - cy;
  const double qx = dx * ux + dy * uy;
  const double qy = -dx * uy + dy * ux;
  return std::hypot(std::max(std::fabs(qx) - hx, 0.0), std::max(std::fabs(qy) - hy, 0.0));
}

}  // namespace

FootprintChecker::Plan FootprintChecker::planOf(const Solid& solid) {
  Plan p;
  const Shape& shape = solid.shape;
  const Eigen::Vector3d c = solid.pose.position;
  p.cx = c.x();
  p.cy = c.y();
  p.cz = c.z();
  const bool upright = solid.pose.roll == 0.0 && solid.pose.pitch == 0.0;
  if (shape.type == ShapeType::kSphere) {
    p.sphere = true;
    p.radius = shape.radius;
    p.z_lo = c.z() - shape.radius;
    p.z_hi = c.z() + shape.radius;
  } else if (upright && shape.type == ShapeType::kCylinder) {
    p.radius = shape.radius;
    p.z_lo = c.z() - 0.5 * shape.length;
    p.z_hi = c.z() + 0.5 * shape.length;
  } else if (upright) {  // a box turned about the vertical only
    p.rectangle = true;
    p.ux = std::cos(solid.pose.yaw);
    p.uy = std::sin(solid.pose.yaw);
    p.hx = 0.5 * shape.size.x();
    p.hy = 0.5 * shape.size.y();
    p.z_lo = c.z() - 0.5 * shape.size.z();
    p.z_hi = c.z() + 0.5 * shape.size.z();
  } else {
    // Tilted: its axis-aligned bounding box contains it (a lower bound on the distance).
    const Eigen::Vector3d e =
        solid.pose.isometry().linear().cwiseAbs() * halfExtents(shape);
    p.rectangle = true;
    p.hx = e.x();
    p.hy = e.y();
    p.z_lo = c.z() - e.z();
    p.z_hi = c.z() + e.z();
  }
  p.bound = p.rectangle ? std::hypot(p.hx, p.hy) : p.radius;
  return p;
}

FootprintChecker::FootprintChecker(const Scene& scene, const HypothesisSpace& hypotheses)
    : footprint_(scene.robot.footprint),
      margin_(scene.planner.safety_margin),
      hypothesis_count_(hypotheses.size()) {
  PTO_DEMAND(scene.robot.kind != RobotKind::kMobileManipulator);
  for (const auto& solid : scene.obstacles) statics_.push_back({planOf(solid), {}});
  for (int o = 0; o < static_cast<int>(scene.objects.size()); ++o) {
    const auto& obj = scene.objects[o];
    for (int st = 0; st < static_cast<int>(obj.states.size()); ++st) {
      for (const auto& solid : obj.states[st].solids) {
        states_.push_back({planOf(solid), hypotheses.stateMask(o, st)});
      }
    }
  }
  robot_.rectangle = footprint_.type == FootprintType::kBox;
  robot_.hx = robot_.rectangle ? 0.5 * footprint_.size.x() : 0.0;
  robot_.hy = robot_.rectangle ? 0.5 * footprint_.size.y() : 0.0;
  robot_.radius = robot_.rectangle ? 0.0 : footprint_.radius;
  robot_.z_lo = 0.0;
  robot_.z_hi = footprint_.height;
  robot_.bound = robot_.rectangle ? std::hypot(robot_.hx, robot_.hy) : robot_.radius;
}

FootprintChecker::~FootprintChecker() = default;

void FootprintChecker::placePose(double x, double y, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  robot_.cx = x + c * footprint_.offset.x() - s * footprint_.offset.y();
  robot_.cy = y + s * footprint_.offset.x() + c * footprint_.offset.y();
  robot_.ux = c;
  robot_.uy = s;
}

void FootprintChecker::place(const ConfigurationSpace& space, const ConfigurationSpace::State* s) {
  double x, y, yaw;
  space.pose2(s, x, y, yaw);
  placePose(x, y, yaw);
}

double FootprintChecker::planDistance(const Plan& t) const {
  const Plan& r = robot_;
  const double t_radius = t.sphere ? 0.0 : t.radius;  // a sphere's plan: its centre
  if (!r.rectangle && !t.rectangle) {
    return std::max(0.0, std::hypot(t.cx - r.cx, t.cy - r.cy) - r.radius - t_radius);
  }
  if (!t.rectangle) {
    return std::max(0.0, pointToRectangle(t.cx, t.cy, r.cx, r.cy, r.ux, r.uy, r.hx, r.hy) -
                             t_radius);
  }
  if (!r.rectangle) {
    return std::max(0.0, pointToRectangle(r.cx, r.cy, t.cx, t.cy, t.ux, t.uy, t.hx, t.hy) -
                             r.radius);
  }
  // Two rectangles: disjoint exactly when one of their four edge normals separates them.
  const double dx = t.cx - r.cx, dy = t.cy - r.cy;
  const double axes[4][2] = {{r.ux, r.uy}, {-r.uy, r.ux}, {t.ux, t.uy}, {-t.uy, t.ux}};
  bool separated = false;
  for (const auto& n : axes) {
    auto extent = [&n](const Plan& p) {
      return p.hx * std::fabs(p.ux * n[0] + p.uy * n[1]) +
             p.hy * std::fabs(-p.uy * n[0] + p.ux * n[1]);
    };
    if (std::fabs(dx * n[0] + dy * n[1]) > extent(r) + extent(t)) {
      separated = true;
      break;
    }
  }
  if (!separated) return 0.0;
  // Disjoint convex polygons: a nearest pair of points has a corner of one of them.
  double best = std::numeric_limits<double>::infinity();
  for (const auto& [a, b] : {std::pair<const Plan*, const Plan*>{&r, &t}, {&t, &r}}) {
    for (const double sx : {-1.0, 1.0}) {
      for (const double sy : {-1.0, 1.0}) {
        const double px = a->cx + sx * a->hx * a->ux - sy * a->hy * a->uy;
        const double py = a->cy + sx * a->hx * a->uy + sy * a->hy * a->ux;
        best = std::min(best, pointToRectangle(px, py, b->cx, b->cy, b->ux, b->uy, b->hx, b->hy));
      }
    }
  }
  return best;
}

double FootprintChecker::distanceTo(const Plan& t, double best) const {
  // The floor-plan distance of the bounding circles is a lower bound on the distance.
  if (std::hypot(t.cx - robot_.cx, t.cy - robot_.cy) - robot_.bound - t.bound >= best) {
    return best;
  }
  const double plan = planDistance(t);
  double d;
  if (t.sphere) {
    const double dz = std::max({0.0, t.cz - robot_.z_hi, robot_.z_lo - t.cz});
    d = std::max(0.0, std::hypot(plan, dz) - t.radius);
  } else {
    const double dz = std::max({0.0, t.z_lo - robot_.z_hi, robot_.z_lo - t.z_hi});
    d = std::hypot(plan, dz);
  }
  return std::min(best, d);
}

double FootprintChecker::staticDistance(double cap) const {
  double best = cap;
  for (const auto& s : statics_) {
    best = distanceTo(s.plan, best);
    if (best <= 0.0) break;
  }
  return best;
}

double FootprintChecker::distance(double x, double y, double yaw, int solid) {
  placePose(x, y, yaw);
  const int n = static_cast<int>(statics_.size());
  const Plan& p = solid < n ? statics_[solid].plan : states_[solid - n].plan;
  return distanceTo(p, std::numeric_limits<double>::infinity());
}

HypothesisSet FootprintChecker::stateMask(const ConfigurationSpace& space,
                                          const ConfigurationSpace::State* s) {
  place(space, s);
  ++stats_.pose_checks;
  const double keep = margin_ + kStateSlack;
  HypothesisSet mask(hypothesis_count_);
  if (staticDistance(2.0 * keep) <= keep) return mask;
  mask = HypothesisSet(hypothesis_count_, true);
  for (const auto& t : states_) {
    if (distanceTo(t.plan, 2.0 * keep) <= keep) mask.subtract(t.hypotheses);
  }
  return mask;
}

CollisionChecker::Clearance FootprintChecker::stateClearance(const ConfigurationSpace& space,
                                                             const ConfigurationSpace::State* s) {
  place(space, s);
  ++stats_.distance_queries;
  Clearance c;
  c.static_distance = static_cast<float>(staticDistance(kClearanceCap));
  c.solids.resize(states_.size());
  for (std::size_t k = 0; k < states_.size(); ++k) {
    c.solids[k] = static_cast<float>(distanceTo(states_[k].plan, kClearanceCap));
  }
  return c;
}

double FootprintChecker::reach(const ConfigurationSpace& space, double sweep) const {
  // States look at geometry within kClearanceCap (and 2 keep for the mask); a motion's steps
  // within the rest of the sweep plus the margin, kKeep and kMinStep; the clearances' float
  // rounding on top.
  const double keep = margin_ + kKeep;
  return space.footprintRadius() +
         std::max({kClearanceCap, 2.0 * (margin_ + kStateSlack), sweep + keep + kMinStep}) +
         2.0 * keep + kFloatSlack;
}

HypothesisSet FootprintChecker::motionMask(const ConfigurationSpace& space,
                                           ConfigurationSpace::Motion& motion, double sweep,
                                           const HypothesisSet& endpoints, double /*resolution*/,
                                           const Clearance* from, const Clearance* to) {
  ++stats_.motion_checks;
  HypothesisSet mask = endpoints;
  if (mask.empty() || sweep <= 0.0) return mask;
  const double reach = sweep * (1.0 + 1e-6) + 2.0 * (margin_ + kKeep) + kFloatSlack;
  const bool check_static = motionReach(
      from, to, reach, mask, static_cast<int>(states_.size()),
      [this](int k) -> const HypothesisSet& { return states_[k].hypotheses; }, active_);
  if (!check_static && active_.empty()) {
    ++stats_.motions_skipped;
    return mask;
  }
  ConfigurationSpace::State* const state = scratch_.of(space);
  // Clearance stepping: each step is at most the room (distance - margin - kKeep) to every
  // geometry that matters at the state it was decided on, along the sweep bound.
  for (double t = 0.0; t < 1.0;) {
    motion.at(t, state);
    place(space, state);
    ++stats_.motion_states;
    ++stats_.distance_queries;
    const double rest = (1.0 - t) * sweep;
    double step = std::numeric_limits<double>::infinity();
    if (check_static) {
      step = staticDistance(rest + margin_ + kKeep + kMinStep) - margin_ - kKeep;
      if (step < kMinStep) return HypothesisSet(hypothesis_count_);
    }
    for (std::size_t i = 0; i < active_.size();) {
      const Target& s = states_[active_[i]];
      const double cap = std::min(step, rest + kMinStep) + margin_ + kKeep;
      const double room = distanceTo(s.plan, cap) - margin_ - kKeep;
      if (room < kMinStep || !s.hypotheses.intersects(mask)) {
        if (room < kMinStep) mask.subtract(s.hypotheses);
        active_[i] = active_.back();
        active_.pop_back();
        continue;
      }
      step = std::min(step, room);
      ++i;
    }
    if (mask.empty() || (!check_static && active_.empty())) break;
    t += kStepShrink * step / sweep;
  }
  return mask;
}

}  // namespace pto::core
