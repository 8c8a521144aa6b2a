#include "pto/client/picture_model.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "pto/core/base/field_path.h"

namespace pto::client::internal {
namespace {

using google::protobuf::RepeatedField;
using pto::core::fieldItem;

// Defaults documented in proto/pto/v1/scene.proto.
constexpr double kDefaultBoundLow = -1.0;
constexpr double kDefaultBoundHigh = 1.0;
constexpr double kDefaultFovDeg = 45.0;
constexpr double kDefaultFar = 8.0;
constexpr double kDefaultDiskRadius = 0.2;
constexpr double kDefaultBoxLength = 0.5;
constexpr double kDefaultBoxWidth = 0.3;
// A MOBILE_MANIPULATOR's body is its URDF's links, which the client does not read: its picture
// shows a base of this size (the shipped Panda's, scenes/robots/panda_mobile.urdf) centred on
// the reference point.
constexpr double kMobileBaseLength = 0.6;
constexpr double kMobileBaseWidth = 0.5;
constexpr double kDefaultPositionTolerance = 0.1;

[[noreturn]] void throwInvalid(const std::string& field, const std::string& message) {
  throw std::invalid_argument(field + ": " + message);
}

double finite(double value, const std::string& field) {
  if (!std::isfinite(value)) throwInvalid(field, "not a finite number");
  return value;
}

void requireIndex(int index, int low, int count, const std::string& field, const char* what) {
  if (index < low || index >= count) {
    throwInvalid(field, "index " + std::to_string(index) + " out of range (" +
                            std::to_string(count) + " " + what + ")");
  }
}

// A pose seen from above: where the points of its frame land in the world's x, y.
// R = Rz(yaw) * Ry(pitch) * Rx(roll), as in scene.proto.
class PlanarFrame {
 public:
  PlanarFrame(const v1::Pose& pose, const std::string& field)
      : origin_{finite(pose.position().x(), field + ".position.x"),
                finite(pose.position().y(), field + ".position.y")} {
    const double roll = finite(pose.roll(), field + ".roll");
    const double pitch = finite(pose.pitch(), field + ".pitch");
    const double yaw = finite(pose.yaw(), field + ".yaw");
    finite(pose.position().z(), field + ".position.z");
    const double cr = std::cos(roll), sr = std::sin(roll);
    const double cp = std::cos(pitch), sp = std::sin(pitch);
    const double cy = std::cos(yaw), sy = std::sin(yaw);
    row_x_[0] = cy * cp;
    row_x_[1] = cy * sp * sr - sy * cr;
    row_x_[2] = cy * sp * cr + sy * sr;
    row_y_[0] = sy * cp;
    row_y_[1] = sy * sp * sr + cy * cr;
    row_y_[2] = sy * sp * cr - cy * sr;
    upright_ = roll == 0.0 && pitch == 0.0;
  }

  [[nodiscard]] Point operator()(double x, double y, double z) const {
    return {origin_.x + row_x_[0] * x + row_x_[1] * y + row_x_[2] * z,
            origin_.y + row_y_[0] * x + row_y_[1] * y + row_y_[2] * z};
  }
  [[nodiscard]] Point origin() const { return origin_; }
  /// The frame's z axis is the world's: footprints of cylinders are circles.
  [[nodiscard]] bool upright() const { return upright_; }

