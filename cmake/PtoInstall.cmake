# `cmake --install BUILD --prefix DIR` installs the binaries (pto-server, pto, pto-plan) and the
# client library as a CMake package: another project does
#   find_package(pto CONFIG REQUIRED)
#   target_link_libraries(app PRIVATE pto::client)
# and gets pto::client with the generated proto code (pto::proto messages, pto::proto_grpc services)
# and the whole-file read it uses (pto::io_files); its dependencies (Protobuf, gRPC) are found by
# ptoConfig.cmake. The engine (pto::core) and the server are not installed as
# libraries: clients never link them.
include(CMakePackageConfigHelpers)

set(PTO_CMAKE_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/pto")

install(TARGETS pto-server pto pto-plan RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS pto_client pto_proto pto_proto_grpc pto_io_files EXPORT ptoTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES
  "${CMAKE_SOURCE_DIR}/client/connection_options.h"
  "${CMAKE_SOURCE_DIR}/client/pto_client.h"
  DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/pto/client")
# The generated headers: pto/v1/*.pb.h, *.grpc.pb.h and grpc/health/v1/*.
install(DIRECTORY "${CMAKE_BINARY_DIR}/proto/gen/" DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}"
  FILES_MATCHING PATTERN "*.h")
install(EXPORT ptoTargets NAMESPACE pto:: DESTINATION "${PTO_CMAKE_INSTALL_DIR}")

configure_package_config_file("${CMAKE_SOURCE_DIR}/cmake/ptoConfig.cmake.in"
  "${CMAKE_BINARY_DIR}/ptoConfig.cmake" INSTALL_DESTINATION "${PTO_CMAKE_INSTALL_DIR}")
write_basic_package_version_file("${CMAKE_BINARY_DIR}/ptoConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_BINARY_DIR}/ptoConfig.cmake" "${CMAKE_BINARY_DIR}/ptoConfigVersion.cmake"
  DESTINATION "${PTO_CMAKE_INSTALL_DIR}")
