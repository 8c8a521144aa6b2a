#pragma once

#include <vector>

#include <Eigen/Geometry>

#include "pto/core/world/scene.h"

namespace pto::core {

/// Segment queries against solids (boxes, cylinders, spheres), for the ray-cast camera (RayCastObservationModel).
/// Immutable after construction; thread safe.
class RayCaster {
 public:
  RayCaster() = default;
  explicit RayCaster(const std::vector<Solid>& solids);

  /// Adds a solid and returns its index.
  int add(const Solid& solid);
  [[nodiscard]] int size() const { return static_cast<int>(solids_.size()); }

  /// True when the open segment from `from` to `to` (end points excluded by a small margin)
  /// passes through solid `index`.
  [[nodiscard]] bool blocks(int index, const Eigen::Vector3d& from, const Eigen::Vector3d& to) const;
  /// True when any solid blocks the segment.
  [[nodiscard]] bool anyBlocks(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const;

  /// Does the segment a + t (b - a), t in [t0, t1], meet the shape (in its own frame)?
  [[nodiscard]] static bool segmentHitsShape(const Shape& shape, const Eigen::Vector3d& a,
                                             const Eigen::Vector3d& b, double t0, double t1);

 private:
  struct Entry {
    Shape shape;
    Eigen::Isometry3d world_to_local;
    Eigen::Vector3d centre;
    double radius;  // bounding sphere
  };
  std::vector<Entry> solids_;
};

}  // namespace pto::core
