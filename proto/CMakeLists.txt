# The wire schema (package pto.v1) and the code protoc generates from it, as two targets:
#   pto::proto       the messages of every proto (libprotobuf only): what reads and writes scene and
#                    path-tree files (pto::io_wire, pto::io) needs, without gRPC;
#   pto::proto_grpc  the services' stubs and bases (*.grpc.pb.*) and the grpc.health.v1 client
#                    (gRPC): the server and the client library.
#
# Scene files on disk are the proto's JSON mapping, so this is also the scene file format
# (docs/scene-format.md). Generated code is not the project's own: it is compiled without
# pto::warnings, and its include folder is a SYSTEM include for consumers, so its headers do not
# trip the project's warnings.

# Messages only: protoc generates *.pb.h / *.pb.cc.
set(PTO_PROTO_MESSAGE_FILES
  pto/v1/scene.proto
  pto/v1/path_tree.proto
)
# Protos that declare services: the gRPC plugin also generates *.grpc.pb.h / *.grpc.pb.cc for
# these. List a service proto here (and only here) when it is added, e.g. pto/v1/planner.proto.
set(PTO_GRPC_SERVICE_PROTO_FILES
  pto/v1/planner_service.proto
  pto/v1/scene_service.proto
)

set(PTO_PROTO_GEN_DIR "${CMAKE_CURRENT_BINARY_DIR}/gen")
file(MAKE_DIRECTORY "${PTO_PROTO_GEN_DIR}")

add_library(pto_proto)
add_library(pto::proto ALIAS pto_proto)

# Output paths follow the proto paths relative to this folder: pto/v1/scene.proto is included as
# "pto/v1/scene.pb.h".
protobuf_generate(TARGET pto_proto LANGUAGE cpp
  PROTOS ${PTO_PROTO_MESSAGE_FILES} ${PTO_GRPC_SERVICE_PROTO_FILES}
  IMPORT_DIRS "${CMAKE_CURRENT_SOURCE_DIR}"
  PROTOC_OUT_DIR "${PTO_PROTO_GEN_DIR}")

target_include_directories(pto_proto SYSTEM PUBLIC "$<BUILD_INTERFACE:${PTO_PROTO_GEN_DIR}>"
  "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
target_link_libraries(pto_proto PUBLIC protobuf::libprotobuf PRIVATE $<BUILD_INTERFACE:pto::sanitizers>)
set_target_properties(pto_proto PROPERTIES EXPORT_NAME proto)

if(PTO_GRPC_SERVICE_PROTO_FILES)
  add_library(pto_proto_grpc)
  add_library(pto::proto_grpc ALIAS pto_proto_grpc)
  get_target_property(PTO_GRPC_CPP_PLUGIN gRPC::grpc_cpp_plugin LOCATION)
  protobuf_generate(TARGET pto_proto_grpc LANGUAGE grpc
    PROTOS ${PTO_GRPC_SERVICE_PROTO_FILES}
    IMPORT_DIRS "${CMAKE_CURRENT_SOURCE_DIR}"
    PROTOC_OUT_DIR "${PTO_PROTO_GEN_DIR}"
    GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
    PLUGIN "protoc-gen-grpc=${PTO_GRPC_CPP_PLUGIN}")
  target_link_libraries(pto_proto_grpc PUBLIC pto_proto gRPC::grpc++
    PRIVATE $<BUILD_INTERFACE:pto::sanitizers>)
  set_target_properties(pto_proto_grpc PROPERTIES EXPORT_NAME proto_grpc)

  # The standard health service's client stub (grpc.health.v1, from Debian's grpc-proto), for
  # clients and tests; the server side is gRPC's own default health service. (Reflection's
  # generated code ships inside libgrpc++_reflection and must not be generated a second time.)
  set(PTO_GRPC_PROTO_DIR "/usr/share/grpc-proto")
  if(NOT EXISTS "${PTO_GRPC_PROTO_DIR}/grpc/health/v1/health.proto")
    message(FATAL_ERROR "grpc/health/v1/health.proto not found in ${PTO_GRPC_PROTO_DIR}: "
                        "install Debian's grpc-proto (scripts/install-deps.sh)")
  endif()
  # (protobuf_generate places outputs relative to this source folder, so it cannot take a proto
  # from outside it: protoc runs directly.)
  set(PTO_HEALTH_OUT
    "${PTO_PROTO_GEN_DIR}/grpc/health/v1/health.pb.h"
    "${PTO_PROTO_GEN_DIR}/grpc/health/v1/health.pb.cc"
    "${PTO_PROTO_GEN_DIR}/grpc/health/v1/health.grpc.pb.h"
    "${PTO_PROTO_GEN_DIR}/grpc/health/v1/health.grpc.pb.cc")
  add_custom_command(
    OUTPUT ${PTO_HEALTH_OUT}
    COMMAND protobuf::protoc
      --cpp_out "${PTO_PROTO_GEN_DIR}"
      --grpc_out "${PTO_PROTO_GEN_DIR}"
      "--plugin=protoc-gen-grpc=${PTO_GRPC_CPP_PLUGIN}"
      -I "${PTO_GRPC_PROTO_DIR}"
      grpc/health/v1/health.proto
    DEPENDS "${PTO_GRPC_PROTO_DIR}/grpc/health/v1/health.proto" protobuf::protoc
    COMMENT "Generating the grpc.health.v1 client code"
    VERBATIM)
  target_sources(pto_proto_grpc PRIVATE ${PTO_HEALTH_OUT})
endif()
