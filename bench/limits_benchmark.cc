// The bare costs the hot paths of core_benchmark.cc are compared with (issue 6), written directly
// against the libraries core hides: one FCL query between two boxes, and one OSMesa frame at the
// camera's default 224x224. Nothing of pto is used here.

#include <cstdint>
#include <memory>
#include <random>
#include <stdexcept>
#include <vector>

#include <benchmark/benchmark.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>
#ifdef PTO_WITH_OSMESA
#include <GL/osmesa.h>
#endif

namespace pto::bench {
namespace {

/// A box robot (0.5 x 0.3 x 0.5 m) at random poses around one box obstacle (a 1 m wall piece,
/// 0.1 m thick): about half the poses touch it.
class BoxPair {
 public:
  BoxPair()
      : robot_(std::make_shared<fcl::Boxd>(0.5, 0.3, 0.5)),
        obstacle_(std::make_shared<fcl::Boxd>(1.0, 0.1, 1.0)),
        robot_object_(robot_),
        obstacle_object_(obstacle_) {
    obstacle_object_.setTranslation(fcl::Vector3d(0.0, 0.0, 0.5));
    obstacle_object_.computeAABB();
    std::mt19937_64 rng(51);
    std::uniform_real_distribution<double> x(-0.9, 0.9), y(-0.45, 0.45), yaw(-M_PI, M_PI);
    for (int i = 0; i < 1024; ++i) {
      fcl::Transform3d t = fcl::Transform3d::Identity();
      t.translation() = fcl::Vector3d(x(rng), y(rng), 0.25);
      t.linear() = Eigen::AngleAxisd(yaw(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
      poses_.push_back(t);
    }
  }

  BoxPair(const BoxPair&) = delete;
  BoxPair& operator=(const BoxPair&) = delete;

  /// Places the robot at the i-th pose (cycling).
  void place(std::size_t i) {
    robot_object_.setTransform(poses_[i % poses_.size()]);
    robot_object_.computeAABB();
  }
  const fcl::CollisionObjectd* robot() const { return &robot_object_; }
  const fcl::CollisionObjectd* obstacle() const { return &obstacle_object_; }

 private:
  std::shared_ptr<fcl::Boxd> robot_;
  std::shared_ptr<fcl::Boxd> obstacle_;
  fcl::CollisionObjectd robot_object_;
  fcl::CollisionObjectd obstacle_object_;
  std::vector<fcl::Transform3d> poses_;
};

/// One fcl::collide between the box robot and the box obstacle. Counter hit: fraction touching.
void BM_FclCollideBoxBox(benchmark::State& state) {
  BoxPair pair;
  std::size_t i = 0, hits = 0;
  for (auto _ : state) {
    pair.place(i++);
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    hits += fcl::collide(pair.robot(), pair.obstacle(), request, result) > 0 ? 1 : 0;
  }
  state.counters["hit"] =
      benchmark::Counter(static_cast<double>(hits), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_FclCollideBoxBox);

/// One fcl::distance between the same boxes, with the independent GJK solver (what
/// CollisionWorld's clearance queries use, mode 0) or FCL's default libccd (mode 1).
void BM_FclDistanceBoxBox(benchmark::State& state) {
  BoxPair pair;
  const bool libccd = state.range(0) != 0;
  std::size_t i = 0;
  for (auto _ : state) {
    pair.place(i++);
    fcl::DistanceRequestd request;
    if (!libccd) request.gjk_solver_type = fcl::GST_INDEP;
    fcl::DistanceResultd result;
    benchmark::DoNotOptimize(fcl::distance(pair.robot(), pair.obstacle(), request, result));
  }
  state.SetLabel(libccd ? "GJK libccd" : "GJK indep");
}
BENCHMARK(BM_FclDistanceBoxBox)->Arg(0)->Arg(1)->ArgName("libccd");

#ifdef PTO_WITH_OSMESA

/// An OSMesa RGBA context with a 24-bit depth buffer rendering into its own client buffer.
class OffscreenFrame {
 public:
  OffscreenFrame(int width, int height)
      : width_(width), height_(height),
        colour_(4 * static_cast<std::size_t>(width) * static_cast<std::size_t>(height)),
        readback_(colour_.size()) {
    context_ = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
    if (context_ == nullptr) throw std::runtime_error("OSMesaCreateContextExt failed");
    if (!OSMesaMakeCurrent(context_, colour_.data(), GL_UNSIGNED_BYTE, width_, height_)) {
      OSMesaDestroyContext(context_);
      throw std::runtime_error("OSMesaMakeCurrent failed");
    }
  }
  ~OffscreenFrame() {
    OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0);
    OSMesaDestroyContext(context_);
  }
  OffscreenFrame(const OffscreenFrame&) = delete;
  OffscreenFrame& operator=(const OffscreenFrame&) = delete;

  /// Clears colour and depth, draws `triangles` (x, y, z per corner, clip space) depth tested,
  /// then reads the colour back with glReadPixels or only waits for the frame (glFinish).
  void draw(const std::vector<float>& triangles, bool read_pixels) {
    glViewport(0, 0, width_, height_);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glClearColor(0.0F, 0.0F, 0.0F, 0.0F);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    if (!triangles.empty()) {
      glEnableClientState(GL_VERTEX_ARRAY);
      glVertexPointer(3, GL_FLOAT, 0, triangles.data());
      glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(triangles.size() / 3));
      glDisableClientState(GL_VERTEX_ARRAY);
    }
    if (read_pixels) {
      glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, readback_.data());
    } else {
      glFinish();
    }
  }
  [[nodiscard]] const std::vector<std::uint8_t>& pixels() const { return readback_; }

