# One-line helpers: a library per module, a test or a benchmark per file.
#
#   floornav_add_library(mapping SOURCES a.cc b.cc DEPS floornav_core floornav_camera)
#   floornav_add_test(vote_grid_test DEPS floornav_mapping)          # vote_grid_test.cc
#   floornav_add_benchmark(vote_grid_bench DEPS floornav_mapping)    # vote_grid_bench.cc
#
# DEPS are PUBLIC links: a module sees only the modules it lists, so the dependency arrows of
# ARCHITECTURE.md are enforced by the build.

function(floornav_add_library module)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  if(NOT ARG_SOURCES)
    # A module that is only headers so far (interfaces).
    add_library(floornav_${module} INTERFACE)
    target_include_directories(floornav_${module} INTERFACE ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(floornav_${module} INTERFACE ${ARG_DEPS})
    return()
  endif()
  add_library(floornav_${module} ${ARG_SOURCES})
  target_include_directories(floornav_${module} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(floornav_${module} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
endfunction()

function(floornav_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  if(NOT ARG_SOURCES)
    set(ARG_SOURCES ${name}.cc)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} floornav_testing GTest::gtest GTest::gmock GTest::gtest_main)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(${name} PROPERTIES TIMEOUT 900)
endfunction()

function(floornav_add_benchmark name)
  if(NOT FLOORNAV_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  if(NOT ARG_SOURCES)
    set(ARG_SOURCES ${name}.cc)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} floornav_testing benchmark::benchmark benchmark::benchmark_main)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${FLOORNAV_BENCH_DIR})
endfunction()
