# The navigator (DESIGN §5, §6 uses): go-to, explore, return home, replanning, path following,
# sonar safety, recoveries, relocalization. Links every algorithm module but never the simulator.
floornav_add_library(nav
  SOURCES path_follower.cc sonar_safety.cc grid_tools.cc navigator.cc
  DEPS floornav_core floornav_camera floornav_vision floornav_mapping floornav_planning
       floornav_localization floornav_robot)

floornav_add_test(path_follower_test DEPS floornav_nav)
floornav_add_test(sonar_safety_test DEPS floornav_nav)
floornav_add_test(grid_tools_test DEPS floornav_nav)
