#pragma once

// The scene as a user writes it: robot, world, uncertain objects, hypotheses, start, goals and
// planner options. Plain structs with defaulted fields; names, not indices, refer to objects,
// states and hypotheses. `validateScene` (scene_validator.h) checks one of these and `Problem`
// (problem.h) compiles it into the indexed form the planner uses.
//
// Units: metres and radians throughout, except where a field's name says otherwise
// (horizontal_fov_deg, width/height in pixels). Field names follow the wire schema
// (proto/pto/v1/scene.proto) so that error messages name the field a user wrote.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace pto::core {

/// A rigid transform: position plus roll, pitch, yaw (rotation R = Rz(yaw) * Ry(pitch) * Rx(roll)).
struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double roll = 0.0;
  double pitch = 0.0;
  double yaw = 0.0;

  [[nodiscard]] Eigen::Isometry3d isometry() const;
};

/// A ball: centre (metres, in the frame of whatever holds it) and radius (metres).
struct Sphere {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0.0;
};

/// A robot's own spheres for one link (Robot::spheres), in the link's frame.
struct LinkSpheres {
  std::string link;  ///< the URDF link's name
  std::vector<Sphere> spheres;
};

/// A robot base's frame: at (x, y) on the floor (z = 0), turned by yaw about the vertical.
[[nodiscard]] Eigen::Isometry3d planarPose(double x, double y, double yaw);

enum class ShapeType { kBox, kCylinder, kSphere };

/// A collision primitive in its own frame, centred on the origin.
struct Shape {
  ShapeType type = ShapeType::kBox;
  Eigen::Vector3d size = Eigen::Vector3d::Ones();  ///< box: full extents along x, y, z
  double radius = 0.0;                             ///< cylinder, sphere
  double length = 0.0;                             ///< cylinder: extent along its z axis
};

/// A shape placed in the world.
struct Solid {
  std::string name;  ///< optional, for pictures and messages
  Shape shape;
  Pose pose;
  /// False: the solid blocks motion but not sight (glass, a low table); both observation models
  /// see through it. Ignored on a probe.
  bool occludes = true;
};

enum class RobotKind {
  kDisk,        ///< configuration (x, y); the robot does not turn (camera keeps its mount yaw)
  kSE2,         ///< configuration (x, y, yaw); holonomic rigid body
  kReedsShepp,  ///< configuration (x, y, yaw); car that drives forwards and backwards
  kDubins,      ///< configuration (x, y, yaw); car that only drives forwards
  /// configuration (x, y, yaw, q_1 .. q_n): a mobile base (x, y, yaw) carrying the kinematic
  /// chain of `Robot::arm` (n = its movable joints); the chain's root link is the base's body
  kMobileManipulator,
};

enum class FootprintType { kDisk, kBox };

/// The robot's body for collision: a vertical prism from z = 0 to z = height.
struct Footprint {
  FootprintType type = FootprintType::kDisk;
  double radius = 0.2;                                ///< disk footprint
  Eigen::Vector2d size = Eigen::Vector2d(0.5, 0.3);   ///< box footprint: length (x), width (y)
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();   ///< footprint centre in the robot frame
  double height = 0.5;
};

/// Bounds of the robot's reference point (x, y); yaw is unbounded (wraps).
struct Bounds2 {
  double x_min = -1.0;
  double x_max = 1.0;
  double y_min = -1.0;
  double y_max = 1.0;
};

/// A pinhole camera mounted on the robot. Its optical axis is the mount frame's +x axis (forward),
/// image right is -y, image up is +z. An object is observed when the camera sees its probe region.
struct Camera {
  Pose mount;                       ///< camera frame in the robot frame
  double horizontal_fov_deg = 45.0; ///< full horizontal field of view
  double near = 0.1;                ///< near clipping distance along the optical axis
  double far = 8.0;                 ///< far clipping distance (range) along the optical axis
  int width = 224;                  ///< image width, pixels (vertical fov follows the aspect)
  int height = 224;                 ///< image height, pixels
  int min_pixels = 20;              ///< rendered model: pixels needed to count an object as seen
  int probe_resolution = 3;         ///< ray-cast model: probe points per axis of a probe box
};

/// The articulated part of a kMobileManipulator, described by a URDF document.
struct Arm {
  std::string urdf;         ///< the URDF document (XML text); scene files may name a file instead
  std::string camera_link;  ///< the link the camera is mounted on (Camera::mount is relative to it)
  /// Metric weight per movable joint (cost per radian or metre); empty: 0.5 for every joint.
  std::vector<double> joint_weights;
};

