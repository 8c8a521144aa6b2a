#include "pto/core/sensing/rendered_observation_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "pto/core/planning/planner.h"
#include "pto/core/sensing/ray_cast_observation_model.h"
#include "pto/core/testing/png_writer.h"
#include "pto/core/testing/test_scenes.h"
#include "pto/core/testing/tree_checker.h"

namespace pto::core {
namespace {

using Eigen::Vector3d;
using Seen = std::vector<std::pair<int, int>>;

using testing::cameraScene;
using testing::door;
using testing::item;

/// No geometry in either state, observed through a 0.2 m probe cube.
UncertainObject probeItem(const std::string& id, const Vector3d& at) {
  return testing::probeItem(id, at, 0.2);
}

/// Per object, the hypotheses in which one full image of that hypothesis' world (no culling, no
/// sharing) shows at least min_pixels of it: the brute force the model must match.
std::vector<HypothesisSet> bruteForce(RenderedObservationModel& model, const HypothesisSpace& hyps,
                                      int min_pixels, double x, double y, double yaw) {
  std::vector<HypothesisSet> seen(hyps.objectCount(), HypothesisSet(hyps.size()));
  for (int h = 0; h < hyps.size(); ++h) {
    const IdImage image = model.render(x, y, yaw, h);
    for (int o = 0; o < hyps.objectCount(); ++o) {
      if (image.pixels[o] >= min_pixels) seen[o].set(h);
    }
  }
  return seen;
}

void expectPartition(const HypothesisSpace& hyps, const std::vector<HypothesisSet>& visible,
                     const std::vector<OutcomeClass>& classes) {
  auto outcome = [&](int h) {
    Seen seen;
    for (int o = 0; o < hyps.objectCount(); ++o) {
      if (visible[o].test(h)) seen.emplace_back(o, hyps.stateOf(h, o));
    }
    return seen;
  };
  if (classes.empty()) {  // uninformative: every hypothesis has the same outcome
    for (int h = 1; h < hyps.size(); ++h) EXPECT_EQ(outcome(h), outcome(0)) << hyps.name(h);
    return;
  }
  HypothesisSet covered(hyps.size());
  std::set<Seen> outcomes;
  for (const auto& c : classes) {
    EXPECT_FALSE(c.hypotheses.intersects(covered)) << "classes overlap";
    covered |= c.hypotheses;
    EXPECT_TRUE(outcomes.insert(c.seen).second) << "two classes with the same outcome";
    c.hypotheses.forEach([&](int h) { EXPECT_EQ(c.seen, outcome(h)) << hyps.name(h); });
  }
  EXPECT_EQ(covered, hyps.all());
}

TEST(RenderedObservationModel, ObjectStraightAheadIsSeenInEveryState) {
  Scene scene = cameraScene();
  scene.objects.push_back(item("cup", 2.0, 0.0));
  const HypothesisSpace hyps(scene);
  RenderedObservationModel model(scene, hyps);
  const auto vis = model.visibility(0, 0, 0);
  EXPECT_EQ(vis[0], hyps.all());  // present: its solid; absent: its probe volume
  const auto classes = model.observe(0, 0, 0);
  ASSERT_EQ(classes.size(), 2U);
  expectPartition(hyps, vis, classes);
  EXPECT_EQ(model.stats().renders, 4U);  // the cup absent or present: 2 images per query
}

TEST(RenderedObservationModel, StaticWallHides) {
  Scene scene = cameraScene();
  scene.obstacles.push_back(testing::box(1.0, 0.0, 0.5, 0.1, 2.0, 1.0));
  scene.objects.push_back(item("cup", 2.0, 0.0));
  const HypothesisSpace hyps(scene);
  RenderedObservationModel model(scene, hyps);
  EXPECT_TRUE(model.visibility(0, 0, 0)[0].empty());
  EXPECT_TRUE(model.observe(0, 0, 0).empty());
  // Beside the wall's end it is seen.
  EXPECT_EQ(model.visibility(0, 2.5, -M_PI / 4)[0], hyps.all());
}

// Glass: a see-through static wall hides nothing; a see-through closed door hides nothing and is
// observed through its probe volume (it draws no pixels of its own).
TEST(RenderedObservationModel, SeeThroughSolidsHideNothing) {
  Scene scene = cameraScene();
  scene.obstacles.push_back(testing::box(1.0, 0.0, 0.5, 0.1, 2.0, 1.0));
  scene.obstacles[0].occludes = false;
  scene.objects.push_back(door("door", 1.5, 0.0, 1.0));
  scene.objects.push_back(item("cup", 2.5, 0.0));
  const HypothesisSpace hyps(scene);
  HypothesisSet open_only = hyps.all();
  open_only.subtract(hyps.stateMask(0, 1));
  EXPECT_EQ(RenderedObservationModel(scene, hyps).visibility(0, 0, 0)[1], open_only);
  for (Solid& solid : scene.objects[0].states[1].solids) solid.occludes = false;
  RenderedObservationModel glass(scene, hyps);
  const auto vis = glass.visibility(0, 0, 0);
  EXPECT_EQ(vis[1], hyps.all());
  EXPECT_EQ(vis[0], hyps.all());
}

/// Three doors side by side at x = 2, 100 degree camera: 8 hypotheses.
Scene threeDoorScene() {
  Scene scene = cameraScene();
  scene.robot.camera.horizontal_fov_deg = 100.0;
  scene.objects.push_back(door("a", 2.0, -1.5, 1.0));
  scene.objects.push_back(door("b", 2.0, 0.0, 1.0));
  scene.objects.push_back(door("c", 2.0, 1.5, 1.0));
  return scene;
}

// --- Range sensors (cube maps) and several sensors -------------------------------------------

using testing::cameraSensor;
using testing::rangeSensor;

/// Per object, the hypotheses in which some sensor's full images (every lens of it, nothing
/// culled or shared) show at least its min_pixels of the object, summed over its lenses.
std::vector<HypothesisSet> bruteForceSensors(RenderedObservationModel& model,
                                             const HypothesisSpace& hyps, double x, double y,
                                             double yaw) {
  std::vector<HypothesisSet> seen(hyps.objectCount(), HypothesisSet(hyps.size()));
  for (int h = 0; h < hyps.size(); ++h) {
    std::vector<std::vector<int>> pixels;  // per sensor, per object
    for (int lens = 0; lens < model.lensCount(); ++lens) {
      const int s = model.lensSensor(lens);
      if (static_cast<int>(pixels.size()) <= s) pixels.resize(s + 1, std::vector<int>(hyps.objectCount(), 0));
      const IdImage image = model.render(x, y, yaw, h, lens);
      for (int o = 0; o < hyps.objectCount(); ++o) pixels[s][o] += image.pixels[o];
    }
    for (std::size_t s = 0; s < pixels.size(); ++s) {
      for (int o = 0; o < hyps.objectCount(); ++o) {
        if (pixels[s][o] >= model.minPixels(static_cast<int>(s))) seen[o].set(h);
      }
    }
  }
  return seen;
}

// Items (0.2 m cubes) around a range sensor at height 0.4 with range [0.6, 2]: seen in every
// direction while their near surface is within range, not beyond, not when wholly within
// min_range; the yaw does not matter.
TEST(RenderedObservationModel, RangeSensorSeesAllAroundWithinItsRange) {
  Scene scene = cameraScene();
  scene.robot.sensors = {rangeSensor("lidar", 2.0, 0.6)};
  scene.objects.push_back(item("east", 1.85, 0.0));
  scene.objects.push_back(item("behind", -1.2, -1.2));    // 1.70 m
  scene.objects.push_back(item("far", 0.0, 2.3));         // near face at 2.2 m
  scene.objects.push_back(item("above", 0.0, -1.0, 2.1)); // 1.97 m, mostly on the +z face
  scene.objects.push_back(item("close", 0.3, 0.3));       // farthest corner 0.57 m
  const HypothesisSpace hyps(scene);
  RenderedObservationModel model(scene, hyps);
  ASSERT_EQ(model.lensCount(), 6);
  const auto vis = model.visibility(0, 0, 0.7);
  EXPECT_EQ(vis[0], hyps.all());
  EXPECT_EQ(vis[1], hyps.all());
  EXPECT_TRUE(vis[2].empty());
  EXPECT_EQ(vis[3], hyps.all());
  EXPECT_TRUE(vis[4].empty());
  EXPECT_EQ(model.visibility(0, 0, -2.0), vis);
  EXPECT_EQ(vis, bruteForceSensors(model, hyps, 0, 0, 0.7));
  // Moved 0.4 m north, the far one comes into range.
  EXPECT_EQ(model.visibility(0, 0.4, 0)[2], hyps.all());
}

// One item due east within range: only the +x face can see it, so only that face renders (one
// image per state of the item); nothing within range: no render at all.
TEST(RenderedObservationModel, RangeSensorRendersOnlyTheFacesThatCanSeeAnObject) {
  Scene scene = cameraScene();
  scene.robot.sensors = {rangeSensor("lidar", 2.5)};
  scene.objects.push_back(item("cup", 2.0, 0.0));
  const HypothesisSpace hyps(scene);
  RenderedObservationModel model(scene, hyps);
  EXPECT_EQ(model.visibility(0, 0, 0)[0], hyps.all());
  EXPECT_EQ(model.stats().renders, 2U);
  EXPECT_EQ(model.observe(0, 0, 0).size(), 2U);
  model.resetStats();
  EXPECT_TRUE(model.visibility(-1.0, 0, 0)[0].empty());  // 3 m: out of range
  EXPECT_EQ(model.stats().renders, 0U);
  EXPECT_EQ(model.stats().culled, 1U);
}

// A wall beyond the range neither shows nor hides; a wall within min_range still hides.
TEST(RenderedObservationModel, RangeSensorWallsBeyondRangeHideNothingButNearOnesDo) {
  Scene scene = cameraScene();
  scene.robot.sensors = {rangeSensor("lidar", 2.0, 0.5)};
  scene.objects.push_back(item("cup", 1.5, 0.0));
  scene.obstacles.push_back(testing::box(0.3, 0.0, 0.5, 0.05, 2.0, 1.0));  // within min_range
  const HypothesisSpace hyps(scene);
  EXPECT_TRUE(RenderedObservationModel(scene, hyps).visibility(0, 0, 0)[0].empty());
  scene.obstacles[0] = testing::box(2.5, 0.0, 0.5, 0.05, 2.0, 1.0);  // beyond the cup and range
  EXPECT_EQ(RenderedObservationModel(scene, hyps).visibility(0, 0, 0)[0], hyps.all());
}

// Hand-made cases against the ray-cast model and the expected answer: a range sensor hidden by a
// wall but not by glass; two cameras back to back seeing the union (4 classes); a camera and a
// range sensor, each seeing one of two items.
TEST(RenderedObservationModel, RangeAndSeveralSensorsMatchTheRayCastModelOnHandMadeCases) {
  struct Case {
    std::string name;
    Scene scene;
    std::vector<bool> seen;  // per object: in every hypothesis, or in none
    std::size_t classes;
  };
  std::vector<Case> cases;
  {
    Scene walled = cameraScene();
    walled.robot.sensors = {rangeSensor("lidar", 3.0)};
    walled.objects.push_back(item("cup", -2.0, 0.0));
    walled.obstacles.push_back(testing::box(-1.0, 0.0, 0.5, 0.05, 2.0, 1.0));
    cases.push_back({"wall", walled, {false}, 0});
    walled.obstacles[0].occludes = false;  // a glass partition
    cases.push_back({"glass", walled, {true}, 2});
  }
  {
    Scene two = cameraScene();
    Camera rear = two.robot.camera;
    rear.mount.yaw = M_PI;
    two.robot.sensors = {cameraSensor("front", two.robot.camera), cameraSensor("rear", rear)};
    two.objects.push_back(item("ahead", 2.0, 0.0));
    two.objects.push_back(item("behind", -2.0, 0.0));
    cases.push_back({"front and rear", two, {true, true}, 4});
    two.robot.sensors.pop_back();
    cases.push_back({"front only", two, {true, false}, 2});
    two.robot.sensors.push_back(rangeSensor("lidar", 1.5));
    two.objects.push_back(item("beside", 0.0, -1.2));  // out of the camera's view, in range
    cases.push_back({"front and lidar", two, {true, false, true}, 4});
  }
  for (const Case& c : cases) {
    const HypothesisSpace hyps(c.scene);
    RenderedObservationModel rendered(c.scene, hyps);
    const auto vis = rendered.visibility(0, 0, 0);
    EXPECT_EQ(vis, RayCastObservationModel(c.scene, hyps).visibility(0, 0, 0)) << c.name;
    for (std::size_t o = 0; o < c.seen.size(); ++o) {
      EXPECT_EQ(vis[o], c.seen[o] ? hyps.all() : HypothesisSet(hyps.size())) << c.name << " " << o;
    }
    const auto classes = rendered.observe(0, 0, 0);
    EXPECT_EQ(classes.size(), c.classes) << c.name;
    expectPartition(hyps, vis, classes);
  }
}

// Three doors seen by a front camera, a range sensor off centre and a rear camera, with glass:
// the culled, shared renders match every sensor's full per-hypothesis images on random poses.
TEST(RenderedObservationModel, SeveralSensorsMatchPerHypothesisImagesOnRandomPoses) {
  Scene scene = threeDoorScene();
  scene.obstacles.push_back(testing::box(3.5, 0.0, 0.5, 0.1, 6.0, 1.0));
  scene.obstacles.push_back(testing::box(0.5, -1.0, 0.5, 0.1, 1.0, 1.0));
  scene.obstacles.back().occludes = false;
  scene.objects.push_back(item("cup", 3.0, 0.2));
  Camera front = scene.robot.camera;
  front.width = 96;
  front.height = 64;
  Camera rear = front;
  rear.mount.yaw = M_PI;
  Sensor lidar = rangeSensor("lidar", 2.2, 0.3);
  lidar.range.mount.position = Vector3d(0.1, 0.05, 0.3);
  scene.robot.sensors = {cameraSensor("front", front), lidar, cameraSensor("rear", rear)};
  const HypothesisSpace hyps(scene);
  RenderedObservationModel model(scene, hyps);
  ASSERT_EQ(model.lensCount(), 8);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-1.0, 2.5);
  std::uniform_real_distribution<double> uy(-2.5, 2.5);
  std::uniform_real_distribution<double> uyaw(-M_PI, M_PI);
  int informative = 0;
  for (int i = 0; i < 8; ++i) {
    const double x = ux(rng);
    const double y = uy(rng);
    const double yaw = uyaw(rng);
    const auto vis = model.visibility(x, y, yaw);
    EXPECT_EQ(vis, bruteForceSensors(model, hyps, x, y, yaw)) << x << " " << y << " " << yaw;
    const auto classes = model.observe(x, y, yaw);
    informative += !classes.empty();
    expectPartition(hyps, vis, classes);
  }
  EXPECT_GE(informative, 3);
}

TEST(RenderedObservationModel, TheRobotsOwnBodyHidesWhatIsBehindIt) {
  // observeFrom: a camera pose given directly (an arm's hand) and the robot's body as solids.
  Scene scene = cameraScene();
  scene.objects.push_back(item("cup", 2.0, 0.0));
  const HypothesisSpace hyps(scene);
  RenderedObservationModel model(scene, hyps);
  const Eigen::Isometry3d camera = model.cameraPose(0, 0, 0);
  EXPECT_EQ(model.visibilityFrom(camera, {})[0], hyps.all());
  const std::vector<Solid> arm = {testing::box(0.5, 0.0, 0.4, 0.1, 0.6, 0.6)};
  EXPECT_TRUE(model.visibilityFrom(camera, arm)[0].empty());
  EXPECT_TRUE(model.observeFrom(camera, arm).empty());
  // The body is drawn for that query only: the next one sees the cup again.
  EXPECT_EQ(model.observeFrom(camera, {}).size(), 2U);
  EXPECT_EQ(model.visibility(0, 0, 0)[0], hyps.all());
}

TEST(RenderedObservationModel, OutsideTheFieldOfViewIsNotSeen) {
  Scene scene = cameraScene();
  scene.objects.push_back(item("cup", 2.0, 0.0));
  const HypothesisSpace hyps(scene);
  RenderedObservationModel model(scene, hyps);
  // Half fov 30 degrees: at 40 degrees off axis the cup is out of the image, at 20 it is in.
  EXPECT_TRUE(model.visibility(0, 0, 40.0 * M_PI / 180.0)[0].empty());
  EXPECT_TRUE(model.visibility(0, 0, -40.0 * M_PI / 180.0)[0].empty());
  EXPECT_EQ(model.visibility(0, 0, 20.0 * M_PI / 180.0)[0], hyps.all());
  // Vertically too: a cup 2 m up at 2 m range is at 45 degrees elevation.
  Scene high = cameraScene();
  high.objects.push_back(item("cup", 2.0, 0.0, 2.4));
  const HypothesisSpace high_hyps(high);
  RenderedObservationModel high_model(high, high_hyps);
  EXPECT_TRUE(high_model.visibility(0, 0, 0)[0].empty());
}

TEST(RenderedObservationModel, BeyondTheFarPlaneIsNotSeen) {
  Scene scene = cameraScene();
  scene.objects.push_back(item("cup", 6.0, 0.0));
  const HypothesisSpace hyps(scene);
  RenderedObservationModel model(scene, hyps);
  EXPECT_TRUE(model.visibility(0, 0, 0)[0].empty());
  EXPECT_EQ(model.stats().renders, 0U);  // culled: not even rendered
  EXPECT_EQ(model.visibility(1.5, 0, 0)[0], hyps.all());  // 4.5 m: in range
}

TEST(RenderedObservationModel, ClosedDoorHidesExactlyWhereClosed) {
  Scene scene = cameraScene();
  scene.obstacles.push_back(testing::box(1.0, 1.5, 0.5, 0.05, 1.0, 1.0));
  scene.obstacles.push_back(testing::box(1.0, -1.5, 0.5, 0.05, 1.0, 1.0));
  scene.objects.push_back(door("door", 1.0, 0.0, 2.0));
  scene.objects.push_back(item("cup", 2.0, 0.0));
  const HypothesisSpace hyps(scene);
  RenderedObservationModel model(scene, hyps);
  const auto vis = model.visibility(0, 0, 0);
  EXPECT_EQ(vis[0], hyps.all());  // the door is seen open or closed
  EXPECT_EQ(vis[1], hyps.stateMask(0, 0));  // the cup only through the open door
  const auto classes = model.observe(0, 0, 0);
  EXPECT_EQ(classes.size(), 3U);  // closed; open + cup absent; open + cup present
  expectPartition(hyps, vis, classes);
  EXPECT_EQ(vis, bruteForce(model, hyps, scene.robot.camera.min_pixels, 0, 0, 0));
}

TEST(RenderedObservationModel, TwoObjectsInOneImageAreBothSeen) {
  Scene scene = cameraScene();
  scene.objects.push_back(item("left", 2.0, 0.5));
  scene.objects.push_back(item("right", 2.0, -0.5));
  const HypothesisSpace hyps(scene);
  RenderedObservationModel model(scene, hyps);
  const auto vis = model.visibility(0, 0, 0);
  EXPECT_EQ(vis[0], hyps.all());
  EXPECT_EQ(vis[1], hyps.all());
  const auto classes = model.observe(0, 0, 0);
  EXPECT_EQ(classes.size(), 4U);
  expectPartition(hyps, vis, classes);
}

TEST(RenderedObservationModel, AbsentItemIsObservedThroughItsProbe) {
  Scene scene = cameraScene();
  scene.objects.push_back(probeItem("dog", Vector3d(2.0, 0.0, 0.4)));
  scene.objects.push_back(item("cup", 2.0, 1.0));
  const HypothesisSpace hyps(scene);
  RenderedObservationModel model(scene, hyps);
  EXPECT_EQ(model.visibility(0, 0, 0)[0], hyps.all());
  // The probe hides nothing: the cup behind it (seen along the line through both) stays visible.
  Scene behind = cameraScene();
  behind.objects.push_back(probeItem("dog", Vector3d(1.0, 0.0, 0.4)));
  behind.objects.push_back(item("cup", 2.0, 0.0));
  const HypothesisSpace behind_hyps(behind);
  RenderedObservationModel behind_model(behind, behind_hyps);
  const auto vis = behind_model.visibility(0, 0, 0);
  EXPECT_EQ(vis[0], behind_hyps.all());
  EXPECT_EQ(vis[1], behind_hyps.all());
  // A wall in front hides the probe.
  Scene walled = cameraScene();
  walled.obstacles.push_back(testing::box(1.0, 0.0, 0.5, 0.1, 2.0, 1.0));
  walled.objects.push_back(probeItem("dog", Vector3d(2.0, 0.0, 0.4)));
  const HypothesisSpace walled_hyps(walled);
  RenderedObservationModel walled_model(walled, walled_hyps);
  EXPECT_TRUE(walled_model.visibility(0, 0, 0)[0].empty());
}

TEST(RenderedObservationModel, NoRenderWhenNothingIsInView) {
  Scene scene = cameraScene();
  scene.objects.push_back(item("cup", 2.0, 0.0));
  scene.objects.push_back(door("door", 1.0, 0.0, 1.0));
  const HypothesisSpace hyps(scene);
  RenderedObservationModel model(scene, hyps);
  EXPECT_TRUE(model.observe(0, 0, M_PI).empty());
  EXPECT_TRUE(model.observe(0, 0, M_PI / 2).empty());
  EXPECT_EQ(model.stats().renders, 0U);
  EXPECT_EQ(model.stats().culled, 2U);
  EXPECT_EQ(model.stats().queries, 2U);
}

TEST(RenderedObservationModel, RendersAtMostOncePerOccluderCombination) {
  Scene scene = threeDoorScene();
  scene.objects.push_back(probeItem("dog", Vector3d(3.0, 0.0, 0.4)));  // probe only: no occluder
  const HypothesisSpace hyps(scene);
  ASSERT_EQ(hyps.size(), 16);
  RenderedObservationModel model(scene, hyps);
  const auto vis = model.visibility(0, 0, 0);
  EXPECT_EQ(model.stats().renders, 8U);  // 2^3 door combinations, shared by the dog's 2 states
  for (int o = 0; o < 3; ++o) EXPECT_EQ(vis[o], hyps.all());
  EXPECT_EQ(vis[3], hyps.stateMask(1, 0));  // the dog through the middle door, when open
  EXPECT_EQ(vis, bruteForce(model, hyps, scene.robot.camera.min_pixels, 0, 0, 0));
  // Looking away from door a (and past the dog): fewer combinations in view.
  model.resetStats();
  const double yaw = 70.0 * M_PI / 180.0;
  const auto turned = model.visibility(0, 0, yaw);
  EXPECT_LE(model.stats().renders, 4U);
  EXPECT_GE(model.stats().renders, 1U);
  EXPECT_TRUE(turned[0].empty());
  EXPECT_EQ(turned, bruteForce(model, hyps, scene.robot.camera.min_pixels, 0, 0, yaw));
}

TEST(RenderedObservationModel, ManyOverlappingProbesAreCountedSeparately) {
  // 34 objects without geometry, seen only through probes, more than one pass of 32 colour bits;
  // each probe row overlaps the one behind it in the image.
  Scene scene = cameraScene();
  for (int i = 0; i < 34; ++i) {
    const double y = -0.45 + 0.15 * (i % 7);
    const double z = 0.1 + 0.15 * (i / 7);
    scene.objects.push_back(probeItem("p" + std::to_string(i), Vector3d(3.0 + 0.05 * i, y, z)));
  }
  scene.hypotheses.generation = HypothesisGeneration::kExactlyOnePresent;
  const HypothesisSpace hyps(scene);
  ASSERT_EQ(hyps.size(), 34);
  RenderedObservationModel model(scene, hyps);
  const auto vis = model.visibility(0, 0, 0);
  for (int o = 0; o < 34; ++o) EXPECT_EQ(vis[o], hyps.all()) << o;
  EXPECT_EQ(model.stats().renders, 1U);  // no occluders: one image serves every hypothesis
  EXPECT_EQ(model.observe(0, 0, 0).size(), 34U);
}

TEST(RenderedObservationModel, MatchesPerHypothesisImagesOnRandomPoses) {
  Scene scene = threeDoorScene();
  scene.obstacles.push_back(testing::box(3.5, 0.0, 0.5, 0.1, 6.0, 1.0));
  scene.objects.push_back(item("cup", 3.0, 0.2));
  const HypothesisSpace hyps(scene);
  RenderedObservationModel model(scene, hyps);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(-1.0, 1.5);
  std::uniform_real_distribution<double> uy(-2.5, 2.5);
  std::uniform_real_distribution<double> uyaw(-M_PI, M_PI);
  for (int i = 0; i < 15; ++i) {
    const double x = ux(rng);
    const double y = uy(rng);
    const double yaw = uyaw(rng);
    const auto vis = model.visibility(x, y, yaw);
    EXPECT_EQ(vis, bruteForce(model, hyps, scene.robot.camera.min_pixels, x, y, yaw))
        << x << " " << y << " " << yaw;
    expectPartition(hyps, vis, model.observe(x, y, yaw));
  }
}

TEST(RenderedObservationModel, ModelsOnTwoThreadsAgreeWithSerial) {
  Scene scene = threeDoorScene();
  scene.objects.push_back(item("cup", 3.0, 0.2));
  const HypothesisSpace hyps(scene);
  std::vector<std::array<double, 3>> poses;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 40; ++i) poses.push_back({u(rng), 2.0 * u(rng), u(rng)});
  auto run = [&](std::vector<std::vector<HypothesisSet>>& out) {
    RenderedObservationModel model(scene, hyps);
    for (const auto& p : poses) out.push_back(model.visibility(p[0], p[1], p[2]));
  };
  std::vector<std::vector<HypothesisSet>> serial;
  run(serial);
  std::vector<std::vector<HypothesisSet>> first;
  std::vector<std::vector<HypothesisSet>> second;
  std::thread t1([&] { run(first); });
  std::thread t2([&] { run(second); });
  t1.join();
  t2.join();
  EXPECT_EQ(first, serial);
  EXPECT_EQ(second, serial);
}

