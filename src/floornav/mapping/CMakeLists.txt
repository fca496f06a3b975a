floornav_add_library(mapping
  SOURCES occupancy_grid.cc map_io.cc vote_grid.cc frame_integrator.cc sonar_votes.cc
          vote_io.cc map_image.cc frame_pipeline.cc
  DEPS floornav_core floornav_camera floornav_vision opencv_core opencv_imgproc
  PRIVATE_DEPS floornav_core_io opencv_imgcodecs yaml-cpp)

floornav_add_test(map_io_test DEPS floornav_mapping opencv_imgcodecs DATA_CASES LoadsTheRealWillowGarageMap)
floornav_add_test(vote_grid_test DEPS floornav_mapping)
floornav_add_test(frame_integrator_test DEPS floornav_mapping)
floornav_add_test(sonar_votes_test DEPS floornav_mapping)
floornav_add_test(frame_pipeline_test DEPS floornav_mapping)
floornav_add_benchmark(mapping_bench SOURCES mapping_bench.cc internal/lut_integrator_peer.cc
  DEPS floornav_mapping opencv_imgcodecs)
# The benchmark's lookup-table peer votes what FrameIntegrator votes (a like-for-like bench).
floornav_add_test(lut_integrator_peer_test
  SOURCES lut_integrator_peer_test.cc internal/lut_integrator_peer.cc DEPS floornav_mapping)

# Accuracy against the simulator's ground truth (tests may link sim; mapping itself does not).
if(EXISTS "${CMAKE_SOURCE_DIR}/src/floornav/sim/CMakeLists.txt")
  floornav_add_test(mapping_sim_test DEPS floornav_mapping floornav_sim
    DATA_CASES RealBuildingMapAsWorldWithTruePoses)
endif()
