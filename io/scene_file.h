#pragma once

// Scene files, converted to core and validated: the JSON mapping of pto.v1.Scene
// (proto/pto/v1/scene.proto) with its snake_case field names. See docs/scene-format.md.
// (The wire type alone, for clients: scene_proto_file.h.)

#include <string>

#include "pto/core/world/scene.h"

namespace pto::io {

/// Reads, parses, converts and validates the scene file at `path`, reading the files it names as
/// loadSceneProtoFile does. Throws core::InvalidInputError: with field "path" when the file cannot
/// be read, "robot.arm.urdf_file" when a file it names cannot be, otherwise as parseSceneJson.
[[nodiscard]] core::Scene loadSceneFile(const std::string& path);

/// Parses a scene from its JSON mapping (unknown fields are rejected), converts it and validates
/// it (core::validateScene). Throws core::InvalidInputError naming the bad field by its JSON path,
/// or with field "<json>" when the text is not valid JSON for the schema and the parser names no
/// field; the message then includes `origin` (a file name, "request", ...).
[[nodiscard]] core::Scene parseSceneJson(const std::string& json, const std::string& origin);

/// The scene's JSON mapping, pretty-printed, with every field written.
[[nodiscard]] std::string sceneToJson(const core::Scene& scene);

}  // namespace pto::io
