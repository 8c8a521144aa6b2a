#include "pto/server/scene_file.h"

#include <cctype>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>

#include <google/protobuf/util/json_util.h>

#include "pto/core/base/errors.h"
#include "pto/core/world/scene_validator.h"
#include "pto/server/scene_conversion.h"
#include "pto/v1/path_tree.pb.h"
#include "pto/v1/scene.pb.h"

namespace pto::server {
namespace {

using core::InvalidInputError;

// The field named when the JSON parser's message names none (a syntax error).
constexpr const char* kJsonField = "<json>";

// protobuf 3.21's JSON parser names the field it failed on in one of these forms:
//   "(robot.camera.width): invalid value 1.5 for type TYPE_INT32"
//   "(goals[0].pose) bogus: Cannot find field."      (unknown field bogus inside goals[0].pose)
//   "bogus: Cannot find field."                      (the same at the top level)
//   "robot: Proto field is not repeating, cannot start list."
//   "(goals[1].pose): invalid value Starting an object on a scalar field for type configuration"
// Syntax errors name none: kJsonField then.
std::string fieldOfParseError(const std::string& message) {
  static const std::string kScalarObject = "Starting an object on a scalar field for type ";
  const auto join = [](const std::string& parent, const std::string& name) {
    return parent.empty() ? name : parent + "." + name;
  };
  std::string parent;
  std::string rest = message;
  if (!rest.empty() && rest[0] == '(') {
    const std::size_t close = rest.find(')');
    if (close == std::string::npos) return kJsonField;
    parent = rest.substr(1, close - 1);
    rest.erase(0, close + 1);
  }
  if (rest.rfind(": ", 0) == 0) {
    const std::size_t scalar = rest.find(kScalarObject);
    if (scalar != std::string::npos) {
      return join(parent, rest.substr(scalar + kScalarObject.size()));
    }
    return parent.empty() ? kJsonField : parent;
  }
  if (!parent.empty()) {
    if (rest.rfind(' ', 0) != 0) return kJsonField;
    rest.erase(0, 1);
  }
  // "name: ..." where name is a field name.
  std::size_t n = 0;
  while (n < rest.size() && (std::isalnum(static_cast<unsigned char>(rest[n])) || rest[n] == '_')) {
    ++n;
  }
  if (n == 0 || n >= rest.size() || rest[n] != ':') return kJsonField;
  return join(parent, rest.substr(0, n));
}

std::string toJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  std::string out;
  const auto status = google::protobuf::util::MessageToJsonString(message, &out, options);
  // Printing a message we built fails only on a bug (e.g. a name that is not UTF-8).
  if (!status.ok()) {
    throw std::runtime_error("printing JSON failed: " + std::string(status.message()));
  }
  return out;
}

// The whole file at `path`, or nullopt when it cannot be opened or read.
std::optional<std::string> readFile(const std::filesystem::path& path) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return std::nullopt;
  return text.str();
}

// Replaces the files a scene file names (robot.arm.urdf_file) by their contents; relative paths
// are relative to the directory of the scene file at `scene_path`.
void resolveFileReferences(const std::string& scene_path, pto::v1::Scene* scene) {
  if (!scene->has_robot() || scene->robot().arm().urdf_file().empty()) return;
  pto::v1::Arm* arm = scene->mutable_robot()->mutable_arm();
  const std::filesystem::path named(arm->urdf_file());
  const std::filesystem::path file =
      named.is_absolute() ? named : std::filesystem::path(scene_path).parent_path() / named;
  std::optional<std::string> urdf = readFile(file);
  if (!urdf) {
    throw InvalidInputError("robot.arm.urdf_file",
                            scene_path + ": cannot read the URDF file '" + arm->urdf_file() +
                                "' (looked for '" + file.string() + "')");
  }
  arm->set_urdf(std::move(*urdf));
  arm->clear_urdf_file();
}

}  // namespace

pto::v1::Scene parseSceneProtoJson(const std::string& json, const std::string& origin) {
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  pto::v1::Scene proto;
  const auto status = google::protobuf::util::JsonStringToMessage(json, &proto, options);
  if (!status.ok()) {
    const std::string message(status.message());
    throw InvalidInputError(fieldOfParseError(message),
                            origin + ": not a valid scene: " + message);
  }
  return proto;
}

core::Scene parseSceneJson(const std::string& json, const std::string& origin) {
  core::Scene scene = sceneFromProto(parseSceneProtoJson(json, origin));
  core::validateScene(scene);
  return scene;
}

pto::v1::Scene loadSceneProtoFile(const std::string& path) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) {
    throw InvalidInputError("path", "'" + path + "' is a directory, not a scene file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidInputError("path", "cannot open scene file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InvalidInputError("path", "cannot read scene file '" + path + "'");
  pto::v1::Scene scene = parseSceneProtoJson(text.str(), path);
  resolveFileReferences(path, &scene);
  return scene;
}

core::Scene loadSceneFile(const std::string& path) {
  core::Scene scene = sceneFromProto(loadSceneProtoFile(path));
  core::validateScene(scene);
  return scene;
}

std::string sceneToJson(const core::Scene& scene) { return toJson(sceneToProto(scene)); }

std::string pathTreeToJson(const core::PathTree& tree) { return toJson(pathTreeToProto(tree)); }

}  // namespace pto::server
