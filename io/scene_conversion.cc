#include "pto/io/scene_conversion.h"

#include <string>
#include <vector>

#include "pto/core/base/errors.h"
#include "pto/core/base/field_path.h"
#include "pto/io/repeated_fields.h"

namespace pto::io {
namespace {

namespace pb = pto::v1;
using core::InvalidInputError;
using core::fieldItem;
using internal::doubles;
using internal::setDoubles;
using internal::unknownEnum;

// ----- Geometry ---------------------------------------------------------------------------------

Eigen::Vector3d fromProto(const pb::Vector3& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector2d fromProto(const pb::Vector2& v) { return {v.x(), v.y()}; }

void toProto(const Eigen::Vector3d& v, pb::Vector3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

void toProto(const Eigen::Vector2d& v, pb::Vector2* out) {
  out->set_x(v.x());
  out->set_y(v.y());
}

core::Pose fromProto(const pb::Pose& p) {
  core::Pose pose;
  pose.position = fromProto(p.position());
  pose.roll = p.roll();
  pose.pitch = p.pitch();
  pose.yaw = p.yaw();
  return pose;
}

void toProto(const core::Pose& pose, pb::Pose* out) {
  toProto(pose.position, out->mutable_position());
  out->set_roll(pose.roll);
  out->set_pitch(pose.pitch);
  out->set_yaw(pose.yaw);
}

core::Solid fromProto(const pb::Solid& s, const std::string& path) {
  core::Solid solid;
  solid.name = s.name();
  switch (s.shape_case()) {
    case pb::Solid::kBox:
      solid.shape.type = core::ShapeType::kBox;
      solid.shape.size = fromProto(s.box().size());
      break;
    case pb::Solid::kCylinder:
      solid.shape.type = core::ShapeType::kCylinder;
      solid.shape.radius = s.cylinder().radius();
      solid.shape.length = s.cylinder().length();
      break;
    case pb::Solid::kSphere:
      solid.shape.type = core::ShapeType::kSphere;
      solid.shape.radius = s.sphere().radius();
      break;
    case pb::Solid::SHAPE_NOT_SET:
      throw InvalidInputError(path, "a solid needs a shape: one of box, cylinder, sphere");
  }
  solid.pose = fromProto(s.pose());
  if (s.has_occludes()) solid.occludes = s.occludes();
  return solid;
}

void toProto(const core::Solid& solid, pb::Solid* out) {
  out->set_name(solid.name);
  switch (solid.shape.type) {
    case core::ShapeType::kBox:
      toProto(solid.shape.size, out->mutable_box()->mutable_size());
      break;
    case core::ShapeType::kCylinder:
      out->mutable_cylinder()->set_radius(solid.shape.radius);
      out->mutable_cylinder()->set_length(solid.shape.length);
      break;
    case core::ShapeType::kSphere:
      out->mutable_sphere()->set_radius(solid.shape.radius);
      break;
  }
  toProto(solid.pose, out->mutable_pose());
  if (!solid.occludes) out->set_occludes(false);
}

// ----- Robot ------------------------------------------------------------------------------------

core::Camera fromProto(const pb::Camera& c) {
  core::Camera camera;
  camera.mount = fromProto(c.mount());
  if (c.has_horizontal_fov_deg()) camera.horizontal_fov_deg = c.horizontal_fov_deg();
  if (c.has_near()) camera.near = c.near();
  if (c.has_far()) camera.far = c.far();
  if (c.has_width()) camera.width = c.width();
  if (c.has_height()) camera.height = c.height();
  if (c.has_min_pixels()) camera.min_pixels = c.min_pixels();
  if (c.has_probe_resolution()) camera.probe_resolution = c.probe_resolution();
  return camera;
}

void toProto(const core::Camera& camera, pb::Camera* c) {
  toProto(camera.mount, c->mutable_mount());
  c->set_horizontal_fov_deg(camera.horizontal_fov_deg);
  c->set_near(camera.near);
  c->set_far(camera.far);
  c->set_width(camera.width);
  c->set_height(camera.height);
  c->set_min_pixels(camera.min_pixels);
  c->set_probe_resolution(camera.probe_resolution);
}

core::Sensor fromProto(const pb::Sensor& s, const std::string& path) {
  core::Sensor sensor;
  sensor.name = s.name();
  sensor.link = s.link();
  switch (s.kind_case()) {
    case pb::Sensor::kCamera:
      sensor.type = core::SensorType::kCamera;
      sensor.camera = fromProto(s.camera());
      break;
    case pb::Sensor::kRange: {
      sensor.type = core::SensorType::kRange;
      const pb::RangeSensor& r = s.range();
      sensor.range.mount = fromProto(r.mount());
      sensor.range.max_range = r.max_range();
      if (r.has_min_range()) sensor.range.min_range = r.min_range();
      if (r.has_probe_resolution()) sensor.range.probe_resolution = r.probe_resolution();
      break;
    }
    case pb::Sensor::KIND_NOT_SET:
      throw InvalidInputError(path, "a sensor needs a kind: one of camera, range");
  }
  return sensor;
}

void toProto(const core::Sensor& sensor, pb::Sensor* out) {
  out->set_name(sensor.name);
  out->set_link(sensor.link);
  if (sensor.type == core::SensorType::kCamera) {
    toProto(sensor.camera, out->mutable_camera());
    return;
  }
  pb::RangeSensor* r = out->mutable_range();
  toProto(sensor.range.mount, r->mutable_mount());
  r->set_max_range(sensor.range.max_range);
  r->set_min_range(sensor.range.min_range);
  r->set_probe_resolution(sensor.range.probe_resolution);
}

core::RobotKind fromProto(pb::Robot::Kind kind, const std::string& field) {
  switch (kind) {
    case pb::Robot::KIND_UNSPECIFIED:
      return core::Robot{}.kind;
    case pb::Robot::DISK:
      return core::RobotKind::kDisk;
    case pb::Robot::SE2:
      return core::RobotKind::kSE2;
    case pb::Robot::REEDS_SHEPP:
      return core::RobotKind::kReedsShepp;
    case pb::Robot::DUBINS:
      return core::RobotKind::kDubins;
    case pb::Robot::MOBILE_MANIPULATOR:
      return core::RobotKind::kMobileManipulator;
    default:
      unknownEnum(field, kind);
  }
}

pb::Robot::Kind toProto(core::RobotKind kind) {
  switch (kind) {
    case core::RobotKind::kDisk:
      return pb::Robot::DISK;
    case core::RobotKind::kSE2:
      return pb::Robot::SE2;
    case core::RobotKind::kReedsShepp:
      return pb::Robot::REEDS_SHEPP;
    case core::RobotKind::kDubins:
      return pb::Robot::DUBINS;
    case core::RobotKind::kMobileManipulator:
      return pb::Robot::MOBILE_MANIPULATOR;
  }
  return pb::Robot::KIND_UNSPECIFIED;
}

core::Robot fromProto(const pb::Robot& r) {
  core::Robot robot;
  robot.kind = fromProto(r.kind(), "robot.kind");

  const pb::Footprint& f = r.footprint();
  core::Footprint& footprint = robot.footprint;
  switch (f.shape_case()) {
    case pb::Footprint::kDisk:
      footprint.type = core::FootprintType::kDisk;
      if (f.disk().has_radius()) footprint.radius = f.disk().radius();
      break;
    case pb::Footprint::kBox:
      footprint.type = core::FootprintType::kBox;
      if (f.box().has_size()) footprint.size = fromProto(f.box().size());
      break;
    case pb::Footprint::SHAPE_NOT_SET:
      break;  // core's default footprint
  }
  if (f.has_offset()) footprint.offset = fromProto(f.offset());
  if (f.has_height()) footprint.height = f.height();

  if (r.has_turning_radius()) robot.turning_radius = r.turning_radius();

  const pb::Bounds& b = r.bounds();
  if (b.has_x_min()) robot.bounds.x_min = b.x_min();
  if (b.has_x_max()) robot.bounds.x_max = b.x_max();
  if (b.has_y_min()) robot.bounds.y_min = b.y_min();
  if (b.has_y_max()) robot.bounds.y_max = b.y_max();

  robot.camera = fromProto(r.camera());
  if (r.sensors_size() > 0 && r.has_camera()) {
    throw InvalidInputError("robot.sensors",
                            "robot.camera and robot.sensors are both set: name a single camera "
                            "in one of them (robot.camera is the shorthand for one camera)");
  }
  for (int i = 0; i < r.sensors_size(); ++i) {
    robot.sensors.push_back(fromProto(r.sensors(i), fieldItem("robot.sensors", i)));
  }

  const pb::Arm& a = r.arm();
  // Only a scene-file loader resolves a file name (loadSceneProtoFile); a scene that still names
  // one came from elsewhere (a request), and the server reads no files for it.
  if (!a.urdf_file().empty()) {
    throw InvalidInputError("robot.arm.urdf_file",
                            "names the file '" + a.urdf_file() +
                                "', which only a scene-file loader (pto CLI, pto-plan) reads; "
                                "send the URDF document itself in robot.arm.urdf");
  }
  robot.arm.urdf = a.urdf();
  robot.arm.camera_link = a.camera_link();
  robot.arm.joint_weights = doubles(a.joint_weights());

  const pb::RobotSpheres& spheres = r.spheres();
  if (!spheres.file().empty()) {
    throw InvalidInputError("robot.spheres.file",
                            "names the file '" + spheres.file() +
                                "', which only a scene-file loader (pto CLI, pto-plan) reads; "
                                "send the spheres themselves in robot.spheres.links");
  }
  for (const pb::LinkSpheres& l : spheres.links()) {
    core::LinkSpheres link;
    link.link = l.link();
    for (const pb::CollisionSphere& c : l.spheres()) {
      link.spheres.push_back({fromProto(c.centre()), c.radius()});
    }
    robot.spheres.push_back(std::move(link));
  }
  return robot;
}

void toProto(const core::Robot& robot, pb::Robot* out) {
  out->set_kind(toProto(robot.kind));

  const core::Footprint& footprint = robot.footprint;
  pb::Footprint* f = out->mutable_footprint();
  switch (footprint.type) {
    case core::FootprintType::kDisk:
      f->mutable_disk()->set_radius(footprint.radius);
      break;
    case core::FootprintType::kBox:
      toProto(footprint.size, f->mutable_box()->mutable_size());
      break;
  }
  toProto(footprint.offset, f->mutable_offset());
  f->set_height(footprint.height);

  out->set_turning_radius(robot.turning_radius);

  pb::Bounds* b = out->mutable_bounds();
  b->set_x_min(robot.bounds.x_min);
  b->set_x_max(robot.bounds.x_max);
  b->set_y_min(robot.bounds.y_min);
  b->set_y_max(robot.bounds.y_max);

  if (robot.sensors.empty()) {
    toProto(robot.camera, out->mutable_camera());
  } else {
    for (const core::Sensor& sensor : robot.sensors) toProto(sensor, out->add_sensors());
  }

  pb::Arm* a = out->mutable_arm();
  a->set_urdf(robot.arm.urdf);
  a->set_camera_link(robot.arm.camera_link);
  setDoubles(robot.arm.joint_weights, a->mutable_joint_weights());

  for (const core::LinkSpheres& link : robot.spheres) {
    pb::LinkSpheres* l = out->mutable_spheres()->add_links();
    l->set_link(link.link);
    for (const core::Sphere& sphere : link.spheres) {
      pb::CollisionSphere* c = l->add_spheres();
      toProto(sphere.centre, c->mutable_centre());
      c->set_radius(sphere.radius);
    }
  }
}

// ----- Objects and hypotheses -------------------------------------------------------------------

core::UncertainObject fromProto(const pb::UncertainObject& o, const std::string& path) {
  core::UncertainObject object;
  object.id = o.id();
  for (int k = 0; k < o.states_size(); ++k) {
    const pb::ObjectState& s = o.states(k);
    core::ObjectState& state = object.states.emplace_back();
    state.name = s.name();
    const std::string solids = fieldItem(path + ".states", k) + ".solids";
    for (int m = 0; m < s.solids_size(); ++m) {
      state.solids.push_back(fromProto(s.solids(m), fieldItem(solids, m)));
    }
  }
  if (o.has_probe()) object.probe = fromProto(o.probe(), path + ".probe");
  return object;
}

void toProto(const core::UncertainObject& object, pb::UncertainObject* out) {
  out->set_id(object.id);
  for (const core::ObjectState& state : object.states) {
    pb::ObjectState* s = out->add_states();
    s->set_name(state.name);
    for (const core::Solid& solid : state.solids) toProto(solid, s->add_solids());
  }
  if (object.probe) toProto(*object.probe, out->mutable_probe());
}

template <typename Repeated>
std::vector<core::StateAssignment> fromProto(const Repeated& assignments) {
  std::vector<core::StateAssignment> out;
  out.reserve(static_cast<std::size_t>(assignments.size()));
  for (const pb::StateAssignment& a : assignments) out.push_back({a.object(), a.state()});
  return out;
}

template <typename Repeated>
void toProto(const std::vector<core::StateAssignment>& assignments, Repeated* out) {
  for (const core::StateAssignment& a : assignments) {
    pb::StateAssignment* s = out->Add();
    s->set_object(a.object);
    s->set_state(a.state);
  }
}

core::HypothesisGeneration fromProto(pb::Hypotheses::Generation generation,
                                     const std::string& field) {
  switch (generation) {
    case pb::Hypotheses::GENERATION_UNSPECIFIED:
      return core::Hypotheses{}.generation;
    case pb::Hypotheses::EXPLICIT:
      return core::HypothesisGeneration::kExplicit;
    case pb::Hypotheses::ALL_COMBINATIONS:
      return core::HypothesisGeneration::kAllCombinations;
    case pb::Hypotheses::ALL_COMBINATIONS_EXCEPT:
      return core::HypothesisGeneration::kAllCombinationsExcept;
    case pb::Hypotheses::EXACTLY_ONE_PRESENT:
      return core::HypothesisGeneration::kExactlyOnePresent;
    default:
      unknownEnum(field, generation);
  }
}

pb::Hypotheses::Generation toProto(core::HypothesisGeneration generation) {
  switch (generation) {
    case core::HypothesisGeneration::kExplicit:
      return pb::Hypotheses::EXPLICIT;
    case core::HypothesisGeneration::kAllCombinations:
      return pb::Hypotheses::ALL_COMBINATIONS;
    case core::HypothesisGeneration::kAllCombinationsExcept:
      return pb::Hypotheses::ALL_COMBINATIONS_EXCEPT;
    case core::HypothesisGeneration::kExactlyOnePresent:
      return pb::Hypotheses::EXACTLY_ONE_PRESENT;
  }
  return pb::Hypotheses::GENERATION_UNSPECIFIED;
}

core::Hypotheses fromProto(const pb::Hypotheses& h) {
  core::Hypotheses hypotheses;
  hypotheses.generation = fromProto(h.generation(), "hypotheses.generation");
  for (const pb::Hypothesis& p : h.explicit_hypotheses()) {
    core::HypothesisSpec& spec = hypotheses.explicit_hypotheses.emplace_back();
    spec.name = p.name();
    spec.states = fromProto(p.states());
    spec.probability = p.probability();
  }
  for (const pb::StateCombination& c : h.excluded()) {
    hypotheses.excluded.push_back(fromProto(c.states()));
  }
  if (h.has_present_state()) hypotheses.present_state = h.present_state();
  if (h.has_absent_state()) hypotheses.absent_state = h.absent_state();
  return hypotheses;
}

void toProto(const core::Hypotheses& hypotheses, pb::Hypotheses* out) {
  out->set_generation(toProto(hypotheses.generation));
  for (const core::HypothesisSpec& spec : hypotheses.explicit_hypotheses) {
    pb::Hypothesis* p = out->add_explicit_hypotheses();
    p->set_name(spec.name);
    toProto(spec.states, p->mutable_states());
    p->set_probability(spec.probability);
  }
  for (const std::vector<core::StateAssignment>& combination : hypotheses.excluded) {
    toProto(combination, out->add_excluded()->mutable_states());
  }
  out->set_present_state(hypotheses.present_state);
  out->set_absent_state(hypotheses.absent_state);
}

// ----- Goals ------------------------------------------------------------------------------------

core::Goal fromProto(const pb::Goal& g, const std::string& path) {
  core::Goal goal;
  goal.name = g.name();
  switch (g.region_case()) {
    case pb::Goal::kPose:
      goal.type = core::GoalRegionType::kPose;
      goal.configuration = doubles(g.pose().configuration());
      if (g.pose().has_position_tolerance()) {
        goal.position_tolerance = g.pose().position_tolerance();
      }
      if (g.pose().has_yaw_tolerance()) goal.yaw_tolerance = g.pose().yaw_tolerance();
      break;
    case pb::Goal::kBox:
      goal.type = core::GoalRegionType::kBox;
      goal.box_min = doubles(g.box().min());
      goal.box_max = doubles(g.box().max());
      break;
    case pb::Goal::REGION_NOT_SET:
      throw InvalidInputError(path, "a goal needs a region: one of pose, box");
  }
  goal.all_hypotheses = g.all_hypotheses();
  goal.hypotheses.assign(g.hypotheses().begin(), g.hypotheses().end());
  goal.when = fromProto(g.when());
  return goal;
}

void toProto(const core::Goal& goal, pb::Goal* out) {
  out->set_name(goal.name);
  switch (goal.type) {
    case core::GoalRegionType::kPose: {
      pb::PoseRegion* pose = out->mutable_pose();
      setDoubles(goal.configuration, pose->mutable_configuration());
      pose->set_position_tolerance(goal.position_tolerance);
      pose->set_yaw_tolerance(goal.yaw_tolerance);
      break;
    }
    case core::GoalRegionType::kBox:
      setDoubles(goal.box_min, out->mutable_box()->mutable_min());
      setDoubles(goal.box_max, out->mutable_box()->mutable_max());
      break;
  }
  out->set_all_hypotheses(goal.all_hypotheses);
  for (const std::string& name : goal.hypotheses) out->add_hypotheses(name);
  toProto(goal.when, out->mutable_when());
}

// ----- Planner options --------------------------------------------------------------------------

core::ConnectionRule fromProto(pb::PlannerOptions::ConnectionRule rule, const std::string& field) {
  switch (rule) {
    case pb::PlannerOptions::CONNECTION_RULE_UNSPECIFIED:
      return core::PlannerOptions{}.connection;
    case pb::PlannerOptions::RADIUS:
      return core::ConnectionRule::kRadius;
    case pb::PlannerOptions::K_NEAREST:
      return core::ConnectionRule::kKNearest;
    default:
      unknownEnum(field, rule);
  }
}

pb::PlannerOptions::ConnectionRule toProto(core::ConnectionRule rule) {
  switch (rule) {
    case core::ConnectionRule::kRadius:
      return pb::PlannerOptions::RADIUS;
    case core::ConnectionRule::kKNearest:
      return pb::PlannerOptions::K_NEAREST;
  }
  return pb::PlannerOptions::CONNECTION_RULE_UNSPECIFIED;
}

core::ObservationModelKind fromProto(pb::PlannerOptions::ObservationModel model,
                                     const std::string& field) {
  switch (model) {
    case pb::PlannerOptions::OBSERVATION_MODEL_UNSPECIFIED:
      return core::PlannerOptions{}.observation_model;
    case pb::PlannerOptions::RAY_CAST:
      return core::ObservationModelKind::kRayCast;
    case pb::PlannerOptions::RENDERED:
      return core::ObservationModelKind::kRendered;
    default:
      unknownEnum(field, model);
  }
}

pb::PlannerOptions::ObservationModel toProto(core::ObservationModelKind model) {
  switch (model) {
    case core::ObservationModelKind::kRayCast:
      return pb::PlannerOptions::RAY_CAST;
    case core::ObservationModelKind::kRendered:
      return pb::PlannerOptions::RENDERED;
  }
  return pb::PlannerOptions::OBSERVATION_MODEL_UNSPECIFIED;
}

core::CollisionCheckerKind fromProto(pb::PlannerOptions::CollisionChecker checker,
                                     const std::string& field) {
  switch (checker) {
    case pb::PlannerOptions::COLLISION_CHECKER_UNSPECIFIED:
      return core::PlannerOptions{}.collision_checker;
    case pb::PlannerOptions::SPHERES:
      return core::CollisionCheckerKind::kSpheres;
    case pb::PlannerOptions::EXACT:
      return core::CollisionCheckerKind::kExact;
    case pb::PlannerOptions::FOOTPRINT:
      return core::CollisionCheckerKind::kFootprint;
    default:
      unknownEnum(field, checker);
  }
}

pb::PlannerOptions::CollisionChecker toProto(core::CollisionCheckerKind checker) {
  switch (checker) {
    case core::CollisionCheckerKind::kSpheres:
      return pb::PlannerOptions::SPHERES;
    case core::CollisionCheckerKind::kExact:
      return pb::PlannerOptions::EXACT;
    case core::CollisionCheckerKind::kFootprint:
      return pb::PlannerOptions::FOOTPRINT;
  }
  return pb::PlannerOptions::COLLISION_CHECKER_UNSPECIFIED;
}

core::EdgeEvaluation fromProto(pb::PlannerOptions::EdgeEvaluation evaluation,
                               const std::string& field) {
  switch (evaluation) {
    case pb::PlannerOptions::EDGE_EVALUATION_UNSPECIFIED:
      return core::PlannerOptions{}.edge_evaluation;
    case pb::PlannerOptions::EAGER:
      return core::EdgeEvaluation::kEager;
    case pb::PlannerOptions::LAZY:
      return core::EdgeEvaluation::kLazy;
    default:
      unknownEnum(field, evaluation);
  }
}

pb::PlannerOptions::EdgeEvaluation toProto(core::EdgeEvaluation evaluation) {
  switch (evaluation) {
    case core::EdgeEvaluation::kEager:
      return pb::PlannerOptions::EAGER;
    case core::EdgeEvaluation::kLazy:
      return pb::PlannerOptions::LAZY;
  }
  return pb::PlannerOptions::EDGE_EVALUATION_UNSPECIFIED;
}

core::PlannerOptions fromProto(const pb::PlannerOptions& p) {
  core::PlannerOptions o;
  if (p.has_time_budget()) o.time_budget = p.time_budget();
  o.max_iterations = p.max_iterations();
  if (p.has_seed()) o.seed = p.seed();
  if (p.sampler().has_goal()) o.sampler.goal = p.sampler().goal();
  if (p.sampler().has_uniform()) o.sampler.uniform = p.sampler().uniform();
  if (p.sampler().has_camera()) o.sampler.camera = p.sampler().camera();
  if (p.sampler().has_tree()) o.sampler.tree = p.sampler().tree();
  o.sampler.start_views = p.sampler().start_views();
  o.connection = fromProto(p.connection(), "planner.connection");
  if (p.has_gamma_factor()) o.gamma_factor = p.gamma_factor();
  o.max_connection_radius = p.max_connection_radius();
  if (p.has_collision_resolution()) o.collision_resolution = p.collision_resolution();
  o.safety_margin = p.safety_margin();
  o.cost.dimension_weights = doubles(p.cost().dimension_weights());
  o.cost.observation = p.cost().observation();
  o.max_vertices = p.max_vertices();
  o.max_memory_mb = p.max_memory_mb();
  if (p.has_shortcut_rounds()) o.shortcut_rounds = p.shortcut_rounds();
  o.stop_at_first_complete = p.stop_at_first_complete();
  o.observation_model = fromProto(p.observation_model(), "planner.observation_model");
  o.collision_checker = fromProto(p.collision_checker(), "planner.collision_checker");
  o.edge_evaluation = fromProto(p.edge_evaluation(), "planner.edge_evaluation");
  return o;
}

void toProto(const core::PlannerOptions& o, pb::PlannerOptions* out) {
  out->set_time_budget(o.time_budget);
  out->set_max_iterations(o.max_iterations);
  out->set_seed(o.seed);
  out->mutable_sampler()->set_goal(o.sampler.goal);
  out->mutable_sampler()->set_uniform(o.sampler.uniform);
  out->mutable_sampler()->set_camera(o.sampler.camera);
  out->mutable_sampler()->set_tree(o.sampler.tree);
  out->mutable_sampler()->set_start_views(o.sampler.start_views);
  out->set_connection(toProto(o.connection));
  out->set_gamma_factor(o.gamma_factor);
  out->set_max_connection_radius(o.max_connection_radius);
  out->set_collision_resolution(o.collision_resolution);
  out->set_safety_margin(o.safety_margin);
  setDoubles(o.cost.dimension_weights, out->mutable_cost()->mutable_dimension_weights());
  out->mutable_cost()->set_observation(o.cost.observation);
  out->set_max_vertices(o.max_vertices);
  out->set_max_memory_mb(o.max_memory_mb);
  out->set_shortcut_rounds(o.shortcut_rounds);
  out->set_stop_at_first_complete(o.stop_at_first_complete);
  out->set_observation_model(toProto(o.observation_model));
  out->set_collision_checker(toProto(o.collision_checker));
  out->set_edge_evaluation(toProto(o.edge_evaluation));
}

}  // namespace

core::Scene sceneFromProto(const pb::Scene& proto) {
  core::Scene scene;
  scene.id = proto.id();
  scene.description = proto.description();
  scene.robot = fromProto(proto.robot());
  for (int i = 0; i < proto.obstacles_size(); ++i) {
    scene.obstacles.push_back(fromProto(proto.obstacles(i), fieldItem("obstacles", i)));
  }
  for (int i = 0; i < proto.objects_size(); ++i) {
    scene.objects.push_back(fromProto(proto.objects(i), fieldItem("objects", i)));
  }
  scene.hypotheses = fromProto(proto.hypotheses());
  scene.start = doubles(proto.start());
  for (int i = 0; i < proto.goals_size(); ++i) {
    scene.goals.push_back(fromProto(proto.goals(i), fieldItem("goals", i)));
  }
  scene.planner = fromProto(proto.planner());
  return scene;
}

pb::Scene sceneToProto(const core::Scene& scene) {
  pb::Scene proto;
  proto.set_id(scene.id);
  proto.set_description(scene.description);
  toProto(scene.robot, proto.mutable_robot());
  for (const core::Solid& solid : scene.obstacles) toProto(solid, proto.add_obstacles());
  for (const core::UncertainObject& object : scene.objects) toProto(object, proto.add_objects());
  toProto(scene.hypotheses, proto.mutable_hypotheses());
  setDoubles(scene.start, proto.mutable_start());
  for (const core::Goal& goal : scene.goals) toProto(goal, proto.add_goals());
  toProto(scene.planner, proto.mutable_planner());
  return proto;
}

}  // namespace pto::io
