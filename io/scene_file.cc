#include "pto/io/scene_file.h"

#include "pto/core/world/scene_validator.h"
#include "pto/io/json_message.h"
#include "pto/io/scene_conversion.h"
#include "pto/io/scene_proto_file.h"

namespace pto::io {

core::Scene parseSceneJson(const std::string& json, const std::string& origin) {
  core::Scene scene = sceneFromProto(parseSceneProtoJson(json, origin));
  core::validateScene(scene);
  return scene;
}

core::Scene loadSceneFile(const std::string& path) {
  core::Scene scene = sceneFromProto(loadSceneProtoFile(path));
  core::validateScene(scene);
  return scene;
}

std::string sceneToJson(const core::Scene& scene) { return messageToJson(sceneToProto(scene)); }

}  // namespace pto::io
