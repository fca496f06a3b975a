floornav_add_library(localization
  SOURCES vectorize.cc map_matcher.cc angle_hypotheses.cc match_verification.cc
          match_picture.cc correlative.cc likelihood_field.cc likelihood_match.cc
  DEPS floornav_core floornav_mapping opencv_core opencv_imgproc)

# Test-only helpers: CARMEN logs (gzip through zlib), local maps from scans, map windows, raw
# and corrected logs paired, local maps by incremental scan matching.
find_package(ZLIB REQUIRED)
add_library(floornav_localization_testing STATIC testing/localization_testing.cc
  testing/window_trials.cc testing/log_trials.cc testing/scan_matching.cc)
target_link_libraries(floornav_localization_testing PUBLIC floornav_localization ZLIB::ZLIB)

floornav_add_test(map_matcher_test DEPS floornav_localization_testing)
floornav_add_test(localization_accuracy_test DEPS floornav_localization_testing LABELS data)
floornav_add_test(localization_log_test DEPS floornav_localization_testing
  DATA_CASES CarmenReaderReadsTheCorrectedIntelLog IntelStretches AcesStretches RawLog
    ScanMatchedLog SLOW_CASES ScanMatchedLog)
floornav_add_test(localization_window_test DEPS floornav_localization_testing LABELS data)
floornav_add_test(localization_sim_test DEPS floornav_localization_testing floornav_sim)
floornav_add_benchmark(localization_bench SOURCES localization_bench.cc
  internal/correlative_peer.cc testing/bench_inputs.cc DEPS floornav_localization_testing)
# The benchmark's correlative peers find floornav's result on its inputs (a like-for-like bench).
floornav_add_test(correlative_peer_test SOURCES correlative_peer_test.cc
  internal/correlative_peer.cc testing/bench_inputs.cc DEPS floornav_localization_testing
  DATA_CASES OnTheBenchmark)

# The mission's kidnapped robot in the simulator (rendered frames, vision, frame integrator).
add_library(floornav_localization_simtesting STATIC testing/sim_relocalization.cc)
target_link_libraries(floornav_localization_simtesting PUBLIC floornav_localization
  floornav_sim floornav_vision floornav_mapping floornav_camera)
floornav_add_test(localization_mission_sim_test DEPS floornav_localization_simtesting)
# One-off measurement (not run by ctest): localization_sim_study generate|eval, see the source.
add_executable(localization_sim_study localization_sim_study.cc)
target_link_libraries(localization_sim_study PRIVATE floornav_localization_simtesting)
# Its eval half alone (no simulator): matches saved local maps.
add_executable(localization_eval_study localization_sim_study.cc)
target_compile_definitions(localization_eval_study PRIVATE FLOORNAV_STUDY_EVAL_ONLY)
target_link_libraries(localization_eval_study PRIVATE floornav_localization)
# One-off measurement (not run by ctest): windows cut from the building maps, see the source.
add_executable(localization_window_study localization_window_study.cc)
target_link_libraries(localization_window_study PRIVATE floornav_localization_testing yaml-cpp)
