floornav_add_library(localization
  SOURCES vectorize.cc map_matcher.cc
  DEPS floornav_core floornav_mapping)
