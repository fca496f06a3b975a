floornav_add_library(mapping
  SOURCES occupancy_grid.cc map_io.cc
  DEPS floornav_core floornav_camera)

floornav_add_test(map_io_test DEPS floornav_mapping)