 private:
  Point origin_;
  double row_x_[3] = {};
  double row_y_[3] = {};
  bool upright_ = true;
};

Pose2 configurationPose(const RepeatedField<double>& values, const std::string& field,
                        bool has_yaw) {
  if (values.size() < 2) {
    throwInvalid(field, "a configuration needs at least 2 coordinates (x, y), got " +
                            std::to_string(values.size()));
  }
  for (int i = 0; i < values.size(); ++i) finite(values[i], fieldItem(field, i));
  Pose2 pose{{values[0], values[1]}, std::nullopt};
  if (has_yaw && values.size() >= 3) pose.yaw = values[2];
  return pose;
}

double optionalField(bool has, double value, double fallback, const std::string& field) {
  return has ? finite(value, field) : fallback;
}

WorldRect readBounds(const v1::Bounds& b) {
  const std::string field = "scene.robot.bounds";
  WorldRect r;
  r.x_min = optionalField(b.has_x_min(), b.x_min(), kDefaultBoundLow, field + ".x_min");
  r.x_max = optionalField(b.has_x_max(), b.x_max(), kDefaultBoundHigh, field + ".x_max");
  r.y_min = optionalField(b.has_y_min(), b.y_min(), kDefaultBoundLow, field + ".y_min");
  r.y_max = optionalField(b.has_y_max(), b.y_max(), kDefaultBoundHigh, field + ".y_max");
  if (!(r.x_min < r.x_max)) throwInvalid(field + ".x_max", "must be greater than x_min");
  if (!(r.y_min < r.y_max)) throwInvalid(field + ".y_max", "must be greater than y_min");
  return r;
}

// A MOBILE_MANIPULATOR's mount is relative to a link of its arm, whose pose needs the URDF's
// kinematics: its views are drawn from the reference point along the base's heading, an
// approximation that ignores the arm (x, y, yaw are the first three coordinates; the joints
// after them are not drawn).
SensorView cameraView(const v1::Camera& camera, const std::string& field, bool mobile_manipulator) {
  const PlanarFrame mount(camera.mount(), field + ".mount");
  SensorView view;
  view.position = mobile_manipulator ? Point{0.0, 0.0} : mount.origin();
  view.yaw = mobile_manipulator ? 0.0 : camera.mount().yaw();
  const double fov = optionalField(camera.has_horizontal_fov_deg(), camera.horizontal_fov_deg(),
                                   kDefaultFovDeg, field + ".horizontal_fov_deg");
  if (!(fov > 0.0 && fov < 180.0)) {
    throwInvalid(field + ".horizontal_fov_deg", "must be in (0, 180) degrees");
  }
  view.half_fov = 0.5 * fov * M_PI / 180.0;
  view.range = optionalField(camera.has_far(), camera.far(), kDefaultFar, field + ".far");
  if (!(view.range > 0.0)) throwInvalid(field + ".far", "must be positive");
  return view;
}

SensorView rangeView(const v1::RangeSensor& range, const std::string& field,
                     bool mobile_manipulator) {
  const PlanarFrame mount(range.mount(), field + ".mount");
  SensorView view;
  view.omnidirectional = true;
  view.position = mobile_manipulator ? Point{0.0, 0.0} : mount.origin();
  view.range = finite(range.max_range(), field + ".max_range");
  if (!(view.range > 0.0)) throwInvalid(field + ".max_range", "must be positive");
  return view;
}

void readRobot(const v1::Robot& robot, SceneModel& model) {
  model.bounds = readBounds(robot.bounds());
  model.disk_robot = robot.kind() == v1::Robot::DISK;
  const v1::Footprint& footprint = robot.footprint();
  const std::string field = "scene.robot.footprint";
  model.disk_footprint = true;
  model.footprint_radius = kDefaultDiskRadius;
  model.footprint_size = {kDefaultBoxLength, kDefaultBoxWidth};
  if (footprint.has_box()) {
    model.disk_footprint = false;
    if (footprint.box().has_size()) {
      model.footprint_size = {std::abs(finite(footprint.box().size().x(), field + ".box.size.x")),
                              std::abs(finite(footprint.box().size().y(), field + ".box.size.y"))};
    }
  } else if (footprint.has_disk() && footprint.disk().has_radius()) {
    model.footprint_radius = std::abs(finite(footprint.disk().radius(), field + ".disk.radius"));
  }
  model.footprint_offset = {finite(footprint.offset().x(), field + ".offset.x"),
                            finite(footprint.offset().y(), field + ".offset.y")};
  const bool mobile_manipulator = robot.kind() == v1::Robot::MOBILE_MANIPULATOR;
  if (mobile_manipulator) {  // the footprint is ignored: draw the base
    model.disk_footprint = false;
    model.footprint_size = {kMobileBaseLength, kMobileBaseWidth};
    model.footprint_offset = {0.0, 0.0};
  }

  if (robot.sensors_size() == 0) {
    model.sensors.push_back(cameraView(robot.camera(), "scene.robot.camera", mobile_manipulator));
  }
  for (int i = 0; i < robot.sensors_size(); ++i) {
    const v1::Sensor& sensor = robot.sensors(i);
    const std::string path = fieldItem("scene.robot.sensors", i);
    if (sensor.has_camera()) {
      model.sensors.push_back(cameraView(sensor.camera(), path + ".camera", mobile_manipulator));
    } else if (sensor.has_range()) {
      model.sensors.push_back(rangeView(sensor.range(), path + ".range", mobile_manipulator));
    }
  }
}

// The goal's name; without one, which hypotheses it serves.
std::string goalLabel(const v1::Goal& goal, int index, int goal_count) {
  if (!goal.name().empty()) return goal.name();
  std::string label = goal_count > 1 ? "goal " + std::to_string(index + 1) : "goal";
  if (!goal.hypotheses().empty()) {
    label += ": " + joined({goal.hypotheses().begin(), goal.hypotheses().end()}, ", ");
  } else if (!goal.when().empty()) {
    std::vector<std::string> conditions;
    for (const auto& c : goal.when()) conditions.push_back(c.object() + "=" + c.state());
    label += " when " + joined(conditions, ", ");
  }
  return label;
}

GoalModel readGoal(const v1::Goal& goal, int index, int goal_count, bool has_yaw) {
  const std::string field = fieldItem("scene.goals", index);
  GoalModel model;
  model.label = goalLabel(goal, index, goal_count);
  if (goal.has_box()) {
    model.is_box = true;
    const Pose2 low = configurationPose(goal.box().min(), field + ".box.min", false);
    const Pose2 high = configurationPose(goal.box().max(), field + ".box.max", false);
    model.low = {std::min(low.position.x, high.position.x),
                 std::min(low.position.y, high.position.y)};
    model.high = {std::max(low.position.x, high.position.x),
                  std::max(low.position.y, high.position.y)};
  } else {
    const v1::PoseRegion& pose = goal.pose();
    model.centre = configurationPose(pose.configuration(), field + ".pose.configuration", has_yaw);
    model.radius =
        std::abs(optionalField(pose.has_position_tolerance(), pose.position_tolerance(),
                               kDefaultPositionTolerance, field + ".pose.position_tolerance"));
  }
  return model;
}

std::vector<Point> readPath(const google::protobuf::RepeatedPtrField<v1::Configuration>& path,
                            const std::string& field, bool has_yaw) {
  std::vector<Point> points;
  for (int j = 0; j < path.size(); ++j) {
    points.push_back(
        configurationPose(path[j].values(), fieldItem(field, j) + ".values", has_yaw).position);
  }
  return points;
}

NodeModel readNode(const v1::PathTreeNode& node, const std::string& field, int node_count,
                   int hypothesis_count, bool has_yaw) {
  NodeModel model;
  model.kind = node.kind();
  model.pose =
      configurationPose(node.configuration().values(), field + ".configuration.values", has_yaw);
  requireIndex(node.parent(), -1, node_count, field + ".parent", "nodes");
  for (int j = 0; j < node.children_size(); ++j) {
    requireIndex(node.children(j), 1, node_count, fieldItem(field + ".children", j), "nodes");
    model.children.push_back(node.children(j));
  }
  for (int j = 0; j < node.belief_size(); ++j) {
    requireIndex(node.belief(j), 0, hypothesis_count, fieldItem(field + ".belief", j), "hypotheses");
    model.belief.push_back(node.belief(j));
  }
  std::sort(model.belief.begin(), model.belief.end());
  model.belief.erase(std::unique(model.belief.begin(), model.belief.end()), model.belief.end());
  model.path = readPath(node.path(), field + ".path", has_yaw);
  std::vector<std::string> seen;
  for (const auto& o : node.outcome()) seen.push_back(o.object() + "=" + o.state());
  model.outcome = joined(seen, ", ");
  return model;
}

}  // namespace

// ---- Geometry -----------------------------------------------------------------------------------

// Andrew's monotone chain; counter-clockwise, without repeated points.
std::vector<Point> convexHull(std::vector<Point> points) {
  const auto less = [](Point a, Point b) { return a.x < b.x || (a.x == b.x && a.y < b.y); };
  const auto same = [](Point a, Point b) { return a.x == b.x && a.y == b.y; };
  std::sort(points.begin(), points.end(), less);
  points.erase(std::unique(points.begin(), points.end(), same), points.end());
  if (points.size() < 3) return points;
  const auto cross = [](Point o, Point a, Point b) {
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
  };
  std::vector<Point> hull(2 * points.size());
  std::size_t k = 0;
  for (const Point& p : points) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p) <= 0) --k;
    hull[k++] = p;
  }
  for (std::size_t i = points.size() - 1, lower = k + 1; i > 0; --i) {
    while (k >= lower && cross(hull[k - 2], hull[k - 1], points[i - 1]) <= 0) --k;
    hull[k++] = points[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

Outline circleOutline(Point centre, double radius) {
  Outline outline;
  outline.circle = true;
  outline.centre = centre;
  outline.radius = radius;
  return outline;
}

std::vector<Point> boundary(const Outline& outline) {
  if (!outline.circle) return outline.polygon;
  std::vector<Point> points;
  for (int i = 0; i < kCircleSegments; ++i) {
    points.push_back(outline.centre + direction(2.0 * M_PI * i / kCircleSegments) * outline.radius);
  }
  return points;
}

namespace {

// solidOutline's shape, without the solid's other properties.
std::optional<Outline> shapeOutline(const v1::Solid& solid, const std::string& field) {
  const PlanarFrame frame(solid.pose(), field + ".pose");
  switch (solid.shape_case()) {
    case v1::Solid::kBox: {
      const auto& size = solid.box().size();
      const double hx = 0.5 * std::abs(finite(size.x(), field + ".box.size.x"));
      const double hy = 0.5 * std::abs(finite(size.y(), field + ".box.size.y"));
      const double hz = 0.5 * std::abs(finite(size.z(), field + ".box.size.z"));
      std::vector<Point> corners;
      for (const double sx : {-1.0, 1.0}) {
        for (const double sy : {-1.0, 1.0}) {
          for (const double sz : {-1.0, 1.0}) corners.push_back(frame(sx * hx, sy * hy, sz * hz));
        }
      }
      Outline outline;
      outline.polygon = convexHull(corners);
      return outline;
    }
    case v1::Solid::kCylinder: {
      const double radius = std::abs(finite(solid.cylinder().radius(), field + ".cylinder.radius"));
      const double half =
          0.5 * std::abs(finite(solid.cylinder().length(), field + ".cylinder.length"));
      if (frame.upright()) return circleOutline(frame.origin(), radius);
      std::vector<Point> rims;
      for (int i = 0; i < kCircleSegments; ++i) {
        const Point c = direction(2.0 * M_PI * i / kCircleSegments) * radius;
        rims.push_back(frame(c.x, c.y, -half));
        rims.push_back(frame(c.x, c.y, half));
      }
      Outline outline;
      outline.polygon = convexHull(rims);
      return outline;
    }
    case v1::Solid::kSphere:
      return circleOutline(frame.origin(),
                           std::abs(finite(solid.sphere().radius(), field + ".sphere.radius")));
    case v1::Solid::SHAPE_NOT_SET:
      break;
  }
  return std::nullopt;
}

}  // namespace

std::optional<Outline> solidOutline(const v1::Solid& solid, const std::string& field) {
  std::optional<Outline> outline = shapeOutline(solid, field);
  if (outline) outline->see_through = solid.has_occludes() && !solid.occludes();
  return outline;
}

// ---- The scene and the tree ---------------------------------------------------------------------

std::string joined(const std::vector<std::string>& parts, const std::string& separator) {
  std::string s;
  for (const std::string& part : parts) s += (s.empty() ? "" : separator) + part;
  return s;
}

std::string formatNumber(const char* format, double value) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, value);
  return buf;
}

