floornav_add_library(localization
  SOURCES vectorize.cc map_matcher.cc match_picture.cc
  DEPS floornav_core floornav_mapping)

# Test-only helpers: CARMEN logs (gzip through zlib), local maps from scans, map windows.
find_package(ZLIB REQUIRED)
add_library(floornav_localization_testing STATIC testing/localization_testing.cc)
target_link_libraries(floornav_localization_testing PUBLIC floornav_localization ZLIB::ZLIB)

floornav_add_test(map_matcher_test DEPS floornav_localization_testing)
floornav_add_test(localization_accuracy_test DEPS floornav_localization_testing)
floornav_add_test(localization_log_test DEPS floornav_localization_testing)
floornav_add_test(localization_sim_test DEPS floornav_localization_testing floornav_sim)
floornav_add_benchmark(localization_bench DEPS floornav_localization_testing)

# CLI behaviour of `floornav localize` (the floornav target is defined later in the configure).
if(NOT FLOORNAV_ONLY OR "app" IN_LIST FLOORNAV_ONLY)
  floornav_add_test(localize_cli_test SOURCES ../app/localize_cli_test.cc ../app/testing_cli.cc
    DEPS floornav_core floornav_localization_testing nlohmann_json::nlohmann_json)
  target_compile_definitions(localize_cli_test PRIVATE FLOORNAV_EXE="$<TARGET_FILE:floornav>")
  add_dependencies(localize_cli_test floornav)
endif()
