#pragma once

// Field paths in the scene schema's JSON names, as InvalidInputError::field() reports them:
// "objects[1].states[0].solids[0].box.size". Header-only (target pto::core_base), so the client
// side can name fields the same way without linking core.

#include <cstddef>
#include <string>

namespace pto::core {

/// The member `name` of the message at `path`: ("robot", "camera") -> "robot.camera"; at the top
/// level ("", "robot") -> "robot".
[[nodiscard]] inline std::string fieldMember(const std::string& path, const std::string& name) {
  return path.empty() ? name : path + "." + name;
}

/// Element `i` of the repeated field at `path`: ("objects", 2) -> "objects[2]".
[[nodiscard]] inline std::string fieldItem(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

}  // namespace pto::core
