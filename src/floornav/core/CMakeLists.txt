floornav_add_library(core
  SOURCES config.cc error.cc file_util.cc geometry.cc image_io.cc log.cc progress.cc
  DEPS Eigen3::Eigen yaml-cpp nlohmann_json::nlohmann_json fmt::fmt spdlog::spdlog
       tl::expected opencv_core opencv_imgproc opencv_imgcodecs Threads::Threads)

# Test-only helpers, linked by every test and benchmark.
add_library(floornav_testing testing/test_support.cc)
target_link_libraries(floornav_testing PUBLIC floornav_core GTest::gtest)
target_compile_definitions(floornav_testing PRIVATE
  FLOORNAV_SHARED_DATA_DIR="${FLOORNAV_SHARED_DATA_DIR}")

floornav_add_test(geometry_test DEPS floornav_core)
floornav_add_test(config_test DEPS floornav_core)
floornav_add_test(file_util_test DEPS floornav_core)
