#include "pto/core/robot/kinematic_chain.h"

#include <tinyxml.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <set>

#include "pto/core/base/check.h"
#include "pto/core/base/errors.h"

namespace pto::core {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string attribute(const TiXmlElement* e, const char* name) {
  const char* value = e->Attribute(name);
  return value == nullptr ? std::string() : std::string(value);
}

// A first pass over the XML, before urdfdom, so that the common mistakes get a message that names
// the element at fault (urdfdom only logs its reasons and returns nothing).
void precheck(const std::string& xml, const std::string& field) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) {
    throw InvalidInputError(field, "malformed XML at line " + std::to_string(doc.ErrorRow()) +
                                       ", column " + std::to_string(doc.ErrorCol()) + ": " +
                                       doc.ErrorDesc());
  }
  const TiXmlElement* robot = doc.FirstChildElement("robot");
  if (robot == nullptr) throw InvalidInputError(field, "not a URDF: no <robot> element");

  std::set<std::string> links;
  for (const TiXmlElement* link = robot->FirstChildElement("link"); link != nullptr;
       link = link->NextSiblingElement("link")) {
    const std::string name = attribute(link, "name");
    links.insert(name);
    for (const TiXmlElement* c = link->FirstChildElement("collision"); c != nullptr;
         c = c->NextSiblingElement("collision")) {
      const TiXmlElement* geometry = c->FirstChildElement("geometry");
      if (geometry != nullptr && geometry->FirstChildElement("mesh") != nullptr) {
        throw InvalidInputError(field, "link '" + name +
                                           "': mesh collision geometry is not supported (use "
                                           "box, cylinder and sphere primitives)");
      }
    }
  }

  std::map<std::string, std::string> parent_of;  // child link -> joint
  for (const TiXmlElement* joint = robot->FirstChildElement("joint"); joint != nullptr;
       joint = joint->NextSiblingElement("joint")) {
    const std::string name = attribute(joint, "name");
    const std::string type = attribute(joint, "type");
    if (type == "floating" || type == "planar") {
      throw InvalidInputError(field, "joint '" + name + "': " + type +
                                         " joints are not supported (the base motion is applied "
                                         "below the root link; use revolute, continuous, "
                                         "prismatic or fixed joints)");
    }
    if (type == "revolute" || type == "prismatic") {
      const TiXmlElement* limit = joint->FirstChildElement("limit");
      if (limit == nullptr || limit->Attribute("lower") == nullptr ||
          limit->Attribute("upper") == nullptr) {
        throw InvalidInputError(field, "joint '" + name + "': a " + type +
                                           " joint needs a <limit lower=... upper=...> element");
      }
    }
    if (joint->FirstChildElement("mimic") != nullptr) {
      throw InvalidInputError(field, "joint '" + name + "': mimic joints are not supported");
    }
    const TiXmlElement* child = joint->FirstChildElement("child");
    if (child == nullptr) continue;  // urdfdom reports it
    const std::string child_link = attribute(child, "link");
    const auto [it, inserted] = parent_of.emplace(child_link, name);
    if (!inserted) {
      throw InvalidInputError(field, "link '" + child_link + "' is the child of joints '" +
                                         it->second + "' and '" + name +
                                         "': kinematic loops are not supported");
    }
  }
  int roots = 0;
  for (const std::string& link : links) roots += parent_of.count(link) == 0 ? 1 : 0;
  if (!links.empty() && roots == 0) {
    throw InvalidInputError(field,
                            "the joints form a loop (no root link): kinematic loops are "
                            "not supported");
  }
}

Eigen::Isometry3d toIsometry(const urdf::Pose& pose) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  Eigen::Quaterniond q(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z);
  t.linear() = q.normalized().toRotationMatrix();
  return t;
}

