floornav_add_library(vision
  SOURCES floor_segmenter.cc fast_segmenter.cc reference_segmenter.cc stages.cc
  DEPS floornav_core opencv_imgproc)
