# Benchmarks. pto-bench runs whole scenes through the engine; pto-core-benchmark holds the
# Google Benchmark micro-benchmarks of the hot paths (see docs/benchmarks.md).
find_package(benchmark REQUIRED)

add_executable(pto-bench pto_bench.cc)
target_link_libraries(pto-bench PRIVATE pto::server pto::build_flags)

add_executable(pto-core-benchmark core_benchmark.cc ${CMAKE_SOURCE_DIR}/core/test_scenes.cc)
target_link_libraries(pto-core-benchmark PRIVATE pto::core benchmark::benchmark pto::build_flags)
