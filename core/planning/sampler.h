#pragma once

#include <memory>
#include <random>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "pto/core/planning/path_tree.h"
#include "pto/core/robot/configuration_space.h"
#include "pto/core/planning/problem.h"
#include "pto/core/sensing/ray_caster.h"

namespace pto::core {

class CameraIk;

/// Draws roadmap samples from a mix of samplers (fractions from SamplerMix):
/// - goal: uniform in a goal region chosen at random;
/// - uniform: uniform in the configuration space bounds;
/// - camera (paper, Algorithm 1, for mobile robots and cars): pick an uncertain object (and, with
///   several sensors, one of them at random), put the camera at a random point within its range
///   of the object, and turn the robot so that the camera faces it (a disk robot cannot turn: the
///   point is drawn inside the camera's fixed field of view instead; a mobile manipulator reaches
///   the camera point with its arm: CameraIk on the whole chain and base, the point drawn at a
///   random bearing, distance and height). A range sensor is put at a random bearing and
///   distance in [min_range, max_range] of the object's centre, the robot at a random yaw, and
///   the sample is redrawn (a few times) until it is in bounds with a line of sight past the
///   occluding static solids;
/// - tree: near the best path tree so far (focusOn): a random point on one of its paths, moved
///   by up to a spread in position and yaw (sampleTree); uniform while there is none.
/// Deterministic for a given seed. Not thread safe (one per planner).
class Sampler {
 public:
  enum class Kind { kGoal, kUniform, kCamera, kTree };

  Sampler(const Problem& problem, const ConfigurationSpace& space, std::uint64_t seed);
  ~Sampler();
  Sampler(const Sampler&) = delete;
  Sampler& operator=(const Sampler&) = delete;

  /// Writes a sample to `out` and says which sampler drew it. The sample may be out of bounds
  /// or in collision; the caller checks.
  Kind sample(ConfigurationSpace::State* out);
  void sampleGoal(ConfigurationSpace::State* out);
  void sampleUniform(ConfigurationSpace::State* out);
  /// Returns the object index aimed at.
  int sampleCamera(ConfigurationSpace::State* out);
  /// The paper's variant: at the start's position, one pose per object with the camera facing
  /// it (none for disk robots, which cannot turn). Uses no randomness.
  [[nodiscard]] std::vector<Configuration> startViews() const;
  /// The tree that tree samples refine from now on (the planner's best): each straight
  /// segment between consecutive waypoints of a node's path (a single waypoint: a point), and
  /// `spread` (> 0), how far a sample may lie from it: metres in x and y, radians in yaw.
  void focusOn(const PathTree& tree, double spread);
  /// A point drawn uniformly on a segment of the focused tree (picked uniformly; positions and
  /// joints linear, the yaw along the shorter turn), moved uniformly within a disc of radius
  /// `spread` in (x, y) and by up to `spread` in yaw. Uniform when no tree is focused.
  void sampleTree(ConfigurationSpace::State* out);

  [[nodiscard]] std::mt19937_64& rng() { return rng_; }
  [[nodiscard]] const Eigen::Vector3d& objectCentre(int o) const { return centres_[o]; }

 private:
  /// One pose of camera `cam` aimed at object `o` (maybe out of bounds).
  void cameraPoseFor(const Camera& cam, int o, ConfigurationSpace::State* out);
  /// One pose that puts range sensor `range` within its range of object `o`'s centre, at a
  /// random bearing (and, robots that turn, a random yaw); returns the sensor's world position.
  /// Maybe out of bounds or without line of sight: the caller checks.
  Eigen::Vector3d rangePoseFor(const RangeSensor& range, int o, ConfigurationSpace::State* out);
  /// Mobile manipulator: a camera point within range of object `o` and the configuration that
  /// puts the camera there looking at it, level (CameraIk); false when the IK finds none.
  bool armCameraPoseFor(int o, ConfigurationSpace::State* out);

  const Problem& problem_;
  const ConfigurationSpace& space_;
  SamplerMix mix_;
  std::mt19937_64 rng_;
  std::vector<Eigen::Vector3d> centres_;
  std::vector<Sensor> sensors_;   // robotSensors
  RayCaster sight_;               // the occluding static solids: range samples' line of sight
  std::unique_ptr<CameraIk> ik_;  // mobile manipulators only
  std::vector<std::pair<Configuration, Configuration>> tree_segments_;  // focusOn
  double tree_spread_ = 0.0;
  Configuration tree_scratch_;
};

/// The centre of an object's probe region (its probe solid, or the centre of the bounding box of
/// its states' solids).
[[nodiscard]] Eigen::Vector3d objectCentre(const UncertainObject& object);

}  // namespace pto::core
