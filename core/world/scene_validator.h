#pragma once

// Input validation of a scene as a user wrote it.

#include "pto/core/world/scene.h"

namespace pto::core {

/// Checks everything about `scene` that can be checked without generating its hypotheses: finite
/// numbers, positive sizes, bounds, camera parameters, unique names, references to objects,
/// states and explicit hypotheses, priors, start and goal dimensions, goal tags and planner
/// options, plus the size caps of limits.h. Throws InvalidInputError naming the first bad field
/// by its JSON path in the wire schema (proto/pto/v1/scene.proto), e.g. "robot.bounds.x_min" or
/// "objects[1].states[0].solids[2].box.size.x". Checks that need the generated hypothesis set
/// (an empty generated set, goal tags that match no generated hypothesis) are HypothesisSpace's.
void validateScene(const Scene& scene);

}  // namespace pto::core
