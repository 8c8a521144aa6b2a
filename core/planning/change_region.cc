#include "pto/core/planning/change_region.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pto::core {
namespace {

double wrap(double a) { return std::remainder(a, 2.0 * M_PI); }

}  // namespace

ChangeRegion::ChangeRegion(const std::vector<Solid>& changed, const Robot& robot,
                           double body_reach)
    : body_reach_(body_reach), arm_(robot.kind == RobotKind::kMobileManipulator) {
  for (const Solid& solid : changed) {
    const Eigen::Isometry3d pose = solid.pose.isometry();
    // The world box of the shape's box: |R| times the half extents around the centre.
    const Eigen::Vector3d half = pose.linear().cwiseAbs() * halfExtents(solid.shape);
    const Eigen::Vector3d c = pose.translation();
    boxes_.push_back({(c - half).head<2>(), (c + half).head<2>()});
  }
  for (const Sensor& sensor : robotSensors(robot)) {
    View v;
    const Eigen::Isometry3d mount = sensor.mount().isometry();
    v.mount = mount.translation().head<2>();
    v.mount_yaw = sensor.mount().yaw;
    if (sensor.type == SensorType::kRange) {
      v.range = sensor.range.max_range;
    } else {
      const Camera& c = sensor.camera;
      const double th = std::tan(0.5 * c.horizontal_fov_deg * M_PI / 180.0);
      const double tv = th * static_cast<double>(c.height) / static_cast<double>(std::max(1, c.width));
      v.range = c.far * std::sqrt(1.0 + th * th + tv * tv);
      // A level camera (optical axis horizontal, image up +z) on a base robot: its view's
      // horizontal projection is the wedge of its horizontal field of view.
      const bool level = std::abs(mount.linear()(2, 2) - 1.0) < 1e-12;
      if (!arm_ && level && c.horizontal_fov_deg < 180.0) {
        v.half_angle = 0.5 * c.horizontal_fov_deg * M_PI / 180.0;
      }
    }
    views_.push_back(v);
  }
}

double ChangeRegion::distance(double x, double y) const {
  double best = std::numeric_limits<double>::infinity();
  for (const Box& b : boxes_) {
    const double dx = std::max({b.lo.x() - x, 0.0, x - b.hi.x()});
    const double dy = std::max({b.lo.y() - y, 0.0, y - b.hi.y()});
    best = std::min(best, std::hypot(dx, dy));
  }
  return best;
}

bool ChangeRegion::boxInWedge(const Box& b, const Eigen::Vector2d& apex, double heading,
                              double half_angle) {
  if ((apex.array() >= b.lo.array()).all() && (apex.array() <= b.hi.array()).all()) return true;
  // Seen from outside, a box spans less than pi: the interval of its corners' bearings around
  // the bearing of its centre; it meets the wedge when that interval meets [-half, half].
  const Eigen::Vector2d centre = 0.5 * (b.lo + b.hi) - apex;
  const double mid = wrap(std::atan2(centre.y(), centre.x()) - heading);
  double lo = mid, hi = mid;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d corner((k & 1) ? b.hi.x() : b.lo.x(), (k & 2) ? b.hi.y() : b.lo.y());
    const Eigen::Vector2d d = corner - apex;
    const double a = mid + wrap(std::atan2(d.y(), d.x()) - heading - mid);
    lo = std::min(lo, a);
    hi = std::max(hi, a);
  }
  // The interval may sit a turn away from [-half, half].
  for (const double shift : {0.0, 2.0 * M_PI, -2.0 * M_PI}) {
    if (lo + shift <= half_angle && hi + shift >= -half_angle) return true;
  }
  return false;
}

bool ChangeRegion::mayEnterView(double x, double y, double yaw) const {
  const Eigen::Rotation2Dd turn(yaw);
  for (const View& v : views_) {
    const Eigen::Vector2d apex = Eigen::Vector2d(x, y) + turn * v.mount;
    // An arm's camera is anywhere the arm reaches; a base robot's where its mount puts it.
    const double slack = arm_ ? body_reach_ : 0.0;
    const Eigen::Vector2d from = arm_ ? Eigen::Vector2d(x, y) : apex;
    for (const Box& b : boxes_) {
      const double dx = std::max({b.lo.x() - from.x(), 0.0, from.x() - b.hi.x()});
      const double dy = std::max({b.lo.y() - from.y(), 0.0, from.y() - b.hi.y()});
      if (std::hypot(dx, dy) > v.range + slack) continue;
      if (v.half_angle < 0.0 || boxInWedge(b, apex, yaw + v.mount_yaw, v.half_angle)) return true;
    }
  }
  return false;
}

}  // namespace pto::core
