// Must not compile: camera has no arrow to nav (ARCHITECTURE.md), so nav's headers are not in
// camera's include tree. Built only by the arrow_check.camera_includes_nav test.
#include "floornav/camera/floor_camera.h"
#include "floornav/nav/navigator.h"
