#pragma once

// Inverse kinematics for a camera carried by a mobile manipulator: the configuration that puts
// the camera at a given position, looking at a given point, level (Algorithm 1's view target).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "pto/core/robot/kinematic_chain.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// Tunables of CameraIk. Units: metres and radians.
struct CameraIkOptions {
  /// Largest distance of the camera from the target position, metres.
  double position_tolerance = 0.01;
  /// Largest angle between the optical axis and (look_at - position): 2 degrees.
  double angle_tolerance = 0.034906585039886591;
  /// Level camera: the camera's y axis (image left) is within this angle of the horizontal
  /// plane (2 degrees), and image up (+z) does not point down (z >= -sin(level_tolerance)).
  double level_tolerance = 0.034906585039886591;
  /// Bounds of the base position (x, y).
  Bounds2 base_bounds;
  /// Damped least-squares iterations over all restarts (the budget of one solve).
  int max_iterations = 3000;
  /// Iterations of one attempt before a restart from a new random guess (>= 1).
  int iterations_per_restart = 150;
  /// Initial damping lambda of the Levenberg–Marquardt step.
  double damping = 0.03;
  /// Metres per radian when weighing orientation errors against position errors.
  double rotation_weight = 0.3;
  /// Largest change of one coordinate (metres or radians) in one iteration.
  double max_step = 0.25;
};

/// Result of CameraIk::solve. `configuration` is (x, y, yaw, q_1 .. q_dof) when solved (yaw in
/// (-pi, pi]), empty otherwise.
struct CameraIkResult {
  enum class Status { kSolved, kFailed };
  Status status = Status::kFailed;
  std::vector<double> configuration;
  int iterations = 0;           ///< damped least-squares iterations used
  int restarts = 0;             ///< initial guesses tried after the first
  double position_error = 0.0;  ///< of the returned configuration, metres
  double angle_error = 0.0;     ///< optical axis vs the view direction, radians
};

/// Solves for a mobile manipulator's configuration that places a camera: unknowns are the base
/// pose (x, y, yaw; the root link of the chain is at (x, y, 0) turned by yaw about z) and the
/// chain's movable joints. The camera frame is `mount` in link `camera_link`; its optical axis
/// is +x, image right -y, image up +z (the Camera convention of scene.h).
///
/// Method: Levenberg–Marquardt (damped least squares with adaptive damping) on the 6-d pose error
/// to the level camera frame that looks along (look_at - position), over the whole chain with
/// the base; joints are projected onto their limits and the base position onto `base_bounds`
/// after every step. Restarts from random joint values (from the caller's generator) with the
/// base placed so that the camera would be near the target, until the iteration budget is spent.
/// Collisions are not considered, except through the optional `accept` predicate.
///
/// Holds a reference to the chain, which must outlive it. Not thread safe (scratch buffers; no
/// allocation per iteration): one per thread. Copyable.
class CameraIk {
 public:
  /// Optional filter of solutions, given (x, y, yaw, q...): a rejected solution counts as a
  /// failed attempt and the search goes on (e.g. reject self-colliding configurations).
  using Accept = std::function<bool(const std::vector<double>& configuration)>;

  CameraIk(const KinematicChain& chain, int camera_link, const Eigen::Isometry3d& mount,
           CameraIkOptions options = {});

  [[nodiscard]] CameraIkResult solve(const Eigen::Vector3d& position,
                                     const Eigen::Vector3d& look_at, std::mt19937_64& rng,
                                     const Accept& accept = nullptr);

  /// World pose of the camera frame at a configuration (x, y, yaw, q...).
  [[nodiscard]] Eigen::Isometry3d cameraPose(const double* configuration);


  [[nodiscard]] const CameraIkOptions& options() const { return options_; }
  /// Number of unknowns: 3 + chain.dof().
  [[nodiscard]] int dimension() const { return 3 + chain_->dof(); }

 private:
  struct Errors {
    double position = 0.0;  ///< metres
    double angle = 0.0;     ///< optical axis vs the view direction, radians
    double level = 0.0;     ///< camera y axis vs the horizontal plane, radians
    bool up_ok = true;      ///< image up has a non-negative world z component
  };
  /// FK at z_, camera pose into camera_, weighted 6-d error into error_.
  void evaluate(const Eigen::Vector3d& position, const Eigen::Vector3d& direction);
  [[nodiscard]] Errors errors(const Eigen::Vector3d& position,
                              const Eigen::Vector3d& direction) const;
  [[nodiscard]] bool withinTolerance(const Errors& e) const;
  void initialGuess(const Eigen::Vector3d& position, const Eigen::Vector3d& direction,
                    std::mt19937_64& rng, bool first);
  void project(Eigen::VectorXd& z) const;

  const KinematicChain* chain_;
  int camera_link_;
  Eigen::Isometry3d mount_;
  CameraIkOptions options_;

  // Scratch, sized once.
  std::vector<Eigen::Isometry3d> poses_;
  Eigen::VectorXd z_, trial_, step_;
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian_;
  Eigen::Matrix<double, 6, 1> error_;
  Eigen::Isometry3d camera_ = Eigen::Isometry3d::Identity();
  std::vector<double> out_;
};

}  // namespace pto::core
