#pragma once

// Scenes built in C++ for core's tests (core cannot read scene files: that is the server's
// conversion layer).

#include <ostream>
#include <string>

#include "pto/core/world/hypothesis_set.h"
#include "pto/core/planning/path_tree.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// Lets GoogleTest print hypothesis sets as "{0,3,5}" in failure messages (found by ADL).
void PrintTo(const HypothesisSet& set, std::ostream* os);

}  // namespace pto::core

namespace pto::core::testing {

Solid box(double x, double y, double z, double sx, double sy, double sz, double yaw = 0.0);
/// A vertical cylinder centred at (x, y, z).
Solid cylinder(double x, double y, double z, double radius, double length);
Solid sphere(double x, double y, double z, double radius);

/// The shipped Panda-on-a-base URDF (scenes/robots/panda_mobile.urdf) as text.
std::string pandaUrdf();

/// The corridor of scenes/corridor.json: disk robot, one door in a wall at x = 4, an always open
/// gap at the wall's top end, camera facing +x with range 2. Optimal expected cost 8.558
/// (docs/scene-format.md).
Scene corridorScene();

/// A small SE(2) scene: a room with two doors and a goal behind them.
Scene twoDoorScene();

/// The safety-margin tests' scene: a disk (r = 0.2) beside a wall (x in [0, 1], y in [-1, 1]),
/// so the robot's centre at x = -0.25 leaves 5 cm; a door ("door", open or closed) 5 cm thick
/// across x = -1 (face at x = -0.975).
Scene wallAndDoorScene();

/// Empty square world [-5, 5]^2 with a disk robot and a camera facing +x; no objects.
Scene emptyScene(RobotKind kind);

/// For camera tests: emptyScene(kSE2) with the camera at height 0.4 on the robot's origin,
/// 60 degree square 224x224 image, range [0.1, 5], all combinations of the objects added.
Scene cameraScene();
/// Absent (state 0) or present (state 1: a 0.2 m cube at (x, y, z)); probe: the cube.
UncertainObject item(const std::string& id, double x, double y, double z = 0.4);
/// No geometry in either state ("absent", "present"), observed through a probe cube of side
/// `size` centred at `at`.
UncertainObject probeItem(const std::string& id, const Eigen::Vector3d& at, double size);
/// A range sensor `name` at height 0.4 on the robot's origin, range [min_range, max_range], the
/// ray-cast model's probe at each probe box's centre (probe_resolution 1).
Sensor rangeSensor(const std::string& name, double max_range, double min_range = 0.0);
/// A camera sensor `name`.
Sensor cameraSensor(const std::string& name, const Camera& camera);
/// A door across x = `x`, |y - y0| <= width / 2: open (state 0, nothing) or closed (state 1).
UncertainObject door(const std::string& id, double x, double y0, double width);

}  // namespace pto::core::testing
