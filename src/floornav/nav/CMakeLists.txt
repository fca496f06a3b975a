# The navigator (DESIGN §5, §6 uses): go-to, explore, return home, replanning, path following,
# sonar safety, recoveries, relocalization. Links every algorithm module but never the simulator.
floornav_add_library(nav
  SOURCES path_follower.cc sonar_safety.cc grid_tools.cc scan_tracker.cc wall_heading.cc
          floor_odometry.cc live_map.cc route_planner.cc pose_corrector.cc safety_governor.cc
          explorer.cc explorer_views.cc explore_picture.cc view_choice.cc recovery.cc relocalizer.cc navigator.cc navigator_options.cc
          navigator_cycle.cc navigator_drive.cc navigator_safety.cc
  DEPS floornav_core floornav_camera floornav_vision floornav_mapping floornav_planning
       floornav_localization floornav_robot)
# `#pragma omp simd` in the floor odometry's inner loop (no OpenMP runtime: the pragma only).
set_source_files_properties(floor_odometry.cc PROPERTIES COMPILE_OPTIONS -fopenmp-simd)

floornav_add_test(path_follower_test DEPS floornav_nav)
floornav_add_test(sonar_safety_test DEPS floornav_nav)
floornav_add_test(grid_tools_test DEPS floornav_nav)
floornav_add_test(scan_tracker_test DEPS floornav_nav)
floornav_add_test(wall_heading_test DEPS floornav_nav)
floornav_add_test(live_map_test DEPS floornav_nav)
floornav_add_test(safety_governor_test DEPS floornav_nav)
floornav_add_test(explorer_test DEPS floornav_nav)
floornav_add_test(recovery_test DEPS floornav_nav)
floornav_add_test(relocalizer_test DEPS floornav_nav)
# The navigator against fakes (links the simulator only for its exact camera model).
if(TARGET floornav_sim)
  floornav_add_test(navigator_test DEPS floornav_nav floornav_sim)
  floornav_add_test(pose_corrector_test DEPS floornav_nav floornav_sim)
  floornav_add_test(floor_odometry_test DEPS floornav_nav floornav_sim)
  floornav_add_benchmark(nav_bench DEPS floornav_nav floornav_sim)
  # Floor odometry against an ORB + RANSAC peer; features2d only for this benchmark.
  if(FLOORNAV_BUILD_BENCHMARKS)
    floornav_find_opencv_modules(features2d)
  endif()
  floornav_add_benchmark(floor_odometry_bench DEPS floornav_nav floornav_sim opencv_features2d
    opencv_calib3d)
endif()
