#include "pto/client/tree_picture.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <cairo-svg.h>
#include <cairo.h>

namespace pto::client {
namespace {

using google::protobuf::RepeatedField;

// ---- Defaults documented in proto/pto/v1/scene.proto ------------------------------------------
constexpr double kDefaultBoundLow = -1.0;
constexpr double kDefaultBoundHigh = 1.0;
constexpr double kDefaultFovDeg = 45.0;
constexpr double kDefaultFar = 8.0;
constexpr double kDefaultDiskRadius = 0.2;
constexpr double kDefaultBoxLength = 0.5;
constexpr double kDefaultBoxWidth = 0.3;
constexpr double kDefaultPositionTolerance = 0.1;

// ---- The picture's own constants -----------------------------------------------------------------
// Sizes are pixels at the reference width and scale with the picture's width.
constexpr int kMinWidthPx = 200;
constexpr int kMaxWidthPx = 8000;
constexpr double kReferenceWidthPx = 1200.0;
constexpr double kMinScale = 0.6;           // below this, text would be unreadable
constexpr double kViewPadding = 0.04;       // margin around the bounds, fraction of the larger side
constexpr double kMaxMapAspect = 2.0;       // the map is at most this many times taller than wide
constexpr double kStrandWidth = 2.6;        // one hypothesis' line
constexpr double kMinStrandWidth = 1.0;     // thinner than this: a shared band shows no colours
constexpr double kMaxBandWidth = 22.0;      // a band of shared hypotheses
constexpr double kCasingWidth = 1.3;        // dark edge of a shared band, white halo of a single one
constexpr double kFontLabel = 12.0;
constexpr double kFontLegend = 13.0;
constexpr double kFontTick = 11.0;
constexpr double kFontTitle = 20.0;
constexpr int kMaxLabelLines = 6;           // a leaf label lists at most this many hypotheses
constexpr double kMergeDistance = 14.0;     // leaves closer than this share one label
constexpr double kMaxFovTan = 50.0;         // fields of view close to 180 degrees are cut
constexpr int kRimSamples = 32;             // points per end of a tilted cylinder
constexpr std::size_t kMaxLabelChars = 80;

struct Rgb {
  double r = 0.0;
  double g = 0.0;
  double b = 0.0;
};

constexpr Rgb hexColour(unsigned hex) {
  return {((hex >> 16) & 0xffu) / 255.0, ((hex >> 8) & 0xffu) / 255.0, (hex & 0xffu) / 255.0};
}

// Hypotheses: Tableau 10 without its grey (grey is for obstacles), the yellow darkened a little.
constexpr Rgb kHypothesisPalette[] = {
    hexColour(0x4e79a7), hexColour(0xf28e2b), hexColour(0xe15759),
    hexColour(0x76b7b2), hexColour(0x59a14f), hexColour(0xd7b335),
    hexColour(0xb07aa1), hexColour(0xff9da7), hexColour(0x9c755f)};
// Uncertain objects: darker hues, so that filled solids do not read as trajectories.
constexpr Rgb kObjectPalette[] = {hexColour(0x7b3294), hexColour(0x00807a), hexColour(0xc51b7d),
                                  hexColour(0x8c6d1f), hexColour(0x2c5fa8), hexColour(0xd95f0e)};
constexpr Rgb kWhite = hexColour(0xffffff);
constexpr Rgb kMapBackground = hexColour(0xfcfcfc);
constexpr Rgb kGrid = hexColour(0xe3e3e3);
constexpr Rgb kObstacleFill = hexColour(0x9a9a9a);
constexpr Rgb kObstacleEdge = hexColour(0x5c5c5c);
constexpr Rgb kBoundsEdge = hexColour(0x8a8a8a);
constexpr Rgb kSharedBand = hexColour(0x2b2b2b);
constexpr Rgb kInk = hexColour(0x1e1e1e);
constexpr Rgb kMutedInk = hexColour(0x6a6a6a);
constexpr Rgb kGoalColour = hexColour(0x1a7f37);
constexpr Rgb kFovFill = hexColour(0xf2b705);
constexpr Rgb kFovEdge = hexColour(0xc99400);
constexpr Rgb kUnsolvedColour = hexColour(0xd62728);
constexpr Rgb kLegendFill = hexColour(0xf6f6f6);
constexpr Rgb kLegendEdge = hexColour(0xc8c8c8);

template <typename T, std::size_t N>
const T& cycled(const T (&palette)[N], std::size_t i) {
  return palette[i % N];
}

// ---- Input checks --------------------------------------------------------------------------------

[[noreturn]] void throwInvalid(const std::string& field, const std::string& message) {
  throw std::invalid_argument(field + ": " + message);
}

double finite(double value, const std::string& field) {
  if (!std::isfinite(value)) throwInvalid(field, "not a finite number");
  return value;
}

std::string indexed(const std::string& field, int i) {
  return field + "[" + std::to_string(i) + "]";
}

void requireIndex(int index, int low, int count, const std::string& field, const char* what) {
  if (index < low || index >= count) {
    throwInvalid(field, "index " + std::to_string(index) + " out of range (" +
                            std::to_string(count) + " " + what + ")");
  }
}

// ---- Geometry ------------------------------------------------------------------------------------

struct Point {
  double x = 0.0;
  double y = 0.0;
};

Point operator+(Point a, Point b) { return {a.x + b.x, a.y + b.y}; }
Point operator-(Point a, Point b) { return {a.x - b.x, a.y - b.y}; }
Point operator*(Point a, double k) { return {a.x * k, a.y * k}; }
double dot(Point a, Point b) { return a.x * b.x + a.y * b.y; }
double norm(Point a) { return std::hypot(a.x, a.y); }
Point rotated(Point p, double angle) {
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  return {c * p.x - s * p.y, s * p.x + c * p.y};
}
Point direction(double angle) { return {std::cos(angle), std::sin(angle)}; }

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

// A solid's footprint: a circle or a convex polygon, world coordinates.
struct Outline {
  bool circle = false;
  Point centre;
  double radius = 0.0;
  std::vector<Point> polygon;
};

Outline circleOutline(Point centre, double radius) {
  Outline outline;
  outline.circle = true;
  outline.centre = centre;
  outline.radius = radius;
  return outline;
}

// Nothing when the solid has no shape.
std::optional<Outline> solidOutline(const v1::Solid& solid, const std::string& field) {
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
      for (int i = 0; i < kRimSamples; ++i) {
        const Point c = direction(2.0 * M_PI * i / kRimSamples) * radius;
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

// ---- The scene and the tree, checked and in world coordinates ------------------------------------

struct WorldRect {
  double x_min = 0.0;
  double x_max = 0.0;
  double y_min = 0.0;
  double y_max = 0.0;
  [[nodiscard]] double width() const { return x_max - x_min; }
  [[nodiscard]] double height() const { return y_max - y_min; }
};

struct Pose2 {
  Point position;
  std::optional<double> yaw;
};

Pose2 configurationPose(const RepeatedField<double>& values, const std::string& field,
                        bool has_yaw) {
  if (values.size() < 2) {
    throwInvalid(field, "a configuration needs at least 2 coordinates (x, y), got " +
                            std::to_string(values.size()));
  }
  for (int i = 0; i < values.size(); ++i) finite(values[i], indexed(field, i));
  Pose2 pose{{values[0], values[1]}, std::nullopt};
  if (has_yaw && values.size() >= 3) pose.yaw = values[2];
  return pose;
}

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

struct ObjectModel {
  struct State {
    std::string name;
    std::vector<Outline> solids;
  };
  std::string id;
  Rgb hue;
  std::vector<State> states;
  std::optional<Outline> probe;
};

struct GoalModel {
  std::string label;
  bool is_box = false;
  Pose2 centre;  // pose region
  double radius = 0.0;
  Point low;  // box region
  Point high;
};

struct SceneModel {
  std::string id;
  WorldRect bounds;
  bool disk_robot = false;
  // Footprint, robot frame.
  bool disk_footprint = true;
  double footprint_radius = kDefaultDiskRadius;
  Point footprint_size{kDefaultBoxLength, kDefaultBoxWidth};
  Point footprint_offset;
  // Camera.
  Point camera_position;  // robot frame
  double camera_yaw = 0.0;
  double half_fov = 0.5 * kDefaultFovDeg * M_PI / 180.0;
  double far = kDefaultFar;
  std::vector<Outline> obstacles;
  std::vector<ObjectModel> objects;
  std::optional<Pose2> start;
  std::vector<GoalModel> goals;
};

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

void readRobot(const v1::Robot& robot, SceneModel& model) {
  model.bounds = readBounds(robot.bounds());
  model.disk_robot = robot.kind() == v1::Robot::DISK;
  const v1::Footprint& footprint = robot.footprint();
  const std::string field = "scene.robot.footprint";
  if (footprint.has_box()) {
    model.disk_footprint = false;
    if (footprint.box().has_size()) {
      model.footprint_size = {
          std::abs(finite(footprint.box().size().x(), field + ".box.size.x")),
          std::abs(finite(footprint.box().size().y(), field + ".box.size.y"))};
    }
  } else if (footprint.has_disk() && footprint.disk().has_radius()) {
    model.footprint_radius = std::abs(finite(footprint.disk().radius(), field + ".disk.radius"));
  }
  model.footprint_offset = {finite(footprint.offset().x(), field + ".offset.x"),
                            finite(footprint.offset().y(), field + ".offset.y")};

  const v1::Camera& camera = robot.camera();
  const std::string camera_field = "scene.robot.camera";
  const PlanarFrame mount(camera.mount(), camera_field + ".mount");
  model.camera_position = mount.origin();
  model.camera_yaw = camera.mount().yaw();
  const double fov = optionalField(camera.has_horizontal_fov_deg(), camera.horizontal_fov_deg(),
                                   kDefaultFovDeg, camera_field + ".horizontal_fov_deg");
  if (!(fov > 0.0 && fov < 180.0)) {
    throwInvalid(camera_field + ".horizontal_fov_deg", "must be in (0, 180) degrees");
  }
  model.half_fov = 0.5 * fov * M_PI / 180.0;
  model.far = optionalField(camera.has_far(), camera.far(), kDefaultFar, camera_field + ".far");
  if (!(model.far > 0.0)) throwInvalid(camera_field + ".far", "must be positive");
}

std::string goalLabel(const v1::Goal& goal, int index, int goal_count) {
  std::string label = goal.name();
  if (label.empty()) label = goal_count > 1 ? "goal " + std::to_string(index + 1) : "goal";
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
  const std::string field = indexed("scene.goals", index);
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
    model.radius = std::abs(optionalField(pose.has_position_tolerance(), pose.position_tolerance(),
                                          kDefaultPositionTolerance,
                                          field + ".pose.position_tolerance"));
  }
  return model;
}

SceneModel readScene(const v1::Scene& scene) {
  SceneModel model;
  model.id = scene.id();
  readRobot(scene.robot(), model);
  for (int i = 0; i < scene.obstacles_size(); ++i) {
    if (auto outline = solidOutline(scene.obstacles(i), indexed("scene.obstacles", i))) {
      model.obstacles.push_back(std::move(*outline));
    }
  }
  for (int i = 0; i < scene.objects_size(); ++i) {
    const v1::UncertainObject& object = scene.objects(i);
    const std::string field = indexed("scene.objects", i);
    ObjectModel o;
    o.id = object.id();
    o.hue = cycled(kObjectPalette, static_cast<std::size_t>(i));
    for (int j = 0; j < object.states_size(); ++j) {
      ObjectModel::State state;
      state.name = object.states(j).name();
      for (int k = 0; k < object.states(j).solids_size(); ++k) {
        const std::string solid_field = indexed(indexed(field + ".states", j) + ".solids", k);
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

struct NodeModel {
  v1::PathTreeNode::Kind kind = v1::PathTreeNode::KIND_UNSPECIFIED;
  Pose2 pose;
  std::vector<Point> path;  // from the parent; fewer than 2 points: no motion
  std::vector<int> belief;  // sorted hypothesis indices
  std::vector<int> children;
  std::vector<std::string> looks_at;  // observation nodes: the objects their outcomes name
};

struct TrajectoryModel {
  int hypothesis = 0;
  bool solved = false;
  double cost = 0.0;
  int leaf = -1;
  std::vector<Point> waypoints;
};

struct TreeModel {
  std::vector<std::string> names;  // by hypothesis
  std::vector<NodeModel> nodes;
  std::vector<TrajectoryModel> trajectories;
  std::vector<int> trajectory_of;  // by hypothesis: index in trajectories, -1 when none
  std::vector<bool> unsolved;      // by hypothesis
  double expected_cost = 0.0;
  double solved_probability = 0.0;
};

std::vector<Point> readPath(const google::protobuf::RepeatedPtrField<v1::Configuration>& path,
                            const std::string& field, bool has_yaw) {
  std::vector<Point> points;
  for (int j = 0; j < path.size(); ++j) {
    points.push_back(
        configurationPose(path[j].values(), indexed(field, j) + ".values", has_yaw).position);
  }
  return points;
}

NodeModel readNode(const v1::PathTreeNode& node, const std::string& field, int node_count,
                   int hypothesis_count, bool has_yaw) {
  NodeModel model;
  model.kind = node.kind();
  model.pose = configurationPose(node.configuration().values(), field + ".configuration.values",
                                 has_yaw);
  requireIndex(node.parent(), -1, node_count, field + ".parent", "nodes");
  for (int j = 0; j < node.children_size(); ++j) {
    requireIndex(node.children(j), 1, node_count, indexed(field + ".children", j), "nodes");
    model.children.push_back(node.children(j));
  }
  for (int j = 0; j < node.belief_size(); ++j) {
    requireIndex(node.belief(j), 0, hypothesis_count, indexed(field + ".belief", j),
                 "hypotheses");
    model.belief.push_back(node.belief(j));
  }
  std::sort(model.belief.begin(), model.belief.end());
  model.belief.erase(std::unique(model.belief.begin(), model.belief.end()), model.belief.end());
  model.path = readPath(node.path(), field + ".path", has_yaw);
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
    model.nodes.push_back(readNode(tree.nodes(k), indexed("tree.nodes", k), node_count,
                                   hypothesis_count, has_yaw));
  }
  for (int i = 0; i < tree.trajectories_size(); ++i) {
    const v1::HypothesisTrajectory& t = tree.trajectories(i);
    const std::string field = indexed("tree.trajectories", i);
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
      node.path = {model.nodes[static_cast<std::size_t>(parent)].pose.position,
                   node.pose.position};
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

Rgb hypothesisColour(int h) { return cycled(kHypothesisPalette, static_cast<std::size_t>(h)); }

// ---- Text ----------------------------------------------------------------------------------------

void setFont(cairo_t* cr, double size, bool bold = false) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}

double textWidth(cairo_t* cr, const std::string& text) {
  cairo_text_extents_t extents;
  cairo_text_extents(cr, text.c_str(), &extents);
  return extents.x_advance;
}

// Drops characters (whole UTF-8 sequences) from the end until the text fits, marking the cut.
std::string fitText(cairo_t* cr, std::string text, double max_width) {
  if (text.size() > kMaxLabelChars) text.resize(kMaxLabelChars);
  static const std::string kEllipsis = "\xe2\x80\xa6";
  bool cut = text.size() == kMaxLabelChars;
  while (!text.empty() && textWidth(cr, cut ? text + kEllipsis : text) > max_width) {
    text.pop_back();
    while (!text.empty() && (static_cast<unsigned char>(text.back()) & 0xc0u) == 0x80u) {
      text.pop_back();
    }
    cut = true;
  }
  // A cut may leave the lead byte of a sequence without its continuation bytes.
  if (cut && !text.empty() && (static_cast<unsigned char>(text.back()) & 0x80u) != 0) {
    text.pop_back();
  }
  return cut ? text + kEllipsis : text;
}

// ---- Layout --------------------------------------------------------------------------------------

struct PxRect {
  double x = 0.0;
  double y = 0.0;
  double w = 0.0;
  double h = 0.0;
  [[nodiscard]] double right() const { return x + w; }
  [[nodiscard]] double bottom() const { return y + h; }
  [[nodiscard]] double overlap(const PxRect& o) const {
    const double dx = std::min(right(), o.right()) - std::max(x, o.x);
    const double dy = std::min(bottom(), o.bottom()) - std::max(y, o.y);
    return dx > 0 && dy > 0 ? dx * dy : 0.0;
  }
  [[nodiscard]] bool contains(const PxRect& o) const {
    return o.x >= x && o.y >= y && o.right() <= right() && o.bottom() <= bottom();
  }
};

// World metres to picture pixels (y down).
struct Transform {
  double ppm = 1.0;  // pixels per metre
  double left = 0.0;
  double top = 0.0;
  double x_min = 0.0;
  double y_max = 0.0;
  [[nodiscard]] Point operator()(Point w) const {
    return {left + (w.x - x_min) * ppm, top + (y_max - w.y) * ppm};
  }
};

enum class Swatch {
  kNone, kObstacle, kBounds, kState, kProbe, kStart, kGoal, kHypothesis, kShared, kObservation,
  kFov
};

struct LegendItem {
  Swatch swatch = Swatch::kNone;
  std::string text;
  Rgb colour;
  int style = 0;  // kState: the state's index
  bool dashed = false;
};

struct LegendSection {
  std::string heading;
  std::vector<LegendItem> items;
};

struct PlacedText {
  std::string text;
  double x = 0.0;  // left end of the baseline
  double y = 0.0;
};

struct LegendLayout {
  PxRect box;
  std::vector<PlacedText> headings;
  std::vector<std::pair<LegendItem, PxRect>> items;  // the swatch's rectangle; text to its right
};

std::vector<LegendSection> legendSections(const SceneModel& scene, const TreeModel* tree,
                                          const PictureOptions& options) {
  LegendSection s;
  s.heading = scene.id.empty() ? "scene" : "scene " + scene.id;
  if (!scene.obstacles.empty()) s.items.push_back({Swatch::kObstacle, "static obstacle", {}, 0, false});
  s.items.push_back({Swatch::kBounds, "robot bounds", {}, 0, false});
  for (const ObjectModel& object : scene.objects) {
    for (std::size_t j = 0; j < object.states.size(); ++j) {
      const auto& state = object.states[j];
      const bool empty = state.solids.empty();
      s.items.push_back({empty ? Swatch::kNone : Swatch::kState,
                         object.id + ": " + state.name + (empty ? " (nothing there)" : ""),
                         object.hue, static_cast<int>(j), false});
    }
    if (object.probe) s.items.push_back({Swatch::kProbe, object.id + ": probe", object.hue, 0, false});
  }
  if (scene.start) s.items.push_back({Swatch::kStart, "start", {}, 0, false});
  if (!scene.goals.empty()) s.items.push_back({Swatch::kGoal, "goal region", {}, 0, false});
  std::vector<LegendSection> sections{s};
  if (tree == nullptr) return sections;

  LegendSection t;
  t.heading = "path tree: expected cost " + formatNumber("%.2f", tree->expected_cost) +
              ", solved probability " + formatNumber("%.3g", tree->solved_probability);
  for (std::size_t h = 0; h < tree->names.size(); ++h) {
    const int hi = static_cast<int>(h);
    const std::string cost = costText(*tree, hi);
    t.items.push_back({Swatch::kHypothesis, tree->names[h] + (cost.empty() ? "" : "   " + cost),
                       hypothesisColour(hi), 0, tree->unsolved[h]});
  }
  const auto has = [&](auto predicate) {
    return std::any_of(tree->nodes.begin(), tree->nodes.end(), predicate);
  };
  if (has([](const NodeModel& n) { return n.belief.size() > 1 && n.path.size() > 1; })) {
    t.items.push_back({Swatch::kShared, "shared by several hypotheses", {}, 0, false});
  }
  if (has([](const NodeModel& n) { return n.kind == v1::PathTreeNode::OBSERVATION; })) {
    t.items.push_back({Swatch::kObservation, "observation", {}, 0, false});
    if (options.show_fov) t.items.push_back({Swatch::kFov, "camera field of view", {}, 0, false});
  }
  sections.push_back(t);
  return sections;
}

struct Layout {
  double s = 1.0;  // scale of the reference sizes
  int width = 0;
  int height = 0;
  WorldRect view;
  PxRect map;
  Transform to_px;
  double ticks_baseline = 0.0;  // x tick labels under the map
  double scale_bar_y = 0.0;
  double title_baseline = 0.0;
  LegendLayout legend;
};

LegendLayout layoutLegend(cairo_t* measure, const std::vector<LegendSection>& sections,
                          double left, double top, double width, double s) {
  const double padding = 10 * s;
  const double row = 19 * s;
  const double swatch_w = 28 * s;
  const double swatch_h = 12 * s;
  const double text_gap = 8 * s;
  const double column_gap = 22 * s;
  const double inner = width - 2 * padding;
  LegendLayout legend;
  double y = top + padding;
  for (const LegendSection& section : sections) {
    setFont(measure, kFontLegend * s, true);
    legend.headings.push_back({fitText(measure, section.heading, inner), left + padding,
                               y + 0.8 * row});
    y += row;
    setFont(measure, kFontLegend * s);
    double text_w = 0.0;
    for (const LegendItem& item : section.items) text_w = std::max(text_w, textWidth(measure, item.text));
    const double max_text = inner - swatch_w - text_gap;
    const double column = swatch_w + text_gap + std::min(text_w, max_text) + column_gap;
    const int n = static_cast<int>(section.items.size());
    const int columns =
        std::clamp(static_cast<int>((inner + column_gap) / column), 1, std::max(n, 1));
    const int rows = (n + columns - 1) / columns;
    for (int i = 0; i < n; ++i) {
      LegendItem item = section.items[static_cast<std::size_t>(i)];
      item.text = fitText(measure, item.text, max_text);
      const PxRect swatch{left + padding + (i / rows) * column,
                          y + (i % rows) * row + 0.5 * (row - swatch_h), swatch_w, swatch_h};
      legend.items.emplace_back(std::move(item), swatch);
    }
    y += rows * row + 0.5 * row;
  }
  legend.box = {left, top, width, y - top + padding - 0.5 * row};
  return legend;
}

Layout computeLayout(const SceneModel& scene, const std::vector<LegendSection>& legend,
                     const PictureOptions& options, cairo_t* measure) {
  Layout layout;
  layout.width = options.width_px;
  const double s = std::max(kMinScale, options.width_px / kReferenceWidthPx);
  layout.s = s;
  const double pad = kViewPadding * std::max(scene.bounds.width(), scene.bounds.height());
  layout.view = {scene.bounds.x_min - pad, scene.bounds.x_max + pad, scene.bounds.y_min - pad,
                 scene.bounds.y_max + pad};
  const double margin_left = 48 * s;
  const double margin_right = 18 * s;
  layout.title_baseline = 32 * s;
  const double top = options.title.empty() ? 16 * s : 48 * s;
  const double available = options.width_px - margin_left - margin_right;
  double ppm = available / layout.view.width();
  if (layout.view.height() * ppm > kMaxMapAspect * options.width_px) {
    ppm = kMaxMapAspect * options.width_px / layout.view.height();
  }
  const double map_w = layout.view.width() * ppm;
  layout.map = {margin_left + 0.5 * (available - map_w), top, map_w, layout.view.height() * ppm};
  layout.to_px = {ppm, layout.map.x, layout.map.y, layout.view.x_min, layout.view.y_max};
  layout.ticks_baseline = layout.map.bottom() + 16 * s;
  layout.scale_bar_y = layout.ticks_baseline + 18 * s;
  layout.legend = layoutLegend(measure, legend, margin_right, layout.scale_bar_y + 28 * s,
                               options.width_px - 2 * margin_right, s);
  layout.height = static_cast<int>(std::ceil(layout.legend.box.bottom() + 14 * s));
  return layout;
}

// The smallest of 1, 2, 5 times a power of ten that is at least `x`.
double niceAtLeast(double x) {
  const double magnitude = std::pow(10.0, std::floor(std::log10(x)));
  for (const double f : {1.0, 2.0, 5.0}) {
    if (f * magnitude >= x * (1 - 1e-9)) return f * magnitude;
  }
  return 10 * magnitude;
}

// The largest of 1, 2, 5 times a power of ten that is at most `x`.
double niceAtMost(double x) {
  const double magnitude = std::pow(10.0, std::floor(std::log10(x)));
  for (const double f : {5.0, 2.0}) {
    if (f * magnitude <= x * (1 + 1e-9)) return f * magnitude;
  }
  return magnitude;
}

std::string metresText(double v) { return formatNumber("%g", std::abs(v) < 1e-9 ? 0.0 : v); }

// Offsets a polyline sideways by `d` pixels (positive: to the left of its direction), with mitred
// corners limited to 3 times the offset. Consecutive repeated points must have been removed.
std::vector<Point> offsetPolyline(const std::vector<Point>& points, double d) {
  if (points.size() < 2 || d == 0.0) return points;
  const auto normal = [&](std::size_t i) {  // left normal of segment i -> i + 1
    const Point t = points[i + 1] - points[i];
    return Point{t.y, -t.x} * (1.0 / norm(t));  // y grows downwards in the picture
  };
  std::vector<Point> out;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Point before = normal(i == 0 ? 0 : i - 1);
    const Point after = normal(i + 1 == points.size() ? i - 1 : i);
    Point m = before + after;
    const double length = norm(m);
    m = length < 1e-9 ? before : m * (1.0 / length);
    const double along = dot(m, before);
    out.push_back(points[i] + m * (d / std::max(along, 1.0 / 3.0)));
  }
  return out;
}

std::vector<Point> withoutRepeats(const std::vector<Point>& points) {
  std::vector<Point> out;
  for (const Point& p : points) {
    if (out.empty() || norm(p - out.back()) > 0.25) out.push_back(p);
  }
  return out;
}

// ---- Drawing -------------------------------------------------------------------------------------

struct ShapeStyle {
  Rgb fill;
  double fill_alpha = 0.0;  // 0: not filled
  Rgb stroke;
  double stroke_alpha = 1.0;
  double width = 1.0;         // reference pixels
  std::vector<double> dash;   // reference pixels; empty: solid
  bool hatch = false;
};

ShapeStyle obstacleStyle() { return {kObstacleFill, 1.0, kObstacleEdge, 1.0, 1.0, {}, false}; }
ShapeStyle boundsStyle() { return {kWhite, 0.0, kBoundsEdge, 1.0, 1.4, {7, 4}, false}; }
ShapeStyle probeStyle(Rgb hue) { return {hue, 0.07, hue, 0.55, 1.0, {1.5, 2.5}, false}; }
ShapeStyle fovStyle() { return {kFovFill, 0.13, kFovEdge, 0.55, 1.0, {}, false}; }
ShapeStyle goalStyle() { return {kGoalColour, 0.15, kGoalColour, 1.0, 2.0, {}, false}; }

// One style per state of an uncertain object: filled, dashed, dotted, hatched, then again.
ShapeStyle stateStyle(Rgb hue, int state) {
  switch (state % 4) {
    case 0:
      return {hue, 0.85, hue, 1.0, 1.2, {}, false};
    case 1:
      return {hue, 0.16, hue, 1.0, 1.8, {5, 3}, false};
    case 2:
      return {hue, 0.0, hue, 1.0, 1.8, {1.2, 2.6}, false};
    default:
      return {hue, 0.0, hue, 1.0, 1.0, {}, true};
  }
}

struct LabelLine {
  std::string text;
  std::optional<Rgb> swatch;
  bool dashed = false;
};

struct Label {
  Point anchor;  // pixels
  std::vector<LabelLine> lines;
};

struct SurfaceDeleter {
  void operator()(cairo_surface_t* surface) const { cairo_surface_destroy(surface); }
};
struct ContextDeleter {
  void operator()(cairo_t* cr) const { cairo_destroy(cr); }
};
using SurfacePtr = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using ContextPtr = std::unique_ptr<cairo_t, ContextDeleter>;

class Painter {
 public:
  Painter(cairo_t* cr, const Layout& layout, const PictureOptions& options)
      : cr_(cr), layout_(layout), options_(options), s_(layout.s) {}

  void draw(const SceneModel& scene, const TreeModel* tree) {
    setColour(kWhite);
    cairo_paint(cr_);
    drawMap(scene, tree);
    drawLabels(scene, tree);
    drawTicksAndScaleBar();
    if (!options_.title.empty()) {
      setFont(cr_, kFontTitle * s_, true);
      setColour(kInk);
      const std::string title = fitText(cr_, options_.title, layout_.width - 2 * layout_.map.x);
      showText(title, layout_.map.x, layout_.title_baseline);
    }
    drawLegend();
  }

 private:
  [[nodiscard]] double px(double reference) const { return reference * s_; }
  [[nodiscard]] Point toPx(Point world) const { return layout_.to_px(world); }

  void setColour(Rgb c, double alpha = 1.0) { cairo_set_source_rgba(cr_, c.r, c.g, c.b, alpha); }

  void showText(const std::string& text, double x, double y) {
    cairo_move_to(cr_, x, y);
    cairo_show_text(cr_, text.c_str());
  }

  void polylinePath(const std::vector<Point>& points) {
    cairo_new_path(cr_);
    for (const Point& p : points) cairo_line_to(cr_, p.x, p.y);
  }

  void outlinePath(const Outline& outline) {
    cairo_new_path(cr_);
    if (outline.circle) {
      const Point c = toPx(outline.centre);
      cairo_arc(cr_, c.x, c.y, std::max(outline.radius * layout_.to_px.ppm, 0.5), 0, 2 * M_PI);
      return;
    }
    for (const Point& p : outline.polygon) {
      const Point q = toPx(p);
      cairo_line_to(cr_, q.x, q.y);
    }
    cairo_close_path(cr_);
  }

  void setDash(const std::vector<double>& dash) {
    std::vector<double> scaled;
    for (double d : dash) scaled.push_back(px(d));
    cairo_set_dash(cr_, scaled.data(), static_cast<int>(scaled.size()), 0);
  }

  void strokeLine(Rgb colour, double width, const std::vector<double>& dash = {}) {
    setColour(colour);
    cairo_set_line_width(cr_, px(width));
    setDash(dash);
    cairo_stroke(cr_);
    setDash({});
  }

  // Fills, hatches and strokes the current path, consuming it.
  void paintShape(const ShapeStyle& style) {
    cairo_path_t* path = cairo_copy_path(cr_);
    if (style.fill_alpha > 0.0) {
      setColour(style.fill, style.fill_alpha);
      cairo_fill_preserve(cr_);
    }
    if (style.hatch) {
      double x1 = 0, y1 = 0, x2 = 0, y2 = 0;
      cairo_path_extents(cr_, &x1, &y1, &x2, &y2);
      cairo_save(cr_);
      cairo_clip(cr_);
      for (double x = x1 - (y2 - y1); x < x2; x += px(5)) {
        cairo_move_to(cr_, x, y2);
        cairo_line_to(cr_, x + (y2 - y1), y1);
      }
      setColour(style.stroke);
      cairo_set_line_width(cr_, px(1));
      cairo_stroke(cr_);
      cairo_restore(cr_);
      cairo_new_path(cr_);
      cairo_append_path(cr_, path);
    }
    setColour(style.stroke, style.stroke_alpha);
    cairo_set_line_width(cr_, px(style.width));
    setDash(style.dash);
    cairo_stroke(cr_);
    setDash({});
    cairo_path_destroy(path);
  }

  // A heading arrow from `from` (pixels) along the world angle `yaw`.
  void arrow(Point from, double yaw, double length, Rgb colour) {
    const Point d{std::cos(yaw), -std::sin(yaw)};
    const Point tip = from + d * length;
    cairo_new_path(cr_);
    cairo_move_to(cr_, from.x, from.y);
    cairo_line_to(cr_, tip.x, tip.y);
    strokeLine(colour, 2.0);
    const Point side{-d.y, d.x};
    const Point back = tip - d * px(7);
    cairo_new_path(cr_);
    cairo_move_to(cr_, tip.x, tip.y);
    cairo_line_to(cr_, back.x + side.x * px(3.5), back.y + side.y * px(3.5));
    cairo_line_to(cr_, back.x - side.x * px(3.5), back.y - side.y * px(3.5));
    cairo_close_path(cr_);
    setColour(colour);
    cairo_fill(cr_);
  }

  void startMarker(Point c, std::optional<double> yaw, double arrow_length) {
    if (yaw) arrow(c, *yaw, arrow_length, kInk);
    cairo_new_path(cr_);
    cairo_arc(cr_, c.x, c.y, px(4.5), 0, 2 * M_PI);
    setColour(kInk);
    cairo_fill_preserve(cr_);
    strokeLine(kWhite, 1.2);
  }

  void goalMarker(Point c, double radius) {
    cairo_new_path(cr_);
    cairo_arc(cr_, c.x, c.y, std::max(radius, px(5)), 0, 2 * M_PI);
    paintShape(goalStyle());
    const double r = px(4);
    cairo_new_path(cr_);
    cairo_move_to(cr_, c.x - r, c.y);
    cairo_line_to(cr_, c.x + r, c.y);
    cairo_move_to(cr_, c.x, c.y - r);
    cairo_line_to(cr_, c.x, c.y + r);
    strokeLine(kGoalColour, 1.4);
  }

  void observationMarker(Point c) {
    const double r = px(7);
    cairo_new_path(cr_);
    cairo_move_to(cr_, c.x, c.y - r);
    cairo_line_to(cr_, c.x + r, c.y);
    cairo_line_to(cr_, c.x, c.y + r);
    cairo_line_to(cr_, c.x - r, c.y);
    cairo_close_path(cr_);
    setColour(kWhite);
    cairo_fill_preserve(cr_);
    strokeLine(kInk, 1.6);
    cairo_new_path(cr_);
    cairo_arc(cr_, c.x, c.y, px(2.2), 0, 2 * M_PI);
    setColour(kInk);
    cairo_fill(cr_);
  }

  void leafMarker(Point c, bool unsolved) {
    cairo_new_path(cr_);
    if (unsolved) {
      const double r = px(5);
      cairo_move_to(cr_, c.x - r, c.y - r);
      cairo_line_to(cr_, c.x + r, c.y + r);
      cairo_move_to(cr_, c.x + r, c.y - r);
      cairo_line_to(cr_, c.x - r, c.y + r);
      strokeLine(kUnsolvedColour, 2.4);
      return;
    }
    cairo_arc(cr_, c.x, c.y, px(3.5), 0, 2 * M_PI);
    setColour(kInk);
    cairo_fill_preserve(cr_);
    strokeLine(kWhite, 1.0);
  }

  // The camera's view seen from above: apex at the camera, far edge at `far` along the axis.
  void fovPath(Point camera, double yaw, double far_px) {
    const double spread = std::min(std::tan(half_fov_), kMaxFovTan);
    const Point axis{std::cos(yaw), -std::sin(yaw)};
    const Point side{-axis.y, axis.x};
    const Point end = camera + axis * far_px;
    cairo_new_path(cr_);
    cairo_move_to(cr_, camera.x, camera.y);
    cairo_line_to(cr_, end.x + side.x * far_px * spread, end.y + side.y * far_px * spread);
    cairo_line_to(cr_, end.x - side.x * far_px * spread, end.y - side.y * far_px * spread);
    cairo_close_path(cr_);
  }

  void footprintPath(const SceneModel& scene, const Pose2& pose) {
    const double yaw = pose.yaw.value_or(0.0);
    const Point centre = pose.position + rotated(scene.footprint_offset, yaw);
    if (scene.disk_footprint) {
      outlinePath(circleOutline(centre, scene.footprint_radius));
      return;
    }
    Outline box;
    for (const Point corner : {Point{1, 1}, Point{-1, 1}, Point{-1, -1}, Point{1, -1}}) {
      const Point half{corner.x * 0.5 * scene.footprint_size.x,
                       corner.y * 0.5 * scene.footprint_size.y};
      box.polygon.push_back(centre + rotated(half, yaw));
    }
    outlinePath(box);
  }

  void drawMap(const SceneModel& scene, const TreeModel* tree) {
    const PxRect& map = layout_.map;
    cairo_save(cr_);
    cairo_rectangle(cr_, map.x, map.y, map.w, map.h);
    cairo_clip(cr_);
    setColour(kMapBackground);
    cairo_paint(cr_);
    drawGrid();

    const WorldRect& b = scene.bounds;
    outlinePath({false, {}, 0.0, {{b.x_min, b.y_min}, {b.x_max, b.y_min}, {b.x_max, b.y_max},
                                  {b.x_min, b.y_max}}});
    paintShape(boundsStyle());
    for (const ObjectModel& object : scene.objects) {
      if (!object.probe) continue;
      outlinePath(*object.probe);
      paintShape(probeStyle(object.hue));
    }
    half_fov_ = scene.half_fov;
    if (tree != nullptr && options_.show_fov) drawFieldsOfView(scene, *tree);
    for (const Outline& obstacle : scene.obstacles) {
      outlinePath(obstacle);
      paintShape(obstacleStyle());
    }
    for (const ObjectModel& object : scene.objects) {
      for (std::size_t j = 0; j < object.states.size(); ++j) {
        for (const Outline& solid : object.states[j].solids) {
          outlinePath(solid);
          paintShape(stateStyle(object.hue, static_cast<int>(j)));
        }
      }
    }
    for (const GoalModel& goal : scene.goals) {
      if (goal.is_box) {
        const Point a = toPx(goal.low);
        const Point c = toPx(goal.high);
        cairo_new_path(cr_);
        cairo_rectangle(cr_, a.x, c.y, c.x - a.x, a.y - c.y);
        paintShape(goalStyle());
        continue;
      }
      const Point c = toPx(goal.centre.position);
      if (goal.centre.yaw) arrow(c, *goal.centre.yaw, px(20), kGoalColour);
      goalMarker(c, goal.radius * layout_.to_px.ppm);
    }
    if (tree != nullptr) drawTree(*tree);
    if (scene.start) {
      footprintPath(scene, *scene.start);
      paintShape({kWhite, 0.5, kInk, 1.0, 1.2, {}, false});
      startMarker(toPx(scene.start->position), scene.start->yaw, px(26));
    }
    cairo_restore(cr_);
    cairo_new_path(cr_);
    cairo_rectangle(cr_, map.x, map.y, map.w, map.h);
    strokeLine(kMutedInk, 1.0);
  }

  void drawGrid() {
    const WorldRect& v = layout_.view;
    grid_step_ = niceAtLeast(px(55) / layout_.to_px.ppm);
    cairo_new_path(cr_);
    for (double x = std::ceil(v.x_min / grid_step_) * grid_step_; x <= v.x_max; x += grid_step_) {
      const Point p = toPx({x, 0});
      cairo_move_to(cr_, p.x, layout_.map.y);
      cairo_line_to(cr_, p.x, layout_.map.bottom());
    }
    for (double y = std::ceil(v.y_min / grid_step_) * grid_step_; y <= v.y_max; y += grid_step_) {
      const Point p = toPx({0, y});
      cairo_move_to(cr_, layout_.map.x, p.y);
      cairo_line_to(cr_, layout_.map.right(), p.y);
    }
    strokeLine(kGrid, 1.0);
  }

  void drawFieldsOfView(const SceneModel& scene, const TreeModel& tree) {
    for (const NodeModel& node : tree.nodes) {
      if (node.kind != v1::PathTreeNode::OBSERVATION) continue;
      const double yaw = node.pose.yaw.value_or(0.0);
      const Point camera = node.pose.position + rotated(scene.camera_position, yaw);
      fovPath(toPx(camera), yaw + scene.camera_yaw, scene.far * layout_.to_px.ppm);
      paintShape(fovStyle());
    }
  }

  struct Band {
    std::vector<Point> points;  // pixels, no repeats
    std::vector<int> hypotheses;
  };

  [[nodiscard]] double strandWidth(std::size_t count) const {
    return std::min(px(kStrandWidth), px(kMaxBandWidth) / static_cast<double>(std::max<std::size_t>(count, 1)));
  }

  void drawTree(const TreeModel& tree) {
    std::vector<Band> bands;
    const auto addBand = [&](const std::vector<Point>& world, std::vector<int> hypotheses) {
      std::vector<Point> points;
      for (const Point& p : world) points.push_back(toPx(p));
      points = withoutRepeats(points);
      if (points.size() >= 2) bands.push_back({std::move(points), std::move(hypotheses)});
    };
    if (!tree.nodes.empty()) {
      for (const NodeModel& node : tree.nodes) addBand(node.path, node.belief);
    } else {
      for (const TrajectoryModel& t : tree.trajectories) addBand(t.waypoints, {t.hypothesis});
    }
    cairo_set_line_join(cr_, CAIRO_LINE_JOIN_ROUND);
    cairo_set_line_cap(cr_, CAIRO_LINE_CAP_ROUND);
    // White halos under single strands, then dark casings of shared bands, then the strands.
    for (const bool shared : {false, true}) {
      for (const Band& band : bands) {
        if ((band.hypotheses.size() > 1) != shared) continue;
        const double sw = strandWidth(band.hypotheses.size());
        const bool strands = sw >= px(kMinStrandWidth);
        const double width = strands ? sw * static_cast<double>(std::max<std::size_t>(band.hypotheses.size(), 1)) + 2 * px(kCasingWidth)
                                     : px(kMaxBandWidth);
        polylinePath(band.points);
        setColour(shared ? kSharedBand : kWhite);
        cairo_set_line_width(cr_, width);
        cairo_stroke(cr_);
      }
    }
    cairo_set_line_cap(cr_, CAIRO_LINE_CAP_BUTT);
    for (const Band& band : bands) {
      const double sw = strandWidth(band.hypotheses.size());
      if (sw < px(kMinStrandWidth)) continue;
      const double middle = 0.5 * static_cast<double>(band.hypotheses.size() - 1);
      for (std::size_t i = 0; i < band.hypotheses.size(); ++i) {
        const int h = band.hypotheses[i];
        polylinePath(offsetPolyline(band.points, (static_cast<double>(i) - middle) * sw));
        setColour(hypothesisColour(h));
        cairo_set_line_width(cr_, sw);
        if (tree.unsolved[static_cast<std::size_t>(h)]) setDash({5, 3.5});
        cairo_stroke(cr_);
        setDash({});
      }
    }
    cairo_set_line_join(cr_, CAIRO_LINE_JOIN_MITER);
    for (const NodeModel& node : tree.nodes) {
      const Point c = toPx(node.pose.position);
      if (node.kind == v1::PathTreeNode::OBSERVATION) observationMarker(c);
      if (node.kind == v1::PathTreeNode::GOAL || node.kind == v1::PathTreeNode::UNSOLVED) {
        leafMarker(c, node.kind == v1::PathTreeNode::UNSOLVED);
      }
    }
  }

  // The hypotheses a leaf ends: those whose trajectory ends there, else the leaf's belief.
  static std::vector<int> leafHypotheses(const TreeModel& tree, int k) {
    std::vector<int> hypotheses;
    for (const TrajectoryModel& t : tree.trajectories) {
      if (t.leaf == k) hypotheses.push_back(t.hypothesis);
    }
    return hypotheses.empty() ? tree.nodes[static_cast<std::size_t>(k)].belief : hypotheses;
  }

  std::vector<Label> branchLabels(const TreeModel& tree) const {
    std::vector<Label> leaves;
    std::vector<std::vector<int>> leaf_hypotheses;
    std::vector<Label> looks;
    for (std::size_t k = 0; k < tree.nodes.size(); ++k) {
      const NodeModel& node = tree.nodes[k];
      const Point anchor = toPx(node.pose.position);
      if (node.kind == v1::PathTreeNode::OBSERVATION) {
        Label look{anchor, {{node.looks_at.empty() ? "look" : "look: " + joined(node.looks_at, ", "), std::nullopt, false}}};
        const bool repeated = std::any_of(looks.begin(), looks.end(), [&](const Label& other) {
          return other.lines[0].text == look.lines[0].text &&
                 norm(other.anchor - anchor) < px(kMergeDistance);
        });
        if (!repeated) looks.push_back(std::move(look));
        continue;
      }
      if (!node.children.empty() || k == 0) continue;
      const std::vector<int> hypotheses = leafHypotheses(tree, static_cast<int>(k));
      // Leaves at (almost) the same place share a label.
      std::size_t i = 0;
      while (i < leaves.size() && norm(leaves[i].anchor - anchor) >= px(kMergeDistance)) ++i;
      if (i == leaves.size()) {
        leaves.push_back({anchor, {}});
        leaf_hypotheses.emplace_back();
      }
      leaf_hypotheses[i].insert(leaf_hypotheses[i].end(), hypotheses.begin(), hypotheses.end());
    }
    for (std::size_t i = 0; i < leaves.size(); ++i) {
      std::vector<int>& hs = leaf_hypotheses[i];
      std::sort(hs.begin(), hs.end());
      hs.erase(std::unique(hs.begin(), hs.end()), hs.end());
      const std::size_t shown = hs.size() > kMaxLabelLines ? kMaxLabelLines - 1 : hs.size();
      for (std::size_t j = 0; j < shown; ++j) {
        const int h = hs[j];
        const std::string cost = costText(tree, h);
        leaves[i].lines.push_back({tree.names[static_cast<std::size_t>(h)] + (cost.empty() ? "" : "  " + cost),
                                   hypothesisColour(h), tree.unsolved[static_cast<std::size_t>(h)]});
      }
      if (shown < hs.size()) {
        leaves[i].lines.push_back({"and " + std::to_string(hs.size() - shown) + " more", std::nullopt, false});
      }
    }
    leaves.insert(leaves.end(), looks.begin(), looks.end());
    return leaves;
  }

  void drawLabels(const SceneModel& scene, const TreeModel* tree) {
    std::vector<Label> labels;
    if (tree != nullptr && options_.label_branches) labels = branchLabels(*tree);
    if (scene.start) labels.push_back({toPx(scene.start->position), {{"start", std::nullopt, false}}});
    for (const GoalModel& goal : scene.goals) {
      const Point anchor = goal.is_box ? toPx(Point{goal.low.x, goal.high.y})
                                       : toPx(goal.centre.position);
      labels.push_back({anchor, {{goal.label, std::nullopt, false}}});
    }
    // Markers are not to be covered.
    std::vector<PxRect> taken;
    const auto keepFree = [&](Point c, double r) { taken.push_back({c.x - r, c.y - r, 2 * r, 2 * r}); };
    if (tree != nullptr) {
      for (const NodeModel& node : tree->nodes) keepFree(toPx(node.pose.position), px(8));
    }
    if (scene.start) keepFree(toPx(scene.start->position), px(9));
    for (const GoalModel& goal : scene.goals) {
      if (!goal.is_box) keepFree(toPx(goal.centre.position), px(6));
    }
    setFont(cr_, kFontLabel * s_);
    for (const Label& label : labels) placeLabel(label, taken);
  }

  // Puts a label next to its anchor where it fits, nearest first, with a leader line when far.
  void placeLabel(const Label& label, std::vector<PxRect>& taken) {
    const double line_h = px(15.5);
    const double padding = px(4);
    const double swatch_w = px(16);
    const double inner_max = layout_.map.w - 2 * padding - swatch_w - px(6);
    std::vector<std::string> texts;
    double w = 0.0;
    for (const LabelLine& line : label.lines) {
      texts.push_back(fitText(cr_, line.text, inner_max));
      w = std::max(w, textWidth(cr_, texts.back()) + (line.swatch ? swatch_w + px(5) : 0.0));
    }
    w += 2 * padding;
    const double h = static_cast<double>(label.lines.size()) * line_h + 2 * padding - px(3);
    const Point a = label.anchor;
    PxRect best;
    double best_cost = -1.0;
    bool best_far = false;
    const double distances[] = {px(9), px(24), px(44), px(70), px(105), px(150)};
    const Point directions[] = {{1, 0}, {1, -1}, {1, 1}, {-1, 0}, {-1, -1}, {-1, 1}, {0, -1}, {0, 1}};
    for (std::size_t di = 0; di < std::size(distances) && best_cost != 0.0; ++di) {
      for (const Point& d : directions) {
        const double r = distances[di] * (d.x != 0 && d.y != 0 ? 0.75 : 1.0);
        const PxRect box{d.x > 0 ? a.x + r : d.x < 0 ? a.x - r - w : a.x - 0.5 * w,
                         d.y > 0 ? a.y + r : d.y < 0 ? a.y - r - h : a.y - 0.5 * h, w, h};
        double overlap = layout_.map.contains(box) ? 0.0 : 1e9;
        for (const PxRect& t : taken) overlap += box.overlap(t);
        // Nothing fits: the least overlap, nearer first.
        const double cost = overlap == 0.0 ? 0.0 : overlap + static_cast<double>(di);
        if (best_cost < 0.0 || cost < best_cost) {
          best = box;
          best_cost = cost;
          best_far = di > 0;
        }
        if (cost == 0.0) break;
      }
    }
    taken.push_back(best);
    if (best_far) {
      const Point near{std::clamp(a.x, best.x, best.right()), std::clamp(a.y, best.y, best.bottom())};
      cairo_new_path(cr_);
      cairo_move_to(cr_, a.x, a.y);
      cairo_line_to(cr_, near.x, near.y);
      strokeLine(kMutedInk, 0.9);
    }
    cairo_new_path(cr_);
    cairo_rectangle(cr_, best.x, best.y, best.w, best.h);
    paintShape({kWhite, 0.9, kLegendEdge, 1.0, 0.8, {}, false});
    for (std::size_t i = 0; i < label.lines.size(); ++i) {
      const LabelLine& line = label.lines[i];
      const double baseline = best.y + padding + static_cast<double>(i) * line_h + 0.72 * line_h;
      double x = best.x + padding;
      if (line.swatch) {
        cairo_new_path(cr_);
        cairo_move_to(cr_, x, baseline - px(4));
        cairo_line_to(cr_, x + swatch_w, baseline - px(4));
        strokeLine(*line.swatch, 3.0, line.dashed ? std::vector<double>{4, 2.5} : std::vector<double>{});
        x += swatch_w + px(5);
      }
      setColour(kInk);
      showText(texts[i], x, baseline);
    }
  }

  void drawTicksAndScaleBar() {
    const PxRect& map = layout_.map;
    const WorldRect& v = layout_.view;
    setFont(cr_, kFontTick * s_);
    setColour(kMutedInk);
    for (double x = std::ceil(v.x_min / grid_step_) * grid_step_; x <= v.x_max; x += grid_step_) {
      const std::string text = metresText(x);
      showText(text, toPx({x, 0}).x - 0.5 * textWidth(cr_, text), layout_.ticks_baseline);
    }
    for (double y = std::ceil(v.y_min / grid_step_) * grid_step_; y <= v.y_max; y += grid_step_) {
      const std::string text = metresText(y);
      showText(text, map.x - px(5) - textWidth(cr_, text), toPx({0, y}).y + px(4));
    }
    const double metres = niceAtMost(0.22 * map.w / layout_.to_px.ppm);
    const double length = metres * layout_.to_px.ppm;
    const double y = layout_.scale_bar_y;
    cairo_new_path(cr_);
    cairo_rectangle(cr_, map.x, y, 0.5 * length, px(5));
    setColour(kInk);
    cairo_fill(cr_);
    cairo_new_path(cr_);
    cairo_rectangle(cr_, map.x, y, length, px(5));
    strokeLine(kInk, 1.0);
    setFont(cr_, kFontLegend * s_);
    setColour(kInk);
    showText(metresText(metres) + " m", map.x + length + px(8), y + px(6));
    const std::string axes = "x right, y up (metres)";
    showText(axes, map.right() - textWidth(cr_, axes), y + px(6));
  }

  void drawSwatch(const LegendItem& item, const PxRect& r) {
    const Point c{r.x + 0.5 * r.w, r.y + 0.5 * r.h};
    cairo_new_path(cr_);
    switch (item.swatch) {
      case Swatch::kNone:
        return;
      case Swatch::kObstacle:
      case Swatch::kBounds:
      case Swatch::kState:
      case Swatch::kProbe: {
        cairo_rectangle(cr_, r.x + px(2), r.y, r.w - px(4), r.h);
        const ShapeStyle style = item.swatch == Swatch::kObstacle ? obstacleStyle()
                                 : item.swatch == Swatch::kBounds ? boundsStyle()
                                 : item.swatch == Swatch::kState  ? stateStyle(item.colour, item.style)
                                                                  : probeStyle(item.colour);
        paintShape(style);
        return;
      }
      case Swatch::kStart:
        startMarker({r.x + px(6), c.y}, 0.0, r.w - px(6));
        return;
      case Swatch::kGoal:
        goalMarker(c, px(6));
        return;
      case Swatch::kHypothesis:
        cairo_move_to(cr_, r.x, c.y);
        cairo_line_to(cr_, r.right(), c.y);
        strokeLine(item.colour, kStrandWidth + 0.6, item.dashed ? std::vector<double>{5, 3.5} : std::vector<double>{});
        return;
      case Swatch::kShared: {
        cairo_move_to(cr_, r.x, c.y);
        cairo_line_to(cr_, r.right(), c.y);
        strokeLine(kSharedBand, 3 * kStrandWidth + 2 * kCasingWidth);
        for (int i = 0; i < 3; ++i) {
          const double y = c.y + (i - 1) * px(kStrandWidth);
          cairo_move_to(cr_, r.x, y);
          cairo_line_to(cr_, r.right(), y);
          strokeLine(hypothesisColour(i), kStrandWidth);
        }
        return;
      }
      case Swatch::kObservation:
        observationMarker(c);
        return;
      case Swatch::kFov: {
        const double spread = std::tan(half_fov_);
        const double far = r.w - px(2);
        const double reach = std::min(far, 0.5 * r.h / std::max(spread, 1e-3) + px(6));
        fovPath({r.x, c.y}, 0.0, reach);
        paintShape(fovStyle());
        return;
      }
    }
  }

  void drawLegend() {
    const LegendLayout& legend = layout_.legend;
    cairo_new_path(cr_);
    cairo_rectangle(cr_, legend.box.x, legend.box.y, legend.box.w, legend.box.h);
    paintShape({kLegendFill, 1.0, kLegendEdge, 1.0, 1.0, {}, false});
    setFont(cr_, kFontLegend * s_, true);
    setColour(kInk);
    for (const PlacedText& heading : legend.headings) showText(heading.text, heading.x, heading.y);
    for (const auto& [item, swatch] : legend.items) {
      drawSwatch(item, swatch);
      setFont(cr_, kFontLegend * s_);
      setColour(kInk);
      showText(item.text, swatch.right() + px(8), swatch.y + 0.5 * swatch.h + px(4.5));
    }
  }

  cairo_t* cr_;
  const Layout& layout_;
  const PictureOptions& options_;
  double s_;
  double half_fov_ = 0.0;
  double grid_step_ = 1.0;
};

void throwIfFailed(cairo_status_t status, const std::string& path, const char* what) {
  if (status != CAIRO_STATUS_SUCCESS) {
    throw std::runtime_error(path + ": cannot " + what + " the picture: " +
                             cairo_status_to_string(status));
  }
}

}  // namespace

PictureFormat pictureFormatFor(const std::string& path) {
  const std::size_t dot = path.find_last_of('.');
  const std::size_t slash = path.find_last_of('/');
  std::string extension;
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) {
    extension = path.substr(dot + 1);
  }
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension == "svg") return PictureFormat::kSvg;
  if (extension == "png") return PictureFormat::kPng;
  throw std::invalid_argument(path + ": unknown picture format, expected a .svg or .png file name");
}

void writeTreePicture(const pto::v1::Scene& scene, const pto::v1::PathTree* tree,
                      const std::string& path, const PictureOptions& options) {
  const PictureFormat format = pictureFormatFor(path);
  if (options.width_px < kMinWidthPx || options.width_px > kMaxWidthPx) {
    throwInvalid("options.width_px", "must be in [" + std::to_string(kMinWidthPx) + ", " +
                                         std::to_string(kMaxWidthPx) + "], got " +
                                         std::to_string(options.width_px));
  }
  const SceneModel scene_model = readScene(scene);
  std::optional<TreeModel> tree_model;
  if (tree != nullptr) tree_model = readTree(*tree, !scene_model.disk_robot);
  const TreeModel* tree_ptr = tree_model ? &*tree_model : nullptr;
  const std::vector<LegendSection> legend = legendSections(scene_model, tree_ptr, options);

  Layout layout;
  {
    const SurfacePtr measure_surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, 1, 1));
    const ContextPtr measure(cairo_create(measure_surface.get()));
    layout = computeLayout(scene_model, legend, options, measure.get());
  }

  const SurfacePtr surface(
      format == PictureFormat::kSvg
          ? cairo_svg_surface_create(path.c_str(), layout.width, layout.height)
          : cairo_image_surface_create(CAIRO_FORMAT_RGB24, layout.width, layout.height));
  throwIfFailed(cairo_surface_status(surface.get()), path, "create");
  if (format == PictureFormat::kSvg) {
    cairo_svg_surface_set_document_unit(surface.get(), CAIRO_SVG_UNIT_PX);
  }
  {
    const ContextPtr cr(cairo_create(surface.get()));
    Painter(cr.get(), layout, options).draw(scene_model, tree_ptr);
    throwIfFailed(cairo_status(cr.get()), path, "draw");
  }
  if (format == PictureFormat::kPng) {
    throwIfFailed(cairo_surface_write_to_png(surface.get(), path.c_str()), path, "write");
  } else {
    cairo_surface_finish(surface.get());
    throwIfFailed(cairo_surface_status(surface.get()), path, "write");
  }
}

}  // namespace pto::client
