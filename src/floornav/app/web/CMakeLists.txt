# floornav_web: the operator's web server (server.h), the sessions it serves (live_session.h,
# fake_session.h) and the page, built from web/ by scripts/build-web into ${CMAKE_BINARY_DIR}/web.
# Included from app/CMakeLists.txt before the app library, which links it.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPPHTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

set(FLOORNAV_WEB_DIR "${CMAKE_BINARY_DIR}/web")
floornav_add_library(web
  SOURCES server.cc api_handlers.cc json_views.cc fake_session.cc live_session.cc web_dir.cc
  DEPS floornav_core floornav_mapping floornav_sim floornav_nav
  PRIVATE_DEPS floornav_core_io PkgConfig::CPPHTTPLIB nlohmann_json::nlohmann_json opencv_imgcodecs)
target_compile_definitions(floornav_web PRIVATE FLOORNAV_DEFAULT_WEB_DIR="${FLOORNAV_WEB_DIR}")
set(FLOORNAV_APP_DEPS ${FLOORNAV_APP_DEPS} floornav_web PARENT_SCOPE)

floornav_add_test(web_server_test DEPS floornav_web PkgConfig::CPPHTTPLIB nlohmann_json::nlohmann_json)
floornav_add_test(json_views_test DEPS floornav_web nlohmann_json::nlohmann_json)

# The page: built with the project's own npm packages (web/package-lock.json); not in the
# sanitizer build, which has no browser test.
find_program(FLOORNAV_NODE node)
find_program(FLOORNAV_NPM npm)
if(FLOORNAV_NODE AND FLOORNAV_NPM AND NOT FLOORNAV_SANITIZE)
  set(FLOORNAV_WEB_SOURCES)
  foreach(file api.js index.html main.js map2d.js style.css view3d.js)
    list(APPEND FLOORNAV_WEB_SOURCES ${PROJECT_SOURCE_DIR}/web/src/${file})
  endforeach()
  add_custom_command(
    OUTPUT ${FLOORNAV_WEB_DIR}/index.html ${FLOORNAV_WEB_DIR}/app.js
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/build-web ${FLOORNAV_WEB_DIR}
    DEPENDS ${FLOORNAV_WEB_SOURCES} ${PROJECT_SOURCE_DIR}/web/build.mjs
            ${PROJECT_SOURCE_DIR}/web/package.json ${PROJECT_SOURCE_DIR}/web/package-lock.json
            ${PROJECT_SOURCE_DIR}/scripts/build-web
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/web
    COMMENT "Building the operator's web page (npm ci + esbuild)"
    VERBATIM)
  add_custom_target(floornav_web_page ALL
    DEPENDS ${FLOORNAV_WEB_DIR}/index.html ${FLOORNAV_WEB_DIR}/app.js)

  # The browser end-to-end test: floornav serve + headless Chromium through playwright-core.
  # Exit 77 (skipped) only when no Chromium is installed.
  add_test(NAME web_e2e_test
    COMMAND ${FLOORNAV_NODE} ${PROJECT_SOURCE_DIR}/web/e2e/e2e.mjs
            --floornav $<TARGET_FILE:floornav> --web-dir ${FLOORNAV_WEB_DIR}
            --out ${CMAKE_BINARY_DIR}/web-e2e
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(web_e2e_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS unit)
elseif(NOT FLOORNAV_SANITIZE)
  message(WARNING "node/npm not found: the operator's web page and its browser test are not built")
endif()

floornav_add_test(live_session_test DEPS floornav_web floornav_sim)
