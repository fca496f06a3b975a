floornav_add_library(camera
  SOURCES floor_camera.cc square_detector.cc target.cc calibration.cc calibration_robot.cc camera_file.cc
          floor_lookup.cc procedure.cc internal/least_squares.cc
  DEPS floornav_core opencv_core opencv_imgproc opencv_calib3d Eigen3::Eigen
       nlohmann_json::nlohmann_json
  PRIVATE_DEPS floornav_core_io yaml-cpp)

# Test-only: synthetic floor images through a known homography.
add_library(floornav_camera_testing testing/synthetic_floor.cc)
target_link_libraries(floornav_camera_testing PUBLIC floornav_core Eigen3::Eigen opencv_core)

floornav_add_test(square_detector_test DEPS floornav_camera floornav_camera_testing)
floornav_add_test(calibration_test DEPS floornav_camera floornav_camera_testing)
floornav_add_test(camera_file_test DEPS floornav_camera floornav_camera_testing
  DATA_CASES ReadsOpenCvFileStorageFromTheSharedData)
floornav_add_test(floor_lookup_test DEPS floornav_camera floornav_camera_testing)
floornav_add_test(procedure_test DEPS floornav_camera)
floornav_add_test(chessboard_real_test DEPS floornav_camera floornav_core_io opencv_imgcodecs
  LABELS data)

floornav_add_benchmark(camera_bench DEPS floornav_camera floornav_camera_testing opencv_calib3d)