 private:
  int width_;
  int height_;
  std::vector<std::uint8_t> colour_;
  std::vector<std::uint8_t> readback_;
  OSMesaContext context_ = nullptr;
};

/// Random triangles over the middle of the view (clip coordinates), each about a fifth of the
/// image wide: a few boxes' worth of occluders.
std::vector<float> randomTriangles(int n) {
  std::mt19937_64 rng(61);
  std::uniform_real_distribution<float> xy(-0.6F, 0.6F), d(-0.2F, 0.2F), z(-0.9F, 0.9F);
  std::vector<float> out;
  for (int t = 0; t < n; ++t) {
    const float cx = xy(rng), cy = xy(rng), cz = z(rng);
    for (int c = 0; c < 3; ++c) {
      out.push_back(cx + d(rng));
      out.push_back(cy + d(rng));
      out.push_back(cz);
    }
  }
  return out;
}

/// One 224x224 frame: clear, draw N triangles, glReadPixels (readback 1) or glFinish (0). The
/// context is created once, outside the loop.
void BM_OSMesaFrame(benchmark::State& state) {
  const auto triangles = randomTriangles(static_cast<int>(state.range(0)));
  const bool read_pixels = state.range(1) != 0;
  OffscreenFrame frame(224, 224);
  for (auto _ : state) {
    frame.draw(triangles, read_pixels);
    benchmark::DoNotOptimize(frame.pixels().data());
  }
}
BENCHMARK(BM_OSMesaFrame)
    ->Args({0, 1})
    ->Args({12, 1})
    ->Args({120, 1})
    ->Args({12, 0})
    ->ArgNames({"triangles", "readback"})
    ->UseRealTime()  // llvmpipe renders on its own threads
    ->Unit(benchmark::kMicrosecond);

/// Creating and destroying the context itself (once per RenderedObservationModel).
void BM_OSMesaContext(benchmark::State& state) {
  for (auto _ : state) {
    OffscreenFrame frame(224, 224);
    frame.draw({}, true);
  }
}
BENCHMARK(BM_OSMesaContext)->UseRealTime()->Unit(benchmark::kMicrosecond);

#endif  // PTO_WITH_OSMESA

}  // namespace
}  // namespace pto::bench
