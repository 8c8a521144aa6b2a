# pto::core — the planning library. Depends on OMPL, FCL, Eigen, spdlog and (PTO_WITH_OSMESA) OSMesa.
add_library(pto_core
  arm_model.cc
  belief_solver.cc
  collision_world.cc
  configuration_space.cc
  fcl_geometry.cc
  geometric_observation_model.cc
  hypothesis_set.cc
  hypothesis_space.cc
  inverse_kinematics.cc
  kinematic_chain.cc
  log.cc
  observation_model.cc
  path_tree.cc
  path_tree_extractor.cc
  planner.cc
  png_writer.cc
  problem.cc
  ray_caster.cc
  roadmap.cc
  sampler.cc
  scene.cc
  scene_validator.cc
  self_collision.cc
  shortcutter.cc
  tree_checker.cc
)
add_library(pto::core ALIAS pto_core)
target_include_directories(pto_core PUBLIC $<BUILD_INTERFACE:${PTO_INCLUDE_TREE}>)
target_include_directories(pto_core SYSTEM PUBLIC ${OMPL_INCLUDE_DIRS})
target_link_libraries(pto_core
  PUBLIC Eigen3::Eigen ${OMPL_LIBRARIES} Threads::Threads
  PRIVATE fcl spdlog::spdlog pto::build_flags)
# URDF parsing (kinematic_chain.cc) only; no urdfdom types in core's headers.
target_link_libraries(pto_core PRIVATE urdfdom::urdfdom_model)
if(PTO_WITH_OSMESA)
  target_sources(pto_core PRIVATE rendered_observation_model.cc)
  target_link_libraries(pto_core PRIVATE PkgConfig::OSMESA)
  target_compile_definitions(pto_core PRIVATE PTO_WITH_OSMESA=1)
endif()

if(PTO_BUILD_TESTS)
  set(PTO_CORE_RENDERED_TESTS "")
  if(PTO_WITH_OSMESA)
    set(PTO_CORE_RENDERED_TESTS rendered_observation_model_test.cc)
  endif()
  pto_add_test(NAME pto_core_test LABEL unit
    SOURCES
      ${PTO_CORE_RENDERED_TESTS}
      arm_planning_test.cc
      belief_solver_test.cc
      collision_world_test.cc
      configuration_space_test.cc
      geometric_observation_model_test.cc
      hypothesis_set_test.cc
      hypothesis_space_test.cc
      inverse_kinematics_test.cc
      kinematic_chain_test.cc
      planner_test.cc
      ray_caster_test.cc
      sampler_test.cc
      scene_validator_test.cc
      self_collision_test.cc
      test_scenes.cc
    LIBS pto::core fcl)
endif()
