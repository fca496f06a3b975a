floornav_add_library(robot
  SOURCES p2os_protocol.cc byte_link.cc p2os_robot.cc p2os_check.cc camera_sources.cc
          recording.cc robot_model.cc
  DEPS floornav_core floornav_camera opencv_core
  PRIVATE_DEPS floornav_core_io opencv_imgcodecs opencv_videoio nlohmann_json::nlohmann_json)

# Test helpers: an exact diff-drive base (header only) and in-memory links with faults.
add_library(floornav_robot_testing testing/memory_link.cc)
target_link_libraries(floornav_robot_testing PUBLIC floornav_robot)

floornav_add_test(p2os_protocol_test DEPS floornav_robot DATA_CASES CaptureTest[.])
floornav_add_test(recording_test DEPS floornav_robot floornav_camera_testing)
floornav_add_test(byte_link_test DEPS floornav_robot)
