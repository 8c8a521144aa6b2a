#include "pto/core/collision/collision_world.h"

#include <cmath>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pto/core/testing/checker_agreement.h"
#include "pto/core/testing/reference_collision.h"
#include "pto/core/testing/test_scenes.h"

namespace pto::core {
namespace {

using testing::cylinder;
using testing::sphere;

/// Seven binary uncertain objects (128 hypotheses: masks of two words) of every shape type, some
/// with geometry in both states, one with several solids, one hanging above the robot's height.
/// Box footprint, offset from the reference point, so yaw matters.
Scene sevenObjectScene(RobotKind kind) {
  Scene scene;
  scene.id = "seven";
  scene.robot.kind = kind;
  scene.robot.footprint.type = FootprintType::kBox;
  scene.robot.footprint.size = Eigen::Vector2d(0.5, 0.3);
  scene.robot.footprint.offset = Eigen::Vector2d(0.1, 0.0);
  scene.robot.footprint.height = 0.5;
  scene.robot.turning_radius = 0.5;
  scene.robot.bounds = Bounds2{-4, 4, -4, 4};
  scene.obstacles.push_back(testing::box(0.0, 3.0, 0.5, 6.0, 0.1, 1.0));
  scene.obstacles.push_back(cylinder(-2.5, -2.5, 0.5, 0.3, 1.0));
  auto binary = [&](const std::string& id, const std::string& s0, std::vector<Solid> g0,
                    const std::string& s1, std::vector<Solid> g1) {
    UncertainObject o;
    o.id = id;
    o.states.push_back(ObjectState{s0, std::move(g0)});
    o.states.push_back(ObjectState{s1, std::move(g1)});
    scene.objects.push_back(std::move(o));
  };
  binary("door", "open", {}, "closed", {testing::box(-1.0, 3.0, 0.5, 1.0, 0.1, 1.0)});
  binary("crate", "absent", {}, "present", {testing::box(1.5, 1.0, 0.3, 0.6, 0.4, 0.6, 0.4)});
  binary("barrel", "present", {cylinder(-1.5, 0.5, 0.4, 0.35, 0.8)}, "absent", {});
  binary("ball", "absent", {}, "present", {sphere(0.0, -1.0, 0.25, 0.25)});
  binary("car", "left", {testing::box(2.0, -2.0, 0.4, 1.2, 0.6, 0.8, -0.3)}, "right",
         {testing::box(2.6, -2.3, 0.4, 1.2, 0.6, 0.8, -0.3)});
  binary("gate", "closed",
         {testing::box(-0.5, 1.5, 0.5, 0.8, 0.05, 1.0, 0.8), testing::box(0.3, 1.5, 0.5, 0.8, 0.05, 1.0, -0.8)},
         "open", {});
  // A lamp whose shade hangs above the robot (z in [0.6, 1.0]) on a thin pole.
  binary("lamp", "absent", {}, "present",
         {testing::box(-2.5, 1.0, 0.8, 1.0, 1.0, 0.4), cylinder(-2.5, 1.0, 0.3, 0.03, 0.6)});
  scene.hypotheses.generation = HypothesisGeneration::kAllCombinations;
  return scene;
}

/// All solids that can be in the scene: static and every state's.
std::vector<Solid> allSolids(const Scene& scene) {
  std::vector<Solid> out = scene.obstacles;
  for (const auto& o : scene.objects) {
    for (const auto& s : o.states) out.insert(out.end(), s.solids.begin(), s.solids.end());
  }
  return out;
}

/// Random robot poses, half uniform in the bounds and half close to some solid, where the masks
/// are interesting.
struct PoseSampler {
  const Scene& scene;
  std::vector<Solid> solids;
  std::mt19937_64 rng;
  PoseSampler(const Scene& s, std::uint64_t seed) : scene(s), solids(allSolids(s)), rng(seed) {}

