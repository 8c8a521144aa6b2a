#include "pto/io/urdf_file.h"

#include <filesystem>
#include <optional>
#include <utility>

#include "pto/core/base/errors.h"
#include "pto/io/read_file.h"

namespace pto::io {

void inlineUrdfFile(const std::string& scene_path, pto::v1::Scene* scene) {
  if (!scene->has_robot() || scene->robot().arm().urdf_file().empty()) return;
  pto::v1::Arm* arm = scene->mutable_robot()->mutable_arm();
  const std::filesystem::path file = namedBy(scene_path, arm->urdf_file());
  std::optional<std::string> urdf = readWholeFile(file);
  if (!urdf) {
    throw core::InvalidInputError("robot.arm.urdf_file",
                                  scene_path + ": cannot read the URDF file '" + arm->urdf_file() +
                                      "' (looked for '" + file.string() + "')");
  }
  arm->set_urdf(std::move(*urdf));
  arm->clear_urdf_file();
}

}  // namespace pto::io
