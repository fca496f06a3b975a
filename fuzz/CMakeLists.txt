# Fuzzing (docs/limits.md): one entry point per parser (fuzz_entries.h), replayed over the
# corpus and past crashes by fuzz_corpus_test in every build, and, in a clang build configured
# with -DFLOORNAV_FUZZ=ON (`make fuzz`), one libFuzzer binary per entry: bin/fuzz_<target>.
option(FLOORNAV_FUZZ "Build the libFuzzer targets (clang, -fsanitize=fuzzer)" OFF)

find_package(PkgConfig REQUIRED)
pkg_check_modules(FLOORNAV_FUZZ_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

# One library per parser family, linking only what it fuzzes (so each target builds alone).
function(floornav_fuzz_entry name)
  add_library(floornav_fuzz_${name} ${name}_fuzz.cc)
  target_include_directories(floornav_fuzz_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(floornav_fuzz_${name} PUBLIC ${ARGN})
endfunction()
floornav_fuzz_entry(map floornav_mapping)
floornav_fuzz_entry(votes floornav_mapping)
floornav_fuzz_entry(camera floornav_camera)
floornav_fuzz_entry(views_csv floornav_camera)
floornav_fuzz_entry(world floornav_sim)
floornav_fuzz_entry(moving_ai floornav_planning)
floornav_fuzz_entry(p2os floornav_robot)
floornav_fuzz_entry(recording floornav_robot)
# The whole configuration: every module's options and their Validate functions.
floornav_fuzz_entry(config floornav_app floornav_mapping floornav_planning floornav_vision
  floornav_sim floornav_camera floornav_localization floornav_nav)
floornav_fuzz_entry(web floornav_web PkgConfig::FLOORNAV_FUZZ_HTTPLIB nlohmann_json::nlohmann_json)
floornav_fuzz_entry(mcap floornav_foxglove)
floornav_fuzz_entry(foxglove_ws floornav_foxglove nlohmann_json::nlohmann_json)

add_library(floornav_fuzz_entries targets.cc)
target_link_libraries(floornav_fuzz_entries PUBLIC
  floornav_fuzz_map floornav_fuzz_votes floornav_fuzz_camera floornav_fuzz_views_csv
  floornav_fuzz_world floornav_fuzz_moving_ai floornav_fuzz_p2os floornav_fuzz_config
  floornav_fuzz_web floornav_fuzz_recording floornav_fuzz_mcap floornav_fuzz_foxglove_ws)

floornav_add_test(fuzz_corpus_test DEPS floornav_fuzz_entries)
target_compile_definitions(fuzz_corpus_test PRIVATE
  FLOORNAV_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

if(FLOORNAV_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FLOORNAV_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # The project's -Werror is tuned for gcc: clang's extra warnings (bitwise operators on
  # bools, loop analysis) in code the fuzzers only link stay warnings in this build.
  set_source_files_properties(${PROJECT_SOURCE_DIR}/src/floornav/planning/internal/cspace.cc
    DIRECTORY ${PROJECT_SOURCE_DIR}/src/floornav/planning
    PROPERTIES COMPILE_OPTIONS -Wno-error=for-loop-analysis)
  set_source_files_properties(${PROJECT_SOURCE_DIR}/src/floornav/sim/renderer.cc
    DIRECTORY ${PROJECT_SOURCE_DIR}/src/floornav/sim
    PROPERTIES COMPILE_OPTIONS
      "-Wno-error=bitwise-conditional-parentheses;-Wno-error=bitwise-instead-of-logical")
  foreach(module vision localization nav web)
    target_compile_options(floornav_${module} PRIVATE -Wno-error)
  endforeach()
  # target, entry function, entry library
  set(FLOORNAV_FUZZ_TABLE
      map_yaml FuzzMapYaml map  map_image FuzzMapImage map  camera_file FuzzCameraFile camera
      intrinsics FuzzIntrinsics camera  world_yaml FuzzWorldYaml world
      views_csv FuzzViewsCsv views_csv  moving_ai_map FuzzMovingAiMap moving_ai
      moving_ai_scen FuzzMovingAiScen moving_ai  votes FuzzVotes votes  config FuzzConfig config
      p2os_stream FuzzP2osStream p2os  web_request FuzzWebRequest web
      recording FuzzRecording recording  mcap FuzzMcap mcap
      foxglove_ws FuzzFoxgloveWs foxglove_ws)
  set(FLOORNAV_FUZZ_TARGETS "")
  while(FLOORNAV_FUZZ_TABLE)
    list(POP_FRONT FLOORNAV_FUZZ_TABLE target entry library)
    list(APPEND FLOORNAV_FUZZ_TARGETS ${target})
    add_executable(fuzz_${target} fuzz_main.cc)
    target_compile_definitions(fuzz_${target} PRIVATE FLOORNAV_FUZZ_ENTRY=${entry})
    target_link_libraries(fuzz_${target} PRIVATE floornav_fuzz_${library})
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  endwhile()
  add_custom_target(fuzz_targets)
  foreach(target IN LISTS FLOORNAV_FUZZ_TARGETS)
    add_dependencies(fuzz_targets fuzz_${target})
  endforeach()
endif()

# The damaged inputs of docs/limits.md through the floornav CLI (exit 1, one line, no output).
if(TARGET floornav)
  floornav_add_cli_test(limits_cli_test
    SOURCES limits_cli_test.cc
    DEPS floornav_app floornav_core_io nlohmann_json::nlohmann_json)
endif()
