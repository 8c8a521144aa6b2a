#include "pto/io/scene_conversion.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include "pto/core/base/errors.h"
#include "pto/core/robot/kinematic_chain.h"
#include "pto/core/world/scene_validator.h"
#include "pto/io/read_file.h"
#include "pto/io/scene_file.h"
#include "pto/io/scene_proto_file.h"

namespace pto::io {
namespace {

using core::InvalidInputError;

// ----- A scene that sets every field, none to its default -------------------------------------

core::Pose pose(double x, double y, double z, double roll, double pitch, double yaw) {
  core::Pose p;
  p.position = Eigen::Vector3d(x, y, z);
  p.roll = roll;
  p.pitch = pitch;
  p.yaw = yaw;
  return p;
}

core::Solid box(const std::string& name, double sx, double sy, double sz, const core::Pose& p) {
  core::Solid s;
  s.name = name;
  s.shape.type = core::ShapeType::kBox;
  s.shape.size = Eigen::Vector3d(sx, sy, sz);
  s.pose = p;
  return s;
}

core::Solid cylinder(double radius, double length, const core::Pose& p) {
  core::Solid s;
  s.shape.type = core::ShapeType::kCylinder;
  s.shape.radius = radius;
  s.shape.length = length;
  s.pose = p;
  return s;
}

core::Solid sphere(double radius, const core::Pose& p) {
  core::Solid s;
  s.shape.type = core::ShapeType::kSphere;
  s.shape.radius = radius;
  s.pose = p;
  return s;
}

core::Scene fullScene() {
  core::Scene scene;
  scene.id = "full";
  scene.description = "every field set";
  core::Robot& robot = scene.robot;
  robot.kind = core::RobotKind::kDubins;
  robot.footprint.type = core::FootprintType::kBox;
  robot.footprint.size = Eigen::Vector2d(1.1, 0.45);
  robot.footprint.offset = Eigen::Vector2d(0.3, -0.01);
  robot.footprint.height = 0.7;
  robot.turning_radius = 2.5;
  robot.bounds = {-3.0, 7.0, -2.0, 0.0};  // y_max set to 0 explicitly: not the default 1
  robot.camera.mount = pose(0.6, 0.1, 0.5, 0.01, -0.2, 0.3);
  robot.camera.horizontal_fov_deg = 70.0;
  robot.camera.near = 0.2;
  robot.camera.far = 6.5;
  robot.camera.width = 320;
  robot.camera.height = 240;
  robot.camera.min_pixels = 7;
  robot.camera.probe_resolution = 5;
  // Not a MOBILE_MANIPULATOR: conversion keeps the arm all the same (the validator ignores it).
  robot.arm.urdf = "<robot name=\"r\"><link name=\"base\"/></robot>";
  robot.arm.camera_link = "base";
  robot.arm.joint_weights = {0.25, 0.75, 2.0};

  scene.obstacles.push_back(box("wall", 1.0, 0.2, 1.5, pose(1, 2, 0.75, 0, 0, 0.4)));
  scene.obstacles.push_back(cylinder(0.3, 2.0, pose(-1, -1, 1, 0.1, 0.2, 0.3)));
  scene.obstacles.push_back(sphere(0.25, pose(4, -1, 0.25, 0, 0, 0)));
  scene.obstacles.back().occludes = false;  // see-through: not the default

  core::UncertainObject door;
  door.id = "door";
  door.states.push_back({"open", {}});
  door.states.push_back({"closed", {box("slab", 0.8, 0.1, 1, pose(2, 0, 0.5, 0, 0, 1.57)),
                                    sphere(0.05, pose(2, 0.3, 0.9, 0, 0, 0))}});
  door.states.push_back({"ajar", {cylinder(0.05, 1.0, pose(2, 0.4, 0.5, 0, 0, 0))}});
  core::UncertainObject item;
  item.id = "item";
  item.states.push_back({"present", {box("", 0.1, 0.1, 0.1, pose(5, -1, 1.1, 0, 0, 0))}});
  item.states.push_back({"absent", {}});
  item.probe = box("probe", 0.2, 0.2, 0.2, pose(5, -1, 1.1, 0, 0, 0.2));
  scene.objects = {door, item};

  core::Hypotheses& h = scene.hypotheses;
  h.generation = core::HypothesisGeneration::kExplicit;
  h.explicit_hypotheses.push_back({"h1", {{"door", "open"}, {"item", "present"}}, 0.7});
  h.explicit_hypotheses.push_back({"h2", {{"door", "closed"}, {"item", "absent"}}, 0.3});
  h.excluded = {{{"door", "ajar"}, {"item", "absent"}}, {{"door", "open"}, {"item", "absent"}}};
  h.present_state = "here";
  h.absent_state = "gone";

  scene.start = {0.5, -1.5, 0.25};

  core::Goal pose_goal;
  pose_goal.name = "pose goal";
  pose_goal.type = core::GoalRegionType::kPose;
  pose_goal.configuration = {6.0, -1.0, -3.0};
  pose_goal.position_tolerance = 0.3;
  pose_goal.yaw_tolerance = 0.35;
  pose_goal.all_hypotheses = true;
  core::Goal box_goal;
  box_goal.name = "box goal";
  box_goal.type = core::GoalRegionType::kBox;
  box_goal.box_min = {5.0, -2.0, 3.0};
  box_goal.box_max = {6.0, -1.0, -3.0};
  box_goal.hypotheses = {"h1", "h2"};
  box_goal.when = {{"door", "open"}, {"item", "present"}};
  scene.goals = {pose_goal, box_goal};

  core::PlannerOptions& o = scene.planner;
  o.time_budget = 0.0;  // explicitly 0: not the default 5
  o.max_iterations = 1234;
  o.seed = 99;
  o.sampler = {0.1, 0.2, 0.6, true, 0.1};
  o.connection = core::ConnectionRule::kKNearest;
  o.gamma_factor = 2.5;
  o.max_connection_radius = 3.5;
  o.collision_resolution = 0.01;
  o.safety_margin = 0.03;
  o.cost.dimension_weights = {1.0, 2.0, 0.25};
  o.cost.observation = 0.75;
  o.max_vertices = 5000;
  o.max_memory_mb = 512;
  o.shortcut_rounds = 0;  // explicitly 0: not the default 50
  o.stop_at_first_complete = true;
  o.observation_model = core::ObservationModelKind::kRendered;
  o.collision_checker = core::CollisionCheckerKind::kExact;  // not the default
  o.edge_evaluation = core::EdgeEvaluation::kLazy;            // not the default
  return scene;
}

// ----- Field-by-field comparison ----------------------------------------------------------------

void expectEq(const core::Pose& a, const core::Pose& b, const std::string& what) {
  EXPECT_EQ(a.position, b.position) << what;
  EXPECT_EQ(a.roll, b.roll) << what;
  EXPECT_EQ(a.pitch, b.pitch) << what;
  EXPECT_EQ(a.yaw, b.yaw) << what;
}

void expectEq(const core::Solid& a, const core::Solid& b, const std::string& what) {
  EXPECT_EQ(a.name, b.name) << what;
  EXPECT_EQ(a.shape.type, b.shape.type) << what;
  EXPECT_EQ(a.shape.size, b.shape.size) << what;
  EXPECT_EQ(a.shape.radius, b.shape.radius) << what;
  EXPECT_EQ(a.shape.length, b.shape.length) << what;
  expectEq(a.pose, b.pose, what + ".pose");
  EXPECT_EQ(a.occludes, b.occludes) << what;
}

void expectEq(const std::vector<core::StateAssignment>& a,
              const std::vector<core::StateAssignment>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].object, b[i].object) << what << "[" << i << "]";
    EXPECT_EQ(a[i].state, b[i].state) << what << "[" << i << "]";
  }
}

