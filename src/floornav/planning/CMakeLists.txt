floornav_add_library(planning
  SOURCES planner.cc moving_ai.cc grid_astar.cc planning_image.cc map_loading.cc
          internal/lattice.cc internal/cspace.cc internal/corner_graph.cc
          internal/corner_search.cc
  DEPS floornav_core floornav_mapping opencv_core opencv_imgproc)

floornav_add_test(lattice_test DEPS floornav_planning)
floornav_add_test(cspace_test DEPS floornav_planning)
floornav_add_test(planner_test DEPS floornav_planning)
floornav_add_test(moving_ai_test DEPS floornav_planning)
floornav_add_test(exact_benchmark_test DEPS floornav_planning)
floornav_add_test(building_maps_test DEPS floornav_planning)

floornav_add_benchmark(planning_bench DEPS floornav_planning)

floornav_add_test(plan_cli_test SOURCES ../app/plan_cli_test.cc ../app/testing_cli.cc DEPS floornav_core)
target_compile_definitions(plan_cli_test PRIVATE FLOORNAV_EXE="$<TARGET_FILE:floornav>")

# The C-space and sweep loops are written for the vectoriser.
if(NOT CMAKE_BUILD_TYPE STREQUAL "Debug")
  set_source_files_properties(internal/cspace.cc internal/lattice.cc PROPERTIES COMPILE_OPTIONS "-O3")
endif()
