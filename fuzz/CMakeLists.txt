# Fuzz targets (docs/fuzzing.md). Each target is a libFuzzer entry point, LLVMFuzzerTestOneInput.
# With PTO_FUZZ_LIBFUZZER (clang, preset "fuzz") they link libFuzzer; otherwise they link
# fuzz_driver.cc, which runs the seed corpus and a fixed number of deterministic mutations, and the
# test suite runs each that way.
set(PTO_FUZZ_TARGETS scene_json_fuzz scene_proto_fuzz plan_request_fuzz)
set(PTO_FUZZ_TEST_MUTATIONS 2000 CACHE STRING "Mutations each fuzz target runs in the test suite")

# Each reads scenes through pto::io only; plan_request_fuzz also needs the server's request
# resolution (pto::server), which returns gRPC statuses, so it alone links gRPC.
set(PTO_FUZZ_LIBS_scene_json_fuzz pto::io)
set(PTO_FUZZ_LIBS_scene_proto_fuzz pto::io)
set(PTO_FUZZ_LIBS_plan_request_fuzz pto::server)
foreach(target IN LISTS PTO_FUZZ_TARGETS)
  add_executable(${target} ${target}.cc)
  target_link_libraries(${target} PRIVATE ${PTO_FUZZ_LIBS_${target}} pto::build_flags)
  target_compile_definitions(${target} PRIVATE PTO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  if(PTO_FUZZ_LIBFUZZER)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(${target} PRIVATE fuzz_driver.cc)
    if(PTO_BUILD_TESTS)
      # Not a GoogleTest executable, so add_test rather than pto_add_test; same label and timeout.
      string(REPLACE "_fuzz" "" corpus ${target})
      add_test(NAME Fuzz.${target}
        COMMAND ${target} "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus}" ${PTO_FUZZ_TEST_MUTATIONS})
      set_tests_properties(Fuzz.${target} PROPERTIES LABELS unit TIMEOUT 120)
    endif()
  endif()
endforeach()

# Regenerates corpus/*/ from scenes/ (run by hand; the output is committed).
add_executable(pto-fuzz-corpus make_corpus.cc)
target_link_libraries(pto-fuzz-corpus PRIVATE pto::io pto::build_flags)
