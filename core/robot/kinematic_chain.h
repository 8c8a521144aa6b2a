#pragma once

// An articulated robot (a tree of links joined by revolute, prismatic and fixed joints) read from
// URDF: forward kinematics, geometric Jacobians and motion bounds for collision stepping. The
// planar motion of a mobile base (x, y, yaw) is not part of the chain: callers pass it as the
// pose of the root link (`base`).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "pto/core/world/scene.h"

namespace pto::core {

/// A tree of links, each with its collision primitives, joined by 1-dof joints.
///
/// Links are stored in depth-first order from the root (siblings in the order of their joints'
/// names), so every link comes after its parent; link 0 is the root. Movable joints (revolute,
/// continuous, prismatic) are numbered in the order of their child links. Joint values are
/// radians (revolute) or metres (prismatic). Continuous joints are treated as revolute joints
/// limited to [-pi, pi]. The frame of a link is the frame of the joint that leads to it, as in
/// URDF.
///
/// Immutable after construction; copyable and movable; all const methods are thread safe.
class KinematicChain {
 public:
  enum class JointType { kFixed, kRevolute, kPrismatic };

  /// One collision primitive of a link, placed in the link frame.
  struct CollisionShape {
    Shape shape;
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  };

  /// Parses a URDF document. Throws InvalidInputError(field, message) for malformed XML, an
  /// invalid robot description, mesh collision geometry (not supported; the message names the
  /// link), floating or planar joints, revolute or prismatic joints without limits, inverted
  /// limits, and kinematic loops. Visual geometry is ignored.
  [[nodiscard]] static KinematicChain fromUrdf(const std::string& xml, const std::string& field);
  /// fromUrdf, parsed once per document: the chains of the last kSharedDocuments documents
  /// parsed this way (of at most kMaxSharedDocumentBytes each; a longer one is parsed every
  /// time) are kept by their text and handed out again, so that the jobs and validations of one
  /// robot do not parse it each time (a parse of the Panda's 11 kB URDF takes about a
  /// millisecond). Thread safe. Errors are not kept: a bad document throws each time.
  [[nodiscard]] static std::shared_ptr<const KinematicChain> shared(const std::string& xml,
                                                                    const std::string& field);
  static constexpr std::size_t kSharedDocuments = 8;
  static constexpr std::size_t kMaxSharedDocumentBytes = std::size_t{1} << 20;

  [[nodiscard]] int linkCount() const { return static_cast<int>(links_.size()); }
  [[nodiscard]] const std::string& linkName(int link) const { return links_[link].name; }
  [[nodiscard]] std::vector<std::string> linkNames() const;
  /// Index of the link with this name, -1 if there is none.
  [[nodiscard]] int linkIndex(const std::string& name) const;
  /// Parent link, -1 for the root.
  [[nodiscard]] int parentLink(int link) const { return links_[link].parent; }
  /// Name of the joint that leads to the link ("" for the root).
  [[nodiscard]] const std::string& jointNameOfLink(int link) const {
    return links_[link].joint_name;
  }
  /// Type of the joint that leads to the link (kFixed for the root).
  [[nodiscard]] JointType jointTypeOfLink(int link) const { return links_[link].type; }
  /// Index of the movable joint that leads to the link, -1 if it is fixed (or the root).
  [[nodiscard]] int jointOfLink(int link) const { return links_[link].joint; }
  [[nodiscard]] const std::vector<CollisionShape>& collisionShapes(int link) const {
    return links_[link].shapes;
  }

  /// Number of movable joints.
  [[nodiscard]] int dof() const { return static_cast<int>(joint_links_.size()); }
  [[nodiscard]] const std::string& jointName(int joint) const {
    return links_[joint_links_[joint]].joint_name;
  }
  [[nodiscard]] std::vector<std::string> jointNames() const;
  [[nodiscard]] JointType jointType(int joint) const { return links_[joint_links_[joint]].type; }
  /// The link that the movable joint moves (its child link).
  [[nodiscard]] int jointChildLink(int joint) const { return joint_links_[joint]; }
  [[nodiscard]] double lowerLimit(int joint) const { return links_[joint_links_[joint]].lower; }
  [[nodiscard]] double upperLimit(int joint) const { return links_[joint_links_[joint]].upper; }
  /// True when the movable joint moves the link (the joint leads to the link or to an ancestor).
  [[nodiscard]] bool moves(int joint, int link) const {
    return moves_[static_cast<std::size_t>(link) * joint_links_.size() + joint] != 0;
  }

  /// World poses of all link frames (`link_poses` has linkCount() entries) for the root link at
  /// `base` and joint values `joints` (dof() entries). Does not allocate.
  void forward(const Eigen::Isometry3d& base, const double* joints,
               Eigen::Isometry3d* link_poses) const;

  /// Geometric Jacobian (rows: linear velocity, then angular velocity, in the world frame) of the
  /// point `point` (world coordinates) rigidly attached to `link`, with respect to the movable
  /// joints, at the configuration whose link poses `forward` produced. `out` must be 6 x
  /// dof(); columns of joints that do not move the link are zero. Does not allocate.
  void jacobian(const Eigen::Isometry3d* link_poses, int link, const Eigen::Vector3d& point,
                Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> out) const;

  /// Motion bounds for collision stepping, valid over all configurations within the limits.
  ///
  /// reachBeyond(j): for a revolute joint, an upper bound on the distance from the joint's axis
  /// to any point of any collision shape of the links it moves (sum of the link-origin offsets
  /// along the subtree, prismatic travel included, plus each shape's offset and bounding radius);
  /// such a point moves at most reachBeyond(j) * |dq_j| when the joint turns by dq_j. For a
  /// prismatic joint it is 1: points move exactly |dq_j|.
  ///
  /// maxRadius(): an upper bound on the distance from the root link's origin (the base origin)
  /// to any point of any collision shape.
  ///
  /// Hence, along a straight joint-space motion of a mobile manipulator by (dx, dy, dyaw, dq),
  /// with yaw about the vertical axis through the base origin, no robot point moves farther than
  ///   hypot(dx, dy) + maxRadius() * |dyaw| + sum_j reachBeyond(j) * |dq_j|.
  [[nodiscard]] double reachBeyond(int joint) const { return reach_beyond_[joint]; }
  [[nodiscard]] double maxRadius() const { return max_radius_; }

  /// Per-link motion bound: an upper bound, over all configurations within the limits, on the
  /// distance between the origins of `ancestor` and `link` (`ancestor` is `link` or one of its
  /// ancestors): the link-origin offsets along the path, prismatic travel included. A point of
  /// `link` within radius r of its origin is within originDistanceBound(c, link) + r of the axis
  /// of the revolute joint whose child is c, and within originDistanceBound(0, link) + r of the
  /// base origin. `ancestor` must be on the path (checked).
  [[nodiscard]] double originDistanceBound(int ancestor, int link) const;

 private:
  struct Link {
    std::string name;
    std::string joint_name;
    int parent = -1;
    int joint = -1;  ///< movable joint index, -1 if fixed
    JointType type = JointType::kFixed;
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  ///< joint frame in the parent
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();           ///< unit, in the link frame
    double lower = 0.0;
    double upper = 0.0;
    std::vector<CollisionShape> shapes;
  };

  KinematicChain() = default;
  void computeBounds();

  std::vector<Link> links_;
  std::vector<int> joint_links_;      ///< child link of each movable joint
  std::vector<unsigned char> moves_;  ///< link-major matrix: moves_[link * dof + joint]
  std::vector<double> reach_beyond_;
  double max_radius_ = 0.0;
};

}  // namespace pto::core
