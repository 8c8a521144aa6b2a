// The rendered camera (OSMesa) and the geometric ray-cast camera on the shipped doors and parking
// scenes: on random collision-free poses they must give the same partition of the hypotheses
// almost always (measured on 300 poses: doors 100%, parking 96.7%; on 3000: doors 99.0%, parking
// 97.9%; set PTO_AGREEMENT_POSES to try more). The same with see-through solids (doors with
// glass walls and doors). Range sensors (the rendered model's cube maps) and several sensors: the
// shipped glass office (a 3 m lidar, glass partitions), the doors scene with a lidar instead of
// its camera, and with front and rear cameras plus a lidar.
//
// Where they differ, and why: the geometric model sees an object when one of its
// probe_resolution^3 probe points (a 3x3x3 grid over 90% of the probe box) is in the frustum with a
// clear segment to the camera; the rendered one when at least camera.min_pixels (20) pixels of the
// object's solid or unoccluded probe volume are in the image. So (a) a sliver of a door or car
// (its end past a wall's edge or at the image border, its top above an occluder) can cover 20
// pixels while none of the 27 points is visible: the rendered model sees it, the geometric one
// does not (nearly every difference measured; the test prints examples with their pixel counts);
// (b) the other way round, a visible probe point with fewer than 20 pixels of the object around it
// (grazing or distant views): seen by the geometric model only (parking: 4 of 3000 poses).

#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "pto/core/collision/collision_world.h"
#include "pto/core/planning/problem.h"
#include "pto/core/sensing/ray_cast_observation_model.h"
#include "pto/core/sensing/rendered_observation_model.h"
#include "pto/io/scene_file.h"