void expectEq(const core::Scene& a, const core::Scene& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.description, b.description);

  EXPECT_EQ(a.robot.kind, b.robot.kind);
  EXPECT_EQ(a.robot.footprint.type, b.robot.footprint.type);
  EXPECT_EQ(a.robot.footprint.radius, b.robot.footprint.radius);
  EXPECT_EQ(a.robot.footprint.size, b.robot.footprint.size);
  EXPECT_EQ(a.robot.footprint.offset, b.robot.footprint.offset);
  EXPECT_EQ(a.robot.footprint.height, b.robot.footprint.height);
  EXPECT_EQ(a.robot.turning_radius, b.robot.turning_radius);
  EXPECT_EQ(a.robot.bounds.x_min, b.robot.bounds.x_min);
  EXPECT_EQ(a.robot.bounds.x_max, b.robot.bounds.x_max);
  EXPECT_EQ(a.robot.bounds.y_min, b.robot.bounds.y_min);
  EXPECT_EQ(a.robot.bounds.y_max, b.robot.bounds.y_max);
  const core::Camera& ca = a.robot.camera;
  const core::Camera& cb = b.robot.camera;
  expectEq(ca.mount, cb.mount, "camera.mount");
  EXPECT_EQ(ca.horizontal_fov_deg, cb.horizontal_fov_deg);
  EXPECT_EQ(ca.near, cb.near);
  EXPECT_EQ(ca.far, cb.far);
  EXPECT_EQ(ca.width, cb.width);
  EXPECT_EQ(ca.height, cb.height);
  EXPECT_EQ(ca.min_pixels, cb.min_pixels);
  EXPECT_EQ(ca.probe_resolution, cb.probe_resolution);
  ASSERT_EQ(a.robot.sensors.size(), b.robot.sensors.size());
  for (std::size_t i = 0; i < a.robot.sensors.size(); ++i) {
    const core::Sensor& sa = a.robot.sensors[i];
    const core::Sensor& sb = b.robot.sensors[i];
    const std::string what = "sensors[" + std::to_string(i) + "]";
    EXPECT_EQ(sa.name, sb.name) << what;
    EXPECT_EQ(sa.type, sb.type) << what;
    EXPECT_EQ(sa.link, sb.link) << what;
    expectEq(sa.camera.mount, sb.camera.mount, what + ".camera.mount");
    EXPECT_EQ(sa.camera.horizontal_fov_deg, sb.camera.horizontal_fov_deg) << what;
    EXPECT_EQ(sa.camera.far, sb.camera.far) << what;
    EXPECT_EQ(sa.camera.min_pixels, sb.camera.min_pixels) << what;
    expectEq(sa.range.mount, sb.range.mount, what + ".range.mount");
    EXPECT_EQ(sa.range.max_range, sb.range.max_range) << what;
    EXPECT_EQ(sa.range.min_range, sb.range.min_range) << what;
    EXPECT_EQ(sa.range.probe_resolution, sb.range.probe_resolution) << what;
  }
  EXPECT_EQ(a.robot.arm.urdf, b.robot.arm.urdf);
  EXPECT_EQ(a.robot.arm.camera_link, b.robot.arm.camera_link);
  ASSERT_EQ(a.robot.spheres.size(), b.robot.spheres.size());
  for (std::size_t l = 0; l < a.robot.spheres.size(); ++l) {
    EXPECT_EQ(a.robot.spheres[l].link, b.robot.spheres[l].link);
    ASSERT_EQ(a.robot.spheres[l].spheres.size(), b.robot.spheres[l].spheres.size());
    for (std::size_t k = 0; k < a.robot.spheres[l].spheres.size(); ++k) {
      EXPECT_EQ(a.robot.spheres[l].spheres[k].centre, b.robot.spheres[l].spheres[k].centre);
      EXPECT_EQ(a.robot.spheres[l].spheres[k].radius, b.robot.spheres[l].spheres[k].radius);
    }
  }
  EXPECT_EQ(a.robot.arm.joint_weights, b.robot.arm.joint_weights);

  ASSERT_EQ(a.obstacles.size(), b.obstacles.size());
  for (std::size_t i = 0; i < a.obstacles.size(); ++i) {
    expectEq(a.obstacles[i], b.obstacles[i], "obstacles[" + std::to_string(i) + "]");
  }
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (std::size_t i = 0; i < a.objects.size(); ++i) {
    const std::string what = "objects[" + std::to_string(i) + "]";
    EXPECT_EQ(a.objects[i].id, b.objects[i].id);
    ASSERT_EQ(a.objects[i].states.size(), b.objects[i].states.size()) << what;
    for (std::size_t k = 0; k < a.objects[i].states.size(); ++k) {
      const core::ObjectState& sa = a.objects[i].states[k];
      const core::ObjectState& sb = b.objects[i].states[k];
      EXPECT_EQ(sa.name, sb.name) << what;
      ASSERT_EQ(sa.solids.size(), sb.solids.size()) << what;
      for (std::size_t m = 0; m < sa.solids.size(); ++m) expectEq(sa.solids[m], sb.solids[m], what);
    }
    ASSERT_EQ(a.objects[i].probe.has_value(), b.objects[i].probe.has_value()) << what;
    if (a.objects[i].probe) expectEq(*a.objects[i].probe, *b.objects[i].probe, what + ".probe");
  }

  const core::Hypotheses& ha = a.hypotheses;
  const core::Hypotheses& hb = b.hypotheses;
  EXPECT_EQ(ha.generation, hb.generation);
  ASSERT_EQ(ha.explicit_hypotheses.size(), hb.explicit_hypotheses.size());
  for (std::size_t i = 0; i < ha.explicit_hypotheses.size(); ++i) {
    EXPECT_EQ(ha.explicit_hypotheses[i].name, hb.explicit_hypotheses[i].name);
    EXPECT_EQ(ha.explicit_hypotheses[i].probability, hb.explicit_hypotheses[i].probability);
    expectEq(ha.explicit_hypotheses[i].states, hb.explicit_hypotheses[i].states, "hypothesis");
  }
  ASSERT_EQ(ha.excluded.size(), hb.excluded.size());
  for (std::size_t i = 0; i < ha.excluded.size(); ++i) {
    expectEq(ha.excluded[i], hb.excluded[i], "excluded");
  }
  EXPECT_EQ(ha.present_state, hb.present_state);
  EXPECT_EQ(ha.absent_state, hb.absent_state);

  EXPECT_EQ(a.start, b.start);
  ASSERT_EQ(a.goals.size(), b.goals.size());
  for (std::size_t i = 0; i < a.goals.size(); ++i) {
    const core::Goal& ga = a.goals[i];
    const core::Goal& gb = b.goals[i];
    EXPECT_EQ(ga.name, gb.name);
    EXPECT_EQ(ga.type, gb.type);
    EXPECT_EQ(ga.configuration, gb.configuration);
    EXPECT_EQ(ga.position_tolerance, gb.position_tolerance);
    EXPECT_EQ(ga.yaw_tolerance, gb.yaw_tolerance);
    EXPECT_EQ(ga.box_min, gb.box_min);
    EXPECT_EQ(ga.box_max, gb.box_max);
    EXPECT_EQ(ga.all_hypotheses, gb.all_hypotheses);
    EXPECT_EQ(ga.hypotheses, gb.hypotheses);
    expectEq(ga.when, gb.when, "when");
  }

  const core::PlannerOptions& oa = a.planner;
  const core::PlannerOptions& ob = b.planner;
  EXPECT_EQ(oa.time_budget, ob.time_budget);
  EXPECT_EQ(oa.max_iterations, ob.max_iterations);
  EXPECT_EQ(oa.seed, ob.seed);
  EXPECT_EQ(oa.sampler.goal, ob.sampler.goal);
  EXPECT_EQ(oa.sampler.uniform, ob.sampler.uniform);
  EXPECT_EQ(oa.sampler.camera, ob.sampler.camera);
  EXPECT_EQ(oa.sampler.start_views, ob.sampler.start_views);
  EXPECT_EQ(oa.sampler.tree, ob.sampler.tree);
  EXPECT_EQ(oa.connection, ob.connection);
  EXPECT_EQ(oa.gamma_factor, ob.gamma_factor);
  EXPECT_EQ(oa.max_connection_radius, ob.max_connection_radius);
  EXPECT_EQ(oa.collision_resolution, ob.collision_resolution);
  EXPECT_EQ(oa.safety_margin, ob.safety_margin);
  EXPECT_EQ(oa.cost.dimension_weights, ob.cost.dimension_weights);
  EXPECT_EQ(oa.cost.observation, ob.cost.observation);
  EXPECT_EQ(oa.max_vertices, ob.max_vertices);
  EXPECT_EQ(oa.max_memory_mb, ob.max_memory_mb);
  EXPECT_EQ(oa.shortcut_rounds, ob.shortcut_rounds);
  EXPECT_EQ(oa.stop_at_first_complete, ob.stop_at_first_complete);
  EXPECT_EQ(oa.observation_model, ob.observation_model);
  EXPECT_EQ(oa.collision_checker, ob.collision_checker);
  EXPECT_EQ(oa.edge_evaluation, ob.edge_evaluation);
}

