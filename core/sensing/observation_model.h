#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "pto/core/world/hypothesis_set.h"
#include "pto/core/world/hypothesis_space.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// The hypotheses that give the same camera outcome at one configuration, and that outcome.
struct OutcomeClass {
  HypothesisSet hypotheses;
  /// (object index, state index) of every object the camera sees, by object index.
  std::vector<std::pair<int, int>> seen;
};

/// What the robot's camera observes. For a robot pose (x, y, yaw) it partitions the set of all
/// hypotheses into classes of equal outcome: hypotheses in one class cannot be told apart there.
/// The outcome of hypothesis h is computed in h's own world, so it never depends on which
/// hypothesis a sampler happened to draw. An observation at belief b splits b into its
/// intersections with the classes.
///
/// An instance may keep per-thread resources (a GL context): one instance per planner. The
/// implementations (ray_cast_observation_model.h, rendered_observation_model.h) are made by
/// makeObservationModel (observation_model_factory.h); this header includes neither.
class ObservationModel {
 public:
  virtual ~ObservationModel() = default;

  /// The partition at the pose; empty when no hypothesis' outcome differs from another's (the
  /// pose is uninformative for every belief).
  [[nodiscard]] virtual std::vector<OutcomeClass> observe(double x, double y, double yaw) = 0;

  /// The partition for every sensor at its world pose (`sensor_poses`, robotSensors order; a
  /// camera's optical axis +x, image up +z), each with the robot's own body that can hide what
  /// lies behind it from that sensor (`bodies[s]`, world solids: an arm's links; `bodies` empty:
  /// no body). For robots whose sensors are not at fixed mounts on the base (mobile
  /// manipulators): an observation is what all the sensors see together.
  [[nodiscard]] virtual std::vector<OutcomeClass> observeFromSensors(
      const std::vector<Eigen::Isometry3d>& sensor_poses,
      const std::vector<std::vector<Solid>>& bodies) = 0;

  /// observeFromSensors for a robot with one sensor at `camera`, `body` hiding from it.
  [[nodiscard]] std::vector<OutcomeClass> observeFrom(const Eigen::Isometry3d& camera,
                                                      const std::vector<Solid>& body) {
    return observeFromSensors({camera}, {body});
  }

  /// Images rendered so far (0 for models that do not render).
  [[nodiscard]] virtual std::uint64_t renders() const { return 0; }
};

/// The partition of all hypotheses by outcome, given per object the hypotheses in which it is
/// seen: hypotheses agree when they see the same objects in the same states. Empty when fewer
/// than two classes result. Shared by every model.
[[nodiscard]] std::vector<OutcomeClass> partitionByOutcome(const HypothesisSpace& hypotheses,
                                                           const std::vector<HypothesisSet>& seen);

}  // namespace pto::core