SceneModel readScene(const v1::Scene& scene) {
  SceneModel model;
  model.id = scene.id();
  readRobot(scene.robot(), model);
  for (int i = 0; i < scene.obstacles_size(); ++i) {
    if (auto outline = solidOutline(scene.obstacles(i), fieldItem("scene.obstacles", i))) {
      model.obstacles.push_back(std::move(*outline));
    }
  }
  for (int i = 0; i < scene.objects_size(); ++i) {
    const v1::UncertainObject& object = scene.objects(i);
    const std::string field = fieldItem("scene.objects", i);
    ObjectModel o;
    o.id = object.id();
    for (int j = 0; j < object.states_size(); ++j) {
      ObjectModel::State state;
      state.name = object.states(j).name();
      for (int k = 0; k < object.states(j).solids_size(); ++k) {
        const std::string solid_field = fieldItem(fieldItem(field + ".states", j) + ".solids", k);
        if (auto outline = solidOutline(object.states(j).solids(k), solid_field)) {
          state.solids.push_back(std::move(*outline));
        }
      }
      o.states.push_back(std::move(state));
    }
    if (object.has_probe()) o.probe = solidOutline(object.probe(), field + ".probe");
    model.objects.push_back(std::move(o));
  }
  if (!scene.start().empty()) {
    model.start = configurationPose(scene.start(), "scene.start", !model.disk_robot);
  }
  for (int i = 0; i < scene.goals_size(); ++i) {
    model.goals.push_back(readGoal(scene.goals(i), i, scene.goals_size(), !model.disk_robot));
  }
  return model;
}

