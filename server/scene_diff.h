#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pto/core/world/scene.h"
#include "pto/server/roadmap_cache.h"
#include "pto/server/scene_registry.h"
#include "pto/v1/scene.pb.h"

namespace pto::server {

/// How a new version of a stored scene differs from the version before, for the roadmap cache
/// (RoadmapCache::derive, Planner::rebaseFrom): the solids that changed, or nothing when a
/// roadmap of the old version cannot be rebased onto the new one.
///
/// Rebasable when the robot, the hypotheses and the objects (ids, their states' names in order)
/// are the same; then the changed solids are every obstacle of one version without an equal
/// obstacle in the other (a moved one is listed where it was and where it is), and all solids
/// of an object's state, or its probe, that differ in any field, before and after. Start, goals
/// and description may differ (a rebase computes the goal masks again); planner options are in
/// the cache key.
[[nodiscard]] std::optional<std::vector<core::Solid>> changedSolids(const pto::v1::Scene& before,
                                                                    const pto::v1::Scene& after);

/// What the roadmap cache notes for version `version` of stored scene `id` (its scene
/// `scene`): how it differs from the version before it in `registry` (changedSolids), or not
/// rebasable (`changed` nullopt) when that version is no longer kept or either does not convert.
/// Nullopt when there is nothing to note now: version 1, or the registry failed (kStorage).
/// Called by PutScene for the version it stored (SceneServiceImpl::noteDiff) and, for a version
/// whose diff the cache was never told, by the cache's miss (RoadmapCache::DiffSource; another
/// replica stored it, or the server restarted since). Every failure is logged
/// (event=roadmap_cache_no_diff); none throws.
[[nodiscard]] std::optional<RoadmapCache::Derivation> previousVersionDiff(
    const SceneRegistry& registry, const std::string& id, std::int64_t version,
    const pto::v1::Scene& scene);
/// The same with version - 1's scene `before` at hand (PutScene reads it before storing: a
/// registry that keeps one version drops it in put()).
[[nodiscard]] RoadmapCache::Derivation versionDiff(const pto::v1::Scene& before,
                                                   const std::string& id, std::int64_t version,
                                                   const pto::v1::Scene& scene);
/// The same, the scene of `version` read from `registry` (a version gone is not rebasable).
[[nodiscard]] std::optional<RoadmapCache::Derivation> previousVersionDiff(
    const SceneRegistry& registry, const std::string& id, std::int64_t version);

}  // namespace pto::server