std::string failedField(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidInputError& e) {
    return e.field();
  }
  return "(no error)";
}

// ----- Scene round trips ------------------------------------------------------------------------

TEST(SceneConversion, RoundTripKeepsEveryField) {
  const core::Scene scene = fullScene();
  expectEq(scene, sceneFromProto(sceneToProto(scene)));
}

TEST(SceneConversion, RoundTripKeepsDiskFootprintAndEveryEnumValue) {
  core::Scene scene = fullScene();
  scene.robot.footprint = core::Footprint{};
  scene.robot.footprint.radius = 0.33;
  for (auto kind : {core::RobotKind::kDisk, core::RobotKind::kSE2, core::RobotKind::kReedsShepp,
                    core::RobotKind::kDubins, core::RobotKind::kMobileManipulator}) {
    scene.robot.kind = kind;
    expectEq(scene, sceneFromProto(sceneToProto(scene)));
  }
  for (auto generation :
       {core::HypothesisGeneration::kExplicit, core::HypothesisGeneration::kAllCombinations,
        core::HypothesisGeneration::kAllCombinationsExcept,
        core::HypothesisGeneration::kExactlyOnePresent}) {
    scene.hypotheses.generation = generation;
    expectEq(scene, sceneFromProto(sceneToProto(scene)));
  }
  scene.planner.connection = core::ConnectionRule::kRadius;
  scene.planner.observation_model = core::ObservationModelKind::kRayCast;
  expectEq(scene, sceneFromProto(sceneToProto(scene)));
  for (auto checker : {core::CollisionCheckerKind::kSpheres, core::CollisionCheckerKind::kExact,
                       core::CollisionCheckerKind::kFootprint}) {
    scene.planner.collision_checker = checker;
    expectEq(scene, sceneFromProto(sceneToProto(scene)));
  }
}

