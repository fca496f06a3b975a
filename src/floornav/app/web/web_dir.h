// Where the built page lives when `floornav serve` is not told (--web-dir).
#pragma once

#include <string>

namespace floornav::app::web {

// $FLOORNAV_WEB_DIR when set; else `web/` beside the executable's folder (build/bin/floornav ->
// build/web) when it holds index.html; else the build's page folder compiled in.
std::string DefaultWebDir();

}  // namespace floornav::app::web
