# The app links every module that exists; commands register themselves (command.h), so a new
# command is a new file in commands/.
set(FLOORNAV_APP_DEPS floornav_core)
foreach(module camera vision mapping planning localization robot sim nav eval)
  if(TARGET floornav_${module})
    list(APPEND FLOORNAV_APP_DEPS floornav_${module})
  endif()
endforeach()
add_subdirectory(web)  # floornav_web (the operator's web server); appends it to FLOORNAV_APP_DEPS

floornav_add_library(app
  SOURCES cli.cc config.cc bench_runner.cc mission_files.cc
  DEPS ${FLOORNAV_APP_DEPS} CLI11::CLI11)
target_compile_definitions(floornav_app PRIVATE FLOORNAV_DEFAULT_BENCH_DIR="${FLOORNAV_BENCH_DIR}")

file(GLOB FLOORNAV_COMMAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/commands/*.cc)
add_executable(floornav main.cc ${FLOORNAV_COMMAND_SOURCES})
target_link_libraries(floornav PRIVATE floornav_app)
target_link_libraries(floornav PRIVATE floornav_eval_studies)  # commands/eval_command.cc
set_target_properties(floornav PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

floornav_add_test(cli_test SOURCES cli_test.cc testing_cli.cc DEPS floornav_core)
target_compile_definitions(cli_test PRIVATE FLOORNAV_EXE="$<TARGET_FILE:floornav>")
add_dependencies(cli_test floornav)

# A mission through the P2OS driver and emulator, recorded, then replayed and mapped.
floornav_add_test(recorded_mission_cli_test SOURCES recorded_mission_cli_test.cc testing_cli.cc
  DEPS floornav_core nlohmann_json::nlohmann_json)
target_compile_definitions(recorded_mission_cli_test PRIVATE FLOORNAV_EXE="$<TARGET_FILE:floornav>")
add_dependencies(recorded_mission_cli_test floornav)

# `floornav eval --suite quick` (every study on both splits) through the executable.
floornav_add_test(eval_cli_test SOURCES ../eval/studies/eval_cli_test.cc testing_cli.cc
  DEPS floornav_core nlohmann_json::nlohmann_json)
target_compile_definitions(eval_cli_test PRIVATE FLOORNAV_EXE="$<TARGET_FILE:floornav>")
add_dependencies(eval_cli_test floornav)