  void operator()(double& x, double& y, double& yaw) {
    const Bounds2& b = scene.robot.bounds;
    std::uniform_real_distribution<double> ux(b.x_min, b.x_max), uy(b.y_min, b.y_max);
    std::uniform_real_distribution<double> near(-0.7, 0.7), uyaw(-M_PI, M_PI);
    std::uniform_int_distribution<std::size_t> pick(0, solids.size() - 1);
    if (std::bernoulli_distribution(0.5)(rng) || solids.empty()) {
      x = ux(rng);
      y = uy(rng);
    } else {
      const Eigen::Vector3d& c = solids[pick(rng)].pose.position;
      x = c.x() + near(rng);
      y = c.y() + near(rng);
    }
    yaw = scene.robot.kind == RobotKind::kDisk ? 0.0 : uyaw(rng);
  }
};

struct PoseStats {
  int poses = 0;
  int partial = 0;  // poses whose mask is neither empty nor full
  int empty = 0;
};

PoseStats checkPoseMasks(const Scene& scene, int n_poses, std::uint64_t seed) {
  const HypothesisSpace hyps(scene);
  CollisionWorld world(scene, hyps);
  std::vector<std::vector<Solid>> worlds;
  for (int h = 0; h < hyps.size(); ++h) worlds.push_back(hypothesisWorld(scene, hyps, h));
  PoseSampler sample(scene, seed);
  PoseStats stats;
  for (int i = 0; i < n_poses; ++i) {
    double x, y, yaw;
    sample(x, y, yaw);
    const HypothesisSet mask = world.poseMask(x, y, yaw);
    EXPECT_EQ(mask.size(), hyps.size());
    for (int h = 0; h < hyps.size(); ++h) {
      const bool free = !ReferenceCollision::collides(scene.robot, worlds[h], x, y, yaw);
      EXPECT_EQ(mask.test(h), free) << scene.id << ": pose (" << x << ", " << y << ", " << yaw
                                    << ") hypothesis " << hyps.name(h);
    }
    ++stats.poses;
    stats.partial += !mask.empty() && mask.count() < hyps.size();
    stats.empty += mask.empty();
  }
  EXPECT_EQ(world.stats().pose_checks, static_cast<std::uint64_t>(n_poses));
  return stats;
}

TEST(CollisionWorld, PoseMasksMatchPerHypothesisChecksTwoDoors) {
  const PoseStats s = checkPoseMasks(testing::twoDoorScene(), 500, 1);
  EXPECT_GT(s.partial, 10);
  EXPECT_GT(s.empty, 10);
}

TEST(CollisionWorld, PoseMasksMatchPerHypothesisChecksCorridor) {
  // The corridor's robot is tiny (r = 0.02): sample near the wall to hit things.
  Scene scene = testing::corridorScene();
  scene.robot.bounds = Bounds2{3.9, 4.1, -1.0, 2.5};
  const PoseStats s = checkPoseMasks(scene, 500, 2);
  EXPECT_GT(s.partial, 10);
  EXPECT_GT(s.empty, 10);
}

TEST(CollisionWorld, PoseMasksMatchPerHypothesisChecks128Hypotheses) {
  const Scene scene = sevenObjectScene(RobotKind::kSE2);
  ASSERT_EQ(HypothesisSpace(scene).size(), 128);
  const PoseStats s = checkPoseMasks(scene, 500, 3);
  EXPECT_GT(s.partial, 50);
  EXPECT_GT(s.empty, 5);
}

TEST(CollisionWorld, HangingGeometryAboveTheRobotDoesNotCollide) {
  const Scene scene = sevenObjectScene(RobotKind::kSE2);
  const HypothesisSpace hyps(scene);
  CollisionWorld world(scene, hyps);
  // Under the lamp shade (z >= 0.6 > robot height 0.5), beside its pole.
  const HypothesisSet under = world.poseMask(-2.5, 1.3, 0.0);
  EXPECT_EQ(under, hyps.all());
  // On the pole: free exactly where the lamp is absent.
  const HypothesisSet pole = world.poseMask(-2.6, 1.0, 0.0);
  EXPECT_EQ(pole, hyps.stateMask(hyps.objectIndex("lamp"), 0));
  // In the static wall: nothing.
  EXPECT_TRUE(world.poseMask(2.0, 3.0, 0.0).empty());
  // Where both car states overlap (the car is there either way), nothing either.
  EXPECT_TRUE(world.poseMask(2.3, -2.15, -0.3).empty());
}

/// Collision of the robot at a pose with each solid of `solids`, skipping solids that are
/// certainly out of reach (their bounding sphere farther than the footprint radius).
std::vector<char> perSolidCollisions(const Robot& robot, const std::vector<Solid>& solids,
                                     const std::vector<double>& reach, double footprint_radius,
                                     double x, double y, double yaw) {
  std::vector<char> out(solids.size(), 0);
  for (std::size_t i = 0; i < solids.size(); ++i) {
    const Eigen::Vector3d& c = solids[i].pose.position;
    if (std::hypot(c.x() - x, c.y() - y) > footprint_radius + reach[i] + 1e-6) continue;
    out[i] = ReferenceCollision::collides(robot, {solids[i]}, x, y, yaw);
  }
  return out;
}

struct MotionStats {
  int motions = 0;
  long pairs = 0;               // (motion, hypothesis) pairs with both end states free
  long free_in_mask = 0;        // pairs motionMask calls free
  long unsafe = 0;              // motionMask free, dense check collides
  long conservative = 0;        // motionMask collides, dense check free
  long partial = 0;             // motions whose mask is a strict, non-empty subset of endpoints
};

/// Compares motionMask with a dense per-hypothesis check: states every `dense_step` metres of
/// sweep, each checked against the static obstacles and that hypothesis' state solids.
MotionStats checkMotionMasks(const Scene& scene, int n_motions, double resolution,
                             std::uint64_t seed) {
  constexpr double kDenseStep = 0.002;
  const HypothesisSpace hyps(scene);
  CollisionWorld world(scene, hyps);
  const ConfigurationSpace space(scene.robot, scene.planner.cost);
  // Solids indexed: static first, then per (object, state); per hypothesis the solid indices of
  // its world.
  std::vector<Solid> solids = scene.obstacles;
  std::vector<std::vector<std::vector<int>>> state_solids(hyps.objectCount());
  for (int o = 0; o < hyps.objectCount(); ++o) {
    state_solids[o].resize(hyps.stateCount(o));
    for (int s = 0; s < hyps.stateCount(o); ++s) {
      for (const auto& solid : scene.objects[o].states[s].solids) {
        state_solids[o][s].push_back(static_cast<int>(solids.size()));
        solids.push_back(solid);
      }
    }
  }
  std::vector<double> reach;
  for (const auto& s : solids) reach.push_back(boundingRadius(s.shape));
  std::vector<std::vector<int>> world_of(hyps.size());
  for (int h = 0; h < hyps.size(); ++h) {
    for (int i = 0; i < static_cast<int>(scene.obstacles.size()); ++i) world_of[h].push_back(i);
    for (int o = 0; o < hyps.objectCount(); ++o) {
      for (int i : state_solids[o][hyps.stateOf(h, o)]) world_of[h].push_back(i);
    }
  }

  // Motions: mostly across a solid (from one side of its centre to the other), some random short
  // ones anywhere.
  PoseSampler sample(scene, seed);
  std::mt19937_64& rng = sample.rng;
  std::uniform_real_distribution<double> step(-0.35, 0.35), turn(-0.6, 0.6), side(0.1, 0.9);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  std::uniform_int_distribution<std::size_t> pick(0, solids.size() - 1);
  const bool turns = scene.robot.kind != RobotKind::kDisk;
  auto* a = space.allocState();
  auto* b = space.allocState();
  auto* s = space.allocState();
  MotionStats stats;
  while (stats.motions < n_motions) {
    double x, y, yaw;
    if (std::bernoulli_distribution(0.7)(rng)) {
      const Eigen::Vector3d& c = solids[pick(rng)].pose.position;
      const double dir = angle(rng);
      const double r = side(rng);
      x = c.x() + r * std::cos(dir);
      y = c.y() + r * std::sin(dir);
      yaw = turns ? dir + M_PI + turn(rng) : 0.0;  // facing roughly across the solid
      space.setPose2(x, y, yaw, a);
      const double r2 = side(rng);
      space.setPose2(c.x() - r2 * std::cos(dir) + 0.3 * step(rng),
                     c.y() - r2 * std::sin(dir) + 0.3 * step(rng), yaw + (turns ? turn(rng) : 0.0),
                     b);
    } else {
      sample(x, y, yaw);
      space.setPose2(x, y, yaw, a);
      space.setPose2(x + step(rng), y + step(rng), yaw + (turns ? turn(rng) : 0.0), b);
    }
    const double sweep = space.sweepBound(a, b);
    if (sweep > 4.0) continue;  // a car's long detour: keep the dense check affordable
    double bx, by, byaw;
    space.pose2(b, bx, by, byaw);
    const HypothesisSet endpoints = world.poseMask(x, y, yaw) & world.poseMask(bx, by, byaw);
    if (endpoints.empty()) continue;
    ++stats.motions;
    ConfigurationSpace::Motion motion(space, a, b);
    const HypothesisSet mask = world.motionMask(space, motion, sweep, endpoints, resolution);
    EXPECT_TRUE(mask.isSubsetOf(endpoints));
    stats.partial += !mask.empty() && mask != endpoints;

    // Dense check.
    ConfigurationSpace::Motion dense(space, a, b);
    HypothesisSet dense_free = endpoints;
    const int n = std::max(2, static_cast<int>(std::ceil(sweep / kDenseStep)));
    for (int k = 1; k < n && !dense_free.empty(); ++k) {
      dense.at(static_cast<double>(k) / n, s);
      double sx, sy, syaw;
      space.pose2(s, sx, sy, syaw);
      const std::vector<char> hit =
          perSolidCollisions(scene.robot, solids, reach, space.footprintRadius(), sx, sy, syaw);
      HypothesisSet still = dense_free;
      dense_free.forEach([&](int h) {
        for (int i : world_of[h]) {
          if (hit[i]) {
            still.reset(h);
            break;
          }
        }
      });
      dense_free = still;
    }
    endpoints.forEach([&](int h) {
      ++stats.pairs;
      const bool claimed = mask.test(h), actual = dense_free.test(h);
      stats.free_in_mask += claimed;
      if (claimed && !actual) {
        ++stats.unsafe;
        ADD_FAILURE_AT(__FILE__, __LINE__)
            << scene.id << ": motionMask says free but a dense check collides, hypothesis "
            << hyps.name(h) << ", from (" << x << ", " << y << ", " << yaw << ") to (" << bx
            << ", " << by << ", " << byaw << ")";
      }
      stats.conservative += !claimed && actual;
    });
  }
  space.freeState(a);
  space.freeState(b);
  space.freeState(s);
  std::cout << "[ motion   ] " << scene.id << " kind=" << static_cast<int>(scene.robot.kind)
            << " resolution=" << resolution << ": " << stats.motions << " motions, " << stats.pairs
            << " (motion, hypothesis) pairs, " << stats.free_in_mask << " free by mask, "
            << stats.partial << " partial masks, " << stats.unsafe << " unsafe, "
            << stats.conservative << " conservative disagreements ("
            << 100.0 * static_cast<double>(stats.conservative) /
                   static_cast<double>(std::max(1L, stats.pairs))
            << "%)\n";
  return stats;
}

// The soundness direction is exact: whatever motionMask calls free, a dense check finds free.
// The other direction may differ only near contact (motionMask counts clearance <= 1e-4 m as
// contact, and the dense check can step over a graze thinner than 2 mm); allowed up to 2% of
// (motion, hypothesis) pairs.
constexpr double kMaxConservativeRate = 0.02;

void expectMotionAgreement(const MotionStats& s, int min_partial) {
  EXPECT_EQ(s.unsafe, 0);
  EXPECT_LE(static_cast<double>(s.conservative), kMaxConservativeRate * static_cast<double>(s.pairs));
  EXPECT_GE(s.partial, min_partial);  // the motions exercise the masks
  EXPECT_GT(s.free_in_mask, 0);
}

TEST(CollisionWorld, MotionMasksMatchDenseChecksTwoDoors) {
  expectMotionAgreement(checkMotionMasks(testing::twoDoorScene(), 200, 1e-4, 11), 5);
}

TEST(CollisionWorld, MotionMasksMatchDenseChecksCorridor) {
  Scene scene = testing::corridorScene();
  scene.robot.bounds = Bounds2{3.6, 4.4, -1.0, 2.5};
  expectMotionAgreement(checkMotionMasks(scene, 200, 1e-4, 12), 5);
}

TEST(CollisionWorld, MotionMasksMatchDenseChecks128Hypotheses) {
  expectMotionAgreement(checkMotionMasks(sevenObjectScene(RobotKind::kSE2), 200, 1e-4, 13), 10);
}

TEST(CollisionWorld, MotionMasksMatchDenseChecksCars) {
  expectMotionAgreement(checkMotionMasks(sevenObjectScene(RobotKind::kReedsShepp), 100, 1e-4, 14),
                        5);
  expectMotionAgreement(checkMotionMasks(sevenObjectScene(RobotKind::kDubins), 100, 1e-4, 15), 5);
}

TEST(CollisionWorld, MotionMaskEdgeCases) {
  const Scene scene = testing::twoDoorScene();
  const HypothesisSpace hyps(scene);
  CollisionWorld world(scene, hyps);
  const ConfigurationSpace space(scene.robot, scene.planner.cost);
  auto* a = space.allocState();
  auto* b = space.allocState();
  // Straight through the west door (x = -1.5) from y = -1 to y = 1: free exactly where it is open.
  space.setPose2(-1.5, -1.0, M_PI / 2, a);
  space.setPose2(-1.5, 1.0, M_PI / 2, b);
  {
    ConfigurationSpace::Motion m(space, a, b);
    const HypothesisSet mask = world.motionMask(space, m, space.sweepBound(a, b), hyps.all(), 0.02);
    EXPECT_EQ(mask, hyps.stateMask(hyps.objectIndex("west"), 0));
  }
  // Through the wall between the doors: nothing.
  space.setPose2(0.0, -1.0, M_PI / 2, a);
  space.setPose2(0.0, 1.0, M_PI / 2, b);
  {
    ConfigurationSpace::Motion m(space, a, b);
    EXPECT_TRUE(world.motionMask(space, m, space.sweepBound(a, b), hyps.all(), 0.02).empty());
  }
  // Empty end-point mask: nothing to check, nothing free.
  {
    ConfigurationSpace::Motion m(space, a, b);
    const auto before = world.stats().motion_states;
    EXPECT_TRUE(world.motionMask(space, m, space.sweepBound(a, b), HypothesisSet(hyps.size()), 0.02)
                    .empty());
    EXPECT_EQ(world.stats().motion_states, before);
  }
  // The mask never grows beyond the end points: in the open south half, only what was given.
  space.setPose2(-2.0, -2.0, 0.0, a);
  space.setPose2(2.0, -2.0, 0.0, b);
  {
    ConfigurationSpace::Motion m(space, a, b);
    HypothesisSet given(hyps.size());
    given.set(2);
    EXPECT_EQ(world.motionMask(space, m, space.sweepBound(a, b), given, 0.02), given);
    EXPECT_GT(world.stats().motion_checks, 0U);
  }
  space.freeState(a);
  space.freeState(b);
}

TEST(CollisionWorld, ThinSolidCrossedFromNearContactIsFoundAtAnyResolution) {
  // A 5 mm plate of an uncertain object; a 1 cm robot starts 3 mm in front of it and crosses it
  // (overlapping it for 15 mm of travel). Clearance stepping never steps further than the
  // clearance, whatever `resolution` says, so the crossing is found at the planner's default
  // resolution of 2 cm too (before the fix it was stepped over there).
  Scene scene = testing::emptyScene(RobotKind::kDisk);
  scene.robot.footprint.radius = 0.005;
  UncertainObject plate;
  plate.id = "plate";
  plate.states.push_back(ObjectState{"up", {testing::box(0.0, 0.0, 0.5, 0.005, 2.0, 1.0)}});
  plate.states.push_back(ObjectState{"down", {}});
  scene.objects.push_back(plate);
  const HypothesisSpace hyps(scene);
  CollisionWorld world(scene, hyps);
  const ConfigurationSpace space(scene.robot, scene.planner.cost);
  const double r = scene.robot.footprint.radius;
  auto* a = space.allocState();
  auto* b = space.allocState();
  space.setPose2(-0.0025 - r - 0.003, 0.0, 0.0, a);
  space.setPose2(0.0025 + r + 0.003, 0.0, 0.0, b);
  const HypothesisSet endpoints = world.poseMask(-0.0025 - r - 0.003, 0.0, 0.0) &
                                  world.poseMask(0.0025 + r + 0.003, 0.0, 0.0);
  ASSERT_EQ(endpoints, hyps.all());
  for (const double resolution : {1e-4, 0.02}) {
    ConfigurationSpace::Motion m(space, a, b);
    EXPECT_EQ(world.motionMask(space, m, space.sweepBound(a, b), endpoints, resolution),
              hyps.stateMask(0, 1))
        << "resolution " << resolution;
  }
  space.freeState(a);
  space.freeState(b);
}

/// A robot and one box, static (`as_object` false) or the solid of an uncertain object's state
/// "present" (state 1).
Scene cornerScene(RobotKind kind, const Solid& box, bool as_object) {
  Scene scene = testing::emptyScene(kind);
  if (as_object) {
    UncertainObject o;
    o.id = "wall";
    o.states.push_back(ObjectState{"absent", {}});
    o.states.push_back(ObjectState{"present", {box}});
    scene.objects.push_back(o);
  } else {
    scene.obstacles.push_back(box);
  }
  return scene;
}

/// Straight motions of `scene`'s robot, at a fixed yaw, through `deep` (a pose where the robot
/// overlaps the box a little), along `direction`, starting `before` metres ahead of it and
/// ending 0.5 m after it, for 41 values of `before` in [0.3, 0.7]: each must be rejected in the
/// hypotheses with the box (its end states are free). Returns how many were rejected.
int rejectedGrazes(const Scene& scene, const Eigen::Vector2d& deep,
                   const Eigen::Vector2d& direction, double yaw) {
  const HypothesisSpace hyps(scene);
  CollisionWorld world(scene, hyps);
  const ConfigurationSpace space(scene.robot, scene.planner.cost);
  const bool object = !scene.objects.empty();
  const HypothesisSet with_box = object ? hyps.stateMask(0, 1) : hyps.all();
  // The motions really collide there: the independent check says so.
  EXPECT_TRUE(ReferenceCollision::collides(scene.robot, object ? scene.objects[0].states[1].solids
                                                               : scene.obstacles,
                                           deep.x(), deep.y(), yaw));
  auto* a = space.allocState();
  auto* b = space.allocState();
  int rejected = 0;
  for (int i = 0; i <= 40; ++i) {
    const Eigen::Vector2d pa = deep - (0.3 + 0.01 * i) * direction;
    const Eigen::Vector2d pb = deep + 0.5 * direction;
    space.setPose2(pa.x(), pa.y(), yaw, a);
    space.setPose2(pb.x(), pb.y(), yaw, b);
    const HypothesisSet ends =
        world.stateMask(space, a) & world.stateMask(space, b);
    EXPECT_EQ(ends, hyps.all());
    const auto ca = world.stateClearance(space, a), cb = world.stateClearance(space, b);
    ConfigurationSpace::Motion m(space, a, b);
    const HypothesisSet mask = world.motionMask(space, m, space.sweepBound(a, b), ends,
                                                scene.planner.collision_resolution, &ca, &cb);
    const bool ok = !mask.intersects(with_box);
    EXPECT_TRUE(ok) << "the motion from " << pa.transpose() << " grazes the box, yet it is free";
    rejected += ok;
  }
  space.freeState(a);
  space.freeState(b);
  return rejected;
}

// The doors defect (issue 13): the disk footprint (r = 0.2) passed 0.19997 m from the west end
// of `west_wall_west_of_door_b` (27 um deep, over ~7 mm of motion). The same wall, motions that
// pass its north-west corner at 0.19997 m along the diagonal, at the scene's resolution (2 cm):
// the code before the fix accepted 5 of these 41 (as a static wall and as an object's solid).
TEST(CollisionWorld, DiskMotionGrazingABoxCornerBy27MicronsIsRejected) {
  const Solid wall = testing::box(-2.85, -0.6, 0.5, 0.9, 0.1, 1.0);
  const Eigen::Vector2d corner(-3.3, -0.55);
  const Eigen::Vector2d nw = Eigen::Vector2d(-1.0, 1.0).normalized();
  const Eigen::Vector2d ne = Eigen::Vector2d(1.0, 1.0).normalized();
  for (const bool as_object : {false, true}) {
    Scene scene = cornerScene(RobotKind::kDisk, wall, as_object);
    scene.robot.footprint.radius = 0.2;
    EXPECT_EQ(rejectedGrazes(scene, corner + 0.19997 * nw, ne, 0.0), 41) << as_object;
  }
}

// The SE(2) box footprint clipped `room_south_east_of_door_a` by 1.4 mm. Here a 0.5 x 0.3 box
// robot turned by 0.3 rad moves along x with its lowest corner 1.4 mm below the top corner of a
// box turned by 45 degrees (overlapping it for ~8 mm of travel): rejected every time (the code
// before the fix accepted 32 of 41).
TEST(CollisionWorld, BoxFootprintClippingACornerBy1Point4MillimetresIsRejected) {
  const Solid diamond = testing::box(0.0, -std::sqrt(0.5), 0.5, 1.0, 1.0, 1.0, M_PI / 4);
  const double yaw = 0.3, hx = 0.25, hy = 0.15, depth = 0.0014;
  // The centre of the robot whose lowest corner, R(yaw) (-hx, -hy), is at (0, -depth).
  const Eigen::Vector2d deep(hx * std::cos(yaw) - hy * std::sin(yaw),
                             -depth + hx * std::sin(yaw) + hy * std::cos(yaw));
  for (const bool as_object : {false, true}) {
    Scene scene = cornerScene(RobotKind::kSE2, diamond, as_object);
    scene.robot.footprint.type = FootprintType::kBox;
    scene.robot.footprint.size = Eigen::Vector2d(2 * hx, 2 * hy);
    EXPECT_EQ(rejectedGrazes(scene, deep, Eigen::Vector2d(1.0, 0.0), yaw), 41) << as_object;
  }
}

TEST(CollisionCheckers, SafetyMarginIsKeptByStatesAndMotions) {
  // A disk 5 cm from a wall and 0.775 m from a door (testing::wallAndDoorScene), the same
  // answers from all three checkers (SPHERES' disk cover overshoots the side by at most 1 cm,
  // less than any of the gaps left here).
  Scene scene = testing::wallAndDoorScene();
  const HypothesisSpace hyps(scene);
  const ConfigurationSpace space(scene.robot, scene.planner.cost);
  auto* a = space.allocState();
  auto* b = space.allocState();
  for (const CollisionCheckerKind kind :
       {CollisionCheckerKind::kExact, CollisionCheckerKind::kSpheres,
        CollisionCheckerKind::kFootprint}) {
    scene.planner.collision_checker = kind;
    auto check = [&](double margin, double x_from, double x_to, double y_from, double y_to) {
      scene.planner.safety_margin = margin;
      const auto checker = makeCollisionChecker(scene, hyps);
      space.setPose2(x_from, y_from, 0.0, a);
      space.setPose2(x_to, y_to, 0.0, b);
      return testing::plannerMotionMask(*checker, space, a, b, 0.02);
    };
    SCOPED_TRACE(static_cast<int>(kind));
    // Along the wall 5 cm off it (and 55 cm from the door): free with a 3 cm margin, not with
    // 10 cm (then not even its end states are).
    EXPECT_EQ(check(0.0, -0.25, -0.25, -0.5, 0.5), hyps.all());
    EXPECT_EQ(check(0.03, -0.25, -0.25, -0.5, 0.5), hyps.all());
    EXPECT_TRUE(check(0.1, -0.25, -0.25, -0.5, 0.5).empty());
    // Past the wall's north face 5 cm off it, from end states 0.45 m from its corners: free
    // with a 3 cm margin; with 8 cm the end states are free and the motion is not.
    EXPECT_EQ(check(0.03, -0.6, 1.6, 1.25, 1.25), hyps.all());
    EXPECT_TRUE(check(0.08, -0.6, 1.6, 1.25, 1.25).empty());
    {
      scene.planner.safety_margin = 0.08;
      const auto checker = makeCollisionChecker(scene, hyps);
      for (const double x : {-0.6, 1.6}) {
        space.setPose2(x, 1.25, 0.0, a);
        EXPECT_EQ(checker->stateMask(space, a), hyps.all()) << x;
      }
    }
    // Along the door 7 cm off its face: a 5 cm margin keeps it, one of 8 cm does not where it
    // is closed.
    EXPECT_EQ(check(0.05, -0.705, -0.705, -0.5, 0.5), hyps.all());
    EXPECT_EQ(check(0.08, -0.705, -0.705, -0.5, 0.5), hyps.stateMask(0, 0));
  }
  space.freeState(a);
  space.freeState(b);
}

/// The first configuration found in collision with the motion a -> b (fractions [t0, t1],
/// clearances d0, d1 at its ends), by bisection down to intervals of `kFloor` metres of sweep:
/// an interval whose end clearances cover it is free; a shorter one is checked at its middle.
constexpr double kFloor = 1e-5;
bool bisectCollides(const ConfigurationSpace& space, ConfigurationSpace::Motion& motion,
                    ReferenceCollision& world, ConfigurationSpace::State* s, double sweep,
                    double t0, double t1, double d0, double d1, double& closest) {
  const double len = (t1 - t0) * sweep;
  if (d0 + d1 > len + 2e-5) return false;  // every point is nearer one end than its clearance
  const double tm = 0.5 * (t0 + t1);
  motion.at(tm, s);
  const Configuration q = space.toConfiguration(s);
  if (len <= kFloor) return world.collides(q);
  const auto c = world.clearance(q, 1.0);
  const double dm = std::min(c.world, c.self);
  closest = std::min(closest, dm);
  if (dm <= 0.0 && world.collides(q)) return true;
  return bisectCollides(space, motion, world, s, sweep, t0, tm, d0, std::max(0.0, dm), closest) ||
         bisectCollides(space, motion, world, s, sweep, tm, t1, std::max(0.0, dm), d1, closest);
}

/// Random roadmaps: `n` vertices (half near solids), each connected to the next 8 with the
/// planner's queries; every (accepted motion, hypothesis of its mask) pair, up to 4 hypotheses
/// per motion, is bisected against FCL down to 10 um. Returns the accepted pairs that came
/// within 1 cm of contact.
int bisectAcceptedMotions(const Scene& scene, int n, std::uint64_t seed) {
  const HypothesisSpace hyps(scene);
  CollisionWorld world(scene, hyps);
  const ConfigurationSpace space(scene.robot, scene.planner.cost);
  std::vector<std::unique_ptr<ReferenceCollision>> exact;
  for (int h = 0; h < hyps.size(); ++h) {
    exact.push_back(std::make_unique<ReferenceCollision>(scene.robot, nullptr,
                                                         hypothesisWorld(scene, hyps, h)));
  }
  PoseSampler sample(scene, seed);
  std::vector<ConfigurationSpace::State*> states;
  std::vector<HypothesisSet> valid;
  std::vector<CollisionWorld::Clearance> clearance;
  while (static_cast<int>(states.size()) < n) {
    double x, y, yaw;
    sample(x, y, yaw);
    auto* st = space.allocState();
    space.setPose2(x, y, yaw, st);
    HypothesisSet mask = world.stateMask(space, st);
    if (mask.empty()) {
      space.freeState(st);
      continue;
    }
    states.push_back(st);
    valid.push_back(mask);
    clearance.push_back(world.stateClearance(space, st));
  }
  auto* s = space.allocState();
  int accepted = 0, near_contact = 0, collisions = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < std::min(n, i + 9); ++j) {
      const HypothesisSet ends = valid[i] & valid[j];
      if (ends.empty()) continue;
      ConfigurationSpace::Motion motion(space, states[i], states[j]);
      const double sweep = space.sweepBound(states[i], states[j], motion.length());
      if (sweep > 4.0) continue;  // a car's long detour: keep the test fast
      const HypothesisSet mask = world.motionMask(space, motion, sweep, ends, 0.02, &clearance[i],
                                                  &clearance[j]);
      int checked = 0;
      mask.forEach([&](int h) {
        if (checked++ >= 4) return;
        ++accepted;
        auto& w = *exact[h];
        const Configuration qa = space.toConfiguration(states[i]);
        const Configuration qb = space.toConfiguration(states[j]);
        const double da = w.clearance(qa, 1.0).world, db = w.clearance(qb, 1.0).world;
        double closest = std::min(da, db);
        if (bisectCollides(space, motion, w, s, sweep, 0.0, 1.0, da, db, closest)) {
          ++collisions;
          ADD_FAILURE() << scene.id << ": accepted motion " << i << " -> " << j
                        << " collides in hypothesis " << hyps.name(h);
        }
        near_contact += closest < 0.01;
      });
    }
  }
  for (auto* st : states) space.freeState(st);
  space.freeState(s);
  std::cout << "[ bisect   ] " << scene.id << " kind=" << static_cast<int>(scene.robot.kind)
            << ": " << accepted << " accepted (motion, hypothesis) pairs bisected to 10 um, "
            << near_contact << " within 1 cm of contact, " << collisions << " collisions\n";
  EXPECT_EQ(collisions, 0);
  return near_contact;
}

TEST(CollisionWorld, AcceptedMotionsOfRandomRoadmapsBisectFreeTo10Microns) {
  EXPECT_GT(bisectAcceptedMotions(testing::twoDoorScene(), 150, 21), 10);
  Scene corridor = testing::corridorScene();
  corridor.robot.bounds = Bounds2{3.5, 4.5, -1.0, 2.5};  // along the wall: many grazes
  EXPECT_GT(bisectAcceptedMotions(corridor, 150, 22), 10);
  for (const RobotKind kind : {RobotKind::kDisk, RobotKind::kSE2}) {
    EXPECT_GT(bisectAcceptedMotions(sevenObjectScene(kind), 120, 23), 10);
  }
  // Cars' curves are long (fewer accepted motions within the sweep cap): more vertices.
  for (const RobotKind kind : {RobotKind::kReedsShepp, RobotKind::kDubins}) {
    EXPECT_GT(bisectAcceptedMotions(sevenObjectScene(kind), 400, 24), 5);
  }
}

}  // namespace
}  // namespace pto::core
