# Headers sit beside their sources (core/world/scene.h, core/world/scene.cc) but are included with full
# paths (#include "pto/core/world/scene.h"). A small tree of links in the build folder maps one onto the other.
set(PTO_INCLUDE_TREE "${CMAKE_BINARY_DIR}/include")
file(MAKE_DIRECTORY "${PTO_INCLUDE_TREE}/pto")
foreach(part core io server client)
  if(NOT EXISTS "${PTO_INCLUDE_TREE}/pto/${part}")
    file(CREATE_LINK "${CMAKE_SOURCE_DIR}/${part}" "${PTO_INCLUDE_TREE}/pto/${part}" SYMBOLIC)
  endif()
endforeach()
