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

/// The rendered sensors (OSMesa, llvmpipe on the CPU): the robot's sensors (robotSensors), each
/// rendered as one or more lenses (perspective images):
/// - a camera as one image, the same camera as RayCastObservationModel: camera frame = sensor
///   pose, optical axis +x, image right -y, up +z; horizontal_fov_deg with the vertical field of
///   view from the image aspect; near and far clip the depth along the optical axis; an object
///   is seen with at least camera.min_pixels pixels;
/// - a range sensor as a cube map: six 90 degree square faces of kRangeFacePixels^2 pixels around
///   the sensor's origin (+-x, +-y, +-z of its mount frame). A fragment farther than max_range
///   (Euclidean, from the origin, per fragment in a fragment shader) is dropped: it neither
///   shows nor hides anything (what lies behind it is out of range too); a fragment nearer than
///   min_range hides what is behind it but counts for nobody. An object is seen with at least
///   kRangeMinPixels pixels summed over the faces; faces whose frustum (within max_range) holds
///   no uncertain object's probe or solid are not rendered.
/// An observation is what all the sensors see together: an object is seen in hypothesis h when
/// some sensor sees it (the outcome classes of the union).
///
/// Solids with occludes = false are not drawn (they hide nothing).
///
/// The image of hypothesis h: the static solids in a background id and each uncertain object's
/// solids of its state in h in the object's own id, depth tested. An object whose state has no
/// geometry (an open door, an absent item) is observed through its probe volume (the probe solid,
/// or the bounding box of all its states' solids, as in the ray-cast model; a state whose solids
/// all have occludes = false counts as one without geometry): probe volumes are
/// drawn after every occluder, depth tested but without writing depth, so they hide nothing. The
/// pixels that count for an object in h: those showing its solid (state with geometry) or its
/// unoccluded probe (state without geometry); the outcome is each seen object's state.
///
/// Queries do not render once per hypothesis: per lens, objects whose probe and solids all lie
/// outside the frustum are culled (none left: no render), and one image is rendered per distinct
/// combination of the states of the objects whose solids can appear in the lens; hypotheses that
/// agree on those share the image.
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
  [[nodiscard]] std::vector<OutcomeClass> observeFromSensors(
      const std::vector<Eigen::Isometry3d>& sensor_poses,
      const std::vector<std::vector<Solid>>& bodies) override;

  /// Pixels per side of each face of a range sensor's cube map.
  static constexpr int kRangeFacePixels = 256;
  /// Pixels (summed over a range sensor's faces) needed to count an object as seen by it.
  static constexpr int kRangeMinPixels = 20;

  /// Per object, the hypotheses in which it is seen from the pose (every sensor).
  [[nodiscard]] std::vector<HypothesisSet> visibility(double x, double y, double yaw);
  /// The same from the pose of the robot's one sensor (requires exactly one), with the robot's
  /// own `body` (world solids) in the images.
  [[nodiscard]] std::vector<HypothesisSet> visibilityFrom(const Eigen::Isometry3d& camera,
                                                          const std::vector<Solid>& body);
  /// The same from every sensor at its pose (one per sensor, robotSensors order), `bodies[s]`
  /// drawn in sensor s's images (`bodies` empty: no body).
  [[nodiscard]] std::vector<HypothesisSet> visibilityFromSensors(
      const std::vector<Eigen::Isometry3d>& sensor_poses,
      const std::vector<std::vector<Solid>>& bodies);
  /// The id image of hypothesis `h`'s world through lens `lens` (0: the first sensor's image or
  /// first face) from the robot pose, nothing culled (for pictures and tests; not counted in the
  /// stats).
  [[nodiscard]] IdImage render(double x, double y, double yaw, int h, int lens = 0);
  /// Lenses over all sensors (a camera 1, a range sensor 6), and the sensor a lens belongs to.
  [[nodiscard]] int lensCount() const;
  [[nodiscard]] int lensSensor(int lens) const;
  /// Pixels needed for sensor `s` to see an object (camera.min_pixels or kRangeMinPixels).
  [[nodiscard]] int minPixels(int s) const;
  /// The first sensor's pose in the world for a robot pose.
  [[nodiscard]] Eigen::Isometry3d cameraPose(double x, double y, double yaw) const;

  [[nodiscard]] const Stats& stats() const { return stats_; }
  [[nodiscard]] std::uint64_t renders() const override { return stats_.renders; }
  void resetStats() { stats_ = Stats{}; }

 private:
  struct Mesh;
  struct ObjectInfo;
  struct Context;
  struct Counts;
  struct View;
  struct Lens;
  struct SensorInfo;

  /// Makes the context current on this thread for a `width` x `height` image.
  void makeCurrent(int width, int height);
  /// Tessellates a shape placed at `pose` into meshes_; returns its index.
  int addMesh(const Shape& shape, const Eigen::Isometry3d& pose);
  /// Renders statics, the solids of `solid_states` ((object, state) pairs) and the probes of
  /// `probe_objects`; counts pixels per object, optionally filling `image`.
  void renderImage(const Lens& lens, const Eigen::Isometry3d& world_to_cam,
                   const std::vector<std::pair<int, int>>& solid_states,
                   const std::vector<int>& probe_objects, Counts& counts, IdImage* image);
  [[nodiscard]] static bool inFrustum(const Lens& lens, const Eigen::Isometry3d& world_to_cam,
                                      const Mesh& mesh);
  /// A lens's first step: what it can see from `world_to_cam` (its inverse pose).
  [[nodiscard]] View cull(const Lens& lens, const Eigen::Isometry3d& world_to_cam) const;
  /// Renders one image per occluder combination of `view` and adds, per object and hypothesis,
  /// the pixels that count (totals[o * hypotheses + h]).
  void renderLens(const Lens& lens, const Eigen::Isometry3d& world_to_cam, const View& view,
                  std::vector<int>& totals);
  /// Adds the lenses of one sensor (sensor index `s`).
  void addLenses(int s, const Sensor& sensor);
  // renderImage's steps: GL state, projection and view for the camera, buffers cleared; the
  // occluders in their ids (pass 1) and their pixels counted; the probes (pass 2) and theirs.
  void setUpView(const Lens& lens, const Eigen::Isometry3d& world_to_cam);
  void drawMesh(int m) const;
  void drawOccluders(const Lens& lens, const Eigen::Isometry3d& world_to_cam,
                     const std::vector<std::pair<int, int>>& solid_states);
  void countSolidPixels(const Lens& lens, bool any_solids, Counts& counts, IdImage* image) const;
  void drawAndCountProbes(const Lens& lens, const std::vector<int>& probe_objects, Counts& counts,
                          IdImage* image);
  /// The range lenses' fragment program (compiled on first use) with `probes` set.
  void useRangeProgram(const Lens& lens, bool probes);

  const HypothesisSpace& hypotheses_;
  std::vector<SensorInfo> sensors_;
  std::vector<Lens> lenses_;
  std::vector<Mesh> meshes_;
  std::vector<int> static_meshes_;
  std::vector<int> body_meshes_;  // the robot's body in view, during one query
  std::vector<ObjectInfo> objects_;
  std::unique_ptr<Context> context_;
  Stats stats_;
};

}  // namespace pto::core