TreeModel readTree(const v1::PathTree& tree, bool has_yaw) {
  TreeModel model;
  const int node_count = tree.nodes_size();
  const int hypothesis_count = std::max(tree.hypothesis_names_size(), tree.trajectories_size());
  for (int h = 0; h < hypothesis_count; ++h) {
    model.names.push_back(h < tree.hypothesis_names_size() ? tree.hypothesis_names(h) : "");
  }
  model.trajectory_of.assign(static_cast<std::size_t>(hypothesis_count), -1);
  model.unsolved.assign(static_cast<std::size_t>(hypothesis_count), false);
  for (int k = 0; k < node_count; ++k) {
    model.nodes.push_back(
        readNode(tree.nodes(k), fieldItem("tree.nodes", k), node_count, hypothesis_count, has_yaw));
  }
  for (int i = 0; i < tree.trajectories_size(); ++i) {
    const v1::HypothesisTrajectory& t = tree.trajectories(i);
    const std::string field = fieldItem("tree.trajectories", i);
    requireIndex(t.hypothesis(), 0, hypothesis_count, field + ".hypothesis", "hypotheses");
    if (node_count > 0) requireIndex(t.leaf(), 0, node_count, field + ".leaf", "nodes");
    TrajectoryModel tm;
    tm.hypothesis = t.hypothesis();
    tm.solved = t.solved();
    tm.cost = finite(t.cost(), field + ".cost");
    tm.leaf = t.leaf();
    tm.waypoints = readPath(t.waypoints(), field + ".waypoints", has_yaw);
    const auto h = static_cast<std::size_t>(tm.hypothesis);
    if (model.trajectory_of[h] < 0) model.trajectory_of[h] = i;
    if (!tm.solved) model.unsolved[h] = true;
    if (model.names[h].empty()) model.names[h] = t.name();
    model.trajectories.push_back(std::move(tm));
  }
  for (std::size_t h = 0; h < model.names.size(); ++h) {
    if (model.names[h].empty()) model.names[h] = "hypothesis " + std::to_string(h);
  }
  for (int k = 0; k < node_count; ++k) {
    NodeModel& node = model.nodes[static_cast<std::size_t>(k)];
    if (node.kind == v1::PathTreeNode::UNSOLVED) {
      for (int h : node.belief) model.unsolved[static_cast<std::size_t>(h)] = true;
    }
    // A node without its own path moves straight from its parent.
    const int parent = tree.nodes(k).parent();
    if (node.path.empty() && parent >= 0) {
      node.path = {model.nodes[static_cast<std::size_t>(parent)].pose.position, node.pose.position};
    }
    for (int child : node.children) {
      for (const auto& seen : tree.nodes(child).outcome()) {
        if (std::find(node.looks_at.begin(), node.looks_at.end(), seen.object()) ==
            node.looks_at.end()) {
          node.looks_at.push_back(seen.object());
        }
      }
    }
  }
  model.expected_cost = finite(tree.expected_cost(), "tree.expected_cost");
  model.solved_probability = finite(tree.solved_probability(), "tree.solved_probability");
  return model;
}

std::string costText(const TreeModel& tree, int h) {
  const int t = tree.trajectory_of[static_cast<std::size_t>(h)];
  const bool unsolved = tree.unsolved[static_cast<std::size_t>(h)];
  if (t < 0) return unsolved ? "unsolved" : "";
  const std::string cost =
      formatNumber("%.2f", tree.trajectories[static_cast<std::size_t>(t)].cost);
  return unsolved ? "unsolved, " + cost + " so far" : "cost " + cost;
}

}  // namespace pto::client::internal
