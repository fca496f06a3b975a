# Evaluation in the simulator: ground truth, the rig and its phases, the kidnapping
# choice and coverage, the mission and acceptance runners, the simulated calibration procedure,
# and the real robot's mission. Writes no output files but the recording of a run (the app
# writes reports, maps and trajectories).
floornav_add_library(eval
  SOURCES ground_truth.cc run_recorder.cc rig.cc phase.cc coverage.cc kidnap.cc survey.cc
          calibration_check.cc sim_calibration.cc camera_choice.cc options.cc mission_report.cc
          mission.cc robot_mission.cc acceptance_report.cc acceptance.cc
  DEPS floornav_core floornav_camera floornav_mapping floornav_planning floornav_robot
       floornav_sim floornav_nav nlohmann_json::nlohmann_json)

# The calibration procedure in the simulator against the simulator's true camera.
floornav_add_test(sim_calibration_test DEPS floornav_eval)
# Ground truth, coverage and the survey's frontier choice.
floornav_add_test(ground_truth_test DEPS floornav_eval)