/// An omnidirectional range sensor: an object is observed when a point of its probe region lies
/// within [min_range, max_range] of the sensor's origin (Euclidean, any direction) with a clear
/// line of sight.
struct RangeSensor {
  Pose mount;               ///< sensor frame in the robot frame (only its position matters)
  double max_range = 2.0;   ///< metres, > 0
  double min_range = 0.0;   ///< metres, in [0, max_range)
  int probe_resolution = 3; ///< ray-cast model: probe points per axis of a probe box
};

enum class SensorType { kCamera, kRange };

/// One of the robot's sensors: a camera or a range sensor (the member `type` names is used).
struct Sensor {
  std::string name;
  SensorType type = SensorType::kCamera;
  Camera camera;      ///< kCamera
  RangeSensor range;  ///< kRange
  /// kMobileManipulator: the link the sensor is mounted on; empty: Arm::camera_link.
  std::string link;

  /// The mount (sensor frame in the robot or link frame) of whichever kind it is.
  [[nodiscard]] const Pose& mount() const {
    return type == SensorType::kCamera ? camera.mount : range.mount;
  }
};

struct Robot {
  RobotKind kind = RobotKind::kSE2;
  Footprint footprint;  ///< ignored by kMobileManipulator (its links are its body)
  Arm arm;              ///< kMobileManipulator only
  double turning_radius = 1.0;  ///< cars only
  Bounds2 bounds;
  /// The shorthand for a single camera: used when `sensors` is empty, ignored otherwise.
  Camera camera;
  /// The robot's sensors; empty: the one camera `camera` (see robotSensors).
  std::vector<Sensor> sensors;
  /// kMobileManipulator only: the arm's own collision spheres (SphereChecker), per link; a link
  /// not listed keeps the cover generated from its primitives. Empty: all generated.
  std::vector<LinkSpheres> spheres;
};

/// The robot's sensors as the observation models and samplers use them: `robot.sensors`, or when
/// that is empty the one camera `robot.camera`, named "camera". Links are resolved: an empty
/// link becomes arm.camera_link for kMobileManipulator.
[[nodiscard]] std::vector<Sensor> robotSensors(const Robot& robot);

/// One state an uncertain object can be in, with its geometry (empty: nothing there).
struct ObjectState {
  std::string name;
  std::vector<Solid> solids;
};

/// A partially observable object: a door, an item that may be absent, a parked car.
struct UncertainObject {
  std::string id;
  std::vector<ObjectState> states;
  /// The region the camera must see to observe the object's state. Unset: the bounding box of
  /// all its states' solids (at least one state must then have geometry).
  std::optional<Solid> probe;
};

struct StateAssignment {
  std::string object;
  std::string state;
};

/// One explicit world hypothesis: a state for every uncertain object.
struct HypothesisSpec {
  std::string name;
  std::vector<StateAssignment> states;
  double probability = 0.0;  ///< prior; 0 on every hypothesis means uniform
};

enum class HypothesisGeneration {
  kExplicit,               ///< the list in `explicit_hypotheses`
  kAllCombinations,        ///< every combination of object states
  kAllCombinationsExcept,  ///< every combination except those in `excluded`
  kExactlyOnePresent,      ///< one object in `present_state`, all others in `absent_state`
};

struct Hypotheses {
  HypothesisGeneration generation = HypothesisGeneration::kAllCombinations;
  std::vector<HypothesisSpec> explicit_hypotheses;
  /// kAllCombinationsExcept: combinations to leave out, each a state for every object.
  std::vector<std::vector<StateAssignment>> excluded;
  std::string present_state = "present";  ///< kExactlyOnePresent
  std::string absent_state = "absent";    ///< kExactlyOnePresent
};

enum class GoalRegionType {
  kPose,  ///< within position_tolerance (m) of configuration's x, y and yaw_tolerance of its yaw
  kBox,   ///< box_min <= q <= box_max per dimension (yaw: the interval from min to max, wrapping)
};

/// A goal region, tagged with the hypotheses in which reaching it completes the task.
/// Exactly one tag form is used: all_hypotheses, hypotheses (names), or when (conditions).
struct Goal {
  std::string name;
  GoalRegionType type = GoalRegionType::kPose;
  std::vector<double> configuration;
  double position_tolerance = 0.1;
  double yaw_tolerance = 0.2;
  std::vector<double> box_min;
  std::vector<double> box_max;

