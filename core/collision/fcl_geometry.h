#pragma once

// FCL collision geometry of core's shapes. Internal to core's .cc files: FCL types never appear
// in core's public headers.

#include <memory>

#include <fcl/geometry/collision_geometry.h>

#include "pto/core/world/scene.h"

namespace pto::core {

/// The FCL primitive of a shape (box: full extents; cylinder along its z axis; sphere), centred
/// on the origin of the shape's frame.
[[nodiscard]] std::shared_ptr<fcl::CollisionGeometryd> makeFclGeometry(const Shape& shape);

}  // namespace pto::core