TEST(RenderedObservationModel, SavesAnIdImageAsPng) {
  Scene scene = cameraScene();
  scene.obstacles.push_back(testing::box(2.5, 0.0, 0.25, 0.1, 4.0, 0.5));  // low wall behind
  scene.objects.push_back(door("door", 1.5, -0.6, 0.6));
  scene.objects.push_back(item("cup", 2.0, 0.3));
  UncertainObject ball;
  ball.id = "ball";
  Solid sphere;
  sphere.shape.type = ShapeType::kSphere;
  sphere.shape.radius = 0.15;
  sphere.pose.position = Vector3d(2.0, 0.8, 0.7);
  ball.states = {ObjectState{"absent", {}}, ObjectState{"present", {sphere}}};
  scene.objects.push_back(ball);
  UncertainObject post;
  post.id = "post";
  Solid cylinder;
  cylinder.shape.type = ShapeType::kCylinder;
  cylinder.shape.radius = 0.1;
  cylinder.shape.length = 0.8;
  cylinder.pose.position = Vector3d(2.2, -0.1, 0.4);
  post.states = {ObjectState{"absent", {}}, ObjectState{"present", {cylinder}}};
  scene.objects.push_back(post);
  const HypothesisSpace hyps(scene);
  RenderedObservationModel model(scene, hyps);
  // Door closed, cup present, ball present, post absent (seen through its probe).
  int h = -1;
  for (int k = 0; k < hyps.size(); ++k) {
    if (hyps.stateOf(k, 0) == 1 && hyps.stateOf(k, 1) == 1 && hyps.stateOf(k, 2) == 1 &&
        hyps.stateOf(k, 3) == 0) {
      h = k;
    }
  }
  ASSERT_GE(h, 0);
  const IdImage image = model.render(0, 0, 0, h);
  ASSERT_EQ(image.width, 224);
  ASSERT_EQ(image.height, 224);
  const std::uint8_t palette[][3] = {{230, 60, 50}, {60, 170, 70}, {60, 100, 230}, {240, 200, 40}};
  std::vector<std::uint8_t> rgb;
  std::set<int> ids;
  for (int id : image.ids) {
    ids.insert(id);
    if (id == IdImage::kBackground) {
      rgb.insert(rgb.end(), {20, 20, 30});
    } else if (id == IdImage::kStatic) {
      rgb.insert(rgb.end(), {150, 150, 150});
    } else {
      rgb.insert(rgb.end(), palette[id % 4], palette[id % 4] + 3);
    }
  }
  EXPECT_EQ(ids, (std::set<int>{IdImage::kBackground, IdImage::kStatic, 0, 1, 2, 3}));
  const std::string path = "rendered_id_image.png";
  ASSERT_TRUE(writePng(path, image.width, image.height, rgb));
  ASSERT_TRUE(std::filesystem::exists(path));
  EXPECT_GT(std::filesystem::file_size(path), 224U * 224U * 3U);
  std::printf("wrote %s\n", std::filesystem::absolute(path).c_str());
}

TEST(RenderedObservationModel, PlannerSolvesTwoDoorsWithTheRenderedCamera) {
  Scene scene = testing::twoDoorScene();
  scene.planner.observation_model = ObservationModelKind::kRendered;
  const auto problem = Problem::create(scene);
  const PlanResult r = Planner(problem).solve();
  ASSERT_EQ(r.status, PlanStatus::kComplete) << r.message;
  EXPECT_GE(r.tree->observationCount(), 1);
  for (const auto& p : TreeChecker(problem).check(*r.tree)) ADD_FAILURE() << p;
  std::printf("two doors, rendered camera: expected cost %.3f, %d observations, %llu vertices\n",
              r.tree->expected_cost, r.tree->observationCount(),
              static_cast<unsigned long long>(r.stats.vertices));
}

}  // namespace
}  // namespace pto::core
