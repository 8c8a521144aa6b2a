#pragma once

#include <optional>
#include <string>

#include "pto/core/planning/problem.h"

namespace pto::core {

/// Goals that no plan can reach because their whole region is in collision, found before any
/// sampling (a goal that is only found unreachable after the whole budget wastes it).
///
/// The proof, for robots with a planar footprint (mobile robots and cars): a footprint holds the
/// disc of radius rho about its reference point whatever the yaw (rho: the distance from the
/// reference point to the footprint's edge). Every reference point of a goal region lies within
/// t of the region's centre (t: the position tolerance, or a box region's half diagonal), so
/// every pose of the region holds the disc of radius rho - t about the centre: if that disc's
/// prism (the footprint's height) touches a solid, every pose of the region does, by the same
/// collision rule as the exact checker (CollisionWorld, safety margin included). The test is
/// sufficient, not necessary: a blocked region with rho <= t is not found, and then plans as
/// before. Mobile manipulators are not tested (their body depends on the joints, which a goal
/// region leaves free).
class GoalBlockage {
 public:
  explicit GoalBlockage(const Problem& problem) : problem_(problem) {}

  /// The first goal whose region is in collision in every possible hypothesis it is a goal of,
  /// as a message naming it (`goals[i]`); nullopt when no goal can be shown blocked.
  [[nodiscard]] std::optional<std::string> firstBlockedGoal() const;

 private:
  const Problem& problem_;
};

}  // namespace pto::core
