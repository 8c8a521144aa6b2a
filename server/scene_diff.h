#pragma once

#include <optional>
#include <vector>

#include "pto/core/world/scene.h"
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

}  // namespace pto::server
