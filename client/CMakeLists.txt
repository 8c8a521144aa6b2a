# pto::client — the client side: depends on the wire schema (pto::proto, pto::proto_grpc) and the
# wire-level I/O (pto::io_wire, pto::io_files), never on pto::core or pto::server, so the CLI does
# not link the planner.

# Cairo (Debian: libcairo2-dev) has a pkg-config file and no CMake config.
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

# pto::picture — top-down pictures of a scene and a path tree (SVG, PNG).
add_library(pto_picture
  picture_labels.cc
  picture_layout.cc
  picture_model.cc
  tree_picture.cc
)
add_library(pto::picture ALIAS pto_picture)
target_include_directories(pto_picture PUBLIC $<BUILD_INTERFACE:${PTO_INCLUDE_TREE}>)
target_link_libraries(pto_picture
  PUBLIC pto::proto
  PRIVATE pto::core_base PkgConfig::CAIRO pto::build_flags)

# pto::client — the client library: a channel and one method per call of both services.
add_library(pto_client
  connection_options.cc
  pto_client.cc
)
add_library(pto::client ALIAS pto_client)
target_include_directories(pto_client PUBLIC
  $<BUILD_INTERFACE:${PTO_INCLUDE_TREE}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pto_client
  PUBLIC pto::proto_grpc
  PRIVATE pto::io_files $<BUILD_INTERFACE:pto::build_flags>)
set_target_properties(pto_client PROPERTIES EXPORT_NAME client)

# pto — the command line client (pto --help; docs/cli.md).
add_executable(pto
  cli.cc
  pto_cli_main.cc
)
target_link_libraries(pto PRIVATE pto::client pto::picture pto::io_wire pto::io_files pto::build_flags)

# The README's task-layer example, built so that it keeps compiling.
add_executable(pto-example-task-layer examples/task_layer.cc)
target_link_libraries(pto-example-task-layer PRIVATE pto::client pto::build_flags)

if(PTO_BUILD_TESTS)
  # The test decodes the PNGs it writes with cairo.
  pto_add_test(NAME pto_picture_test LABEL unit
    SOURCES tree_picture_test.cc
    LIBS pto::picture PkgConfig::CAIRO)
  # The client library against real PtoServers on loopback ports.
  pto_add_test(NAME pto_client_test LABEL integration TIMEOUT 120
    SOURCES pto_client_test.cc
    LIBS pto::client pto::server pto::io_files)
endif()
