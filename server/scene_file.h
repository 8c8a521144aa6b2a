#pragma once

// Scene files: the JSON mapping of pto.v1.Scene (proto/pto/v1/scene.proto) with its snake_case
// field names. See docs/scene-format.md.

#include <string>

#include "pto/core/planning/path_tree.h"
#include "pto/core/world/scene.h"
#include "pto/v1/scene.pb.h"

namespace pto::server {

/// Reads, parses, converts and validates the scene file at `path`, reading the files it names as
/// loadSceneProtoFile does. Throws core::InvalidInputError: with field "path" when the file cannot
/// be read, "robot.arm.urdf_file" when a file it names cannot be, otherwise as parseSceneJson.
[[nodiscard]] core::Scene loadSceneFile(const std::string& path);

/// Parses a scene from its JSON mapping (unknown fields are rejected), converts it and validates
/// it (core::validateScene). Throws core::InvalidInputError naming the bad field by its JSON path,
/// or with field "<json>" when the text is not valid JSON for the schema and the parser names no
/// field; the message then includes `origin` (a file name, "request", ...).
[[nodiscard]] core::Scene parseSceneJson(const std::string& json, const std::string& origin);

/// Reads and parses the scene file at `path` into the wire type, without converting or
/// validating it (for clients that send it on). A file the scene names is read and inlined: a
/// non-empty robot.arm.urdf_file (relative to the scene file's directory, or absolute) is replaced
/// by the file's contents in robot.arm.urdf. Throws core::InvalidInputError as loadSceneFile does
/// for unreadable files and text that does not parse.
[[nodiscard]] pto::v1::Scene loadSceneProtoFile(const std::string& path);
/// As parseSceneJson, without converting or validating. Reads no files: a robot.arm.urdf_file is
/// left as it is (and sceneFromProto rejects it).
[[nodiscard]] pto::v1::Scene parseSceneProtoJson(const std::string& json, const std::string& origin);

/// The scene's JSON mapping, pretty-printed, with every field written.
[[nodiscard]] std::string sceneToJson(const core::Scene& scene);

/// The path tree's JSON mapping (pto.v1.PathTree), pretty-printed, with the proto's snake_case
/// field names and every field written, defaults included.
[[nodiscard]] std::string pathTreeToJson(const core::PathTree& tree);

}  // namespace pto::server
