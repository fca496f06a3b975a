# floornav_foxglove: Foxglove and MCAP output (docs/foxglove.md). The MCAP writer and reader
# (mcap.dev/spec, compressed with Debian's zstd and lz4), the foxglove.websocket.v1 live server
# (websocketpp + standalone asio, header-only Debian packages), and encoders from floornav's
# types to Foxglove's well-known schemas (JSON with JSON Schema).
find_package(PkgConfig REQUIRED)
find_package(ZLIB REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)

floornav_add_library(foxglove
  SOURCES internal/mcap_bytes.cc mcap_writer.cc mcap_reader.cc schemas.cc encoders.cc
          internal/ws_protocol.cc ws_server.cc bridge.cc recording_channels.cc recording_source.cc
          run_streams.cc
  DEPS floornav_core floornav_core_io floornav_camera floornav_mapping floornav_planning
       floornav_robot floornav_nav nlohmann_json::nlohmann_json opencv_imgcodecs
  PRIVATE_DEPS ZLIB::ZLIB PkgConfig::ZSTD PkgConfig::LZ4)
# websocketpp 0.8 (Debian 12) does not compile as C++20: its one translation unit is C++17 and
# its header uses only the standard library (so does internal/ws_protocol.h, the decoding of
# what a client sends, which also includes websocketpp).
set_source_files_properties(ws_server.cc internal/ws_protocol.cc PROPERTIES COMPILE_OPTIONS
  -std=c++17)

# Where the tests leave the MCAP files that the @mcap/core test reads.
set(FLOORNAV_MCAP_TEST_DIR "${CMAKE_BINARY_DIR}/foxglove-mcap")

floornav_add_test(mcap_test DEPS floornav_foxglove PROPERTIES FIXTURES_SETUP foxglove_mcap_files)
target_compile_definitions(mcap_test PRIVATE FLOORNAV_MCAP_TEST_DIR="${FLOORNAV_MCAP_TEST_DIR}")
# The encoders against the simulator's exact camera (tests may link sim; foxglove does not).
floornav_add_test(encoders_test DEPS floornav_foxglove floornav_sim)
# The recorder on a short simulated run (its file is checked by @mcap/core too) and the server
# against raw sockets: a slow client, the token rule.
floornav_add_test(bridge_test DEPS floornav_foxglove floornav_sim
  PROPERTIES FIXTURES_SETUP foxglove_mcap_files)
target_compile_definitions(bridge_test PRIVATE FLOORNAV_MCAP_TEST_DIR="${FLOORNAV_MCAP_TEST_DIR}")

# What the live server reads from a client (frames, client messages), without a socket.
floornav_add_test(ws_protocol_test DEPS floornav_foxglove)

# RecordingSource on MCAP files of both layouts, written in the test.
floornav_add_test(recording_source_test DEPS floornav_foxglove floornav_sim)

# The goal queue between the server's thread and a control loop, and the run streams' recording.
floornav_add_test(run_streams_test DEPS floornav_foxglove floornav_sim
  PROPERTIES FIXTURES_SETUP foxglove_mcap_files)
target_compile_definitions(run_streams_test PRIVATE
  FLOORNAV_MCAP_TEST_DIR="${FLOORNAV_MCAP_TEST_DIR}")

# `mission --mcap`, `record --mcap`, and replay and map on MCAP, through the executable (its
# files are checked by @mcap/core too).
floornav_add_cli_test(recording_cli_test SOURCES recording_cli_test.cc
  DEPS floornav_app floornav_foxglove floornav_core_io nlohmann_json::nlohmann_json
  PROPERTIES FIXTURES_SETUP foxglove_mcap_files)
target_compile_definitions(recording_cli_test PRIVATE
  FLOORNAV_MCAP_TEST_DIR="${FLOORNAV_MCAP_TEST_DIR}")

# The node tests with the official clients (@foxglove/ws-protocol, @mcap/core), installed at
# build time from node/package-lock.json; not in the sanitizer build.
find_program(FLOORNAV_NODE node)
find_program(FLOORNAV_NPM npm)
if(FLOORNAV_NODE AND FLOORNAV_NPM AND NOT FLOORNAV_SANITIZE)
  set(FLOORNAV_FOXGLOVE_NODE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/node)
  set(FLOORNAV_FOXGLOVE_NODE_STAMP ${CMAKE_CURRENT_BINARY_DIR}/node-deps.stamp)
  add_custom_command(
    OUTPUT ${FLOORNAV_FOXGLOVE_NODE_STAMP}
    COMMAND bash ${FLOORNAV_FOXGLOVE_NODE_DIR}/install-node-deps ${FLOORNAV_FOXGLOVE_NODE_STAMP}
    DEPENDS ${FLOORNAV_FOXGLOVE_NODE_DIR}/package.json ${FLOORNAV_FOXGLOVE_NODE_DIR}/package-lock.json
            ${FLOORNAV_FOXGLOVE_NODE_DIR}/install-node-deps
    COMMENT "Installing the Foxglove test clients (npm ci)"
    VERBATIM)
  add_custom_target(floornav_foxglove_node ALL DEPENDS ${FLOORNAV_FOXGLOVE_NODE_STAMP})

  add_test(NAME mcap_node_test
    COMMAND ${FLOORNAV_NODE} --test ${FLOORNAV_FOXGLOVE_NODE_DIR}/mcap.test.mjs
    WORKING_DIRECTORY ${FLOORNAV_FOXGLOVE_NODE_DIR})
  set_tests_properties(mcap_node_test PROPERTIES
    ENVIRONMENT "FLOORNAV_MCAP_DIR=${FLOORNAV_MCAP_TEST_DIR}"
    FIXTURES_REQUIRED foxglove_mcap_files TIMEOUT 300)

  # `floornav serve --foxglove-port 0` with the official client (the page is built too: serve
  # needs its folder). The binary and the page are defined later; generator expressions
  # resolve at generate time.
  add_test(NAME foxglove_ws_node_test
    COMMAND ${FLOORNAV_NODE} --test ${FLOORNAV_FOXGLOVE_NODE_DIR}/ws.test.mjs
    WORKING_DIRECTORY ${FLOORNAV_FOXGLOVE_NODE_DIR})
  set_tests_properties(foxglove_ws_node_test PROPERTIES
    ENVIRONMENT "FLOORNAV_EXE=$<TARGET_FILE:floornav>;FLOORNAV_WEB_DIR=${CMAKE_BINARY_DIR}/web"
    TIMEOUT 300)
  # `floornav mission --foxglove-port 0` with the official client: live channels, a /goal.
  add_test(NAME foxglove_mission_node_test
    COMMAND ${FLOORNAV_NODE} --test ${FLOORNAV_FOXGLOVE_NODE_DIR}/mission_ws.test.mjs
    WORKING_DIRECTORY ${FLOORNAV_FOXGLOVE_NODE_DIR})
  set_tests_properties(foxglove_mission_node_test PROPERTIES
    ENVIRONMENT "FLOORNAV_EXE=$<TARGET_FILE:floornav>" TIMEOUT 300)
elseif(NOT FLOORNAV_SANITIZE)
  message(WARNING "node/npm not found: the Foxglove node tests are not run")
endif()

# MCAP recording per frame against the PNG folder recording (a `.peer` in `floornav bench`).
floornav_add_benchmark(foxglove_bench DEPS floornav_foxglove floornav_sim)
