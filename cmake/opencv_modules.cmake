# Imported targets opencv_<module> for the OpenCV 4 modules installed from Debian's
# libopencv-<module>-dev packages, found by header and library.
function(floornav_find_opencv_modules)
  find_path(FLOORNAV_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
  foreach(module IN LISTS ARGN)
    if(TARGET opencv_${module})
      continue()
    endif()
    find_library(FLOORNAV_OPENCV_${module}_LIBRARY opencv_${module} REQUIRED)
    add_library(opencv_${module} SHARED IMPORTED GLOBAL)
    set_target_properties(opencv_${module} PROPERTIES
      IMPORTED_LOCATION "${FLOORNAV_OPENCV_${module}_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${FLOORNAV_OPENCV_INCLUDE_DIR}")
  endforeach()
endfunction()