// Several sensors (a camera and a range sensor, every field off its default) both ways; the
// shorthand camera is then not written, and reads back as the defaults.
TEST(SceneConversion, RoundTripKeepsSensors) {
  core::Scene scene = fullScene();
  scene.robot.camera = core::Camera{};
  core::Sensor front;
  front.name = "front";
  front.type = core::SensorType::kCamera;
  front.camera.mount = pose(0.2, 0, 0.4, 0, 0.1, 0.5);
  front.camera.horizontal_fov_deg = 60.0;
  front.camera.far = 6.0;
  front.camera.min_pixels = 9;
  core::Sensor lidar;
  lidar.name = "lidar";
  lidar.type = core::SensorType::kRange;
  lidar.range.mount = pose(0, 0, 0.4, 0, 0, 0);
  lidar.range.max_range = 2.5;
  lidar.range.min_range = 0.3;
  lidar.range.probe_resolution = 2;
  lidar.link = "base";
  scene.robot.sensors = {front, lidar};
  const pto::v1::Scene proto = sceneToProto(scene);
  EXPECT_FALSE(proto.robot().has_camera());
  EXPECT_EQ(proto.robot().sensors_size(), 2);
  expectEq(scene, sceneFromProto(proto));
  EXPECT_TRUE(proto.obstacles(2).has_occludes());
  EXPECT_FALSE(proto.obstacles(0).has_occludes());  // the default is not written
}

TEST(SceneConversion, RejectsCameraAndSensorsBothSet) {
  pto::v1::Scene proto;
  proto.mutable_robot()->mutable_camera()->set_far(3.0);
  proto.mutable_robot()->add_sensors()->mutable_range()->set_max_range(2.0);
  EXPECT_EQ(failedField([&] { (void)sceneFromProto(proto); }), "robot.sensors");
}

TEST(SceneConversion, RejectsSensorWithoutKind) {
  pto::v1::Scene proto;
  proto.mutable_robot()->add_sensors()->mutable_range()->set_max_range(2.0);
  proto.mutable_robot()->add_sensors()->set_name("nothing");
  EXPECT_EQ(failedField([&] { (void)sceneFromProto(proto); }), "robot.sensors[1]");
}

TEST(SceneConversion, OccludesDefaultsToTrueFromJson) {
  const core::Scene scene = sceneFromProto(parseSceneProtoJson(
      R"({"obstacles": [{"box": {"size": {"x": 1, "y": 1, "z": 1}}},
                        {"box": {"size": {"x": 1, "y": 1, "z": 1}}, "occludes": false}]})",
      "test"));
  ASSERT_EQ(scene.obstacles.size(), 2u);
  EXPECT_TRUE(scene.obstacles[0].occludes);
  EXPECT_FALSE(scene.obstacles[1].occludes);
}

// A mobile manipulator with the shipped Panda: 3 + 7 coordinates, the arm's fields both ways.
TEST(SceneConversion, RoundTripKeepsMobileManipulatorAndItsArm) {
  core::Scene scene = fullScene();
  scene.robot.kind = core::RobotKind::kMobileManipulator;
  const std::string urdf =
      readWholeFile(std::string(PTO_SOURCE_DIR) + "/scenes/robots/panda_mobile.urdf").value_or("");
  ASSERT_FALSE(urdf.empty());
  scene.robot.arm.urdf = urdf;
  scene.robot.arm.camera_link = "camera_link";
  scene.robot.arm.joint_weights = {0.5, 0.5, 0.4, 0.4, 0.3, 0.3, 0.2};
  scene.start = {1.0, -1.5, 0.3, 0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8};
  const pto::v1::Scene proto = sceneToProto(scene);
  EXPECT_EQ(proto.robot().kind(), pto::v1::Robot::MOBILE_MANIPULATOR);
  EXPECT_EQ(proto.robot().arm().urdf(), urdf);
  EXPECT_EQ(proto.robot().arm().camera_link(), "camera_link");
  EXPECT_EQ(proto.robot().arm().joint_weights_size(), 7);
  EXPECT_TRUE(proto.robot().arm().urdf_file().empty());
  EXPECT_EQ(proto.start_size(), 10);
  const core::Scene back = sceneFromProto(proto);
  expectEq(scene, back);
  EXPECT_EQ(back.start, scene.start);

  // Through the JSON mapping too.
  pto::v1::Scene parsed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(sceneToJson(scene), &parsed).ok());
  expectEq(scene, sceneFromProto(parsed));
}

TEST(SceneConversion, RoundTripKeepsOwnSpheres) {
  core::Scene scene = fullScene();
  scene.robot.kind = core::RobotKind::kMobileManipulator;
  scene.robot.spheres = {{"base", {{Eigen::Vector3d(0.1, -0.2, 0.3), 0.25},
                                   {Eigen::Vector3d(1e-7, 0.0, -4.5), 1.0 / 3.0}}},
                         {"upper", {}}};
  const pto::v1::Scene proto = sceneToProto(scene);
  ASSERT_EQ(proto.robot().spheres().links_size(), 2);
  EXPECT_EQ(proto.robot().spheres().links(0).spheres(1).radius(), 1.0 / 3.0);
  EXPECT_TRUE(proto.robot().spheres().file().empty());
  expectEq(scene, sceneFromProto(proto));
  pto::v1::Scene parsed;  // through the JSON mapping too
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(sceneToJson(scene), &parsed).ok());
  expectEq(scene, sceneFromProto(parsed));
}

