# Integration tests: the shipped scene files through the conversion layer and the engine.
set(PTO_SCENES_RENDERED_TESTS "")
if(PTO_WITH_OSMESA)
  set(PTO_SCENES_RENDERED_TESTS observation_models_agreement_test.cc)
endif()
pto_add_test(NAME pto_scenes_test LABEL integration TIMEOUT 600
  SOURCES shipped_scenes_test.cc ${PTO_SCENES_RENDERED_TESTS}
  LIBS pto::io pto::core_testing)

# The sphere checker against FCL on every shipped scene (PTO_AGREEMENT_SCALE=50: the full counts).
pto_add_test(NAME pto_sphere_agreement_test LABEL integration TIMEOUT 600
  SOURCES sphere_agreement_test.cc
  LIBS pto::io pto::core_testing)

# The pto-server binary as a process: port 0, data directory, SIGTERM, restart.
pto_add_test(NAME pto_server_process_test LABEL integration TIMEOUT 300
  SOURCES server_process_test.cc server_process.cc
  LIBS pto::server pto::core_testing)
target_compile_definitions(pto_server_process_test PRIVATE
  PTO_SERVER_BINARY="$<TARGET_FILE:pto-server>")
add_dependencies(pto_server_process_test pto-server)

# The pto CLI against a pto-server process: every command and exit code.
pto_add_test(NAME pto_cli_test LABEL integration TIMEOUT 300
  SOURCES cli_test.cc server_process.cc
  LIBS pto::proto pto::io_files)
target_compile_definitions(pto_cli_test PRIVATE
  PTO_SERVER_BINARY="$<TARGET_FILE:pto-server>" PTO_CLI_BINARY="$<TARGET_FILE:pto>")
add_dependencies(pto_cli_test pto-server pto)

# The installed CMake package (find_package(pto), pto::client) used by a project outside.
add_test(NAME InstalledPackage.BuildsAConsumer
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/install_consumer_test.sh" "${CMAKE_BINARY_DIR}" "${CMAKE_SOURCE_DIR}")
set_tests_properties(InstalledPackage.BuildsAConsumer PROPERTIES LABELS integration TIMEOUT 300)

# The container image (deploy/build-image.sh) run with podman and driven by the host's CLI;
# skipped (exit 77) where podman is missing or cannot run a container.
add_test(NAME Container.ImageServesTheCli
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/container_test.sh" "${CMAKE_BINARY_DIR}" "${CMAKE_SOURCE_DIR}")
set_tests_properties(Container.ImageServesTheCli PROPERTIES
  LABELS integration TIMEOUT 600 SKIP_RETURN_CODE 77)

# deploy/'s Kubernetes manifests and compose files checked against each other and pto-server's
# flags (no cluster runs here; python3-yaml).
add_test(NAME Deploy.ManifestsAreConsistent
  COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/deploy_manifests_test.py"
          "${CMAKE_SOURCE_DIR}" "$<TARGET_FILE:pto-server>")
set_tests_properties(Deploy.ManifestsAreConsistent PROPERTIES LABELS integration TIMEOUT 60)
# Three pto-server replicas on one throwaway PostgreSQL cluster (postgresql-15): shared scenes
# and jobs, SIGKILL of a job's owner, kills and restarts under many jobs, the database restarted.
pto_add_test(NAME pto_replicas_test LABEL integration TIMEOUT 300
  SOURCES replicas_test.cc server_process.cc
  LIBS pto::server pto_server_testing pto::client pto::core_testing httplib::httplib)
target_compile_definitions(pto_replicas_test PRIVATE PTO_SERVER_BINARY="$<TARGET_FILE:pto-server>")
add_dependencies(pto_replicas_test pto-server)

# Faults around a pto-server process: killed clients, SIGKILL during scene writes, many streams.
pto_add_test(NAME pto_fault_test LABEL integration TIMEOUT 300
  SOURCES fault_test.cc server_process.cc
  LIBS pto::server)
target_compile_definitions(pto_fault_test PRIVATE
  PTO_SERVER_BINARY="$<TARGET_FILE:pto-server>" PTO_CLI_BINARY="$<TARGET_FILE:pto>")
add_dependencies(pto_fault_test pto-server pto)

# Bad input through the server's entry points: each rejected quickly, naming the field
# (docs/bad-inputs.md); and an over-size message against a pto-server process.
pto_add_test(NAME pto_bad_input_test LABEL integration TIMEOUT 300
  SOURCES bad_input_test.cc server_process.cc
  LIBS pto::server)
target_compile_definitions(pto_bad_input_test PRIVATE
  PTO_SERVER_BINARY="$<TARGET_FILE:pto-server>" PTO_CLI_BINARY="$<TARGET_FILE:pto>")
add_dependencies(pto_bad_input_test pto-server pto)

# The binaries that only read scene files and plan link no gRPC (pto::io, not pto::server); pto-server,
# which does, is the reference that shows the check sees it.
set(PTO_NO_GRPC_BINARIES $<TARGET_FILE:pto-plan>)
if(PTO_BUILD_BENCH)
  list(APPEND PTO_NO_GRPC_BINARIES $<TARGET_FILE:pto-bench> $<TARGET_FILE:pto-core-benchmark>)
endif()
if(PTO_BUILD_FUZZ)
  list(APPEND PTO_NO_GRPC_BINARIES $<TARGET_FILE:scene_json_fuzz> $<TARGET_FILE:scene_proto_fuzz>
    $<TARGET_FILE:pto-fuzz-corpus>)
endif()
add_test(NAME Binaries.ReadingScenesLinksNoGrpc
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/no_grpc_test.sh" $<TARGET_FILE:pto-server>
    ${PTO_NO_GRPC_BINARIES})
set_tests_properties(Binaries.ReadingScenesLinksNoGrpc PROPERTIES LABELS unit TIMEOUT 60)
# The web view in a real browser: Debian's chromium headless through chromedriver and Selenium
# against a pto-server process (tests/web/web_view_browser_test.py); skipped (exit 77) only where
# chromium cannot start. Screenshots go to the build folder (web-view-artefacts/).
find_program(PTO_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT PTO_SYSTEM_PYTHON3)
  find_program(PTO_SYSTEM_PYTHON3 python3 REQUIRED)
endif()
add_test(NAME WebView.InARealBrowser
  COMMAND "${PTO_SYSTEM_PYTHON3}" "${CMAKE_CURRENT_SOURCE_DIR}/web/web_view_browser_test.py"
          "$<TARGET_FILE:pto-server>" "$<TARGET_FILE:pto>" "${CMAKE_SOURCE_DIR}"
          "${CMAKE_CURRENT_BINARY_DIR}/web-view-artefacts")
set_tests_properties(WebView.InARealBrowser PROPERTIES
  LABELS integration TIMEOUT 120 SKIP_RETURN_CODE 77)

# Planner::rebaseFrom on random edits of doors and warehouse against a cold build (issue 15).
pto_add_test(NAME pto_rebase_test LABEL integration TIMEOUT 300
  SOURCES roadmap_rebase_test.cc
  LIBS pto::io pto::core_testing)
