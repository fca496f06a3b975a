# Tests of the include trees (cmake/floornav_include_trees.cmake). Each check is a one-file
# object library left out of the normal build; its ctest entry builds it and expects either the
# compiler's "No such file or directory" for the forbidden header or a clean build.
#
#   camera_includes_nav.cc      camera does not link nav: nav's headers are not on its path
#   core_includes_core_io.cc    core does not link core_io: the shared core/ folder is split
#   mapping_includes_camera.cc  mapping links camera: allowed (the control for the two above)

set(FLOORNAV_ARROW_CHECK_DIR ${CMAKE_CURRENT_LIST_DIR})

# floornav_arrow_check(<name> LINKS <targets> EXPECT <forbidden header>|allowed)
function(floornav_arrow_check name)
  cmake_parse_arguments(ARG "" "EXPECT" "LINKS" ${ARGN})
  foreach(link IN LISTS ARG_LINKS)
    if(NOT TARGET ${link})
      return()  # a partial configure (FLOORNAV_ONLY)
    endif()
  endforeach()
  set(target floornav_arrow_${name})
  add_library(${target} OBJECT EXCLUDE_FROM_ALL ${FLOORNAV_ARROW_CHECK_DIR}/${name}.cc)
  target_link_libraries(${target} PRIVATE ${ARG_LINKS})
  add_test(NAME arrow_check.${name}
    COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target ${target})
  if(ARG_EXPECT STREQUAL "allowed")
    set_tests_properties(arrow_check.${name} PROPERTIES FAIL_REGULAR_EXPRESSION "error:")
  else()
    # A failed build is not enough: it must fail on this include, not on something else.
    set_tests_properties(arrow_check.${name} PROPERTIES
      PASS_REGULAR_EXPRESSION "${ARG_EXPECT}: No such file or directory")
  endif()
  # Two builds in one build folder must not run at once.
  set_tests_properties(arrow_check.${name} PROPERTIES
    LABELS unit TIMEOUT 300 RESOURCE_LOCK floornav_build_folder)
endfunction()

floornav_arrow_check(camera_includes_nav LINKS floornav_camera EXPECT "floornav/nav/navigator.h")
floornav_arrow_check(core_includes_core_io LINKS floornav_core EXPECT "floornav/core/image_io.h")
floornav_arrow_check(mapping_includes_camera LINKS floornav_mapping EXPECT allowed)
