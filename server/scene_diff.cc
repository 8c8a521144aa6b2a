#include "pto/server/scene_diff.h"

#include <exception>
#include <map>
#include <string>

#include <google/protobuf/util/message_differencer.h>

#include "pto/core/base/log.h"
#include "pto/io/scene_conversion.h"
#include "pto/server/job_manager.h"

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

/// Logs why version `version` of `id` has no diff to note (or a not rebasable one).
void logNoDiff(const std::string& id, std::int64_t version, const std::string& why, bool warn) {
  const std::string line = "event=roadmap_cache_no_diff scene=" + id +
                           " version=" + std::to_string(version) + " reason=" + logValue(why);
  if (warn) {
    core::log::warn(line);
  } else {
    core::log::info(line);
  }
}

/// A registry read that failed: nothing to note when the store failed (it may answer later),
/// not rebasable when the version is gone (versions never come back).
std::optional<RoadmapCache::Derivation> unreadable(const std::string& id, std::int64_t version,
                                                   const RegistryError& error) {
  const bool gone = error.code == RegistryErrorCode::kNotFound;
  logNoDiff(id, version, error.toString(), !gone);
  if (!gone) return std::nullopt;
  return RoadmapCache::Derivation{version - 1, std::nullopt};
}

}  // namespace

std::optional<RoadmapCache::Derivation> previousVersionDiff(const SceneRegistry& registry,
                                                            const std::string& id,
                                                            std::int64_t version,
                                                            const pto::v1::Scene& scene) {
  if (version <= 1) return std::nullopt;
  const RegistryResult<StoredScene> before = registry.get(id, version - 1);
  if (!before) return unreadable(id, version, before.error());
  return versionDiff(*before.value().scene, id, version, scene);
}

RoadmapCache::Derivation versionDiff(const pto::v1::Scene& before, const std::string& id,
                                     std::int64_t version, const pto::v1::Scene& scene) {
  RoadmapCache::Derivation d{version - 1, std::nullopt};
  try {
    d.changed = changedSolids(before, scene);
  } catch (const std::exception& e) {
    // Both versions were validated when stored; one that no longer converts is no base.
    logNoDiff(id, version, e.what(), true);
  }
  return d;
}

std::optional<RoadmapCache::Derivation> previousVersionDiff(const SceneRegistry& registry,
                                                            const std::string& id,
                                                            std::int64_t version) {
  if (version <= 1) return std::nullopt;
  const RegistryResult<StoredScene> stored = registry.get(id, version);
  if (!stored) return unreadable(id, version, stored.error());
  return previousVersionDiff(registry, id, version, *stored.value().scene);
}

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