TEST(SceneConversion, RejectsSphereFileLeftUnresolved) {
  pto::v1::Scene proto = sceneToProto(fullScene());
  proto.mutable_robot()->mutable_spheres()->set_file("robots/panda_spheres.json");
  EXPECT_EQ(failedField([&] { (void)sceneFromProto(proto); }), "robot.spheres.file");
}

TEST(SceneConversion, MobileManipulatorKindMapsFromTheWire) {
  pto::v1::Scene proto;
  proto.mutable_robot()->set_kind(pto::v1::Robot::MOBILE_MANIPULATOR);
  proto.mutable_robot()->mutable_arm()->set_urdf("<robot/>");
  proto.mutable_robot()->mutable_arm()->set_camera_link("cam");
  proto.mutable_robot()->mutable_arm()->add_joint_weights(0.7);
  const core::Scene scene = sceneFromProto(proto);
  EXPECT_EQ(scene.robot.kind, core::RobotKind::kMobileManipulator);
  EXPECT_EQ(scene.robot.arm.urdf, "<robot/>");
  EXPECT_EQ(scene.robot.arm.camera_link, "cam");
  EXPECT_EQ(scene.robot.arm.joint_weights, std::vector<double>{0.7});
}

// A server reads no file a request names: a scene that still names one is rejected.
TEST(SceneConversion, RejectsUrdfFileLeftUnresolved) {
  pto::v1::Scene proto = sceneToProto(fullScene());
  proto.mutable_robot()->set_kind(pto::v1::Robot::MOBILE_MANIPULATOR);
  proto.mutable_robot()->mutable_arm()->set_urdf_file("robots/panda_mobile.urdf");
  EXPECT_EQ(failedField([&] { (void)sceneFromProto(proto); }), "robot.arm.urdf_file");
}

TEST(SceneConversion, ProtoJsonProtoRoundTripIsExact) {
  const pto::v1::Scene proto = sceneToProto(fullScene());
  std::string json;
  google::protobuf::util::JsonPrintOptions print;
  print.preserve_proto_field_names = true;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(proto, &json, print).ok());
  pto::v1::Scene parsed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json, &parsed).ok());
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(proto, parsed));
}

TEST(SceneConversion, SceneJsonRoundTripKeepsEveryField) {
  const core::Scene scene = fullScene();
  pto::v1::Scene parsed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(sceneToJson(scene), &parsed).ok());
  expectEq(scene, sceneFromProto(parsed));
}

TEST(SceneConversion, EmptyProtoGivesCoreDefaults) {
  expectEq(core::Scene{}, sceneFromProto(pto::v1::Scene{}));
}

TEST(SceneConversion, EmptySubmessagesGiveCoreDefaults) {
  pto::v1::Scene proto;
  proto.mutable_robot()->mutable_footprint()->mutable_disk();
  proto.mutable_robot()->mutable_camera();
  proto.mutable_robot()->mutable_bounds();
  proto.mutable_planner()->mutable_sampler();
  proto.mutable_hypotheses();
  pto::v1::Goal* goal = proto.add_goals();
  goal->mutable_pose();
  core::Scene expected;
  expected.goals.push_back(core::Goal{});
  expectEq(expected, sceneFromProto(proto));
}

TEST(SceneConversion, ExplicitZerosAreKept) {
  pto::v1::Scene proto;
  proto.mutable_robot()->mutable_bounds()->set_x_min(0.0);
  proto.mutable_planner()->set_time_budget(0.0);
  proto.mutable_planner()->set_shortcut_rounds(0);
  proto.mutable_planner()->mutable_sampler()->set_goal(0.0);
  const core::Scene scene = sceneFromProto(proto);
  EXPECT_EQ(scene.robot.bounds.x_min, 0.0);
  EXPECT_EQ(scene.robot.bounds.x_max, core::Bounds2{}.x_max);
  EXPECT_EQ(scene.planner.time_budget, 0.0);
  EXPECT_EQ(scene.planner.shortcut_rounds, 0);
  EXPECT_EQ(scene.planner.sampler.goal, 0.0);
  EXPECT_EQ(scene.planner.sampler.uniform, core::SamplerMix{}.uniform);
}

TEST(SceneConversion, UnspecifiedEnumsMeanCoreDefaults) {
  pto::v1::Scene proto = sceneToProto(fullScene());
  proto.mutable_robot()->set_kind(pto::v1::Robot::KIND_UNSPECIFIED);
  proto.mutable_hypotheses()->set_generation(pto::v1::Hypotheses::GENERATION_UNSPECIFIED);
  proto.mutable_planner()->set_connection(pto::v1::PlannerOptions::CONNECTION_RULE_UNSPECIFIED);
  proto.mutable_planner()->set_observation_model(
      pto::v1::PlannerOptions::OBSERVATION_MODEL_UNSPECIFIED);
  proto.mutable_planner()->set_collision_checker(
      pto::v1::PlannerOptions::COLLISION_CHECKER_UNSPECIFIED);
  proto.mutable_planner()->set_edge_evaluation(
      pto::v1::PlannerOptions::EDGE_EVALUATION_UNSPECIFIED);
  const core::Scene scene = sceneFromProto(proto);
  EXPECT_EQ(scene.robot.kind, core::Robot{}.kind);
  EXPECT_EQ(scene.hypotheses.generation, core::Hypotheses{}.generation);
  EXPECT_EQ(scene.planner.connection, core::PlannerOptions{}.connection);
  EXPECT_EQ(scene.planner.observation_model, core::PlannerOptions{}.observation_model);
  EXPECT_EQ(scene.planner.collision_checker, core::CollisionCheckerKind::kSpheres);
  EXPECT_EQ(scene.planner.edge_evaluation, core::EdgeEvaluation::kEager);
}

