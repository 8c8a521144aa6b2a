#pragma once

// Internal to pto::picture: the scene and the path tree as tree_picture draws them, checked and
// reduced to the plane (world x, y, metres). Reading fills in the defaults documented in
// proto/pto/v1/scene.proto and throws std::invalid_argument("field: message") for input that
// cannot be drawn.

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "pto/v1/path_tree.pb.h"
#include "pto/v1/scene.pb.h"

namespace pto::client::internal {

/// Segments per circle where circles are approximated by polygons.
inline constexpr int kCircleSegments = 32;

struct Point {
  double x = 0.0;
  double y = 0.0;
};

inline Point operator+(Point a, Point b) { return {a.x + b.x, a.y + b.y}; }
inline Point operator-(Point a, Point b) { return {a.x - b.x, a.y - b.y}; }
inline Point operator*(Point a, double k) { return {a.x * k, a.y * k}; }
inline double dot(Point a, Point b) { return a.x * b.x + a.y * b.y; }
inline double norm(Point a) { return std::hypot(a.x, a.y); }
inline Point direction(double angle) { return {std::cos(angle), std::sin(angle)}; }
inline Point rotated(Point p, double angle) {
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  return {c * p.x - s * p.y, s * p.x + c * p.y};
}

/// Counter-clockwise convex hull, without repeated points (fewer than 3 points: the points).
[[nodiscard]] std::vector<Point> convexHull(std::vector<Point> points);

/// A solid's footprint seen from above: a circle or a convex polygon.
struct Outline {
  bool circle = false;
  Point centre;
  double radius = 0.0;
  std::vector<Point> polygon;
  bool see_through = false;  ///< the solid's occludes is false (drawn hatched)
};

[[nodiscard]] Outline circleOutline(Point centre, double radius);

/// The outline's boundary as a closed polygon (circles: kCircleSegments points).
[[nodiscard]] std::vector<Point> boundary(const Outline& outline);

/// The solid's footprint under its full pose (roll and pitch included); nothing when it has no
/// shape. Throws on non-finite numbers, naming them under `field`.
[[nodiscard]] std::optional<Outline> solidOutline(const v1::Solid& solid, const std::string& field);

struct WorldRect {
  double x_min = 0.0;
  double x_max = 0.0;
  double y_min = 0.0;
  double y_max = 0.0;
  [[nodiscard]] double width() const { return x_max - x_min; }
  [[nodiscard]] double height() const { return y_max - y_min; }
};

/// A configuration's position, and its yaw when it has one (not for DISK robots).
struct Pose2 {
  Point position;
  std::optional<double> yaw;
};

struct ObjectModel {
  struct State {
    std::string name;
    std::vector<Outline> solids;
  };
  std::string id;
  std::vector<State> states;
  std::optional<Outline> probe;  // only when the scene gives one
};

struct GoalModel {
  std::string label;  // the name, or which hypotheses it serves
  bool is_box = false;
  Pose2 centre;  // pose region
  double radius = 0.0;
  Point low;  // box region
  Point high;
};

/// One of the robot's sensors seen from above, drawn at observation nodes: a camera as its
/// field of view (a wedge to `range` = far), a range sensor as its range circle (max_range).
struct SensorView {
  Point position;          ///< robot frame
  double yaw = 0.0;        ///< camera: its optical axis in the robot frame
  double half_fov = 0.0;   ///< camera: radians
  double range = 0.0;      ///< camera: far; range sensor: max_range; metres
  bool omnidirectional = false;  ///< a range sensor
};

struct SceneModel {
  std::string id;
  WorldRect bounds;
  bool disk_robot = false;
  // Footprint, in the robot frame.
  bool disk_footprint = true;
  double footprint_radius = 0.0;
  Point footprint_size;
  Point footprint_offset;
  // The robot's sensors (scene.robot.sensors, or the one camera scene.robot.camera).
  std::vector<SensorView> sensors;
  std::vector<Outline> obstacles;
  std::vector<ObjectModel> objects;
  std::optional<Pose2> start;  // none when the scene has none
  std::vector<GoalModel> goals;
};

struct NodeModel {
  v1::PathTreeNode::Kind kind = v1::PathTreeNode::KIND_UNSPECIFIED;
  Pose2 pose;
  std::vector<Point> path;  // from the parent; fewer than 2 points: no motion
  std::vector<int> belief;  // sorted hypothesis indices
  std::vector<int> children;
  std::vector<std::string> looks_at;  // observation nodes: the objects their outcomes name
  std::string outcome;                // what was seen at the parent: "door=open, ..."
};

struct TrajectoryModel {
  int hypothesis = 0;
  bool solved = false;
  double cost = 0.0;
  int leaf = -1;
  std::vector<Point> waypoints;
};

struct TreeModel {
  std::vector<std::string> names;  // by hypothesis; never empty strings
  std::vector<NodeModel> nodes;
  std::vector<TrajectoryModel> trajectories;
  std::vector<int> trajectory_of;  // by hypothesis: index in trajectories, -1 when none
  std::vector<bool> unsolved;      // by hypothesis
  double expected_cost = 0.0;
  double solved_probability = 0.0;
};

/// Throws std::invalid_argument naming the field under "scene.".
[[nodiscard]] SceneModel readScene(const v1::Scene& scene);

/// Throws std::invalid_argument naming the field under "tree.". `has_yaw`: configurations'
/// third coordinate is a yaw (every robot but DISK).
[[nodiscard]] TreeModel readTree(const v1::PathTree& tree, bool has_yaw);

/// "cost 8.18", "unsolved, 2.35 so far", "unsolved", or empty without a trajectory.
[[nodiscard]] std::string costText(const TreeModel& tree, int hypothesis);

[[nodiscard]] std::string joined(const std::vector<std::string>& parts,
                                 const std::string& separator);

/// `value` through a printf format.
[[nodiscard]] std::string formatNumber(const char* format, double value);

}  // namespace pto::client::internal
