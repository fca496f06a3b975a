# core: the vocabulary every module shares, with no I/O: geometry, Expected/Error, CHECK, clock.
floornav_add_library(core
  SOURCES error.cc geometry.cc
  HEADERS check.h checked.h clock.h error.h geometry.h limits.h
  DEPS fmt::fmt tl::expected)

# core_io: files, images, YAML configuration, logging and progress lines. Modules that read or
# write files link it themselves (usually PRIVATE); algorithms never need it.
floornav_add_library(core_io
  SOURCES config.cc file_util.cc image_io.cc log.cc progress.cc stop_signals.cc
  HEADERS config.h file_util.h image_io.h json_text.h log.h progress.h stop_signals.h
  DEPS floornav_core yaml-cpp opencv_core spdlog::spdlog nlohmann_json::nlohmann_json
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs)

# Test-only helpers, linked by every test and benchmark.
add_library(floornav_testing testing/test_support.cc)
target_link_libraries(floornav_testing PUBLIC floornav_core GTest::gtest)
floornav_declare_headers(floornav_testing core/testing)
target_compile_definitions(floornav_testing PRIVATE
  FLOORNAV_SHARED_DATA_DIR="${FLOORNAV_SHARED_DATA_DIR}")

floornav_add_test(geometry_test DEPS floornav_core)
floornav_add_test(config_test DEPS floornav_core_io)
floornav_add_test(file_util_test DEPS floornav_core_io)
floornav_add_test(stop_signals_test DEPS floornav_core_io)
