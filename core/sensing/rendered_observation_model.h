#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "pto/core/world/hypothesis_space.h"
#include "pto/core/sensing/observation_model.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// One rendered id image, row 0 at the top, `width * height` entries: kBackground, kStatic or the
/// index of the object whose solid (or, for a state without geometry, probe volume) the pixel shows.
struct IdImage {
  static constexpr int kBackground = -1;
  static constexpr int kStatic = -2;
  int width = 0;
  int height = 0;
  std::vector<int> ids;
  /// Per object, the pixels that count for it: its solids' when its state has geometry, else its
  /// unoccluded probe volume's (probes may overlap one another, so these can exceed `ids`' counts).
  std::vector<int> pixels;
};

/// The rendered camera (OSMesa, llvmpipe on the CPU). Same camera as RayCastObservationModel:
/// camera frame = robot pose (x, y, yaw at z = 0) * camera.mount, optical axis +x, image right -y,
/// up +z; horizontal_fov_deg with the vertical field of view from the image aspect; near and far
/// clip the depth along the optical axis.
///
/// Solids with occludes = false are not drawn (they hide nothing). One camera only: a robot
/// with a range sensor or several sensors is rejected (renderedCamera).
///
/// The image of hypothesis h: the static solids in a background id and each uncertain object's
/// solids of its state in h in the object's own id, depth tested. An object whose state has no
/// geometry (an open door, an absent item) is observed through its probe volume (the probe solid,
/// or the bounding box of all its states' solids, as in the ray-cast model; a state whose solids
/// all have occludes = false counts as one without geometry): probe volumes are
/// drawn after every occluder, depth tested but without writing depth, so they hide nothing. An
/// object is seen in h when at least camera.min_pixels pixels show its solid (state with geometry)
/// or its unoccluded probe (state without geometry); the outcome is each seen object's state.
///
/// Queries do not render once per hypothesis: objects whose probe and solids all lie outside the
/// frustum are culled (none left: no render), and one image is rendered per distinct combination
/// of the states of the objects whose solids can appear in the view; hypotheses that agree on
/// those share the image.
///
/// Not thread safe: an instance owns one OSMesa context, created on first use and made current
/// on the calling thread for each query. Use one instance per planner (thread); instances on
/// different threads share no GL state.
class RenderedObservationModel : public ObservationModel {
 public:
  struct Stats {
    std::uint64_t queries = 0;   ///< observe / visibility calls
    std::uint64_t culled = 0;    ///< queries answered without rendering
    std::uint64_t renders = 0;   ///< images rendered
    double render_seconds = 0;   ///< wall time spent rendering and reading images
  };

  RenderedObservationModel(const Scene& scene, const HypothesisSpace& hypotheses);
  ~RenderedObservationModel() override;
  RenderedObservationModel(const RenderedObservationModel&) = delete;
  RenderedObservationModel& operator=(const RenderedObservationModel&) = delete;
  RenderedObservationModel(RenderedObservationModel&&) = delete;
  RenderedObservationModel& operator=(RenderedObservationModel&&) = delete;

  [[nodiscard]] std::vector<OutcomeClass> observe(double x, double y, double yaw) override;
  [[nodiscard]] std::vector<OutcomeClass> observeFrom(const Eigen::Isometry3d& camera,
                                                      const std::vector<Solid>& body) override;

  /// Per object, the hypotheses in which it is seen from the pose.
  [[nodiscard]] std::vector<HypothesisSet> visibility(double x, double y, double yaw);
  /// The same from a camera pose, with the robot's own `body` (world solids) in the images.
  [[nodiscard]] std::vector<HypothesisSet> visibilityFrom(const Eigen::Isometry3d& camera,
                                                          const std::vector<Solid>& body);
  /// The id image of hypothesis `h`'s world from the pose (for pictures and tests; not counted in
  /// the stats).
  [[nodiscard]] IdImage render(double x, double y, double yaw, int h);
  /// The camera's pose in the world for a robot pose.
  [[nodiscard]] Eigen::Isometry3d cameraPose(double x, double y, double yaw) const;

  /// The one camera the model renders: the robot's only sensor. Throws InvalidInputError (field
  /// robot.sensors) when the robot has a range sensor or several sensors (not supported here).
  [[nodiscard]] static Camera renderedCamera(const Robot& robot);

  [[nodiscard]] const Stats& stats() const { return stats_; }
  [[nodiscard]] std::uint64_t renders() const override { return stats_.renders; }
  void resetStats() { stats_ = Stats{}; }

 private:
  struct Mesh;
  struct ObjectInfo;
  struct Context;
  struct Counts;
  struct View;

  void makeCurrent();
  /// Tessellates a shape placed at `pose` into meshes_; returns its index.
  int addMesh(const Shape& shape, const Eigen::Isometry3d& pose);
  /// Renders statics, the solids of `solid_states` ((object, state) pairs) and the probes of
  /// `probe_objects`; counts pixels per object, optionally filling `image`.
  void renderImage(const Eigen::Isometry3d& world_to_cam,
                   const std::vector<std::pair<int, int>>& solid_states,
                   const std::vector<int>& probe_objects, Counts& counts, IdImage* image);
  [[nodiscard]] bool inFrustum(const Eigen::Isometry3d& world_to_cam, const Mesh& mesh) const;
  /// visibilityFrom's first step: what the camera at `world_to_cam` (inverse pose) can see.
  [[nodiscard]] View cull(const Eigen::Isometry3d& world_to_cam) const;
  // renderImage's steps: GL state, projection and view for the camera, buffers cleared; the
  // occluders in their ids (pass 1) and their pixels counted; the probes (pass 2) and theirs.
  void setUpView(const Eigen::Isometry3d& world_to_cam);
  void drawMesh(int m) const;
  void drawOccluders(const Eigen::Isometry3d& world_to_cam,
                     const std::vector<std::pair<int, int>>& solid_states);
  void countSolidPixels(bool any_solids, Counts& counts, IdImage* image) const;
  void drawAndCountProbes(const std::vector<int>& probe_objects, Counts& counts, IdImage* image);

  const HypothesisSpace& hypotheses_;
  Camera camera_;
  Eigen::Isometry3d mount_;
  double tan_h_ = 0.0;
  double tan_v_ = 0.0;
  std::vector<Mesh> meshes_;
  std::vector<int> static_meshes_;
  std::vector<int> body_meshes_;  // the robot's body in view, during one query
  std::vector<ObjectInfo> objects_;
  std::unique_ptr<Context> context_;
  Stats stats_;
};

}  // namespace pto::core
