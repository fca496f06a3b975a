// Must compile: mapping links camera, and camera links core publicly. The control for the
// checks that must not compile. Built only by the arrow_check.mapping_includes_camera test.
#include "floornav/camera/floor_camera.h"
#include "floornav/core/geometry.h"
#include "floornav/mapping/vote_grid.h"

namespace floornav {
// Uses what it includes, so the check is not just a preprocessor run.
int ArrowCheckUse() { return static_cast<int>(sizeof(camera::FloorCamera) + sizeof(Point2)); }
}  // namespace floornav
