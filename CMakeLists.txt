cmake_minimum_required(VERSION 3.25)
project(floornav VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(FLOORNAV_BUILD_BENCHMARKS "Build the Google Benchmark binaries" ON)
option(FLOORNAV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

add_compile_options(-Wall -Wextra -Werror)
if(CMAKE_BUILD_TYPE STREQUAL "RelWithDebInfo")
  # -O2 plus the vectoriser: the hot loops (segmentation, rendering) are written for it.
  add_compile_options(-O2 -ftree-vectorize)
endif()
if(FLOORNAV_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # GCC 12 with -fsanitize reports false "may be used uninitialized" inside libstdc++'s
  # std::regex and std::function (web/server.cc): a warning, not our bug, that -Werror would
  # turn into a failed sanitizer build.
  add_compile_options(-Wno-maybe-uninitialized)
  add_link_options(-fsanitize=address,undefined)
endif()

# OpenCV from Debian's per-module -dev packages (libopencv-dev would pull in 40 more packages,
# VTK among them, for its CMake config alone): imported targets opencv_<module>.
include(cmake/opencv_modules.cmake)
floornav_find_opencv_modules(core imgproc imgcodecs videoio calib3d dnn)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(tl-expected REQUIRED)
find_package(GTest REQUIRED)
find_package(Threads REQUIRED)
if(FLOORNAV_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Read-only real data beside the checkout (../shared/data). A test whose data is absent is
# skipped, naming the path, or fails under CI=true (core/testing/test_support.h).
get_filename_component(FLOORNAV_DEFAULT_SHARED_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" ABSOLUTE)
set(FLOORNAV_SHARED_DATA_DIR "${FLOORNAV_DEFAULT_SHARED_DATA_DIR}" CACHE PATH
  "The shared real data the data tests read")
set(FLOORNAV_BENCH_DIR "${CMAKE_BINARY_DIR}/bench")

include(CTest)
include(cmake/floornav.cmake)

# Modules in dependency order (see ARCHITECTURE.md). A module's folder exists once it has code.
set(FLOORNAV_MODULES core camera vision mapping planning localization robot sim nav eval foxglove app)
# For working on a few modules while others are mid-edit: -DFLOORNAV_ONLY="core;robot".
set(FLOORNAV_ONLY "" CACHE STRING "Configure only these modules (empty: all)")
foreach(module IN LISTS FLOORNAV_MODULES)
  if(FLOORNAV_ONLY AND NOT module IN_LIST FLOORNAV_ONLY)
    continue()
  endif()
  if(EXISTS "${CMAKE_SOURCE_DIR}/src/floornav/${module}/CMakeLists.txt")
    add_subdirectory(src/floornav/${module})
  endif()
endforeach()

# The arrows enforced: a file including a header across a missing arrow must not compile, one
# including an allowed header must (cmake/arrow_check/).
include(cmake/arrow_check/arrow_check.cmake)
# The fuzz entry points and their corpus replay test (fuzz/CMakeLists.txt); they use every
# parser, so only in a build of all modules.
if(NOT FLOORNAV_ONLY)
  add_subdirectory(fuzz)
endif()

# Every make target the README and docs name exists (a dry run parses each one's recipe).
find_program(FLOORNAV_MAKE make)
if(FLOORNAV_MAKE)
  add_test(NAME makefile_targets
    COMMAND ${FLOORNAV_MAKE} -n -C ${PROJECT_SOURCE_DIR} BUILD=${CMAKE_BINARY_DIR}
      demo test bench sanitize fuzz soak eval train acceptance format format-check clean)
  set_tests_properties(makefile_targets PROPERTIES LABELS unit)
endif()