// ----- Structurally invalid protos --------------------------------------------------------------

TEST(SceneConversion, RejectsUnknownRobotKind) {
  pto::v1::Scene proto = sceneToProto(fullScene());
  proto.mutable_robot()->set_kind(static_cast<pto::v1::Robot::Kind>(17));
  EXPECT_EQ(failedField([&] { (void)sceneFromProto(proto); }), "robot.kind");
}

TEST(SceneConversion, RejectsUnknownGeneration) {
  pto::v1::Scene proto = sceneToProto(fullScene());
  proto.mutable_hypotheses()->set_generation(static_cast<pto::v1::Hypotheses::Generation>(-3));
  EXPECT_EQ(failedField([&] { (void)sceneFromProto(proto); }), "hypotheses.generation");
}

TEST(SceneConversion, RejectsUnknownConnectionRule) {
  pto::v1::Scene proto = sceneToProto(fullScene());
  proto.mutable_planner()->set_connection(
      static_cast<pto::v1::PlannerOptions::ConnectionRule>(9));
  EXPECT_EQ(failedField([&] { (void)sceneFromProto(proto); }), "planner.connection");
}

TEST(SceneConversion, RejectsUnknownObservationModel) {
  pto::v1::Scene proto = sceneToProto(fullScene());
  proto.mutable_planner()->set_observation_model(
      static_cast<pto::v1::PlannerOptions::ObservationModel>(3));
  EXPECT_EQ(failedField([&] { (void)sceneFromProto(proto); }), "planner.observation_model");
}

TEST(SceneConversion, RejectsUnknownCollisionChecker) {
  pto::v1::Scene proto = sceneToProto(fullScene());
  proto.mutable_planner()->set_collision_checker(
      static_cast<pto::v1::PlannerOptions::CollisionChecker>(5));
  EXPECT_EQ(failedField([&] { (void)sceneFromProto(proto); }), "planner.collision_checker");
}

TEST(SceneConversion, RejectsUnknownEdgeEvaluation) {
  pto::v1::Scene proto = sceneToProto(fullScene());
  proto.mutable_planner()->set_edge_evaluation(
      static_cast<pto::v1::PlannerOptions::EdgeEvaluation>(4));
  EXPECT_EQ(failedField([&] { (void)sceneFromProto(proto); }), "planner.edge_evaluation");
}

TEST(SceneConversion, RejectsSolidWithoutShape) {
  pto::v1::Scene proto = sceneToProto(fullScene());
  proto.mutable_objects(0)->mutable_states(1)->mutable_solids(1)->clear_sphere();
  EXPECT_EQ(failedField([&] { (void)sceneFromProto(proto); }), "objects[0].states[1].solids[1]");
  proto = sceneToProto(fullScene());
  proto.mutable_obstacles(2)->clear_shape();
  EXPECT_EQ(failedField([&] { (void)sceneFromProto(proto); }), "obstacles[2]");
  proto = sceneToProto(fullScene());
  proto.mutable_objects(1)->mutable_probe()->clear_box();
  EXPECT_EQ(failedField([&] { (void)sceneFromProto(proto); }), "objects[1].probe");
}

TEST(SceneConversion, RejectsGoalWithoutRegion) {
  pto::v1::Scene proto = sceneToProto(fullScene());
  proto.mutable_goals(1)->clear_box();
  EXPECT_EQ(failedField([&] { (void)sceneFromProto(proto); }), "goals[1]");
}

// ----- Shipped scenes ---------------------------------------------------------------------------

std::filesystem::path scenesDir() { return std::filesystem::path(PTO_SOURCE_DIR) / "scenes"; }

TEST(ShippedScenes, EveryFileLoadsAndValidates) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(scenesDir())) {
    if (entry.path().extension() != ".json") continue;
    ++count;
    SCOPED_TRACE(entry.path().string());
    core::Scene scene;
    try {
      scene = loadSceneFile(entry.path().string());
    } catch (const InvalidInputError& e) {
      ADD_FAILURE() << e.what();
      continue;
    }
    EXPECT_EQ(scene.id, entry.path().stem().string());
    EXPECT_FALSE(scene.description.empty());
  }
  EXPECT_GE(count, 3);
}

TEST(ShippedScenes, DoorsHasThreeDoorsInAllCombinations) {
  const core::Scene scene = loadSceneFile((scenesDir() / "doors.json").string());
  EXPECT_EQ(scene.robot.kind, core::RobotKind::kSE2);
  ASSERT_EQ(scene.objects.size(), 3u);
  EXPECT_EQ(scene.hypotheses.generation, core::HypothesisGeneration::kAllCombinations);
  EXPECT_EQ(scene.start, (std::vector<double>{3.32, 3.32, 0.0}));
  ASSERT_EQ(scene.goals.size(), 1u);
  EXPECT_DOUBLE_EQ(scene.goals[0].configuration[2], -M_PI);
  EXPECT_EQ(scene.planner.time_budget, 2.0);
}

// The parking goals put the footprint's centre on the lot: reference point + R(yaw) offset.
TEST(ShippedScenes, ParkingGoalsCentreTheFootprintOnTheLot) {
  const core::Scene scene = loadSceneFile((scenesDir() / "parking.json").string());
  EXPECT_EQ(scene.robot.kind, core::RobotKind::kReedsShepp);
  EXPECT_EQ(scene.hypotheses.generation, core::HypothesisGeneration::kAllCombinationsExcept);
  ASSERT_EQ(scene.hypotheses.excluded.size(), 1u);
  ASSERT_EQ(scene.goals.size(), 8u);
  const Eigen::Vector2d offset = scene.robot.footprint.offset;
  for (const core::Goal& goal : scene.goals) {
    SCOPED_TRACE(goal.name);
    ASSERT_EQ(goal.when.size(), 1u);
    EXPECT_EQ(goal.when[0].state, "free");
    const core::UncertainObject* lot = nullptr;
    for (const auto& object : scene.objects) {
      if (object.id == goal.when[0].object) lot = &object;
    }
    ASSERT_NE(lot, nullptr);
    const Eigen::Vector3d car = lot->states[1].solids[0].pose.position;
    const double yaw = goal.configuration[2];
    const Eigen::Vector2d centre =
        Eigen::Vector2d(goal.configuration[0], goal.configuration[1]) +
        Eigen::Rotation2Dd(yaw) * offset;
    EXPECT_NEAR(centre.x(), car.x(), 1e-9);
    EXPECT_NEAR(centre.y(), car.y(), 1e-9);
    // The parked car's long side is along the goal's heading.
    const Eigen::Vector3d size = lot->states[1].solids[0].shape.size;
    const bool along_x = size.x() > size.y();
    EXPECT_NEAR(std::abs(along_x ? std::cos(yaw) : std::sin(yaw)), 1.0, 1e-9);
  }
}

