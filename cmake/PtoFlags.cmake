# Compiler flags as INTERFACE targets, linked PRIVATE by the project's own targets.
add_library(pto_warnings INTERFACE)
target_compile_options(pto_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
  -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wnull-dereference)
if(PTO_WERROR)
  target_compile_options(pto_warnings INTERFACE -Werror)
endif()
add_library(pto::warnings ALIAS pto_warnings)

add_library(pto_sanitizers INTERFACE)
if(PTO_SANITIZE)
  target_compile_options(pto_sanitizers INTERFACE -fsanitize=${PTO_SANITIZE} -fno-omit-frame-pointer
    -fno-sanitize-recover=all)
  target_link_options(pto_sanitizers INTERFACE -fsanitize=${PTO_SANITIZE})
endif()
add_library(pto::sanitizers ALIAS pto_sanitizers)

# Everything the project's own code links privately.
add_library(pto_build_flags INTERFACE)
target_link_libraries(pto_build_flags INTERFACE pto_warnings pto_sanitizers)
add_library(pto::build_flags ALIAS pto_build_flags)
