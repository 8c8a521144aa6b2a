#pragma once

// Conversion between the wire schema's path tree (pto.v1.PathTree, proto/pto/v1/path_tree.proto)
// and core's: every field is written, defaults included.

#include <string>

#include "pto/core/planning/path_tree.h"
#include "pto/v1/path_tree.pb.h"

namespace pto::io {

[[nodiscard]] pto::v1::PathTree pathTreeToProto(const core::PathTree& tree);
/// For round-trip tests and clients written in C++; throws InvalidInputError on a node kind that
/// is unspecified or unknown.
[[nodiscard]] core::PathTree pathTreeFromProto(const pto::v1::PathTree& proto);

/// The path tree's JSON mapping (pto.v1.PathTree), pretty-printed, with the proto's snake_case
/// field names and every field written, defaults included.
[[nodiscard]] std::string pathTreeToJson(const core::PathTree& tree);

}  // namespace pto::io
