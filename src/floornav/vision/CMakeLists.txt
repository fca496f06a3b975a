floornav_add_library(vision
  SOURCES floor_segmenter.cc fast_segmenter.cc reference_segmenter.cc stages.cc
  DEPS floornav_core opencv_core opencv_imgproc
  PRIVATE_DEPS floornav_core_io)
# The fused per-pixel pass divides after selects (HSL hue); without this GCC keeps it scalar
# because a hoisted division could raise a floating-point exception nobody listens to.
set_source_files_properties(fast_segmenter.cc PROPERTIES COMPILE_OPTIONS -fno-trapping-math)

floornav_add_test(floor_segmenter_test DEPS floornav_vision floornav_core_io DATA_CASES OnRealPhotos$)
if(EXISTS ${PROJECT_SOURCE_DIR}/src/floornav/sim/CMakeLists.txt)
  floornav_add_test(vision_sim_test DEPS floornav_vision floornav_sim floornav_core_io
    opencv_imgcodecs)
endif()
floornav_add_benchmark(vision_bench DEPS floornav_vision floornav_core_io opencv_imgcodecs)
