# The schema's I/O (namespace pto::io), in three targets by what they may depend on:
#   pto::io_files  the one whole-file read (no dependencies; the client library uses it too);
#   pto::io_wire   scene files and JSON at the wire level: parse and print messages, inline the
#                  URDF file a scene names. Generated messages (libprotobuf) and core's header-only
#                  errors (pto::core_base), not the engine: the pto CLI links it;
#   pto::io        conversion between the wire schema and core (scenes; path trees) and scene files
#                  converted and validated: the server, pto-plan, pto-bench and the fuzz targets.
# None of them links gRPC (tests/CMakeLists.txt checks the binaries built on them).

add_library(pto_io_files read_file.cc)
add_library(pto::io_files ALIAS pto_io_files)
target_include_directories(pto_io_files PUBLIC
  $<BUILD_INTERFACE:${PTO_INCLUDE_TREE}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pto_io_files PRIVATE $<BUILD_INTERFACE:pto::build_flags>)
set_target_properties(pto_io_files PROPERTIES EXPORT_NAME io_files)

add_library(pto_io_wire
  json_message.cc
  scene_proto_file.cc
  sphere_file.cc
  urdf_file.cc
)
add_library(pto::io_wire ALIAS pto_io_wire)
target_link_libraries(pto_io_wire
  PUBLIC pto::proto pto::core_base
  PRIVATE pto::io_files pto::build_flags)

add_library(pto_io
  path_tree_conversion.cc
  roadmap_snapshot_file.cc
  scene_conversion.cc
  scene_file.cc
  start_knowledge_conversion.cc
)
add_library(pto::io ALIAS pto_io)
target_link_libraries(pto_io
  PUBLIC pto::core pto::io_wire
  PRIVATE pto::build_flags)

# pto-plan: plan one scene file in-process and print the path tree.
add_executable(pto-plan pto_plan_main.cc)
target_link_libraries(pto-plan PRIVATE pto::io pto::build_flags)

if(PTO_BUILD_TESTS)
  pto_add_test(NAME pto_io_test LABEL unit
    SOURCES
      json_message_test.cc
      path_tree_conversion_test.cc
      read_file_test.cc
      roadmap_snapshot_file_test.cc
      scene_conversion_test.cc
      scene_file_test.cc
      start_knowledge_conversion_test.cc
    LIBS pto::io pto::io_files pto::core_testing)
endif()
