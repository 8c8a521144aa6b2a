#include "pto/core/testing/test_scenes.h"

#include <cmath>

#include "pto/io/read_file.h"

namespace pto::core {

void PrintTo(const HypothesisSet& set, std::ostream* os) {
  *os << set.size() << ":" << set.toString();
}

}  // namespace pto::core

namespace pto::core::testing {

Solid box(double x, double y, double z, double sx, double sy, double sz, double yaw) {
  Solid s;
  s.shape.type = ShapeType::kBox;
  s.shape.size = Eigen::Vector3d(sx, sy, sz);
  s.pose.position = Eigen::Vector3d(x, y, z);
  s.pose.yaw = yaw;
  return s;
}

Solid cylinder(double x, double y, double z, double radius, double length) {
  Solid s;
  s.shape.type = ShapeType::kCylinder;
  s.shape.radius = radius;
  s.shape.length = length;
  s.pose.position = Eigen::Vector3d(x, y, z);
  return s;
}

Solid sphere(double x, double y, double z, double radius) {
  Solid s;
  s.shape.type = ShapeType::kSphere;
  s.shape.radius = radius;
  s.pose.position = Eigen::Vector3d(x, y, z);
  return s;
}

std::string pandaUrdf() {
  return pto::io::readWholeFile(PTO_SOURCE_DIR "/scenes/robots/panda_mobile.urdf").value_or("");
}

Scene emptyScene(RobotKind kind) {
  Scene scene;
  scene.id = "empty";
  scene.robot.kind = kind;
  scene.robot.footprint.type = FootprintType::kDisk;
  scene.robot.footprint.radius = 0.2;
  scene.robot.bounds = Bounds2{-5, 5, -5, 5};
  scene.robot.camera.mount.position = Eigen::Vector3d(0, 0, 0.4);
  scene.hypotheses.generation = HypothesisGeneration::kAllCombinations;
  scene.start = configurationDimension(kind) == 2 ? Configuration{-4, 0} : Configuration{-4, 0, 0};
  Goal g;
  g.name = "goal";
  g.configuration = configurationDimension(kind) == 2 ? Configuration{4, 0} : Configuration{4, 0, 0};
  g.position_tolerance = 0.2;
  g.yaw_tolerance = 0.5;
  g.all_hypotheses = true;
  scene.goals.push_back(g);
  scene.planner.time_budget = 0.0;
  scene.planner.max_iterations = 500;
  return scene;
}

Sensor rangeSensor(const std::string& name, double max_range, double min_range) {
  Sensor sensor;
  sensor.name = name;
  sensor.type = SensorType::kRange;
  sensor.range.mount.position = Eigen::Vector3d(0, 0, 0.4);
  sensor.range.max_range = max_range;
  sensor.range.min_range = min_range;
  sensor.range.probe_resolution = 1;
  return sensor;
}

Sensor cameraSensor(const std::string& name, const Camera& camera) {
  Sensor sensor;
  sensor.name = name;
  sensor.type = SensorType::kCamera;
  sensor.camera = camera;
  return sensor;
}

Scene cameraScene() {
  Scene scene = emptyScene(RobotKind::kSE2);
  Camera& c = scene.robot.camera;
  c.mount = Pose{};
  c.mount.position = Eigen::Vector3d(0, 0, 0.4);
  c.horizontal_fov_deg = 60.0;
  c.near = 0.1;
  c.far = 5.0;
  c.width = 224;
  c.height = 224;
  scene.hypotheses.generation = HypothesisGeneration::kAllCombinations;
  return scene;
}

UncertainObject item(const std::string& id, double x, double y, double z) {
  UncertainObject o;
  o.id = id;
  o.states.push_back(ObjectState{"absent", {}});
  o.states.push_back(ObjectState{"present", {box(x, y, z, 0.2, 0.2, 0.2)}});
  return o;
}

UncertainObject probeItem(const std::string& id, const Eigen::Vector3d& at, double size) {
  UncertainObject o;
  o.id = id;
  o.states = {ObjectState{"absent", {}}, ObjectState{"present", {}}};
  o.probe = box(at.x(), at.y(), at.z(), size, size, size);
  return o;
}

UncertainObject door(const std::string& id, double x, double y0, double width) {
  UncertainObject o;
  o.id = id;
  o.states.push_back(ObjectState{"open", {}});
  o.states.push_back(ObjectState{"closed", {box(x, y0, 0.5, 0.05, width, 1.0)}});
  return o;
}

Scene corridorScene() {
  Scene scene;
  scene.id = "corridor";
  scene.robot.kind = RobotKind::kDisk;
  scene.robot.footprint.type = FootprintType::kDisk;
  scene.robot.footprint.radius = 0.02;
  scene.robot.footprint.height = 0.5;
  scene.robot.bounds = Bounds2{-0.5, 8.5, -1.0, 3.0};
  scene.robot.camera.mount.position = Eigen::Vector3d(0, 0, 0.4);
  scene.robot.camera.horizontal_fov_deg = 120.0;
  scene.robot.camera.near = 0.05;
  scene.robot.camera.far = 2.0;
  // Wall at x = 4: y in [-1, -0.5] and [0.5, 2]; the door fills [-0.5, 0.5]; [2, 3] is open.
  scene.obstacles.push_back(box(4.0, -0.75, 0.5, 0.02, 0.5, 1.0));
  scene.obstacles.push_back(box(4.0, 1.25, 0.5, 0.02, 1.5, 1.0));
  UncertainObject door;
  door.id = "door";
  door.states.push_back(ObjectState{"open", {}});
  door.states.push_back(ObjectState{"closed", {box(4.0, 0.0, 0.5, 0.02, 1.0, 1.0)}});
  door.probe = box(4.0, 0.0, 0.4, 0.02, 0.02, 0.02);
  scene.objects.push_back(door);
  scene.hypotheses.generation = HypothesisGeneration::kExplicit;
  scene.hypotheses.explicit_hypotheses.push_back(HypothesisSpec{"open", {{"door", "open"}}, 0.5});
  scene.hypotheses.explicit_hypotheses.push_back(HypothesisSpec{"closed", {{"door", "closed"}}, 0.5});
  scene.start = {0.0, 0.0};
  Goal g;
  g.name = "exit";
  g.configuration = {8.0, 0.0};
  g.position_tolerance = 0.02;
  g.all_hypotheses = true;
  scene.goals.push_back(g);
  scene.planner.time_budget = 0.0;
  scene.planner.max_iterations = 3000;
  scene.planner.seed = 7;
  return scene;
}

Scene wallAndDoorScene() {
  Scene scene = emptyScene(RobotKind::kDisk);
  scene.robot.footprint.radius = 0.2;
  scene.obstacles.push_back(box(0.5, 0.0, 0.5, 1.0, 2.0, 1.0));
  scene.objects.push_back(door("door", -1.0, 0.0, 2.0));
  return scene;
}

Scene twoDoorScene() {
  Scene scene;
  scene.id = "two_doors";
  scene.robot.kind = RobotKind::kSE2;
  scene.robot.footprint.type = FootprintType::kDisk;
  scene.robot.footprint.radius = 0.15;
  scene.robot.bounds = Bounds2{-3, 3, -3, 3};
  scene.robot.camera.mount.position = Eigen::Vector3d(0.1, 0, 0.4);
  scene.robot.camera.horizontal_fov_deg = 60.0;
  scene.robot.camera.far = 5.0;
  // Wall at y = 0 with two door openings (x in [-1.9, -1.1] and [1.1, 1.9]) and a gap at the east end.
  scene.obstacles.push_back(box(-2.45, 0, 0.5, 1.1, 0.1, 1.0));
  scene.obstacles.push_back(box(0.0, 0, 0.5, 2.2, 0.1, 1.0));
  scene.obstacles.push_back(box(2.2, 0, 0.5, 0.6, 0.1, 1.0));
  for (int i = 0; i < 2; ++i) {
    UncertainObject door;
    door.id = i == 0 ? "west" : "east";
    door.states.push_back(ObjectState{"open", {}});
    door.states.push_back(ObjectState{"closed", {box(i == 0 ? -1.5 : 1.5, 0, 0.5, 0.8, 0.1, 1.0)}});
    scene.objects.push_back(door);
  }
  scene.hypotheses.generation = HypothesisGeneration::kAllCombinations;
  scene.start = {0.0, -2.0, M_PI / 2};
  Goal g;
  g.name = "north";
  g.configuration = {0.0, 2.0, 0.0};
  g.position_tolerance = 0.3;
  g.yaw_tolerance = M_PI;
  g.all_hypotheses = true;
  scene.goals.push_back(g);
  scene.planner.time_budget = 0.0;
  scene.planner.max_iterations = 1500;
  return scene;
}

}  // namespace pto::core::testing
