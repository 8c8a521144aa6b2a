#include "pto/io/sphere_file.h"

#include <algorithm>
#include <optional>
#include <utility>
#include <vector>

#include <google/protobuf/struct.pb.h>

#include "pto/core/base/errors.h"
#include "pto/core/base/limits.h"
#include "pto/io/json_message.h"
#include "pto/io/read_file.h"

namespace pto::io {
namespace {

using google::protobuf::Value;

constexpr char kField[] = "robot.spheres.file";

/// The file's spheres of one link (`path`: where in the file, for messages).
void readLink(const Value& list, const std::string& path, const std::string& where,
              std::size_t& count, pto::v1::LinkSpheres* out) {
  auto bad = [&](const std::string& at, const std::string& what) {
    throw core::InvalidInputError(kField, where + ": " + at + ": " + what);
  };
  if (!list.has_list_value()) bad(path, "must be a list of {\"center\", \"radius\"} objects");
  for (int k = 0; k < list.list_value().values_size(); ++k) {
    const std::string item = path + "[" + std::to_string(k) + "]";
    if (++count > core::limits::kMaxRobotSpheres) {
      bad(item, "more than " + std::to_string(core::limits::kMaxRobotSpheres) + " spheres " +
                    core::limits::named("max_robot_spheres"));
    }
    const Value& v = list.list_value().values(k);
    if (!v.has_struct_value()) bad(item, "must be an object {\"center\", \"radius\"}");
    const auto& fields = v.struct_value().fields();
    for (const auto& [key, unused] : fields) {
      if (key != "center" && key != "radius") bad(item + "." + key, "unknown key");
    }
    const auto centre = fields.find("center");
    const auto radius = fields.find("radius");
    if (centre == fields.end() || !centre->second.has_list_value() ||
        centre->second.list_value().values_size() != 3) {
      bad(item + ".center", "must be a list of three numbers [x, y, z] (metres)");
    }
    if (radius == fields.end() || radius->second.kind_case() != Value::kNumberValue) {
      bad(item + ".radius", "must be a number (metres)");
    }
    double c[3];
    for (int i = 0; i < 3; ++i) {
      const Value& x = centre->second.list_value().values(i);
      if (x.kind_case() != Value::kNumberValue) bad(item + ".center", "must hold three numbers");
      c[i] = x.number_value();
    }
    pto::v1::CollisionSphere* s = out->add_spheres();
    s->mutable_centre()->set_x(c[0]);
    s->mutable_centre()->set_y(c[1]);
    s->mutable_centre()->set_z(c[2]);
    s->set_radius(radius->second.number_value());
  }
}

}  // namespace

void inlineSphereFile(const std::string& scene_path, pto::v1::Scene* scene) {
  if (!scene->has_robot() || scene->robot().spheres().file().empty()) return;
  pto::v1::RobotSpheres* spheres = scene->mutable_robot()->mutable_spheres();
  const std::filesystem::path file = namedBy(scene_path, spheres->file());
  const std::string where = scene_path + ": sphere file '" + spheres->file() + "'";
  const std::optional<std::string> text = readWholeFile(file);
  if (!text) {
    throw core::InvalidInputError(kField, where + ": cannot read it (looked for '" +
                                              file.string() + "')");
  }
  google::protobuf::Struct root;
  try {
    parseJsonMessage(*text, file.string(), "sphere file", &root);
  } catch (const core::InvalidInputError& e) {
    throw core::InvalidInputError(kField, e.what());
  }
  for (const auto& [key, unused] : root.fields()) {
    if (key != "collision_spheres") {
      throw core::InvalidInputError(kField, where + ": " + key +
                                                ": unknown key (expected collision_spheres)");
    }
  }
  const auto links = root.fields().find("collision_spheres");
  if (links == root.fields().end() || !links->second.has_struct_value()) {
    throw core::InvalidInputError(
        kField, where + ": collision_spheres: required, an object of per-link sphere lists");
  }
  // Links in name order, so that a file always gives the same scene.
  std::vector<std::pair<std::string, const Value*>> sorted;
  for (const auto& [link, list] : links->second.struct_value().fields()) {
    sorted.emplace_back(link, &list);
  }
  std::sort(sorted.begin(), sorted.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  spheres->clear_links();
  std::size_t count = 0;
  for (const auto& [link, list] : sorted) {
    pto::v1::LinkSpheres* out = spheres->add_links();
    out->set_link(link);
    readLink(*list, "collision_spheres." + link, where, count, out);
  }
  spheres->clear_file();
}

}  // namespace pto::io
