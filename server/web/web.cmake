# The web view (server/web, included from server/CMakeLists.txt): its sources join pto_server,
# and its page (assets/) is embedded into a generated source at build time.
set(PTO_WEB_ASSETS index.html job.html app.css common.js draw.js list.js job.js)
set(PTO_WEB_ASSET_PATHS "")
foreach(asset IN LISTS PTO_WEB_ASSETS)
  list(APPEND PTO_WEB_ASSET_PATHS "${CMAKE_CURRENT_SOURCE_DIR}/web/assets/${asset}")
endforeach()
string(REPLACE ";" "," PTO_WEB_ASSET_LIST "${PTO_WEB_ASSETS}")
set(PTO_WEB_ASSETS_CC "${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc")
add_custom_command(
  OUTPUT "${PTO_WEB_ASSETS_CC}"
  COMMAND "${CMAKE_COMMAND}" "-DOUTPUT=${PTO_WEB_ASSETS_CC}"
          "-DASSET_DIR=${CMAKE_CURRENT_SOURCE_DIR}/web/assets" "-DASSETS=${PTO_WEB_ASSET_LIST}"
          -P "${CMAKE_CURRENT_SOURCE_DIR}/web/embed_assets.cmake"
  DEPENDS ${PTO_WEB_ASSET_PATHS} "${CMAKE_CURRENT_SOURCE_DIR}/web/embed_assets.cmake"
  COMMENT "Embedding the web view's page"
  VERBATIM)
target_sources(pto_server PRIVATE
  web/job_event_stream.cc
  web/web_api.cc
  web/web_view.cc
  "${PTO_WEB_ASSETS_CC}")

if(PTO_BUILD_TESTS)
  # The web view's endpoints over HTTP on loopback: JSON documents, limits, errors, tokens, SSE.
  pto_add_test(NAME pto_web_test LABEL integration TIMEOUT 120
    SOURCES web/web_view_test.cc
    LIBS pto::server httplib::httplib)
endif()