KinematicChain::CollisionShape toShape(const urdf::Collision& collision, const std::string& link,
                                       const std::string& field) {
  KinematicChain::CollisionShape out;
  out.origin = toIsometry(collision.origin);
  const urdf::Geometry* g = collision.geometry.get();
  if (g == nullptr)
    throw InvalidInputError(field, "link '" + link + "': collision without geometry");
  switch (g->type) {
    case urdf::Geometry::BOX: {
      const auto& box = dynamic_cast<const urdf::Box&>(*g);
      out.shape.type = ShapeType::kBox;
      out.shape.size = Eigen::Vector3d(box.dim.x, box.dim.y, box.dim.z);
      if (!(out.shape.size.minCoeff() > 0.0)) {
        throw InvalidInputError(field, "link '" + link + "': box sizes must be positive");
      }
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& cylinder = dynamic_cast<const urdf::Cylinder&>(*g);
      out.shape.type = ShapeType::kCylinder;
      out.shape.radius = cylinder.radius;
      out.shape.length = cylinder.length;
      if (!(cylinder.radius > 0.0 && cylinder.length > 0.0)) {
        throw InvalidInputError(field,
                                "link '" + link + "': cylinder radius and length must be positive");
      }
      break;
    }
    case urdf::Geometry::SPHERE: {
      const auto& sphere = dynamic_cast<const urdf::Sphere&>(*g);
      out.shape.type = ShapeType::kSphere;
      out.shape.radius = sphere.radius;
      if (!(sphere.radius > 0.0)) {
        throw InvalidInputError(field, "link '" + link + "': sphere radius must be positive");
      }
      break;
    }
    case urdf::Geometry::MESH:
    default:
      throw InvalidInputError(field, "link '" + link +
                                         "': mesh collision geometry is not supported (use box, "
                                         "cylinder and sphere primitives)");
  }
  return out;
}

/// The URDF parsed by urdfdom, after precheck; an error naming `field` when it does not parse.
urdf::ModelInterfaceSharedPtr parseUrdf(const std::string& xml, const std::string& field) {
  precheck(xml, field);
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    throw InvalidInputError(field, std::string("invalid URDF: ") + e.what());
  }
  if (!model || !model->getRoot()) {
    throw InvalidInputError(field,
                            "invalid URDF (urdfdom rejected it: a missing or duplicate name, an "
                            "unknown link, or a malformed attribute; its log has the details)");
  }
  return model;
}

/// What a link takes from the joint to its parent.
struct JointSpec {
  KinematicChain::JointType type = KinematicChain::JointType::kFixed;
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit for movable joints
  double lower = 0.0;
  double upper = 0.0;
};

KinematicChain::JointType jointType(const urdf::Joint& joint, const std::string& field) {
  switch (joint.type) {
    case urdf::Joint::FIXED:
      return KinematicChain::JointType::kFixed;
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
      return KinematicChain::JointType::kRevolute;
    case urdf::Joint::PRISMATIC:
      return KinematicChain::JointType::kPrismatic;
    default:
      throw InvalidInputError(field, "joint '" + joint.name +
                                         "': only revolute, continuous, prismatic and fixed "
                                         "joints are supported");
  }
}

/// The joint's type, frame, axis and limits, checked (a movable joint needs a non-zero axis and,
/// unless continuous, finite limits with lower <= upper).
JointSpec readJoint(const urdf::Joint& uj, const std::string& field) {
  JointSpec joint;
  joint.type = jointType(uj, field);
  joint.origin = toIsometry(uj.parent_to_joint_origin_transform);
  joint.axis = Eigen::Vector3d(uj.axis.x, uj.axis.y, uj.axis.z);
  if (joint.type == KinematicChain::JointType::kFixed) return joint;
  if (!(joint.axis.norm() > 1e-9)) {
    throw InvalidInputError(field, "joint '" + uj.name + "': the axis must be non-zero");
  }
  joint.axis.normalize();
  if (uj.type == urdf::Joint::CONTINUOUS) {
    joint.lower = -kPi;
    joint.upper = kPi;
    return joint;
  }
  if (!uj.limits) throw InvalidInputError(field, "joint '" + uj.name + "': missing <limit>");
  joint.lower = uj.limits->lower;
  joint.upper = uj.limits->upper;
  if (!(std::isfinite(joint.lower) && std::isfinite(joint.upper) && joint.lower <= joint.upper)) {
    throw InvalidInputError(field,
                            "joint '" + uj.name + "': the limits must be finite with lower <= upper");
  }
  return joint;
}

