floornav_add_library(vision
  SOURCES floor_segmenter.cc fast_segmenter.cc learned_segmenter.cc reference_segmenter.cc
          stages.cc
  DEPS floornav_core opencv_core opencv_imgproc opencv_dnn
  PRIVATE_DEPS floornav_core_io)
# The learned profile's shipped model (DefaultFloorModelPath).
set_source_files_properties(learned_segmenter.cc PROPERTIES COMPILE_DEFINITIONS
  FLOORNAV_DEFAULT_FLOOR_MODEL="${CMAKE_CURRENT_SOURCE_DIR}/models/floor_segmenter.onnx")
# The fused per-pixel pass divides after selects (HSL hue); without this GCC keeps it scalar
# because a hoisted division could raise a floating-point exception nobody listens to.
set_source_files_properties(fast_segmenter.cc PROPERTIES COMPILE_OPTIONS -fno-trapping-math)

floornav_add_test(floor_segmenter_test DEPS floornav_vision floornav_core_io DATA_CASES OnRealPhotos$)
if(EXISTS ${PROJECT_SOURCE_DIR}/src/floornav/sim/CMakeLists.txt)
  floornav_add_test(vision_sim_test DEPS floornav_vision floornav_sim floornav_core_io
    opencv_imgcodecs)
  # Randomized simulator frames with exact floor masks for train/floor_segmenter.
  add_executable(floornav_sim_frames sim_frames_main.cc)
  target_link_libraries(floornav_sim_frames PRIVATE floornav_sim floornav_core_io opencv_imgcodecs)
  set_target_properties(floornav_sim_frames PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()

# Scoring on labelled photos and frames: the learned profile's test and the docs' figures.
add_library(floornav_vision_eval STATIC photo_eval.cc)
target_link_libraries(floornav_vision_eval PUBLIC floornav_vision floornav_core_io opencv_imgcodecs yaml-cpp)
add_executable(floornav_vision_figures vision_figures_main.cc)
target_link_libraries(floornav_vision_figures PRIVATE floornav_vision_eval)
set_target_properties(floornav_vision_figures PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
floornav_add_test(learned_segmenter_test DEPS floornav_vision_eval LABELS data)
target_compile_definitions(learned_segmenter_test PRIVATE
  FLOORNAV_SPLITS_YAML="${PROJECT_SOURCE_DIR}/eval/splits.yaml")
floornav_add_benchmark(vision_bench SOURCES vision_bench.cc internal/box_filter_peer.cc
  DEPS floornav_vision floornav_core_io opencv_imgcodecs)
# The benchmark's box-filter peer computes floornav's masks (so the bench compares like with like).
floornav_add_test(box_filter_peer_test SOURCES box_filter_peer_test.cc internal/box_filter_peer.cc
  DEPS floornav_vision floornav_core_io DATA_CASES SameMaskAsFloornavOnTheBenchmarkPhoto)


# A few training steps and the export through `floornav segment --profile learned` (skipped
# without PyTorch); `make test` never trains the shipped model.
add_test(NAME train_smoke_test COMMAND bash ${PROJECT_SOURCE_DIR}/train/floor_segmenter/smoke_test.sh
  $<TARGET_FILE:floornav> ${PROJECT_SOURCE_DIR})
set_tests_properties(train_smoke_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
