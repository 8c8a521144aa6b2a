#pragma once

// Conversion between the wire schema's scene (pto.v1.Scene, proto/pto/v1/scene.proto) and core's
// domain type: the one place that maps one onto the other. (Path trees: path_tree_conversion.h.)
//
// From the wire: absent optional fields and absent messages keep core's defaults, and enum
// zero values (..._UNSPECIFIED) map to core's defaults. Structurally impossible input (an enum
// number the schema does not know, a solid without a shape, a goal without a region) throws
// core::InvalidInputError naming the field by its JSON path. Everything else is validateScene's
// job; sceneFromProto does not call it.
//
// To the wire: every field is written, defaults included, so that the result does not depend on
// the reader's defaults. Only the active alternative of a oneof is written (a disk footprint's
// box size, a box's radius and the like are dropped).

#include "pto/core/world/scene.h"
#include "pto/v1/scene.pb.h"

namespace pto::io {

[[nodiscard]] core::Scene sceneFromProto(const pto::v1::Scene& proto);
[[nodiscard]] pto::v1::Scene sceneToProto(const core::Scene& scene);

}  // namespace pto::io
