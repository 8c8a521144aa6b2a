#include "pto/server/scene_diff.h"

#include <map>
#include <string>

#include <google/protobuf/util/message_differencer.h>

#include "pto/io/scene_conversion.h"

namespace pto::server {
namespace {

using google::protobuf::util::MessageDifferencer;

bool sameObjectsAndStates(const pto::v1::Scene& a, const pto::v1::Scene& b) {
  if (a.objects_size() != b.objects_size()) return false;
  for (int o = 0; o < a.objects_size(); ++o) {
    const auto& oa = a.objects(o);
    const auto& ob = b.objects(o);
    if (oa.id() != ob.id() || oa.states_size() != ob.states_size()) return false;
    for (int s = 0; s < oa.states_size(); ++s) {
      if (oa.states(s).name() != ob.states(s).name()) return false;
    }
  }
  return true;
}

/// The obstacles of `from` with no equal obstacle in `other` (equal: the same serialised
/// message, so a multiset difference).
void unmatchedObstacles(const pto::v1::Scene& from, const pto::v1::Scene& other,
                        const core::Scene& converted, std::vector<core::Solid>& out) {
  std::map<std::string, int> left;
  for (const auto& solid : other.obstacles()) ++left[solid.SerializeAsString()];
  for (int i = 0; i < from.obstacles_size(); ++i) {
    int& n = left[from.obstacles(i).SerializeAsString()];
    if (n > 0) {
      --n;
    } else {
      out.push_back(converted.obstacles[static_cast<std::size_t>(i)]);
    }
  }
}

/// Every solid of `scene`'s object o in its state s.
void addState(const core::Scene& scene, std::size_t o, std::size_t s, std::vector<core::Solid>& out) {
  const auto& solids = scene.objects[o].states[s].solids;
  out.insert(out.end(), solids.begin(), solids.end());
}

}  // namespace

std::optional<std::vector<core::Solid>> changedSolids(const pto::v1::Scene& before,
                                                      const pto::v1::Scene& after) {
  if (!MessageDifferencer::Equals(before.robot(), after.robot()) ||
      !MessageDifferencer::Equals(before.hypotheses(), after.hypotheses()) ||
      !sameObjectsAndStates(before, after)) {
    return std::nullopt;
  }
  const core::Scene old_scene = io::sceneFromProto(before);
  const core::Scene new_scene = io::sceneFromProto(after);
  std::vector<core::Solid> changed;
  unmatchedObstacles(before, after, old_scene, changed);
  unmatchedObstacles(after, before, new_scene, changed);
  for (int o = 0; o < before.objects_size(); ++o) {
    const auto io_index = static_cast<std::size_t>(o);
    const auto& oa = before.objects(o);
    const auto& ob = after.objects(o);
    for (int s = 0; s < oa.states_size(); ++s) {
      if (MessageDifferencer::Equals(oa.states(s), ob.states(s))) continue;
      addState(old_scene, io_index, static_cast<std::size_t>(s), changed);
      addState(new_scene, io_index, static_cast<std::size_t>(s), changed);
    }
    if (MessageDifferencer::Equals(oa.probe(), ob.probe()) && oa.has_probe() == ob.has_probe()) {
      continue;
    }
    for (const core::Scene* scene : {&old_scene, &new_scene}) {
      if (scene->objects[io_index].probe) changed.push_back(*scene->objects[io_index].probe);
    }
  }
  return changed;
}

}  // namespace pto::server