namespace pto {
namespace {

using Partition = std::set<std::pair<std::vector<int>, std::vector<std::pair<int, int>>>>;

Partition canonical(const std::vector<core::OutcomeClass>& classes) {
  Partition p;
  for (const auto& c : classes) p.emplace(c.hypotheses.indices(), c.seen);
  return p;
}

/// Both models on random collision-free poses of `scene` (named `file` in the output).
void expectAgreement(const core::Scene& loaded, const std::string& file) {
  const auto problem = core::Problem::create(loaded);
  const core::Scene& scene = problem->scene();
  const core::HypothesisSpace& hyps = problem->hypotheses();
  core::RayCastObservationModel geometric(scene, hyps);
  core::RenderedObservationModel rendered(scene, hyps);
  core::CollisionWorld collision(scene, hyps);

  std::mt19937 rng(2024);
  const core::Bounds2& b = scene.robot.bounds;
  std::uniform_real_distribution<double> ux(b.x_min, b.x_max);
  std::uniform_real_distribution<double> uy(b.y_min, b.y_max);
  std::uniform_real_distribution<double> uyaw(-M_PI, M_PI);
  const int kPoses = std::getenv("PTO_AGREEMENT_POSES") ? std::atoi(std::getenv("PTO_AGREEMENT_POSES")) : 300;
  int agree = 0;
  int informative = 0;
  int rendered_only = 0;  // an object seen by the rendered model only, in some hypothesis
  int geometric_only = 0;
  double rendered_seconds = 0.0;
  double geometric_seconds = 0.0;
  for (int i = 0; i < kPoses;) {
    const double x = ux(rng);
    const double y = uy(rng);
    const double yaw = uyaw(rng);
    if (collision.poseMask(x, y, yaw).empty()) continue;
    ++i;
    auto t0 = std::chrono::steady_clock::now();
    const auto g = geometric.observe(x, y, yaw);
    auto t1 = std::chrono::steady_clock::now();
    const auto r = rendered.observe(x, y, yaw);
    auto t2 = std::chrono::steady_clock::now();
    geometric_seconds += std::chrono::duration<double>(t1 - t0).count();
    rendered_seconds += std::chrono::duration<double>(t2 - t1).count();
    informative += !g.empty() || !r.empty();
    if (canonical(g) == canonical(r)) {
      ++agree;
      continue;
    }
    const auto gv = geometric.visibility(x, y, yaw);
    const auto rv = rendered.visibility(x, y, yaw);
    for (int o = 0; o < hyps.objectCount(); ++o) {
      core::HypothesisSet only_r = rv[o];
      only_r.subtract(gv[o]);
      core::HypothesisSet only_g = gv[o];
      only_g.subtract(rv[o]);
      rendered_only += !only_r.empty();
      geometric_only += !only_g.empty();
      if (!only_r.empty() && rendered_only <= 3) {
        const int h = only_r.indices().front();
        std::printf("  e.g. (%.2f, %.2f, %.2f): %s seen only by the rendered model in %s, %d "
                    "pixels\n",
                    x, y, yaw, hyps.objectId(o).c_str(), hyps.name(h).c_str(),
                    rendered.render(x, y, yaw, h).pixels[o]);
      }
    }
  }
  const double rate = static_cast<double>(agree) / kPoses;
  const auto& s = rendered.stats();
  std::printf(
      "%s: partitions agree on %d of %d poses (%.1f%%), %d informative; objects seen only by "
      "the rendered model %d times, only by the geometric model %d times\n",
      file.c_str(), agree, kPoses, 100.0 * rate, informative, rendered_only, geometric_only);
  std::printf(
      "rendered: %llu queries, %llu culled, %llu renders (%.2f per query, %.2f per rendered "
      "query), %.3f ms per render, %.3f ms per query; geometric %.3f ms per query\n",
      static_cast<unsigned long long>(s.queries), static_cast<unsigned long long>(s.culled),
      static_cast<unsigned long long>(s.renders),
      static_cast<double>(s.renders) / static_cast<double>(s.queries),
      static_cast<double>(s.renders) / static_cast<double>(s.queries - s.culled),
      1e3 * s.render_seconds / static_cast<double>(s.renders), 1e3 * rendered_seconds / kPoses,
      1e3 * geometric_seconds / kPoses);
  EXPECT_GE(rate, 0.9);
  EXPECT_LE(s.renders, s.queries * 8);

  // Warm (llvmpipe has compiled its shaders): time 200 more queries.
  rendered.resetStats();
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 200; ++i) {
    const auto classes = rendered.observe(ux(rng), uy(rng), uyaw(rng));
    (void)classes;
  }
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto& w = rendered.stats();
  std::printf("warm: 200 queries in %.1f ms (%.0f queries/s), %llu culled, %llu renders, %.3f ms "
              "per render\n",
              1e3 * total, 200.0 / total, static_cast<unsigned long long>(w.culled),
              static_cast<unsigned long long>(w.renders),
              w.renders ? 1e3 * w.render_seconds / static_cast<double>(w.renders) : 0.0);
}

class ObservationModels : public ::testing::TestWithParam<const char*> {};

TEST_P(ObservationModels, RenderedAndRayCastAgree) {
  const std::string file = GetParam();
  expectAgreement(io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/" + file), file);
}

// See-through solids (occludes false) in both models: the doors scene with every other static
// wall and every closed door made of glass.
TEST(ObservationModels, RenderedAndRayCastAgreeThroughGlass) {
  core::Scene scene = io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/doors.json");
  int glass = 0;
  for (std::size_t i = 0; i < scene.obstacles.size(); i += 2) {
    scene.obstacles[i].occludes = false;
    ++glass;
  }
  for (auto& object : scene.objects) {
    for (auto& state : object.states) {
      for (auto& solid : state.solids) solid.occludes = false;
    }
  }
  ASSERT_GT(glass, 2);
  expectAgreement(scene, "doors.json with glass");
}

/// A range sensor named `name` at height `z` with range `max_range` (ray cast: 3^3 probe points).
core::Sensor lidar(const std::string& name, double z, double max_range) {
  core::Sensor sensor;
  sensor.name = name;
  sensor.type = core::SensorType::kRange;
  sensor.range.mount.position = Eigen::Vector3d(0.0, 0.0, z);
  sensor.range.max_range = max_range;
  return sensor;
}

// A range sensor: the doors scene seen by a 3 m lidar instead of its camera.
TEST(ObservationModels, RenderedAndRayCastAgreeOnARangeSensor) {
  core::Scene scene = io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/doors.json");
  scene.robot.sensors = {lidar("lidar", scene.robot.camera.mount.position.z(), 3.0)};
  expectAgreement(scene, "doors.json with a 3 m range sensor");
}

// Several sensors: the doors scene's camera, the same camera looking back, and a 2 m lidar.
TEST(ObservationModels, RenderedAndRayCastAgreeOnSeveralSensors) {
  core::Scene scene = io::loadSceneFile(std::string(PTO_SOURCE_DIR) + "/scenes/doors.json");
  core::Sensor front;
  front.name = "front";
  front.camera = scene.robot.camera;
  core::Sensor rear = front;
  rear.name = "rear";
  rear.camera.mount.yaw += M_PI;
  scene.robot.sensors = {front, rear, lidar("lidar", scene.robot.camera.mount.position.z(), 2.0)};
  expectAgreement(scene, "doors.json with front and rear cameras and a 2 m range sensor");
}

INSTANTIATE_TEST_SUITE_P(Scenes, ObservationModels,
                         ::testing::Values("doors.json", "parking.json", "glass_office.json"),
                         [](const auto& param_info) {
                           const std::string name = param_info.param;
                           return name.substr(0, name.find('.'));
                         });

}  // namespace
}  // namespace pto
