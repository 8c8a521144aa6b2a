# pto::core — the planning library. Depends on OMPL, FCL, Eigen, spdlog and (PTO_WITH_OSMESA, through
# pto_core_render) OSMesa.
# Its folders are its layers (docs/architecture.md): base <- world <- robot <- collision, sensing
# <- planning. testing/ is not part of it: pto::core_testing holds the test oracles.
# pto::core_base — core/base's header-only part (errors.h, field_path.h, limits.h, check.h): the
# typed input error and field paths, for the wire-level I/O (pto::io_wire) and the client side,
# which do not link the engine.
add_library(pto_core_base INTERFACE)
add_library(pto::core_base ALIAS pto_core_base)
target_include_directories(pto_core_base INTERFACE $<BUILD_INTERFACE:${PTO_INCLUDE_TREE}>)

add_library(pto_core
  base/log.cc
  world/hypothesis_set.cc
  world/hypothesis_space.cc
  world/scene.cc
  world/scene_validator.cc
  world/start_knowledge.cc
  robot/arm_model.cc
  robot/camera_ik.cc
  robot/car_model.cc
  robot/configuration_space.cc
  robot/kinematic_chain.cc
  robot/mobile_manipulator_model.cc
  robot/planar_body_model.cc
  robot/robot_model.cc
  robot/robot_model_factory.cc
  robot/self_collision.cc
  collision/collision_checker.cc
  collision/collision_world.cc
  collision/footprint_checker.cc
  collision/fcl_geometry.cc
  collision/sphere_checker.cc
  collision/sphere_kernels.cc
  collision/sphere_model.cc
  collision/sphere_world.cc
  sensing/ray_cast_observation_model.cc
  sensing/observation_model.cc
  sensing/observation_model_factory.cc
  sensing/ray_caster.cc
  sensing/sensor_pose.cc
  planning/belief_bound.cc
  planning/belief_solver.cc
  planning/goal_blockage.cc
  planning/change_region.cc
  planning/path_tree.cc
  planning/path_tree_extractor.cc
  planning/planner.cc
  planning/problem.cc
  planning/roadmap.cc
  planning/roadmap_snapshot.cc
  planning/sampler.cc
  planning/shortcutter.cc
  planning/stop_rule.cc
)
add_library(pto::core ALIAS pto_core)
target_include_directories(pto_core PUBLIC $<BUILD_INTERFACE:${PTO_INCLUDE_TREE}>)
target_include_directories(pto_core SYSTEM PUBLIC ${OMPL_INCLUDE_DIRS})
target_link_libraries(pto_core
  PUBLIC pto::core_base Eigen3::Eigen ${OMPL_LIBRARIES} Threads::Threads
  PRIVATE fcl spdlog::spdlog hwy::hwy pto::build_flags)
# URDF parsing (kinematic_chain.cc) only; no urdfdom types in core's headers.
target_link_libraries(pto_core PRIVATE urdfdom::urdfdom_model)
# pto_core_render — the rendered camera (OSMesa) behind makeRenderedObservationModel
# (sensing/rendered_observation_model_factory.h), as Drake keeps render_gl: the only sources that
# see GL. Without OSMesa the factory throws (rendered_observation_model_unavailable.cc). An object
# library, so its objects go into pto_core's archive (it uses core and core's factory uses it).
if(PTO_WITH_OSMESA)
  add_library(pto_core_render OBJECT
    sensing/rendered_observation_model.cc
    sensing/rendered_observation_model_factory.cc)
  target_link_libraries(pto_core_render PUBLIC PkgConfig::OSMESA)
else()
  add_library(pto_core_render OBJECT sensing/rendered_observation_model_unavailable.cc)
endif()
target_include_directories(pto_core_render PRIVATE $<BUILD_INTERFACE:${PTO_INCLUDE_TREE}>)
target_link_libraries(pto_core_render PRIVATE Eigen3::Eigen pto::build_flags)
target_link_libraries(pto_core PRIVATE pto_core_render)

# pto::core_testing — independent oracles and fixtures for tests, benchmarks and result validation:
# the exact tree checker and its collision oracle (ReferenceCollision), the built-in test scenes, a
# PNG writer for test artefacts. Not installed
# with the client package; nothing in pto_core depends on it.
add_library(pto_core_testing
  testing/checker_agreement.cc
  testing/png_writer.cc
  testing/reference_collision.cc
  testing/test_scenes.cc
  testing/tree_checker.cc
)
add_library(pto::core_testing ALIAS pto_core_testing)
target_link_libraries(pto_core_testing
  PUBLIC pto::core
  PRIVATE pto::io_files fcl pto::build_flags)
# test_scenes.cc reads the shipped URDF from the source tree.
target_compile_definitions(pto_core_testing PRIVATE PTO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

if(PTO_BUILD_TESTS)
  set(PTO_CORE_RENDERED_TESTS "")
  if(PTO_WITH_OSMESA)
    set(PTO_CORE_RENDERED_TESTS sensing/rendered_observation_model_test.cc)
  endif()
  pto_add_test(NAME pto_core_test LABEL unit
    SOURCES
      ${PTO_CORE_RENDERED_TESTS}
      world/hypothesis_set_test.cc
      world/hypothesis_space_test.cc
      world/scene_validator_test.cc
      robot/camera_ik_test.cc
      robot/configuration_space_test.cc
      robot/kinematic_chain_test.cc
      robot/robot_model_test.cc
      robot/self_collision_test.cc
      collision/collision_world_test.cc
      collision/footprint_checker_test.cc
      collision/sphere_checker_test.cc
      collision/sphere_model_test.cc
      sensing/ray_cast_observation_model_test.cc
      sensing/ray_caster_test.cc
      planning/arm_planning_test.cc
      planning/belief_solver_test.cc
      planning/goal_blockage_test.cc
      planning/planner_test.cc
      planning/replan_test.cc
      planning/roadmap_snapshot_test.cc
      planning/sampler_test.cc
      planning/stop_rule_test.cc
      testing/tree_checker_test.cc
    LIBS pto::core pto::core_testing fcl)
endif()
