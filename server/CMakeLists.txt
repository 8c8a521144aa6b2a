# pto::server — the service side: the scene registry and its gRPC service, the job manager and the
# planner service. Conversion between the wire schema and core and scene files are pto::io (io/).
add_library(pto_server
  atomic_file.cc
  bearer_auth.cc
  file_scene_registry.cc
  in_memory_scene_registry.cc
  job_conversion.cc
  job_manager.cc
  job_stream.cc
  metrics.cc
  plan_request.cc
  request_limits.cc
  roadmap_cache.cc
  roadmap_store.cc
  planner_service.cc
  postgres_connection.cc
  postgres_job_store.cc
  postgres_scene_registry.cc
  remote_job_stream.cc
  pto_server.cc
  reflection_guard.cc
  scene_diff.cc
  scene_index.cc
  scene_registry.cc
  scene_service.cc
  server_options.cc
  status_mapping.cc
)
add_library(pto::server ALIAS pto_server)
include(web/web.cmake)  # the web view (server/web): sources, embedded page, its test
target_compile_definitions(pto_server PRIVATE PTO_VERSION="${PROJECT_VERSION}")
target_link_libraries(pto_server
  PUBLIC pto::core pto::io pto::proto_grpc
  PRIVATE pto::io_files OpenSSL::Crypto PostgreSQL::PostgreSQL gRPC::grpc++_reflection httplib::httplib pto::build_flags)

# ---- Executables ---------------------------------------------------------------------------------
# pto-server: the planning service (flags: pto-server --help).
add_executable(pto-server pto_server_main.cc)
target_link_libraries(pto-server PRIVATE pto::server pto::build_flags)

if(PTO_BUILD_TESTS)
  # Test support: a throwaway PostgreSQL cluster (not shipped).
  add_library(pto_server_testing STATIC testing/postgres_cluster.cc)
  target_link_libraries(pto_server_testing PUBLIC pto::server PRIVATE pto::build_flags)
  pto_add_test(NAME pto_server_test LABEL unit
    SOURCES
      bearer_auth_test.cc
      file_scene_registry_test.cc
      job_manager_test.cc
      metrics_test.cc
      roadmap_cache_test.cc
      roadmap_store_test.cc
      scene_service_test.cc
      server_options_test.cc
    LIBS pto::server pto_server_testing httplib::httplib)
  # PlannerService and the whole PtoServer on loopback ports: plans, streams, TLS, tokens.
  pto_add_test(NAME pto_service_test LABEL integration TIMEOUT 300
    SOURCES
      planner_service_test.cc
    LIBS pto::server pto_server_testing pto::core_testing)
endif()
