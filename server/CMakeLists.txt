# pto::server — the service side: conversion between the wire schema and core, scene files.
add_library(pto_server
  job_manager.cc
  scene_conversion.cc
  scene_file.cc
)
add_library(pto::server ALIAS pto_server)
target_link_libraries(pto_server
  PUBLIC pto::core pto::proto
  PRIVATE pto::build_flags)

# ---- Executables ---------------------------------------------------------------------------------
# pto-plan: plan one scene file in-process and print the path tree.
add_executable(pto-plan pto_plan_main.cc)
target_link_libraries(pto-plan PRIVATE pto::server pto::build_flags)

if(PTO_BUILD_TESTS)
  pto_add_test(NAME pto_server_test LABEL unit
    SOURCES
      job_manager_test.cc
      scene_conversion_test.cc
      scene_file_test.cc
    LIBS pto::server)
endif()
