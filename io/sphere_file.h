#pragma once

// A robot's sphere file (robot.spheres.file): per link, lists of centre and radius, the layout of
// cuRobo's collision_spheres. Servers never read files named in requests, so readers of scene
// files (pto-plan, the CLI, tests) inline it first, as they do the URDF.

#include <string>

#include "pto/v1/scene.pb.h"

namespace pto::io {

/// Replaces a non-empty robot.spheres.file of `scene`, read from the scene file at `scene_path`
/// (a relative name is relative to its directory), by the file's spheres in robot.spheres.links
/// (links in name order). The file is JSON:
///   {"collision_spheres": {"<link>": [{"center": [x, y, z], "radius": r}, ...], ...}}
/// Throws core::InvalidInputError with field "robot.spheres.file" when the file cannot be read or
/// is not of that form (the message names the file and the key at fault), or holds more than
/// max_robot_spheres spheres. The values themselves are validated with the scene.
void inlineSphereFile(const std::string& scene_path, pto::v1::Scene* scene);

}  // namespace pto::io
