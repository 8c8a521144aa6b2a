#include "pto/core/world/scene_validator.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "pto/core/base/errors.h"
#include "pto/core/base/limits.h"

namespace pto::core {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

Solid boxSolid(double sx, double sy, double sz, double x, double y, double z) {
  Solid s;
  s.shape.type = ShapeType::kBox;
  s.shape.size = Eigen::Vector3d(sx, sy, sz);
  s.pose.position = Eigen::Vector3d(x, y, z);
  return s;
}

// A valid scene using most features: an SE(2) robot, a static box, a door (open: nothing,
// closed: a box) and a lamp (on: a sphere, off: a cylinder, with a probe), four explicit
// hypotheses, and a pose goal for all hypotheses, a box goal when the door is open and a pose goal
// for one named hypothesis.
Scene validScene() {
  Scene scene;
  scene.id = "test";
  scene.robot.kind = RobotKind::kSE2;
  scene.robot.bounds = {-5.0, 5.0, -4.0, 4.0};
  scene.robot.camera.mount.position = Eigen::Vector3d(0.1, 0.0, 0.4);
  scene.obstacles.push_back(boxSolid(1.0, 0.2, 1.0, 0.0, 2.0, 0.5));

  UncertainObject door;
  door.id = "door";
  door.states.push_back({"open", {}});
  door.states.push_back({"closed", {boxSolid(0.8, 0.1, 1.0, 2.0, 0.0, 0.5)}});
  scene.objects.push_back(door);

  UncertainObject lamp;
  lamp.id = "lamp";
  Solid sphere;
  sphere.shape.type = ShapeType::kSphere;
  sphere.shape.radius = 0.1;
  sphere.pose.position = Eigen::Vector3d(-2.0, 1.0, 0.3);
  Solid cylinder;
  cylinder.shape.type = ShapeType::kCylinder;
  cylinder.shape.radius = 0.1;
  cylinder.shape.length = 0.6;
  cylinder.pose.position = Eigen::Vector3d(-2.0, 1.0, 0.3);
  lamp.states.push_back({"on", {sphere}});
  lamp.states.push_back({"off", {cylinder}});
  lamp.probe = boxSolid(0.3, 0.3, 0.6, -2.0, 1.0, 0.3);
  scene.objects.push_back(lamp);

  scene.hypotheses.generation = HypothesisGeneration::kExplicit;
  for (const char* d : {"open", "closed"}) {
    for (const char* l : {"on", "off"}) {
      HypothesisSpec h;
      h.name = std::string(d) + "_" + l;
      h.states = {{"door", d}, {"lamp", l}};
      h.probability = 0.25;
      scene.hypotheses.explicit_hypotheses.push_back(h);
    }
  }

  scene.start = {-3.0, -3.0, 0.0};

  Goal everywhere;
  everywhere.name = "main";
  everywhere.type = GoalRegionType::kPose;
  everywhere.configuration = {3.0, 3.0, M_PI};
  everywhere.all_hypotheses = true;
  scene.goals.push_back(everywhere);

  Goal through_door;
  through_door.type = GoalRegionType::kBox;
  through_door.box_min = {3.0, -1.0, -0.5};
  through_door.box_max = {4.0, 1.0, 0.5};
  through_door.when = {{"door", "open"}};
  scene.goals.push_back(through_door);

  Goal named;
  named.name = "named";
  named.configuration = {1.0, -3.0, 0.0};
  named.hypotheses = {"open_on"};
  scene.goals.push_back(named);

  scene.planner.sampler = {0.05, 0.2, 0.75};
  scene.planner.cost.dimension_weights = {1.0, 1.0, 0.5};
  return scene;
}

// Success when validateScene throws InvalidInputError naming exactly `field`.
::testing::AssertionResult failsAt(const Scene& scene, const std::string& field) {
  try {
    validateScene(scene);
  } catch (const InvalidInputError& e) {
    if (e.field() == field) return ::testing::AssertionSuccess() << e.what();
    return ::testing::AssertionFailure() << "field " << e.field() << " instead of " << field
                                         << " (" << e.what() << ")";
  }
  return ::testing::AssertionFailure() << "no error, expected one at " << field;
}

TEST(SceneValidator, AcceptsValidScene) { EXPECT_NO_THROW(validateScene(validScene())); }

TEST(SceneValidator, AcceptsDefaultsWithStartAndGoal) {
  Scene scene;
  scene.start = {0.0, 0.0, 0.0};
  Goal goal;
  goal.configuration = {0.5, 0.5, 0.0};
  goal.all_hypotheses = true;
  scene.goals.push_back(goal);
  EXPECT_NO_THROW(validateScene(scene));
}

// ----- Non-finite numbers -------------------------------------------------------------------

TEST(SceneValidator, RejectsNanInObstaclePose) {
  Scene scene = validScene();
  scene.obstacles[0].pose.position.x() = kNan;
  EXPECT_TRUE(failsAt(scene, "obstacles[0].pose.position.x"));
}

TEST(SceneValidator, RejectsInfInObstacleRotation) {
  Scene scene = validScene();
  scene.obstacles[0].pose.pitch = -kInf;
  EXPECT_TRUE(failsAt(scene, "obstacles[0].pose.pitch"));
}

TEST(SceneValidator, RejectsNanInStateSolidPose) {
  Scene scene = validScene();
  scene.objects[1].states[0].solids[0].pose.position.z() = kNan;
  EXPECT_TRUE(failsAt(scene, "objects[1].states[0].solids[0].pose.position.z"));
}

TEST(SceneValidator, RejectsNanInProbePose) {
  Scene scene = validScene();
  scene.objects[1].probe->pose.roll = kNan;
  EXPECT_TRUE(failsAt(scene, "objects[1].probe.pose.roll"));
}

TEST(SceneValidator, RejectsInfInCameraMount) {
  Scene scene = validScene();
  scene.robot.camera.mount.yaw = kInf;
  EXPECT_TRUE(failsAt(scene, "robot.camera.mount.yaw"));
}

TEST(SceneValidator, RejectsNanInBounds) {
  Scene scene = validScene();
  scene.robot.bounds.y_max = kNan;
  EXPECT_TRUE(failsAt(scene, "robot.bounds.y_max"));
}

TEST(SceneValidator, RejectsNanInFootprintOffset) {
  Scene scene = validScene();
  scene.robot.footprint.offset.y() = kNan;
  EXPECT_TRUE(failsAt(scene, "robot.footprint.offset.y"));
}

TEST(SceneValidator, RejectsNanInTurningRadius) {
  Scene scene = validScene();
  scene.robot.turning_radius = kNan;
  EXPECT_TRUE(failsAt(scene, "robot.turning_radius"));
}

TEST(SceneValidator, RejectsNanInStart) {
  Scene scene = validScene();
  scene.start[2] = kNan;
  EXPECT_TRUE(failsAt(scene, "start[2]"));
}

TEST(SceneValidator, RejectsNanInGoalConfiguration) {
  Scene scene = validScene();
  scene.goals[0].configuration[1] = kNan;
  EXPECT_TRUE(failsAt(scene, "goals[0].pose.configuration[1]"));
}

TEST(SceneValidator, RejectsInfInGoalBox) {
  Scene scene = validScene();
  scene.goals[1].box_max[2] = kInf;
  EXPECT_TRUE(failsAt(scene, "goals[1].box.max[2]"));
}

TEST(SceneValidator, RejectsNanInGoalTolerance) {
  Scene scene = validScene();
  scene.goals[0].yaw_tolerance = kNan;
  EXPECT_TRUE(failsAt(scene, "goals[0].pose.yaw_tolerance"));
}

TEST(SceneValidator, RejectsNanInPlannerTimeBudget) {
  Scene scene = validScene();
  scene.planner.time_budget = kNan;
  EXPECT_TRUE(failsAt(scene, "planner.time_budget"));
}

TEST(SceneValidator, RejectsNanInSamplerFraction) {
  Scene scene = validScene();
  scene.planner.sampler.camera = kNan;
  EXPECT_TRUE(failsAt(scene, "planner.sampler.camera"));
}

TEST(SceneValidator, RejectsNanInHypothesisProbability) {
  Scene scene = validScene();
  scene.hypotheses.explicit_hypotheses[2].probability = kNan;
  EXPECT_TRUE(failsAt(scene, "hypotheses.explicit_hypotheses[2].probability"));
}

TEST(SceneValidator, RejectsNanInCostWeight) {
  Scene scene = validScene();
  scene.planner.cost.dimension_weights[2] = kNan;
  EXPECT_TRUE(failsAt(scene, "planner.cost.dimension_weights[2]"));
}

// ----- Sizes ----------------------------------------------------------------------------------

TEST(SceneValidator, RejectsZeroBoxSize) {
  Scene scene = validScene();
  scene.objects[0].states[1].solids[0].shape.size.y() = 0.0;
  EXPECT_TRUE(failsAt(scene, "objects[0].states[1].solids[0].box.size.y"));
}

TEST(SceneValidator, RejectsNegativeObstacleBoxSize) {
  Scene scene = validScene();
  scene.obstacles[0].shape.size.z() = -1.0;
  EXPECT_TRUE(failsAt(scene, "obstacles[0].box.size.z"));
}

TEST(SceneValidator, RejectsNegativeCylinderRadius) {
  Scene scene = validScene();
  scene.objects[1].states[1].solids[0].shape.radius = -0.1;
  EXPECT_TRUE(failsAt(scene, "objects[1].states[1].solids[0].cylinder.radius"));
}

TEST(SceneValidator, RejectsZeroCylinderLength) {
  Scene scene = validScene();
  scene.objects[1].states[1].solids[0].shape.length = 0.0;
  EXPECT_TRUE(failsAt(scene, "objects[1].states[1].solids[0].cylinder.length"));
}

TEST(SceneValidator, RejectsZeroSphereRadius) {
  Scene scene = validScene();
  scene.objects[1].states[0].solids[0].shape.radius = 0.0;
  EXPECT_TRUE(failsAt(scene, "objects[1].states[0].solids[0].sphere.radius"));
}

TEST(SceneValidator, RejectsZeroProbeSize) {
  Scene scene = validScene();
  scene.objects[1].probe->shape.size.x() = 0.0;
  EXPECT_TRUE(failsAt(scene, "objects[1].probe.box.size.x"));
}

TEST(SceneValidator, RejectsZeroDiskFootprintRadius) {
  Scene scene = validScene();
  scene.robot.footprint.radius = 0.0;
  EXPECT_TRUE(failsAt(scene, "robot.footprint.disk.radius"));
}

TEST(SceneValidator, RejectsNegativeBoxFootprintSize) {
  Scene scene = validScene();
  scene.robot.footprint.type = FootprintType::kBox;
  scene.robot.footprint.size.x() = -0.5;
  EXPECT_TRUE(failsAt(scene, "robot.footprint.box.size.x"));
}

TEST(SceneValidator, RejectsZeroFootprintHeight) {
  Scene scene = validScene();
  scene.robot.footprint.height = 0.0;
  EXPECT_TRUE(failsAt(scene, "robot.footprint.height"));
}

TEST(SceneValidator, RejectsZeroTurningRadiusForCars) {
  Scene scene = validScene();
  scene.robot.kind = RobotKind::kDubins;
  scene.planner.cost.dimension_weights.clear();
  scene.robot.turning_radius = 0.0;
  EXPECT_TRUE(failsAt(scene, "robot.turning_radius"));
}

TEST(SceneValidator, IgnoresTurningRadiusOfNonCars) {
  Scene scene = validScene();
  scene.robot.turning_radius = 0.0;
  EXPECT_NO_THROW(validateScene(scene));
}

// ----- Bounds and camera ------------------------------------------------------------------------

TEST(SceneValidator, RejectsEmptyXBounds) {
  Scene scene = validScene();
  scene.robot.bounds.x_min = 5.0;
  EXPECT_TRUE(failsAt(scene, "robot.bounds.x_min"));
}

TEST(SceneValidator, RejectsInvertedYBounds) {
  Scene scene = validScene();
  scene.robot.bounds.y_min = 6.0;
  EXPECT_TRUE(failsAt(scene, "robot.bounds.y_min"));
}

TEST(SceneValidator, RejectsZeroFov) {
  Scene scene = validScene();
  scene.robot.camera.horizontal_fov_deg = 0.0;
  EXPECT_TRUE(failsAt(scene, "robot.camera.horizontal_fov_deg"));
}

TEST(SceneValidator, RejectsFovOf180Degrees) {
  Scene scene = validScene();
  scene.robot.camera.horizontal_fov_deg = 180.0;
  EXPECT_TRUE(failsAt(scene, "robot.camera.horizontal_fov_deg"));
}

TEST(SceneValidator, RejectsZeroNear) {
  Scene scene = validScene();
  scene.robot.camera.near = 0.0;
  EXPECT_TRUE(failsAt(scene, "robot.camera.near"));
}

TEST(SceneValidator, RejectsFarNotBeyondNear) {
  Scene scene = validScene();
  scene.robot.camera.far = scene.robot.camera.near;
  EXPECT_TRUE(failsAt(scene, "robot.camera.far"));
}

TEST(SceneValidator, RejectsZeroImageWidth) {
  Scene scene = validScene();
  scene.robot.camera.width = 0;
  EXPECT_TRUE(failsAt(scene, "robot.camera.width"));
}

TEST(SceneValidator, RejectsHugeImageHeight) {
  Scene scene = validScene();
  scene.robot.camera.height = limits::kMaxImageSize + 1;
  EXPECT_TRUE(failsAt(scene, "robot.camera.height"));
}

TEST(SceneValidator, RejectsZeroMinPixels) {
  Scene scene = validScene();
  scene.robot.camera.min_pixels = 0;
  EXPECT_TRUE(failsAt(scene, "robot.camera.min_pixels"));
}

TEST(SceneValidator, RejectsMinPixelsBeyondImage) {
  Scene scene = validScene();
  scene.robot.camera.width = 4;
  scene.robot.camera.height = 4;
  scene.robot.camera.min_pixels = 17;
  EXPECT_TRUE(failsAt(scene, "robot.camera.min_pixels"));
}

TEST(SceneValidator, RejectsZeroProbeResolution) {
  Scene scene = validScene();
  scene.robot.camera.probe_resolution = 0;
  EXPECT_TRUE(failsAt(scene, "robot.camera.probe_resolution"));
}

TEST(SceneValidator, RejectsTooFineProbeResolution) {
  Scene scene = validScene();
  scene.robot.camera.probe_resolution = limits::kMaxProbeResolution + 1;
  EXPECT_TRUE(failsAt(scene, "robot.camera.probe_resolution"));
}

// ----- Objects --------------------------------------------------------------------------------

TEST(SceneValidator, RejectsDuplicateObjectIds) {
  Scene scene = validScene();
  scene.objects[1].id = "door";
  EXPECT_TRUE(failsAt(scene, "objects[1].id"));
}

TEST(SceneValidator, RejectsEmptyObjectId) {
  Scene scene = validScene();
  scene.objects[0].id.clear();
  EXPECT_TRUE(failsAt(scene, "objects[0].id"));
}

TEST(SceneValidator, RejectsDuplicateStateNames) {
  Scene scene = validScene();
  scene.objects[0].states[1].name = "open";
  EXPECT_TRUE(failsAt(scene, "objects[0].states[1].name"));
}

TEST(SceneValidator, RejectsEmptyStateName) {
  Scene scene = validScene();
  scene.objects[1].states[0].name.clear();
  EXPECT_TRUE(failsAt(scene, "objects[1].states[0].name"));
}

TEST(SceneValidator, RejectsObjectWithOneState) {
  Scene scene = validScene();
  scene.objects[0].states.pop_back();
  EXPECT_TRUE(failsAt(scene, "objects[0].states"));
}

TEST(SceneValidator, RejectsObjectWithoutGeometryOrProbe) {
  Scene scene = validScene();
  scene.objects[0].states[1].solids.clear();
  EXPECT_TRUE(failsAt(scene, "objects[0].probe"));
}

TEST(SceneValidator, AcceptsObjectWithoutGeometryButWithProbe) {
  Scene scene = validScene();
  scene.objects[0].states[1].solids.clear();
  scene.objects[0].probe = boxSolid(0.1, 0.1, 0.1, 2.0, 0.0, 0.5);
  EXPECT_NO_THROW(validateScene(scene));
}

// ----- Explicit hypotheses ----------------------------------------------------------------------

TEST(SceneValidator, RejectsEmptyExplicitList) {
  Scene scene = validScene();
  scene.hypotheses.explicit_hypotheses.clear();
  scene.goals[2].hypotheses = {"anything"};
  EXPECT_TRUE(failsAt(scene, "hypotheses.explicit_hypotheses"));
}

TEST(SceneValidator, RejectsHypothesisNamingUnknownObject) {
  Scene scene = validScene();
  scene.hypotheses.explicit_hypotheses[1].states[0].object = "window";
  EXPECT_TRUE(failsAt(scene, "hypotheses.explicit_hypotheses[1].states[0].object"));
}

TEST(SceneValidator, RejectsHypothesisNamingUnknownState) {
  Scene scene = validScene();
  scene.hypotheses.explicit_hypotheses[0].states[1].state = "dim";
  EXPECT_TRUE(failsAt(scene, "hypotheses.explicit_hypotheses[0].states[1].state"));
}

TEST(SceneValidator, RejectsHypothesisMissingAnObject) {
  Scene scene = validScene();
  scene.hypotheses.explicit_hypotheses[3].states.pop_back();
  EXPECT_TRUE(failsAt(scene, "hypotheses.explicit_hypotheses[3].states"));
}

TEST(SceneValidator, RejectsHypothesisNamingAnObjectTwice) {
  Scene scene = validScene();
  scene.hypotheses.explicit_hypotheses[0].states[1] = {"door", "closed"};
  EXPECT_TRUE(failsAt(scene, "hypotheses.explicit_hypotheses[0].states[1].object"));
}

TEST(SceneValidator, RejectsDuplicateHypothesisNames) {
  Scene scene = validScene();
  scene.hypotheses.explicit_hypotheses[1].name = "open_on";
  EXPECT_TRUE(failsAt(scene, "hypotheses.explicit_hypotheses[1].name"));
}

TEST(SceneValidator, RejectsEmptyHypothesisName) {
  Scene scene = validScene();
  scene.hypotheses.explicit_hypotheses[2].name.clear();
  EXPECT_TRUE(failsAt(scene, "hypotheses.explicit_hypotheses[2].name"));
}

TEST(SceneValidator, RejectsTwoHypothesesWithTheSameWorld) {
  Scene scene = validScene();
  scene.hypotheses.explicit_hypotheses[1].states = {{"lamp", "on"}, {"door", "open"}};
  EXPECT_TRUE(failsAt(scene, "hypotheses.explicit_hypotheses[1].states"));
}

TEST(SceneValidator, RejectsNegativeProbability) {
  Scene scene = validScene();
  scene.hypotheses.explicit_hypotheses[0].probability = -0.25;
  EXPECT_TRUE(failsAt(scene, "hypotheses.explicit_hypotheses[0].probability"));
}

TEST(SceneValidator, RejectsSomeProbabilitiesZero) {
  Scene scene = validScene();
  scene.hypotheses.explicit_hypotheses[2].probability = 0.0;
  scene.hypotheses.explicit_hypotheses[3].probability = 0.5;
  EXPECT_TRUE(failsAt(scene, "hypotheses.explicit_hypotheses[2].probability"));
}

TEST(SceneValidator, RejectsProbabilitiesNotSummingToOne) {
  Scene scene = validScene();
  scene.hypotheses.explicit_hypotheses[3].probability = 0.25 + 1e-5;
  EXPECT_TRUE(failsAt(scene, "hypotheses.explicit_hypotheses"));
}

TEST(SceneValidator, AcceptsProbabilitiesSummingToOneWithinTolerance) {
  Scene scene = validScene();
  scene.hypotheses.explicit_hypotheses[3].probability = 0.25 + 1e-7;
  EXPECT_NO_THROW(validateScene(scene));
}

TEST(SceneValidator, AcceptsAllProbabilitiesZeroAsUniform) {
  Scene scene = validScene();
  for (auto& h : scene.hypotheses.explicit_hypotheses) h.probability = 0.0;
  EXPECT_NO_THROW(validateScene(scene));
}

TEST(SceneValidator, RejectsExplicitListWithGeneratedHypotheses) {
  Scene scene = validScene();
  scene.hypotheses.generation = HypothesisGeneration::kAllCombinations;
  EXPECT_TRUE(failsAt(scene, "hypotheses.explicit_hypotheses"));
}

// ----- Generated hypotheses ---------------------------------------------------------------------

Scene generatedScene(HypothesisGeneration generation) {
  Scene scene = validScene();
  scene.hypotheses.generation = generation;
  scene.hypotheses.explicit_hypotheses.clear();
  scene.goals[2].hypotheses = {"some generated name"};  // resolved by HypothesisSpace
  return scene;
}

TEST(SceneValidator, AcceptsAllCombinations) {
  EXPECT_NO_THROW(validateScene(generatedScene(HypothesisGeneration::kAllCombinations)));
}

TEST(SceneValidator, AcceptsAllCombinationsExcept) {
  Scene scene = generatedScene(HypothesisGeneration::kAllCombinationsExcept);
  scene.hypotheses.excluded = {{{"door", "closed"}, {"lamp", "off"}}};
  EXPECT_NO_THROW(validateScene(scene));
}

TEST(SceneValidator, RejectsExcludedComboNamingUnknownObject) {
  Scene scene = generatedScene(HypothesisGeneration::kAllCombinationsExcept);
  scene.hypotheses.excluded = {{{"door", "closed"}, {"lamp", "off"}},
                               {{"door", "open"}, {"lump", "off"}}};
  EXPECT_TRUE(failsAt(scene, "hypotheses.excluded[1].states[1].object"));
}

TEST(SceneValidator, RejectsExcludedComboNamingUnknownState) {
  Scene scene = generatedScene(HypothesisGeneration::kAllCombinationsExcept);
  scene.hypotheses.excluded = {{{"door", "ajar"}, {"lamp", "off"}}};
  EXPECT_TRUE(failsAt(scene, "hypotheses.excluded[0].states[0].state"));
}

TEST(SceneValidator, RejectsIncompleteExcludedCombo) {
  Scene scene = generatedScene(HypothesisGeneration::kAllCombinationsExcept);
  scene.hypotheses.excluded = {{{"door", "closed"}}};
  EXPECT_TRUE(failsAt(scene, "hypotheses.excluded[0].states"));
}

TEST(SceneValidator, RejectsExcludedWithOtherGeneration) {
  Scene scene = generatedScene(HypothesisGeneration::kAllCombinations);
  scene.hypotheses.excluded = {{{"door", "closed"}, {"lamp", "off"}}};
  EXPECT_TRUE(failsAt(scene, "hypotheses.excluded"));
}

Scene presenceScene() {
  Scene scene = generatedScene(HypothesisGeneration::kExactlyOnePresent);
  for (auto& object : scene.objects) {
    object.states[0].name = "present";
    object.states[1].name = "absent";
  }
  scene.goals[1].when = {{"door", "present"}};
  return scene;
}

TEST(SceneValidator, AcceptsExactlyOnePresent) { EXPECT_NO_THROW(validateScene(presenceScene())); }

TEST(SceneValidator, RejectsUnknownPresentState) {
  Scene scene = presenceScene();
  scene.hypotheses.present_state = "here";
  EXPECT_TRUE(failsAt(scene, "hypotheses.present_state"));
}

TEST(SceneValidator, RejectsObjectLackingAbsentState) {
  Scene scene = presenceScene();
  scene.objects[1].states[1].name = "gone";
  EXPECT_TRUE(failsAt(scene, "hypotheses.absent_state"));
}

TEST(SceneValidator, RejectsEqualPresentAndAbsentStates) {
  Scene scene = presenceScene();
  scene.hypotheses.absent_state = "present";
  EXPECT_TRUE(failsAt(scene, "hypotheses.absent_state"));
}

// ----- Start ------------------------------------------------------------------------------------

TEST(SceneValidator, RejectsStartOfWrongDimension) {
  Scene scene = validScene();
  scene.start = {0.0, 0.0};
  EXPECT_TRUE(failsAt(scene, "start"));
}

TEST(SceneValidator, RejectsStartOfWrongDimensionForDisk) {
  Scene scene = validScene();
  scene.robot.kind = RobotKind::kDisk;
  EXPECT_TRUE(failsAt(scene, "start"));
}

TEST(SceneValidator, RejectsStartXOutsideBounds) {
  Scene scene = validScene();
  scene.start[0] = 5.5;
  EXPECT_TRUE(failsAt(scene, "start[0]"));
}

TEST(SceneValidator, RejectsStartYOutsideBounds) {
  Scene scene = validScene();
  scene.start[1] = -4.01;
  EXPECT_TRUE(failsAt(scene, "start[1]"));
}

// ----- Goals ------------------------------------------------------------------------------------

TEST(SceneValidator, RejectsZeroGoals) {
  Scene scene = validScene();
  scene.goals.clear();
  EXPECT_TRUE(failsAt(scene, "goals"));
}

TEST(SceneValidator, RejectsDuplicateGoalNames) {
  Scene scene = validScene();
  scene.goals[2].name = "main";
  EXPECT_TRUE(failsAt(scene, "goals[2].name"));
}

TEST(SceneValidator, AcceptsSeveralUnnamedGoals) {
  Scene scene = validScene();
  scene.goals[0].name.clear();
  scene.goals[2].name.clear();
  EXPECT_NO_THROW(validateScene(scene));
}

TEST(SceneValidator, RejectsPoseGoalOfWrongDimension) {
  Scene scene = validScene();
  scene.goals[0].configuration = {3.0, 3.0};
  EXPECT_TRUE(failsAt(scene, "goals[0].pose.configuration"));
}

TEST(SceneValidator, RejectsBoxGoalOfWrongDimension) {
  Scene scene = validScene();
  scene.goals[1].box_max = {4.0, 1.0};
  EXPECT_TRUE(failsAt(scene, "goals[1].box.max"));
}

TEST(SceneValidator, RejectsZeroPositionTolerance) {
  Scene scene = validScene();
  scene.goals[0].position_tolerance = 0.0;
  EXPECT_TRUE(failsAt(scene, "goals[0].pose.position_tolerance"));
}

TEST(SceneValidator, RejectsNegativeYawTolerance) {
  Scene scene = validScene();
  scene.goals[2].yaw_tolerance = -0.1;
  EXPECT_TRUE(failsAt(scene, "goals[2].pose.yaw_tolerance"));
}

TEST(SceneValidator, RejectsBoxGoalMinAboveMax) {
  Scene scene = validScene();
  scene.goals[1].box_min[1] = 1.5;
  EXPECT_TRUE(failsAt(scene, "goals[1].box.min[1]"));
}

TEST(SceneValidator, AcceptsBoxGoalWithWrappingYaw) {
  Scene scene = validScene();
  scene.goals[1].box_min[2] = 3.0;
  scene.goals[1].box_max[2] = -3.0;
  EXPECT_NO_THROW(validateScene(scene));
}

TEST(SceneValidator, RejectsBoxGoalOutsideBounds) {
  Scene scene = validScene();
  scene.goals[1].box_min[0] = 5.5;
  scene.goals[1].box_max[0] = 6.0;
  EXPECT_TRUE(failsAt(scene, "goals[1].box"));
}

TEST(SceneValidator, RejectsPoseGoalOutsideBounds) {
  Scene scene = validScene();
  scene.goals[0].configuration[1] = 4.2;
  EXPECT_TRUE(failsAt(scene, "goals[0].pose.configuration"));
}

TEST(SceneValidator, AcceptsPoseGoalJustOutsideBoundsWithinTolerance) {
  Scene scene = validScene();
  scene.goals[0].configuration[1] = 4.05;
  EXPECT_NO_THROW(validateScene(scene));
}

TEST(SceneValidator, RejectsGoalTaggedWithNoHypothesis) {
  Scene scene = validScene();
  scene.goals[0].all_hypotheses = false;
  EXPECT_TRUE(failsAt(scene, "goals[0]"));
}

TEST(SceneValidator, RejectsGoalWithTwoTagForms) {
  Scene scene = validScene();
  scene.goals[1].all_hypotheses = true;
  EXPECT_TRUE(failsAt(scene, "goals[1]"));
}

TEST(SceneValidator, RejectsGoalNamingUnknownHypothesis) {
  Scene scene = validScene();
  scene.goals[2].hypotheses = {"open_on", "open_dim"};
  EXPECT_TRUE(failsAt(scene, "goals[2].hypotheses[1]"));
}

TEST(SceneValidator, RejectsGoalConditionOnUnknownObject) {
  Scene scene = validScene();
  scene.goals[1].when = {{"window", "open"}};
  EXPECT_TRUE(failsAt(scene, "goals[1].when[0].object"));
}

TEST(SceneValidator, RejectsGoalConditionOnUnknownState) {
  Scene scene = validScene();
  scene.goals[1].when = {{"lamp", "on"}, {"door", "ajar"}};
  EXPECT_TRUE(failsAt(scene, "goals[1].when[1].state"));
}

TEST(SceneValidator, RejectsGoalConditionsThatNeverHoldTogether) {
  Scene scene = validScene();
  scene.goals[1].when = {{"door", "open"}, {"lamp", "on"}, {"door", "closed"}};
  EXPECT_TRUE(failsAt(scene, "goals[1].when[2]"));
}

TEST(SceneValidator, AcceptsRepeatedIdenticalGoalCondition) {
  Scene scene = validScene();
  scene.goals[1].when = {{"door", "open"}, {"door", "open"}};
  EXPECT_NO_THROW(validateScene(scene));
}

// ----- Planner options --------------------------------------------------------------------------

TEST(SceneValidator, RejectsNegativeTimeBudget) {
  Scene scene = validScene();
  scene.planner.time_budget = -1.0;
  EXPECT_TRUE(failsAt(scene, "planner.time_budget"));
}

TEST(SceneValidator, RejectsSamplerFractionAboveOne) {
  Scene scene = validScene();
  scene.planner.sampler = {-0.5, 1.5, 0.0};
  EXPECT_TRUE(failsAt(scene, "planner.sampler.goal"));
}

TEST(SceneValidator, RejectsSamplerFractionsNotSummingToOne) {
  Scene scene = validScene();
  scene.planner.sampler = {0.05, 0.2, 0.7};
  EXPECT_TRUE(failsAt(scene, "planner.sampler"));
}

TEST(SceneValidator, TreeSamplerFractionCountsInTheSumAndKeepsItsRange) {
  Scene scene = validScene();
  scene.planner.sampler = {0.05, 0.45, 0.0, false, 0.5};
  EXPECT_NO_THROW(validateScene(scene));
  scene.planner.sampler = {0.05, 0.95, 0.0, false, 0.5};  // sums to 1.5
  EXPECT_TRUE(failsAt(scene, "planner.sampler"));
  scene.planner.sampler = {0.05, 0.95, 0.1, false, -0.1};  // sums to 1, one share negative
  EXPECT_TRUE(failsAt(scene, "planner.sampler.tree"));
  scene.planner.sampler = {0.0, 0.05, 0.0, false, 1.5};
  EXPECT_TRUE(failsAt(scene, "planner.sampler.tree"));
  scene.planner.sampler.tree = kNan;
  EXPECT_TRUE(failsAt(scene, "planner.sampler.tree"));
  scene.planner.sampler = {0.05, 0.04, 0.0, false, 0.91};  // below the uniform floor
  EXPECT_TRUE(failsAt(scene, "planner.sampler.uniform"));
}

TEST(SceneValidator, RejectsUniformFractionBelowFloor) {
  Scene scene = validScene();
  scene.planner.sampler = {0.06, 0.04, 0.9};
  EXPECT_TRUE(failsAt(scene, "planner.sampler.uniform"));
}

TEST(SceneValidator, RejectsGammaFactorBelowOne) {
  Scene scene = validScene();
  scene.planner.gamma_factor = 0.9;
  EXPECT_TRUE(failsAt(scene, "planner.gamma_factor"));
}

TEST(SceneValidator, RejectsZeroCollisionResolution) {
  Scene scene = validScene();
  scene.planner.collision_resolution = 0.0;
  EXPECT_TRUE(failsAt(scene, "planner.collision_resolution"));
}

TEST(SceneValidator, RejectsCollisionResolutionWiderThanTheRobot) {
  Scene scene = validScene();
  scene.robot.footprint.type = FootprintType::kDisk;
  scene.robot.footprint.radius = 0.05;
  scene.planner.collision_resolution = 0.2;
  EXPECT_TRUE(failsAt(scene, "planner.collision_resolution"));
  scene.planner.collision_resolution = 0.1;
  EXPECT_NO_THROW(validateScene(scene));
}

TEST(SceneValidator, RejectsNegativeOrNonFiniteSafetyMargin) {
  Scene scene = validScene();
  scene.planner.safety_margin = -0.01;
  EXPECT_TRUE(failsAt(scene, "planner.safety_margin"));
  scene.planner.safety_margin = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(failsAt(scene, "planner.safety_margin"));
  scene.planner.safety_margin = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(failsAt(scene, "planner.safety_margin"));
  scene.planner.safety_margin = 0.05;
  EXPECT_NO_THROW(validateScene(scene));
}

TEST(SceneValidator, RejectsNegativeMaxConnectionRadius) {
  Scene scene = validScene();
  scene.planner.max_connection_radius = -0.1;
  EXPECT_TRUE(failsAt(scene, "planner.max_connection_radius"));
}

TEST(SceneValidator, RejectsWrongNumberOfCostWeights) {
  Scene scene = validScene();
  scene.planner.cost.dimension_weights = {1.0, 1.0};
  EXPECT_TRUE(failsAt(scene, "planner.cost.dimension_weights"));
}

TEST(SceneValidator, RejectsZeroCostWeight) {
  Scene scene = validScene();
  scene.planner.cost.dimension_weights[1] = 0.0;
  EXPECT_TRUE(failsAt(scene, "planner.cost.dimension_weights[1]"));
}

TEST(SceneValidator, RejectsCostWeightsForCars) {
  Scene scene = validScene();
  scene.robot.kind = RobotKind::kReedsShepp;
  EXPECT_TRUE(failsAt(scene, "planner.cost.dimension_weights"));
}

TEST(SceneValidator, RejectsNegativeObservationCost) {
  Scene scene = validScene();
  scene.planner.cost.observation = -1.0;
  EXPECT_TRUE(failsAt(scene, "planner.cost.observation"));
}

TEST(SceneValidator, RejectsNegativeShortcutRounds) {
  Scene scene = validScene();
  scene.planner.shortcut_rounds = -1;
  EXPECT_TRUE(failsAt(scene, "planner.shortcut_rounds"));
}

// ----- Size caps --------------------------------------------------------------------------------

TEST(SceneValidator, RejectsTooManyObjects) {
  Scene scene = generatedScene(HypothesisGeneration::kAllCombinations);
  while (scene.objects.size() <= limits::kMaxObjects) {
    scene.objects.push_back(scene.objects[0]);
    scene.objects.back().id = "door_" + std::to_string(scene.objects.size());
  }
  EXPECT_TRUE(failsAt(scene, "objects"));
}

TEST(SceneValidator, RejectsTooManyStates) {
  Scene scene = validScene();
  auto& states = scene.objects[0].states;
  while (states.size() <= limits::kMaxStatesPerObject) {
    states.push_back({"state_" + std::to_string(states.size()), {}});
  }
  EXPECT_TRUE(failsAt(scene, "objects[0].states"));
}

TEST(SceneValidator, RejectsTooManySolids) {
  Scene scene = validScene();
  auto& solids = scene.objects[0].states[1].solids;
  solids.resize(limits::kMaxSolids, solids[0]);
  EXPECT_TRUE(failsAt(scene, "objects"));
}

TEST(SceneValidator, RejectsTooManyObstacles) {
  Scene scene = validScene();
  scene.obstacles.resize(limits::kMaxSolids + 1, scene.obstacles[0]);
  EXPECT_TRUE(failsAt(scene, "obstacles"));
}

TEST(SceneValidator, RejectsTooManyExplicitHypotheses) {
  Scene scene = validScene();
  scene.hypotheses.explicit_hypotheses.resize(limits::kMaxHypotheses + 1);
  EXPECT_TRUE(failsAt(scene, "hypotheses.explicit_hypotheses"));
}

TEST(SceneValidator, EveryCapNamesItsLimit) {
  auto message = [](const Scene& scene) {
    try {
      validateScene(scene);
    } catch (const InvalidInputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  Scene scene = validScene();
  scene.hypotheses.explicit_hypotheses.resize(limits::kMaxHypotheses + 1);
  EXPECT_EQ(message(scene), "hypotheses.explicit_hypotheses: at most 4096 hypotheses "
                            "(limit max_explicit_hypotheses), got 4097");
  scene = validScene();
  scene.goals.resize(limits::kMaxGoals + 1, scene.goals[1]);
  EXPECT_EQ(message(scene), "goals: at most 1000 goals (limit max_goals), got 1001");
  scene = validScene();
  scene.robot.camera.probe_resolution = limits::kMaxProbeResolution + 1;
  EXPECT_EQ(message(scene), "robot.camera.probe_resolution: must be in [1, 16] "
                            "(limit max_probe_resolution), got 17");
}

TEST(SceneValidator, RejectsTooManyGoals) {
  Scene scene = validScene();
  scene.goals.resize(limits::kMaxGoals + 1, scene.goals[1]);
  EXPECT_TRUE(failsAt(scene, "goals"));
}

// ----- Mobile manipulator -----------------------------------------------------------------------

// A base box, a shoulder (revolute about z, [-1, 1]), a slider (prismatic along x, [0, 0.3]) and
// a fixed camera link: configurations (x, y, yaw, shoulder, slider).
constexpr const char* kArmUrdf = R"(<?xml version="1.0"?>
<robot name="arm">
  <link name="base_link">
    <collision><origin xyz="0 0 0.15"/><geometry><box size="0.4 0.3 0.3"/></geometry></collision>
  </link>
  <link name="turret"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="slide"><collision><geometry><sphere radius="0.04"/></geometry></collision></link>
  <link name="camera_link"/>
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/><child link="turret"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="slider" type="prismatic">
    <parent link="turret"/><child link="slide"/>
    <origin xyz="0 0 0.1"/><axis xyz="1 0 0"/><limit lower="0" upper="0.3" effort="1" velocity="1"/>
  </joint>
  <joint name="camera_joint" type="fixed">
    <parent link="slide"/><child link="camera_link"/><origin xyz="0.05 0 0"/>
  </joint>
</robot>
)";

// validScene with a two-joint mobile manipulator: every configuration gains two joint values.
Scene armScene() {
  Scene scene = validScene();
  scene.robot.kind = RobotKind::kMobileManipulator;
  scene.robot.arm.urdf = kArmUrdf;
  scene.robot.arm.camera_link = "camera_link";
  scene.robot.arm.joint_weights = {0.5, 2.0};
  scene.robot.camera.mount = Pose{};
  scene.start = {-3.0, -3.0, 0.0, 0.5, 0.1};
  scene.goals[0].configuration = {3.0, 3.0, M_PI, 0.0, 0.0};
  scene.goals[1].box_min = {3.0, -1.0, -0.5, -1.0, 0.0};
  scene.goals[1].box_max = {4.0, 1.0, 0.5, 1.0, 0.3};
  scene.goals[2].configuration = {1.0, -3.0, 0.0, 7.0, -7.0};  // joints free: not checked
  return scene;
}

std::string readTextFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(SceneValidator, AcceptsMobileManipulator) { EXPECT_NO_THROW(validateScene(armScene())); }

TEST(SceneValidator, AcceptsMobileManipulatorWithDefaultJointWeights) {
  Scene scene = armScene();
  scene.robot.arm.joint_weights.clear();
  EXPECT_NO_THROW(validateScene(scene));
}

TEST(SceneValidator, AcceptsShippedPandaWithForwardLookingStart) {
  Scene scene = validScene();
  scene.robot.kind = RobotKind::kMobileManipulator;
  scene.robot.arm.urdf = readTextFile(PTO_SOURCE_DIR "/scenes/robots/panda_mobile.urdf");
  scene.robot.arm.camera_link = "camera_link";
  scene.start = {-3.0, -3.0, 0.0, 0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8};
  for (Goal& goal : scene.goals) {
    goal.configuration.resize(10, 0.0);
    goal.box_min.resize(goal.box_min.empty() ? 0 : 10, -1.0);
    goal.box_max.resize(goal.box_max.empty() ? 0 : 10, 1.0);
  }
  EXPECT_NO_THROW(validateScene(scene));
  scene.start[6] = -0.05;  // panda_joint4 must stay below -0.0698
  EXPECT_TRUE(failsAt(scene, "start[6]"));
}

TEST(SceneValidator, RejectsMobileManipulatorWithoutUrdf) {
  Scene scene = armScene();
  scene.robot.arm.urdf.clear();
  EXPECT_TRUE(failsAt(scene, "robot.arm.urdf"));
}

TEST(SceneValidator, RejectsMalformedUrdf) {
  Scene scene = armScene();
  scene.robot.arm.urdf = "<robot name=\"arm\"><link name=\"a\">";
  EXPECT_TRUE(failsAt(scene, "robot.arm.urdf"));
}

TEST(SceneValidator, RejectsMissingCameraLink) {
  Scene scene = armScene();
  scene.robot.arm.camera_link.clear();
  EXPECT_TRUE(failsAt(scene, "robot.arm.camera_link"));
}

TEST(SceneValidator, RejectsUnknownCameraLink) {
  Scene scene = armScene();
  scene.robot.arm.camera_link = "wrist_camera";
  EXPECT_TRUE(failsAt(scene, "robot.arm.camera_link"));
}

// ----- A robot's own spheres (robot.spheres) ----------------------------------------------------

// armScene with its own spheres on base_link (inside its box) and turret (its sphere's centre).
Scene armSceneWithSpheres() {
  Scene scene = armScene();
  scene.robot.spheres = {{"base_link", {{Eigen::Vector3d(0.1, 0.0, 0.15), 0.3},
                                        {Eigen::Vector3d(-0.1, 0.0, 0.15), 0.3}}},
                         {"turret", {{Eigen::Vector3d::Zero(), 0.06}}}};
  return scene;
}

TEST(SceneValidator, AcceptsOwnSpheres) { EXPECT_NO_THROW(validateScene(armSceneWithSpheres())); }

TEST(SceneValidator, AcceptsALinkWithAnEmptySphereList) {
  Scene scene = armSceneWithSpheres();
  scene.robot.spheres[1].spheres.clear();
  EXPECT_NO_THROW(validateScene(scene));
}

TEST(SceneValidator, RejectsSpheresOnAnUnknownLink) {
  Scene scene = armSceneWithSpheres();
  scene.robot.spheres[1].link = "elbow";
  EXPECT_TRUE(failsAt(scene, "robot.spheres.links[1].link"));
}

TEST(SceneValidator, RejectsALinkListedTwice) {
  Scene scene = armSceneWithSpheres();
  scene.robot.spheres[1].link = "base_link";
  EXPECT_TRUE(failsAt(scene, "robot.spheres.links[1].link"));
}

TEST(SceneValidator, RejectsANegativeZeroOrHugeSphereRadius) {
  for (const double r : {-0.1, 0.0, 11.0, std::nan("")}) {
    Scene scene = armSceneWithSpheres();
    scene.robot.spheres[0].spheres[1].radius = r;
    EXPECT_TRUE(failsAt(scene, "robot.spheres.links[0].spheres[1].radius")) << r;
  }
}

TEST(SceneValidator, RejectsANonFiniteOrFarSphereCentre) {
  for (const double x : {std::nan(""), HUGE_VAL, 20.0}) {
    Scene scene = armSceneWithSpheres();
    scene.robot.spheres[0].spheres[0].centre.x() = x;
    const std::string field = std::isfinite(x) ? "robot.spheres.links[0].spheres[0].centre"
                                               : "robot.spheres.links[0].spheres[0].centre.x";
    EXPECT_TRUE(failsAt(scene, field)) << x;
  }
}

TEST(SceneValidator, RejectsASphereCentredOutsideItsLinksPrimitives) {
  Scene scene = armSceneWithSpheres();
  scene.robot.spheres[0].spheres[0].centre = Eigen::Vector3d(0.25, 0.0, 0.15);  // box: |x| <= 0.2
  EXPECT_TRUE(failsAt(scene, "robot.spheres.links[0].spheres[0].centre"));
  scene = armSceneWithSpheres();
  scene.robot.spheres.push_back({"camera_link", {{Eigen::Vector3d::Zero(), 0.01}}});  // no shapes
  EXPECT_TRUE(failsAt(scene, "robot.spheres.links[2].spheres[0].centre"));
}

TEST(SceneValidator, RejectsMoreSpheresThanTheLimit) {
  Scene scene = armSceneWithSpheres();
  scene.robot.spheres[0].spheres.resize(limits::kMaxRobotSpheres, scene.robot.spheres[0].spheres[0]);
  EXPECT_TRUE(failsAt(scene, "robot.spheres"));  // 4096 + the turret's one
  scene.robot.spheres[1].spheres.clear();
  EXPECT_NO_THROW(validateScene(scene));  // exactly the limit
}

TEST(SceneValidator, RejectsSpheresOnAPlanarRobot) {
  Scene scene = validScene();
  scene.robot.spheres = armSceneWithSpheres().robot.spheres;
  EXPECT_TRUE(failsAt(scene, "robot.spheres"));
}

TEST(SceneValidator, RejectsTheFootprintCheckerOnAnArm) {
  Scene scene = armScene();
  scene.planner.collision_checker = CollisionCheckerKind::kFootprint;
  EXPECT_TRUE(failsAt(scene, "planner.collision_checker"));
  scene = validScene();
  scene.planner.collision_checker = CollisionCheckerKind::kFootprint;
  EXPECT_NO_THROW(validateScene(scene));
}

TEST(SceneValidator, AcceptsCameraOnTheRootLink) {
  Scene scene = armScene();
  scene.robot.arm.camera_link = "base_link";
  EXPECT_NO_THROW(validateScene(scene));
}

TEST(SceneValidator, RejectsJointWeightsOfWrongCount) {
  Scene scene = armScene();
  scene.robot.arm.joint_weights = {0.5, 0.5, 0.5};
  EXPECT_TRUE(failsAt(scene, "robot.arm.joint_weights"));
}

TEST(SceneValidator, RejectsNonPositiveJointWeight) {
  Scene scene = armScene();
  scene.robot.arm.joint_weights[1] = 0.0;
  EXPECT_TRUE(failsAt(scene, "robot.arm.joint_weights[1]"));
  scene.robot.arm.joint_weights[1] = kNan;
  EXPECT_TRUE(failsAt(scene, "robot.arm.joint_weights[1]"));
  scene.robot.arm.joint_weights[0] = kInf;
  EXPECT_TRUE(failsAt(scene, "robot.arm.joint_weights[0]"));
}

TEST(SceneValidator, RejectsArmStartWithoutJoints) {
  Scene scene = armScene();
  scene.start = {-3.0, -3.0, 0.0};
  EXPECT_TRUE(failsAt(scene, "start"));
}

TEST(SceneValidator, RejectsArmStartJointOutsideItsLimits) {
  Scene scene = armScene();
  scene.start[3] = 1.01;
  EXPECT_TRUE(failsAt(scene, "start[3]"));
  scene = armScene();
  scene.start[4] = -0.001;
  EXPECT_TRUE(failsAt(scene, "start[4]"));
  scene.start[4] = 0.3;  // the limits themselves are inside
  scene.start[3] = -1.0;
  EXPECT_NO_THROW(validateScene(scene));
}

TEST(SceneValidator, RejectsNanInArmStartJoint) {
  Scene scene = armScene();
  scene.start[4] = kNan;
  EXPECT_TRUE(failsAt(scene, "start[4]"));
}

TEST(SceneValidator, RejectsArmGoalsWithoutJoints) {
  Scene scene = armScene();
  scene.goals[0].configuration = {3.0, 3.0, M_PI};
  EXPECT_TRUE(failsAt(scene, "goals[0].pose.configuration"));
  scene = armScene();
  scene.goals[1].box_min = {3.0, -1.0, -0.5};
  EXPECT_TRUE(failsAt(scene, "goals[1].box.min"));
  scene = armScene();
  scene.goals[1].box_max.push_back(0.0);
  EXPECT_TRUE(failsAt(scene, "goals[1].box.max"));
}

TEST(SceneValidator, RejectsNanInArmGoalJoint) {
  Scene scene = armScene();
  scene.goals[0].configuration[4] = kNan;
  EXPECT_TRUE(failsAt(scene, "goals[0].pose.configuration[4]"));
}

// The metric's dimension_weights weigh the base (x, y, yaw); the joints' are the arm's.
TEST(SceneValidator, ArmDimensionWeightsAreTheBasesThree) {
  Scene scene = armScene();
  scene.planner.cost.dimension_weights = {1.0, 1.0, 0.5};
  EXPECT_NO_THROW(validateScene(scene));
  scene.planner.cost.dimension_weights = {1.0, 1.0, 0.5, 0.5, 0.5};
  EXPECT_TRUE(failsAt(scene, "planner.cost.dimension_weights"));
}

// The footprint is not a mobile manipulator's body: a thin one does not limit the resolution.
TEST(SceneValidator, ArmIgnoresFootprintWidthForCollisionResolution) {
  Scene scene = armScene();
  scene.robot.footprint.radius = 0.01;
  scene.planner.collision_resolution = 0.05;
  EXPECT_NO_THROW(validateScene(scene));
  scene = validScene();
  scene.robot.footprint.radius = 0.01;
  scene.planner.collision_resolution = 0.05;
  EXPECT_TRUE(failsAt(scene, "planner.collision_resolution"));
}

TEST(SceneValidator, OtherKindsIgnoreTheArm) {
  Scene scene = validScene();
  scene.robot.arm.urdf = "not a URDF";
  scene.robot.arm.camera_link = "nowhere";
  scene.robot.arm.joint_weights = {-1.0};
  EXPECT_NO_THROW(validateScene(scene));
}

// ----- Sensors ----------------------------------------------------------------------------------

Sensor rangeSensor(const std::string& name, double max_range) {
  Sensor sensor;
  sensor.name = name;
  sensor.type = SensorType::kRange;
  sensor.range.mount.position = Eigen::Vector3d(0, 0, 0.4);
  sensor.range.max_range = max_range;
  return sensor;
}

Scene sensorScene() {
  Scene scene = validScene();
  Sensor front;
  front.name = "front";
  front.type = SensorType::kCamera;
  scene.robot.sensors = {front, rangeSensor("lidar", 2.5)};
  return scene;
}

TEST(SceneValidator, AcceptsCameraAndRangeSensors) {
  EXPECT_NO_THROW(validateScene(sensorScene()));
}

TEST(SceneValidator, RejectsSensorWithoutName) {
  Scene scene = sensorScene();
  scene.robot.sensors[1].name.clear();
  EXPECT_TRUE(failsAt(scene, "robot.sensors[1].name"));
}

TEST(SceneValidator, RejectsDuplicateSensorNames) {
  Scene scene = sensorScene();
  scene.robot.sensors[1].name = "front";
  EXPECT_TRUE(failsAt(scene, "robot.sensors[1].name"));
}

TEST(SceneValidator, RejectsTooLongSensorName) {
  Scene scene = sensorScene();
  scene.robot.sensors[0].name = std::string(limits::kMaxNameLength + 1, 's');
  EXPECT_TRUE(failsAt(scene, "robot.sensors[0].name"));
}

TEST(SceneValidator, RejectsTooManySensors) {
  Scene scene = validScene();
  for (std::size_t i = 0; i <= limits::kMaxSensors; ++i) {
    scene.robot.sensors.push_back(rangeSensor("s" + std::to_string(i), 1.0));
  }
  EXPECT_TRUE(failsAt(scene, "robot.sensors"));
  scene.robot.sensors.pop_back();
  EXPECT_NO_THROW(validateScene(scene));
}

TEST(SceneValidator, RejectsBadSensorCameraByItsPath) {
  Scene scene = sensorScene();
  scene.robot.sensors[0].camera.horizontal_fov_deg = 180.0;
  EXPECT_TRUE(failsAt(scene, "robot.sensors[0].camera.horizontal_fov_deg"));
}

TEST(SceneValidator, RejectsNonPositiveOrNonFiniteMaxRange) {
  for (double bad : {0.0, -1.0, kNan, kInf, 2.0 * limits::kMaxSensorRange}) {
    Scene scene = sensorScene();
    scene.robot.sensors[1].range.max_range = bad;
    EXPECT_TRUE(failsAt(scene, "robot.sensors[1].range.max_range")) << bad;
  }
}

TEST(SceneValidator, RejectsMinRangeNegativeOrNotBelowMax) {
  for (double bad : {-0.1, 2.5, 3.0, kNan}) {
    Scene scene = sensorScene();
    scene.robot.sensors[1].range.min_range = bad;
    EXPECT_TRUE(failsAt(scene, "robot.sensors[1].range.min_range")) << bad;
  }
  Scene scene = sensorScene();
  scene.robot.sensors[1].range.min_range = 2.4;
  EXPECT_NO_THROW(validateScene(scene));
}

TEST(SceneValidator, RejectsBadRangeMountAndProbeResolution) {
  Scene scene = sensorScene();
  scene.robot.sensors[1].range.mount.position.z() = kNan;
  EXPECT_TRUE(failsAt(scene, "robot.sensors[1].range.mount.position.z"));
  scene = sensorScene();
  scene.robot.sensors[1].range.probe_resolution = 0;
  EXPECT_TRUE(failsAt(scene, "robot.sensors[1].range.probe_resolution"));
}

TEST(SceneValidator, RejectsSensorLinkOnABaseRobot) {
  Scene scene = sensorScene();
  scene.robot.sensors[1].link = "base";
  EXPECT_TRUE(failsAt(scene, "robot.sensors[1].link"));
}

TEST(SceneValidator, ChecksSensorLinkOfAMobileManipulator) {
  Scene scene = armScene();
  scene.robot.sensors = {rangeSensor("lidar", 2.0)};
  EXPECT_NO_THROW(validateScene(scene));
  scene.robot.sensors[0].link = "turret";
  EXPECT_NO_THROW(validateScene(scene));
  scene.robot.sensors[0].link = "no_such_link";
  EXPECT_TRUE(failsAt(scene, "robot.sensors[0].link"));
  scene.robot.sensors[0].link.clear();
  // Several sensors on an arm, each on its link; every link is checked.
  scene.robot.sensors.push_back(rangeSensor("second", 1.0));
  scene.robot.sensors.back().link = "turret";
  EXPECT_NO_THROW(validateScene(scene));
  scene.robot.sensors.back().link = "no_such_link";
  EXPECT_TRUE(failsAt(scene, "robot.sensors[1].link"));
}

TEST(SceneValidator, RobotSensorsExpandsTheCameraShorthand) {
  Scene scene = armScene();
  const std::vector<Sensor> one = robotSensors(scene.robot);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].name, "camera");
  EXPECT_EQ(one[0].type, SensorType::kCamera);
  EXPECT_EQ(one[0].link, "camera_link");
  scene.robot.sensors = {rangeSensor("lidar", 2.0)};
  const std::vector<Sensor> listed = robotSensors(scene.robot);
  ASSERT_EQ(listed.size(), 1u);
  EXPECT_EQ(listed[0].name, "lidar");
  EXPECT_EQ(listed[0].link, "camera_link");
}

}  // namespace
}  // namespace pto::core
