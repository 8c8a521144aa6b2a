#include "pto/core/sensing/ray_caster.h"

#include <algorithm>
#include <cmath>

namespace pto::core {
namespace {

constexpr double kEndMargin = 1e-6;  // metres kept free at both ends of a segment

// Clips [t0, t1] to the slab lo <= a + t d <= hi; false when empty.
bool clipSlab(double a, double d, double lo, double hi, double& t0, double& t1) {
  if (std::fabs(d) < 1e-15) return a >= lo && a <= hi;
  double ta = (lo - a) / d, tb = (hi - a) / d;
  if (ta > tb) std::swap(ta, tb);
  t0 = std::max(t0, ta);
  t1 = std::min(t1, tb);
  return t0 <= t1;
}

}  // namespace

RayCaster::RayCaster(const std::vector<Solid>& solids) {
  for (const auto& s : solids) add(s);
}

int RayCaster::add(const Solid& solid) {
  Entry e;
  e.shape = solid.shape;
  const Eigen::Isometry3d pose = solid.pose.isometry();
  e.world_to_local = pose.inverse();
  e.centre = pose.translation();
  e.radius = boundingRadius(solid.shape);
  solids_.push_back(e);
  return size() - 1;
}

bool RayCaster::segmentHitsShape(const Shape& shape, const Eigen::Vector3d& a,
                                 const Eigen::Vector3d& b, double t0, double t1) {
  const Eigen::Vector3d d = b - a;
  switch (shape.type) {
    case ShapeType::kBox: {
      const Eigen::Vector3d h = 0.5 * shape.size;
      for (int i = 0; i < 3; ++i) {
        if (!clipSlab(a[i], d[i], -h[i], h[i], t0, t1)) return false;
      }
      return true;
    }
    case ShapeType::kCylinder: {
      const double hz = 0.5 * shape.length;
      if (!clipSlab(a.z(), d.z(), -hz, hz, t0, t1)) return false;
      // Within [t0, t1], is x^2 + y^2 <= r^2 somewhere? The quadratic is convex in t.
      const double qa = d.x() * d.x() + d.y() * d.y();
      const double qb = 2.0 * (a.x() * d.x() + a.y() * d.y());
      const double qc = a.x() * a.x() + a.y() * a.y() - shape.radius * shape.radius;
      double tm = qa > 1e-15 ? std::clamp(-qb / (2.0 * qa), t0, t1) : t0;
      return qa * tm * tm + qb * tm + qc <= 0.0;
    }
    case ShapeType::kSphere: {
      const double qa = d.squaredNorm();
      const double qb = 2.0 * a.dot(d);
      const double qc = a.squaredNorm() - shape.radius * shape.radius;
      double tm = qa > 1e-15 ? std::clamp(-qb / (2.0 * qa), t0, t1) : t0;
      return qa * tm * tm + qb * tm + qc <= 0.0;
    }
  }
  return false;
}

bool RayCaster::blocks(int index, const Eigen::Vector3d& from, const Eigen::Vector3d& to) const {
  const Entry& e = solids_[index];
  const double length = (to - from).norm();
  if (length <= 2.0 * kEndMargin) return false;
  // Bounding-sphere reject: distance from the centre to the segment.
  const Eigen::Vector3d d = to - from;
  const double s = std::clamp((e.centre - from).dot(d) / d.squaredNorm(), 0.0, 1.0);
  if ((from + s * d - e.centre).norm() > e.radius) return false;
  const double margin = kEndMargin / length;
  return segmentHitsShape(e.shape, e.world_to_local * from, e.world_to_local * to, margin,
                          1.0 - margin);
}

bool RayCaster::anyBlocks(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const {
  for (int i = 0; i < size(); ++i) {
    if (blocks(i, from, to)) return true;
  }
  return false;
}

}  // namespace pto::core
