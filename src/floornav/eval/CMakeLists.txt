# Evaluation in the simulator: ground truth, the rig and its phases, the kidnapping
# choice and coverage, the mission and acceptance runners, the simulated calibration procedure,
# and the real robot's mission. Writes no output files but the recording of a run (the app
# writes reports, maps and trajectories).
floornav_add_library(eval
  SOURCES ground_truth.cc run_recorder.cc rig.cc phase.cc coverage.cc kidnap.cc survey.cc
          calibration_check.cc sim_calibration.cc camera_choice.cc options.cc mission_report.cc
          mission.cc robot_mission.cc acceptance_report.cc acceptance.cc
          splits.cc soak.cc
  DEPS floornav_core floornav_camera floornav_mapping floornav_planning floornav_robot
       floornav_sim floornav_nav floornav_core_io nlohmann_json::nlohmann_json)

# The compiled-in default of the splits file (eval/splits.yaml at the repository root).
set_source_files_properties(splits.cc PROPERTIES
  COMPILE_DEFINITIONS FLOORNAV_SPLITS_FILE="${PROJECT_SOURCE_DIR}/eval/splits.yaml")

# The studies of `floornav eval` (accuracy on the fixed splits).
add_subdirectory(studies)

# The fixed tune/validation splits file reader.
floornav_add_test(splits_test DEPS floornav_eval)
# The calibration procedure in the simulator against the simulator's true camera.
floornav_add_test(sim_calibration_test DEPS floornav_eval)
# The soak runner on two short missions with a fake memory probe.
floornav_add_test(soak_test DEPS floornav_eval SLOW_CASES TwoMissions)
# Ground truth, coverage and the survey's frontier choice.
floornav_add_test(ground_truth_test DEPS floornav_eval)
# `floornav mission --explore` end to end on a validation building: coverage against the truth.
floornav_add_cli_test(exploration_cli_test SOURCES exploration_cli_test.cc
  DEPS floornav_app floornav_eval_studies floornav_core_io nlohmann_json::nlohmann_json
  DATA_CASES TheFrontierStrategy AFailedCalibration
  SLOW_CASES TheFrontierStrategyMapsAValidationBuilding)
# The real robot's mission against the P2OS emulator: link dropouts ridden through or ending it.
floornav_add_test(robot_mission_test DEPS floornav_eval)
