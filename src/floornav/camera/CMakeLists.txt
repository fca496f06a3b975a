floornav_add_library(camera
  SOURCES floor_camera.cc
  DEPS floornav_core)
