floornav_add_library(sim
  SOURCES world.cc scene.cc camera_model.cc renderer.cc render/reference_renderer.cc
          render/fast_renderer.cc render/floor_shading.cc render/shading_kernels.cc
          sim_cli.cc simulator.cc recording.cc world_image.cc
  DEPS floornav_core floornav_camera floornav_mapping floornav_robot opencv_imgproc opencv_calib3d)

# P2OS/ARCOS emulator in front of the simulator (the real driver runs against it).
target_sources(floornav_sim PRIVATE p2os_emulator.cc p2os_sim_robot.cc)
floornav_add_test(p2os_emulator_test DEPS floornav_sim)

floornav_add_test(world_test DEPS floornav_sim)
floornav_add_test(renderer_test DEPS floornav_sim)
floornav_add_test(simulator_test DEPS floornav_sim)
floornav_add_test(recording_test DEPS floornav_sim)
floornav_add_benchmark(sim_bench DEPS floornav_sim)

floornav_add_test(sim_cli_test SOURCES ../app/sim_cli_test.cc ../app/testing_cli.cc DEPS floornav_sim)
target_compile_definitions(sim_cli_test PRIVATE FLOORNAV_EXE="$<TARGET_FILE:floornav>")
