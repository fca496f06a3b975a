floornav_add_library(vision
  SOURCES floor_segmenter.cc fast_segmenter.cc reference_segmenter.cc stages.cc
  DEPS floornav_core opencv_imgproc)
# The fused per-pixel pass divides after selects (HSL hue); without this GCC keeps it scalar
# because a hoisted division could raise a floating-point exception nobody listens to.
set_source_files_properties(fast_segmenter.cc PROPERTIES COMPILE_OPTIONS -fno-trapping-math)

floornav_add_test(floor_segmenter_test DEPS floornav_vision)
if(EXISTS ${PROJECT_SOURCE_DIR}/src/floornav/sim/CMakeLists.txt)
  floornav_add_test(vision_sim_test DEPS floornav_vision floornav_sim opencv_imgcodecs)
endif()
floornav_add_benchmark(vision_bench DEPS floornav_vision opencv_imgcodecs)

floornav_add_test(segment_cli_test SOURCES ../app/segment_cli_test.cc ../app/testing_cli.cc
  DEPS floornav_core)
target_compile_definitions(segment_cli_test PRIVATE FLOORNAV_EXE="$<TARGET_FILE:floornav>")
add_dependencies(segment_cli_test floornav)
