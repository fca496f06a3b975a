#include "floornav/app/web/web_dir.h"

#include <cstdlib>
#include <filesystem>

namespace floornav::app::web {

std::string DefaultWebDir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("FLOORNAV_WEB_DIR"); env && *env) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path beside = exe.parent_path().parent_path() / "web";
    if (fs::exists(beside / "index.html", ec)) return beside.string();
  }
  return FLOORNAV_DEFAULT_WEB_DIR;
}

}  // namespace floornav::app::web
