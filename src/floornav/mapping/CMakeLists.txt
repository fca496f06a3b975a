floornav_add_library(mapping
  SOURCES occupancy_grid.cc map_io.cc vote_grid.cc frame_integrator.cc sonar_votes.cc
          vote_io.cc map_image.cc frame_pipeline.cc
  DEPS floornav_core floornav_camera floornav_vision opencv_core opencv_imgproc opencv_imgcodecs)

floornav_add_test(map_io_test DEPS floornav_mapping)
floornav_add_test(vote_grid_test DEPS floornav_mapping)
floornav_add_test(frame_integrator_test DEPS floornav_mapping)
floornav_add_test(sonar_votes_test DEPS floornav_mapping)
floornav_add_test(frame_pipeline_test DEPS floornav_mapping)
floornav_add_benchmark(mapping_bench DEPS floornav_mapping)

# Accuracy against the simulator's ground truth (tests may link sim; mapping itself does not).
if(EXISTS "${CMAKE_SOURCE_DIR}/src/floornav/sim/CMakeLists.txt")
  floornav_add_test(mapping_sim_test DEPS floornav_mapping floornav_sim)
endif()

# `floornav map` end to end (needs the floornav executable and `floornav record`).
if(EXISTS "${CMAKE_SOURCE_DIR}/src/floornav/sim/CMakeLists.txt")
  floornav_add_test(map_cli_test SOURCES ../app/map_cli_test.cc ../app/testing_cli.cc
    DEPS floornav_core floornav_mapping floornav_camera nlohmann_json::nlohmann_json)
  target_compile_definitions(map_cli_test PRIVATE FLOORNAV_EXE="$<TARGET_FILE:floornav>")
  add_dependencies(map_cli_test floornav)
endif()