TEST(ShippedScenes, CorridorMatchesItsHandCalculation) {
  const core::Scene scene = loadSceneFile((scenesDir() / "corridor.json").string());
  EXPECT_EQ(scene.robot.kind, core::RobotKind::kDisk);
  ASSERT_EQ(scene.hypotheses.explicit_hypotheses.size(), 2u);
  ASSERT_TRUE(scene.objects[0].probe.has_value());
  // The probe is within range exactly from x = 2 on: depth 4 - x <= far.
  EXPECT_DOUBLE_EQ(scene.objects[0].probe->pose.position.x() - scene.robot.camera.far, 2.0);
  const auto expected = [](double y) {
    return std::sqrt(4 + y * y) + 0.5 * std::sqrt(36 + y * y) +
           0.5 * (std::sqrt(4 + (2 - y) * (2 - y)) + std::sqrt(20.0));
  };
  double best_y = 0.0;
  for (double y = -1.0; y <= 2.0; y += 1e-4) {
    if (expected(y) < expected(best_y)) best_y = y;
  }
  EXPECT_NEAR(best_y, 0.5239, 1e-3);
  EXPECT_NEAR(expected(best_y), 8.5578, 1e-4);
  EXPECT_NE(scene.description.find("y* = 0.5239"), std::string::npos);
  EXPECT_NE(scene.description.find("E* = 8.5578"), std::string::npos);
}

// The mobile-manipulator scenes: the URDF file is read, configurations have 3 + 7 coordinates, the
// start's camera looks level along the base's heading about 1 m above the floor.
void expectPandaStart(const core::Scene& scene) {
  EXPECT_EQ(scene.robot.kind, core::RobotKind::kMobileManipulator);
  EXPECT_NE(scene.robot.arm.urdf.find("<robot name=\"panda_mobile\">"), std::string::npos);
  EXPECT_EQ(scene.robot.arm.camera_link, "camera_link");
  EXPECT_EQ(core::KinematicChain::fromUrdf(scene.robot.arm.urdf, "robot.arm.urdf").dof(), 7);
  ASSERT_EQ(scene.start.size(), 10u);
  for (const core::Goal& goal : scene.goals) {
    SCOPED_TRACE(goal.name);
    EXPECT_EQ(goal.type, core::GoalRegionType::kPose);
    EXPECT_EQ(goal.configuration.size(), 10u);
    EXPECT_GE(goal.yaw_tolerance, 0.5);  // a base goal: generous in yaw
    ASSERT_EQ(goal.when.size(), 1u);
    EXPECT_EQ(goal.when[0].state, "present");
  }
  const auto chain = core::KinematicChain::fromUrdf(scene.robot.arm.urdf, "robot.arm.urdf");
  const Eigen::Isometry3d base = Eigen::Translation3d(scene.start[0], scene.start[1], 0.0) *
                                 Eigen::AngleAxisd(scene.start[2], Eigen::Vector3d::UnitZ());
  std::vector<Eigen::Isometry3d> links(static_cast<std::size_t>(chain.linkCount()));
  chain.forward(base, scene.start.data() + 3, links.data());
  const Eigen::Isometry3d camera =
      links[static_cast<std::size_t>(chain.linkIndex("camera_link"))] *
      scene.robot.camera.mount.isometry();
  const Eigen::Vector3d heading(std::cos(scene.start[2]), std::sin(scene.start[2]), 0.0);
  EXPECT_NEAR(camera.translation().z(), 1.0, 0.1);
  EXPECT_GT(camera.linear().col(0).dot(heading), 0.99);  // optical axis: forward and level
  EXPECT_GT(camera.linear().col(2).z(), 0.99);           // image up: up
  EXPECT_EQ(scene.hypotheses.generation, core::HypothesisGeneration::kExactlyOnePresent);
  EXPECT_EQ(scene.planner.observation_model, core::ObservationModelKind::kRayCast);
  EXPECT_DOUBLE_EQ(scene.planner.sampler.camera, 0.5);
  EXPECT_DOUBLE_EQ(scene.planner.sampler.uniform, 0.45);
  EXPECT_DOUBLE_EQ(scene.robot.camera.horizontal_fov_deg, 60.0);
  EXPECT_DOUBLE_EQ(scene.robot.camera.far, 6.0);
}

