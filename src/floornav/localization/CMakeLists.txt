floornav_add_library(localization
  SOURCES vectorize.cc map_matcher.cc match_picture.cc
  DEPS floornav_core floornav_mapping)

# Test-only helpers: CARMEN logs (gzip through zlib), local maps from scans, map windows.
find_package(ZLIB REQUIRED)
add_library(floornav_localization_testing STATIC testing/localization_testing.cc)
target_link_libraries(floornav_localization_testing PUBLIC floornav_localization ZLIB::ZLIB)

floornav_add_test(map_matcher_test DEPS floornav_localization_testing)
floornav_add_test(localization_accuracy_test DEPS floornav_localization_testing)
