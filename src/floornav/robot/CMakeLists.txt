floornav_add_library(robot
  DEPS floornav_core opencv_core)
