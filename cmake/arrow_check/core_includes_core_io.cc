// Must not compile: core does no I/O, so core_io's headers (images, files, YAML, logging) are
// not in core's include tree although both live in core/. Built only by its arrow_check test.
#include "floornav/core/geometry.h"
#include "floornav/core/image_io.h"