// The range-sensor corridor: the door's probe point is seen from the disk of radius max_range
// about it; the best observation point on that circle, by a fine scan, is the description's.
TEST(ShippedScenes, CorridorRangeMatchesItsHandCalculation) {
  const core::Scene scene = loadSceneFile((scenesDir() / "corridor_range.json").string());
  EXPECT_EQ(scene.robot.kind, core::RobotKind::kDisk);
  ASSERT_EQ(scene.robot.sensors.size(), 1u);
  const core::Sensor& lidar = scene.robot.sensors[0];
  ASSERT_EQ(lidar.type, core::SensorType::kRange);
  EXPECT_EQ(lidar.range.max_range, 2.0);
  EXPECT_EQ(lidar.range.probe_resolution, 1);  // the probe's centre: D exactly
  ASSERT_TRUE(scene.objects[0].probe.has_value());
  const Eigen::Vector3d d = scene.objects[0].probe->pose.position;
  EXPECT_EQ(d, Eigen::Vector3d(4.0, 0.0, 0.4));
  EXPECT_EQ(lidar.range.mount.position.z(), d.z());  // level with D: planar distances
  const auto at = [](double phi) {
    return Eigen::Vector2d(4 - 2 * std::cos(phi), 2 * std::sin(phi));
  };
  const auto expected = [&](double phi) {
    const Eigen::Vector2d o = at(phi);
    return o.norm() + 0.5 * (Eigen::Vector2d(8, 0) - o).norm() +
           0.5 * ((Eigen::Vector2d(4, 2) - o).norm() + std::sqrt(20.0));
  };
  double best = 0.0;
  for (double phi = -1.5; phi <= 1.5; phi += 1e-5) {
    if (expected(phi) < expected(best)) best = phi;
  }
  EXPECT_NEAR(best, 0.2600, 1e-3);
  EXPECT_NEAR(expected(best), 8.5627, 1e-4);
  const Eigen::Vector2d o = at(best);
  EXPECT_NEAR(o.x(), 2.0672, 1e-3);
  EXPECT_NEAR(o.y(), 0.5142, 1e-3);
  // The open branch O*-G crosses the wall inside the door (|y| < 0.5 less the robot's radius).
  const double t = (4.0 - o.x()) / (8.0 - o.x());
  EXPECT_LT(std::fabs(o.y() * (1 - t)), 0.5 - scene.robot.footprint.radius);
  EXPECT_NEAR(expected(0.0), 8.6503, 1e-4);
  EXPECT_NE(scene.description.find("phi* = 0.2600"), std::string::npos);
  EXPECT_NE(scene.description.find("E* = 8.5627"), std::string::npos);
}

// The glass office: rooms B and C have see-through fronts, room A an opaque one.
TEST(ShippedScenes, GlassOfficeHasGlassFrontsOnRoomsBAndC) {
  const core::Scene scene = loadSceneFile((scenesDir() / "glass_office.json").string());
  ASSERT_EQ(scene.robot.sensors.size(), 1u);
  EXPECT_EQ(scene.robot.sensors[0].type, core::SensorType::kRange);
  int glass = 0;
  for (const core::Solid& solid : scene.obstacles) {
    const bool is_glass = solid.name.rfind("glass_", 0) == 0;
    EXPECT_EQ(solid.occludes, !is_glass) << solid.name;
    glass += is_glass;
  }
  EXPECT_EQ(glass, 2);
  EXPECT_EQ(scene.objects.size(), 3u);
}

TEST(ShippedScenes, SearchAndRescueHasADogInOneOfFourRooms) {
  const core::Scene scene = loadSceneFile((scenesDir() / "search_and_rescue.json").string());
  expectPandaStart(scene);
  ASSERT_EQ(scene.objects.size(), 4u);
  ASSERT_EQ(scene.goals.size(), 4u);
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const core::UncertainObject& dog = scene.objects[i];
    SCOPED_TRACE(dog.id);
    EXPECT_EQ(dog.id, std::string("dog_") + static_cast<char>('a' + i));
    ASSERT_TRUE(dog.probe.has_value());
    ASSERT_EQ(dog.states.size(), 2u);
    ASSERT_EQ(dog.states[0].solids.size(), 1u);
    const core::Solid& body = dog.states[0].solids[0];
    EXPECT_EQ(body.shape.size, Eigen::Vector3d(0.5, 0.3, 0.4));
    EXPECT_DOUBLE_EQ(body.pose.position.z(), 0.2);  // on the floor
    EXPECT_EQ(scene.goals[i].when[0].object, dog.id);
    // The goal stands next to the dog, facing it.
    const core::Goal& goal = scene.goals[i];
    const Eigen::Vector2d stand(goal.configuration[0], goal.configuration[1]);
    const Eigen::Vector2d to_dog = body.pose.position.head<2>() - stand;
    EXPECT_LT(to_dog.norm(), 1.5);
    EXPECT_GT(to_dog.normalized().dot(Eigen::Vector2d(std::cos(goal.configuration[2]),
                                                      std::sin(goal.configuration[2]))),
              0.99);
  }
  // The start is in the corridor (y in [3, 5]).
  EXPECT_GT(scene.start[1], 3.5);
  EXPECT_LT(scene.start[1], 4.5);
}

TEST(ShippedScenes, WarehouseWindowIsAtCameraHeightAndTooLowToDriveThrough) {
  const core::Scene scene = loadSceneFile((scenesDir() / "warehouse.json").string());
  expectPandaStart(scene);
  ASSERT_EQ(scene.objects.size(), 2u);
  EXPECT_EQ(scene.objects[0].id, "item_left");
  EXPECT_EQ(scene.objects[1].id, "item_right");
  const auto solid = [&](const std::string& name) -> const core::Solid& {
    for (const core::Solid& s : scene.obstacles) {
      if (s.name == name) return s;
    }
    ADD_FAILURE() << "no obstacle " << name;
    return scene.obstacles.front();
  };
  const core::Solid& sill = solid("window_sill");
  const core::Solid& lintel = solid("window_lintel");
  const double sill_top = sill.pose.position.z() + 0.5 * sill.shape.size.z();
  const double lintel_bottom = lintel.pose.position.z() - 0.5 * lintel.shape.size.z();
  EXPECT_GT(sill_top, 0.35);  // above the base box: the base cannot pass
  EXPECT_LT(sill_top, 0.9);
  EXPECT_GT(lintel_bottom, 1.1);  // the camera (about 1 m) sees through
  // Both items are behind the wall, the start in front of it.
  const double wall_y = sill.pose.position.y();
  EXPECT_LT(scene.start[1], wall_y);
  for (const core::UncertainObject& item : scene.objects) {
    EXPECT_GT(item.states[0].solids[0].pose.position.y(), wall_y) << item.id;
  }
}

}  // namespace
}  // namespace pto::io