  bool all_hypotheses = false;
  std::vector<std::string> hypotheses;
  std::vector<StateAssignment> when;  ///< a goal in every hypothesis where all conditions hold
};

enum class ConnectionRule {
  kRadius,    ///< r(n) = gamma (log n / n)^(1/d), gamma = gamma_factor * PRM* bound
  kKNearest,  ///< k(n) = ceil(gamma_factor * e (1 + 1/d) log n)
};

/// Fractions of samples from each sampler; they must sum to 1.
struct SamplerMix {
  double goal = 0.05;
  double uniform = 0.95;
  double camera = 0.0;
  /// Before sampling, one configuration at the start's position per uncertain object, turned to
  /// face it (mobile robots and cars; a disk robot cannot turn, so it gets none).
  bool start_views = false;
  /// Samples near the best complete tree so far (Sampler::sampleTree): a random point on one of
  /// its paths, moved by up to a quarter of the connection radius; uniform ones until the first
  /// complete tree. The planner stays asymptotically optimal while `uniform` stays >=
  /// limits::kMinUniformSamplerFraction.
  double tree = 0.0;
};

struct CostWeights {
  /// Per-dimension weights of the configuration metric: (x, y) for disk robots, (x, y, yaw) for
  /// SE(2). Empty means the defaults (1 for positions, 0.5 for yaw). Cars' cost is the length of
  /// their Reeds-Shepp or Dubins curve, and they take no weights.
  std::vector<double> dimension_weights;
  double observation = 0.0;  ///< cost added for each observation taken
};

enum class ObservationModelKind {
  kRayCast,   ///< geometric model: frustum and occlusion by ray casts
  kRendered,  ///< offscreen rendering (OSMesa)
};

enum class CollisionCheckerKind {
  kSpheres,  ///< conservative sphere models of the robot, SIMD distances (SphereChecker)
  kExact,    ///< FCL on the exact primitives (CollisionWorld)
  kFootprint,  ///< planar robots: the footprint prism's exact distances (FootprintChecker)
};

/// When a roadmap edge's motion is checked for collision (PlannerOptions::edge_evaluation).
enum class EdgeEvaluation {
  kEager,  ///< every edge when it is added
  kLazy,   ///< when the optimal policy of the dynamic programme first uses it (Planner)
};

struct PlannerOptions {
  double time_budget = 5.0;        ///< seconds of wall time; 0: no time limit
  std::uint64_t max_iterations = 0; ///< samples drawn; 0: no cap
  std::uint64_t seed = 1;
  SamplerMix sampler;
  ConnectionRule connection = ConnectionRule::kRadius;
  double gamma_factor = 1.1;            ///< multiple of the asymptotic-optimality bound (>= 1)
  double max_connection_radius = 0.0;   ///< cap on r(n) in metric units; 0: no cap
  double collision_resolution = 0.02;   ///< largest unchecked motion of any robot point, metres
  /// Distance every state and motion keeps from obstacles and object solids, metres (>= 0).
  double safety_margin = 0.0;
  CostWeights cost;
  std::uint64_t max_vertices = 0;       ///< graph-size limit; 0: none
  std::uint64_t max_memory_mb = 0;      ///< planner memory limit; 0: none
  int shortcut_rounds = 50;             ///< random shortcut attempts per node; 0: no shortcutting
  bool stop_at_first_complete = false;  ///< stop as soon as a complete path tree is found
  ObservationModelKind observation_model = ObservationModelKind::kRayCast;
  CollisionCheckerKind collision_checker = CollisionCheckerKind::kSpheres;
  EdgeEvaluation edge_evaluation = EdgeEvaluation::kEager;
};

struct Scene {
  std::string id;
  std::string description;
  Robot robot;
  std::vector<Solid> obstacles;
  std::vector<UncertainObject> objects;
  Hypotheses hypotheses;
  std::vector<double> start;
  std::vector<Goal> goals;
  PlannerOptions planner;
};

/// Number of configuration coordinates of a robot kind: 2 for kDisk, 3 otherwise (for
/// kMobileManipulator: the base's 3; one per movable joint of its arm comes on top).
[[nodiscard]] int configurationDimension(RobotKind kind);

/// Radius of the smallest sphere about the shape's origin that holds it.
[[nodiscard]] double boundingRadius(const Shape& shape);
/// Half extents of the shape's bounding box in its own frame.
[[nodiscard]] Eigen::Vector3d halfExtents(const Shape& shape);
/// Smallest absolute difference of two angles, in [0, pi].
[[nodiscard]] double angleDistance(double a, double b);

}  // namespace pto::core
