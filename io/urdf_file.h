#pragma once

// The one file a scene file may name: an arm's URDF (robot.arm.urdf_file). Servers never read
// files named in requests, so readers of scene files (pto-plan, the CLI, tests) inline it first.

#include <string>

#include "pto/v1/scene.pb.h"

namespace pto::io {

/// Replaces a non-empty robot.arm.urdf_file of `scene`, read from the scene file at `scene_path`,
/// by the named file's contents in robot.arm.urdf. A relative name is relative to the scene
/// file's directory. Throws core::InvalidInputError with field "robot.arm.urdf_file" when the
/// file cannot be read (the message names both the name and the path looked for).
void inlineUrdfFile(const std::string& scene_path, pto::v1::Scene* scene);

}  // namespace pto::io
