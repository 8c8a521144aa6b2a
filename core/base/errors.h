#pragma once

#include <stdexcept>
#include <string>

namespace pto::core {

/// Thrown when user input (a scene, planner options) is invalid. `field()` is the path of the
/// offending field in the scene schema's JSON names, e.g. "objects[1].states[0].solids[0].box.size".
class InvalidInputError : public std::invalid_argument {
 public:
  InvalidInputError(std::string field, const std::string& message)
      : std::invalid_argument(field + ": " + message), field_(std::move(field)) {}

  [[nodiscard]] const std::string& field() const { return field_; }

 private:
  std::string field_;
};

}  // namespace pto::core