/// The link's collision primitives (urdfdom keeps a single one outside collision_array).
std::vector<KinematicChain::CollisionShape> linkShapes(const urdf::Link& ul,
                                                       const std::string& field) {
  std::vector<KinematicChain::CollisionShape> shapes;
  for (const auto& c : ul.collision_array) {
    if (c) shapes.push_back(toShape(*c, ul.name, field));
  }
  if (ul.collision_array.empty() && ul.collision) {
    shapes.push_back(toShape(*ul.collision, ul.name, field));
  }
  return shapes;
}

std::vector<urdf::LinkConstSharedPtr> childrenByJointName(const urdf::Link& ul) {
  std::vector<urdf::LinkConstSharedPtr> children(ul.child_links.begin(), ul.child_links.end());
  std::sort(children.begin(), children.end(), [](const auto& a, const auto& b) {
    return a->parent_joint->name < b->parent_joint->name;
  });
  return children;
}

}  // namespace

std::shared_ptr<const KinematicChain> KinematicChain::shared(const std::string& xml,
                                                            const std::string& field) {
  if (xml.size() > kMaxSharedDocumentBytes) {
    return std::make_shared<const KinematicChain>(fromUrdf(xml, field));
  }
  // Most recent first; a document's text is its key.
  static std::mutex mutex;
  static std::list<std::pair<std::string, std::shared_ptr<const KinematicChain>>> kept;
  {
    const std::lock_guard<std::mutex> lock(mutex);
    for (auto it = kept.begin(); it != kept.end(); ++it) {
      if (it->first != xml) continue;
      kept.splice(kept.begin(), kept, it);
      return kept.front().second;
    }
  }
  auto chain = std::make_shared<const KinematicChain>(fromUrdf(xml, field));  // no lock held
  const std::lock_guard<std::mutex> lock(mutex);
  kept.emplace_front(xml, chain);
  if (kept.size() > kSharedDocuments) kept.pop_back();
  return chain;
}

KinematicChain KinematicChain::fromUrdf(const std::string& xml, const std::string& field) {
  const urdf::ModelInterfaceSharedPtr model = parseUrdf(xml, field);
  KinematicChain chain;
  // Depth-first from the root; siblings in the order of their joints' names.
  struct Pending {
    urdf::LinkConstSharedPtr link;
    int parent;
  };
  std::vector<Pending> stack{{model->getRoot(), -1}};
  while (!stack.empty()) {
    const Pending item = stack.back();
    stack.pop_back();
    const urdf::Link& ul = *item.link;
    Link link;
    link.name = ul.name;
    link.parent = item.parent;
    if (item.parent >= 0) {
      const JointSpec joint = readJoint(*ul.parent_joint, field);
      link.joint_name = ul.parent_joint->name;
      link.type = joint.type;
      link.origin = joint.origin;
      link.axis = joint.axis;
      link.lower = joint.lower;
      link.upper = joint.upper;
    }
    link.shapes = linkShapes(ul, field);
    const int index = static_cast<int>(chain.links_.size());
    if (link.type != JointType::kFixed) {
      link.joint = static_cast<int>(chain.joint_links_.size());
      chain.joint_links_.push_back(index);
    }
    chain.links_.push_back(std::move(link));
    const auto children = childrenByJointName(ul);
    // Pushed in reverse so that the first name is visited first.
    for (auto it = children.rbegin(); it != children.rend(); ++it) stack.push_back({*it, index});
  }
  if (chain.links_.size() != model->links_.size()) {
    throw InvalidInputError(field, "every link must be connected to the root link '" +
                                       model->getRoot()->name + "' by joints");
  }
  chain.computeBounds();
  return chain;
}

