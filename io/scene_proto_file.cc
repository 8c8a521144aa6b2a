#include "pto/io/scene_proto_file.h"

#include <filesystem>
#include <optional>
#include <system_error>

#include "pto/core/base/errors.h"
#include "pto/io/json_message.h"
#include "pto/io/read_file.h"
#include "pto/io/sphere_file.h"
#include "pto/io/urdf_file.h"

namespace pto::io {

pto::v1::Scene parseSceneProtoJson(const std::string& json, const std::string& origin) {
  pto::v1::Scene proto;
  parseJsonMessage(json, origin, "scene", &proto);
  return proto;
}

pto::v1::Scene loadSceneProtoFile(const std::string& path) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) {
    throw core::InvalidInputError("path", "'" + path + "' is a directory, not a scene file");
  }
  const std::optional<std::string> text = readWholeFile(path);
  if (!text) throw core::InvalidInputError("path", "cannot read scene file '" + path + "'");
  pto::v1::Scene scene = parseSceneProtoJson(*text, path);
  inlineUrdfFile(path, &scene);
  inlineSphereFile(path, &scene);
  return scene;
}

}  // namespace pto::io
