floornav_add_library(sim
  SOURCES world.cc crowd.cc scene.cc camera_model.cc renderer.cc render/reference_renderer.cc
          render/fast_renderer.cc render/floor_shading.cc render/shading_kernels.cc
          sim_cli.cc simulator.cc world_image.cc
  DEPS floornav_core floornav_core_io floornav_camera floornav_mapping floornav_robot opencv_imgproc
       opencv_calib3d
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_imgcodecs)

# P2OS/ARCOS emulator in front of the simulator (the real driver runs against it).
target_sources(floornav_sim PRIVATE p2os_emulator.cc p2os_sim_robot.cc)
floornav_add_test(p2os_emulator_test DEPS floornav_sim floornav_robot_testing)
floornav_add_test(p2os_emulator_soak_test DEPS floornav_sim floornav_robot_testing)

floornav_add_test(world_test DEPS floornav_sim
  DATA_CASES RosMapBecomesWallsHonouringOriginAndResolution WillowGarageMapLoadsAsWorld)
floornav_add_test(renderer_test DEPS floornav_sim)
floornav_add_test(simulator_test DEPS floornav_sim)
floornav_add_test(crowd_test DEPS floornav_sim)
floornav_add_benchmark(sim_bench DEPS floornav_sim)
# The benchmark's rendering peers render what Render() renders (a like-for-like bench).
floornav_add_test(render_peers_test DEPS floornav_sim)
