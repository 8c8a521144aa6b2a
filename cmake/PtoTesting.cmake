# pto_add_test(NAME name SOURCES a_test.cc ... LIBS lib ... LABEL unit|integration [TIMEOUT s])
# One GoogleTest executable; each test case becomes a CTest test carrying the label.
function(pto_add_test)
  cmake_parse_arguments(ARG "" "NAME;LABEL;TIMEOUT" "SOURCES;LIBS" ${ARGN})
  if(NOT ARG_LABEL)
    message(FATAL_ERROR "pto_add_test(${ARG_NAME}): LABEL unit or integration is required")
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main
    pto::build_flags)
  target_compile_definitions(${ARG_NAME} PRIVATE PTO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${ARG_NAME}
    PROPERTIES LABELS ${ARG_LABEL} TIMEOUT ${ARG_TIMEOUT}
    DISCOVERY_TIMEOUT 60)
endfunction()
