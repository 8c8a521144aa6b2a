# Benchmarks. pto-bench runs whole scenes through the engine; pto-core-benchmark holds the
# Google Benchmark micro-benchmarks of the hot paths (see docs/benchmarks.md).
find_package(benchmark REQUIRED)
# Cairo (Debian: libcairo2-dev) has a pkg-config file and no CMake config.
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

# pto-bench: scenes x configurations x seeds, each run in a forked child; writes a table, CSV, an
# OMPL benchmark log (bench_run, ompl_log) and cairo plots (plot).
add_executable(pto-bench pto_bench.cc bench_run.cc ompl_log.cc plot.cc)
target_compile_definitions(pto-bench PRIVATE PTO_VERSION="${PROJECT_VERSION}")
target_link_libraries(pto-bench PRIVATE pto::io PkgConfig::CAIRO pto::build_flags)

# pto-core-benchmark: core's hot paths (core_benchmark) next to the bare FCL and OSMesa costs
# they are compared with (limits_benchmark). Scene files are read through pto::io.
add_executable(pto-core-benchmark core_benchmark.cc limits_benchmark.cc collision_benchmark.cc
)
target_compile_definitions(pto-core-benchmark PRIVATE PTO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(pto-core-benchmark
  PRIVATE pto::core pto::core_testing pto::io fcl benchmark::benchmark pto::build_flags)
if(PTO_WITH_OSMESA)
  target_link_libraries(pto-core-benchmark PRIVATE PkgConfig::OSMESA)
  target_compile_definitions(pto-core-benchmark PRIVATE PTO_WITH_OSMESA=1)
endif()

# pto-service-bench: the planning service in-process on a loopback port against the engine alone
# (first complete tree, improvement delivery latency, small-job throughput).
add_executable(pto-service-bench service_overhead_bench.cc)
target_compile_definitions(pto-service-bench PRIVATE PTO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(pto-service-bench PRIVATE pto::server pto::build_flags)

# pto-soak-bench: one server under a long mixed load; resident memory every 10 s, GetJob and
# improvement delivery latency (issue 17).
add_executable(pto-soak-bench soak_bench.cc)
target_compile_definitions(pto-soak-bench PRIVATE PTO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(pto-soak-bench PRIVATE pto::server pto::io_wire pto::build_flags)

# pto-warm-bench: the roadmap cache and re-planning through an in-process server (issue 15).
add_executable(pto-warm-bench warm_replan_bench.cc)
target_compile_definitions(pto-warm-bench PRIVATE PTO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(pto-warm-bench PRIVATE pto::server pto::build_flags)

# pto-replicas-bench: replicas sharing jobs through a throwaway PostgreSQL cluster (issue 18):
# first-tree latency against the file registry, 1 versus 2 replicas, takeover after SIGKILL.
# Needs the test support library (the cluster), so it is built where tests are (dev preset).
if(TARGET pto_server_testing)
  add_executable(pto-replicas-bench replicas_bench.cc)
  target_compile_definitions(pto-replicas-bench PRIVATE PTO_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    PTO_SERVER_BINARY="$<TARGET_FILE:pto-server>")
  target_link_libraries(pto-replicas-bench PRIVATE pto::server pto_server_testing pto::build_flags)
  add_dependencies(pto-replicas-bench pto-server)
endif()
