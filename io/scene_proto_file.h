#pragma once

// Scene files at the wire level: the JSON mapping of pto.v1.Scene (proto/pto/v1/scene.proto) with
// its snake_case field names (docs/scene-format.md), read into the wire type without converting
// or validating it, for clients that send it on. Target pto::io_wire: depends on the generated
// messages and core's header-only errors, not on the engine (the pto CLI links it).
// Converted and validated: scene_file.h.

#include <string>

#include "pto/v1/scene.pb.h"

namespace pto::io {

/// Reads and parses the scene file at `path`. A file the scene names is read and inlined
/// (inlineUrdfFile). Throws core::InvalidInputError: with field "path" when the file cannot be
/// read, "robot.arm.urdf_file" when the file it names cannot be, otherwise as parseSceneProtoJson.
[[nodiscard]] pto::v1::Scene loadSceneProtoFile(const std::string& path);

/// Parses a scene from its JSON mapping (unknown fields are rejected). Reads no files: a
/// robot.arm.urdf_file is left as it is (and sceneFromProto rejects it). Throws
/// core::InvalidInputError naming the bad field by its JSON path, or with field "<json>" when the
/// text is not valid JSON for the schema and the parser names no field; the message then includes
/// `origin` (a file name, "request", ...).
[[nodiscard]] pto::v1::Scene parseSceneProtoJson(const std::string& json, const std::string& origin);

}  // namespace pto::io
