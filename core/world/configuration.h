#pragma once

// A robot configuration: the coordinates of its configuration space, in the order the robot kind
// defines (x, y[, yaw][, joints...]; metres and radians). See docs/scene-format.md.

#include <vector>

namespace pto::core {

using Configuration = std::vector<double>;

}  // namespace pto::core