void KinematicChain::computeBounds() {
  const std::size_t n = links_.size();
  const std::size_t dof = joint_links_.size();
  moves_.assign(n * dof, 0);
  for (std::size_t l = 0; l < n; ++l) {
    for (int a = static_cast<int>(l); a >= 0; a = links_[a].parent) {
      if (links_[a].joint >= 0) moves_[l * dof + links_[a].joint] = 1;
    }
  }
  // reach[l]: bound on the distance from link l's origin to any point of its subtree's shapes.
  std::vector<double> reach(n, 0.0);
  for (std::size_t k = n; k-- > 0;) {
    for (const CollisionShape& s : links_[k].shapes) {
      reach[k] = std::max(reach[k], s.origin.translation().norm() + boundingRadius(s.shape));
    }
    const int parent = links_[k].parent;
    if (parent >= 0) {
      double offset = links_[k].origin.translation().norm();
      if (links_[k].type == JointType::kPrismatic) {
        offset += std::max(std::abs(links_[k].lower), std::abs(links_[k].upper));
      }
      reach[parent] = std::max(reach[parent], offset + reach[k]);
    }
  }
  reach_beyond_.resize(dof);
  for (std::size_t j = 0; j < dof; ++j) {
    const Link& link = links_[joint_links_[j]];
    reach_beyond_[j] = link.type == JointType::kPrismatic ? 1.0 : reach[joint_links_[j]];
  }
  max_radius_ = n > 0 ? reach[0] : 0.0;
}

double KinematicChain::originDistanceBound(int ancestor, int link) const {
  double d = 0.0;
  for (int k = link; k != ancestor; k = links_[k].parent) {
    PTO_DEMAND(k > 0);  // `ancestor` is on the path to the root
    d += links_[k].origin.translation().norm();
    if (links_[k].type == JointType::kPrismatic) {
      d += std::max(std::abs(links_[k].lower), std::abs(links_[k].upper));
    }
  }
  return d;
}

std::vector<std::string> KinematicChain::linkNames() const {
  std::vector<std::string> names;
  names.reserve(links_.size());
  for (const Link& l : links_) names.push_back(l.name);
  return names;
}

std::vector<std::string> KinematicChain::jointNames() const {
  std::vector<std::string> names;
  names.reserve(joint_links_.size());
  for (const int l : joint_links_) names.push_back(links_[l].joint_name);
  return names;
}

int KinematicChain::linkIndex(const std::string& name) const {
  for (std::size_t i = 0; i < links_.size(); ++i) {
    if (links_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

void KinematicChain::forward(const Eigen::Isometry3d& base, const double* joints,
                             Eigen::Isometry3d* link_poses) const {
  const std::size_t n = links_.size();
  if (n == 0) return;
  link_poses[0] = base;
  for (std::size_t i = 1; i < n; ++i) {
    const Link& l = links_[i];
    PTO_ASSERT(l.parent >= 0 && static_cast<std::size_t>(l.parent) < i);
    Eigen::Isometry3d t = link_poses[l.parent] * l.origin;
    switch (l.type) {
      case JointType::kFixed:
        break;
      case JointType::kRevolute:
        t.linear() = t.linear() * Eigen::AngleAxisd(joints[l.joint], l.axis).toRotationMatrix();
        break;
      case JointType::kPrismatic:
        t.translation() += t.linear() * (l.axis * joints[l.joint]);
        break;
    }
    link_poses[i] = t;
  }
}

void KinematicChain::jacobian(const Eigen::Isometry3d* link_poses, int link,
                              const Eigen::Vector3d& point,
                              Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> out) const {
  PTO_ASSERT(out.cols() == dof());
  out.setZero();
  for (int j = 0; j < dof(); ++j) {
    if (!moves(j, link)) continue;
    const int c = joint_links_[j];
    const Eigen::Vector3d a = link_poses[c].linear() * links_[c].axis;
    if (links_[c].type == JointType::kRevolute) {
      out.col(j).head<3>() = a.cross(point - link_poses[c].translation());
      out.col(j).tail<3>() = a;
    } else {
      out.col(j).head<3>() = a;
    }
  }
}

}  // namespace pto::core
