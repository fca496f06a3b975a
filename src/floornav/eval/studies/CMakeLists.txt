# The accuracy studies of `floornav eval` on the fixed splits (vision per profile, planning
# exactness, calibration on real photos and in the simulator, acceptance per world,
# localization on map windows and on the real laser logs, the whole mission per world,
# exploration coverage per world) and the suite that runs them.
# Reads its inputs through the modules' loaders; writes no files.
floornav_add_library(eval_studies
  SOURCES vision_study.cc sim_vision_study.cc planning_study.cc calibration_study.cc sim_calibration_study.cc
          acceptance_study.cc localization_study.cc log_localization_study.cc mission_study.cc
          exploration_study.cc suite.cc
  DEPS floornav_eval floornav_vision floornav_camera floornav_planning floornav_core_io
       floornav_localization_testing
       opencv_calib3d opencv_imgcodecs nlohmann_json::nlohmann_json)

# The vision and planning studies on validation data, within a few points of what they measure.
floornav_add_test(studies_data_test DEPS floornav_eval_studies LABELS data)
# The results table read back from its JSON, and a re-run study merged into an earlier table.
floornav_add_test(suite_test DEPS floornav_eval_studies)
