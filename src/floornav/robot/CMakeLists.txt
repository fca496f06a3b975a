floornav_add_library(robot
  SOURCES p2os_protocol.cc byte_link.cc p2os_robot.cc camera_sources.cc
  DEPS floornav_core opencv_core opencv_imgcodecs opencv_videoio)

floornav_add_test(p2os_protocol_test DEPS floornav_robot)
floornav_add_test(byte_link_test DEPS floornav_robot)
