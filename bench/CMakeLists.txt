# Benchmarks. pto-bench runs whole scenes through the engine (see docs/benchmarks.md).
add_executable(pto-bench pto_bench.cc)
target_link_libraries(pto-bench PRIVATE pto::server pto::build_flags)
