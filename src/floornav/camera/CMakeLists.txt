floornav_add_library(camera
  SOURCES floor_camera.cc square_detector.cc target.cc calibration.cc camera_file.cc
          floor_lookup.cc procedure.cc internal/least_squares.cc
  DEPS floornav_core opencv_core opencv_imgproc opencv_calib3d Eigen3::Eigen yaml-cpp)

# Test-only: synthetic floor images through a known homography.
add_library(floornav_camera_testing testing/synthetic_floor.cc)
target_link_libraries(floornav_camera_testing PUBLIC floornav_core Eigen3::Eigen opencv_core)

floornav_add_test(square_detector_test DEPS floornav_camera floornav_camera_testing)
floornav_add_test(calibration_test DEPS floornav_camera floornav_camera_testing)
floornav_add_test(camera_file_test DEPS floornav_camera floornav_camera_testing)
floornav_add_test(floor_lookup_test DEPS floornav_camera floornav_camera_testing)
floornav_add_test(procedure_test DEPS floornav_camera)
floornav_add_test(chessboard_real_test DEPS floornav_camera opencv_imgcodecs)

# The calibration CLI (floornav calibrate / project), run through the floornav executable.
floornav_add_test(calibration_cli_test SOURCES ../app/calibration_cli_test.cc ../app/testing_cli.cc
  DEPS floornav_camera floornav_camera_testing opencv_imgcodecs nlohmann_json::nlohmann_json)
target_compile_definitions(calibration_cli_test PRIVATE FLOORNAV_EXE="$<TARGET_FILE:floornav>")
add_dependencies(calibration_cli_test floornav)

floornav_add_benchmark(camera_bench DEPS floornav_camera floornav_camera_testing opencv_calib3d)
