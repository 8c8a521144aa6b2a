#pragma once

// Helpers shared by the conversions between the wire schema and core (scene_conversion.cc,
// path_tree_conversion.cc): repeated proto fields to and from std::vector, and the error for an
// enum number the schema does not know. Internal to pto::io.

#include <string>
#include <vector>

#include "pto/core/base/errors.h"

namespace pto::io::internal {

template <typename Repeated>
[[nodiscard]] std::vector<double> doubles(const Repeated& values) {
  return std::vector<double>(values.begin(), values.end());
}

template <typename Repeated>
[[nodiscard]] std::vector<int> ints(const Repeated& values) {
  return std::vector<int>(values.begin(), values.end());
}

template <typename Repeated>
void setDoubles(const std::vector<double>& values, Repeated* out) {
  out->Clear();
  out->Add(values.begin(), values.end());
}

[[noreturn]] inline void unknownEnum(const std::string& field, int value) {
  throw core::InvalidInputError(field, "unknown enum value " + std::to_string(value));
}

}  // namespace pto::io::internal
