# The app links every module that exists; commands register themselves (command.h), so a new
# command is a new file in commands/, listed below.
set(FLOORNAV_APP_DEPS floornav_core)
foreach(module camera vision mapping planning localization robot sim nav eval foxglove)
  if(TARGET floornav_${module})
    list(APPEND FLOORNAV_APP_DEPS floornav_${module})
  endif()
endforeach()
add_subdirectory(web)  # floornav_web (the operator's web server); appends it to FLOORNAV_APP_DEPS

floornav_add_library(app
  SOURCES cli.cc config.cc bench_runner.cc mission_files.cc
  DEPS ${FLOORNAV_APP_DEPS} floornav_core_io CLI11::CLI11
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(floornav_app PRIVATE FLOORNAV_DEFAULT_BENCH_DIR="${FLOORNAV_BENCH_DIR}")

# The commands (command.h): each file registers one `floornav <command>`.
add_executable(floornav main.cc
  commands/acceptance_command.cc
  commands/bench_command.cc
  commands/calibrate_command.cc
  commands/eval_command.cc
  commands/localize_command.cc
  commands/map_command.cc
  commands/mission_command.cc
  commands/plan_command.cc
  commands/print_config_command.cc
  commands/project_command.cc
  commands/record_command.cc
  commands/render_command.cc
  commands/replay_command.cc
  commands/robot_command.cc
  commands/segment_command.cc
  commands/serve_command.cc
  commands/soak_command.cc
  commands/world_image_command.cc)
target_link_libraries(floornav PRIVATE floornav_app floornav_eval_studies nlohmann_json::nlohmann_json)
set_target_properties(floornav PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# Each command file spends most of its compile time parsing CLI11 and the configuration headers;
# compiled a batch at a time (a unity build) they are parsed once per batch. Commands keep their
# helpers in distinct names (a batch is one translation unit).
set_target_properties(floornav PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)

# The commands end to end, through the floornav executable (testing_cli.h runs it). Every CLI
# test links this one library (floornav_add_cli_test) rather than compiling its own copy.
add_library(floornav_testing_cli STATIC testing_cli.cc)
target_link_libraries(floornav_testing_cli PUBLIC floornav_testing)
floornav_declare_headers(floornav_testing_cli app testing_cli.h)
floornav_add_cli_test(cli_test SOURCES cli_test.cc DEPS floornav_core_io)
floornav_add_cli_test(calibration_cli_test SOURCES calibration_cli_test.cc
  DEPS floornav_camera floornav_camera_testing opencv_imgcodecs nlohmann_json::nlohmann_json
  DATA_CASES ^CalibrationCliRealTest[.])
floornav_add_cli_test(segment_cli_test SOURCES segment_cli_test.cc
  DEPS floornav_core_io opencv_imgcodecs
  DATA_CASES WritesMasksOfTheInputSizeAndOverlays ScoresMasksAsTextAndJson
             ProfileAndConfigFileChooseTheOptions MissingGroundTruthMaskIsARuntimeFailure)
floornav_add_cli_test(map_cli_test SOURCES map_cli_test.cc
  DEPS floornav_core_io floornav_mapping floornav_camera nlohmann_json::nlohmann_json)
floornav_add_cli_test(plan_cli_test SOURCES plan_cli_test.cc
  DEPS floornav_core_io
  DATA_CASES PlansOnARosMap JsonOnAMovingAiMap ScenarioPrintsOneJsonObjectPerQuery PngDrawsThePlan
             OutsideTheMapAndNanAreRejected)
floornav_add_cli_test(localize_cli_test SOURCES localize_cli_test.cc
  DEPS floornav_core_io floornav_localization_testing nlohmann_json::nlohmann_json
  DATA_CASES PrintsThePoseOfAWindow TextOutputNamesPoseStatusAndTime MalformedLocalMap
             LocalMapWithoutCornersIsNotLocalized VeryDifferentResolutionIsRefusedClearly)
floornav_add_cli_test(sim_cli_test SOURCES sim_cli_test.cc
  DEPS floornav_sim opencv_imgcodecs
  DATA_CASES RosMapRendersAsWorld)
# `floornav mission` / `floornav acceptance`, and the demo's kidnapping.
floornav_add_cli_test(mission_cli_test SOURCES mission_cli_test.cc
  DEPS floornav_core_io nlohmann_json::nlohmann_json
  DATA_CASES AcceptanceSubsetOnOfficeAndARealMap AcceptanceOnTheAcesBuildingMap
             AcceptanceContinuousInAValidationBuilding
  SLOW_CASES OfficeMissionWritesItsFiles AcceptanceSubsetOnOffice AcceptanceStartsEveryGoal
             AcceptanceOnTheAcesBuildingMap AcceptanceContinuousKeepsOneEstimate
             AcceptanceContinuousInAValidationBuilding)
# `floornav mission` killed (SIGKILL) or stopped (SIGINT, SIGTERM) as a child process: the
# autosave, the final files and the MCAP file (also read by @mcap/core in mcap_node_test).
floornav_add_cli_test(mission_signals_cli_test SOURCES mission_signals_cli_test.cc
  DEPS floornav_core_io floornav_mapping floornav_foxglove nlohmann_json::nlohmann_json
  PROPERTIES FIXTURES_SETUP foxglove_mcap_files)
target_compile_definitions(mission_signals_cli_test PRIVATE
  FLOORNAV_MCAP_TEST_DIR="${CMAKE_BINARY_DIR}/foxglove-mcap")
floornav_add_cli_test(mission_relocalization_cli_test SOURCES mission_relocalization_cli_test.cc
  DEPS floornav_core_io nlohmann_json::nlohmann_json LABELS slow DATA_CASES AValidationBuilding)
# A mission through the P2OS driver and emulator, recorded, then replayed and mapped.
floornav_add_cli_test(recorded_mission_cli_test SOURCES recorded_mission_cli_test.cc
  DEPS floornav_core_io nlohmann_json::nlohmann_json SLOW_CASES ^RecordedP2osMission[.])
floornav_add_cli_test(serve_cli_test SOURCES serve_cli_test.cc DEPS floornav_core_io)

# The robot section: one robot model that every module takes its robot from.
floornav_add_test(robot_config_test DEPS floornav_app)
# The real robot's raw readings file (robot_sensors.csv).
floornav_add_test(mission_files_test DEPS floornav_app)

# `floornav eval --suite quick` (every study on both splits) through the executable.
floornav_add_cli_test(eval_cli_test SOURCES ../eval/studies/eval_cli_test.cc
  DEPS floornav_core_io nlohmann_json::nlohmann_json LABELS data)

# `floornav robot check` against the P2OS emulator through a pseudo-terminal.
floornav_add_cli_test(robot_check_cli_test SOURCES robot_check_cli_test.cc
  DEPS floornav_sim nlohmann_json::nlohmann_json)
